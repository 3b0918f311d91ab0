//! The anti-aliasing knob: method x sample count x filter, on the 2D and 3D
//! scenes, and the flicker of a small moving triangle.
//!
//! Ground truths: in 2D the exact visible area of every shape in every
//! pixel, in f64 (`aa::area`, [`truth_2d`]); in 3D a 16x16 stratified (jittered)
//! supersample by the CPU oracle, its filtered values kept unquantised
//! ([`truth_3d`]). Sampling methods run on `compute` and `graphics` (their
//! images are the same, byte for byte; their times are not), MSAA on
//! `graphics`, area sampling on the host (`cpu`). Each time is the
//! strategy's raster time summed over the method's sample passes (GPU
//! timestamps), the median of the plan's runs, after a warm-up render.

use std::time::Instant;

use image::{imageops, RgbaImage};

use super::metrics::{edges_by_neighbours, image_error, values_of, Values};
use super::scenes::{self, Named};
use super::{median, Collector, Plan, Row, Strip, DEVICE_STRATEGIES};
use crate::aa::area;
use crate::aa::render::Accumulator;
use crate::aa::sampling::shifted_3d;
use crate::aa::{AaFrame, Antialias, Filter, Method};
use crate::geom::stage;
use crate::gpu::{GpuError, GpuResult};
use crate::raster::cpu;
use crate::render::{Renderer, Variant};
use crate::scene::space::Scene3D;
use crate::scene::{Scene2D, Shape};

/// A ground truth: values, edge pixels, what made it and what it cost.
pub struct Truth {
    pub values: Values,
    pub edges: Vec<bool>,
    pub name: String,
    pub ms: f64,
}

/// The method every ground truth is sampled with where it is not exact.
fn oracle_method() -> Antialias {
    Antialias::new(Method::Jittered {
        n: 16,
        filter: Filter::Box,
    })
}

/// The exact visible area of every shape in every pixel, in f64
/// (`aa::area::coverage`; lines as their one-pixel regions). Edge pixels:
/// those whose truth differs from a neighbour's.
pub fn truth_2d(scene: &Scene2D) -> Truth {
    let start = Instant::now();
    let values = area::coverage(scene);
    let ms = start.elapsed().as_secs_f64() * 1e3;
    Truth {
        edges: edges_by_neighbours(&values, scene.width, scene.height),
        values,
        name: "exact analytic visible area per pixel in f64 (aa::area::coverage)".into(),
        ms,
    }
}

/// The 3D ground truth: the CPU oracle's 16x16 jittered supersample (box
/// filter), unquantised. Edge pixels are those whose 256 samples do not all
/// see the same material (or all the background): silhouettes and material
/// boundaries. Creases inside one material are not edges by this rule.
pub fn truth_3d(scene: &Scene3D) -> Truth {
    let start = Instant::now();
    let n = (scene.width * scene.height) as usize;
    let mut acc = Accumulator::new(scene.width, scene.height);
    let mut first: Vec<Option<u32>> = vec![None; n];
    let mut edges = vec![false; n];
    for s in oracle_method().samples() {
        let moved = shifted_3d(scene, s.dx, s.dy);
        let g = stage::run(&moved);
        let (image, winner) = cpu::mesh::render(&moved, &g.triangles);
        acc.add_weighted(&image, s.weight);
        for i in 0..n {
            let key = match winner[i] {
                u32::MAX => u32::MAX,
                w => g.triangles[w as usize].material,
            };
            match first[i] {
                None => first[i] = Some(key),
                Some(k) if k != key => edges[i] = true,
                Some(_) => {}
            }
        }
    }
    Truth {
        values: acc.values().to_vec(),
        edges,
        name: "the CPU oracle's 16x16 jittered supersample (box filter), unquantised".into(),
        ms: start.elapsed().as_secs_f64() * 1e3,
    }
}

/// Every method of the sweep: none; supersampling n x n with each filter;
/// jittered n x n and plain random with n² samples (box filter); area
/// sampling and its conflated form; MSAA 4x.
pub fn methods(plan: &Plan) -> Vec<Antialias> {
    let mut m = vec![Method::None];
    for n in 1..=plan.max_grid {
        for filter in Filter::ALL {
            m.push(Method::Supersample { n, filter });
        }
    }
    for n in 1..=plan.max_grid {
        m.push(Method::Jittered {
            n,
            filter: Filter::Box,
        });
    }
    for n in 1..=plan.max_grid {
        m.push(Method::Random {
            count: n * n,
            filter: Filter::Box,
        });
    }
    m.extend([
        Method::Area,
        Method::AreaConflated,
        Method::Msaa { samples: 4 },
    ]);
    m.into_iter().map(Antialias::new).collect()
}

/// The strategies a method is measured on.
fn strategies_for(aa: &Antialias) -> &'static [&'static str] {
    match aa.method {
        Method::Msaa { .. } => &["graphics"],
        Method::Area | Method::AreaConflated => &["cpu"],
        _ => &DEVICE_STRATEGIES,
    }
}

