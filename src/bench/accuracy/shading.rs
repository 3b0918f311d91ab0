//! The shading knob: flat, Gouraud and Phong against per-pixel f64
//! lighting of the analytic surface.
//!
//! The scene is a tessellated sphere under a point and a directional light
//! with a specular highlight. The truth of a pixel casts the ray through
//! its centre at the exact sphere and lights the hit point with the exact
//! normal, in f64, with the oracle's model (`shade::model`); so the error
//! holds both what the interpolation loses and what the tessellation does
//! (the knob is swept at two segment counts to tell them apart), and, on
//! the device strategies, their f32 arithmetic (the CPU oracle's row has
//! none). Only pixels both the mesh and the sphere cover are compared;
//! the silhouette's difference is counted apart.

use glam::{DMat4, DVec3, DVec4};

use super::metrics::{edges_by_neighbours, image_error, values_of, Values};
use super::scenes::parse_3d;
use super::{Collector, Plan, Row, DEVICE_STRATEGIES};
use crate::bench::time_job;
use crate::geom::stage;
use crate::gpu::GpuResult;
use crate::raster::strategy::{Job, MeshJob};
use crate::render::{Renderer, Variant};
use crate::scene::space::{Scene3D, ShadingModel};
use crate::shade::model::light_point;

/// The world-space ray through the centre of pixel (x, y): origin on the
/// front plane and direction toward the back plane (unnormalised).
pub fn pixel_ray(scene: &Scene3D, x: u32, y: u32) -> (DVec3, DVec3) {
    let inv: DMat4 = scene.camera.clip_from_world().inverse();
    let vp = scene.viewport;
    let fx = f64::from(x) + 0.5;
    let fy = f64::from(y) + 0.5;
    let ndc_x = 2.0 * (fx - vp.x) / vp.width - 1.0;
    let ndc_y = 1.0 - 2.0 * (fy - vp.y) / vp.height;
    // Reversed Z: the front plane is at depth 1, the back plane at 0.
    let at = |z: f64| {
        let p = inv * DVec4::new(ndc_x, ndc_y, z, 1.0);
        p.truncate() / p.w
    };
    let (front, back) = (at(1.0), at(0.0));
    (front, back - front)
}

/// The nearest t >= 0 where `o + t d` meets the sphere, if it does.
pub fn hit_sphere(o: DVec3, d: DVec3, centre: DVec3, radius: f64) -> Option<f64> {
    let oc = o - centre;
    let a = d.dot(d);
    let b = oc.dot(d);
    let c = oc.dot(oc) - radius * radius;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    [(-b - s) / a, (-b + s) / a].into_iter().find(|&t| t >= 0.0)
}

/// The sphere scene: a unit sphere of `segments` x `segments / 2` at the
/// origin, `shading` as given, on a transparent background.
pub fn sphere_scene(size: u32, segments: u32, shading: ShadingModel) -> GpuResult<Scene3D> {
    let model = match shading {
        ShadingModel::Flat => "flat",
        ShadingModel::Gouraud => "gouraud",
        ShadingModel::Phong => "phong",
    };
    let text = format!(
        r#"
width = {size}
height = {size}
background = [0, 0, 0, 0]
shading = "{model}"
ambient = [0.1, 0.1, 0.1]

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, 6.0]
center = [0.0, 0.0, 0.0]
window = [-0.5, -0.5, 0.5, 0.5]
near = 2.5
far = 20.0

[[lights]]
type = "point"
position = [3.0, 4.0, 5.0]
intensity = [0.9, 0.9, 0.9]

[[lights]]
type = "directional"
direction = [-0.3, -0.2, -1.0]
intensity = [0.3, 0.3, 0.3]

[materials.m]
ka = [0.3, 0.3, 0.3]
kd = [0.7, 0.45, 0.3]
ks = [0.6, 0.6, 0.6]
ns = 40

[[objects]]
material = "m"
mesh = {{ type = "sphere", radius = 1.0, segments = {segments}, rings = {rings} }}
"#,
        rings = (segments / 2).max(2)
    );
    parse_3d(&text, "shading sphere")
}

