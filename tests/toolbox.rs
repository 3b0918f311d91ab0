//! The 2D toolbox: per-shape transforms, window to viewport with clipping,
//! and circles three ways (docs/toolbox.md).

mod common;

use std::collections::BTreeSet;

use glam::{DMat3, DVec2};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::geom::cohen_sutherland;
use trazo::geom::transform2d::{apply, compose2, Transform2};
use trazo::geom::viewport::{clip_polygon_to_pixels, WindowMap};
use trazo::geom::Rect;
use trazo::raster::cpu::circle::{circle_offsets, dda_shift, explicit_gaps};
use trazo::raster::cpu::coverage_counts;
use trazo::scene::file::{parse, Limits};
use trazo::scene::{Circle, CircleAlgorithm, FillRule, Polygon, Scene2D, Shape};

const LIMITS: Limits = Limits {
    max_dimension: 4096,
};

fn rng() -> Pcg64 {
    Pcg64::seed_from_u64(0x7001_b0c5)
}

fn load(text: &str) -> Scene2D {
    parse(text, "toolbox.toml", &LIMITS).unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(text: &str) -> String {
    let m = parse(text, "toolbox.toml", &LIMITS)
        .expect_err("should be rejected")
        .to_string();
    assert!(!m.contains('\n') && m.starts_with("toolbox.toml: "), "{m}");
    m
}

// --- transforms ------------------------------------------------------------

/// f64 rounding only (no device): products of a few unit-size entries.
const F64_TOL: f64 = 1e-12;

fn max_diff(a: DMat3, b: DMat3) -> f64 {
    a.to_cols_array()
        .iter()
        .zip(b.to_cols_array())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn householder_reflections_are_involutions() {
    let mut r = rng();
    for _ in 0..200 {
        let t = Transform2::Reflect {
            degrees: r.random_range(-360.0..360.0),
            through: DVec2::new(r.random_range(-50.0..50.0), r.random_range(-50.0..50.0)),
        };
        let m = t.matrix().unwrap();
        // 50-unit offsets scale the rounding of the translation column
        assert!(max_diff(m * m, DMat3::IDENTITY) < 100.0 * F64_TOL, "{t:?}");
        assert!((m.determinant() + 1.0).abs() < F64_TOL, "{t:?}");
    }
}

#[test]
fn rotation_and_scaling_fixed_points_stay_put() {
    let mut r = rng();
    for _ in 0..200 {
        let p = DVec2::new(r.random_range(-50.0..50.0), r.random_range(-50.0..50.0));
        for t in [
            Transform2::Rotate {
                degrees: r.random_range(-360.0..360.0),
                about: p,
            },
            Transform2::Scale {
                factors: DVec2::new(r.random_range(-3.0..3.0), r.random_range(-3.0..3.0)),
                about: p,
            },
        ] {
            let q = apply(&t.matrix().unwrap(), p);
            assert!((q - p).length() < 100.0 * F64_TOL, "{t:?}: {p} -> {q}");
        }
    }
}

#[test]
fn composition_applies_in_written_order_and_order_matters() {
    let rot = Transform2::Rotate {
        degrees: 90.0,
        about: DVec2::ZERO,
    };
    let mov = Transform2::Translate(DVec2::new(1.0, 0.0));
    let p = DVec2::new(2.0, 0.0);
    // [rotate, translate]: rotate first, (2, 0) -> (0, 2) -> (1, 2)
    let a = apply(&compose2(&[rot, mov]).unwrap(), p);
    assert!((a - DVec2::new(1.0, 2.0)).length() < F64_TOL, "{a}");
    // [translate, rotate]: (2, 0) -> (3, 0) -> (0, 3)
    let b = apply(&compose2(&[mov, rot]).unwrap(), p);
    assert!((b - DVec2::new(0.0, 3.0)).length() < F64_TOL, "{b}");
    // and in general the list is M = ... B A
    let mut r = rng();
    for _ in 0..50 {
        let list = [
            Transform2::Scale {
                factors: DVec2::new(r.random_range(0.5..2.0), r.random_range(0.5..2.0)),
                about: DVec2::new(r.random_range(-5.0..5.0), 1.0),
            },
            Transform2::Reflect {
                degrees: r.random_range(0.0..180.0),
                through: DVec2::new(0.0, r.random_range(-5.0..5.0)),
            },
            Transform2::Rotate {
                degrees: r.random_range(0.0..360.0),
                about: DVec2::new(3.0, 4.0),
            },
        ];
        let p = DVec2::new(r.random_range(-9.0..9.0), r.random_range(-9.0..9.0));
        let step = list.iter().fold(p, |q, t| apply(&t.matrix().unwrap(), q));
        assert!((apply(&compose2(&list).unwrap(), p) - step).length() < 100.0 * F64_TOL);
    }
}

#[test]
fn transformed_line_end_points_round_as_documented() {
    // rotating 90 degrees about the centre of pixel (10, 10), which is
    // (10.5, 10.5): the end point (20, 10) goes to (10, 20); translating by
    // 0.5 moves a centre onto a pixel edge, which rounds up (floor).
    let s = load(
        "width = 32\nheight = 32\n\
         [[lines]]\nfrom = [10, 10]\nto = [20, 10]\ntransform = [{ rotate = 90, about = [10.5, 10.5] }]\n\
         [[lines]]\nfrom = [3, 4]\nto = [9, 4]\ntransform = [{ translate = [0.5, -0.5] }]\n\
         [[lines]]\nfrom = [3, 4]\nto = [9, 4]\ntransform = [{ reflect = 0, through = [0, 8] }]\n",
    );
    let ends: Vec<_> = s
        .shapes
        .iter()
        .map(|s| match s {
            Shape::Line(l) => (l.from, l.to),
            _ => panic!("not a line"),
        })
        .collect();
    assert_eq!(ends[0], ([10, 10], [10, 20]));
    assert_eq!(ends[1], ([4, 4], [10, 4]));
    // mirrored in y = 8: centre 4.5 -> 11.5, pixel 11
    assert_eq!(ends[2], ([3, 11], [9, 11]));
}

#[test]
fn transform_errors_name_the_field() {
    let head = "width = 32\nheight = 32\n";
    let m = load_err(&format!(
        "{head}[[lines]]\nfrom = [1, 1]\nto = [2, 2]\ntransform = [{{ scale = [1e300, 1e300] }}, {{ scale = [1e300, 1] }}]\n"
    ));
    assert!(m.starts_with("toolbox.toml: lines[0].transform"), "{m}");
    let m = load_err(&format!(
        "{head}[[polygons]]\npoints = [[0, 0], [1, 0], [0, 1]]\ntransform = [{{ translate = [1, 1], rotate = 3 }}]\n"
    ));
    assert!(
        m.starts_with("toolbox.toml: polygons[0].transform[0]: give exactly one"),
        "{m}"
    );
    let m = load_err(&format!(
        "{head}[[lines]]\nfrom = [1, 1]\nto = [2, 2]\ntransform = [{{ rotate = nan }}]\n"
    ));
    assert!(
        m.starts_with("toolbox.toml: lines[0].transform[0].rotate: "),
        "{m}"
    );
    let m = load_err(&format!(
        "{head}[[lines]]\nfrom = [1, 1]\nto = [2, 2]\ntransform = [{{ translate = [100000, 0] }}]\n"
    ));
    assert!(
        m.starts_with("toolbox.toml: lines[0].transform: moves `from`"),
        "{m}"
    );
}

// --- window to viewport ------------------------------------------------------

#[test]
fn window_corners_map_to_viewport_corners_exactly() {
    let mut r = rng();
    for _ in 0..500 {
        let u0 = r.random_range(-1e3..1e3);
        let v0 = r.random_range(-1e3..1e3);
        let m = WindowMap {
            window: [
                u0,
                v0,
                u0 + r.random_range(1e-3..1e3),
                v0 + r.random_range(1e-3..1e3),
            ],
            viewport: [
                r.random_range(0..100),
                r.random_range(0..100),
                r.random_range(1..500),
                r.random_range(1..500),
            ],
        };
        let [u0, v0, u1, v1] = m.window;
        let [x, y, w, h] = m.viewport.map(f64::from);
        // y up in the world, y down in the target
        assert_eq!(m.map(DVec2::new(u0, v1)), DVec2::new(x, y));
        assert_eq!(m.map(DVec2::new(u1, v1)), DVec2::new(x + w, y));
        assert_eq!(m.map(DVec2::new(u0, v0)), DVec2::new(x, y + h));
        assert_eq!(m.map(DVec2::new(u1, v0)), DVec2::new(x + w, y + h));
    }
    // through a scene file: a polygon on the window's corners fills the viewport
    let s = load(
        "width = 40\nheight = 30\nwindow = [-1.7, 0.3, 2.9, 9.1]\nviewport = [5, 4, 23, 19]\n\
         [[polygons]]\npoints = [[-1.7, 0.3], [2.9, 0.3], [2.9, 9.1], [-1.7, 9.1]]\n",
    );
    let Shape::Polygon(p) = &s.shapes[0] else {
        panic!("not a polygon")
    };
    let mut pts = p.points.clone();
    pts.sort();
    assert_eq!(
        pts,
        vec![
            [5 * 256, 4 * 256],
            [5 * 256, 23 * 256],
            [28 * 256, 4 * 256],
            [28 * 256, 23 * 256]
        ]
    );
    let counts = coverage_counts(&s);
    for (i, &c) in counts.iter().enumerate() {
        let (px, py) = (i as u32 % 40, i as u32 / 40);
        let inside = (5..28).contains(&px) && (4..23).contains(&py);
        assert_eq!(c, u32::from(inside), "pixel ({px}, {py})");
    }
}

#[test]
fn degenerate_windows_are_errors_naming_the_field() {
    let head = "width = 32\nheight = 32\n";
    for (keys, want) in [
        (
            "window = [0, 0, 0, 1]",
            "toolbox.toml: window: u_max (0) must be greater than u_min (0)",
        ),
        (
            "window = [0, 2, 1, 1]",
            "toolbox.toml: window: v_max (1) must be greater than v_min (2)",
        ),
        (
            "window = [0, nan, 1, 1]",
            "toolbox.toml: window[1]: coordinate is NaN",
        ),
        (
            "window = [0, 0, inf, 1]",
            "toolbox.toml: window[2]: coordinate is infinite",
        ),
        (
            "window = [-1e308, 0, 1e308, 1]",
            "toolbox.toml: window: its u extent",
        ),
        (
            "window = [0, 0, 1]",
            "toolbox.toml: window: expected [u_min, v_min, u_max, v_max]",
        ),
        (
            "window = [0, 0, 1, 1]\nviewport = [0, 0, 0, 8]",
            "toolbox.toml: viewport[2]: 0 is not a valid viewport width",
        ),
        (
            "window = [0, 0, 1, 1]\nviewport = [0, 0, 8, -3]",
            "toolbox.toml: viewport[3]: -3 is not a valid viewport height",
        ),
        (
            "window = [0, 0, 1, 1]\nviewport = [30, 0, 8, 8]",
            "toolbox.toml: viewport: [30, 0, 8, 8] reaches outside the 32x32 target",
        ),
        (
            "window = [0, 0, 1, 1]\nviewport = [0.5, 0, 8, 8]",
            "toolbox.toml: viewport[0]: 0.5 is not an integer",
        ),
        (
            "viewport = [0, 0, 8, 8]",
            "toolbox.toml: viewport: needs a `window`",
        ),
    ] {
        let m = load_err(&format!("{head}{keys}\n"));
        assert!(m.starts_with(want), "{keys}: {m}");
    }
}

#[test]
fn degenerate_window_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, "width = 8\nheight = 8\nwindow = [0, 0, 1, nan]\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_trazo"))
        .args(["render", path.to_str().unwrap(), "--raster", "cpu", "-o"])
        .arg(dir.path().join("out.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml: window[3]: coordinate is NaN"),
        "{err}"
    );
}