/// The methods the image strips show, by name.
const STRIP: [&str; 11] = [
    "none",
    "ssaa:2:box",
    "ssaa:4:box",
    "ssaa:4:tent",
    "ssaa:4:gaussian",
    "ssaa:8:box",
    "jitter:4:box",
    "random:16:box",
    "area",
    "area-conflated",
    "msaa:4",
];

/// `runs` renders of one method; the first image and the median raster
/// time.
fn timed<F: FnMut() -> GpuResult<AaFrame>>(runs: usize, mut f: F) -> GpuResult<(AaFrame, f64)> {
    let first = f()?;
    let mut times = vec![first.raster_ms];
    for _ in 1..runs {
        times.push(f()?.raster_ms);
    }
    Ok((first, median(times)))
}

fn clock(strategy: &str) -> &'static str {
    if strategy == "cpu" {
        "wall clock"
    } else {
        "gpu timestamps"
    }
}

const IMAGE_RMSE: &str = "image RMSE, mean of R, G, B (0..255)";

fn aa_row(
    knob: &'static str,
    scene: &str,
    aa: &Antialias,
    strategy: &str,
    frame: &AaFrame,
    ms: f64,
    truth: &Truth,
) -> Row {
    let e = image_error(&values_of(&frame.image), &truth.values, &truth.edges, None);
    let mut metrics = vec![
        ("samples_per_pixel", f64::from(frame.samples_per_pixel)),
        ("renders", f64::from(frame.passes)),
        ("tiles", f64::from(frame.tiles)),
        ("target_bytes", frame.target_bytes as f64),
        ("resolve_ms", frame.resolve_ms),
    ];
    metrics.extend(e.metrics());
    Row {
        knob,
        scene: scene.into(),
        setting: aa.to_string(),
        strategy: strategy.into(),
        clock: clock(strategy),
        time_ms: Some(ms),
        error_metric: IMAGE_RMSE,
        error: e.headline(),
        metrics,
    }
}

/// The methods warm-up renders use: one target size each, and MSAA's
/// images and pipelines, which are made on first use.
fn warm_up_methods() -> [Antialias; 3] {
    [
        Method::None,
        Method::Supersample {
            n: 2,
            filter: Filter::Box,
        },
        Method::Msaa { samples: 4 },
    ]
    .map(Antialias::new)
}

/// Warm-up renders so first-use costs stay out of the timings; a method a
/// strategy refuses is skipped here (the sweep notes it).
fn warm_up_flat(renderer: &mut Renderer, scene: &Scene2D) -> GpuResult<()> {
    for s in DEVICE_STRATEGIES {
        for aa in warm_up_methods() {
            refused_is_fine(renderer.render_aa(s, scene, None, &aa))?;
        }
    }
    Ok(())
}

fn warm_up_space(renderer: &mut Renderer, scene: &Scene3D) -> GpuResult<()> {
    for s in DEVICE_STRATEGIES {
        for aa in warm_up_methods() {
            refused_is_fine(renderer.render_mesh_aa(s, scene, Variant::Specialised, &aa))?;
        }
    }
    Ok(())
}

fn refused_is_fine(r: GpuResult<AaFrame>) -> GpuResult<()> {
    match r {
        Ok(_) | Err(GpuError::Unsupported { .. } | GpuError::Limit(_)) => Ok(()),
        Err(e) => Err(e),
    }
}

/// A strip of `tiles` (label, image), each cropped to `crop` ([x, y,
/// side]) and scaled up `zoom` times, nearest neighbour.
fn strip(
    name: &str,
    scene: &str,
    tiles: &[(String, RgbaImage)],
    crop: [u32; 3],
    zoom: u32,
) -> Strip {
    let side = crop[2] * zoom;
    let mut out = RgbaImage::new(side * tiles.len() as u32, side);
    for (k, (_, img)) in tiles.iter().enumerate() {
        let cut = imageops::crop_imm(img, crop[0], crop[1], crop[2], crop[2]).to_image();
        let big = imageops::resize(&cut, side, side, imageops::FilterType::Nearest);
        imageops::replace(&mut out, &big, i64::from(k as u32 * side), 0);
    }
    Strip {
        name: name.into(),
        scene: scene.into(),
        labels: tiles.iter().map(|t| t.0.clone()).collect(),
        image: out,
        tile: side,
    }
}

/// Rounds values to an image.
fn rounded(values: &[[f64; 4]], width: u32, height: u32) -> RgbaImage {
    let mut img = RgbaImage::new(width, height);
    for (p, v) in img.pixels_mut().zip(values) {
        p.0 = v.map(|c| c.round().clamp(0.0, 255.0) as u8);
    }
    img
}

/// The crop the strips show of a large scene: for the zone plate the right
/// half's middle (where the rings crowd), for the others the top right
/// quadrant (one of the abutting squares, whole); all of a small scene.
fn strip_crop(scene: &str, size: u32) -> [u32; 3] {
    match (size >= 96, scene) {
        (false, _) => [0, 0, size],
        (true, "zone plate") => [size / 2, size / 4, size / 2],
        (true, _) => [size / 2, 0, size / 2],
    }
}

