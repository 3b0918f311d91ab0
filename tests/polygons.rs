//! Polygons: compute == graphics == cpu, pixel for pixel, and the fill rule
//! covers every pixel exactly once.

mod common;

use common::{assert_all_paths_agree, check_tiled, gpu, scene};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::scene::{snap, FillRule, Polygon, Shape};

const F: i32 = 256;

fn color(index: usize) -> [u8; 3] {
    let c = (index as u32 + 1).wrapping_mul(2_654_435_761);
    [(c >> 24) as u8 | 1, (c >> 16) as u8, (c >> 8) as u8]
}

fn poly(points: &[[f64; 2]], rule: FillRule, index: usize) -> Shape {
    Shape::Polygon(Polygon {
        points: points.iter().map(|p| [snap(p[0]), snap(p[1])]).collect(),
        rule,
        color: color(index),
    })
}

fn fixed_poly(points: Vec<[i32; 2]>, rule: FillRule, index: usize) -> Shape {
    Shape::Polygon(Polygon {
        points,
        rule,
        color: color(index),
    })
}

fn both_rules(name: &str, points: &[[f64; 2]], width: u32, height: u32) {
    for rule in [FillRule::EvenOdd, FillRule::NonZero] {
        assert_all_paths_agree(
            &format!("{name}-{rule:?}"),
            &scene(width, height, vec![poly(points, rule, 0)]),
        );
    }
}

#[test]
fn slivers_thinner_than_a_pixel() {
    both_rules("sliver-h", &[[1.0, 5.3], [60.0, 5.6], [60.0, 5.7]], 64, 16);
    both_rules("sliver-v", &[[5.3, 1.0], [5.45, 1.0], [5.6, 40.0]], 16, 48);
    both_rules(
        "sliver-diag",
        &[[1.0, 1.0], [40.0, 30.0], [40.2, 30.0]],
        48,
        40,
    );
    // through pixel centres exactly
    both_rules(
        "sliver-centres",
        &[[0.5, 3.5], [30.5, 3.5], [30.5, 3.75], [0.5, 3.625]],
        32,
        8,
    );
}

#[test]
fn concave_and_self_intersecting() {
    let star = [
        [16.0, 1.0],
        [25.4, 30.0],
        [1.0, 12.0],
        [31.0, 12.0],
        [6.6, 30.0],
    ];
    both_rules("star", &star, 32, 32);
    let concave = [
        [2.0, 2.0],
        [30.0, 2.0],
        [30.0, 30.0],
        [16.0, 10.25],
        [2.0, 30.0],
    ];
    both_rules("concave", &concave, 32, 32);
    let bowtie = [[2.0, 2.0], [30.0, 30.0], [30.0, 2.0], [2.0, 30.0]];
    both_rules("bowtie", &bowtie, 32, 32);
    // a doubly wound square: even-odd leaves it empty, non-zero fills it
    let twice = [
        [4.0, 4.0],
        [28.0, 4.0],
        [28.0, 28.0],
        [4.0, 28.0],
        [4.0, 4.0],
        [28.0, 4.0],
        [28.0, 28.0],
        [4.0, 28.0],
    ];
    both_rules("wound-twice", &twice, 32, 32);
    // opposite windings cancel under non-zero
    let spiral = [
        [2.0, 2.0],
        [30.0, 2.0],
        [30.0, 30.0],
        [2.0, 30.0],
        [2.0, 8.0],
        [24.0, 8.0],
        [24.0, 24.0],
        [8.0, 24.0],
        [8.0, 2.0],
    ];
    both_rules("spiral", &spiral, 32, 32);
}

