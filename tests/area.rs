//! Exact area sampling (`aa::area`): closed-form fractions, fill rules,
//! shared edges, the conflation artifact and the driver. No device.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::aa::area::{conflation_demo, coverage, coverage_conflated, polygon_coverage, render};
use trazo::aa::render::cpu_flat;
use trazo::aa::{Antialias, Method};
use trazo::scene::{snap, FillRule, Line, LineAlgorithm, Polygon, Scene2D, Shape};

/// On the 1/256 grid, as scene vertices are.
fn snapped(p: [f64; 2]) -> [f64; 2] {
    p.map(|v| f64::from(snap(v)) / 256.0)
}

fn shoelace(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    0.5 * (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        .abs()
}

/// The area of the unit pixel at (px, py) on the side of the directed line
/// through `a` and `b` where the cross product is positive: the pixel square
/// clipped against the half-plane, then the shoelace formula.
fn half_plane_area(a: [f64; 2], b: [f64; 2], px: f64, py: f64) -> f64 {
    let side = |p: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    let square = [
        [px, py],
        [px + 1.0, py],
        [px + 1.0, py + 1.0],
        [px, py + 1.0],
    ];
    let mut out = Vec::new();
    for i in 0..4 {
        let (p, q) = (square[i], square[(i + 1) % 4]);
        let (sp, sq) = (side(p), side(q));
        if sp >= 0.0 {
            out.push(p);
        }
        if (sp > 0.0 && sq < 0.0) || (sp < 0.0 && sq > 0.0) {
            let t = sp / (sp - sq);
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    }
    if out.len() < 3 {
        0.0
    } else {
        shoelace(&out)
    }
}

fn scene(width: u32, height: u32, shapes: Vec<Shape>) -> Scene2D {
    Scene2D {
        width,
        height,
        background: [0, 0, 255],
        shapes,
        clip: None,
    }
}

fn polygon(points: &[[f64; 2]], color: [u8; 3]) -> Shape {
    Shape::Polygon(Polygon {
        points: points.iter().map(|p| [snap(p[0]), snap(p[1])]).collect(),
        rule: FillRule::NonZero,
        color,
    })
}

#[test]
fn inside_is_exactly_one_and_outside_exactly_zero() {
    // A triangle with vertices off the pixel grid; pixels are classified
    // by the exact edge tests of their four corners.
    let tri = [[3.3, 2.1], [28.7, 9.45], [7.2, 29.9]].map(snapped);
    let cov = polygon_coverage(&tri, FillRule::NonZero, 32, 32);
    let inside = |p: [f64; 2]| {
        (0..3).all(|i| {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
        })
    };
    let outside_of_edge = |p: [f64; 2], i: usize| {
        let (a, b) = (tri[i], tri[(i + 1) % 3]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) <= 0.0
    };
    let (mut full, mut empty) = (0, 0);
    for y in 0..32 {
        for x in 0..32 {
            let (fx, fy) = (f64::from(x), f64::from(y));
            let corners = [
                [fx, fy],
                [fx + 1.0, fy],
                [fx, fy + 1.0],
                [fx + 1.0, fy + 1.0],
            ];
            let c = cov[(y * 32 + x) as usize];
            if corners.iter().all(|&p| inside(p)) {
                assert_eq!(c, 1.0, "pixel ({x}, {y}) is inside");
                full += 1;
            } else if (0..3).any(|i| corners.iter().all(|&p| outside_of_edge(p, i))) {
                assert_eq!(c, 0.0, "pixel ({x}, {y}) is outside");
                empty += 1;
            } else {
                assert!((0.0..=1.0).contains(&c));
            }
        }
    }
    assert!(full > 100 && empty > 300, "{full} inside, {empty} outside");
    // Both rules agree on a simple polygon.
    assert_eq!(cov, polygon_coverage(&tri, FillRule::EvenOdd, 32, 32));
}

#[test]
fn triangles_sharing_an_edge_sum_to_their_union() {
    let mut rng = Pcg64::seed_from_u64(9);
    for _ in 0..20 {
        let mut pt = || snapped([rng.random_range(-4.0..36.0), rng.random_range(-4.0..36.0)]);
        let (a, b, c, d) = (pt(), pt(), pt(), pt());
        let side = |p: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        // c and d strictly on opposite sides of the shared edge ab.
        if side(c) * side(d) >= 0.0 {
            continue;
        }
        let t1 = polygon_coverage(&[a, b, c], FillRule::NonZero, 32, 32);
        let t2 = polygon_coverage(&[b, a, d], FillRule::EvenOdd, 32, 32);
        let union = polygon_coverage(&[a, d, b, c], FillRule::NonZero, 32, 32);
        for i in 0..t1.len() {
            assert!(
                (t1[i] + t2[i] - union[i]).abs() < 1e-6,
                "pixel {i}: {} + {} != {}",
                t1[i],
                t2[i],
                union[i]
            );
        }
    }
}

#[test]
fn a_half_plane_gives_its_exact_fraction() {
    // Huge triangles whose one edge crosses the 8x8 target: inside the
    // target they are the half-plane left of that edge.
    let mut rng = Pcg64::seed_from_u64(90);
    let mut partial = 0;
    for k in 0..24 {
        let angle = f64::from(k) * std::f64::consts::PI / 12.0 + 0.01;
        let (dx, dy) = (angle.cos(), angle.sin());
        let c = [rng.random_range(2.0..6.0), rng.random_range(2.0..6.0)];
        let a = snapped([c[0] - 2000.0 * dx, c[1] - 2000.0 * dy]);
        let b = snapped([c[0] + 2000.0 * dx, c[1] + 2000.0 * dy]);
        // The third vertex far on the positive side.
        let far = snapped([c[0] - 4000.0 * dy, c[1] + 4000.0 * dx]);
        let cov = polygon_coverage(&[a, b, far], FillRule::NonZero, 8, 8);
        for y in 0..8 {
            for x in 0..8 {
                let want = half_plane_area(a, b, f64::from(x), f64::from(y));
                let got = cov[(y * 8 + x) as usize];
                assert!(
                    (got - want).abs() < 1e-12,
                    "angle {angle}: pixel ({x}, {y}) {got} != {want}"
                );
                if want > 0.0 && want < 1.0 {
                    partial += 1;
                }
            }
        }
    }
    assert!(partial > 100);
}

#[test]
fn a_pentagram_under_both_rules() {
    let star: Vec<[f64; 2]> = (0..5)
        .map(|k| {
            let t = f64::from(k * 2) * std::f64::consts::TAU / 5.0 - std::f64::consts::FRAC_PI_2;
            snapped([16.0 + 14.0 * t.cos(), 16.0 + 14.0 * t.sin()])
        })
        .collect();
    let even = polygon_coverage(&star, FillRule::EvenOdd, 32, 32);
    let nonzero = polygon_coverage(&star, FillRule::NonZero, 32, 32);
    // The inner pentagon's radius is about 5.3 px: the 3x3 pixels around
    // the centre lie inside it.
    for y in 15..18 {
        for x in 15..18 {
            assert_eq!(even[y * 32 + x], 0.0);
            assert_eq!(nonzero[y * 32 + x], 1.0);
        }
    }
    // Non-zero covers the outline plus the inner pentagon; even-odd the
    // outline only: their difference is the inner pentagon's area.
    let r_inner =
        14.0 * (std::f64::consts::PI / 5.0 * 2.0).cos() / (std::f64::consts::PI / 5.0).cos();
    let pentagon = 2.5 * r_inner * r_inner * (std::f64::consts::TAU / 5.0).sin();
    let diff: f64 = nonzero.iter().zip(&even).map(|(n, e)| n - e).sum();
    // The vertices are snapped to 1/256 px, which moves the area slightly.
    assert!((diff - pentagon).abs() < 0.1, "{diff} vs {pentagon}");
    assert!(nonzero.iter().zip(&even).all(|(n, e)| n >= e));
}

#[test]
fn total_coverage_is_the_shoelace_area() {
    let mut rng = Pcg64::seed_from_u64(5);
    for n in [3, 5, 12, 40] {
        // A star-shaped polygon (radii random), simple by construction.
        let poly: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = f64::from(k) * std::f64::consts::TAU / f64::from(n);
                let r = rng.random_range(3.0..15.0);
                snapped([16.0 + r * t.cos(), 16.0 + r * t.sin()])
            })
            .collect();
        let want = shoelace(&poly);
        for rule in [FillRule::EvenOdd, FillRule::NonZero] {
            let got: f64 = polygon_coverage(&poly, rule, 32, 32).iter().sum();
            assert!(
                ((got - want) / want).abs() < 1e-9,
                "{n} vertices: {got} vs {want}"
            );
        }
    }
}

