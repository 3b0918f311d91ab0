//! The 2D toolbox keys of scene files: per-shape `transform` lists, the
//! world `window` and its `viewport`, and `[[circles]]`.
//!
//! Why here and not in the rasterizers: every strategy receives the same
//! snapped [`Scene2D`], so transforms, the window mapping and clipping all
//! happen once, in f64, while loading; the result is ordinary lines,
//! polygons and circles in pixels.
//!
//! Rounding rule for line end points. A line end point stands for its
//! pixel's centre (index + ½). Its transforms (and, in a windowed scene,
//! the mapping) move that point; the end point drawn is the pixel that
//! contains the result: index = ⌊x⌋, i.e. the transformed index rounded
//! half up. Results that are NaN, infinite or outside the coordinate range
//! are errors naming the shape's `transform`.

use glam::{DMat3, DVec2};
use serde::Deserialize;

use super::{rgb, Checker, Color, Num, Point, SceneError, DEFAULT_COLOR, DEFAULT_RULE};
use crate::constants::{FIXED_ONE, MAX_POLYGON_POINTS};
use crate::geom::cohen_sutherland;
use crate::geom::transform2d::{apply, compose2, Transform2};
use crate::geom::viewport::{clip_polygon_to_pixels, WindowMap};
use crate::scene::source::show;
use crate::scene::{
    Circle, CircleAlgorithm, FillRule, Line, LineAlgorithm, Polygon, MAX_CIRCLE_RADIUS,
};

/// One entry of a `transform` list: exactly one of `translate`, `scale`,
/// `rotate` (degrees), `reflect` (the mirror line's angle, degrees), with
/// `about` (scale, rotate) or `through` (reflect), both default [0, 0].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTransform {
    translate: Option<Point>,
    scale: Option<Point>,
    rotate: Option<Num>,
    reflect: Option<Num>,
    about: Option<Point>,
    through: Option<Point>,
}

/// A `[[circles]]` entry.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCircle {
    pub(super) center: Point,
    pub(super) radius: Num,
    pub(super) algorithm: Option<CircleAlgorithm>,
    pub(super) arc: Option<Vec<Num>>,
    pub(super) color: Option<Color>,
}

/// `algorithm` of a `[[shapes]]` entry: a line's or a circle's, checked
/// against the kind afterwards.
#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum AnyAlgorithm {
    Bresenham,
    BresenhamClassic,
    BresenhamFloat,
    Dda,
    Explicit,
    Midpoint,
}

const DEFAULT_CIRCLE: CircleAlgorithm = CircleAlgorithm::Midpoint;

fn num(n: Num) -> f64 {
    match n {
        Num::Int(i) => i as f64,
        Num::Float(f) => f,
    }
}

/// Largest |coordinate| (pixels) a mapped polygon point may have before it
/// is clipped: the fixed-point clip then stays well inside i64.
const MAX_MAPPED: f64 = (1u64 << 40) as f64;

