//! The texture-filtering knob: nearest, bilinear, and each with trilinear
//! mipmaps, against a supersampled f64 reference, on a steep textured
//! plane.
//!
//! The plane (y = 0, seen from 0.5 above it at a grazing angle) carries a
//! fine checkerboard repeated along its depth, so the far rows squeeze many
//! texels into a pixel: what mipmaps are for. The scene is lit by the
//! ambient term alone with Ka = 1, so a pixel's colour is the filtered
//! texture. The reference of a pixel casts S x S rays through it (S = 16,
//! 4 in the quick plan), reads the texture bilinearly at each hit in f64
//! and averages: the box-filtered image of the continuous texture. Only
//! pixels both the mesh and every reference ray cover are compared.

use std::sync::Arc;

use glam::{DMat4, DVec2, DVec3, DVec4};

use super::metrics::{edges_by_neighbours, image_error, values_of, Values};
use super::scenes::parse_3d;
use super::{Collector, Plan, Row, DEVICE_STRATEGIES};
use crate::bench::time_job;
use crate::geom::stage;
use crate::gpu::GpuResult;
use crate::raster::strategy::{Job, MeshJob};
use crate::render::{Renderer, Variant};
use crate::scene::mesh::{Mesh, MeshTriangle};
use crate::scene::space::Scene3D;
use crate::scene::texture::{Filter, MaterialTexture, Texture};
use crate::shade::texture::sample_level;

/// The plane: x in [-1, 1], z in [Z_FAR, Z_NEAR], u = (x + 1) / 2 and
/// v = REPEAT (Z_NEAR - z) / (Z_NEAR - Z_FAR).
const Z_NEAR: f64 = 1.0;
const Z_FAR: f64 = -12.0;
const REPEAT: f64 = 8.0;

/// The settings: (name, filter, mipmaps).
pub const SETTINGS: [(&str, Filter, bool); 4] = [
    ("nearest", Filter::Nearest, false),
    ("bilinear", Filter::Bilinear, false),
    ("nearest+mipmaps", Filter::Nearest, true),
    ("trilinear", Filter::Bilinear, true),
];

fn plane_uv(x: f64, z: f64) -> DVec2 {
    DVec2::new((x + 1.0) / 2.0, REPEAT * (Z_NEAR - z) / (Z_NEAR - Z_FAR))
}

/// A 64 x 64 checkerboard of 2 x 2-texel squares, warm and cool.
pub fn checker() -> Texture {
    let texels = (0..64 * 64)
        .map(|k: u32| {
            if ((k % 64) / 2 + (k / 64) / 2).is_multiple_of(2) {
                [240, 200, 60, 255]
            } else {
                [30, 60, 160, 255]
            }
        })
        .collect();
    Texture::from_rgba("checker", 64, 64, texels)
}

fn plane() -> Mesh {
    let corners = [(-1.0, Z_NEAR), (1.0, Z_NEAR), (1.0, Z_FAR), (-1.0, Z_FAR)];
    let uv: Vec<DVec2> = corners.iter().map(|&(x, z)| plane_uv(x, z)).collect();
    let tri = |p: [u32; 3]| MeshTriangle {
        positions: p,
        normals: [0; 3],
        material: 0,
    };
    Mesh {
        positions: corners
            .iter()
            .map(|&(x, z)| DVec3::new(x, 0.0, z))
            .collect(),
        normals: vec![DVec3::Y],
        triangles: vec![tri([0, 1, 2]), tri([0, 2, 3])],
        uvs: vec![[uv[0], uv[1], uv[2]], [uv[0], uv[2], uv[3]]],
    }
}

/// The steep plane with the checker sampled as `filter`, `mipmaps` say.
pub fn plane_scene(size: u32, filter: Filter, mipmaps: bool) -> GpuResult<Scene3D> {
    let text = format!(
        r#"
width = {size}
height = {size}
background = [0, 0, 0, 0]
ambient = [1.0, 1.0, 1.0]
culling = "none"
[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.5, 2.0]
center = [0.0, 0.0, -3.0]
window = [-0.5, -0.5, 0.5, 0.5]
near = 1.2
far = 30.0
[materials.m]
ka = [1.0, 1.0, 1.0]
kd = [0.0, 0.0, 0.0]
[[objects]]
material = "m"
mesh = {{ type = "box" }}
"#
    );
    let mut scene = parse_3d(&text, "textured plane")?;
    scene.objects[0].mesh = plane();
    scene.objects[0].transform = DMat4::IDENTITY;
    scene.textures = vec![Arc::new(checker())];
    scene.materials[0].texture = Some(MaterialTexture {
        texture: 0,
        filter,
        mipmaps,
    });
    Ok(scene)
}

