//! The benches' line chart: log-log curves through marked points, one
//! colour and legend entry per series, written as SVG. The sweep and the
//! partitions bench both plot this way; one helper keeps their axes,
//! styles and error handling the same.

use std::path::Path;

use plotters::prelude::*;

use super::report::{write_error, ReportError};

/// The benches' series colours (matplotlib's first eight).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// What one chart shows.
pub struct LogChart<'a> {
    pub caption: String,
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    /// The y range is the data's, widened by this factor each way (x: 1.5).
    pub y_margin: f64,
    /// Series colours, by series index (wrapping).
    pub palette: &'a [RGBColor],
    /// The data's x and y extents when they should cover more than the
    /// points drawn (measurements not plotted); else the points'.
    pub extent: Option<((f64, f64), (f64, f64))>,
}

/// Draws `series` (name, points) into a 960 x 640 SVG at `path`; a series
/// without points keeps its colour slot but draws nothing. Nothing is
/// written when no series has a point.
pub fn log_lines(
    path: &Path,
    chart: &LogChart,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), ReportError> {
    let all = || series.iter().flat_map(|s| s.1.iter());
    if all().next().is_none() {
        return Ok(());
    }
    let span = |f: &dyn Fn(&(f64, f64)) -> f64| {
        all()
            .map(f)
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)))
    };
    let ((x0, x1), (y0, y1)) = chart
        .extent
        .unwrap_or_else(|| (span(&|p| p.0), span(&|p| p.1)));
    let e = |err: &dyn std::fmt::Display| write_error(path, err);
    let root = SVGBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let m = chart.y_margin;
    let mut c = ChartBuilder::on(&root)
        .caption(&chart.caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / m..y1 * m).log_scale(),
        )
        .map_err(|x| e(&x))?;
    c.configure_mesh()
        .x_desc(chart.x_desc)
        .y_desc(chart.y_desc)
        .draw()
        .map_err(|x| e(&x))?;
    for (k, (name, points)) in series.iter().enumerate() {
        if points.is_empty() {
            continue;
        }
        let color = chart.palette[k % chart.palette.len()];
        c.draw_series(LineSeries::new(
            points.iter().copied(),
            color.stroke_width(2),
        ))
        .map_err(|x| e(&x))?
        .label(name.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        c.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(|x| e(&x))?;
    }
    c.configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}
