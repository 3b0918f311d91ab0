//! The CSG knob: the course's three renderings of a CSG tree compared on
//! the same scenes against the exact ray cast (host `ray::render`, f64,
//! Roth's classification), which the GPU `rays` strategy matches.
//!
//! Each [`Rendering`] is one entry of [`RENDERINGS`]: a strategy, whether
//! the voxel resolution applies to it, and how its per-pixel visible
//! surface and depth are read ([`Probe`]). Per setting it records the
//! pixels whose visible object differs from the exact cast's, the mean and
//! largest depth error (distance along the pixel's ray, scene units) over
//! pixels where both see the same object, the structure's memory, and the
//! frame's GPU time. The scenes give every object its own material, so the
//! rasterizers' visible triangle names its object.

use std::path::Path;

use plotters::prelude::*;

use super::scenes::{parse_3d, scaled};
use super::{median, Collector, Plan, Report, Row};
use crate::bench::report::ReportError;
use crate::geom::stage;
use crate::gpu::{GpuError, GpuResult};
use crate::raster::voxels::{self, March};
use crate::raster::zcsg;
use crate::ray::cast::{primary, MISS};
use crate::ray::render;
use crate::ray::voxel::Voxels;
use crate::render::{Renderer, Variant};
use crate::scene::space::{Scene3D, Tessellation};

/// How a rendering's visible object and depth per pixel are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Probe {
    /// The voxel casters' own march, read back (`voxels::march_on_device`,
    /// the cast pass the strategy runs).
    March(March),
    /// The frame's visible geometry-stage triangle (`MeshFrame::visible`),
    /// its depth where the pixel's ray meets that triangle's plane.
    Visible,
    /// The z-buffer CSG strategy's own depth read-back (`zcsg::probed`).
    ZBuffer,
}

/// One way of rendering a CSG tree.
#[derive(Clone, Copy, Debug)]
pub struct Rendering {
    /// The CSV's setting prefix.
    pub label: &'static str,
    pub strategy: &'static str,
    /// Whether the voxel resolution is its knob (else it runs once, at the
    /// scene's own settings).
    pub voxels: bool,
    pub probe: Probe,
}

/// Every rendering compared.
pub const RENDERINGS: &[Rendering] = &[
    Rendering {
        label: "z-buffer CSG",
        strategy: ZCSG_PROBED,
        voxels: false,
        probe: Probe::ZBuffer,
    },
    Rendering {
        label: "voxel grid (DDA)",
        strategy: "voxels",
        voxels: true,
        probe: Probe::March(March::Grid),
    },
    Rendering {
        label: "voxel octree",
        strategy: "voxels-octree",
        voxels: true,
        probe: Probe::March(March::Octree),
    },
    Rendering {
        label: "voxel boundary mesh",
        strategy: "graphics",
        voxels: true,
        probe: Probe::Visible,
    },
    Rendering {
        label: "voxel boundary mesh",
        strategy: "compute",
        voxels: true,
        probe: Probe::Visible,
    },
];

/// Scenes of the family (progress steps).
pub const SCENES: usize = 2;

/// A bowl (a sphere hollowed by a smaller one, its top cut off) and a nut
/// (a box cut by a cylinder, drilled) in front of it.
const BOWL: &str = r#"
width = 192
height = 128
background = [0, 0, 0]
shading = "phong"
ambient = [0.15, 0.15, 0.15]

[camera]
type = "look-at"
projection = "perspective"
eye = [1.5, 2.5, 5.0]
center = [0.0, 0.0, 0.0]
window = [-1.2, -0.8, 1.2, 0.8]
near = 2.0
far = 20.0

[[lights]]
type = "directional"
direction = [-0.3, -1.0, -0.5]
intensity = [0.9, 0.9, 0.9]

[materials.red]
kd = [0.8, 0.2, 0.2]

[materials.blue]
kd = [0.2, 0.3, 0.8]

