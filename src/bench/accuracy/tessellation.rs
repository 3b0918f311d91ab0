//! The tessellation knob: sphere and torus meshes at several segment
//! counts against the analytic surface.
//!
//! Both are seen through a parallel camera, so their exact projected areas
//! are closed forms: a sphere of radius r covers pi r², and a torus seen
//! along its axis the annulus between R - r and R + r, 4 pi R r. Per
//! setting: the pixels covered (pixel centres inside the drawn mesh: every
//! strategy's coverage is the oracle's), the area of the mesh's drawn
//! triangles (the same silhouette without the pixel sampling), and the
//! angle between the normal the shading interpolates at each covered pixel
//! and the analytic normal where that pixel's ray meets the analytic
//! surface (and the same for the face normal flat shading uses); pixels
//! the mesh covers and the surface does not are left to the area figures.

use glam::DVec3;

use super::scenes::parse_3d;
use super::shading::{hit_sphere, pixel_ray};
use super::{Collector, Plan, Row, DEVICE_STRATEGIES};
use crate::bench::time_job;
use crate::constants::FIXED_ONE;
use crate::geom::stage::{self, ScreenTriangle};
use crate::gpu::GpuResult;
use crate::raster::cpu::mesh::{render, weights};
use crate::raster::strategy::{Job, MeshJob};
use crate::render::{Renderer, Variant};
use crate::scene::space::Scene3D;

/// The analytic surfaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    Sphere {
        radius: f64,
    },
    /// About the y axis.
    Torus {
        major: f64,
        minor: f64,
    },
}

impl Surface {
    pub fn name(self) -> &'static str {
        match self {
            Surface::Sphere { .. } => "sphere",
            Surface::Torus { .. } => "torus",
        }
    }

    /// The outward unit normal at the surface point nearest `p` (world
    /// space: the surface is centred at the origin).
    pub fn normal_near(self, p: DVec3) -> DVec3 {
        match self {
            Surface::Sphere { .. } => p.normalize_or_zero(),
            Surface::Torus { major, .. } => {
                let ring = DVec3::new(p.x, 0.0, p.z).normalize_or_zero() * major;
                (p - ring).normalize_or_zero()
            }
        }
    }

    /// Where the ray `o + t d` (t >= 0) first meets the surface. The torus
    /// is only ever seen along its axis here, where that is a closed form:
    /// `d` must be parallel to y.
    pub fn hit(self, o: DVec3, d: DVec3) -> Option<DVec3> {
        match self {
            Surface::Sphere { radius } => hit_sphere(o, d, DVec3::ZERO, radius).map(|t| o + t * d),
            Surface::Torus { major, minor } => {
                debug_assert!(d.x.abs() + d.z.abs() <= 1e-9 * d.y.abs(), "{d}");
                let off = DVec3::new(o.x, 0.0, o.z).length() - major;
                let h2 = minor * minor - off * off;
                if h2 < 0.0 || d.y == 0.0 {
                    return None;
                }
                // The nearer of the two heights along the ray.
                let y = if d.y < 0.0 { h2.sqrt() } else { -h2.sqrt() };
                let t = (y - o.y) / d.y;
                (t >= 0.0).then(|| DVec3::new(o.x, y, o.z))
            }
        }
    }

    /// The projected area in world units² seen by this module's cameras.
    pub fn projected_area(self) -> f64 {
        match self {
            Surface::Sphere { radius } => std::f64::consts::PI * radius * radius,
            Surface::Torus { major, minor } => 4.0 * std::f64::consts::PI * major * minor,
        }
    }

    /// Half the side of the square window that frames it.
    fn half_window(self) -> f64 {
        match self {
            Surface::Sphere { radius } => 1.25 * radius,
            Surface::Torus { major, minor } => 1.1 * (major + minor),
        }
    }
}

