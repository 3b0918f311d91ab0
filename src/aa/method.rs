//! Anti-aliasing methods, their sample positions and filter weights.
//!
//! A method is parsed from one string (`--aa` and the scene key
//! `antialias`), so the CLI, scene files and the accuracy report name
//! methods the same way. Every sampling method reduces to a list of
//! [`Sample`]s: an offset from the pixel centre and a normalised weight.
//! Offsets are quantised to the 1/`FIXED_ONE` sub-pixel grid the
//! rasterizers snap to, so a sample position means the same on every
//! strategy.

use std::fmt;
use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::constants::FIXED_ONE;

/// The seed stochastic sampling uses unless told otherwise.
pub const DEFAULT_SEED: u64 = 0x7472_617a_6f00_0001;

/// Most samples per axis for supersampling and jittered sampling.
pub const MAX_GRID: u32 = 16;
/// Most samples per pixel for plain random sampling.
pub const MAX_RANDOM: u32 = 256;

/// How samples inside one pixel are weighted.
///
/// Offsets `d` are measured from the pixel centre, in pixels, per axis;
/// the 2D weight is the product of the axis weights (box, tent) or the
/// radial Gaussian. Weights are normalised to sum to 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Filter {
    /// Every sample counts the same: unweighted area sampling.
    Box,
    /// `max(0, 1 - |d| / r)` per axis with `r = (n + 1) / (2n)` for an
    /// n-per-axis grid (`r = 1` for random samples): the outermost
    /// sub-pixels weigh `1 / (n + 1)` of the central one; n = 3 gives the
    /// classic 1-2-1 mask.
    Tent,
    /// `exp(-|d|^2 / (2 sigma^2))` with sigma = 0.5 px: the central
    /// sub-pixels count most, the corners about 37 % of the centre.
    Gaussian,
}

impl Filter {
    pub const ALL: [Filter; 3] = [Filter::Box, Filter::Tent, Filter::Gaussian];

    pub fn name(self) -> &'static str {
        match self {
            Filter::Box => "box",
            Filter::Tent => "tent",
            Filter::Gaussian => "gaussian",
        }
    }

    /// The unnormalised weight of a sample at offset `(dx, dy)` from the
    /// pixel centre; `n` is the samples per axis (0 for random positions).
    pub fn weight(self, dx: f64, dy: f64, n: u32) -> f64 {
        match self {
            Filter::Box => 1.0,
            Filter::Tent => {
                let r = if n == 0 {
                    1.0
                } else {
                    f64::from(n + 1) / f64::from(2 * n)
                };
                (1.0 - dx.abs() / r).max(0.0) * (1.0 - dy.abs() / r).max(0.0)
            }
            Filter::Gaussian => {
                const SIGMA: f64 = 0.5;
                (-(dx * dx + dy * dy) / (2.0 * SIGMA * SIGMA)).exp()
            }
        }
    }
}

impl FromStr for Filter {
    type Err = String;
    fn from_str(s: &str) -> Result<Filter, String> {
        Filter::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| format!("unknown filter '{s}' (box, tent or gaussian)"))
    }
}

/// One sample: its offset from the pixel centre, in pixels (a multiple of
/// 1/FIXED_ONE inside (-0.5, 0.5)), and its normalised weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub dx: f64,
    pub dy: f64,
    pub weight: f64,
}

/// An anti-aliasing method.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// One sample at the pixel centre.
    None,
    /// An n x n regular grid per pixel, rendered into an n-times larger
    /// target (tiled where that exceeds the device), then filtered.
    Supersample { n: u32, filter: Filter },
    /// Exact analytic area coverage (2D); each pixel's colour weighs what
    /// is visible of each object by the fraction of the pixel it covers.
    Area,
    /// Area coverage blended object by object, as most vector renderers
    /// do; it shows the conflation artifact along shared edges.
    AreaConflated,
    /// One seeded random position in each cell of an n x n grid.
    Jittered { n: u32, filter: Filter },
    /// `count` seeded positions uniformly in the pixel.
    Random { count: u32, filter: Filter },
    /// The graphics pipeline's multisampling at the device's standard
    /// sample positions.
    Msaa { samples: u32 },
    /// Explicit sample positions, box-filtered: how tests reproduce MSAA's
    /// pattern on strategies that do not multisample.
    Pattern(Vec<[f64; 2]>),
}

/// A method plus the seed of its random positions.
#[derive(Clone, Debug, PartialEq)]
pub struct Antialias {
    pub method: Method,
    pub seed: u64,
}

impl Default for Antialias {
    fn default() -> Antialias {
        Antialias {
            method: Method::None,
            seed: DEFAULT_SEED,
        }
    }
}

/// Vulkan's standard 4-sample positions (`VkSampleCountFlagBits` 4, the
/// spec's "standard sample locations" table), relative to the pixel's
/// top-left corner.
pub const STANDARD_4: [[f64; 2]; 4] = [
    [0.375, 0.125],
    [0.875, 0.375],
    [0.125, 0.625],
    [0.625, 0.875],
];