#[test]
fn lines_are_clipped_to_the_window() {
    // 10 px per unit, window [0, 0, 4, 3] on a 40x30 target: the line from
    // (-1, 1.5) to (5, 1.5) is cut at u = 0 and u = 4, i.e. x = 0 and 40
    let s = load(
        "width = 40\nheight = 30\nwindow = [0, 0, 4, 3]\n\
         [[lines]]\nfrom = [-1, 1.55]\nto = [5, 1.55]\n\
         [[lines]]\nfrom = [5, 5]\nto = [6, 6]\n",
    );
    assert_eq!(s.shapes.len(), 1, "the line outside the window is dropped");
    let Shape::Line(l) = &s.shapes[0] else {
        panic!("not a line")
    };
    assert_eq!((l.from, l.to), ([0, 14], [40, 14]));
    // and Cohen-Sutherland itself keeps the ends on the window's edges
    let (a, b) = cohen_sutherland(
        DVec2::new(-1.0, 1.55),
        DVec2::new(5.0, 1.55),
        &Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 4.0,
            y1: 3.0,
        },
    )
    .unwrap();
    assert_eq!((a.x, b.x), (0.0, 4.0));
}

/// A random polygon in fixed point around the rectangle, often crossing it:
/// star-shaped, concave, or self-intersecting.
fn random_polygon(r: &mut Pcg64, extent: i64) -> Vec<[i64; 2]> {
    let n = r.random_range(3..12);
    let c = [
        r.random_range(-extent / 2..extent * 3 / 2),
        r.random_range(-extent / 2..extent * 3 / 2),
    ];
    (0..n)
        .map(|_| {
            [
                c[0] + r.random_range(-extent..extent),
                c[1] + r.random_range(-extent..extent),
            ]
        })
        .collect()
}

