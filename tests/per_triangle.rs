//! Corner cases of the per-triangle and hybrid strategies, as exact pixel
//! sets: centres exactly on vertices and edges (the top-left rule), tiny and
//! sliver triangles, triangles whose bounding box is larger than one
//! invocation's loop budget, coordinates at COORD_MARGIN, 3D depth ties,
//! and truncation reported as an error. Every exactness test of the other
//! files runs both strategies too (they are in the registry).

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use common::{assert_same, gpu, scene};
use trazo::constants::{FIXED_ONE, NO_TRIANGLE};
use trazo::gpu::GpuError;
use trazo::render::Variant;
use trazo::scene::file::Limits;
use trazo::scene::{file3d, FillRule, Polygon, Scene2D, Shape, COORD_MARGIN};

const F: i32 = FIXED_ONE;
const OURS: [&str; 2] = ["per-triangle", "hybrid"];

fn tri(points: [[i32; 2]; 3], index: usize) -> Shape {
    let c = (index as u32 + 1).wrapping_mul(2_654_435_761);
    Shape::Polygon(Polygon {
        points: points.to_vec(),
        rule: FillRule::NonZero,
        color: [(c >> 24) as u8 | 1, (c >> 16) as u8, (c >> 8) as u8],
    })
}

/// Pixels not of the background.
fn drawn(s: &Scene2D, name: &str) -> BTreeSet<(u32, u32)> {
    let mut g = gpu();
    let image = g.render(name, s, None);
    image
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[..3] != [0, 0, 0])
        .map(|(x, y, _)| (x, y))
        .collect()
}

/// Ours and the oracle draw exactly `expected`.
fn assert_pixels(name: &str, s: &Scene2D, expected: &BTreeSet<(u32, u32)>) {
    for strategy in OURS.iter().chain(&["cpu"]) {
        let got = drawn(s, strategy);
        assert_eq!(&got, expected, "{name}: {strategy}");
    }
}

/// Ours equal the oracle, image for image.
fn assert_like_cpu(name: &str, s: &Scene2D) {
    let mut g = gpu();
    let cpu = g.render("cpu", s, None);
    for strategy in OURS {
        let ours = g.render(strategy, s, None);
        assert_same(name, ("cpu", &cpu), (strategy, &ours));
    }
}

fn set(f: impl Fn(u32, u32) -> bool, w: u32, h: u32) -> BTreeSet<(u32, u32)> {
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| f(x, y))
        .collect()
}

#[test]
fn vertices_on_pixel_centres_follow_the_top_left_rule() {
    // The square of centres (0.5, 0.5) .. (4.5, 4.5), cut along its
    // diagonal. Lower-left half: left and top edges through centres are
    // in, the diagonal (a right edge here) out.
    let c = |x: i32, y: i32| [x * F + F / 2, y * F + F / 2];
    let lower = tri([c(0, 0), c(4, 0), c(0, 4)], 0);
    let s = scene(8, 8, vec![lower.clone()]);
    assert_pixels("lower half", &s, &set(|x, y| x + y < 4, 8, 8));
    // Upper-right half: the diagonal is its left/top edge (in), its right
    // and bottom edges through centres out.
    let upper = tri([c(4, 0), c(4, 4), c(0, 4)], 1);
    let s = scene(8, 8, vec![upper.clone()]);
    assert_pixels(
        "upper half",
        &s,
        &set(|x, y| x + y >= 4 && x < 4 && y < 4, 8, 8),
    );
    // Both, either winding: every centre of the square exactly once.
    let reversed = tri([c(0, 4), c(4, 4), c(4, 0)], 1);
    for second in [upper, reversed] {
        let s = scene(8, 8, vec![lower.clone(), second]);
        assert_pixels("both halves", &s, &set(|x, y| x < 4 && y < 4, 8, 8));
        assert_like_cpu("both halves", &s);
    }
}

#[test]
fn edges_through_centres_and_horizontal_edges() {
    // A right triangle whose horizontal edge lies on row 2's centres (top
    // edge: in) and whose vertical edge lies on column 6's centres (right
    // edge: out): rows 2..6, columns up to the hypotenuse.
    let s = scene(
        12,
        12,
        vec![tri(
            [
                [F / 2, 2 * F + F / 2],
                [6 * F + F / 2, 2 * F + F / 2],
                [6 * F + F / 2, 8 * F + F / 2],
            ],
            0,
        )],
    );
    // centre (x + .5, y + .5) right of or on the hypotenuse x - y = -2
    // through (0.5, 2.5), strictly left of x = 6.5, on or below y = 2.5,
    // strictly above y = 8.5 (a vertex only: the hypotenuse and the
    // vertical edge meet there)
    let expected = set(|x, y| y >= 2 && x < 6 && y < 8 && x + 2 >= y, 12, 12);
    assert_pixels("right triangle", &s, &expected);
    // flipped vertically: the horizontal edge is now a bottom edge (out)
    let s = scene(
        12,
        12,
        vec![tri(
            [
                [F / 2, 8 * F + F / 2],
                [6 * F + F / 2, 8 * F + F / 2],
                [6 * F + F / 2, 2 * F + F / 2],
            ],
            0,
        )],
    );
    let expected = set(|x, y| y >= 3 && x < 6 && y < 8 && x + y >= 8, 12, 12);
    assert_pixels("flipped", &s, &expected);
}