impl Antialias {
    pub fn new(method: Method) -> Antialias {
        Antialias {
            method,
            seed: DEFAULT_SEED,
        }
    }

    pub fn with_seed(mut self, seed: u64) -> Antialias {
        self.seed = seed;
        self
    }

    /// True when the image is the one-sample-per-pixel image.
    pub fn is_point_sampled(&self) -> bool {
        matches!(self.method, Method::None | Method::Supersample { n: 1, .. })
    }

    /// Whether lines are drawn as their one-pixel-thick region (see
    /// `aa::region`): whenever a pixel gets more than its centre sample.
    pub fn lines_as_regions(&self) -> bool {
        !self.is_point_sampled() && !matches!(self.method, Method::Msaa { .. })
    }

    /// Samples per pixel.
    pub fn samples_per_pixel(&self) -> u32 {
        match &self.method {
            Method::None | Method::Area | Method::AreaConflated => 1,
            Method::Supersample { n, .. } | Method::Jittered { n, .. } => n * n,
            Method::Random { count, .. } => *count,
            Method::Msaa { samples } => *samples,
            Method::Pattern(p) => p.len() as u32,
        }
    }

    /// The sample positions and weights, for the sampling methods (empty
    /// for `None`, area sampling and MSAA). Deterministic for a seed.
    pub fn samples(&self) -> Vec<Sample> {
        let (raw, n, filter): (Vec<[f64; 2]>, u32, Filter) = match &self.method {
            Method::None | Method::Area | Method::AreaConflated | Method::Msaa { .. } => {
                return Vec::new()
            }
            Method::Supersample { n, filter } => (grid(*n, |_, _| [0.5, 0.5]), *n, *filter),
            Method::Jittered { n, filter } => {
                let mut rng = Pcg64::seed_from_u64(self.seed);
                (
                    grid(*n, |_, _| [rng.random::<f64>(), rng.random::<f64>()]),
                    *n,
                    *filter,
                )
            }
            Method::Random { count, filter } => {
                let mut rng = Pcg64::seed_from_u64(self.seed);
                let p = (0..*count)
                    .map(|_| [rng.random::<f64>(), rng.random::<f64>()])
                    .collect();
                (p, 0, *filter)
            }
            Method::Pattern(p) => (p.clone(), 0, Filter::Box),
        };
        let mut samples: Vec<Sample> = raw
            .into_iter()
            .map(|[x, y]| {
                let (dx, dy) = (quantise(x - 0.5), quantise(y - 0.5));
                Sample {
                    dx,
                    dy,
                    weight: filter.weight(dx, dy, n),
                }
            })
            .collect();
        let total: f64 = samples.iter().map(|s| s.weight).sum();
        for s in &mut samples {
            s.weight /= total;
        }
        samples
    }
}

/// Positions in an n x n grid of cells: `at(i, j)` gives the position
/// inside cell (i, j) as fractions of the cell, row-major.
fn grid(n: u32, mut at: impl FnMut(u32, u32) -> [f64; 2]) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let [fx, fy] = at(i, j);
            out.push([
                (f64::from(i) + fx) / f64::from(n),
                (f64::from(j) + fy) / f64::from(n),
            ]);
        }
    }
    out
}

/// To the nearest sub-pixel step, kept strictly inside the pixel.
fn quantise(d: f64) -> f64 {
    let step = f64::from(FIXED_ONE);
    let q = (d * step).round() / step;
    q.clamp(-0.5 + 1.0 / step, 0.5 - 1.0 / step)
}

impl fmt::Display for Antialias {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.method {
            Method::None => write!(f, "none"),
            Method::Supersample { n, filter } => write!(f, "ssaa:{n}:{}", filter.name()),
            Method::Area => write!(f, "area"),
            Method::AreaConflated => write!(f, "area-conflated"),
            Method::Jittered { n, filter } => write!(f, "jitter:{n}:{}", filter.name()),
            Method::Random { count, filter } => write!(f, "random:{count}:{}", filter.name()),
            Method::Msaa { samples } => write!(f, "msaa:{samples}"),
            Method::Pattern(p) => write!(f, "pattern:{}", p.len()),
        }
    }
}