#[test]
fn degenerate_input_gives_no_nan() {
    let f = |p: &[[f64; 2]]| polygon_coverage(p, FillRule::NonZero, 16, 16);
    // Zero area: collinear points, a repeated point, two points.
    for p in [
        vec![[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]],
        vec![[3.0, 3.0], [3.0, 3.0], [3.0, 3.0]],
        vec![[2.0, 7.0], [12.0, 7.0]],
    ] {
        assert!(f(&p).iter().all(|&c| c == 0.0), "{p:?}");
    }
    // Edges exactly on pixel boundaries: whole pixels, exactly.
    let square = f(&[[2.0, 3.0], [9.0, 3.0], [9.0, 11.0], [2.0, 11.0]]);
    for y in 0..16 {
        for x in 0..16 {
            let inside = (2..9).contains(&x) && (3..11).contains(&y);
            assert_eq!(square[y * 16 + x], if inside { 1.0 } else { 0.0 });
        }
    }
    // Huge coordinates: a quadrilateral reaching 8192 px beyond the target
    // covers it all.
    let huge = f(&[
        [-8192.0, -8000.0],
        [8208.0, -8192.0],
        [8000.0, 8208.0],
        [-8192.0, 8100.5],
    ]);
    assert!(huge.iter().all(|&c| c == 1.0));
    // Coincident edges: the same square twice under even-odd is empty.
    let twice = [
        [2.0, 2.0],
        [6.5, 2.0],
        [6.5, 6.5],
        [2.0, 6.5],
        [2.0, 2.0],
        [6.5, 2.0],
        [6.5, 6.5],
        [2.0, 6.5],
    ];
    assert!(polygon_coverage(&twice, FillRule::EvenOdd, 16, 16)
        .iter()
        .all(|&c| c == 0.0));
    let nz = polygon_coverage(&twice, FillRule::NonZero, 16, 16);
    assert!(nz.iter().all(|c| c.is_finite()));
    assert!((nz.iter().sum::<f64>() - 4.5 * 4.5).abs() < 1e-12);
}