fn polygon_scene(points: &[[i64; 2]], rule: FillRule, clip: [u32; 4]) -> Scene2D {
    Scene2D {
        width: 48,
        height: 40,
        background: [0, 0, 0],
        shapes: vec![Shape::Polygon(Polygon {
            points: points.iter().map(|p| [p[0] as i32, p[1] as i32]).collect(),
            rule,
            color: [255, 255, 255],
        })],
        clip: Some(clip),
    }
}

/// Endpoints used by an odd number of the segments: where an outline is open.
fn open_ends(segments: &[([i64; 2], [i64; 2])]) -> usize {
    let mut degree = std::collections::BTreeMap::<[i64; 2], u32>::new();
    for (a, b) in segments {
        *degree.entry(*a).or_default() += 1;
        *degree.entry(*b).or_default() += 1;
    }
    degree.values().filter(|&&d| d % 2 == 1).count()
}

#[test]
fn clipped_polygons_stay_closed_and_cover_exactly_the_pixels_inside() {
    let mut r = rng();
    let rect = [7i64, 5, 37, 31];
    let clip = rect.map(|v| v as u32);
    let mut crossing = 0;
    let mut naive_open = 0;
    for i in 0..400 {
        let pts = random_polygon(&mut r, 40 * 256);
        let rule = if i % 2 == 0 {
            FillRule::EvenOdd
        } else {
            FillRule::NonZero
        };
        let clipped = clip_polygon_to_pixels(&pts, rect);
        let want = coverage_counts(&polygon_scene(&pts, rule, clip));
        let got = if clipped.len() >= 3 {
            coverage_counts(&polygon_scene(&clipped, rule, clip))
        } else {
            vec![0; want.len()]
        };
        assert_eq!(got, want, "polygon {i}: {pts:?} -> {clipped:?}");
        // closed: the loop's edges meet end to end
        let edges: Vec<_> = (0..clipped.len())
            .map(|k| (clipped[k], clipped[(k + 1) % clipped.len()]))
            .filter(|(a, b)| a != b)
            .collect();
        assert_eq!(open_ends(&edges), 0, "polygon {i}");
        // the naive form (each edge clipped alone, Cohen-Sutherland) leaves
        // it open wherever the outline leaves the window and comes back
        let window = Rect {
            x0: (rect[0] * 256) as f64,
            y0: (rect[1] * 256) as f64,
            x1: (rect[2] * 256) as f64,
            y1: (rect[3] * 256) as f64,
        };
        let v = |p: [i64; 2]| DVec2::new(p[0] as f64, p[1] as f64);
        let naive: Vec<_> = (0..pts.len())
            .filter_map(|k| cohen_sutherland(v(pts[k]), v(pts[(k + 1) % pts.len()]), &window))
            .map(|(a, b)| {
                (
                    [a.x.round() as i64, a.y.round() as i64],
                    [b.x.round() as i64, b.y.round() as i64],
                )
            })
            .filter(|(a, b)| a != b)
            .collect();
        let drawn_inside = want.iter().any(|&c| c > 0);
        let partly_outside = pts.iter().any(|p| {
            p[0] < window.x0 as i64
                || p[0] > window.x1 as i64
                || p[1] < window.y0 as i64
                || p[1] > window.y1 as i64
        });
        if drawn_inside && partly_outside {
            crossing += 1;
            naive_open += usize::from(open_ends(&naive) > 0);
        }
    }
    // the random set really exercises clipping
    assert!(crossing > 100, "{crossing}");
    assert!(naive_open > crossing / 2, "{naive_open} of {crossing}");
}