/// Per pixel: the exact lit colour (0..=255, alpha 255) where the pixel's
/// ray meets the unit sphere at the origin, or None.
pub fn analytic_truth(scene: &Scene3D) -> Vec<Option<[f64; 4]>> {
    let mut out = Vec::with_capacity((scene.width * scene.height) as usize);
    for y in 0..scene.height {
        for x in 0..scene.width {
            let (o, d) = pixel_ray(scene, x, y);
            out.push(hit_sphere(o, d, DVec3::ZERO, 1.0).map(|t| {
                let p = o + t * d;
                let n = p.normalize();
                let c = light_point(scene, p, n, n, 0).clamp(DVec3::ZERO, DVec3::ONE) * 255.0;
                [c.x, c.y, c.z, 255.0]
            }));
        }
    }
    out
}

/// Every shading model at every segment count of the plan, on the device
/// strategies and the CPU oracle.
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    for &segments in &plan.shading_segments {
        let scene_name = format!("sphere {segments}x{}", segments / 2);
        for shading in [
            ShadingModel::Flat,
            ShadingModel::Gouraud,
            ShadingModel::Phong,
        ] {
            let scene = sphere_scene(plan.mesh_size, segments, shading)?;
            let truth = analytic_truth(&scene);
            let covered: Vec<bool> = truth.iter().map(Option::is_some).collect();
            let truth_values: Values = truth.iter().map(|t| t.unwrap_or([0.0; 4])).collect();
            let coverage: Values = covered
                .iter()
                .map(|&c| [f64::from(u8::from(c)); 4])
                .collect();
            let edges = edges_by_neighbours(&coverage, scene.width, scene.height);
            let g = stage::run(&scene);
            let setting = format!("{shading:?}").to_lowercase();
            for s in DEVICE_STRATEGIES.iter().copied().chain(["cpu"]) {
                let drawn = renderer.render_mesh(s, &scene, Variant::Specialised);
                let Some(m) = c.measured(drawn, || format!("shading {setting} on {s}"))? else {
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
                let Some(t) = c.measured(t, || format!("shading {setting} on {s}"))? else {
                    continue;
                };
                let image = values_of(&m.frame.image);
                let both: Vec<bool> = image
                    .iter()
                    .zip(&covered)
                    .map(|(p, &c)| c && p[3] == 255.0)
                    .collect();
                let mismatch = image
                    .iter()
                    .zip(&covered)
                    .filter(|(p, &c)| c != (p[3] == 255.0))
                    .count();
                let e = image_error(&image, &truth_values, &edges, Some(&both));
                let mut metrics = vec![
                    ("coverage_mismatch_px", mismatch as f64),
                    ("triangles", g.triangles.len() as f64),
                ];
                metrics.extend(e.metrics());
                c.row(Row {
                    knob: "shading",
                    scene: scene_name.clone(),
                    setting: setting.clone(),
                    strategy: s.into(),
                    clock: t.clock,
                    time_ms: Some(t.median_ms),
                    error_metric: "RMSE over covered pixels vs f64 lighting of the exact sphere, mean of R, G, B (0..255)",
                    error: e.headline(),
                    metrics,
                });
            }
        }
        c.tick(&format!("shading {scene_name}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_ray_meets_the_sphere_facing_the_eye() {
        let s = sphere_scene(16, 12, ShadingModel::Phong).unwrap();
        let (o, d) = pixel_ray(&s, 8, 8);
        let t = hit_sphere(o, d, DVec3::ZERO, 1.0).unwrap();
        let p = o + t * d;
        // Pixel 8's centre is half a pixel right of and below the axis.
        assert!((p.length() - 1.0).abs() < 1e-12);
        assert!(p.z > 0.99, "{p}");
        // A corner ray misses it.
        let (o, d) = pixel_ray(&s, 0, 0);
        assert_eq!(hit_sphere(o, d, DVec3::ZERO, 1.0), None);
    }
}
