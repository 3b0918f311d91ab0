//! Scene files (TOML).
//!
//! [`parse`] turns the text of a scene file into a validated, snapped
//! [`Scene2D`]; [`load`] reads the file first. The format is described in
//! `docs/scene-format.md`.
//!
//! Loading happens in two steps. Serde (with `deny_unknown_fields` on every
//! table) checks the shape of the document: unknown or missing keys, wrong
//! types, colour components outside `0..=255`, unknown algorithm, rule and
//! kind names. Those errors carry the toml crate's line and column, and the
//! key path is recovered from the error's span. The checks serde cannot make
//! (target size, non-finite and out-of-range coordinates, point counts,
//! non-integer pixel indices, mixing the two shape forms) run afterwards and
//! name the exact field path. Every error displays as one line that starts
//! with the file name.

use std::path::Path;

mod toolbox;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

use super::source::{read_text, show, target_size, toml_error};
pub use super::source::{Limits, SceneError};
use super::{snap, FillRule, Line, LineAlgorithm, Polygon, Rgb, Scene2D, Shape, COORD_MARGIN};
use crate::constants::MAX_POLYGON_POINTS;

/// The 2D showcase scene (every line algorithm and both fill rules), built
/// in so tests and examples need no files.
pub const SHAPES_SCENE: &str = include_str!("../../assets/shapes.toml");

/// The file name errors in [`SHAPES_SCENE`] are reported under.
const SHAPES_SCENE_FILE: &str = "shapes.toml";

/// Reads and parses the scene file at `path`.
pub fn load(path: &Path, limits: &Limits) -> Result<Scene2D, SceneError> {
    let (file, text) = read_text(path)?;
    parse(&text, &file, limits)
}

/// Parses scene text; `file` is the name errors are reported under.
pub fn parse(text: &str, file: &str, limits: &Limits) -> Result<Scene2D, SceneError> {
    let raw: RawScene = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
    Checker {
        file,
        extent: [0, 0],
        window: None,
    }
    .scene(raw, limits)
}

/// The built-in 2D showcase ([`SHAPES_SCENE`]), checked against `limits`.
pub fn shapes_scene(limits: &Limits) -> Result<Scene2D, SceneError> {
    parse(SHAPES_SCENE, SHAPES_SCENE_FILE, limits)
}