[[objects]]
name = "bowl"
material = "red"
[objects.shape]
type = "difference"
voxels = 32
left = { type = "sphere", radius = 1.0 }
right = { type = "union", left = { type = "sphere", radius = 0.85 }, right = { type = "box", size = [2.2, 1.2, 2.2], transforms = [{ translate = [0.0, 0.6, 0.0] }] } }

[[objects]]
name = "nut"
material = "blue"
transforms = [{ translate = [0.6, -0.2, 1.1] }]
[objects.shape]
type = "difference"
voxels = 32
left = { type = "intersection", left = { type = "box", size = [0.9, 0.4, 0.9] }, right = { type = "cylinder", radius = 0.55, height = 0.4 } }
right = { type = "cylinder", radius = 0.22, height = 0.6 }
"#;

/// The family's scenes at `width` x `height`: the classic part of
/// `assets/csg-part.toml` alone, and the bowl and nut.
pub fn scenes(width: u32, height: u32) -> GpuResult<Vec<(&'static str, Scene3D)>> {
    const PART: &str = include_str!("../../../assets/csg-part.toml");
    let mut part = parse_3d(PART, "csg-part.toml")?;
    part.objects.retain(|o| o.name == "part");
    Ok(vec![
        ("csg-part", scaled(part, width, height)),
        (
            "csg-bowl",
            scaled(parse_3d(BOWL, "csg bowl")?, width, height),
        ),
    ])
}

/// `scene` with every CSG tree at `n` voxels: marched at `n`, and drawn by
/// the rasterizers as that grid's boundary (as the scene file would make
/// it with `voxels = n`).
pub fn at_resolution(scene: &Scene3D, n: u32) -> Scene3D {
    let mut s = scene.clone();
    for o in &mut s.objects {
        let Some(exact) = &mut o.exact else { continue };
        if let Tessellation::Voxels(_) = exact.tessellation {
            exact.tessellation = Tessellation::Voxels(n);
            if let Some(grid) = Voxels::for_solid(&exact.solid, n) {
                o.mesh = grid.surface();
            }
        }
    }
    s
}

/// What one rendering saw, against the exact cast.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Agreement {
    /// Pixels whose visible object (or none) differs.
    pub differing: usize,
    /// Pixels where both see the same object.
    pub compared: usize,
    /// Depth error over those, scene units along the ray.
    pub mean_depth: f64,
    pub max_depth: f64,
}

/// Compares per-pixel (object, t) lists (`MISS` and any t for none) with
/// the exact cast's; t is turned into distance by each ray's length.
pub fn agreement(scene: &Scene3D, exact: &render::Cast, seen: &[(u32, f64)]) -> Agreement {
    let inverse = scene.camera.clip_from_relative().inverse();
    let w = scene.width;
    let mut a = Agreement::default();
    let mut sum = 0.0;
    for (i, &(object, t)) in seen.iter().enumerate() {
        if object != exact.object[i] {
            a.differing += 1;
            continue;
        }
        if object == MISS {
            continue;
        }
        let (x, y) = (i as u32 % w, i as u32 / w);
        let ray = primary(scene, &inverse, f64::from(x) + 0.5, f64::from(y) + 0.5);
        let d = (t - exact.t[i]).abs() * ray.dir.length();
        sum += d;
        a.max_depth = a.max_depth.max(d);
        a.compared += 1;
    }
    a.mean_depth = sum / a.compared.max(1) as f64;
    a
}

/// The voxel resolutions of the plan.
fn resolutions(plan: &Plan) -> Vec<u32> {
    if plan.runs <= 1 {
        vec![8, 32]
    } else {
        vec![8, 16, 32, 64, 128]
    }
}

/// Registers the voxel casters if the renderer lacks them (they are not
/// built in).
/// The name the depth-reporting `zcsg` is registered under.
const ZCSG_PROBED: &str = "zcsg-depth";

/// The depth read-back of the `zcsg` registered last (one renderer at a
/// time runs the report).
static ZCSG_DEPTH: std::sync::Mutex<Option<zcsg::DepthProbe>> = std::sync::Mutex::new(None);

