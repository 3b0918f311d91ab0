//! The depth-mapping knob: standard against reversed Z, in wrong visibility
//! decisions against the f64 oracle.
//!
//! The scene: two parallel, tilted planes near the far plane (near 0.1,
//! far 100, at 63..97), the nearer red, the farther blue, a gap of `g`
//! times their distance apart. The oracle decides every pixel with the
//! exact depth planes through the vertices' f64 depths. The device only
//! has reversed Z (`geom::depth`), so both mappings are also run as a host
//! model of lavapipe's depth arithmetic: each vertex depth rounded to f32
//! (standard Z stores 1 - z), the plane set up and evaluated in f32 as
//! `DepthPlane::lavapipe` and `eval` do it, tested with GREATER (reversed)
//! or LESS (standard), ties to the earlier triangle. The model has no time;
//! the device rows (reversed Z on `compute` and `graphics`, their visible
//! triangle read back) have their GPU time. A decision is wrong where the
//! visible surface is not the oracle's; it is counted over the pixels both
//! planes cover.

use glam::DVec4;

use super::scenes::parse_3d;
use super::{Collector, Plan, Row, DEVICE_STRATEGIES};
use crate::bench::time_job;
use crate::constants::FIXED_ONE;
use crate::geom::depth::{host_fuses, DepthPlane};
use crate::geom::stage::{self, ScreenTriangle};
use crate::gpu::GpuResult;
use crate::raster::cpu::polygon_spans;
use crate::raster::strategy::{Job, MeshJob};
use crate::render::{Renderer, Variant};
use crate::scene::space::Scene3D;
use crate::scene::{FillRule, Polygon};

/// Distance of the planes from the eye.
const DISTANCE: f64 = 80.0;

/// The two planes `gap * DISTANCE` apart.
pub fn planes(size: u32, gap: f64) -> GpuResult<Scene3D> {
    let g = gap * DISTANCE;
    let text = format!(
        r#"
width = {size}
height = {size}
background = [0, 0, 0, 255]
shading = "gouraud"
ambient = [1.0, 1.0, 1.0]

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, 0.0]
center = [0.0, 0.0, -1.0]
window = [-0.05, -0.05, 0.05, 0.05]
near = 0.1
far = 100.0

[materials.red]
ka = [1.0, 0.0, 0.0]
kd = [0.0, 0.0, 0.0]
[materials.blue]
ka = [0.0, 0.0, 1.0]
kd = [0.0, 0.0, 0.0]

[[objects]]
material = "blue"
mesh = {{ type = "box", size = [100.0, 100.0, {thin:?}] }}
transforms = [{{ rotate_z = 7 }}, {{ rotate_x = 20 }}, {{ translate = [0.0, 0.0, {back:?}] }}]

[[objects]]
material = "red"
mesh = {{ type = "box", size = [100.0, 100.0, {thin:?}] }}
transforms = [{{ rotate_z = 11 }}, {{ rotate_x = 20 }}, {{ translate = [0.0, 0.0, {front:?}] }}]
"#,
        thin = g / 100.0,
        back = -DISTANCE - g,
        front = -DISTANCE,
    );
    parse_3d(&text, "depth planes")
}

/// Reversed-Z depth of each vertex of `t` in f64, from its position.
fn depths(scene: &Scene3D, t: &ScreenTriangle) -> [f64; 3] {
    let m = scene.camera.clip_from_relative();
    t.v.map(|v| {
        let c: DVec4 = m * v.world.extend(1.0);
        c.z / c.w
    })
}

/// The exact plane through `fixed` with depths `z`, at pixel (x, y)'s centre.
fn exact(fixed: [[i32; 2]; 3], z: [f64; 3], x: i32, y: i32) -> f64 {
    let one = f64::from(FIXED_ONE);
    let d = |k: usize, a: usize| f64::from(fixed[k][a] - fixed[0][a]) / one;
    let (dx1, dy1, dx2, dy2) = (d(1, 0), d(1, 1), d(2, 0), d(2, 1));
    let det = dx1 * dy2 - dx2 * dy1;
    let (dz1, dz2) = (z[1] - z[0], z[2] - z[0]);
    let a = (dz1 * dy2 - dz2 * dy1) / det;
    let b = (dx1 * dz2 - dx2 * dz1) / det;
    let px = f64::from(x) + 0.5 - f64::from(fixed[0][0]) / one;
    let py = f64::from(y) + 0.5 - f64::from(fixed[0][1]) / one;
    z[0] + a * px + b * py
}

/// Per pixel the visible material under the oracle and under the two f32
/// models, and whether both materials cover it.
pub struct Decisions {
    pub oracle: Vec<u32>,
    pub reversed: Vec<u32>,
    pub standard: Vec<u32>,
    pub contested: Vec<bool>,
}