/// Every method on every 2D scene.
pub fn run_flat(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let methods = methods(plan);
    c.note(
        "aa: the truths are box-filtered (each pixel's exact covered area, or an unweighted 16x16 supersample), so tent and gaussian, which weight the central samples more, converge to the image of their own filter, not to that truth: their error levels off instead of falling to 0"
            .into(),
    );
    for Named { name, scene } in scenes::flat_scenes(plan.flat_size) {
        let truth = truth_2d(&scene);
        c.note(format!(
            "aa-2d: ground truth of {name}: {}; {:.0} ms on the host",
            truth.name, truth.ms
        ));
        warm_up_flat(renderer, &scene)?;
        let mut shown: Vec<(String, RgbaImage)> = Vec::new();
        for aa in &methods {
            for &s in strategies_for(aa) {
                let what = || format!("aa {aa} on {s}");
                let r = timed(plan.runs, || renderer.render_aa(s, &scene, None, aa));
                let Some((frame, ms)) = c.measured(r, what)? else {
                    continue;
                };
                c.row(aa_row("aa-2d", name, aa, s, &frame, ms, &truth));
                let has_lines = scene.shapes.iter().any(|x| matches!(x, Shape::Line(_)));
                if matches!(aa.method, Method::Msaa { .. }) && has_lines {
                    c.note(format!(
                        "aa {aa}: the pipeline keeps lines as Bresenham lines under MSAA (they cover every sample of their 1x pixels; src/raster/graphics.rs), so the {name} stays aliased; the other methods draw lines as their one-pixel regions"
                    ));
                }
                let label = aa.to_string();
                if STRIP.contains(&label.as_str()) && !shown.iter().any(|t| t.0 == label) {
                    shown.push((label, frame.image));
                }
            }
        }
        if matches!(name, "zone plate" | "abutting") {
            shown.push((
                "ground truth".into(),
                rounded(&truth.values, scene.width, scene.height),
            ));
            let stem = format!("strip-{}", name.replace(' ', "-"));
            c.report.strips.push(strip(
                &stem,
                name,
                &shown,
                strip_crop(name, plan.flat_size),
                4,
            ));
        }
        c.tick(&format!("aa-2d {name}"));
    }
    Ok(())
}

/// Every method on every 3D scene.
pub fn run_space(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let methods = methods(plan);
    let (w, h) = plan.space_size;
    for Named { name, scene } in scenes::space_scenes(w, h)? {
        let truth = truth_3d(&scene);
        c.note(format!(
            "aa-3d: ground truth of {name}: {}; {:.0} ms on the host",
            truth.name, truth.ms
        ));
        warm_up_space(renderer, &scene)?;
        for aa in &methods {
            for &s in strategies_for(aa) {
                let what = || format!("aa {aa} on {s} (3D)");
                let r = timed(plan.runs, || {
                    renderer.render_mesh_aa(s, &scene, Variant::Specialised, aa)
                });
                let Some((frame, ms)) = c.measured(r, what)? else {
                    continue;
                };
                c.row(aa_row("aa-3d", name, aa, s, &frame, ms, &truth));
            }
        }
        c.tick(&format!("aa-3d {name}"));
    }
    Ok(())
}

/// The flicker case: every method on each frame of the moving triangle.
/// Its exact total intensity (white on black: its area) is the same in
/// every frame, so the frame-to-frame spread of the image's total is the
/// method's flicker. The error is that spread's standard deviation over
/// the area; the time is the mean frame's.
pub fn run_flicker(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let (frames, area) = scenes::flicker_frames(plan.flicker_frames);
    warm_up_flat(renderer, &frames[0])?;
    'methods: for aa in methods(plan) {
        // The device strategies draw the same images: time the first.
        let s = strategies_for(&aa)[0];
        let mut totals = Vec::new();
        let mut times = Vec::new();
        for f in &frames {
            let r = timed(plan.runs, || renderer.render_aa(s, f, None, &aa));
            let Some((frame, ms)) = c.measured(r, || format!("aa {aa} on {s} (flicker)"))? else {
                continue 'methods;
            };
            let total: f64 = frame
                .image
                .pixels()
                .map(|p| f64::from(p.0[0]) / 255.0)
                .sum();
            totals.push(total);
            times.push(ms);
        }
        let n = totals.len() as f64;
        let mean = totals.iter().sum::<f64>() / n;
        let var = totals.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / n;
        let (lo, hi) = totals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                (a.min(t), b.max(t))
            });
        c.row(Row {
            knob: "flicker",
            scene: "moving triangle".into(),
            setting: aa.to_string(),
            strategy: s.into(),
            clock: clock(s),
            time_ms: Some(times.iter().sum::<f64>() / n),
            error_metric: "std of the frame's total intensity / exact area",
            error: var.sqrt() / area,
            metrics: vec![
                ("frames", n),
                ("exact_area_px", area),
                ("flicker_range_rel", (hi - lo) / area),
                ("mean_bias_rel", (mean - area) / area),
                ("samples_per_pixel", f64::from(aa.samples_per_pixel())),
            ],
        });
    }
    c.tick("flicker");
    Ok(())
}