/// The syntax `--aa` and `antialias` take.
pub const SYNTAX: &str = "none | ssaa:N[:FILTER] (N 1..=16) | jitter:N[:FILTER] (N x N cells, 1..=16) | random:COUNT[:FILTER] (1..=256) | area | area-conflated | msaa:4; FILTER is box (default), tent or gaussian";

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        let bad = || format!("'{s}' is not an anti-aliasing method ({SYNTAX})");
        let mut parts = s.split(':');
        let kind = parts.next().unwrap_or_default();
        let count = |p: Option<&str>, max: u32| -> Result<u32, String> {
            let v: u32 = p.ok_or_else(bad)?.parse().map_err(|_| bad())?;
            if (1..=max).contains(&v) {
                Ok(v)
            } else {
                Err(format!("'{s}': the sample count must be in 1..={max}"))
            }
        };
        let filter = |p: Option<&str>| -> Result<Filter, String> {
            p.map_or(Ok(Filter::Box), |f| {
                f.parse().map_err(|e: String| format!("'{s}': {e}"))
            })
        };
        let method = match kind {
            "none" => Method::None,
            "area" => Method::Area,
            "area-conflated" => Method::AreaConflated,
            "ssaa" => Method::Supersample {
                n: count(parts.next(), MAX_GRID)?,
                filter: filter(parts.next())?,
            },
            "jitter" => Method::Jittered {
                n: count(parts.next(), MAX_GRID)?,
                filter: filter(parts.next())?,
            },
            "random" => Method::Random {
                count: count(parts.next(), MAX_RANDOM)?,
                filter: filter(parts.next())?,
            },
            "msaa" => {
                let samples = count(parts.next(), 64)?;
                if samples != 4 {
                    return Err(format!(
                        "'{s}': msaa takes 4 samples (the count every Vulkan device supports besides 1)"
                    ));
                }
                Method::Msaa { samples }
            }
            _ => return Err(bad()),
        };
        if parts.next().is_some() {
            return Err(bad());
        }
        Ok(method)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints() {
        for s in [
            "none",
            "ssaa:4:tent",
            "jitter:3:gaussian",
            "random:16:box",
            "area",
            "msaa:4",
        ] {
            let m: Method = s.parse().unwrap();
            let text = Antialias::new(m).to_string();
            assert!(
                s == "none" || s == "area" || s == "msaa:4" || text == s,
                "{s} -> {text}"
            );
        }
        assert_eq!(
            "ssaa:2".parse::<Method>().unwrap(),
            Method::Supersample {
                n: 2,
                filter: Filter::Box
            }
        );
        for bad in [
            "ssaa",
            "ssaa:0",
            "ssaa:17",
            "ssaa:2:cubic",
            "jitter:x",
            "msaa:8",
            "fxaa",
            "ssaa:2:box:1",
            "random:257",
        ] {
            assert!(bad.parse::<Method>().is_err(), "{bad}");
        }
    }

    #[test]
    fn weights_sum_to_one_and_favour_the_centre() {
        for filter in Filter::ALL {
            let s = Antialias::new(Method::Supersample { n: 3, filter }).samples();
            assert_eq!(s.len(), 9);
            let total: f64 = s.iter().map(|s| s.weight).sum();
            assert!((total - 1.0).abs() < 1e-12);
            let centre = s[4].weight;
            assert!(s.iter().all(|x| x.weight <= centre + 1e-15));
            if filter != Filter::Box {
                assert!(s[0].weight < centre);
            }
        }
        // The tent over 3 x 3 is the 1-2-1 mask, up to the offsets'
        // quantisation to 1/256 (85/256 instead of 1/3): exactly the tent
        // at the quantised offset, and within 1 % of the ideal mask.
        let t = Antialias::new(Method::Supersample {
            n: 3,
            filter: Filter::Tent,
        })
        .samples();
        let d = t[0].dx.abs();
        assert_eq!(d, 85.0 / 256.0);
        let axis = 1.0 - d / (2.0 / 3.0);
        assert!((t[4].weight / t[0].weight - 1.0 / (axis * axis)).abs() < 1e-12);
        assert!((t[4].weight / t[1].weight - 1.0 / axis).abs() < 1e-12);
        assert!((t[4].weight / t[0].weight / 4.0 - 1.0).abs() < 0.01);
        assert!((t[4].weight / t[1].weight / 2.0 - 1.0).abs() < 0.01);
    }

    #[test]
    fn grid_offsets_lie_on_the_subpixel_grid() {
        let s = Antialias::new(Method::Supersample {
            n: 4,
            filter: Filter::Box,
        })
        .samples();
        let xs: Vec<f64> = s.iter().take(4).map(|s| s.dx).collect();
        assert_eq!(xs, vec![-0.375, -0.125, 0.125, 0.375]);
        for s in &s {
            assert_eq!((s.dx * 256.0).fract(), 0.0);
        }
    }

    #[test]
    fn jitter_is_seeded_and_stratified() {
        let a = Antialias::new(Method::Jittered {
            n: 4,
            filter: Filter::Box,
        });
        assert_eq!(a.samples(), a.samples());
        let b = a.clone().with_seed(7);
        assert_ne!(a.samples(), b.samples());
        for (k, s) in a.samples().iter().enumerate() {
            let (i, j) = ((k % 4) as f64, (k / 4) as f64);
            let (x, y) = (s.dx + 0.5, s.dy + 0.5);
            assert!(x >= i / 4.0 - 1e-9 && x <= (i + 1.0) / 4.0 + 1e-9);
            assert!(y >= j / 4.0 - 1e-9 && y <= (j + 1.0) / 4.0 + 1e-9);
        }
    }
}