fn register(renderer: &mut Renderer) -> GpuResult<()> {
    for reg in [&voxels::REGISTRATION, &voxels::REGISTRATION_OCTREE] {
        if renderer.strategy(reg.info.name).is_err() {
            let made = (reg.make)(renderer.gpu())?;
            renderer.register(reg.info, made)?;
        }
    }
    if renderer.strategy(ZCSG_PROBED).is_err() {
        let (info, strategy, probe) = zcsg::probed(ZCSG_PROBED);
        renderer.register(info, strategy)?;
        *ZCSG_DEPTH.lock().unwrap_or_else(|p| p.into_inner()) = Some(probe);
    }
    Ok(())
}

/// Per pixel (object, t) as `rendering` saw `scene`, and its memory.
fn probe(
    renderer: &mut Renderer,
    rendering: &Rendering,
    scene: &Scene3D,
) -> GpuResult<(Vec<(u32, f64)>, usize)> {
    match rendering.probe {
        Probe::March(march) => {
            let m = voxels::march_on_device(renderer.gpu(), scene, march)?;
            if m.truncated > 0 {
                return Err(GpuError::Unsupported {
                    strategy: rendering.strategy,
                    reason: format!("{} pixels' octree walks ran out of steps", m.truncated),
                });
            }
            let bytes = voxels::pack(scene, march)?.forms.iter().map(|f| f.2).sum();
            let seen = m
                .pixels
                .iter()
                .map(|p| p.map_or((MISS, f64::INFINITY), |p| (p.object, p.t)))
                .collect();
            Ok((seen, bytes))
        }
        Probe::ZBuffer => {
            renderer.render_mesh(rendering.strategy, scene, Variant::Specialised)?;
            let depth = ZCSG_DEPTH
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .as_ref()
                .and_then(|p| p.take())
                .ok_or_else(|| GpuError::Unsupported {
                    strategy: rendering.strategy,
                    reason: "read back no depth".into(),
                })?;
            let t = depth.t(scene);
            let seen = depth
                .object
                .iter()
                .zip(t)
                .map(|(&o, t)| match o {
                    zcsg::NONE => (MISS, f64::INFINITY),
                    // A plain object's triangle: not a tree, so no object
                    // the family compares is seen there.
                    zcsg::PLAIN => (MISS - 1, t),
                    o => (o, t),
                })
                .collect();
            // The leaves' tessellations, as the pipeline draws them (trees;
            // a plain object's mesh as it is).
            let bytes = scene
                .objects
                .iter()
                .map(|o| match &o.exact {
                    Some(e) if !matches!(e.solid, crate::ray::csg::Csg::Leaf { .. }) => {
                        leaf_bytes(&e.solid, e.leaf_segments)
                    }
                    _ => o.mesh.triangles.len() * 3 * 4 + o.mesh.positions.len() * 3 * 8,
                })
                .sum();
            Ok((seen, bytes))
        }
        Probe::Visible => {
            let was = renderer.reports_visibility();
            renderer.report_visibility(true);
            let frame = renderer.render_mesh(rendering.strategy, scene, Variant::Specialised);
            renderer.report_visibility(was);
            let frame = frame?;
            let Some(visible) = frame.visible else {
                return Err(GpuError::Unsupported {
                    strategy: rendering.strategy,
                    reason: "reported no visible triangles".into(),
                });
            };
            let geometry = stage::run(scene);
            let object_of = |material: u32| {
                scene
                    .objects
                    .iter()
                    .position(|o| o.material == material)
                    .map_or(MISS, |k| k as u32)
            };
            let inverse = scene.camera.clip_from_relative().inverse();
            let w = scene.width;
            let seen = visible
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let Some(tri) = geometry.triangles.get(v as usize) else {
                        return (MISS, f64::INFINITY);
                    };
                    let (x, y) = (i as u32 % w, i as u32 / w);
                    let r = primary(scene, &inverse, f64::from(x) + 0.5, f64::from(y) + 0.5);
                    let t = tri.face.dot(tri.v[0].world - r.origin) / tri.face.dot(r.dir);
                    (object_of(tri.material), t)
                })
                .collect();
            let bytes = scene
                .objects
                .iter()
                .map(|o| o.mesh.triangles.len() * 3 * 4 + o.mesh.positions.len() * 3 * 8)
                .sum();
            Ok((seen, bytes))
        }
    }
}