#[test]
fn tiny_and_sliver_triangles() {
    // One sub-pixel triangle per 4x4 tile: around a centre, just missing
    // it, touching it with a left edge or with a right edge; slivers of one
    // 1/256 px across, along rows, columns and diagonals; zero area.
    let mut shapes = Vec::new();
    let mut k = 0;
    let mut at = |x: i32, y: i32, p: [[i32; 2]; 3]| {
        let o = [4 * F * x, 4 * F * y];
        shapes.push(tri(p.map(|v| [v[0] + o[0], v[1] + o[1]]), k));
        k += 1;
    };
    let h = F / 2;
    at(0, 0, [[h - 3, h - 3], [h + 4, h - 1], [h, h + 5]]); // around a centre
    at(1, 0, [[h + 1, h - 3], [h + 6, h], [h + 1, h + 4]]); // just right of it
    at(2, 0, [[h, h - 3], [h + 6, h], [h, h + 4]]); // left edge through it
    at(3, 0, [[h, h - 3], [h, h + 4], [h - 6, h]]); // right edge through it
    at(0, 1, [[0, h], [3 * F, h], [0, h + 1]]); // along a row of centres
    at(1, 1, [[0, h], [0, h - 1], [3 * F, h]]); // just above it
    at(2, 1, [[h, 0], [h + 1, 3 * F], [h, 3 * F]]); // down a column
    at(3, 1, [[0, 0], [3 * F, 3 * F + 1], [3 * F, 3 * F]]); // diagonal
    at(0, 2, [[0, 0], [F, F], [2 * F, 2 * F]]); // zero area
    at(1, 2, [[h, h], [h, h], [3 * F, h]]); // repeated vertex
    let s = scene(16, 16, shapes);
    assert_like_cpu("tiny and slivers", &s);
    // where exactly: the centre (0.5, 0.5) of tile 0, the left-edge case,
    // the row sliver's top edge (three centres), the column sliver's left
    // edge (three centres), and nothing else
    let mut expected: BTreeSet<(u32, u32)> = [(0, 0), (8, 0)].into();
    expected.extend([(0, 4), (1, 4), (2, 4)]);
    expected.extend([(8, 4), (8, 5), (8, 6)]);
    let diagonal: Vec<(u32, u32)> = drawn(&s, "cpu")
        .into_iter()
        .filter(|&(x, y)| x >= 12 && (4..8).contains(&y))
        .collect();
    expected.extend(diagonal);
    assert_pixels("tiny and slivers", &s, &expected);
}

#[test]
fn triangles_larger_than_one_invocations_loop_budget() {
    // 1024x256: a bounding box of 262144 pixels, four times the 65535
    // loop passes lavapipe lets one invocation run; split into tiles.
    let (w, h) = (1024, 256);
    let s = scene(
        w,
        h,
        vec![
            tri([[0, 0], [w as i32 * F, 3 * F], [100 * F, h as i32 * F]], 0),
            tri(
                [
                    [w as i32 * F, h as i32 * F],
                    [10 * F, 200 * F + 7],
                    [900 * F + 3, 1],
                ],
                1,
            ),
        ],
    );
    assert_like_cpu("larger than the budget", &s);
    assert!(drawn(&s, "per-triangle").len() > 100_000);
}

#[test]
fn coordinates_at_the_margin() {
    // Vertices COORD_MARGIN outside the target on every side: edge
    // functions of 2^24 fixed-point units squared (int64 in the shader).
    let (w, h) = (96i32, 64i32);
    let m = COORD_MARGIN;
    let shapes = [
        tri(
            [
                [-m * F, -m * F],
                [(w + m) * F, 5 * F + 3],
                [7 * F, (h + m) * F],
            ],
            0,
        ),
        tri(
            [
                [(w + m) * F, (h + m) * F],
                [-m * F, 40 * F + 1],
                [50 * F, -m * F],
            ],
            1,
        ),
        tri(
            [
                [-m * F, 10 * F],
                [(w + m) * F, 10 * F + 1],
                [-m * F, 10 * F + 2],
            ],
            2,
        ),
        tri([[-m * F, -m * F], [(w + m) * F, 0], [0, (h + m) * F]], 3),
    ];
    for k in 1..=shapes.len() {
        let s = scene(w as u32, h as u32, shapes[..k].to_vec());
        assert_like_cpu(&format!("margin {k}"), &s);
    }
    // the last one covers the whole target
    let s = scene(w as u32, h as u32, shapes[3..].to_vec());
    assert_eq!(drawn(&s, "per-triangle").len(), (w * h) as usize);
}

