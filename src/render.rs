//! The library's front door: one device, three strategies, one target.
//!
//! A `Renderer` owns the Vulkan device and everything made from it, reuses
//! its pipelines (and the target, while the size stays the same) across
//! renders, and destroys it all, in order, when dropped.

use std::time::Instant;

use crate::geom::stage::{self, GeometryStats};
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::shader::ShaderCompiler;
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuResult};
use crate::raster::compute::ComputeRaster;
use crate::raster::compute_mesh::ComputeMesh;
use crate::raster::graphics::GraphicsRaster;
use crate::raster::graphics_mesh::GraphicsMesh;
use crate::raster::mesh::MeshJob;
use crate::raster::{cpu, Frame, PassTime, RasterKind};
use crate::scene::space::Scene3D;
use crate::scene::{LineAlgorithm, Scene2D};
use crate::shade::Effects;

/// Timestamps a render starts with; the compute path asks for more when it
/// draws a large target in many id-buffer slices.
const TIMESTAMPS: u32 = 16;

pub struct Renderer {
    parts: Option<Parts>,
    /// Whether 3D renders on the GPU paths report `MeshFrame::visible`.
    visibility: bool,
    gpu: Gpu,
}

struct Parts {
    submitter: Submitter,
    timer: Timer,
    compute: ComputeRaster,
    graphics: GraphicsRaster,
    compute_mesh: ComputeMesh,
    graphics_mesh: GraphicsMesh,
    compiler: ShaderCompiler,
    target: Option<Target>,
}

/// Which shader variant lights a 3D scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variant {
    /// Only the effects the scene calls for (the default).
    Specialised,
    /// Every effect compiled in: the reference the specialised variant is
    /// proven against, and the baseline of its bench.
    AllEffects,
}

/// A rendered 3D scene, with what the geometry stage did and which shader
/// variant lit it.
#[derive(Clone, Debug)]
pub struct MeshFrame {
    pub frame: Frame,
    pub effects: Effects,
    pub stats: GeometryStats,
    /// Wireframe scenes are drawn as 2D lines.
    pub wireframe_lines: Option<usize>,
    /// Per pixel (row-major), the index of the geometry-stage triangle that
    /// is visible there (`NO_TRIANGLE` where none is): always from the CPU
    /// oracle, from the GPU paths when [`Renderer::report_visibility`] is
    /// on. `compare` checks that every strategy picks the same triangle.
    pub visible: Option<Vec<u32>>,
}

impl Renderer {
    pub fn new() -> GpuResult<Renderer> {
        Renderer::with_gpu(Gpu::new()?)
    }