#[test]
fn horizontal_edges_and_vertices_on_centres_and_edges() {
    both_rules(
        "rect-centres",
        &[[2.5, 2.5], [12.5, 2.5], [12.5, 9.5], [2.5, 9.5]],
        16,
        12,
    );
    both_rules(
        "rect-edges",
        &[[2.0, 2.0], [12.0, 2.0], [12.0, 9.0], [2.0, 9.0]],
        16,
        12,
    );
    both_rules(
        "tri-flat-top",
        &[[2.5, 2.5], [13.5, 2.5], [8.0, 11.0]],
        16,
        12,
    );
    both_rules(
        "tri-flat-bottom",
        &[[8.0, 1.0], [13.5, 9.5], [2.5, 9.5]],
        16,
        12,
    );
    both_rules(
        "diamond-centres",
        &[[8.5, 0.5], [15.5, 6.5], [8.5, 12.5], [1.5, 6.5]],
        16,
        14,
    );
    both_rules(
        "steps",
        &[
            [1.0, 1.0],
            [5.5, 1.0],
            [5.5, 4.5],
            [9.0, 4.5],
            [9.0, 8.0],
            [1.0, 8.0],
        ],
        12,
        10,
    );
}

#[test]
fn overlapping_polygons_keep_drawing_order() {
    let shapes = vec![
        poly(
            &[[2.0, 2.0], [20.0, 2.0], [20.0, 20.0], [2.0, 20.0]],
            FillRule::EvenOdd,
            0,
        ),
        poly(
            &[[10.0, 10.0], [30.0, 10.0], [30.0, 30.0], [10.0, 30.0]],
            FillRule::NonZero,
            1,
        ),
        poly(
            &[[1.0, 28.0], [16.5, 0.5], [31.0, 28.0]],
            FillRule::EvenOdd,
            2,
        ),
        poly(
            &[[6.0, 6.0], [26.0, 6.0], [16.0, 26.0]],
            FillRule::NonZero,
            3,
        ),
    ];
    let s = scene(32, 32, shapes.clone());
    assert_all_paths_agree("overlap", &s);
    // the last polygon is on top where it covers
    let mut g = gpu();
    let img = g.render("compute", &s, None);
    assert_eq!(img.get_pixel(16, 12).0[..3], color(3));
    let reversed = scene(32, 32, shapes.into_iter().rev().collect());
    let img = g.render("compute", &reversed, None);
    assert_eq!(img.get_pixel(16, 12).0[..3], color(0));
}

#[test]
fn polygons_partly_and_wholly_outside_are_clipped() {
    let shapes = vec![
        poly(
            &[[-10.0, -10.0], [20.0, -5.0], [5.0, 30.0]],
            FillRule::EvenOdd,
            0,
        ),
        poly(
            &[[10.0, 5.0], [50.0, 8.0], [40.0, 40.0], [12.0, 20.0]],
            FillRule::NonZero,
            1,
        ),
        poly(
            &[[-30.0, -30.0], [-5.0, -30.0], [-5.0, -2.0]],
            FillRule::EvenOdd,
            2,
        ),
        poly(
            &[[-100.0, 10.0], [100.0, 11.0], [100.0, 12.5], [-100.0, 13.0]],
            FillRule::EvenOdd,
            3,
        ),
    ];
    assert_all_paths_agree("clipped", &scene(32, 24, shapes));
}