#[test]
fn later_shapes_hide_earlier_ones() {
    // A green square over half of a red one: where they overlap only green
    // shows, exactly.
    let s = scene(
        16,
        16,
        vec![
            polygon(
                &[[2.0, 2.0], [10.0, 2.0], [10.0, 10.0], [2.0, 10.0]],
                [255, 0, 0],
            ),
            polygon(
                &[[6.0, 2.0], [14.0, 2.0], [14.0, 10.0], [6.0, 10.0]],
                [0, 255, 0],
            ),
        ],
    );
    let c = coverage(&s);
    assert_eq!(c[3 * 16 + 4], [255.0, 0.0, 0.0, 255.0]);
    assert_eq!(c[3 * 16 + 7], [0.0, 255.0, 0.0, 255.0]);
    assert_eq!(c[3 * 16 + 12], [0.0, 255.0, 0.0, 255.0]);
    assert_eq!(c[12 * 16 + 7], [0.0, 0.0, 255.0, 255.0]);
    // A half-pixel overlap: the pixel (5, 5) is half red, half green.
    let s = scene(
        16,
        16,
        vec![
            polygon(
                &[[2.0, 2.0], [6.0, 2.0], [6.0, 10.0], [2.0, 10.0]],
                [255, 0, 0],
            ),
            polygon(
                &[[5.5, 2.0], [14.0, 2.0], [14.0, 10.0], [5.5, 10.0]],
                [0, 255, 0],
            ),
        ],
    );
    assert_eq!(coverage(&s)[5 * 16 + 5], [127.5, 127.5, 0.0, 255.0]);
}