/// The surface at `segments` (rings or sides: half as many, at least 3)
/// through a parallel camera: the sphere from an oblique direction, the
/// torus along its axis.
pub fn scene(surface: Surface, segments: u32, size: u32) -> GpuResult<Scene3D> {
    let half = (segments / 2).max(3);
    let (mesh, eye, up) = match surface {
        Surface::Sphere { radius } => (
            format!("{{ type = \"sphere\", radius = {radius:?}, segments = {segments}, rings = {half} }}"),
            "[2.0, 3.0, 4.5]",
            "[0.0, 1.0, 0.0]",
        ),
        Surface::Torus { major, minor } => (
            format!("{{ type = \"torus\", major = {major:?}, minor = {minor:?}, segments = {segments}, sides = {half} }}"),
            "[0.0, 6.0, 0.0]",
            "[0.0, 0.0, -1.0]",
        ),
    };
    let h = surface.half_window();
    let text = format!(
        r#"
width = {size}
height = {size}
background = [0, 0, 0, 0]
shading = "gouraud"

[camera]
type = "look-at"
projection = "parallel"
eye = {eye}
center = [0.0, 0.0, 0.0]
up = {up}
window = [{lo:?}, {lo:?}, {h:?}, {h:?}]
near = 1.0
far = 20.0

[[lights]]
type = "directional"
direction = [-0.3, -1.0, -0.5]
intensity = [1.0, 1.0, 1.0]

[materials.m]
kd = [0.7, 0.7, 0.7]

[[objects]]
material = "m"
mesh = {mesh}
"#,
        lo = -h
    );
    parse_3d(&text, surface.name())
}

/// The area of a screen triangle, px².
fn area(t: &ScreenTriangle) -> f64 {
    let f = |k: usize| t.v[k].fixed.map(i64::from);
    let (a, b, c) = (f(0), f(1), f(2));
    let twice = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    let one = f64::from(FIXED_ONE);
    (twice as f64).abs() / 2.0 / (one * one)
}

/// What one tessellation gets right and wrong.
#[derive(Clone, Copy, Debug, Default)]
pub struct Fidelity {
    pub covered_px: f64,
    pub analytic_px: f64,
    pub mesh_px: f64,
    pub normal_mean_deg: f64,
    pub normal_max_deg: f64,
    pub face_mean_deg: f64,
    pub triangles: usize,
}

/// Measures `scene` (one object: `surface` at the world origin).
pub fn fidelity(scene: &Scene3D, surface: Surface) -> Fidelity {
    let g = stage::run(scene);
    let (image, winner) = render(scene, &g.triangles);
    let px_per_unit = scene.viewport.width / (2.0 * surface.half_window());
    let mut f = Fidelity {
        analytic_px: surface.projected_area() * px_per_unit * px_per_unit,
        mesh_px: g.triangles.iter().map(area).sum(),
        triangles: g.triangles.len(),
        ..Fidelity::default()
    };
    let (mut sum, mut face_sum, mut n) = (0.0, 0.0, 0usize);
    f.covered_px = winner.iter().filter(|&&w| w != u32::MAX).count() as f64;
    let angle = |a: DVec3, b: DVec3| a.dot(b).clamp(-1.0, 1.0).acos().to_degrees();
    for (i, &w) in winner.iter().enumerate() {
        if w == u32::MAX {
            continue;
        }
        debug_assert_eq!(image.as_raw()[4 * i + 3], 255);
        let (x, y) = (i as u32 % scene.width, i as u32 / scene.width);
        let t = &g.triangles[w as usize];
        let wt = weights(t, x, y);
        let normal = (0..3)
            .map(|k| t.v[k].normal * wt[k])
            .sum::<DVec3>()
            .normalize_or_zero();
        let (o, d) = pixel_ray(scene, x, y);
        let Some(hit) = surface.hit(o, d) else {
            continue;
        };
        let exact = surface.normal_near(hit);
        let a = angle(normal, exact);
        sum += a;
        face_sum += angle(t.face, exact);
        f.normal_max_deg = f.normal_max_deg.max(a);
        n += 1;
    }
    if n > 0 {
        f.normal_mean_deg = sum / n as f64;
        f.face_mean_deg = face_sum / n as f64;
    }
    f
}