/// A grid of quads, each split into two triangles (along either diagonal),
/// rotated in small steps, on 1/256 coordinates. The triangles are rendered
/// in 8 classes whose members never touch; adding the classes' coverage,
/// every pixel must be covered exactly once inside the grid and never
/// outside it, on every path.
#[test]
fn fill_rule_covers_every_pixel_exactly_once() {
    let (w, h) = (64u32, 64u32);
    let n = 8;
    let cell = 6.25;
    let mut g = gpu();
    for step in 0..8 {
        let angle = f64::from(step) * 0.0731;
        let (s, c) = angle.sin_cos();
        let at = |i: i32, j: i32| {
            let (x, y) = (f64::from(i) * cell - 25.0, f64::from(j) * cell - 25.0);
            [
                snap(32.0 + c * x - s * y + 0.013),
                snap(32.0 + s * x + c * y - 0.007),
            ]
        };
        for diagonal in 0..2 {
            let mut classes: Vec<Vec<Shape>> = vec![Vec::new(); 8];
            for i in 0..n {
                for j in 0..n {
                    let (p00, p10, p11, p01) =
                        (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                    let tris = if diagonal == 0 {
                        [vec![p00, p10, p11], vec![p00, p11, p01]]
                    } else {
                        [vec![p00, p10, p01], vec![p10, p11, p01]]
                    };
                    for (t, tri) in tris.into_iter().enumerate() {
                        let class = ((i % 2) * 4 + (j % 2) * 2) as usize + t;
                        let index = classes[class].len();
                        classes[class].push(fixed_poly(tri, FillRule::EvenOdd, index));
                    }
                }
            }
            // the grid's outline, through every boundary vertex
            let mut outline = Vec::new();
            outline.extend((0..n).map(|i| at(i, 0)));
            outline.extend((0..n).map(|j| at(n, j)));
            outline.extend((0..n).map(|i| at(n - i, n)));
            outline.extend((0..n).map(|j| at(0, n - j)));
            let outline_img = g.render(
                "cpu",
                &scene(w, h, vec![fixed_poly(outline, FillRule::EvenOdd, 0)]),
                None,
            );
            for kind in g.flat_strategies() {
                let mut count = vec![0u32; (w * h) as usize];
                for class in &classes {
                    let img = g.render(kind, &scene(w, h, class.clone()), None);
                    for (x, y, p) in img.enumerate_pixels() {
                        if p.0[..3] != [0, 0, 0] {
                            count[(y * w + x) as usize] += 1;
                        }
                    }
                }
                for (x, y, p) in outline_img.enumerate_pixels() {
                    let inside = p.0[..3] != [0, 0, 0];
                    let n = count[(y * w + x) as usize];
                    assert_eq!(
                        n,
                        u32::from(inside),
                        "{} path, angle step {step}, diagonal {diagonal}: pixel ({x},{y}) covered {n} times",
                        kind
                    );
                }
            }
            drop(g);
            for (k, class) in classes.iter().enumerate() {
                assert_all_paths_agree(
                    &format!("grid-{step}-{diagonal}-{k}"),
                    &scene(w, h, class.clone()),
                );
            }
            g = gpu();
        }
    }
}

/// Seeded random triangles, 10 240 per run, one per 16x16 tile, on 1/256
/// coordinates, both windings.
#[test]
fn random_triangles_property() {
    let mut rng = Pcg64::seed_from_u64(0x7472_6961);
    let tile = 16;
    let width = 256u32;
    let per_row = width as i32 / tile;
    for batch in 0..40 {
        let mut shapes = Vec::new();
        for t in 0..per_row * per_row {
            let o = [(t % per_row) * tile, (t / per_row) * tile];
            // a quarter of the vertices land exactly on pixel centres or edges
            let mut q = || {
                let v = [
                    o[0] * F + rng.random_range(0..tile * F),
                    o[1] * F + rng.random_range(0..tile * F),
                ];
                match rng.random_range(0..8) {
                    0 => [v[0] & !0xff | 0x80, v[1] & !0xff | 0x80],
                    1 => [v[0] & !0xff, v[1] & !0xff],
                    _ => v,
                }
            };
            let tri = vec![q(), q(), q()];
            shapes.push((fixed_poly(tri, FillRule::EvenOdd, t as usize), o));
        }
        check_tiled(&format!("random-triangles-{batch}"), width, tile, &shapes);
    }
}

/// Seeded random polygons of 4 to 12 points: concave and self-intersecting,
/// both rules.
#[test]
fn random_polygons_property() {
    let mut rng = Pcg64::seed_from_u64(0x706f_6c79);
    let tile = 32;
    let width = 256u32;
    let per_row = width as i32 / tile;
    for batch in 0..16 {
        let mut shapes = Vec::new();
        for t in 0..per_row * per_row {
            let o = [(t % per_row) * tile, (t / per_row) * tile];
            let n = rng.random_range(4..=12);
            let pts: Vec<[i32; 2]> = (0..n)
                .map(|_| {
                    [
                        o[0] * F + rng.random_range(0..tile * F),
                        o[1] * F + rng.random_range(0..tile * F),
                    ]
                })
                .collect();
            let rule = if rng.random_bool(0.5) {
                FillRule::EvenOdd
            } else {
                FillRule::NonZero
            };
            shapes.push((fixed_poly(pts, rule, t as usize), o));
        }
        check_tiled(&format!("random-polygons-{batch}"), width, tile, &shapes);
    }
}