#[test]
fn windowed_polygons_render_the_same_on_compute_and_cpu() {
    let s = load(include_str!("../assets/toolbox.toml"));
    assert!(s.shapes.iter().any(|x| matches!(x, Shape::Circle(_))));
    let drawn = common::matches_cpu("compute", "toolbox-asset", &s);
    assert!(drawn > 2000, "{drawn}");
}

// --- circles ---------------------------------------------------------------

fn circle(r: i32, algorithm: CircleAlgorithm) -> Circle {
    Circle {
        center: [0, 0],
        radius: r,
        algorithm,
        arc: None,
        color: [255, 255, 255],
    }
}

fn offsets(c: &Circle) -> BTreeSet<[i32; 2]> {
    let mut set = BTreeSet::new();
    circle_offsets(c, &mut |x, y| {
        set.insert([x, y]);
    });
    set
}

/// Whether `set` is one 8-connected piece.
fn connected(set: &BTreeSet<[i32; 2]>) -> bool {
    let Some(&first) = set.iter().next() else {
        return true;
    };
    let mut seen = BTreeSet::from([first]);
    let mut todo = vec![first];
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
    seen.len() == set.len()
}

#[test]
fn midpoint_circle_is_8_way_symmetric_and_gap_free() {
    for r in 1..=80 {
        let s = offsets(&circle(r, CircleAlgorithm::Midpoint));
        for &[x, y] in &s {
            for q in [
                [y, x],
                [-x, y],
                [x, -y],
                [-x, -y],
                [-y, x],
                [y, -x],
                [-y, -x],
            ] {
                assert!(s.contains(&q), "r = {r}: ({x}, {y}) but not {q:?}");
            }
            let d = f64::from(x).hypot(f64::from(y));
            assert!((d - f64::from(r)).abs() < 0.5 + 1e-9, "r = {r}: ({x}, {y})");
        }
        assert!(connected(&s), "r = {r} has a gap");
        for k in -r..=r {
            assert!(s.iter().any(|p| p[0] == k) && s.iter().any(|p| p[1] == k));
        }
    }
}

