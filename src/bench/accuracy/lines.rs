//! The line-algorithm knob: each algorithm's pixels against the ideal line.
//!
//! The ideal line of a scene line runs from the centre of its `from` pixel
//! to the centre of its `to` pixel. Its *ideal set* is, for every step
//! along the major axis (x when |dx| >= |dy|, as the algorithms choose),
//! from `from` up to but excluding `to` (the algorithms are half-open), the
//! pixel of that column (row, for a y-major line) whose centre is nearest
//! the ideal line. Where the line passes exactly halfway between two
//! centres both are ideal and either one fills the column (a tie): the
//! algorithms differ exactly in how they break ties, and no choice is
//! wrong. A column none of whose ideal pixels is drawn is *missing*; a
//! drawn pixel that does not fill a column (off the ideal set, or a
//! column's second pixel) is *extra*. Distances are Euclidean, from each
//! drawn pixel centre to the ideal segment.
//!
//! The pixels are the CPU oracle's ([`crate::raster::cpu::line_pixels`]);
//! every device strategy draws the same set for every algorithm it draws
//! (`tests/lines.rs`), so only the time depends on the strategy.

use std::collections::{HashMap, HashSet};

use super::{Collector, Plan, Row, DEVICE_STRATEGIES};
use crate::bench::time_job;
use crate::gpu::GpuResult;
use crate::raster::cpu::line_pixels;
use crate::raster::strategy::Job;
use crate::render::Renderer;
use crate::scene::{Line, LineAlgorithm, Scene2D, Shape};

/// How one line (or a set of lines, summed) compares with its ideal set.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineScore {
    /// Major-axis steps, i.e. pixels an ideal line has.
    pub columns: usize,
    /// Distinct pixels drawn.
    pub drawn: usize,
    pub missing: usize,
    pub extra: usize,
    /// Sum and maximum of the drawn pixels' distances (pixels).
    pub distance_sum: f64,
    pub distance_max: f64,
}

impl LineScore {
    pub fn mean_distance(&self) -> f64 {
        if self.drawn == 0 {
            0.0
        } else {
            self.distance_sum / self.drawn as f64
        }
    }

    pub fn add(&mut self, other: &LineScore) {
        self.columns += other.columns;
        self.drawn += other.drawn;
        self.missing += other.missing;
        self.extra += other.extra;
        self.distance_sum += other.distance_sum;
        self.distance_max = self.distance_max.max(other.distance_max);
    }
}

/// The ideal pixels (minor coordinates, one or two on a tie) of each major
/// step, in order, with the major coordinate; `major` is 0 for x-major.
pub fn ideal_set(from: [i32; 2], to: [i32; 2]) -> (usize, Vec<(i64, Vec<i64>)>) {
    let (dx, dy) = (i64::from(to[0] - from[0]), i64::from(to[1] - from[1]));
    let major = usize::from(dx.abs() < dy.abs());
    let d = [dx, dy];
    let (da, db) = (d[major], d[1 - major]);
    let (a0, b0) = (i64::from(from[major]), i64::from(from[1 - major]));
    let step = da.signum();
    let columns = (0..da.abs())
        .map(|k| {
            let a = a0 + k * step;
            // The ideal minor coordinate is b0 + db (a - a0) / da.
            let (mut num, mut den) = (db * (a - a0), da);
            if den < 0 {
                num = -num;
                den = -den;
            }
            let (q, rem) = (num.div_euclid(den), num.rem_euclid(den));
            let near = match (2 * rem).cmp(&den) {
                std::cmp::Ordering::Less => vec![b0 + q],
                std::cmp::Ordering::Greater => vec![b0 + q + 1],
                std::cmp::Ordering::Equal => vec![b0 + q, b0 + q + 1],
            };
            (a, near)
        })
        .collect();
    (major, columns)
}

