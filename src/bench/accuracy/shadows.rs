//! The shadow-map knob: map resolution and PCF against the oracle's f64
//! shadow rays, in pixels whose lit/shadowed state differs.
//!
//! The scene: a box floating over a floor under one light of each type
//! (as `tests/shadows.rs`). A path's state per pixel comes from its render
//! against the same scene with the light unshadowed and without the light
//! (`shadow::oracle::classify`); `shadow::oracle::misclassified` compares
//! it with the rays, splitting the differences into those inside the band
//! at the shadow's edge (whose width follows from the map's texel size)
//! and outside it (errors; none are expected at any setting). The time is
//! the frame's GPU time with its maps freshly rendered (the "shadow maps"
//! pass included), one frame per setting.

use super::scenes::parse_3d;
use super::{Collector, Plan, Row, DEVICE_STRATEGIES};
use crate::gpu::GpuResult;
use crate::render::{Renderer, Variant};
use crate::scene::space::Scene3D;
use crate::shadow::oracle::{classify, misclassified, without_light, without_shadows};

/// The light types, as `[[lights]]` bodies without the shadow keys.
pub const LIGHTS: [(&str, &str); 3] = [
    (
        "directional",
        "type = \"directional\"\ndirection = [-0.35, -1.0, -0.25]\nintensity = [0.8, 0.8, 0.8]",
    ),
    (
        "spot",
        "type = \"spot\"\nposition = [0.8, 3.2, 0.6]\ndirection = [-0.25, -1.0, -0.2]\ncutoff = 40\nintensity = [0.9, 0.9, 0.9]",
    ),
    (
        "point",
        "type = \"point\"\nposition = [0.7, 2.8, 0.5]\nintensity = [0.9, 0.9, 0.9]",
    ),
];

/// Where a light shows: lit and unlit differ by this much (sum of the
/// 8-bit channels).
pub const VISIBLE: i32 = 24;

/// A 0.8 box over a 4 x 4 floor, `size` pixels square, lit by `light`
/// with shadow maps of `map` texels and PCF `pcf`.
pub fn box_over_floor(size: u32, light: &str, map: u32, pcf: u32) -> GpuResult<Scene3D> {
    let text = format!(
        r#"
width = {size}
height = {size}
background = [0, 0, 0, 255]
shading = "phong"
ambient = [0.1, 0.1, 0.1]

[camera]
type = "look-at"
projection = "perspective"
eye = [0.5, 4.0, 3.5]
center = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
window = [-0.6, -0.6, 0.6, 0.6]
near = 1.0
far = 20.0

[[lights]]
{light}
shadows = true
shadow_map = {map}
pcf = {pcf}

[materials.white]
ka = [0.5, 0.5, 0.5]
kd = [0.8, 0.8, 0.8]

[[objects]]
material = "white"
mesh = {{ type = "box", size = [4.0, 0.2, 4.0] }}
transforms = [{{ translate = [0.0, -0.1, 0.0] }}]

[[objects]]
material = "white"
mesh = {{ type = "box", size = [0.8, 0.8, 0.8] }}
transforms = [{{ rotate = 20, axis = [0.0, 1.0, 0.0], through = [0.0, 0.0, 0.0] }}, {{ translate = [0.1, 1.0, 0.0] }}]
"#
    );
    parse_3d(&text, "box over floor")
}

/// Map sizes and PCF widths of the plan.
fn settings(plan: &Plan) -> (Vec<u32>, Vec<u32>) {
    if plan.runs <= 1 {
        (vec![32, 128], vec![1, 3])
    } else {
        (vec![32, 64, 128, 256, 512], vec![1, 3, 5])
    }
}

pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let size = plan.mesh_size.max(32);
    let (maps, pcfs) = settings(plan);
    c.note(
        "shadows: the frame's GPU time includes rendering its maps (they are cached between frames otherwise); the oracle's shadow rays take wall-clock time on the host".into(),
    );
    for (name, light) in LIGHTS {
        for &map in &maps {
            for &pcf in &pcfs {
                let scene = box_over_floor(size, light, map, pcf)?;
                for strategy in DEVICE_STRATEGIES {
                    let Some(frame) = c.measured(
                        renderer.render_mesh(strategy, &scene, Variant::Specialised),
                        || format!("shadows {name} {map} pcf {pcf} on {strategy}"),
                    )?
                    else {
                        continue;
                    };
                    let lit = renderer.render_mesh(
                        strategy,
                        &without_shadows(&scene, 0),
                        Variant::Specialised,
                    )?;
                    let dark = renderer.render_mesh(
                        strategy,
                        &without_light(&scene, 0),
                        Variant::Specialised,
                    )?;
                    let states = classify(
                        &frame.frame.image,
                        &lit.frame.image,
                        &dark.frame.image,
                        VISIBLE,
                    );
                    let m = misclassified(&scene, 0, &states);
                    let maps_ms = frame
                        .frame
                        .passes
                        .iter()
                        .find(|p| p.pass == "shadow maps")
                        .map_or(0.0, |p| p.ms);
                    c.row(Row {
                        knob: "shadows",
                        scene: name.into(),
                        setting: format!("map {map}, pcf {pcf}"),
                        strategy: strategy.into(),
                        clock: "GPU timestamps",
                        time_ms: Some(frame.frame.total_ms),
                        error_metric: "pixels whose lit/shadowed state differs from the f64 shadow rays / pixels where the light shows",
                        error: (m.in_band + m.outside_band) as f64 / m.compared.max(1) as f64,
                        metrics: vec![
                            ("map", f64::from(map)),
                            ("pcf", f64::from(pcf)),
                            ("compared_px", m.compared as f64),
                            ("in_band_px", m.in_band as f64),
                            ("outside_band_px", m.outside_band as f64),
                            ("maps_ms", maps_ms),
                        ],
                    });
                }
            }
        }
        c.tick(&format!("shadows {name}"));
    }
    Ok(())
}
