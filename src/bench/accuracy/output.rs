//! What the accuracy report writes: `accuracy.csv` (every measurement,
//! device and driver on every row), `report.md` (a table per knob, the
//! notes, the strips), an SVG per knob family plus `overall.svg` (error
//! against time, log-log, the Pareto front marked) and the PNG strips.
//!
//! On the log axes an error of exactly 0 cannot sit; such points are drawn
//! on a dashed floor line a decade below the smallest non-zero error and
//! the caption says so. Rows without a time (host models) are in the tables
//! and the CSV, not on the plots.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use super::{Report, Row};
use crate::bench::chart::PALETTE;
use crate::bench::report::{write_error, ReportError};

/// The fixed columns, then every metric in first-seen order.
const FIXED: [&str; 10] = [
    "device",
    "driver",
    "knob",
    "scene",
    "setting",
    "strategy",
    "clock",
    "time_ms",
    "error_metric",
    "error",
];

pub fn write_csv(path: &Path, report: &Report) -> Result<(), ReportError> {
    let mut names: Vec<&str> = Vec::new();
    for r in &report.rows {
        for (n, _) in &r.metrics {
            if !names.contains(n) {
                names.push(n);
            }
        }
    }
    let mut w = csv::Writer::from_path(path).map_err(|e| write_error(path, e))?;
    let header: Vec<&str> = FIXED.iter().copied().chain(names.iter().copied()).collect();
    w.write_record(&header).map_err(|e| write_error(path, e))?;
    for r in &report.rows {
        let mut rec = vec![
            report.device.clone(),
            report.driver.clone(),
            r.knob.into(),
            r.scene.clone(),
            r.setting.clone(),
            r.strategy.clone(),
            r.clock.into(),
            r.time_ms.map_or(String::new(), |t| format!("{t}")),
            r.error_metric.into(),
            format!("{}", r.error),
        ];
        for n in &names {
            rec.push(r.metric(n).map_or(String::new(), |v| format!("{v}")));
        }
        w.write_record(&rec).map_err(|e| write_error(path, e))?;
    }
    w.flush().map_err(|e| write_error(path, e))
}

/// A plotted point.
#[derive(Clone, Debug)]
struct Point {
    label: String,
    series: String,
    x: f64,
    y: f64,
}

fn rows_of<'a>(report: &'a Report, knob: &str) -> Vec<&'a Row> {
    report.rows.iter().filter(|r| r.knob == knob).collect()
}

/// One point per (setting, strategy) of a knob measured on several
/// scenes: the mean error and the summed time over the scenes that
/// setting ran on.
#[derive(Clone, Debug)]
struct Aggregate {
    setting: String,
    strategy: String,
    mean_error: f64,
    mean_edge: Option<f64>,
    time_ms: f64,
    samples: f64,
}

fn aggregate(rows: &[&Row]) -> Vec<Aggregate> {
    let mut order: Vec<(String, String)> = Vec::new();
    let mut groups: BTreeMap<(String, String), Vec<&Row>> = BTreeMap::new();
    for r in rows {
        let key = (r.setting.clone(), r.strategy.clone());
        if !groups.contains_key(&key) {
            order.push(key.clone());
        }
        groups.entry(key).or_default().push(r);
    }
    order
        .into_iter()
        .map(|key| {
            let g = &groups[&key];
            let n = g.len() as f64;
            let edges: Vec<f64> = g.iter().filter_map(|r| r.metric("edge_rmse")).collect();
            Aggregate {
                setting: key.0,
                strategy: key.1,
                mean_error: g.iter().map(|r| r.error).sum::<f64>() / n,
                mean_edge: (!edges.is_empty())
                    .then(|| edges.iter().sum::<f64>() / edges.len() as f64),
                time_ms: g.iter().filter_map(|r| r.time_ms).sum(),
                samples: g[0].metric("samples_per_pixel").unwrap_or(1.0),
            }
        })
        .collect()
}

fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else if v.abs() >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), fmt)
}

/// A Markdown table.
fn table(s: &mut String, head: &[&str], rows: &[Vec<String>]) {
    let _ = writeln!(s, "| {} |", head.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(head.len()));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s.push('\n');
}

fn scenes_of(rows: &[&Row]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.contains(&r.scene) {
            out.push(r.scene.clone());
        }
    }
    out
}