#[test]
fn explicit_circle_has_gaps_exactly_where_predicted() {
    let mut total = 0;
    for r in 1..=100 {
        let s = offsets(&circle(r, CircleAlgorithm::Explicit));
        // one pixel per column per half: read the quadrant x, y >= 0 back
        let y_of = |x: i32| -> i32 {
            let ys: Vec<i32> = s
                .iter()
                .filter(|p| p[0] == x && p[1] >= 0)
                .map(|p| p[1])
                .collect();
            assert_eq!(ys.len(), 1, "r = {r}, column {x}: {ys:?}");
            ys[0]
        };
        let seen: Vec<(i32, i32)> = (0..r)
            .filter_map(|x| {
                let skipped = y_of(x) - y_of(x + 1) - 1;
                (skipped > 0).then_some((x, skipped))
            })
            .collect();
        let predicted = explicit_gaps(r);
        assert_eq!(seen, predicted, "r = {r}");
        // the derivation's bounds: none while the slope stays within 1 ...
        let f = |x: i32| (f64::from(r * r - x * x)).sqrt();
        for &(x, _) in &seen {
            assert!(
                f64::from(x + 1) > f64::from(r) / 2f64.sqrt(),
                "r = {r}, x = {x}"
            );
        }
        // ... and one wherever the function falls by 2 or more
        for x in 0..r {
            if f(x) - f(x + 1) >= 2.0 {
                assert!(seen.iter().any(|g| g.0 == x), "r = {r}, x = {x}");
            }
        }
        // mirrored: the whole circle's gaps are 4 times the quadrant's
        total += seen.len();
        assert_eq!(connected(&s), seen.is_empty(), "r = {r}");
    }
    assert!(total > 100, "{total}");
}