impl Checker<'_> {
    pub(super) fn line_algorithm(
        &self,
        path: &str,
        a: Option<AnyAlgorithm>,
    ) -> Result<Option<LineAlgorithm>, SceneError> {
        Ok(match a {
            None => None,
            Some(AnyAlgorithm::Bresenham) => Some(LineAlgorithm::Bresenham),
            Some(AnyAlgorithm::BresenhamClassic) => Some(LineAlgorithm::BresenhamClassic),
            Some(AnyAlgorithm::BresenhamFloat) => Some(LineAlgorithm::BresenhamFloat),
            Some(AnyAlgorithm::Dda) => Some(LineAlgorithm::Dda),
            Some(AnyAlgorithm::Explicit | AnyAlgorithm::Midpoint) => {
                return Err(self.invalid(
                    format!("{path}.algorithm"),
                    "is a circle algorithm; a line takes bresenham, bresenham-classic, \
                     bresenham-float or dda",
                ))
            }
        })
    }

    pub(super) fn circle_algorithm(
        &self,
        path: &str,
        a: Option<AnyAlgorithm>,
    ) -> Result<Option<CircleAlgorithm>, SceneError> {
        Ok(match a {
            None => None,
            Some(AnyAlgorithm::Explicit) => Some(CircleAlgorithm::Explicit),
            Some(AnyAlgorithm::Dda) => Some(CircleAlgorithm::Dda),
            Some(AnyAlgorithm::Midpoint) => Some(CircleAlgorithm::Midpoint),
            Some(_) => {
                return Err(self.invalid(
                    format!("{path}.algorithm"),
                    "is a line algorithm; a circle takes explicit, dda or midpoint",
                ))
            }
        })
    }

    /// The checked `window` and `viewport` keys.
    pub(super) fn window_map(
        &self,
        window: Option<Vec<Num>>,
        viewport: Option<Vec<Num>>,
    ) -> Result<Option<WindowMap>, SceneError> {
        let Some(window) = window else {
            if viewport.is_some() {
                return Err(self.invalid(
                    "viewport",
                    "needs a `window` (the world rectangle it shows)",
                ));
            }
            return Ok(None);
        };
        if window.len() != 4 {
            return Err(self.invalid(
                "window",
                format!(
                    "expected [u_min, v_min, u_max, v_max], got {} numbers",
                    window.len()
                ),
            ));
        }
        let mut w = [0.0; 4];
        for (i, n) in window.into_iter().enumerate() {
            w[i] = num(n);
            self.finite(&format!("window[{i}]"), w[i])?;
        }
        for (axis, (lo, hi)) in [("u", (w[0], w[2])), ("v", (w[1], w[3]))] {
            if hi <= lo {
                return Err(self.invalid(
                    "window",
                    format!(
                        "{axis}_max ({}) must be greater than {axis}_min ({}): the window has no area",
                        show(hi),
                        show(lo)
                    ),
                ));
            }
            if !(hi - lo).is_finite() {
                return Err(self.invalid(
                    "window",
                    format!("its {axis} extent {axis}_max - {axis}_min overflows"),
                ));
            }
        }
        let [width, height] = self.extent;
        let viewport = match viewport {
            None => [0, 0, width, height],
            Some(v) => self.viewport(v)?,
        };
        Ok(Some(WindowMap {
            window: w,
            viewport,
        }))
    }

    fn viewport(&self, v: Vec<Num>) -> Result<[u32; 4], SceneError> {
        if v.len() != 4 {
            return Err(self.invalid(
                "viewport",
                format!("expected [x, y, width, height], got {} numbers", v.len()),
            ));
        }
        let [tw, th] = self.extent;
        let mut out = [0u32; 4];
        for (i, n) in v.into_iter().enumerate() {
            let path = format!("viewport[{i}]");
            let value = match n {
                Num::Int(k) => k,
                Num::Float(f) => {
                    self.finite(&path, f)?;
                    if f.fract() != 0.0 {
                        return Err(self.invalid(
                            path,
                            format!("{} is not an integer: the viewport is in pixels", show(f)),
                        ));
                    }
                    f as i64
                }
            };
            let (name, lo, hi) = match i {
                0 => ("x", 0, i64::from(tw) - 1),
                1 => ("y", 0, i64::from(th) - 1),
                2 => ("width", 1, i64::from(tw)),
                _ => ("height", 1, i64::from(th)),
            };
            if !(lo..=hi).contains(&value) {
                return Err(self.invalid(
                    path,
                    format!("{value} is not a valid viewport {name} ({lo}..={hi})"),
                ));
            }
            out[i] = value as u32;
        }
        if out[0] + out[2] > tw || out[1] + out[3] > th {
            return Err(self.invalid(
                "viewport",
                format!(
                    "[{}, {}, {}, {}] reaches outside the {tw}x{th} target",
                    out[0], out[1], out[2], out[3]
                ),
            ));
        }
        Ok(out)
    }

    fn point(&self, path: &str, Point([x, y]): Point) -> Result<DVec2, SceneError> {
        let p = DVec2::new(num(x), num(y));
        self.finite(&format!("{path}[0]"), p.x)?;
        self.finite(&format!("{path}[1]"), p.y)?;
        Ok(p)
    }

    /// A `transform` list composed into one matrix (None: no list).
    fn transforms(
        &self,
        path: &str,
        list: Option<Vec<RawTransform>>,
    ) -> Result<Option<DMat3>, SceneError> {
        let Some(list) = list else {
            return Ok(None);
        };
        let mut steps = Vec::with_capacity(list.len());
        for (i, t) in list.into_iter().enumerate() {
            let at = format!("{path}.transform[{i}]");
            let ops = [
                t.translate.is_some(),
                t.scale.is_some(),
                t.rotate.is_some(),
                t.reflect.is_some(),
            ];
            if ops.iter().filter(|&&o| o).count() != 1 {
                return Err(
                    self.invalid(at, "give exactly one of translate, scale, rotate, reflect")
                );
            }
            let fixed = |key: &str, p: Option<Point>| match p {
                Some(p) => self.point(&format!("{at}.{key}"), p),
                None => Ok(DVec2::ZERO),
            };
            let angle = |key: &str, n: Num| {
                let a = num(n);
                self.finite(&format!("{at}.{key}"), a).map(|()| a)
            };
            if t.through.is_some() && t.reflect.is_none() {
                return Err(self.invalid(format!("{at}.through"), "only a reflect takes `through`"));
            }
            if t.about.is_some() && t.scale.is_none() && t.rotate.is_none() {
                return Err(self.invalid(
                    format!("{at}.about"),
                    "only a scale or a rotate takes `about`",
                ));
            }
            let step = if let Some(d) = t.translate {
                Transform2::Translate(self.point(&format!("{at}.translate"), d)?)
            } else if let Some(f) = t.scale {
                Transform2::Scale {
                    factors: self.point(&format!("{at}.scale"), f)?,
                    about: fixed("about", t.about)?,
                }
            } else if let Some(a) = t.rotate {
                Transform2::Rotate {
                    degrees: angle("rotate", a)?,
                    about: fixed("about", t.about)?,
                }
            } else {
                Transform2::Reflect {
                    degrees: angle("reflect", t.reflect.unwrap_or_default())?,
                    through: fixed("through", t.through)?,
                }
            };
            steps.push(step);
        }
        compose2(&steps)
            .map(Some)
            .map_err(|e| self.invalid(format!("{path}.transform"), e.to_string()))
    }

    /// A pixel index from a moved end point (module docs: ⌊x⌋).
    fn moved_index(&self, path: &str, key: &str, q: DVec2) -> Result<[i32; 2], SceneError> {
        let at = format!("{path}.transform");
        if !q.is_finite() {
            return Err(self.invalid(
                at,
                format!(
                    "moves `{key}` to a point that is not finite ({}, {})",
                    q.x, q.y
                ),
            ));
        }
        let mut out = [0; 2];
        for axis in 0..2 {
            let (lo, hi) = self.coord_range(axis);
            let v = q[axis].floor();
            if v < lo as f64 || v > (hi - 1) as f64 {
                return Err(self.invalid(
                    at,
                    format!(
                        "moves `{key}` to pixel index {} on {}, outside {lo}..={} (COORD_MARGIN)",
                        show(v),
                        ["x", "y"][axis],
                        hi - 1
                    ),
                ));
            }
            out[axis] = v as i32;
        }
        Ok(out)
    }

    /// A line with a transform list, or in a windowed scene (world
    /// coordinates, clipped to the window by Cohen-Sutherland). None when
    /// nothing of it is left inside the window.
    pub(super) fn placed_line(
        &self,
        path: &str,
        from: Point,
        to: Point,
        transform: Option<Vec<RawTransform>>,
        algorithm: Option<LineAlgorithm>,
        color: Option<Color>,
    ) -> Result<Option<Line>, SceneError> {
        let m = self.transforms(path, transform)?.unwrap_or(DMat3::IDENTITY);
        let ends = match self.window {
            None => {
                // pixel indices: the centre is index + ½
                let a = self.pixel_index(&format!("{path}.from[0]"), from.0[0], 0)?;
                let b = self.pixel_index(&format!("{path}.from[1]"), from.0[1], 1)?;
                let c = self.pixel_index(&format!("{path}.to[0]"), to.0[0], 0)?;
                let d = self.pixel_index(&format!("{path}.to[1]"), to.0[1], 1)?;
                let centre = |x: i32, y: i32| DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                Some((apply(&m, centre(a, b)), apply(&m, centre(c, d))))
            }
            Some(w) => {
                let p0 = apply(&m, self.point(&format!("{path}.from"), from)?);
                let p1 = apply(&m, self.point(&format!("{path}.to"), to)?);
                if !p0.is_finite() || !p1.is_finite() {
                    return Err(self.invalid(
                        format!("{path}.transform"),
                        "moves an end point to a point that is not finite",
                    ));
                }
                cohen_sutherland(p0, p1, &w.window_rect()).map(|(a, b)| (w.map(a), w.map(b)))
            }
        };
        let Some((a, b)) = ends else {
            return Ok(None);
        };
        Ok(Some(Line {
            from: self.moved_index(path, "from", a)?,
            to: self.moved_index(path, "to", b)?,
            algorithm: algorithm.unwrap_or(super::DEFAULT_ALGORITHM),
            color: rgb(color, DEFAULT_COLOR),
        }))
    }

    /// A polygon with a transform list, or in a windowed scene (mapped,
    /// snapped, then clipped to the viewport's pixels: `geom::viewport`).
    /// None when nothing of it is left inside.
    pub(super) fn placed_polygon(
        &self,
        path: &str,
        points: Vec<Point>,
        transform: Option<Vec<RawTransform>>,
        rule: Option<FillRule>,
        color: Option<Color>,
    ) -> Result<Option<Polygon>, SceneError> {
        let n = points.len();
        if !(3..=MAX_POLYGON_POINTS as usize).contains(&n) {
            // the plain checks word these errors
            return self.polygon(path, points, rule, color).map(Some);
        }
        let m = self.transforms(path, transform)?.unwrap_or(DMat3::IDENTITY);
        let one = f64::from(FIXED_ONE);
        let mut fixed = Vec::with_capacity(n);
        for (i, p) in points.into_iter().enumerate() {
            let at = format!("{path}.points[{i}]");
            let mut q = apply(&m, self.point(&at, p)?);
            if let Some(w) = self.window {
                q = w.map(q);
            }
            if !q.is_finite() || q.x.abs() > MAX_MAPPED || q.y.abs() > MAX_MAPPED {
                return Err(self.invalid(
                    format!("{path}.transform"),
                    format!(
                        "moves points[{i}] to ({}, {}) px, not finite or beyond 2^40",
                        q.x, q.y
                    ),
                ));
            }
            fixed.push([
                (q.x * one).round_ties_even() as i64,
                (q.y * one).round_ties_even() as i64,
            ]);
        }
        if let Some(w) = self.window {
            let [x0, y0, x1, y1] = w.clip().map(i64::from);
            fixed = clip_polygon_to_pixels(&fixed, [x0, y0, x1, y1]);
            if fixed.len() < 3 {
                return Ok(None);
            }
            if fixed.len() > MAX_POLYGON_POINTS as usize {
                return Err(self.invalid(
                    format!("{path}.points"),
                    format!(
                        "clipped to the window, the polygon has {} points, more than {MAX_POLYGON_POINTS}",
                        fixed.len()
                    ),
                ));
            }
        }
        let mut out = Vec::with_capacity(fixed.len());
        for (i, q) in fixed.into_iter().enumerate() {
            let mut p = [0; 2];
            for axis in 0..2 {
                let (lo, hi) = self.coord_range(axis);
                let (lo, hi) = (lo * i64::from(FIXED_ONE), hi * i64::from(FIXED_ONE));
                if !(lo..=hi).contains(&q[axis]) {
                    return Err(self.invalid(
                        format!("{path}.transform"),
                        format!(
                            "puts point {i} of the polygon drawn at {} px on {}, outside the \
                             coordinate range (COORD_MARGIN)",
                            show(q[axis] as f64 / one),
                            ["x", "y"][axis]
                        ),
                    ));
                }
                p[axis] = q[axis] as i32;
            }
            out.push(p);
        }
        Ok(Some(Polygon {
            points: out,
            rule: rule.unwrap_or(DEFAULT_RULE),
            color: rgb(color, DEFAULT_COLOR),
        }))
    }

    /// A circle: centre and radius in pixels (integers), or in world units
    /// in a windowed scene (the centre mapped and taken as its pixel, the
    /// radius scaled, which needs the same scale on both axes).
    pub(super) fn circle(&self, path: &str, c: RawCircle) -> Result<Circle, SceneError> {
        let (center, radius, flip) = match self.window {
            None => {
                let Point([x, y]) = c.center;
                let center = [
                    self.pixel_index(&format!("{path}.center[0]"), x, 0)?,
                    self.pixel_index(&format!("{path}.center[1]"), y, 1)?,
                ];
                let r = match c.radius {
                    Num::Int(r) => r as f64,
                    Num::Float(f) => {
                        self.finite(&format!("{path}.radius"), f)?;
                        if f.fract() != 0.0 {
                            return Err(self.invalid(
                                format!("{path}.radius"),
                                format!("{} is not an integer: the radius is in pixels", show(f)),
                            ));
                        }
                        f
                    }
                };
                (center, r, false)
            }
            Some(w) => {
                let p = w.map(self.point(&format!("{path}.center"), c.center)?);
                let r = num(c.radius);
                self.finite(&format!("{path}.radius"), r)?;
                let (a, _) = w.affine();
                let (sx, sy) = (a.x.abs(), a.y.abs());
                if (sx - sy).abs() > 1e-9 * sx.max(sy) {
                    return Err(self.invalid(
                        path,
                        format!(
                            "the window maps x by {} px and y by {} px per unit: a circle would \
                             be an ellipse (give the window and viewport the same aspect ratio)",
                            show(sx),
                            show(sy)
                        ),
                    ));
                }
                let center = self.moved_index(path, "center", p).map_err(|_| {
                    self.invalid(
                        format!("{path}.center"),
                        "maps outside the coordinate range (COORD_MARGIN)",
                    )
                })?;
                (center, (r * sx).round(), true)
            }
        };
        if !(1.0..=f64::from(MAX_CIRCLE_RADIUS)).contains(&radius) {
            return Err(self.invalid(
                format!("{path}.radius"),
                format!(
                    "{} px is not a valid radius (1..={MAX_CIRCLE_RADIUS} px)",
                    show(radius)
                ),
            ));
        }
        let arc = match c.arc {
            None => None,
            Some(v) => {
                if v.len() != 2 {
                    return Err(self.invalid(
                        format!("{path}.arc"),
                        format!("expected [start, end] in degrees, got {} numbers", v.len()),
                    ));
                }
                let (a, b) = (num(v[0]), num(v[1]));
                self.finite(&format!("{path}.arc[0]"), a)?;
                self.finite(&format!("{path}.arc[1]"), b)?;
                if b <= a || b - a > 360.0 || a.abs() > 1e6 || b.abs() > 1e6 {
                    return Err(self.invalid(
                        format!("{path}.arc"),
                        format!(
                            "[{}, {}]: need start < end <= start + 360 (degrees, |angle| <= 1e6)",
                            show(a),
                            show(b)
                        ),
                    ));
                }
                // the y-up window turns angles over in the y-down target
                Some(if flip { [-b, -a] } else { [a, b] })
            }
        };
        Ok(Circle {
            center,
            radius: radius as i32,
            algorithm: c.algorithm.unwrap_or(DEFAULT_CIRCLE),
            arc,
            color: rgb(c.color, DEFAULT_COLOR),
        })
    }
}
