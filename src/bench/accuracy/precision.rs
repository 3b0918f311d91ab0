//! The geometry-precision knob: the GPU geometry stage in f32 against the
//! same stage in f64 (`raster::geometry::Precision`).
//!
//! Both variants run on the device; their outputs are read back and
//! compared vertex by vertex (`snap_moves`: how many snapped framebuffer
//! vertices land elsewhere, by how much, and how many triangles are
//! clipped, culled or lost differently), and drawn by the CPU oracle so the
//! image error is the geometry's alone (both drawn the same way; the f64
//! variant's output is bit-identical to the host stage's). The time is the
//! stage's own GPU passes. The scenes: the two 3D anti-aliasing scenes, and
//! the spheres scene with every mesh position moved 1e5 away from its
//! object's origin (and the object moved back), the classic case for f32.

use glam::{DMat4, DVec3};

use super::metrics::{image_error, values_of};
use super::scenes;
use super::{median, Collector, Plan, Row};
use crate::geom::depth::DepthPlane;
use crate::geom::stage::{ScreenTriangle, ScreenVertex};
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::shader::ShaderCompiler;
use crate::gpu::{Gpu, GpuResult};
use crate::raster::cpu::mesh::render;
use crate::raster::geometry::{
    run_and_read, snap_moves, GpuGeometry, GpuGeometryOutput, Precision,
};
use crate::render::Renderer;
use crate::scene::space::Scene3D;

/// Scenes the knob runs (a progress step each).
pub const SCENES: usize = 3;

/// How far the far scene's mesh positions lie from their object's origin.
pub const FAR: f64 = 1e5;

/// `scene` with every mesh position moved `offset` away from its object's
/// origin, and each object moved back by as much: the same picture, with
/// large object-space coordinates.
pub fn far_from_origin(mut scene: Scene3D, offset: DVec3) -> Scene3D {
    for o in &mut scene.objects {
        for p in &mut o.mesh.positions {
            *p += offset;
        }
        o.transform *= DMat4::from_translation(-offset);
    }
    scene
}

/// The stage's output as the triangles the oracle draws.
pub fn triangles(out: &GpuGeometryOutput) -> Vec<ScreenTriangle> {
    let v3 = |a: [f32; 4]| DVec3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
    (0..out.planes.len())
        .map(|t| {
            let g = &out.vertices[3 * t..3 * t + 3];
            let v = std::array::from_fn(|k| ScreenVertex {
                fixed: [g[k].pos[0] as i32, g[k].pos[1] as i32],
                depth: g[k].pos[2],
                inv_w: g[k].pos[3],
                world: v3(g[k].world),
                normal: v3(g[k].normal),
                uv: glam::DVec2::new(f64::from(g[k].normal[3]), f64::from(g[k].face[3])),
            });
            let [dzdx, dzdy, a0, _] = out.planes[t];
            let [dzdx_terms, dzdy_terms] = out.plane_terms[t];
            ScreenTriangle {
                v,
                face: v3(g[0].face),
                material: g[0].world[3].to_bits(),
                plane: DepthPlane {
                    dzdx,
                    dzdy,
                    a0,
                    dzdx_terms,
                    dzdy_terms,
                },
            }
        })
        .collect()
}

/// The two variants of the stage and what running them needs.
struct Stages {
    submitter: Submitter,
    timer: Timer,
    variants: Vec<GpuGeometry>,
}

impl Stages {
    fn destroy(self, gpu: &Gpu) {
        for v in self.variants.into_iter().rev() {
            v.destroy(gpu);
        }
        self.timer.destroy(gpu);
        self.submitter.destroy(gpu);
    }

    /// `runs` runs of variant `k`: the first output and the median GPU
    /// time of the stage's passes.
    fn run(
        &mut self,
        gpu: &Gpu,
        k: usize,
        scene: &Scene3D,
        runs: usize,
    ) -> GpuResult<(GpuGeometryOutput, f64)> {
        let mut first = None;
        let mut times = Vec::new();
        for _ in 0..runs.max(1) {
            let (out, passes) = run_and_read(
                gpu,
                &self.variants[k],
                &mut self.submitter,
                &mut self.timer,
                scene,
            )?;
            times.push(passes.iter().map(|p| p.ms).sum::<f64>());
            first.get_or_insert(out);
        }
        Ok((first.expect("ran at least once"), median(times)))
    }
}

fn make(gpu: &Gpu) -> GpuResult<Stages> {
    let mut compiler = ShaderCompiler::new()?;
    let submitter = Submitter::new(gpu)?;
    let timer = match Timer::new(gpu, 16) {
        Ok(t) => t,
        Err(e) => {
            submitter.destroy(gpu);
            return Err(e);
        }
    };
    let mut stages = Stages {
        submitter,
        timer,
        variants: Vec::new(),
    };
    for p in [Precision::F64, Precision::F32] {
        match GpuGeometry::new(gpu, &mut compiler, p) {
            Ok(v) => stages.variants.push(v),
            Err(e) => {
                stages.destroy(gpu);
                return Err(e);
            }
        }
    }
    Ok(stages)
}

/// Both variants on every scene.
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let (w, h) = plan.space_size;
    let mut list: Vec<(String, Scene3D)> = scenes::space_scenes(w, h)?
        .into_iter()
        .map(|n| (n.name.to_string(), n.scene))
        .collect();
    list.push((
        "spheres, positions 1e5 from their origin".into(),
        far_from_origin(scenes::spheres(w, h)?, DVec3::new(FAR, 0.0, 0.0)),
    ));
    debug_assert_eq!(list.len(), SCENES);
    let gpu = renderer.gpu();
    let Some(mut stages) = c.measured(make(gpu), || "geometry-precision".to_string())? else {
        return Ok(());
    };
    let result = (|| {
        for (name, scene) in &list {
            let (exact, exact_ms) = stages.run(gpu, 0, scene, 3 * plan.runs)?;
            let (knob, knob_ms) = stages.run(gpu, 1, scene, 3 * plan.runs)?;
            let reference = values_of(&render(scene, &triangles(&exact)).0);
            for (setting, out, ms) in [("f64", &exact, exact_ms), ("f32", &knob, knob_ms)] {
                let moves = snap_moves(&exact, out);
                let image = values_of(&render(scene, &triangles(out)).0);
                let edges = vec![false; image.len()];
                let e = image_error(&image, &reference, &edges, None);
                let differing = image.iter().zip(&reference).filter(|(a, b)| a != b).count();
                let mut metrics = vec![
                    ("input_triangles", out.counts.len() as f64),
                    ("compared_vertices", moves.vertices as f64),
                    ("moved_vertices", moves.moved as f64),
                    ("max_move_subpx", f64::from(moves.max_move)),
                    ("changed_triangles", moves.changed_triangles as f64),
                    ("differing_pixels", differing as f64),
                ];
                metrics.extend(
                    e.metrics()
                        .into_iter()
                        .filter(|(n, _)| !n.starts_with("edge")),
                );
                c.row(Row {
                    knob: "geometry-precision",
                    scene: name.clone(),
                    setting: setting.into(),
                    strategy: "gpu geometry stage".into(),
                    clock: "gpu timestamps",
                    time_ms: Some(ms),
                    error_metric:
                        "image RMSE vs the f64 stage's triangles, mean of R, G, B (0..255)",
                    error: e.headline(),
                    metrics,
                });
            }
            c.tick(&format!("geometry precision {name}"));
        }
        Ok(())
    })();
    stages.destroy(gpu);
    result
}