/// Where the ray through framebuffer point (fx, fy) meets the plane, as uv.
fn ray_uv(scene: &Scene3D, inv: &DMat4, fx: f64, fy: f64) -> Option<DVec2> {
    let vp = scene.viewport;
    let ndc = DVec2::new(
        2.0 * (fx - vp.x) / vp.width - 1.0,
        1.0 - 2.0 * (fy - vp.y) / vp.height,
    );
    let at = |z: f64| {
        let p = *inv * DVec4::new(ndc.x, ndc.y, z, 1.0);
        p.truncate() / p.w
    };
    let (a, b) = (at(1.0), at(0.0));
    let t = a.y / (a.y - b.y);
    let p = a + (b - a) * t;
    (t > 0.0 && p.x.abs() < 1.0 && p.z > Z_FAR && p.z < Z_NEAR).then(|| plane_uv(p.x, p.z))
}

/// Per pixel: the mean of `n` x `n` rays' bilinear texture reads (0..=255),
/// or None where a ray misses the plane.
pub fn reference(scene: &Scene3D, n: u32) -> Vec<Option<[f64; 4]>> {
    let inv = scene.camera.clip_from_world().inverse();
    let level = &checker().levels[0];
    let mut out = Vec::with_capacity((scene.width * scene.height) as usize);
    for y in 0..scene.height {
        for x in 0..scene.width {
            let mut sum = DVec3::ZERO;
            let mut all = true;
            for j in 0..n {
                for i in 0..n {
                    let fx = f64::from(x) + (f64::from(i) + 0.5) / f64::from(n);
                    let fy = f64::from(y) + (f64::from(j) + 0.5) / f64::from(n);
                    match ray_uv(scene, &inv, fx, fy) {
                        Some(uv) => sum += sample_level(level, uv, Filter::Bilinear),
                        None => all = false,
                    }
                }
            }
            let c = sum / f64::from(n * n) * 255.0;
            out.push(all.then_some([c.x, c.y, c.z, 255.0]));
        }
    }
    out
}

/// Every setting on the device strategies and the CPU oracle.
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let rays = if c.report.quick { 4 } else { 16 };
    let truth = reference(&plane_scene(plan.mesh_size, Filter::Nearest, false)?, rays);
    let covered: Vec<bool> = truth.iter().map(Option::is_some).collect();
    let truth_values: Values = truth.iter().map(|t| t.unwrap_or([0.0; 4])).collect();
    let coverage: Values = covered
        .iter()
        .map(|&c| [f64::from(u8::from(c)); 4])
        .collect();
    let edges = edges_by_neighbours(&coverage, plan.mesh_size, plan.mesh_size);
    c.note(format!(
        "textures: the reference averages {rays}x{rays} rays per pixel, each reading the texture bilinearly in f64"
    ));
    for (setting, filter, mipmaps) in SETTINGS {
        let scene = plane_scene(plan.mesh_size, filter, mipmaps)?;
        let g = stage::run(&scene);
        for s in DEVICE_STRATEGIES.iter().copied().chain(["cpu"]) {
            let what = || format!("textures {setting} on {s}");
            let drawn = renderer.render_mesh(s, &scene, Variant::Specialised);
            let Some(m) = c.measured(drawn, what)? else {
                continue;
            };
            let job = Job::Mesh(MeshJob {
                scene: &scene,
                triangles: &g.triangles,
                device_geometry: None,
                effects: Variant::Specialised.effects(&scene),
                ids: false,
            });
            let t = time_job(renderer, s, &job, 3 * plan.runs);
            let Some(t) = c.measured(t, what)? else {
                continue;
            };
            let image = values_of(&m.frame.image);
            let both: Vec<bool> = image
                .iter()
                .zip(&covered)
                .map(|(p, &c)| c && p[3] == 255.0)
                .collect();
            let e = image_error(&image, &truth_values, &edges, Some(&both));
            let metrics = e.metrics();
            c.row(Row {
                knob: "textures",
                scene: "steep checker plane".into(),
                setting: setting.into(),
                strategy: s.into(),
                clock: t.clock,
                time_ms: Some(t.median_ms),
                error_metric: "RMSE over covered pixels vs the supersampled f64 texture, mean of R, G, B (0..255)",
                error: e.headline(),
                metrics,
            });
        }
    }
    c.tick("textures");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mipmaps_bring_the_far_rows_closer_to_the_reference() {
        // On the oracle (no device): trilinear beats nearest overall.
        let size = 32;
        let truth = reference(&plane_scene(size, Filter::Nearest, false).unwrap(), 4);
        let error = |filter, mipmaps| {
            let scene = plane_scene(size, filter, mipmaps).unwrap();
            let image = crate::render::cpu_mesh(&scene, Variant::Specialised)
                .frame
                .image;
            let mut sum = 0.0;
            for (p, t) in image.pixels().zip(&truth) {
                if let (Some(t), 255) = (t, p[3]) {
                    sum += (0..3)
                        .map(|k| (f64::from(p[k]) - t[k]).powi(2))
                        .sum::<f64>();
                }
            }
            sum
        };
        let (nearest, trilinear) = (error(Filter::Nearest, false), error(Filter::Bilinear, true));
        assert!(
            trilinear < nearest,
            "trilinear {trilinear}, nearest {nearest}"
        );
    }
}