/// Runs the oracle and both host models on `triangles`.
pub fn decide(scene: &Scene3D, triangles: &[ScreenTriangle]) -> Decisions {
    let n = (scene.width * scene.height) as usize;
    let fused = host_fuses();
    let mut best = [vec![f64::NEG_INFINITY; n], vec![0.0; n], vec![1.0; n]];
    let mut won = [vec![u32::MAX; n], vec![u32::MAX; n], vec![u32::MAX; n]];
    let mut seen: Vec<u32> = vec![u32::MAX; n];
    let mut contested = vec![false; n];
    for t in triangles {
        let fixed = t.v.map(|v| v.fixed);
        let z = depths(scene, t);
        // Reversed Z is what the geometry stage hands the rasterizers.
        let rev = t.plane;
        let Some(std) = DepthPlane::lavapipe(fixed, z.map(|z| (1.0 - z).clamp(0.0, 1.0) as f32))
        else {
            continue;
        };
        let poly = Polygon {
            points: fixed.to_vec(),
            rule: FillRule::NonZero,
            color: [0; 3],
        };
        polygon_spans(&poly, scene.width, scene.height, &mut |y, x0, x1| {
            for x in x0..x1 {
                let i = (y as u32 * scene.width + x as u32) as usize;
                if seen[i] != u32::MAX && seen[i] != t.material {
                    contested[i] = true;
                }
                seen[i] = t.material;
                let e = exact(fixed, z, x, y);
                if e > best[0][i] && e > 0.0 {
                    best[0][i] = e;
                    won[0][i] = t.material;
                }
                let r = f64::from(rev.eval(x as u32, y as u32, fused));
                if r > best[1][i] {
                    best[1][i] = r;
                    won[1][i] = t.material;
                }
                let s = f64::from(std.eval(x as u32, y as u32, fused));
                if s < best[2][i] {
                    best[2][i] = s;
                    won[2][i] = t.material;
                }
            }
        });
    }
    let [oracle, reversed, standard] = won;
    Decisions {
        oracle,
        reversed,
        standard,
        contested,
    }
}

/// Wrong decisions of `chosen` against the oracle, over contested pixels.
fn wrong(d: &Decisions, chosen: &[u32]) -> (usize, usize) {
    let contested = d.contested.iter().filter(|&&c| c).count();
    let wrong = (0..chosen.len())
        .filter(|&i| d.contested[i] && chosen[i] != d.oracle[i])
        .count();
    (wrong, contested)
}

/// Both mappings at every gap of the plan.
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    // Per device strategy: pixels compared with the host model, and how
    // many of them it decided otherwise.
    let mut agreement: Vec<(&str, usize, usize)> = Vec::new();
    for &gap in &plan.depth_gaps {
        let scene = planes(plan.mesh_size, gap)?;
        let g = stage::run(&scene);
        let d = decide(&scene, &g.triangles);
        let name = format!("planes {gap:e} x distance apart");
        let push = |c: &mut Collector, setting: &str, strategy: &str, clock, ms, chosen: &[u32]| {
            let (wrong, contested) = wrong(&d, chosen);
            c.row(Row {
                knob: "depth",
                scene: name.clone(),
                setting: setting.into(),
                strategy: strategy.into(),
                clock,
                time_ms: ms,
                error_metric: "wrong visible surface / pixels both planes cover",
                error: wrong as f64 / contested.max(1) as f64,
                metrics: vec![
                    ("gap_rel", gap),
                    ("wrong_px", wrong as f64),
                    ("contested_px", contested as f64),
                ],
            });
        };
        push(c, "standard Z", "host model (f32)", "", None, &d.standard);
        push(c, "reversed Z", "host model (f32)", "", None, &d.reversed);
        renderer.report_visibility(true);
        for s in DEVICE_STRATEGIES {
            let drawn = renderer.render_mesh(s, &scene, Variant::Specialised);
            let Some(m) = c.measured(drawn, || format!("depth on {s}"))? else {
                continue;
            };
            let chosen: Vec<u32> = match &m.visible {
                Some(v) => v
                    .iter()
                    .map(|&t| g.triangles.get(t as usize).map_or(u32::MAX, |t| t.material))
                    .collect(),
                None => continue,
            };
            let job = Job::Mesh(MeshJob {
                scene: &scene,
                triangles: &g.triangles,
                device_geometry: None,
                effects: Variant::Specialised.effects(&scene),
                ids: false,
            });
            let t = time_job(renderer, s, &job, 3 * plan.runs);
            let Some(t) = c.measured(t, || format!("depth on {s}"))? else {
                continue;
            };
            push(c, "reversed Z", s, t.clock, Some(t.median_ms), &chosen);
            let differ = chosen
                .iter()
                .zip(&d.reversed)
                .filter(|(a, b)| a != b)
                .count();
            match agreement.iter_mut().find(|a| a.0 == s) {
                Some(a) => {
                    a.1 += chosen.len();
                    a.2 += differ;
                }
                None => agreement.push((s, chosen.len(), differ)),
            }
        }
        renderer.report_visibility(false);
        c.tick(&format!("depth {gap:e}"));
    }
    for (s, pixels, differ) in agreement {
        c.note(format!(
            "depth: the host model's reversed-Z visible surface differs from {s}'s at {differ} of {pixels} pixels (all gaps)"
        ));
    }
    Ok(())
}
