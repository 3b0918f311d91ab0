//! The transparency knob: exact depth peeling at a layer bound, against
//! the CPU oracle, which sorts every fragment per pixel in f64.
//!
//! The scene: `n` transparent panes (alternately interpolated and
//! filtered, tinted differently) stacked in depth over an opaque back
//! plate, each shifted so the stack has 1..=n layers across the image
//! (all n in the middle). It
//! is drawn on `compute` and `graphics` with the layer bound at n (exact:
//! the error is f32 against f64 only) and at half of n (pixels past the
//! bound lose their farther layers: the error that costs, with the pixels
//! counted). Time: GPU timestamps of the whole frame. Weighted blended OIT
//! is not implemented, so it has no row.

use super::scenes::parse_3d;
use super::{Collector, Plan, Row, DEVICE_STRATEGIES};
use crate::bench::time_job;
use crate::geom::stage;
use crate::gpu::GpuResult;
use crate::raster::strategy::{Job, MeshJob};
use crate::render::{cpu_mesh, Renderer, Variant};
use crate::scene::space::Scene3D;

/// `n` panes over a back plate, resolved with at most `bound` layers.
pub fn panes(size: u32, n: u32, bound: u32) -> GpuResult<Scene3D> {
    let mut text = format!(
        r#"
width = {size}
height = {size}
background = [30, 30, 40]
ambient = [0.4, 0.4, 0.4]
transparency_layers = {bound}

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, 6.0]
center = [0.0, 0.0, 0.0]
window = [-0.8, -0.8, 0.8, 0.8]
near = 2.0
far = 20.0

[[lights]]
type = "directional"
direction = [-0.3, -0.4, -1.0]
intensity = [0.7, 0.7, 0.7]

[materials.back]
kd = [0.7, 0.7, 0.6]

[[objects]]
material = "back"
mesh = {{ type = "box", size = [6.0, 6.0, 0.1] }}
transforms = [{{ translate = [0.0, 0.0, -2.0] }}]
"#
    );
    for k in 0..n {
        let f = f64::from(k) / f64::from(n.max(2) - 1);
        let (form, extra) = if k % 2 == 0 {
            ("interpolated", String::new())
        } else {
            (
                "filtered",
                format!("ot = [{:.3}, {:.3}, 0.6]\n", 1.0 - 0.5 * f, 0.4 + 0.5 * f),
            )
        };
        // Shifted by less than their width, so the middle has all n.
        let shift = -0.6 + 1.2 * f;
        text.push_str(&format!(
            r#"
[materials.pane{k}]
ka = [{r:.3}, 0.2, {b:.3}]
kd = [{r:.3}, 0.3, {b:.3}]
ks = [0.4, 0.4, 0.4]
ns = 20
kt = 0.6
transparency = "{form}"
{extra}
[[objects]]
material = "pane{k}"
mesh = {{ type = "box", size = [2.0, 2.0, 0.02] }}
transforms = [{{ rotate_y = 15 }}, {{ translate = [{shift:.3}, {sy:.3}, {z:.3}] }}]
"#,
            r = 0.2 + 0.6 * f,
            b = 0.8 - 0.6 * f,
            sy = 0.3 * shift,
            z = -1.5 + 3.0 * f,
        ));
    }
    parse_3d(&text, "transparent panes")
}

/// Every pane count of the plan at both bounds, on both device paths.
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    for &n in &plan.transparency_panes {
        for bound in [n, (n / 2).max(1)] {
            let scene = panes(plan.mesh_size, n, bound)?;
            let oracle = cpu_mesh(&scene, Variant::Specialised).frame.image;
            let g = stage::run(&scene);
            let name = format!("{n} panes");
            let setting = if bound == n {
                format!("peel, bound {bound} (exact)")
            } else {
                format!("peel, bound {bound}")
            };
            for s in DEVICE_STRATEGIES {
                let drawn = renderer.render_mesh(s, &scene, Variant::Specialised);
                let Some(m) = c.measured(drawn, || format!("transparency on {s}"))? else {
                    continue;
                };
                let job = Job::Mesh(MeshJob {
                    scene: &scene,
                    triangles: &g.triangles,
                    device_geometry: None,
                    effects: Variant::Specialised.effects(&scene),
                    ids: false,
                });
                let t = time_job(renderer, s, &job, plan.runs);
                let Some(t) = c.measured(t, || format!("transparency on {s}"))? else {
                    continue;
                };
                let (mut max, mut sum, mut differing) = (0u8, 0u64, 0usize);
                for (p, q) in m.frame.image.pixels().zip(oracle.pixels()) {
                    let d = (0..3).map(|k| p[k].abs_diff(q[k])).max().unwrap_or(0);
                    max = max.max(d);
                    sum += u64::from(d);
                    differing += usize::from(d > 0);
                }
                let pixels = (scene.width * scene.height) as f64;
                let layers = m.frame.layers.unwrap_or_default();
                c.row(Row {
                    knob: "transparency",
                    scene: name.clone(),
                    setting: setting.clone(),
                    strategy: s.into(),
                    clock: t.clock,
                    time_ms: Some(t.median_ms),
                    error_metric: "largest channel difference from the f64 oracle (0..255)",
                    error: f64::from(max),
                    metrics: vec![
                        ("panes", f64::from(n)),
                        ("bound", f64::from(bound)),
                        ("mean_diff", sum as f64 / pixels),
                        ("differing_px", differing as f64),
                        ("overflowed_px", layers.overflowed as f64),
                    ],
                });
            }
            c.tick(&format!("transparency {n} panes, bound {bound}"));
        }
    }
    c.note(
        "transparency: weighted blended OIT (McGuire & Bavoil 2013) is not implemented; only exact peeling is measured".into(),
    );
    Ok(())
}