/// How to read the tables.
const DEFINITIONS: &str = "## What is measured\n\n\
- Image error: RMSE and maximum absolute error per channel on the 0..255 scale against the knob's ground truth, over the whole image and over edge pixels only; tables show the RMSE averaged over R, G and B. The CSV has every channel.\n\
- Edge pixels: in 2D, pixels whose ground truth differs from one of their 8 neighbours (the pixels an edge crosses and the ring touching them); in 3D, pixels whose 16x16 oracle samples do not all see the same material (or all the background): silhouettes and material boundaries, not creases inside one material; in the shading knob, pixels beside the exact sphere's silhouette.\n\
- Anti-aliasing ground truth: in 2D the exact visible area of every shape in every pixel in f64, lines as their one-pixel-wide regions; in 3D the CPU oracle's 16x16 jittered supersample, box-filtered, unquantised.\n\
- Flicker: a 2.75 px² white triangle moved by (3/16, 1/16) px a frame; its exact total intensity (its area) never changes, so the spread of each frame's summed intensity is the method's flicker.\n\
- Lines: the ideal set of a line is, for every step along its major axis (half-open, as drawn), the pixel whose centre is nearest the ideal line between the end pixels' centres (either of two on an exact tie). Missing: steps none of whose ideal pixels is drawn; extra: drawn pixels that fill no step. Distances: from each drawn pixel centre to the ideal segment.\n\
- Shading: against f64 lighting (the oracle's model) of the exact sphere where each pixel's ray meets it, over the pixels both cover.\n\
- Tessellation: parallel views whose projected areas are closed forms (sphere: pi r², torus along its axis: 4 pi R r); the normal error is the angle between the interpolated normal and the exact normal where the pixel's ray meets the exact surface.\n\
- Geometry precision: the GPU geometry stage's f32 variant against its f64 one (bit-identical to the host stage): snapped vertices that move, and the image the oracle draws from each.\n\
- Depth: wrong visible surface against exact f64 depth planes, over pixels both planes cover; standard Z exists only as a host model of lavapipe's f32 depth arithmetic; the notes say how the same model's reversed-Z decisions compare with the device's.\n\
- Textures: a steep plane under a fine checker, lit by the ambient term alone (Ka = 1), against the mean of 16x16 rays per pixel each reading the texture bilinearly in f64 (the box-filtered continuous texture), over the pixels both cover.\n\n";

/// The methods the headline table shows (every method is in report.md).
const HEADLINE: [&str; 15] = [
    "none",
    "ssaa:2:box",
    "ssaa:4:box",
    "ssaa:4:tent",
    "ssaa:4:gaussian",
    "ssaa:8:box",
    "jitter:2:box",
    "jitter:4:box",
    "jitter:8:box",
    "random:4:box",
    "random:16:box",
    "random:64:box",
    "area",
    "area-conflated",
    "msaa:4",
];

/// The headline: the main anti-aliasing methods on the 2D scenes, error
/// and the time on each strategy that drew them.
pub fn headline(report: &Report) -> String {
    let rows = rows_of(report, "aa-2d");
    let all = aggregate(&rows);
    let mut s = String::new();
    let n = scenes_of(&rows).len();
    let _ = writeln!(
        s,
        "Anti-aliasing on the {n} 2D scenes ({}): error against the ground truth (RMSE on the 0..255 scale, mean of R, G, B, averaged over the scenes; over edge pixels apart) and the raster time summed over the scenes (every sample pass; GPU timestamps, `cpu`: wall clock; median of the runs). Methods not measured here are listed in the notes.\n",
        scenes_of(&rows).join(", ")
    );
    let strategies = ["compute", "graphics", "cpu"];
    let mut body = Vec::new();
    for m in HEADLINE {
        let these: Vec<&Aggregate> = all.iter().filter(|a| a.setting == m).collect();
        let Some(first) = these.first() else {
            continue;
        };
        let mut r = vec![
            format!("`{m}`"),
            fmt(first.samples),
            fmt(first.mean_error),
            opt(first.mean_edge),
        ];
        for st in strategies {
            r.push(opt(these
                .iter()
                .find(|a| a.strategy == st)
                .map(|a| a.time_ms)));
        }
        body.push(r);
    }
    table(
        &mut s,
        &[
            "method",
            "samples/px",
            "RMSE",
            "edge RMSE",
            "compute ms",
            "graphics ms",
            "cpu ms",
        ],
        &body,
    );
    s
}

