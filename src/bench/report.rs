//! What the sweep writes: a CSV of every measurement (device and driver on
//! every row), a Markdown table of ratios to the pipeline per size class,
//! and a log-log SVG plot of time per triangle against triangle area, one
//! curve per strategy.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::Path;

use super::chart::{log_lines, LogChart, PALETTE};

use super::{Dim, Measurement};

/// The strategy every ratio is taken against.
pub const BASELINE: &str = "graphics";

/// The row name of the host geometry stage's time (3D), shown absolute.
pub const HOST_GEOMETRY: &str = "geometry (cpu)";

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{path}: {message}")]
    Write { path: String, message: String },
}

/// A write failure of `path`, as the benches' outputs report it.
pub(crate) fn write_error(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

pub fn write_csv(path: &Path, rows: &[Measurement]) -> Result<(), ReportError> {
    let mut w = csv::Writer::from_path(path).map_err(|e| write_error(path, e))?;
    for r in rows {
        w.serialize(r).map_err(|e| write_error(path, e))?;
    }
    w.flush().map_err(|e| write_error(path, e))
}

/// Strategies in first-seen order.
fn strategies(rows: &[Measurement]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.contains(&r.strategy) {
            out.push(r.strategy.clone());
        }
    }
    out
}

/// One table per dimension: a row per (count, area), the pipeline's median
/// and every strategy's time as a ratio to it (below 1 is faster).
pub fn markdown(rows: &[Measurement]) -> String {
    let mut s = String::new();
    if let Some(r) = rows.first() {
        let _ = writeln!(s, "Device: {} ({})\n", r.device, r.driver);
    }
    for dim in [Dim::Flat, Dim::Space] {
        let these: Vec<&Measurement> = rows.iter().filter(|r| r.dim == dim).collect();
        if these.is_empty() {
            continue;
        }
        let host_stage = these.iter().any(|r| r.strategy == HOST_GEOMETRY);
        let names: Vec<String> = strategies(rows)
            .into_iter()
            .filter(|n| n != BASELINE && n != HOST_GEOMETRY)
            .filter(|n| these.iter().any(|r| &r.strategy == n))
            .collect();
        let frames = these
            .iter()
            .find(|r| r.strategy == BASELINE)
            .map_or(these[0].frames, |r| r.frames);
        let _ = writeln!(
            s,
            "### {}: time / {BASELINE} (median of {frames} frames; below 1 is faster)\n",
            dim.name(),
        );
        let _ = write!(s, "| triangles | area px² | {BASELINE} ms |");
        for n in &names {
            let _ = write!(s, " {n} |");
        }
        if host_stage {
            let _ = write!(s, " {HOST_GEOMETRY} ms |");
        }
        let _ = write!(s, "\n|---:|---:|---:|");
        for _ in names.iter().chain(host_stage.then_some(&String::new())) {
            let _ = write!(s, "---:|");
        }
        s.push('\n');
        let cases: BTreeSet<(usize, u64)> = these
            .iter()
            .map(|r| (r.count, r.area_px.to_bits()))
            .collect();
        let mut cases: Vec<(usize, f64)> = cases
            .into_iter()
            .map(|(c, a)| (c, f64::from_bits(a)))
            .collect();
        cases.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        for (count, area) in cases {
            let find = |n: &str| {
                these
                    .iter()
                    .find(|r| r.count == count && r.area_px == area && r.strategy == n)
            };
            let base = find(BASELINE).map(|r| r.median_ms);
            let _ = write!(
                s,
                "| {count} | {area} | {} |",
                base.map_or("-".into(), |b| format!("{b:.3}"))
            );
            for n in &names {
                let cell = match (find(n), base) {
                    (Some(r), Some(b)) if b > 0.0 => format!("{:.2}", r.median_ms / b),
                    (Some(r), _) => format!("{:.3} ms", r.median_ms),
                    _ => "-".into(),
                };
                let _ = write!(s, " {cell} |");
            }
            if host_stage {
                let ms = find(HOST_GEOMETRY).map_or("-".into(), |r| format!("{:.3}", r.median_ms));
                let _ = write!(s, " {ms} |");
            }
            s.push('\n');
        }
        s.push('\n');
    }
    s
}

/// Time per triangle against area, log-log, one curve per strategy; at
/// each area the largest triangle count measured there.
pub fn plot_svg(path: &Path, rows: &[Measurement], dim: Dim) -> Result<(), ReportError> {
    let these: Vec<&Measurement> = rows
        .iter()
        .filter(|r| r.dim == dim && r.median_ms > 0.0)
        .collect();
    let Some(first) = these.first() else {
        return Ok(());
    };
    let bounds = |f: &dyn Fn(&Measurement) -> f64| {
        these
            .iter()
            .map(|r| f(r))
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    // Every measurement's extent, not only the largest counts plotted.
    let extent = Some((bounds(&|r| r.area_px), bounds(&|r| r.us_per_triangle)));
    let series: Vec<(String, Vec<(f64, f64)>)> = strategies(rows)
        .into_iter()
        .map(|name| {
            let mut points: Vec<(f64, f64, usize)> = Vec::new();
            for r in these.iter().filter(|r| r.strategy == name) {
                match points.iter_mut().find(|p| p.0 == r.area_px) {
                    Some(p) if p.2 < r.count => *p = (r.area_px, r.us_per_triangle, r.count),
                    Some(_) => {}
                    None => points.push((r.area_px, r.us_per_triangle, r.count)),
                }
            }
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            (name, points.into_iter().map(|p| (p.0, p.1)).collect())
        })
        .collect();
    let chart = LogChart {
        caption: format!(
            "{}: time per triangle vs area ({}, {})",
            dim.name(),
            first.device,
            first.clock
        ),
        x_desc: "triangle area (px²)",
        y_desc: "µs per triangle (median)",
        y_margin: 1.5,
        palette: &PALETTE,
        extent,
    };
    log_lines(path, &chart, &series)
}

/// Writes `sweep.csv`, `sweep.md` and `sweep-2d.svg` / `sweep-3d.svg` into
/// `dir` (made if missing); returns the Markdown.
pub fn write_all(dir: &Path, rows: &[Measurement]) -> Result<String, ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e))?;
    write_csv(&dir.join("sweep.csv"), rows)?;
    let md = markdown(rows);
    let md_path = dir.join("sweep.md");
    std::fs::write(&md_path, &md).map_err(|e| write_error(&md_path, e))?;
    plot_svg(&dir.join("sweep-2d.svg"), rows, Dim::Flat)?;
    plot_svg(&dir.join("sweep-3d.svg"), rows, Dim::Space)?;
    Ok(md)
}