#[test]
fn a_clip_rectangle_cuts_the_tiles() {
    let mut s = scene(
        40,
        30,
        vec![
            tri([[F, F], [39 * F, 2 * F], [3 * F, 29 * F]], 0),
            tri([[5 * F + 9, 5 * F], [9 * F, 6 * F], [6 * F, 9 * F]], 1),
        ],
    );
    s.clip = Some([4, 3, 31, 20]);
    assert_like_cpu("clip", &s);
}

/// Two identical boxes, one red and one blue, and a third turned so that
/// its triangles z-fight theirs: every covered pixel is a depth tie or a
/// z-fight.
fn ties() -> trazo::scene::space::Scene3D {
    let text = r#"
width = 96
height = 72
background = [0, 0, 0, 255]
shading = "flat"
[camera]
type = "look-at"
projection = "perspective"
eye = [1.3, 2.1, 2.7]
center = [0.1, 0.0, -0.2]
window = [-0.6, -0.45, 0.6, 0.45]
near = 1.0
far = 9.0
[[lights]]
type = "directional"
direction = [0.3, -1.0, -0.4]
intensity = [1.0, 1.0, 1.0]
[materials.red]
kd = [0.9, 0.1, 0.1]
[materials.blue]
kd = [0.1, 0.1, 0.9]
[materials.green]
kd = [0.1, 0.9, 0.1]
[[objects]]
material = "red"
mesh = { type = "box", size = [3.0, 0.0001, 3.0] }
transforms = [{ rotate = 23, axis = [1.0, 2.0, 3.0], through = [0.1, 0.2, 0.3] }]
[[objects]]
material = "blue"
mesh = { type = "box", size = [3.0, 0.0001, 3.0] }
transforms = [{ rotate = 23, axis = [1.0, 2.0, 3.0], through = [0.1, 0.2, 0.3] }]
[[objects]]
material = "green"
mesh = { type = "box", size = [3.0, 0.0001, 3.0] }
transforms = [{ rotate_y = 90 }, { rotate = 23, axis = [1.0, 2.0, 3.0], through = [0.1, 0.2, 0.3] }]
"#;
    let limits = Limits {
        max_dimension: 4096,
    };
    file3d::parse(text, "ties.toml", Path::new("."), &limits).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn depth_ties_go_to_the_lower_triangle_as_on_the_pipeline() {
    let s = ties();
    let mut g = gpu();
    let graphics = g.render_mesh("graphics", &s, Variant::Specialised);
    let compute = g.render_mesh("compute", &s, Variant::Specialised);
    let want = graphics.visible.as_ref().unwrap();
    assert_eq!(want, compute.visible.as_ref().unwrap());
    let covered = want.iter().filter(|&&t| t != NO_TRIANGLE).count();
    assert!(covered > 1000, "only {covered} pixels covered");
    // the blue box is identical to the red one: it never wins
    let blue = graphics
        .frame
        .image
        .pixels()
        .filter(|p| p[2] > p[0] && p[2] > p[1])
        .count();
    assert_eq!(blue, 0);
    for strategy in OURS {
        let f = g.render_mesh(strategy, &s, Variant::Specialised);
        assert_eq!(f.visible.as_ref().unwrap(), want, "{strategy}: visible ids");
        // the same visible triangles through the same shade pass
        assert_same(
            "ties",
            ("compute", &compute.frame.image),
            (strategy, &f.frame.image),
        );
    }
}

#[test]
fn truncated_per_triangle_work_is_an_error() {
    // A sentinel longer than lavapipe lets a loop run: no item completes,
    // in 2D and in 3D, and the render fails instead of drawing less.
    let s2 = scene(
        32,
        32,
        vec![tri([[F, F], [20 * F, 2 * F], [3 * F, 25 * F]], 0)],
    );
    let s3 = ties();
    let mut g = gpu();
    let r = g.inner();
    r.set_compute_limits_for_tests(trazo::constants::LOOP_BUDGET, 70_000);
    for strategy in OURS {
        let flat = r.render(strategy, &s2, None);
        let mesh = r.render_mesh(strategy, &s3, Variant::Specialised);
        for (what, e) in [("2D", flat.err()), ("3D", mesh.err())] {
            // per-triangle draws all of them per triangle; hybrid may fail
            // first in the scanline pass of its large triangles
            let ok = match e {
                Some(GpuError::Incomplete { pass, .. }) => {
                    pass == "triangles" || strategy == "hybrid"
                }
                _ => false,
            };
            assert!(ok, "{strategy} {what}: {e:?}");
        }
    }
    r.set_compute_limits_for_tests(trazo::constants::LOOP_BUDGET, 2);
    // and with the usual limits the same scenes draw
    assert!(r.render("per-triangle", &s2, None).is_ok());
}