/// Everything as Markdown.
pub fn markdown(report: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Accuracy report\n");
    let _ = writeln!(
        s,
        "Device: {} ({}). Command: `trazo bench accuracy{} --out DIR`; {} measurements in {:.0} s of wall time.\n",
        report.device,
        report.driver,
        if report.quick { " --quick" } else { "" },
        report.rows.len(),
        report.wall_s
    );
    if !report.notes.is_empty() {
        let _ = writeln!(s, "## Notes\n");
        for n in &report.notes {
            let _ = writeln!(s, "- {n}");
        }
        s.push('\n');
    }
    s.push_str(DEFINITIONS);
    let _ = writeln!(s, "## Headline\n");
    s.push_str(&headline(report));
    let _ = writeln!(s, "![error against time](aa-2d.svg)\n");
    for knob in ["aa-2d", "aa-3d"] {
        aa_table(&mut s, report, knob);
    }
    if !report.strips.is_empty() {
        let _ = writeln!(s, "## Image strips\n");
        for st in &report.strips {
            let _ = writeln!(
                s,
                "`{}` (a crop, {} px tiles, nearest-neighbour), left to right: {}.\n\n![{}]({}.png)\n",
                st.scene,
                st.tile,
                st.labels.iter().map(|l| format!("`{l}`")).collect::<Vec<_>>().join(", "),
                st.scene,
                st.name
            );
        }
    }
    flicker_table(&mut s, report);
    generic_table(
        &mut s,
        report,
        "lines",
        "Line algorithms against the ideal line (distances in px; the ideal set: the pixel nearest the ideal line in each major-axis step, either on a tie)",
        &[
            ("max distance", "max_distance_px"),
            ("ideal px", "ideal_pixels"),
            ("drawn px", "drawn_pixels"),
            ("missing", "missing_pixels"),
            ("extra", "extra_pixels"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "shading",
        "Shading against per-pixel f64 lighting of the exact sphere (covered pixels)",
        &[
            ("max R", "max_r"),
            ("max G", "max_g"),
            ("max B", "max_b"),
            ("silhouette RMSE", "edge_rmse"),
            ("coverage mismatch px", "coverage_mismatch_px"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "tessellation",
        "Tessellation against the analytic surface (parallel camera; areas in px²)",
        &[
            ("triangles", "triangles"),
            ("covered px", "covered_px"),
            ("analytic px", "analytic_area_px"),
            ("pixel area err", "area_error_rel"),
            ("mesh area err", "mesh_area_error_rel"),
            ("normal max °", "normal_max_deg"),
            ("face normal mean °", "face_normal_mean_deg"),
            ("host geometry ms", "host_geometry_ms"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "geometry-precision",
        "The GPU geometry stage in f32 against f64 (time: the stage's GPU passes)",
        &[
            ("vertices compared", "compared_vertices"),
            ("moved", "moved_vertices"),
            ("max move (1/256 px)", "max_move_subpx"),
            ("triangles changed", "changed_triangles"),
            ("differing px", "differing_pixels"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "depth",
        "Depth mapping: wrong visibility decisions against the f64 oracle",
        &[("wrong px", "wrong_px"), ("contested px", "contested_px")],
    );
    generic_table(
        &mut s,
        report,
        "patches",
        "Bicubic patches (the teapot) against the exact surface and Wang's bound (world units)",
        &[
            ("triangles", "triangles"),
            ("depths", "min_depth"),
            ("to", "max_depth"),
            ("tolerance (world)", "tolerance_world"),
            ("Wang uniform triangles", "wang_uniform_triangles"),
            ("Wang bound", "wang_bound"),
            ("host tessellation ms", "host_tessellation_ms"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "circles",
        "Circle algorithms against the ideal circle (radial error in px; gaps: breaks in the curve; time: one circle, the compute pass alone or the cpu frame)",
        &[
            ("max radial", "max_radial_px"),
            ("gaps", "gaps"),
            ("drawn px", "drawn_pixels"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "transparency",
        "Transparency: depth peeling at a layer bound against the f64 oracle's sorted fragments",
        &[
            ("bound", "bound"),
            ("mean diff", "mean_diff"),
            ("differing px", "differing_px"),
            ("overflowed px", "overflowed_px"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "textures",
        "Texture filtering on a steep checker plane against a supersampled f64 reference (covered pixels)",
        &[
            ("max R", "max_r"),
            ("edge RMSE", "edge_rmse"),
            ("compared px", "pixels"),
        ],
    );
    generic_table(
        &mut s,
        report,
        "shadows",
        "Shadow maps: lit/shadowed state against the f64 shadow rays, by map size and PCF (time: the frame with its maps rendered)",
        &[
            ("compared px", "compared_px"),
            ("in band px", "in_band_px"),
            ("outside band px", "outside_band_px"),
            ("maps ms", "maps_ms"),
        ],
    );
    csg_section(&mut s, report);
    let _ = writeln!(s, "## Plots\n");
    for (file, what) in PLOTS {
        let _ = writeln!(s, "- [{file}]({file}): {what}");
    }
    s
}

/// Per (method, strategy): each scene's error, the mean edge error, the
/// summed time.
fn aa_table(s: &mut String, report: &Report, knob: &str) {
    let rows = rows_of(report, knob);
    if rows.is_empty() {
        return;
    }
    let scenes = scenes_of(&rows);
    let _ = writeln!(
        s,
        "## {knob}: every method, RMSE per scene (0..255, mean of R, G, B)\n"
    );
    let mut head: Vec<&str> = vec!["method", "strategy", "samples/px"];
    head.extend(scenes.iter().map(String::as_str));
    head.extend(["mean edge RMSE", "time ms (sum)"]);
    let body: Vec<Vec<String>> = aggregate(&rows)
        .into_iter()
        .map(|a| {
            let mut r = vec![
                format!("`{}`", a.setting),
                a.strategy.clone(),
                fmt(a.samples),
            ];
            for sc in &scenes {
                r.push(opt(rows
                    .iter()
                    .find(|x| &x.scene == sc && x.setting == a.setting && x.strategy == a.strategy)
                    .map(|x| x.error)));
            }
            r.push(opt(a.mean_edge));
            r.push(fmt(a.time_ms));
            r
        })
        .collect();
    table(s, &head, &body);
    let _ = writeln!(s, "![{knob}]({knob}.svg)\n");
}

fn flicker_table(s: &mut String, report: &Report) {
    let rows = rows_of(report, "flicker");
    if rows.is_empty() {
        return;
    }
    let frames = rows[0].metric("frames").unwrap_or(0.0);
    let area = rows[0].metric("exact_area_px").unwrap_or(0.0);
    let _ = writeln!(
        s,
        "## flicker: a {area} px² triangle moved by sub-pixel steps over {frames} frames\n\nThe spread of the frame's total intensity over the exact area (0: no flicker), its mean bias, and the mean frame's raster time.\n"
    );
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                format!("`{}`", r.setting),
                r.strategy.clone(),
                opt(r.metric("samples_per_pixel")),
                fmt(r.error),
                opt(r.metric("flicker_range_rel")),
                opt(r.metric("mean_bias_rel")),
                opt(r.time_ms),
            ]
        })
        .collect();
    table(
        s,
        &[
            "method",
            "strategy",
            "samples/px",
            "std / area",
            "range / area",
            "bias / area",
            "ms / frame",
        ],
        &body,
    );
    let _ = writeln!(s, "![flicker](flicker.svg)\n");
}

fn generic_table(s: &mut String, report: &Report, knob: &str, title: &str, extra: &[(&str, &str)]) {
    table_of(s, report, knob, title, extra, &|_, v| fmt(v));
}

/// `generic_table`, each value written by `format(metric, value)` (the
/// metric "error" for the error column).
fn table_of(
    s: &mut String,
    report: &Report,
    knob: &str,
    title: &str,
    extra: &[(&str, &str)],
    format: &dyn Fn(&str, f64) -> String,
) {
    let rows = rows_of(report, knob);
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "## {knob}: {title}\n\nerror: {}.\n",
        rows[0].error_metric
    );
    let mut head = vec!["scene", "setting", "strategy", "error"];
    head.extend(extra.iter().map(|e| e.0));
    head.push("time ms");
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let mut v = vec![
                r.scene.clone(),
                r.setting.clone(),
                r.strategy.clone(),
                format("error", r.error),
            ];
            v.extend(
                extra
                    .iter()
                    .map(|e| r.metric(e.1).map_or("-".into(), |v| format(e.1, v))),
            );
            v.push(opt(r.time_ms));
            v
        })
        .collect();
    table(s, &head, &body);
    let _ = writeln!(s, "![{knob}]({knob}.svg)\n");
}

/// The CSG family: every rendering against the exact ray cast, with its
/// memory and time, then its two plots.
fn csg_section(s: &mut String, report: &Report) {
    if rows_of(report, "csg").is_empty() {
        return;
    }
    // Pixel counts, resolutions and bytes are whole numbers.
    let counts = ["error", "voxels", "compared_px", "bytes"];
    let format = |metric: &str, v: f64| {
        if counts.contains(&metric) {
            format!("{v:.0}")
        } else {
            fmt(v)
        }
    };
    table_of(
        s,
        report,
        "csg",
        "CSG rendered as voxels (grid by 3D DDA, octree front to back), as the voxels' boundary mesh on the rasterizers, and by z-buffer CSG (depth peeling with a parity count), against the exact f64 ray cast (Roth's classification; the `rays` strategy matches it), which is the reference and so has no row of its own. Depth errors are distances along the pixel's ray in scene units, over pixels where both see the same object; voxels 0: the rendering has no voxel resolution",
        &[
            ("voxels", "voxels"),
            ("compared px", "compared_px"),
            ("mean depth error", "mean_depth_error"),
            ("max depth error", "max_depth_error"),
            ("bytes", "bytes"),
        ],
        &format,
    );
    let _ = writeln!(s, "![csg cost](csg-cost.svg)\n");
}

/// How many plots `write_plots` writes.
pub const PLOT_COUNT: usize = PLOTS.len();

/// The plots, and what each shows.
const PLOTS: [(&str, &str); 15] = [
    ("aa-2d.svg", "anti-aliasing on the 2D scenes: mean RMSE against summed raster time, per method and strategy"),
    ("aa-3d.svg", "the same on the 3D scenes"),
    ("flicker.svg", "flicker (std of total intensity / area) against time per frame"),
    ("lines.svg", "line algorithms: mean distance from the ideal line against time"),
    ("shading.svg", "shading models: RMSE against time"),
    ("tessellation.svg", "tessellation: mean normal error against time"),
    ("geometry-precision.svg", "geometry stage f32 and f64: image RMSE against the stage's time"),
    ("depth.svg", "depth mapping on the device: wrong decisions against time"),
    ("circles.svg", "circle algorithms: radial error against time, per radius"),
    ("transparency.svg", "transparency: largest error against the f64 oracle against time, per pane count and layer bound"),
    ("textures.svg", "texture filtering on a steep plane: RMSE against time"),
    ("shadows.svg", "shadow maps: share of pixels whose shadow state differs from the rays against time"),
    ("csg.svg", "CSG: mean depth error and differing pixels against the voxel resolution"),
    ("csg-cost.svg", "CSG: differing pixels and mean depth error against bytes and GPU time, per scene and rendering"),
    ("overall.svg", "every knob, error over the knob's largest against time over the knob's fastest"),
];

/// The points of one family's plot.
fn points(report: &Report, knob: &str) -> Vec<Point> {
    let rows = rows_of(report, knob);
    match knob {
        "aa-2d" | "aa-3d" => aggregate(&rows)
            .into_iter()
            .filter(|a| a.time_ms > 0.0)
            .map(|a| Point {
                label: a.setting,
                series: a.strategy,
                x: a.time_ms,
                y: a.mean_error,
            })
            .collect(),
        _ => rows
            .iter()
            .filter_map(|r| {
                let t = r.time_ms.filter(|&t| t > 0.0)?;
                let label = match knob {
                    "flicker" | "lines" => r.setting.clone(),
                    "circles" => format!("{} {}", r.setting, r.scene),
                    _ => format!("{} {}", r.scene, r.setting),
                };
                let series = match knob {
                    "tessellation" => format!("{} {}", r.scene, r.strategy),
                    "circles" => format!("{} {}", r.setting, r.strategy),
                    _ => r.strategy.clone(),
                };
                Some(Point {
                    label,
                    series,
                    x: t,
                    y: r.error,
                })
            })
            .collect(),
    }
}

/// Indices of the Pareto-optimal points (no other is at least as fast and
/// at least as accurate, and better in one), by increasing time.
fn pareto(points: &[Point]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .x
            .total_cmp(&points[b].x)
            .then(points[a].y.total_cmp(&points[b].y))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if points[i].y < best {
            best = points[i].y;
            front.push(i);
        }
    }
    front
}

/// A log axis's tick label: short, whatever the decade.
fn tick(v: f64) -> String {
    if (1e-2..1e4).contains(&v.abs()) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

/// Error against time, log-log; each series a colour; the Pareto front
/// (of each series when `front_per_series`, in its colour, else of all
/// points, in black) drawn as a line through labelled points.
fn plot(
    path: &Path,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    points: &[Point],
    front_per_series: bool,
) -> Result<(), ReportError> {
    let e = |err: &dyn std::fmt::Display| write_error(path, err);
    let root = SVGBackend::new(path, (1000, 680)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    plot_on(
        &root,
        path,
        [caption, x_desc, y_desc],
        points,
        front_per_series,
    )?;
    root.present().map_err(|x| e(&x))
}

/// `plot`'s chart, drawn into `area` (of the SVG at `path`), with its
/// caption and axis descriptions.
fn plot_on(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    path: &Path,
    [caption, x_desc, y_desc]: [&str; 3],
    points: &[Point],
    front_per_series: bool,
) -> Result<(), ReportError> {
    let front_of = |p: &Point| {
        if front_per_series {
            p.series.clone()
        } else {
            String::new()
        }
    };
    let e = |err: &dyn std::fmt::Display| write_error(path, err);
    if points.is_empty() {
        area.titled(&format!("{caption}: nothing measured"), ("sans-serif", 18))
            .map_err(|x| e(&x))?;
        return Ok(());
    }
    let min_pos = points
        .iter()
        .map(|p| p.y)
        .filter(|&y| y > 0.0)
        .fold(f64::INFINITY, f64::min);
    let floor = if min_pos.is_finite() {
        min_pos / 10.0
    } else {
        1e-6
    };
    let has_zero = points.iter().any(|p| p.y <= 0.0);
    let y = |p: &Point| if p.y > 0.0 { p.y } else { floor };
    let (x0, x1) = points.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.x), b.max(p.x))
    });
    let (y0, y1) = points.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(y(p)), b.max(y(p)))
    });
    let caption = if has_zero {
        format!("{caption} (dashed: error 0)")
    } else {
        caption.to_string()
    };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 17))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(74)
        .build_cartesian_2d(
            (x0 / 1.6..x1 * 1.6).log_scale(),
            (y0 / 1.6..y1 * 1.6).log_scale(),
        )
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(WHITE)
        .draw()
        .map_err(|x| e(&x))?;
    if has_zero {
        chart
            .draw_series(DashedLineSeries::new(
                [(x0 / 1.6, floor), (x1 * 1.6, floor)],
                6,
                4,
                BLACK.mix(0.4).stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
    }
    let mut series: Vec<String> = Vec::new();
    for p in points {
        if !series.contains(&p.series) {
            series.push(p.series.clone());
        }
    }
    for (k, name) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let these: Vec<&Point> = points.iter().filter(|p| &p.series == name).collect();
        chart
            .draw_series(
                these
                    .iter()
                    .map(|p| Circle::new((p.x, y(p)), 4, color.stroke_width(2))),
            )
            .map_err(|x| e(&x))?
            .label(name.clone())
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.stroke_width(2)));
    }
    let mut groups: Vec<String> = Vec::new();
    for p in points {
        let g = front_of(p);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    for g in &groups {
        let members: Vec<Point> = points
            .iter()
            .filter(|p| &front_of(p) == g)
            .cloned()
            .collect();
        let front: Vec<&Point> = pareto(&members).into_iter().map(|i| &members[i]).collect();
        // A series' own front in its colour; one front over all in black.
        let color = match series.iter().position(|n| n == g) {
            Some(k) => PALETTE[k % PALETTE.len()],
            None => BLACK,
        };
        chart
            .draw_series(LineSeries::new(
                front.iter().map(|p| (p.x, y(p))),
                color.stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(front.iter().map(|p| {
                EmptyElement::at((p.x, y(p)))
                    + Circle::new((0, 0), 2, BLACK.filled())
                    + Text::new(p.label.clone(), (5, -12), ("sans-serif", 11))
            }))
            .map_err(|x| e(&x))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))
}

/// The CSG family's cost plot's points on `scene`: `y` (a metric) against
/// `x` (a metric, or the GPU time when `None`), one series per rendering
/// and strategy, each point labelled with its voxel resolution.
fn csg_points(report: &Report, scene: &str, x: Option<&str>, y: &str) -> Vec<Point> {
    rows_of(report, "csg")
        .into_iter()
        .filter(|r| r.scene == scene)
        .filter_map(|r| {
            let xv = match x {
                Some(m) => r.metric(m)?,
                None => r.time_ms?,
            };
            let yv = r.metric(y)?;
            let voxels = r.metric("voxels").unwrap_or(0.0);
            let rendering = if voxels > 0.0 {
                r.setting
                    .rsplit_once(' ')
                    .map_or(r.setting.as_str(), |p| p.0)
            } else {
                r.setting.as_str()
            };
            (xv > 0.0).then(|| Point {
                label: if voxels > 0.0 {
                    format!("{voxels:.0}")
                } else {
                    String::new()
                },
                series: format!("{rendering} ({})", r.strategy),
                x: xv,
                y: yv,
            })
        })
        .collect()
}

/// `csg-cost.svg`: per scene (a row of panels), differing pixels and mean
/// depth error against bytes and against GPU time.
pub fn write_csg_cost(dir: &Path, report: &Report) -> Result<(), ReportError> {
    let path = dir.join("csg-cost.svg");
    let e = |err: &dyn std::fmt::Display| write_error(&path, err);
    let scenes = scenes_of(&rows_of(report, "csg"));
    let root = SVGBackend::new(&path, (1800, 560 * scenes.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let panels = root.split_evenly((scenes.len().max(1), 4));
    for (k, scene) in scenes.iter().enumerate() {
        for (j, (x, x_desc, y, y_desc)) in [
            (
                Some("bytes"),
                "bytes (log)",
                "differing_px",
                "differing px (log)",
            ),
            (
                Some("bytes"),
                "bytes (log)",
                "mean_depth_error",
                "mean depth error (log)",
            ),
            (
                None,
                "GPU time (ms, log)",
                "differing_px",
                "differing px (log)",
            ),
            (
                None,
                "GPU time (ms, log)",
                "mean_depth_error",
                "mean depth error (log)",
            ),
        ]
        .into_iter()
        .enumerate()
        {
            plot_on(
                &panels[4 * k + j],
                &path,
                [&format!("csg {scene}"), x_desc, y_desc],
                &csg_points(report, scene, x, y),
                true,
            )?;
        }
    }
    root.present().map_err(|x| e(&x))
}

/// Every row with a time, normalised within its knob: time over the knob's
/// fastest row, error over its largest.
fn overall_points(report: &Report) -> Vec<Point> {
    let mut out = Vec::new();
    for knob in [
        "aa-2d",
        "aa-3d",
        "flicker",
        "lines",
        "shading",
        "tessellation",
        "geometry-precision",
        "depth",
        "patches",
        "circles",
        "transparency",
        "textures",
        "shadows",
        "csg",
    ] {
        let p = points(report, knob);
        let fastest = p.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        let worst = p.iter().map(|p| p.y).fold(0.0f64, f64::max);
        if p.is_empty() || worst <= 0.0 {
            continue;
        }
        out.extend(p.into_iter().map(|q| Point {
            label: String::new(),
            series: knob.to_string(),
            x: q.x / fastest,
            y: q.y / worst,
        }));
    }
    out
}

/// Writes every plot into `dir`.
pub fn write_plots(dir: &Path, report: &Report) -> Result<(), ReportError> {
    let device = &report.device;
    let time = "time (ms, log)";
    let jobs: [(&str, &str, &str, bool); 11] = [
        (
            "aa-2d",
            "anti-aliasing, 2D scenes",
            "mean RMSE (0..255, log)",
            false,
        ),
        (
            "aa-3d",
            "anti-aliasing, 3D scenes",
            "mean RMSE (0..255, log)",
            false,
        ),
        (
            "flicker",
            "flicker of a moving triangle",
            "std of total intensity / area (log)",
            false,
        ),
        (
            "lines",
            "line algorithms on the fan",
            "mean distance from the ideal line (px, log)",
            false,
        ),
        (
            "shading",
            "shading vs f64 lighting of the exact sphere",
            "RMSE (0..255, log)",
            false,
        ),
        (
            "tessellation",
            "tessellation vs the analytic surface",
            "mean normal error (degrees, log)",
            true,
        ),
        (
            "geometry-precision",
            "geometry stage f32 vs f64",
            "image RMSE (0..255, log)",
            false,
        ),
        (
            "depth",
            "reversed Z on the device",
            "wrong decisions / contested pixels (log)",
            false,
        ),
        (
            "circles",
            "circle algorithms vs the ideal circle",
            "mean radial error (px, log)",
            false,
        ),
        (
            "transparency",
            "depth peeling at a layer bound",
            "largest channel error vs the f64 oracle (0..255, log)",
            false,
        ),
        (
            "shadows",
            "shadow maps vs f64 shadow rays",
            "misclassified / compared pixels (log)",
            false,
        ),
    ];
    for (knob, what, y_desc, front) in jobs {
        let path = dir.join(format!("{knob}.svg"));
        plot(
            &path,
            &format!("{what} ({device})"),
            time,
            y_desc,
            &points(report, knob),
            front,
        )?;
    }
    plot(
        &dir.join("textures.svg"),
        &format!("texture filtering on a steep plane ({device})"),
        time,
        "RMSE vs supersampled f64 (0..255, log)",
        &points(report, "textures"),
        false,
    )?;
    plot(
        &dir.join("overall.svg"),
        &format!("every knob ({device}): each knob's fronts"),
        "time / the knob's fastest setting (log)",
        "error / the knob's largest (log)",
        &overall_points(report),
        true,
    )
}

/// One family's share of docs/accuracy, for its example (`cargo run
/// --release --example accuracy_KNOB`): `KNOB.csv`, the family's plots and
/// `KNOB.md` (the report's section under `title`) in `dir` (made if
/// missing); returns what it wrote, for the example to say.
pub fn write_family(
    dir: &Path,
    report: &Report,
    knob: &str,
    title: &str,
) -> Result<String, ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e))?;
    write_csv(&dir.join(format!("{knob}.csv")), report)?;
    let plots = match knob {
        "patches" => {
            super::patches::write_plot(dir, report)?;
            "patches.svg"
        }
        "csg" => {
            super::csg::write_plot(dir, report)?;
            write_csg_cost(dir, report)?;
            "csg.svg, csg-cost.svg"
        }
        _ => "no plot",
    };
    let md = markdown(report);
    let section = md
        .split("\n## ")
        .find(|s| s.starts_with(&format!("{knob}: ")))
        .map(|s| format!("## {s}"))
        .unwrap_or_default();
    let notes: String = report.notes.iter().map(|n| format!("- {n}\n")).collect();
    let text = format!(
        "# {title}\n\n{} rows on {} ({}), {:.0} s; written by `cargo run --release --example accuracy_{knob}`.\n\n{section}\n{notes}",
        report.rows.len(),
        report.device,
        report.driver,
        report.wall_s
    );
    let path = dir.join(format!("{knob}.md"));
    std::fs::write(&path, text).map_err(|e| write_error(&path, e))?;
    Ok(format!("{0}/{knob}.csv, {knob}.md, {plots}", dir.display()))
}

/// Writes the CSV, the Markdown, the plots and the strips into `dir` (made
/// if missing); returns the Markdown.
pub fn write_all(dir: &Path, report: &Report) -> Result<String, ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e))?;
    write_csv(&dir.join("accuracy.csv"), report)?;
    write_plots(dir, report)?;
    super::patches::write_plot(dir, report)?;
    super::csg::write_plot(dir, report)?;
    write_csg_cost(dir, report)?;
    for s in &report.strips {
        let path = dir.join(format!("{}.png", s.name));
        s.image.save(&path).map_err(|e| write_error(&path, e))?;
    }
    let md = markdown(report);
    let path = dir.join("report.md");
    std::fs::write(&path, &md).map_err(|e| write_error(&path, e))?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point {
        Point {
            label: String::new(),
            series: String::new(),
            x,
            y,
        }
    }

    #[test]
    fn the_front_keeps_what_nothing_beats() {
        let pts = [
            p(1.0, 5.0),
            p(2.0, 6.0),
            p(3.0, 1.0),
            p(0.5, 9.0),
            p(3.0, 0.5),
            p(4.0, 0.5),
        ];
        assert_eq!(pareto(&pts), vec![3, 0, 4]);
    }
}