    pub fn with_gpu(gpu: Gpu) -> GpuResult<Renderer> {
        let submitter = Submitter::new(&gpu)?;
        let timer = match Timer::new(&gpu, TIMESTAMPS) {
            Ok(t) => t,
            Err(e) => {
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        let compute = match ComputeRaster::new(&gpu) {
            Ok(c) => c,
            Err(e) => {
                timer.destroy(&gpu);
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        let graphics = match GraphicsRaster::new(&gpu) {
            Ok(g) => g,
            Err(e) => {
                compute.destroy(&gpu);
                timer.destroy(&gpu);
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        let mesh = ShaderCompiler::new().and_then(|c| Ok((c, ComputeMesh::new(&gpu)?)));
        let (compiler, compute_mesh) = match mesh {
            Ok(m) => m,
            Err(e) => {
                graphics.destroy(&gpu);
                compute.destroy(&gpu);
                timer.destroy(&gpu);
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        Ok(Renderer {
            parts: Some(Parts {
                submitter,
                timer,
                compute,
                graphics,
                compute_mesh,
                graphics_mesh: GraphicsMesh::default(),
                compiler,
                target: None,
            }),
            visibility: false,
            gpu,
        })
    }

    /// Whether 3D renders on the GPU paths also write and read back the
    /// visible triangle of every pixel (`MeshFrame::visible`): off by
    /// default, so plain renders and their timings do not pay for it;
    /// `compare::compare_mesh` turns it on for its renders. The CPU oracle
    /// always reports it.
    pub fn report_visibility(&mut self, on: bool) {
        self.visibility = on;
    }

    /// See [`Renderer::report_visibility`].
    pub fn reports_visibility(&self) -> bool {
        self.visibility
    }

    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Only to test that truncated compute work is detected: the loop
    /// budget that sizes 2D work items (`constants::LOOP_BUDGET` by default)
    /// and the passes of the completion sentinel (2 by default) of every
    /// compute raster pass. Too large a budget or sentinel makes renders
    /// fail with `GpuError::Incomplete`.
    #[doc(hidden)]
    pub fn set_compute_limits_for_tests(&mut self, loop_budget: u64, sentinel_passes: u32) {
        let parts = self.parts.as_mut().expect("parts live until drop");
        parts.compute.loop_budget = loop_budget;
        parts.compute.sentinel_passes = sentinel_passes;
        parts.compute_mesh.sentinel_passes = sentinel_passes;
    }

    /// How many shader variants (shader, defines) have been compiled so far:
    /// each effect set is compiled once and then served from the cache.
    pub fn compiled_variants(&self) -> usize {
        self.parts
            .as_ref()
            .map_or(0, |p| p.compiler.cached_variants())
    }

    /// Renders `scene` with `kind`. `lines_as` draws every line with one
    /// algorithm instead of its own (the graphics path always uses Bresenham).
    pub fn render(
        &mut self,
        kind: RasterKind,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Frame> {
        if kind == RasterKind::Cpu {
            return Ok(cpu_frame(scene, lines_as));
        }
        let gpu = &self.gpu;
        let parts = self.parts.as_mut().expect("parts live until drop");
        let target = ensure_target(gpu, &mut parts.target, scene.width, scene.height)?;
        match kind {
            RasterKind::Compute => parts.compute.render(
                gpu,
                &mut parts.submitter,
                &mut parts.timer,
                target,
                scene,
                lines_as,
            ),
            RasterKind::Graphics => {
                parts
                    .graphics
                    .render(gpu, &mut parts.submitter, &mut parts.timer, target, scene)
            }
            RasterKind::Cpu => unreachable!("handled above"),
        }
    }
}

impl Renderer {
    /// Renders a 3D scene with `kind`: the geometry stage on the host, then
    /// the strategy's visibility and shading (or, for a wireframe scene, its
    /// 2D line rasterizer).
    pub fn render_mesh(
        &mut self,
        kind: RasterKind,
        scene: &Scene3D,
        variant: Variant,
    ) -> GpuResult<MeshFrame> {
        if kind == RasterKind::Cpu {
            return Ok(cpu_mesh(scene, variant));
        }
        let effects = variant.effects(scene);
        if let Some(algorithm) = scene.wireframe {
            let (lines, geometry_ms) = timed(|| stage::wireframe(scene, algorithm));
            let frame = self.render(kind, &lines, None)?;
            return Ok(MeshFrame::wireframe(frame, geometry_ms, effects, &lines));
        }
        let (geometry, geometry_ms) = timed(|| stage::run(scene));
        let (mut frame, visible) = {
            let gpu = &self.gpu;
            let parts = self.parts.as_mut().expect("parts live until drop");
            let target = ensure_target(gpu, &mut parts.target, scene.width, scene.height)?;
            if self.visibility {
                target.ensure_id_readback(gpu)?;
            }
            let target = &*target;
            let job = MeshJob {
                gpu,
                compiler: &mut parts.compiler,
                submitter: &mut parts.submitter,
                timer: &mut parts.timer,
                target,
                scene,
                triangles: &geometry.triangles,
                effects,
                ids: self.visibility,
            };
            let frame = match kind {
                RasterKind::Compute => parts.compute_mesh.render(job)?,
                _ => parts.graphics_mesh.render(job)?,
            };
            (frame, self.visibility.then(|| target.read_ids()))
        };
        with_geometry_pass(&mut frame, geometry_ms);
        Ok(MeshFrame {
            frame,
            effects,
            stats: geometry.stats,
            wireframe_lines: None,
            visible,
        })
    }
}

/// A 3D scene on the CPU oracle (f64 lighting, every effect); needs no
/// device. `variant` is only reported.
pub fn cpu_mesh(scene: &Scene3D, variant: Variant) -> MeshFrame {
    let effects = variant.effects(scene);
    if let Some(algorithm) = scene.wireframe {
        let (lines, geometry_ms) = timed(|| stage::wireframe(scene, algorithm));
        let frame = cpu_frame(&lines, None);
        return MeshFrame::wireframe(frame, geometry_ms, effects, &lines);
    }
    let (geometry, geometry_ms) = timed(|| stage::run(scene));
    let ((image, visible), ms) = timed(|| cpu::mesh::render(scene, &geometry.triangles));
    let mut frame = Frame::wall_clock(image, ms);
    with_geometry_pass(&mut frame, geometry_ms);
    MeshFrame {
        frame,
        effects,
        stats: geometry.stats,
        wireframe_lines: None,
        visible: Some(visible),
    }
}

impl Variant {
    /// The effects this variant compiles in for `scene`.
    pub fn effects(self, scene: &Scene3D) -> Effects {
        match self {
            Variant::Specialised => Effects::of(scene),
            Variant::AllEffects => Effects::of(scene).all(),
        }
    }
}

impl MeshFrame {
    fn wireframe(mut frame: Frame, geometry_ms: f64, effects: Effects, lines: &Scene2D) -> Self {
        with_geometry_pass(&mut frame, geometry_ms);
        MeshFrame {
            frame,
            effects,
            stats: GeometryStats::default(),
            wireframe_lines: Some(lines.shapes.len()),
            visible: None,
        }
    }
}

/// `f()` and its wall-clock time in milliseconds.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let value = f();
    (value, start.elapsed().as_secs_f64() * 1e3)
}

/// Lists the host's geometry stage first; being wall clock, it is not added
/// to the frame's GPU total.
fn with_geometry_pass(frame: &mut Frame, ms: f64) {
    frame.passes.insert(
        0,
        PassTime {
            pass: "geometry (cpu)".into(),
            ms,
        },
    );
}

/// The target, remade only when the size changes.
fn ensure_target<'a>(
    gpu: &Gpu,
    slot: &'a mut Option<Target>,
    width: u32,
    height: u32,
) -> GpuResult<&'a mut Target> {
    let reuse = matches!(slot, Some(t) if t.width == width && t.height == height);
    if !reuse {
        if let Some(old) = slot.take() {
            gpu.wait_idle()?;
            old.destroy(gpu);
        }
        *slot = Some(Target::new(gpu, width, height)?);
    }
    Ok(slot.as_mut().expect("just made"))
}

/// The CPU oracle, timed by wall clock; needs no device.
pub fn cpu_frame(scene: &Scene2D, lines_as: Option<LineAlgorithm>) -> Frame {
    let (image, ms) = timed(|| cpu::render(with_lines_as(scene, lines_as).as_ref()));
    Frame::wall_clock(image, ms)
}

fn with_lines_as(
    scene: &Scene2D,
    lines_as: Option<LineAlgorithm>,
) -> std::borrow::Cow<'_, Scene2D> {
    match lines_as {
        None => std::borrow::Cow::Borrowed(scene),
        Some(algorithm) => {
            let mut s = scene.clone();
            for shape in &mut s.shapes {
                if let crate::scene::Shape::Line(l) = shape {
                    l.algorithm = algorithm;
                }
            }
            std::borrow::Cow::Owned(s)
        }
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.gpu.wait_idle();
        if let Some(p) = self.parts.take() {
            if let Some(t) = p.target {
                t.destroy(&self.gpu);
            }
            p.graphics_mesh.destroy(&self.gpu);
            p.compute_mesh.destroy(&self.gpu);
            p.graphics.destroy(&self.gpu);
            p.compute.destroy(&self.gpu);
            p.timer.destroy(&self.gpu);
            p.submitter.destroy(&self.gpu);
        }
        // `gpu` drops after this, destroying the device last.
    }
}