#[test]
fn the_clip_leaves_background_outside() {
    let mut s = scene(
        16,
        16,
        vec![polygon(
            &[[0.0, 0.0], [16.0, 0.0], [16.0, 16.0], [0.0, 16.0]],
            [255, 255, 0],
        )],
    );
    s.clip = Some([4, 5, 9, 12]);
    let c = coverage(&s);
    for y in 0..16 {
        for x in 0..16 {
            let inside = (4..9).contains(&x) && (5..12).contains(&y);
            let want = if inside {
                [255.0, 255.0, 0.0, 255.0]
            } else {
                [0.0, 0.0, 255.0, 255.0]
            };
            assert_eq!(c[y * 16 + x], want, "({x}, {y})");
        }
    }
    assert_eq!(coverage_conflated(&s), c);
}

#[test]
fn a_line_counts_as_its_one_pixel_region() {
    // Horizontal line: exactly its pixel row, half-open.
    let s = scene(
        16,
        8,
        vec![Shape::Line(Line {
            from: [2, 3],
            to: [12, 3],
            algorithm: LineAlgorithm::Dda,
            color: [255, 255, 255],
        })],
    );
    let c = coverage(&s);
    for y in 0..8 {
        for x in 0..16 {
            let on = y == 3 && (2..12).contains(&x);
            let want = if on {
                [255.0; 4]
            } else {
                [0.0, 0.0, 255.0, 255.0]
            };
            assert_eq!(c[y * 16 + x], want);
        }
    }
    // A diagonal line's region is one pixel thick: its total area is its
    // length along the major axis (10 columns).
    let s = scene(
        16,
        16,
        vec![Shape::Line(Line {
            from: [2, 3],
            to: [12, 8],
            algorithm: LineAlgorithm::Bresenham,
            color: [255, 255, 255],
        })],
    );
    let red: f64 = coverage(&s).iter().map(|p| p[0] / 255.0).sum();
    assert!((red - 10.0).abs() < 1e-9, "{red}");
}

#[test]
fn conflation_bleeds_background_along_the_seam_and_area_sampling_does_not() {
    let s = conflation_demo();
    let (w, h) = (s.width as usize, s.height as usize);
    let pts = |shape: &Shape| match shape {
        Shape::Polygon(p) => p
            .points
            .iter()
            .map(|q| [f64::from(q[0]) / 256.0, f64::from(q[1]) / 256.0])
            .collect::<Vec<_>>(),
        Shape::Line(_) | Shape::Circle(_) => unreachable!(),
    };
    let a = polygon_coverage(&pts(&s.shapes[0]), FillRule::NonZero, s.width, s.height);
    let b = polygon_coverage(&pts(&s.shapes[1]), FillRule::NonZero, s.width, s.height);
    let exact = coverage(&s);
    let conflated = coverage_conflated(&s);
    let mut seam = 0;
    let mut least_share = f64::MAX;
    for i in 0..w * h {
        // Background share: blue, since neither triangle has any.
        let share = |c: &[f64; 4]| c[2] / 255.0;
        if (a[i] + b[i] - 1.0).abs() < 1e-12 {
            // Covered by the union: no background at all.
            assert_eq!(share(&exact[i]), 0.0, "pixel {i}");
            assert!((exact[i][0] / 255.0 - a[i]).abs() < 1e-12);
            assert!((exact[i][1] / 255.0 - b[i]).abs() < 1e-12);
            if a[i] > 0.0 && b[i] > 0.0 {
                // On the seam: blending a then b leaves (1 - a)(1 - b).
                let want = (1.0 - a[i]) * (1.0 - b[i]);
                assert!((share(&conflated[i]) - want).abs() < 1e-12);
                least_share = least_share.min(want);
                seam += 1;
            } else {
                assert_eq!(share(&conflated[i]), 0.0);
            }
        }
    }
    // The seam crosses 28 columns; every seam pixel keeps some background.
    assert!(seam >= 28, "{seam} seam pixels");
    assert!(least_share > 0.005, "{least_share}");
    // The rounded images show it too.
    let (e, c) = (render(&s, false), render(&s, true));
    let blue = |img: &image::RgbaImage| img.pixels().map(|p| u32::from(p.0[2])).sum::<u32>();
    assert!(blue(&c) > blue(&e) + 28);
}