// ---------------------------------------------------------------------------
// The document as serde sees it.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    width: i64,
    height: i64,
    background: Option<Color>,
    lines: Option<Vec<RawLine>>,
    polygons: Option<Vec<RawPolygon>>,
    shapes: Option<Vec<RawShape>>,
    /// 2D toolbox: circles, and a world window shown in a viewport.
    circles: Option<Vec<toolbox::RawCircle>>,
    window: Option<Vec<Num>>,
    viewport: Option<Vec<Num>>,
    /// Render settings, read by `settings`.
    #[allow(dead_code)]
    antialias: Option<serde::de::IgnoredAny>,
    #[allow(dead_code)]
    seed: Option<serde::de::IgnoredAny>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLine {
    from: Point,
    to: Point,
    algorithm: Option<LineAlgorithm>,
    color: Option<Color>,
    transform: Option<Vec<toolbox::RawTransform>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPolygon {
    points: Vec<Point>,
    rule: Option<FillRule>,
    color: Option<Color>,
    transform: Option<Vec<toolbox::RawTransform>>,
}

/// A `[[shapes]]` entry: the union of line and polygon keys; which ones are
/// allowed depends on `kind` and is checked after deserializing.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    kind: ShapeKind,
    from: Option<Point>,
    to: Option<Point>,
    algorithm: Option<toolbox::AnyAlgorithm>,
    points: Option<Vec<Point>>,
    rule: Option<FillRule>,
    color: Option<Color>,
    transform: Option<Vec<toolbox::RawTransform>>,
    center: Option<Point>,
    radius: Option<Num>,
    arc: Option<Vec<Num>>,
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum ShapeKind {
    Line,
    Polygon,
    Circle,
}

/// A TOML number, kept as written so errors can echo it exactly.
#[derive(Clone, Copy, Debug)]
enum Num {
    Int(i64),
    Float(f64),
}

impl Default for Num {
    fn default() -> Self {
        Num::Int(0)
    }
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num::Int(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(i64::try_from(v).map_or(Num::Float(v as f64), Num::Int))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
                Ok(Num::Float(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// One colour channel: an integer in `0..=255`.
#[derive(Clone, Copy, Default)]
struct Channel(u8);

impl<'de> Deserialize<'de> for Channel {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Channel;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an integer colour component in 0..=255")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Channel, E> {
                u8::try_from(v).map(Channel).map_err(|_| {
                    E::custom(format_args!("colour component {v} is out of range 0..=255"))
                })
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Channel, E> {
                u8::try_from(v).map(Channel).map_err(|_| {
                    E::custom(format_args!("colour component {v} is out of range 0..=255"))
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// `[r, g, b]`.
#[derive(Clone, Copy)]
struct Color([Channel; 3]);

/// `[x, y]`.
#[derive(Clone, Copy)]
struct Point([Num; 2]);

/// Serde's arrays ignore extra elements; these reject them.
fn exact<'de, A, T, const N: usize>(mut seq: A, what: &dyn de::Expected) -> Result<[T; N], A::Error>
where
    A: SeqAccess<'de>,
    T: Deserialize<'de> + Copy + Default,
{
    let mut out = [T::default(); N];
    let mut len = 0;
    while let Some(item) = seq.next_element::<T>()? {
        if len < N {
            out[len] = item;
        }
        len += 1;
    }
    if len == N {
        Ok(out)
    } else {
        Err(de::Error::invalid_length(len, what))
    }
}

impl<'de> Deserialize<'de> for Color {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Color;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a colour [r, g, b] of 3 integers in 0..=255")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Color, A::Error> {
                exact(seq, &self).map(Color)
            }
        }
        d.deserialize_seq(V)
    }
}

impl<'de> Deserialize<'de> for Point {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Point;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a point [x, y] of 2 numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Point, A::Error> {
                exact(seq, &self).map(Point)
            }
        }
        d.deserialize_seq(V)
    }
}

fn rgb(c: Option<Color>, default: Rgb) -> Rgb {
    c.map_or(default, |Color([r, g, b])| [r.0, g.0, b.0])
}

// ---------------------------------------------------------------------------
// Checks serde cannot make.

const DEFAULT_COLOR: Rgb = [255, 255, 255];
const DEFAULT_BACKGROUND: Rgb = [0, 0, 0];
const DEFAULT_ALGORITHM: LineAlgorithm = LineAlgorithm::Bresenham;
const DEFAULT_RULE: FillRule = FillRule::EvenOdd;

struct Checker<'a> {
    file: &'a str,
    /// The target's width and height, once checked (coordinates are
    /// checked against the target they are drawn into).
    extent: [u32; 2],
    /// The scene's world window, once checked: coordinates are then world
    /// coordinates.
    window: Option<crate::geom::viewport::WindowMap>,
}

impl Checker<'_> {
    fn invalid(&self, path: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::invalid(self.file, path, message)
    }

    fn scene(&self, raw: RawScene, limits: &Limits) -> Result<Scene2D, SceneError> {
        let [width, height] = target_size(self.file, raw.width, raw.height, limits)?;

        let mut c = Checker {
            file: self.file,
            extent: [width, height],
            window: None,
        };
        c.window = c.window_map(raw.window, raw.viewport)?;
        let mut shapes = Vec::new();
        match raw.shapes {
            Some(list) => {
                if raw.lines.is_some() || raw.polygons.is_some() || raw.circles.is_some() {
                    return Err(self.invalid(
                        "shapes",
                        "cannot be combined with [[lines]], [[polygons]] or [[circles]]; \
                         list every shape under [[shapes]] to interleave them",
                    ));
                }
                for (i, s) in list.into_iter().enumerate() {
                    shapes.extend(c.shape(&format!("shapes[{i}]"), s)?);
                }
            }
            None => {
                for (i, l) in raw.lines.into_iter().flatten().enumerate() {
                    let path = format!("lines[{i}]");
                    let line = match (&l.transform, c.window) {
                        (None, None) => Some(c.line(&path, l.from, l.to, l.algorithm, l.color)?),
                        _ => {
                            c.placed_line(&path, l.from, l.to, l.transform, l.algorithm, l.color)?
                        }
                    };
                    shapes.extend(line.map(Shape::Line));
                }
                for (i, p) in raw.polygons.into_iter().flatten().enumerate() {
                    let path = format!("polygons[{i}]");
                    let poly = match (&p.transform, c.window) {
                        (None, None) => Some(c.polygon(&path, p.points, p.rule, p.color)?),
                        _ => c.placed_polygon(&path, p.points, p.transform, p.rule, p.color)?,
                    };
                    shapes.extend(poly.map(Shape::Polygon));
                }
                for (i, k) in raw.circles.into_iter().flatten().enumerate() {
                    let circle = c.circle(&format!("circles[{i}]"), k)?;
                    shapes.push(Shape::Circle(circle));
                }
            }
        }

        Ok(Scene2D {
            width,
            height,
            background: rgb(raw.background, DEFAULT_BACKGROUND),
            shapes,
            clip: c.window.map(|w| w.clip()),
        })
    }

    fn shape(&self, path: &str, s: RawShape) -> Result<Option<Shape>, SceneError> {
        // Keys that belong to the other kinds.
        let circle_keys = [
            ("center", s.center.is_some()),
            ("radius", s.radius.is_some()),
            ("arc", s.arc.is_some()),
        ];
        let (kind, allowed, foreign): (&str, &str, Vec<(&str, bool)>) = match s.kind {
            ShapeKind::Line => (
                "line",
                "kind, from, to, algorithm, color, transform",
                [("points", s.points.is_some()), ("rule", s.rule.is_some())]
                    .into_iter()
                    .chain(circle_keys)
                    .collect(),
            ),
            ShapeKind::Polygon => (
                "polygon",
                "kind, points, rule, color, transform",
                [
                    ("from", s.from.is_some()),
                    ("to", s.to.is_some()),
                    ("algorithm", s.algorithm.is_some()),
                ]
                .into_iter()
                .chain(circle_keys)
                .collect(),
            ),
            ShapeKind::Circle => (
                "circle",
                "kind, center, radius, algorithm, arc, color",
                vec![
                    ("from", s.from.is_some()),
                    ("to", s.to.is_some()),
                    ("points", s.points.is_some()),
                    ("rule", s.rule.is_some()),
                    ("transform", s.transform.is_some()),
                ],
            ),
        };
        if let Some((key, _)) = foreign.iter().find(|(_, present)| *present) {
            return Err(self.invalid(
                format!("{path}.{key}"),
                format!("not a key of a {kind} (kind = \"{kind}\" takes {allowed})"),
            ));
        }
        let missing = |key: &str| {
            self.invalid(
                format!("{path}.{key}"),
                format!("missing: kind = \"{kind}\" requires `{key}`"),
            )
        };
        match s.kind {
            ShapeKind::Line => {
                let from = s.from.ok_or_else(|| missing("from"))?;
                let to = s.to.ok_or_else(|| missing("to"))?;
                let algorithm = self.line_algorithm(path, s.algorithm)?;
                Ok(match (&s.transform, self.window) {
                    (None, None) => Some(self.line(path, from, to, algorithm, s.color)?),
                    _ => self.placed_line(path, from, to, s.transform, algorithm, s.color)?,
                }
                .map(Shape::Line))
            }
            ShapeKind::Polygon => {
                let points = s.points.ok_or_else(|| missing("points"))?;
                Ok(match (&s.transform, self.window) {
                    (None, None) => Some(self.polygon(path, points, s.rule, s.color)?),
                    _ => self.placed_polygon(path, points, s.transform, s.rule, s.color)?,
                }
                .map(Shape::Polygon))
            }
            ShapeKind::Circle => {
                let circle = toolbox::RawCircle {
                    center: s.center.ok_or_else(|| missing("center"))?,
                    radius: s.radius.ok_or_else(|| missing("radius"))?,
                    algorithm: self.circle_algorithm(path, s.algorithm)?,
                    arc: s.arc,
                    color: s.color,
                };
                Ok(Some(Shape::Circle(self.circle(path, circle)?)))
            }
        }
    }

    fn line(
        &self,
        path: &str,
        from: Point,
        to: Point,
        algorithm: Option<LineAlgorithm>,
        color: Option<Color>,
    ) -> Result<Line, SceneError> {
        let end = |key: &str, Point(p): Point| -> Result<[i32; 2], SceneError> {
            Ok([
                self.pixel_index(&format!("{path}.{key}[0]"), p[0], 0)?,
                self.pixel_index(&format!("{path}.{key}[1]"), p[1], 1)?,
            ])
        };
        Ok(Line {
            from: end("from", from)?,
            to: end("to", to)?,
            algorithm: algorithm.unwrap_or(DEFAULT_ALGORITHM),
            color: rgb(color, DEFAULT_COLOR),
        })
    }

    /// The coordinates allowed on `axis` (0: x, 1: y): the target grown by
    /// `COORD_MARGIN` on each side.
    fn coord_range(&self, axis: usize) -> (i64, i64) {
        let m = i64::from(COORD_MARGIN);
        (-m, i64::from(self.extent[axis]) + m)
    }

    /// A line endpoint: an integer pixel index whose centre (`i + 0.5`) lies
    /// within the coordinate range.
    fn pixel_index(&self, path: &str, n: Num, axis: usize) -> Result<i32, SceneError> {
        let (lo, hi) = self.coord_range(axis);
        let hi = hi - 1;
        let v = match n {
            Num::Int(i) => i,
            Num::Float(f) => {
                self.finite(path, f)?;
                if f.fract() != 0.0 {
                    return Err(self.invalid(
                        path,
                        format!(
                            "{} is not an integer: line endpoints are pixel indices",
                            show(f)
                        ),
                    ));
                }
                if f < lo as f64 || f > hi as f64 {
                    return Err(self.index_range(path, &show(f), lo, hi));
                }
                f as i64
            }
        };
        if v < lo || v > hi {
            return Err(self.index_range(path, &v.to_string(), lo, hi));
        }
        Ok(v as i32)
    }

    fn index_range(&self, path: &str, shown: &str, lo: i64, hi: i64) -> SceneError {
        self.invalid(
            path,
            format!(
                "pixel index {shown} is outside {lo}..={hi} (pixel centres must lie within \
                 COORD_MARGIN = {COORD_MARGIN} px of the target)"
            ),
        )
    }

    fn finite(&self, path: &str, f: f64) -> Result<(), SceneError> {
        if f.is_nan() {
            Err(self.invalid(path, "coordinate is NaN"))
        } else if f.is_infinite() {
            Err(self.invalid(path, "coordinate is infinite"))
        } else {
            Ok(())
        }
    }

    fn polygon(
        &self,
        path: &str,
        points: Vec<Point>,
        rule: Option<FillRule>,
        color: Option<Color>,
    ) -> Result<Polygon, SceneError> {
        let n = points.len();
        if n < 3 {
            return Err(self.invalid(
                format!("{path}.points"),
                format!("a polygon needs at least 3 points, got {n}"),
            ));
        }
        if n > MAX_POLYGON_POINTS as usize {
            return Err(self.invalid(
                format!("{path}.points"),
                format!("a polygon may have at most {MAX_POLYGON_POINTS} points, got {n}"),
            ));
        }
        let mut fixed = Vec::with_capacity(n);
        for (i, Point([x, y])) in points.into_iter().enumerate() {
            fixed.push([
                self.coordinate(&format!("{path}.points[{i}][0]"), x, 0)?,
                self.coordinate(&format!("{path}.points[{i}][1]"), y, 1)?,
            ]);
        }
        Ok(Polygon {
            points: fixed,
            rule: rule.unwrap_or(DEFAULT_RULE),
            color: rgb(color, DEFAULT_COLOR),
        })
    }

    /// A polygon coordinate in pixels, snapped to fixed point.
    fn coordinate(&self, path: &str, n: Num, axis: usize) -> Result<i32, SceneError> {
        let (lo, hi) = self.coord_range(axis);
        let v = match n {
            Num::Int(i) if (lo..=hi).contains(&i) => i as f64,
            Num::Int(i) => return Err(self.coord_out_of_range(path, &i.to_string(), lo, hi)),
            Num::Float(f) => {
                self.finite(path, f)?;
                if f < lo as f64 || f > hi as f64 {
                    return Err(self.coord_out_of_range(path, &show(f), lo, hi));
                }
                f
            }
        };
        Ok(snap(v))
    }

    fn coord_out_of_range(&self, path: &str, shown: &str, lo: i64, hi: i64) -> SceneError {
        self.invalid(
            path,
            format!(
                "coordinate {shown} is outside {lo}..={hi} \
                 (within COORD_MARGIN = {COORD_MARGIN} px of the target)"
            ),
        )
    }
}

// ---------------------------------------------------------------------------
// Errors from the toml crate.

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::source::garbled;

    const LIMITS: Limits = Limits {
        max_dimension: 16384,
    };

    fn ok(text: &str) -> Scene2D {
        match parse(text, "scene.toml", &LIMITS) {
            Ok(s) => s,
            Err(e) => panic!("unexpected error: {e}"),
        }
    }

    /// The error message, checked to be one line naming the file.
    fn err(text: &str) -> String {
        err_with(text, &LIMITS)
    }

    fn err_with(text: &str, limits: &Limits) -> String {
        let e = parse(text, "scene.toml", limits).expect_err("scene should be rejected");
        let msg = e.to_string();
        assert!(
            !msg.contains('\n') && !msg.contains('\r'),
            "not one line: {msg:?}"
        );
        assert!(msg.starts_with("scene.toml: "), "no file name: {msg}");
        msg
    }

    const HEAD: &str = "width = 64\nheight = 48\n";

    fn with_head(body: &str) -> String {
        format!("{HEAD}{body}")
    }

    fn line_shape(s: &Scene2D, i: usize) -> &Line {
        match &s.shapes[i] {
            Shape::Line(l) => l,
            other => panic!("shape {i} is not a line: {other:?}"),
        }
    }

    fn polygon_shape(s: &Scene2D, i: usize) -> &Polygon {
        match &s.shapes[i] {
            Shape::Polygon(p) => p,
            other => panic!("shape {i} is not a polygon: {other:?}"),
        }
    }

    #[test]
    fn separate_arrays_draw_lines_then_polygons() {
        let s = ok(&with_head(
            r#"
background = [1, 2, 3]

[[polygons]]
points = [[10.5, 3.25], [40.0, 30.75], [5.125, 40]]
rule = "non-zero"
color = [255, 0, 0]

[[lines]]
from = [3, 4]
to = [60, 20]
algorithm = "dda"
color = [0, 255, 0]

[[lines]]
from = [0, 0]
to = [1.0, 5]
"#,
        ));
        assert_eq!((s.width, s.height, s.background), (64, 48, [1, 2, 3]));
        assert_eq!(s.shapes.len(), 3);
        let l0 = line_shape(&s, 0);
        assert_eq!(
            (l0.from, l0.to, l0.algorithm, l0.color),
            ([3, 4], [60, 20], LineAlgorithm::Dda, [0, 255, 0])
        );
        let l1 = line_shape(&s, 1);
        assert_eq!(
            (l1.to, l1.algorithm, l1.color),
            ([1, 5], LineAlgorithm::Bresenham, [255, 255, 255])
        );
        let p = polygon_shape(&s, 2);
        assert_eq!(p.points, vec![[2688, 832], [10240, 7872], [1312, 10240]]);
        assert_eq!((p.rule, p.color), (FillRule::NonZero, [255, 0, 0]));
    }

    #[test]
    fn shapes_form_keeps_file_order() {
        let s = ok(&with_head(
            r#"
[[shapes]]
kind = "polygon"
points = [[0, 0], [8, 0], [0, 8]]

[[shapes]]
kind = "line"
from = [1, 1]
to = [5, 1]
algorithm = "bresenham-float"

[[shapes]]
kind = "polygon"
points = [[1, 1], [9, 1], [1, 9]]
rule = "non-zero"
color = [9, 8, 7]
"#,
        ));
        assert_eq!(s.background, [0, 0, 0]);
        assert_eq!(s.shapes.len(), 3);
        let p0 = polygon_shape(&s, 0);
        assert_eq!((p0.rule, p0.color), (FillRule::EvenOdd, [255, 255, 255]));
        assert_eq!(line_shape(&s, 1).algorithm, LineAlgorithm::BresenhamFloat);
        let p2 = polygon_shape(&s, 2);
        assert_eq!((p2.rule, p2.color), (FillRule::NonZero, [9, 8, 7]));
    }

    #[test]
    fn every_algorithm_name_parses() {
        for a in LineAlgorithm::ALL {
            let s = ok(&with_head(&format!(
                "[[lines]]\nfrom = [0, 0]\nto = [1, 1]\nalgorithm = \"{}\"\n",
                a.name()
            )));
            assert_eq!(line_shape(&s, 0).algorithm, a);
        }
    }

    #[test]
    fn empty_scene_is_background_only() {
        let s = ok(HEAD);
        assert!(s.shapes.is_empty());
        assert_eq!(s.background, [0, 0, 0]);
    }

    #[test]
    fn snapping_is_half_to_even() {
        let s = ok(&with_head(&format!(
            "[[polygons]]\npoints = [[{}, {}], [{}, {}], [-0.5, 2.5], [{}, 1]]\n",
            0.5 / 256.0,
            1.5 / 256.0,
            2.5 / 256.0,
            -0.5 / 256.0,
            3.5 / 256.0,
        )));
        assert_eq!(
            polygon_shape(&s, 0).points,
            vec![[0, 2], [2, 0], [-128, 640], [4, 256]]
        );
    }

    #[test]
    fn coordinate_limit_is_inclusive() {
        let s = ok(&with_head(
            "[[polygons]]\npoints = [[-8192, -8192.0], [8256, 0], [0, 8240.0]]\n\
             [[lines]]\nfrom = [-8192, 8239]\nto = [8255.0, -8192]\n",
        ));
        // the 64x48 target grown by COORD_MARGIN on each side
        assert_eq!(line_shape(&s, 0).from, [-8192, 8239]);
        assert_eq!(line_shape(&s, 0).to, [8255, -8192]);
        assert_eq!(
            polygon_shape(&s, 1).points,
            vec![[-2097152, -2097152], [2113536, 0], [0, 2109440]]
        );
    }

    #[test]
    fn dimension_errors() {
        assert_eq!(
            err("width = 0\nheight = 48\n"),
            "scene.toml: width: 0 is not a valid target width (1..=16384)"
        );
        assert_eq!(
            err("width = 64\nheight = 0\n"),
            "scene.toml: height: 0 is not a valid target height (1..=16384)"
        );
        assert_eq!(
            err("width = -3\nheight = 48\n"),
            "scene.toml: width: -3 is not a valid target width (1..=16384)"
        );
        assert_eq!(
            err("width = 16385\nheight = 48\n"),
            "scene.toml: width: 16385 is not a valid target width (1..=16384)"
        );
        assert_eq!(
            err("width = 64\nheight = 9999999999999\n"),
            "scene.toml: height: 9999999999999 is not a valid target height (1..=16384)"
        );
        let big = Limits {
            max_dimension: 65536,
        };
        // Exactly 1 GiB is allowed; one row more is not.
        assert!(parse("width = 16384\nheight = 16384\n", "scene.toml", &big).is_ok());
        let m = err_with("width = 16384\nheight = 16385\n", &big);
        assert!(m.starts_with("scene.toml: height: "), "{m}");
        assert!(m.contains("too large"), "{m}");
    }

    #[test]
    fn dimension_type_errors() {
        let m = err("width = 64.0\nheight = 48\n");
        assert!(
            m.starts_with("scene.toml: line 1, column 9: width: "),
            "{m}"
        );
        let m = err("width = \"64\"\nheight = 48\n");
        assert!(
            m.starts_with("scene.toml: line 1, column 9: width: "),
            "{m}"
        );
        // A missing top-level key has no path: the root table lacks it.
        assert_eq!(
            err("width = 64\n"),
            "scene.toml: line 1, column 1: missing field `height`"
        );
        assert_eq!(
            err(&with_head("lines = [{from = [0, 0]}]\n")),
            "scene.toml: line 3, column 10: lines[0]: missing field `to`"
        );
    }

    #[test]
    fn non_finite_coordinates() {
        let body = |from: &str| {
            with_head(&format!(
                "[[lines]]\nfrom = [0, 0]\nto = [1, 1]\n[[lines]]\nfrom = [0, 0]\nto = [1, 1]\n\
                 [[lines]]\nfrom = {from}\nto = [1, 1]\n"
            ))
        };
        assert_eq!(
            err(&body("[nan, 0]")),
            "scene.toml: lines[2].from[0]: coordinate is NaN"
        );
        assert_eq!(
            err(&body("[0, -nan]")),
            "scene.toml: lines[2].from[1]: coordinate is NaN"
        );
        assert_eq!(
            err(&body("[inf, 0]")),
            "scene.toml: lines[2].from[0]: coordinate is infinite"
        );
        assert_eq!(
            err(&with_head(
                "[[polygons]]\npoints = [[0, 0], [1, 1], [2, -inf]]\n"
            )),
            "scene.toml: polygons[0].points[2][1]: coordinate is infinite"
        );
        assert_eq!(
            err(&with_head(
                "[[polygons]]\npoints = [[0, 0], [nan, 1], [2, 0]]\n"
            )),
            "scene.toml: polygons[0].points[1][0]: coordinate is NaN"
        );
        assert_eq!(
            err(&with_head(
                "[[shapes]]\nkind = \"line\"\nfrom = [0, 0]\nto = [+inf, 1]\n"
            )),
            "scene.toml: shapes[0].to[0]: coordinate is infinite"
        );
    }

    #[test]
    fn coordinates_out_of_range() {
        let m = err(&with_head(
            "[[polygons]]\npoints = [[0, 0], [1, 1], [8256.004, 0]]\n",
        ));
        assert!(
            m.starts_with(
                "scene.toml: polygons[0].points[2][0]: coordinate 8256.004 is outside -8192..=8256"
            ),
            "{m}"
        );
        let m = err(&with_head(
            "[[polygons]]\npoints = [[0, 0], [1, -9000], [2, 0]]\n",
        ));
        assert!(
            m.starts_with("scene.toml: polygons[0].points[1][1]: coordinate -9000 is outside"),
            "{m}"
        );
        let m = err(&with_head("[[lines]]\nfrom = [0, 0]\nto = [8256, 1]\n"));
        assert!(
            m.starts_with("scene.toml: lines[0].to[0]: pixel index 8256 is outside -8192..=8255"),
            "{m}"
        );
        let m = err(&with_head("[[lines]]\nfrom = [0, -8193.0]\nto = [1, 1]\n"));
        assert!(
            m.starts_with("scene.toml: lines[0].from[1]: pixel index -8193 is outside"),
            "{m}"
        );
        let m = err(&with_head(
            "[[lines]]\nfrom = [0, 9223372036854775807]\nto = [1, 1]\n",
        ));
        assert!(
            m.starts_with("scene.toml: lines[0].from[1]: pixel index "),
            "{m}"
        );
    }

    #[test]
    fn line_endpoints_must_be_integers() {
        assert_eq!(
            err(&with_head("[[lines]]\nfrom = [0, 0]\nto = [1.5, 1]\n")),
            "scene.toml: lines[0].to[0]: 1.5 is not an integer: line endpoints are pixel indices"
        );
    }

    #[test]
    fn point_counts() {
        assert_eq!(
            err(&with_head("[[polygons]]\npoints = [[0, 0], [1, 1]]\n")),
            "scene.toml: polygons[0].points: a polygon needs at least 3 points, got 2"
        );
        assert_eq!(
            err(&with_head("[[shapes]]\nkind = \"polygon\"\npoints = []\n")),
            "scene.toml: shapes[0].points: a polygon needs at least 3 points, got 0"
        );
        let n = MAX_POLYGON_POINTS as usize;
        let pts = |count: usize| {
            let v: Vec<String> = (0..count)
                .map(|i| format!("[{}, {}]", i % 64, i / 64))
                .collect();
            with_head(&format!("[[polygons]]\npoints = [{}]\n", v.join(", ")))
        };
        assert_eq!(polygon_shape(&ok(&pts(n)), 0).points.len(), n);
        assert_eq!(
            err(&pts(n + 1)),
            format!(
                "scene.toml: polygons[0].points: a polygon may have at most {n} points, got {}",
                n + 1
            )
        );
    }

    #[test]
    fn colour_components() {
        let m = err(&with_head(
            "[[lines]]\nfrom = [0, 0]\nto = [1, 1]\ncolor = [0, 300, 0]\n",
        ));
        assert_eq!(
            m,
            "scene.toml: line 6, column 13: lines[0].color[1]: \
             colour component 300 is out of range 0..=255"
        );
        let m = err("width = 1\nheight = 1\nbackground = [0, 0, -1]\n");
        assert_eq!(
            m,
            "scene.toml: line 3, column 21: background[2]: \
             colour component -1 is out of range 0..=255"
        );
        let m = err("width = 1\nheight = 1\nbackground = [0, 0.5, 1]\n");
        assert!(
            m.starts_with("scene.toml: line 3, column 18: background[1]: "),
            "{m}"
        );
        let m = err(&with_head(
            "[[polygons]]\npoints = [[0, 0], [1, 1], [1, 0]]\ncolor = [0, 0]\n",
        ));
        assert!(m.contains(": polygons[0].color: "), "{m}");
        assert!(m.contains("invalid length 2"), "{m}");
    }

    #[test]
    fn unknown_names() {
        let m = err(&with_head(
            "[[lines]]\nfrom = [0, 0]\nto = [1, 1]\nalgorithm = \"wu\"\n",
        ));
        assert!(
            m.starts_with(
                "scene.toml: line 6, column 13: lines[0].algorithm: unknown variant `wu`"
            ),
            "{m}"
        );
        assert!(m.contains("bresenham-classic"), "{m}");
        let m = err(&with_head(
            "[[polygons]]\npoints = [[0, 0], [1, 1], [1, 0]]\nrule = \"winding\"\n",
        ));
        assert!(
            m.starts_with(
                "scene.toml: line 5, column 8: polygons[0].rule: unknown variant `winding`"
            ),
            "{m}"
        );
        assert!(m.contains("non-zero"), "{m}");
        let m = err(&with_head("[[shapes]]\nkind = \"ellipse\"\n"));
        assert!(
            m.starts_with(
                "scene.toml: line 4, column 8: shapes[0].kind: unknown variant `ellipse`"
            ),
            "{m}"
        );
    }

    #[test]
    fn unknown_and_missing_keys() {
        let m = err(&with_head(
            "[[lines]]\nfrom = [0, 0]\nto = [1, 1]\n[[lines]]\nfrom = [0, 0]\nto = [1, 1]\ncolour = [1, 2, 3]\n",
        ));
        assert!(
            m.starts_with("scene.toml: line 9, column 1: lines[1].colour: unknown field `colour`, expected one of"),
            "{m}"
        );
        let m = err("width = 1\nheight = 1\ndepth = 3\n");
        assert!(
            m.starts_with("scene.toml: line 3, column 1: depth: unknown field `depth`"),
            "{m}"
        );
        let m = err(&with_head("[[polygons]]\nrule = \"non-zero\"\n"));
        assert!(m.contains("polygons[0]"), "{m}");
        assert!(m.contains("missing field `points`"), "{m}");
        let m = err(&with_head("[[shapes]]\nfrom = [0, 0]\n"));
        assert!(m.contains("missing field `kind`"), "{m}");
        let m = err(&with_head("[[shapes]]\nkind = \"line\"\nfrom = [0, 0]\n"));
        assert_eq!(
            m,
            "scene.toml: shapes[0].to: missing: kind = \"line\" requires `to`"
        );
        let m = err(&with_head(
            "[[shapes]]\nkind = \"line\"\nfrom = [0, 0]\nto = [1, 1]\nrule = \"even-odd\"\n",
        ));
        assert!(
            m.starts_with("scene.toml: shapes[0].rule: not a key of a line"),
            "{m}"
        );
        let m = err(&with_head(
            "[[shapes]]\nkind = \"polygon\"\npoints = [[0, 0], [1, 1], [1, 0]]\nalgorithm = \"dda\"\n",
        ));
        assert!(
            m.starts_with("scene.toml: shapes[0].algorithm: not a key of a polygon"),
            "{m}"
        );
        let m = err(&with_head("[[shapes]]\nkind = \"polygon\"\n"));
        assert_eq!(
            m,
            "scene.toml: shapes[0].points: missing: kind = \"polygon\" requires `points`"
        );
    }

    #[test]
    fn mixing_forms_is_an_error() {
        let m = err(&with_head(
            "[[lines]]\nfrom = [0, 0]\nto = [1, 1]\n[[shapes]]\nkind = \"line\"\nfrom = [0, 0]\nto = [1, 1]\n",
        ));
        assert!(
            m.starts_with("scene.toml: shapes: cannot be combined"),
            "{m}"
        );
    }

    #[test]
    fn wrong_structure() {
        let m = err(&with_head("[lines]\nfrom = [0, 0]\n"));
        assert!(m.contains(": lines: "), "{m}");
        let m = err(&with_head(
            "[[polygons]]\npoints = [[0, 0], [1, 1, 2], [1, 0]]\n",
        ));
        assert!(m.contains(": polygons[0].points[1]: "), "{m}");
        let m = err(&with_head("[[lines]]\nfrom = [0, \"a\"]\nto = [1, 1]\n"));
        assert!(m.contains(": lines[0].from[1]: "), "{m}");
    }

    #[test]
    fn syntax_errors_are_one_line() {
        let m = err("width = 64\nheight = \n");
        assert!(m.starts_with("scene.toml: line 2, column "), "{m}");
        let m = err("width = 64\n[[lines\n");
        assert!(m.starts_with("scene.toml: line 2, column "), "{m}");
        let m = err("width = 64\nwidth = 65\nheight = 1\n");
        assert!(m.starts_with("scene.toml: line "), "{m}");
        let m = err("\"a\\nb\" = 1\nwidth = 1\nheight = 1\n");
        assert!(m.contains("\"a\\nb\""), "{m}");
        err("");
        err("\u{feff}\u{0}");
        err("width = 1979-05-27\nheight = 1\n");
    }

    #[test]
    fn missing_file_names_the_path() {
        let e = load(Path::new("missing.toml"), &LIMITS).expect_err("no such file");
        let m = e.to_string();
        assert!(m.starts_with("missing.toml: cannot read file: "), "{m}");
        assert!(!m.contains('\n'), "{m}");
        assert!(matches!(e, SceneError::Io { .. }));
    }

    #[test]
    fn assets_parse() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        for name in [
            "shapes.toml",
            "lines.toml",
            "polygons.toml",
            "fill-rule.toml",
        ] {
            let s = load(&dir.join(name), &LIMITS).unwrap_or_else(|e| panic!("{e}"));
            assert!(s.width <= 256 && s.height <= 256, "{name}");
            assert!(!s.shapes.is_empty(), "{name}");
        }
        let d = shapes_scene(&LIMITS).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((d.width, d.height), (256, 192));
        for a in LineAlgorithm::ALL {
            assert!(
                d.shapes
                    .iter()
                    .any(|s| matches!(s, Shape::Line(l) if l.algorithm == a)),
                "default scene lacks a {} line",
                a.name()
            );
        }
        for rule in [FillRule::EvenOdd, FillRule::NonZero] {
            assert!(d
                .shapes
                .iter()
                .any(|s| matches!(s, Shape::Polygon(p) if p.rule == rule)));
        }
    }

    /// Random mutations of a valid scene must never panic.
    #[test]
    fn no_panics_on_garbage() {
        for text in garbled(SHAPES_SCENE, 7, 2000) {
            if let Err(e) = parse(&text, "fuzz.toml", &LIMITS) {
                let m = e.to_string();
                assert!(!m.contains('\n') && m.starts_with("fuzz.toml: "), "{m}");
            }
        }
    }
}
