//! The circle knob: the three circle algorithms (explicit function,
//! incremental DDA, midpoint) against the ideal circle, and their time.
//!
//! Error: each drawn pixel centre's distance from the centre, minus the
//! radius (pixels; the *radial error*), mean and max. Gaps: breaks in the
//! curve; a closed ring broken in n places falls into n 8-connected
//! pieces, and a curve that does not close (the DDA's spiral, whose last
//! pixel is not next to its first) has one break more than it has pieces
//! less one: 0 for a closed curve without gaps. The pixels are the CPU oracle's
//! ([`crate::raster::cpu::circle`]); `tests/toolbox.rs` checks compute
//! draws the same, so only the time depends on the strategy. Times: one
//! circle in a `flat_size` square target, the `circles` pass alone on
//! compute (GPU timestamps), the whole frame on cpu (wall clock); graphics
//! draws no circles.

use std::collections::BTreeSet;

use super::{Collector, Plan, Row};
use crate::bench::time_job;
use crate::gpu::GpuResult;
use crate::raster::cpu::circle::circle_offsets;
use crate::raster::strategy::Job;
use crate::render::Renderer;
use crate::scene::{Circle, CircleAlgorithm, Scene2D, Shape};

/// How one circle drawing compares with the ideal circle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CircleScore {
    pub drawn: usize,
    pub gaps: usize,
    pub mean_radial: f64,
    pub max_radial: f64,
}

/// 8-connected pieces of `set`.
fn pieces(set: &BTreeSet<[i32; 2]>) -> usize {
    let mut seen = BTreeSet::new();
    let mut n = 0;
    for &p in set {
        if !seen.insert(p) {
            continue;
        }
        n += 1;
        let mut todo = vec![p];
        while let Some([x, y]) = todo.pop() {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let q = [x + dx, y + dy];
                    if set.contains(&q) && seen.insert(q) {
                        todo.push(q);
                    }
                }
            }
        }
    }
    n
}

pub fn score(c: &Circle) -> CircleScore {
    let mut order = Vec::new();
    circle_offsets(c, &mut |x, y| order.push([x, y]));
    let set: BTreeSet<[i32; 2]> = order.iter().copied().collect();
    let r = f64::from(c.radius);
    let radial: Vec<f64> = set
        .iter()
        .map(|p| (f64::from(p[0]).hypot(f64::from(p[1])) - r).abs())
        .collect();
    let open = match (c.algorithm, order.first(), order.last()) {
        (CircleAlgorithm::Dda, Some(a), Some(b)) => {
            (a[0] - b[0]).abs() > 1 || (a[1] - b[1]).abs() > 1
        }
        _ => false,
    };
    CircleScore {
        drawn: set.len(),
        gaps: match pieces(&set) {
            // an open curve: its breaks, plus the end that misses the start
            n if open => n - 1 + 1,
            // a closed ring broken in n places falls into n pieces
            1 => 0,
            n => n,
        },
        mean_radial: radial.iter().sum::<f64>() / radial.len().max(1) as f64,
        max_radial: radial.iter().copied().fold(0.0, f64::max),
    }
}

/// The radii measured: about a factor 1.5 apart, up to the target's edge.
pub fn radii(size: u32) -> Vec<i32> {
    let max = (size / 2) as i32 - 2;
    [2, 3, 5, 8, 12, 18, 27, 40, 60, 90, 135, 200]
        .into_iter()
        .filter(|&r| r <= max)
        .collect()
}

/// One white circle on black at the centre of a `size` square target.
pub fn scene(size: u32, radius: i32, algorithm: CircleAlgorithm) -> Scene2D {
    let c = (size / 2) as i32;
    Scene2D {
        width: size,
        height: size,
        background: [0, 0, 0],
        shapes: vec![Shape::Circle(Circle {
            center: [c, c],
            radius,
            algorithm,
            arc: None,
            color: [255, 255, 255],
        })],
        clip: None,
    }
}

pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    c.note(
        "circles: radial error = |distance of a drawn pixel centre from the centre - r| (px); \
         gaps = breaks in the curve (a ring broken n times is n 8-connected pieces; a DDA spiral that does not close counts one more); \
         compute times the circles pass alone, cpu the whole frame"
            .into(),
    );
    for radius in radii(plan.flat_size) {
        for algorithm in CircleAlgorithm::ALL {
            let s = scene(plan.flat_size, radius, algorithm);
            let Shape::Circle(circle) = &s.shapes[0] else {
                unreachable!("made above")
            };
            let sc = score(circle);
            for strategy in ["compute", "cpu"] {
                let job = Job::Flat {
                    scene: &s,
                    lines_as: None,
                };
                let t = time_job(renderer, strategy, &job, 3 * plan.runs);
                let what = || format!("circles {} r = {radius} on {strategy}", algorithm.name());
                let Some(t) = c.measured(t, what)? else {
                    continue;
                };
                let time = match strategy {
                    "cpu" => t.median_ms,
                    _ => t
                        .passes
                        .iter()
                        .find(|(p, _)| p == "circles")
                        .map_or(t.median_ms, |p| p.1),
                };
                c.row(Row {
                    knob: "circles",
                    scene: format!("r = {radius}"),
                    setting: algorithm.name().into(),
                    strategy: strategy.into(),
                    clock: t.clock,
                    time_ms: Some(time),
                    error_metric: "mean radial error of the drawn pixel centres (px)",
                    error: sc.mean_radial,
                    metrics: vec![
                        ("max_radial_px", sc.max_radial),
                        ("gaps", sc.gaps as f64),
                        ("drawn_pixels", sc.drawn as f64),
                    ],
                });
            }
        }
    }
    c.tick("circles");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(r: i32, algorithm: CircleAlgorithm) -> Circle {
        let Shape::Circle(c) = scene(128, r, algorithm).shapes.remove(0) else {
            unreachable!()
        };
        c
    }

    #[test]
    fn midpoint_is_closed_and_within_half_a_pixel() {
        for r in radii(256) {
            let s = score(&circle(r, CircleAlgorithm::Midpoint));
            assert_eq!(s.gaps, 0, "r = {r}");
            assert!(s.max_radial < 0.5, "r = {r}: {s:?}");
        }
    }

    #[test]
    fn explicit_has_gaps_and_dda_does_not_close() {
        let e = score(&circle(40, CircleAlgorithm::Explicit));
        assert!(e.gaps >= 4, "{e:?}");
        let d = score(&circle(40, CircleAlgorithm::Dda));
        assert!(d.gaps >= 1 && d.max_radial > 1.0, "{d:?}");
    }
}