#[test]
fn the_driver_renders_area_sampling() {
    let mut s = conflation_demo();
    s.shapes.push(Shape::Line(Line {
        from: [1, 1],
        to: [29, 13],
        algorithm: LineAlgorithm::Bresenham,
        color: [255, 255, 255],
    }));
    for (method, conflated) in [(Method::Area, false), (Method::AreaConflated, true)] {
        let f = cpu_flat(&s, None, &Antialias::new(method)).unwrap();
        assert_eq!(f.image, render(&s, conflated));
        assert_eq!((f.passes, f.tiles, f.samples_per_pixel), (1, 1, 1));
    }
}

/// The winding number of the closed polygon `p` around `q`.
fn winding(p: &[[f64; 2]], q: [f64; 2]) -> i32 {
    let mut w = 0;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        let side = (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
        if a[1] <= q[1] && b[1] > q[1] && side > 0.0 {
            w += 1;
        } else if b[1] <= q[1] && a[1] > q[1] && side < 0.0 {
            w -= 1;
        }
    }
    w
}

#[test]
fn overlapping_self_intersecting_polygons_agree_with_a_dense_point_sample() {
    // An independent check of visibility and both rules: each pixel
    // sampled at n x n points by winding numbers. A straight boundary
    // misclassifies at most about one sample per sample row, so each edge
    // meeting a pixel moves its n x n estimate by at most 2/n of the
    // largest channel step (255).
    const N: u32 = 64;
    let mut rng = Pcg64::seed_from_u64(77);
    for round in 0..6 {
        let shapes: Vec<(Vec<[f64; 2]>, FillRule, [u8; 3])> = (0..3)
            .map(|k| {
                let pts = (0..7)
                    .map(|_| snapped([rng.random_range(-2.0..10.0), rng.random_range(-2.0..10.0)]))
                    .collect();
                let rule = if rng.random_bool(0.5) {
                    FillRule::EvenOdd
                } else {
                    FillRule::NonZero
                };
                let mut c = [0, 0, 0];
                c[k] = 255;
                (pts, rule, c)
            })
            .collect();
        let s = Scene2D {
            width: 8,
            height: 8,
            background: [40, 40, 40],
            shapes: shapes
                .iter()
                .map(|(p, rule, color)| {
                    Shape::Polygon(Polygon {
                        points: p.iter().map(|q| [snap(q[0]), snap(q[1])]).collect(),
                        rule: *rule,
                        color: *color,
                    })
                })
                .collect(),
            clip: None,
        };
        let exact = coverage(&s);
        for y in 0..8 {
            for x in 0..8 {
                let mut sum = [0.0; 3];
                for j in 0..N {
                    for i in 0..N {
                        let q = [
                            f64::from(x) + (f64::from(i) + 0.5) / f64::from(N),
                            f64::from(y) + (f64::from(j) + 0.5) / f64::from(N),
                        ];
                        let top = shapes.iter().rev().find(|(p, rule, _)| {
                            let w = winding(p, q);
                            match rule {
                                FillRule::EvenOdd => w % 2 != 0,
                                FillRule::NonZero => w != 0,
                            }
                        });
                        let c = top.map_or([40, 40, 40], |t| t.2);
                        for k in 0..3 {
                            sum[k] += f64::from(c[k]) / f64::from(N * N);
                        }
                    }
                }
                let (fx, fy) = (f64::from(x), f64::from(y));
                let meeting = shapes
                    .iter()
                    .flat_map(|(p, _, _)| (0..p.len()).map(move |i| (p[i], p[(i + 1) % p.len()])))
                    .filter(|(a, b)| {
                        a[0].min(b[0]) <= fx + 1.0
                            && a[0].max(b[0]) >= fx
                            && a[1].min(b[1]) <= fy + 1.0
                            && a[1].max(b[1]) >= fy
                    })
                    .count();
                let tol = 255.0 * 2.0 / f64::from(N) * meeting as f64;
                let px = exact[(y * 8 + x) as usize];
                for k in 0..3 {
                    assert!(
                        (px[k] - sum[k]).abs() <= tol,
                        "round {round}, pixel ({x}, {y}), channel {k}: {} vs {} (tolerance {tol})",
                        px[k],
                        sum[k]
                    );
                }
            }
        }
    }
}