/// Bytes of the tessellated leaves of `csg` at `segments` (indices and f64
/// positions), as z-buffer CSG draws them.
fn leaf_bytes(csg: &crate::ray::csg::Csg, segments: u32) -> usize {
    use crate::ray::csg::Csg;
    match csg {
        Csg::Leaf { primitive, .. } => {
            crate::scene::file3d::shape::canonical_mesh(*primitive, segments)
                .map_or(0, |m| m.triangles.len() * 3 * 4 + m.positions.len() * 3 * 8)
        }
        Csg::Mesh { mesh, .. } => {
            mesh.mesh.triangles.len() * 3 * 4 + mesh.mesh.positions.len() * 3 * 8
        }
        Csg::Node { left, right, .. } => leaf_bytes(left, segments) + leaf_bytes(right, segments),
        Csg::Transform(t) => leaf_bytes(&t.child, segments),
    }
}

/// The frame's GPU time: the median of the plan's runs after one warm-up.
fn time(renderer: &mut Renderer, strategy: &str, scene: &Scene3D, runs: usize) -> GpuResult<f64> {
    renderer.render_mesh(strategy, scene, Variant::Specialised)?;
    let mut t = Vec::new();
    for _ in 0..runs.max(1) {
        t.push(
            renderer
                .render_mesh(strategy, scene, Variant::Specialised)?
                .frame
                .total_ms,
        );
    }
    Ok(median(t))
}

pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    register(renderer)?;
    let width = plan.mesh_size.max(32);
    c.note(
        "csg: against the exact f64 ray cast (host ray::render); depth error is distance along the pixel's ray in scene units, over pixels where both see the same object; bytes: the voxel grid (1 bit a voxel) or octree (4 bytes a node), or the boundary mesh's indices and f64 positions".into(),
    );
    for (name, scene) in scenes(width, width * 2 / 3)? {
        let exact = render::render(&scene);
        for rendering in RENDERINGS {
            let settings: Vec<Option<u32>> = if rendering.voxels {
                resolutions(plan).into_iter().map(Some).collect()
            } else {
                vec![None]
            };
            for n in settings {
                let s = n.map_or_else(|| scene.clone(), |n| at_resolution(&scene, n));
                let what = || format!("csg {name} {} on {}", rendering.label, rendering.strategy);
                let Some((seen, bytes)) = c.measured(probe(renderer, rendering, &s), what)? else {
                    continue;
                };
                let Some(ms) =
                    c.measured(time(renderer, rendering.strategy, &s, plan.runs), what)?
                else {
                    continue;
                };
                let a = agreement(&s, &exact, &seen);
                let setting = match n {
                    Some(n) => format!("{} {n}", rendering.label),
                    None => rendering.label.to_string(),
                };
                c.row(Row {
                    knob: "csg",
                    scene: name.into(),
                    setting,
                    strategy: rendering.strategy.into(),
                    clock: "GPU timestamps",
                    time_ms: Some(ms),
                    error_metric: "pixels whose visible object differs from the exact ray cast",
                    error: a.differing as f64,
                    metrics: vec![
                        ("voxels", f64::from(n.unwrap_or(0))),
                        ("differing_px", a.differing as f64),
                        ("compared_px", a.compared as f64),
                        ("mean_depth_error", a.mean_depth),
                        ("max_depth_error", a.max_depth),
                        ("bytes", bytes as f64),
                    ],
                });
            }
        }
        c.tick(&format!("csg {name}"));
    }
    Ok(())
}