/// The DDA's step is ε R with ε = 2^-n: gap-free (each step to an
/// 8-neighbour or the same pixel) while the spiral's radius R stays below
/// 2^n. A pixel at most 2^n - 1 from the centre has R < 2^n - 0.29.
#[test]
fn dda_circle_is_gap_free_while_its_step_is_short_and_spirals_outward() {
    let mut checked = 0;
    for r in [1, 3, 10, 31, 64, 200, 1000] {
        let c = circle(r, CircleAlgorithm::Dda);
        let limit = f64::from(1u32 << dda_shift(r)) - 1.0;
        let mut pts = Vec::new();
        circle_offsets(&c, &mut |x, y| pts.push([x, y]));
        let radius = |p: [i32; 2]| f64::from(p[0]).hypot(f64::from(p[1]));
        for w in pts.windows(2) {
            if radius(w[0]) <= limit {
                let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
                assert!(dx.abs() <= 1 && dy.abs() <= 1, "r = {r}: {w:?}");
                checked += 1;
            }
        }
        assert!(radius(*pts.last().unwrap()) > radius(pts[0]), "r = {r}");
    }
    assert!(checked > 5000, "{checked}");
}

fn circles_scene() -> Scene2D {
    let mut shapes = Vec::new();
    let mut k = 0;
    for (i, algorithm) in CircleAlgorithm::ALL.into_iter().enumerate() {
        for (j, r) in [1, 4, 9, 17, 30].into_iter().enumerate() {
            let arc = match (i + j) % 3 {
                0 => None,
                1 => Some([-30.0 + 17.0 * j as f64, 100.0 + 40.0 * i as f64]),
                _ => Some([200.0, 470.0]),
            };
            shapes.push(Shape::Circle(Circle {
                center: [8 + 20 * i as i32, 6 + 13 * j as i32],
                radius: r,
                algorithm,
                arc,
                color: common::color(k),
            }));
            k += 1;
        }
    }
    // one far off the target, one huge across it
    shapes.push(Shape::Circle(Circle {
        center: [-500, 30],
        radius: 520,
        algorithm: CircleAlgorithm::Dda,
        arc: None,
        color: common::color(k),
    }));
    Scene2D {
        width: 64,
        height: 64,
        background: [0, 0, 0],
        shapes,
        clip: Some([2, 1, 61, 63]),
    }
}

