//! Scenes: what to draw, already validated and snapped.
//!
//! A `Scene2D` is the one input every raster strategy receives. Loading
//! (`file`) does all checking and snapping, so the strategies can assume
//! finite, in-range, fixed-point data and agree bit for bit.

pub mod examples;
pub mod file;
pub mod file3d;
pub mod gltf;
pub mod load;
pub mod mesh;
pub mod normals;
pub mod obj;
pub mod patches;
pub mod polygon;
pub mod settings;
pub mod source;
pub mod space;
pub mod texture;

/// An 8-bit sRGB-less colour; alpha is always opaque.
pub type Rgb = [u8; 3];

/// Which line algorithm draws a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LineAlgorithm {
    /// Integer Bresenham whose ties follow the Vulkan pipeline on lavapipe.
    Bresenham,
    /// Textbook integer Bresenham (E >= 0 steps the minor axis).
    BresenhamClassic,
    /// Bresenham with a float error term: e += m; if e >= 0.5 { step; e -= 1 }.
    BresenhamFloat,
    /// Digital differential analyser: y += m each step, rounded.
    Dda,
}

impl LineAlgorithm {
    pub const ALL: [LineAlgorithm; 4] = [
        LineAlgorithm::Bresenham,
        LineAlgorithm::BresenhamClassic,
        LineAlgorithm::BresenhamFloat,
        LineAlgorithm::Dda,
    ];

    pub fn name(self) -> &'static str {
        match self {
            LineAlgorithm::Bresenham => "bresenham",
            LineAlgorithm::BresenhamClassic => "bresenham-classic",
            LineAlgorithm::BresenhamFloat => "bresenham-float",
            LineAlgorithm::Dda => "dda",
        }
    }

    /// The code the compute shaders switch on.
    pub fn code(self) -> u32 {
        use crate::constants::*;
        match self {
            LineAlgorithm::Bresenham => ALGO_BRESENHAM,
            LineAlgorithm::BresenhamClassic => ALGO_BRESENHAM_CLASSIC,
            LineAlgorithm::BresenhamFloat => ALGO_BRESENHAM_FLOAT,
            LineAlgorithm::Dda => ALGO_DDA,
        }
    }
}

/// Polygon fill rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FillRule {
    EvenOdd,
    NonZero,
}

impl FillRule {
    pub fn code(self) -> u32 {
        match self {
            FillRule::EvenOdd => crate::constants::RULE_EVEN_ODD,
            FillRule::NonZero => crate::constants::RULE_NON_ZERO,
        }
    }
}

/// A line between two pixel indices; pixel (x, y) has its centre at
/// (x + 0.5, y + 0.5). Half-open: the `to` pixel is not drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    pub from: [i32; 2],
    pub to: [i32; 2],
    pub algorithm: LineAlgorithm,
    pub color: Rgb,
}

/// A closed polygon, vertices in fixed point (1/`FIXED_ONE` pixel), y down.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    pub points: Vec<[i32; 2]>,
    pub rule: FillRule,
    pub color: Rgb,
}

/// Which circle algorithm draws a circle (see `raster::cpu::circle`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CircleAlgorithm {
    /// Sampling the explicit function y = ±√(r² − x²) once per column: gaps
    /// where the slope is steeper than 1.
    Explicit,
    /// Euler's method on x' = −y, y' = x in fixed point, step 2^−n with
    /// 2^(n−1) <= r < 2^n: the incremental (DDA) circle, which spirals out.
    Dda,
    /// The midpoint (Bresenham) circle in integers, one octant mirrored 8 ways.
    Midpoint,
}

impl CircleAlgorithm {
    pub const ALL: [CircleAlgorithm; 3] = [
        CircleAlgorithm::Explicit,
        CircleAlgorithm::Dda,
        CircleAlgorithm::Midpoint,
    ];

    pub fn name(self) -> &'static str {
        match self {
            CircleAlgorithm::Explicit => "explicit",
            CircleAlgorithm::Dda => "dda",
            CircleAlgorithm::Midpoint => "midpoint",
        }
    }

    /// The code the circle shader switches on.
    pub fn code(self) -> u32 {
        use crate::constants::*;
        match self {
            CircleAlgorithm::Explicit => CIRCLE_EXPLICIT,
            CircleAlgorithm::Dda => CIRCLE_DDA,
            CircleAlgorithm::Midpoint => CIRCLE_MIDPOINT,
        }
    }
}