/// Distance from `p` to the segment `a`-`b`.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (vx, vy) = (b[0] - a[0], b[1] - a[1]);
    let (wx, wy) = (p[0] - a[0], p[1] - a[1]);
    let len2 = vx * vx + vy * vy;
    let t = if len2 > 0.0 {
        ((wx * vx + wy * vy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (wx - t * vx, wy - t * vy);
    (ex * ex + ey * ey).sqrt()
}

/// Scores the pixels `drawn` as a drawing of the line `from`..`to`.
pub fn score_pixels(from: [i32; 2], to: [i32; 2], drawn: &[(i32, i32)]) -> LineScore {
    let unique: HashSet<(i32, i32)> = drawn.iter().copied().collect();
    let (major, columns) = ideal_set(from, to);
    let centre = |p: [i32; 2]| [f64::from(p[0]) + 0.5, f64::from(p[1]) + 0.5];
    let (a, b) = (centre(from), centre(to));
    let mut by_column: HashMap<i64, Vec<i64>> = HashMap::new();
    let mut s = LineScore {
        columns: columns.len(),
        drawn: unique.len(),
        ..LineScore::default()
    };
    for &(x, y) in &unique {
        let d = segment_distance(centre([x, y]), a, b);
        s.distance_sum += d;
        s.distance_max = s.distance_max.max(d);
        let p = [i64::from(x), i64::from(y)];
        by_column.entry(p[major]).or_default().push(p[1 - major]);
    }
    let mut filled = 0;
    for (a, near) in &columns {
        let hit = by_column
            .get(a)
            .is_some_and(|minors| minors.iter().any(|m| near.contains(m)));
        if hit {
            filled += 1;
        } else {
            s.missing += 1;
        }
    }
    s.extra = s.drawn - filled;
    s
}

/// Scores `line` as its algorithm draws it.
pub fn score(line: &Line) -> LineScore {
    let mut drawn = Vec::new();
    line_pixels(line, &mut |x, y| drawn.push((x, y)));
    score_pixels(line.from, line.to, &drawn)
}

/// A fan of `count` white lines on black from the centre of a `size`
/// square target, at evenly spread angles over the full turn (so every
/// octant, both axes and both diagonals are met), each to the pixel
/// nearest the end of a radius of `size / 2 - 2`.
pub fn fan(size: u32, count: usize) -> Scene2D {
    let c = (size / 2) as i32;
    let r = f64::from(size) / 2.0 - 2.0;
    let shapes = (0..count)
        .filter_map(|i| {
            let t = std::f64::consts::TAU * i as f64 / count as f64;
            let to = [
                c + (r * t.cos()).round() as i32,
                c + (r * t.sin()).round() as i32,
            ];
            (to != [c, c]).then_some(Shape::Line(Line {
                from: [c, c],
                to,
                algorithm: LineAlgorithm::Bresenham,
                color: [255, 255, 255],
            }))
        })
        .collect();
    Scene2D {
        width: size,
        height: size,
        background: [0, 0, 0],
        shapes,
        clip: None,
    }
}

/// Every line of `scene`, drawn by `algorithm`, scored and summed.
pub fn score_scene(scene: &Scene2D, algorithm: LineAlgorithm) -> LineScore {
    let mut total = LineScore::default();
    for shape in &scene.shapes {
        if let Shape::Line(l) = shape {
            let line = Line {
                algorithm,
                ..l.clone()
            };
            total.add(&score(&line));
        }
    }
    total
}

/// Every algorithm on the fan: its score, and its time on each device
/// strategy that draws it (frames on resident data, GPU timestamps).
pub fn run(renderer: &mut Renderer, plan: &Plan, c: &mut Collector) -> GpuResult<()> {
    let scene = fan(plan.fan_size, plan.fan_lines);
    let name = format!("fan of {} lines", scene.shapes.len());
    for algorithm in LineAlgorithm::ALL {
        let score = score_scene(&scene, algorithm);
        for s in DEVICE_STRATEGIES {
            let job = Job::Flat {
                scene: &scene,
                lines_as: Some(algorithm),
            };
            let t = time_job(renderer, s, &job, 3 * plan.runs);
            let Some(t) = c.measured(t, || format!("lines {} on {s}", algorithm.name()))? else {
                continue;
            };
            c.row(Row {
                knob: "lines",
                scene: name.clone(),
                setting: algorithm.name().into(),
                strategy: s.into(),
                clock: t.clock,
                time_ms: Some(t.median_ms),
                error_metric: "mean distance of drawn pixel centres from the ideal segment (px)",
                error: score.mean_distance(),
                metrics: vec![
                    ("max_distance_px", score.distance_max),
                    ("ideal_pixels", score.columns as f64),
                    ("drawn_pixels", score.drawn as f64),
                    ("missing_pixels", score.missing as f64),
                    ("extra_pixels", score.extra as f64),
                ],
            });
        }
    }
    c.tick("lines");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(from: [i32; 2], to: [i32; 2], algorithm: LineAlgorithm) -> Line {
        Line {
            from,
            to,
            algorithm,
            color: [255, 255, 255],
        }
    }

    #[test]
    fn a_45_degree_line_is_ideal_for_every_algorithm() {
        for algorithm in LineAlgorithm::ALL {
            for to in [[17, 17], [-17, 17], [17, -17], [-17, -17]] {
                let s = score(&line([3, 4], [3 + to[0], 4 + to[1]], algorithm));
                assert_eq!(s.distance_max, 0.0, "{} to {to:?}: {s:?}", algorithm.name());
                assert_eq!(s.columns, 17);
                assert_eq!((s.missing, s.extra), (0, 0), "{}: {s:?}", algorithm.name());
            }
        }
    }

    #[test]
    fn a_tie_accepts_either_pixel() {
        // (0,0) -> (2,1): column 1's ideal y is exactly halfway between
        // rows 0 and 1; both centres lie 1/sqrt(5) px from the line.
        let (major, cols) = ideal_set([0, 0], [2, 1]);
        assert_eq!(major, 0);
        assert_eq!(cols, vec![(0, vec![0]), (1, vec![0, 1])]);
        for algorithm in LineAlgorithm::ALL {
            let s = score(&line([0, 0], [2, 1], algorithm));
            assert_eq!(
                (s.missing, s.extra, s.drawn),
                (0, 0, 2),
                "{}",
                algorithm.name()
            );
            assert!((s.distance_max - 1.0 / 5f64.sqrt()).abs() < 1e-12);
        }
        // Both tied pixels drawn: one is extra; neither: the column is missing.
        let both = score_pixels([0, 0], [2, 1], &[(0, 0), (1, 0), (1, 1)]);
        assert_eq!((both.missing, both.extra), (0, 1));
        let neither = score_pixels([0, 0], [2, 1], &[(0, 0), (1, 2)]);
        assert_eq!((neither.missing, neither.extra), (1, 1));
    }

    #[test]
    fn a_y_major_line_is_scored_by_rows() {
        // (0,0) -> (1,3): rows 0..3, ideal x = y/3 -> 0, 0, 1.
        let (major, cols) = ideal_set([0, 0], [1, 3]);
        assert_eq!(major, 1);
        assert_eq!(cols, vec![(0, vec![0]), (1, vec![0]), (2, vec![1])]);
        let s = score_pixels([0, 0], [1, 3], &[(0, 0), (0, 1), (1, 2)]);
        assert_eq!((s.missing, s.extra), (0, 0));
    }

    #[test]
    fn the_fan_meets_every_direction() {
        let f = fan(48, 24);
        assert_eq!(f.shapes.len(), 24);
        let s = score_scene(&f, LineAlgorithm::BresenhamClassic);
        assert!(s.columns > 24 * 15, "{s:?}");
        assert!(s.distance_max <= 0.5 + 1e-12, "{s:?}");
    }
}