#[test]
fn compute_and_cpu_draw_every_circle_algorithm_identically() {
    let s = circles_scene();
    let g = common::gpu();
    let drawing = g.strategies_drawing(&s);
    drop(g);
    assert!(drawing.contains(&"compute"), "{drawing:?}");
    for strategy in drawing {
        let drawn = common::matches_cpu(strategy, "circles", &s);
        assert!(drawn > 400, "{strategy}: {drawn}");
    }
}

#[test]
fn strategies_without_circles_refuse_them() {
    let s = circles_scene();
    let mut g = common::gpu();
    let Err(e) = g.inner().render("graphics", &s, None) else {
        panic!("graphics draws no circles")
    };
    assert!(e.to_string().contains("draws no circles"), "{e}");
}

#[test]
fn circle_errors_name_the_field() {
    let head = "width = 32\nheight = 32\n";
    for (body, want) in [
        ("[[circles]]\ncenter = [4, 4]\nradius = 0\n", "toolbox.toml: circles[0].radius: 0 px is not a valid radius"),
        ("[[circles]]\ncenter = [4, 4]\nradius = 3000\n", "toolbox.toml: circles[0].radius: 3000 px is not a valid radius"),
        ("[[circles]]\ncenter = [4, 4]\nradius = 2.5\n", "toolbox.toml: circles[0].radius: 2.5 is not an integer"),
        ("[[circles]]\ncenter = [4.5, 4]\nradius = 2\n", "toolbox.toml: circles[0].center[0]: 4.5 is not an integer"),
        ("[[circles]]\ncenter = [4, 4]\nradius = 2\narc = [90, 10]\n", "toolbox.toml: circles[0].arc: [90, 10]: need start < end"),
        ("[[circles]]\ncenter = [4, 4]\nradius = 2\narc = [0, nan]\n", "toolbox.toml: circles[0].arc[1]: coordinate is NaN"),
        ("[[shapes]]\nkind = \"circle\"\ncenter = [4, 4]\nradius = 2\nalgorithm = \"bresenham\"\n", "toolbox.toml: shapes[0].algorithm: is a line algorithm"),
        ("[[shapes]]\nkind = \"line\"\nfrom = [4, 4]\nto = [5, 5]\nalgorithm = \"midpoint\"\n", "toolbox.toml: shapes[0].algorithm: is a circle algorithm"),
        ("window = [0, 0, 2, 1]\n[[circles]]\ncenter = [1, 1]\nradius = 0.2\n", "toolbox.toml: circles[0]: the window maps x by 16 px and y by 32 px"),
    ] {
        let m = load_err(&format!("{head}{body}"));
        assert!(m.starts_with(want), "{body}: {m}");
    }
}

#[test]
fn windowed_arcs_turn_over_with_the_y_axis() {
    // 8 px per unit; a quarter arc 0..90 degrees y up is 270..360 y down
    let s = load(
        "width = 32\nheight = 32\nwindow = [0, 0, 4, 4]\n\
         [[circles]]\ncenter = [2, 2]\nradius = 1.5\narc = [0, 90]\nalgorithm = \"midpoint\"\n",
    );
    let Shape::Circle(c) = &s.shapes[0] else {
        panic!("not a circle")
    };
    assert_eq!(
        (c.center, c.radius, c.arc),
        ([16, 16], 12, Some([-90.0, 0.0]))
    );
    let set = offsets(c);
    assert!(set.contains(&[12, 0]) && set.contains(&[0, -12]));
    assert!(set.iter().all(|p| p[0] >= 0 && p[1] <= 0), "{set:?}");
}