/// A circle or arc of whole-pixel radius about a pixel (its pixels are the
/// centre's index plus integer offsets).
#[derive(Clone, Debug, PartialEq)]
pub struct Circle {
    pub center: [i32; 2],
    /// `1..=MAX_CIRCLE_RADIUS`.
    pub radius: i32,
    pub algorithm: CircleAlgorithm,
    /// `[start, end]` in degrees from +x toward +y (y down: clockwise on
    /// screen), `start < end <= start + 360`; None: the whole circle.
    pub arc: Option<[f64; 2]>,
    pub color: Rgb,
}

/// One drawable, in drawing order.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Line(Line),
    Polygon(Polygon),
    Circle(Circle),
}

impl Shape {
    pub fn color(&self) -> Rgb {
        match self {
            Shape::Line(l) => l.color,
            Shape::Polygon(p) => p.color,
            Shape::Circle(c) => c.color,
        }
    }
}

/// A validated 2D scene: later shapes are drawn over earlier ones.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene2D {
    pub width: u32,
    pub height: u32,
    pub background: Rgb,
    pub shapes: Vec<Shape>,
    /// Draw only inside this rectangle of the target, [x0, x1) x [y0, y1)
    /// in pixels (a scissor; the background still fills the target). None:
    /// the whole target. The 3D wireframe uses it for its viewport.
    pub clip: Option<[u32; 4]>,
}

impl Scene2D {
    /// The line algorithms other than Bresenham that the scene's lines use,
    /// sorted, and how many lines use them.
    pub fn non_bresenham_lines(&self) -> (Vec<&'static str>, usize) {
        let mut names: Vec<&'static str> = self
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Line(l) if l.algorithm != LineAlgorithm::Bresenham => {
                    Some(l.algorithm.name())
                }
                _ => None,
            })
            .collect();
        let n = names.len();
        names.sort();
        names.dedup();
        (names, n)
    }

    /// The scene with every line drawn by `algorithm` (itself when None).
    pub fn with_lines_as(&self, algorithm: Option<LineAlgorithm>) -> std::borrow::Cow<'_, Scene2D> {
        match algorithm {
            None => std::borrow::Cow::Borrowed(self),
            Some(algorithm) => {
                let mut s = self.clone();
                for shape in &mut s.shapes {
                    if let Shape::Line(l) = shape {
                        l.algorithm = algorithm;
                    }
                }
                std::borrow::Cow::Owned(s)
            }
        }
    }

    /// The drawable rectangle, [x0, y0, x1, y1), cut to the target.
    pub fn clip_rect(&self) -> [u32; 4] {
        let [x0, y0, x1, y1] = self.clip.unwrap_or([0, 0, self.width, self.height]);
        let (x1, y1) = (x1.min(self.width), y1.min(self.height));
        [x0.min(x1), y0.min(y1), x1, y1]
    }
}

/// How far (pixels) outside the target a coordinate may lie: x in
/// `-COORD_MARGIN..=width + COORD_MARGIN`, y likewise. It bounds every edge
/// to 2^15 pixels, which the compute path's integer stepping and the line
/// set-up are sized for. (The graphics path has a further limit: all
/// vertices and the target must fit in one maxViewportDimensions-sized
/// viewport, or it reports an error rather than rasterize inexactly.)
pub const COORD_MARGIN: i32 = 8192;

/// The largest circle radius (pixels): the compute pass draws a circle in
/// one invocation, and the DDA's 2π·2^n steps must stay within its loop
/// budget (about 25 700 steps at this radius).
pub const MAX_CIRCLE_RADIUS: i32 = 2048;

/// Rounds to the fixed-point grid, half to even. Every path then receives
/// these exact values, so no driver rounds a polygon vertex again.
pub fn snap(v: f64) -> i32 {
    let scaled = v * f64::from(crate::constants::FIXED_ONE);
    scaled.round_ties_even() as i32
}