/// Runs this family alone (for `examples/accuracy_csg.rs`).
pub fn standalone(renderer: &mut Renderer, plan: &Plan) -> GpuResult<Report> {
    let start = std::time::Instant::now();
    let info = &renderer.gpu().info;
    let report = Report {
        device: info.name.clone(),
        driver: format!("{} {}", info.driver_name, info.driver_info),
        ..Report::default()
    };
    let mut progress = |_: usize, _: usize, _: &str| {};
    let mut c = Collector {
        report,
        progress: &mut progress,
        done: 0,
        total: 2,
        start,
    };
    run(renderer, plan, &mut c)?;
    let mut report = c.report;
    report.wall_s = start.elapsed().as_secs_f64();
    Ok(report)
}

/// `csg.svg`: mean depth error (left) and differing pixels (right) against
/// the voxel resolution, one series per scene and rendering.
pub fn write_plot(dir: &Path, report: &Report) -> Result<(), ReportError> {
    let path = dir.join("csg.svg");
    let e = |x: &dyn std::fmt::Display| ReportError::Write {
        path: path.display().to_string(),
        message: x.to_string(),
    };
    let rows: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.knob == "csg" && r.metric("voxels").is_some_and(|n| n > 0.0))
        .collect();
    let root = SVGBackend::new(&path, (1100, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    if rows.is_empty() {
        root.titled("csg: nothing measured", ("sans-serif", 18))
            .map_err(|x| e(&x))?;
        return root.present().map_err(|x| e(&x));
    }
    let mut series: Vec<(String, Vec<&Row>)> = Vec::new();
    for r in &rows {
        let key = format!(
            "{} {} ({})",
            r.scene,
            r.strategy,
            r.setting.rsplit_once(' ').map_or("", |x| x.0)
        );
        match series.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(r),
            None => series.push((key, vec![r])),
        }
    }
    let (left, right) = root.split_horizontally(550);
    let n_max = rows
        .iter()
        .filter_map(|r| r.metric("voxels"))
        .fold(1.0, f64::max);
    let n_min = rows
        .iter()
        .filter_map(|r| r.metric("voxels"))
        .fold(f64::INFINITY, f64::min);
    let colors = [
        BLUE,
        RED,
        GREEN,
        MAGENTA,
        CYAN,
        BLACK,
        RGBColor(200, 120, 0),
        RGBColor(120, 60, 160),
    ];
    for (area, metric, y_desc) in [
        (
            &left,
            "mean_depth_error",
            "mean depth error (scene units, log)",
        ),
        (
            &right,
            "differing_px",
            "pixels with another visible object (log)",
        ),
    ] {
        let ys: Vec<f64> = rows
            .iter()
            .filter_map(|r| r.metric(metric))
            .filter(|v| *v > 0.0)
            .collect();
        let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min).min(1.0) / 1.5;
        let y1 = ys.iter().copied().fold(0.0, f64::max).max(y0 * 10.0) * 1.5;
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("CSG vs the exact ray cast ({})", report.device),
                ("sans-serif", 15),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d((n_min / 1.3..n_max * 1.3).log_scale(), (y0..y1).log_scale())
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("voxels along the longest side (log)")
            .y_desc(y_desc)
            .draw()
            .map_err(|x| e(&x))?;
        for (i, (name, rs)) in series.iter().enumerate() {
            let color = colors[i % colors.len()];
            let data: Vec<(f64, f64)> = rs
                .iter()
                .filter_map(|r| Some((r.metric("voxels")?, r.metric(metric)?.max(y0))))
                .collect();
            chart
                .draw_series(LineSeries::new(data.clone(), color.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                });
            chart
                .draw_series(data.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|x| e(&x))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolution_changes_the_march_and_the_mesh_together() {
        let (_, part) = scenes(48, 32).unwrap().remove(0);
        let coarse = at_resolution(&part, 8);
        let fine = at_resolution(&part, 32);
        let exact = |s: &Scene3D| s.objects[0].exact.as_ref().unwrap().tessellation;
        assert_eq!(exact(&coarse), Tessellation::Voxels(8));
        assert_eq!(exact(&fine), Tessellation::Voxels(32));
        assert!(fine.objects[0].mesh.triangles.len() > coarse.objects[0].mesh.triangles.len());
    }
}