/// Every surface at every segment count, timed on the device strategies.
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let surfaces = [
        Surface::Sphere { radius: 1.0 },
        Surface::Torus {
            major: 1.0,
            minor: 0.35,
        },
    ];
    for surface in surfaces {
        for &segments in &plan.segments {
            let scene = scene(surface, segments, plan.mesh_size)?;
            let f = fidelity(&scene, surface);
            let start = std::time::Instant::now();
            let g = stage::run(&scene);
            let geometry_ms = start.elapsed().as_secs_f64() * 1e3;
            let job = Job::Mesh(MeshJob {
                scene: &scene,
                triangles: &g.triangles,
                device_geometry: None,
                effects: Variant::Specialised.effects(&scene),
                ids: false,
            });
            let setting = format!("{segments} segments");
            for s in DEVICE_STRATEGIES {
                let t = time_job(renderer, s, &job, 3 * plan.runs);
                let Some(t) = c.measured(t, || {
                    format!("tessellation {} {setting} on {s}", surface.name())
                })?
                else {
                    continue;
                };
                c.row(Row {
                    knob: "tessellation",
                    scene: surface.name().into(),
                    setting: setting.clone(),
                    strategy: s.into(),
                    clock: t.clock,
                    time_ms: Some(t.median_ms),
                    error_metric:
                        "mean angle between the interpolated and the analytic normal (degrees)",
                    error: f.normal_mean_deg,
                    metrics: vec![
                        ("segments", f64::from(segments)),
                        ("triangles", f.triangles as f64),
                        ("covered_px", f.covered_px),
                        ("analytic_area_px", f.analytic_px),
                        ("mesh_area_px", f.mesh_px),
                        (
                            "area_error_rel",
                            (f.covered_px - f.analytic_px) / f.analytic_px,
                        ),
                        (
                            "mesh_area_error_rel",
                            (f.mesh_px - f.analytic_px) / f.analytic_px,
                        ),
                        ("normal_max_deg", f.normal_max_deg),
                        ("face_normal_mean_deg", f.face_mean_deg),
                        ("host_geometry_ms", geometry_ms),
                    ],
                });
            }
            c.tick(&format!("tessellation {} {segments}", surface.name()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finer_meshes_come_closer_to_the_analytic_surface() {
        let torus = Surface::Torus {
            major: 1.0,
            minor: 0.35,
        };
        for surface in [Surface::Sphere { radius: 1.0 }, torus] {
            let coarse = fidelity(&scene(surface, 8, 48).unwrap(), surface);
            let fine = fidelity(&scene(surface, 64, 48).unwrap(), surface);
            let err = |f: &Fidelity| ((f.mesh_px - f.analytic_px) / f.analytic_px).abs();
            assert!(
                err(&fine) < err(&coarse),
                "{surface:?}: {coarse:?} {fine:?}"
            );
            assert!(err(&fine) < 0.01, "{surface:?}: {fine:?}");
            assert!(fine.face_mean_deg < coarse.face_mean_deg, "{surface:?}");
            assert!(fine.normal_mean_deg < coarse.normal_mean_deg, "{surface:?}");
        }
    }

    #[test]
    fn the_torus_normal_points_away_from_its_ring() {
        let t = Surface::Torus {
            major: 1.0,
            minor: 0.25,
        };
        let n = t.normal_near(DVec3::new(1.25, 0.0, 0.0));
        assert!((n - DVec3::X).length() < 1e-12);
        let n = t.normal_near(DVec3::new(0.0, 0.25, -1.0));
        assert!((n - DVec3::Y).length() < 1e-12);
        // A ray down the axis direction meets the tube's top, or misses.
        let down = DVec3::new(0.0, -1.0, 0.0);
        let hit = t.hit(DVec3::new(1.0, 5.0, 0.0), down).unwrap();
        assert!((hit - DVec3::new(1.0, 0.25, 0.0)).length() < 1e-12);
        assert_eq!(t.hit(DVec3::new(0.5, 5.0, 0.0), down), None);
    }
}
