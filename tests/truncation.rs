//! No silent truncation on the compute path: lavapipe ends every loop of an
//! invocation after 65535 iterations in total, shared by the 8 lanes of a
//! SIMD vector. Scenes that mix maximal work of every kind in one vector
//! must still be exact, and a render whose work did not complete must fail
//! with `GpuError::Incomplete`, never return a wrong image.

mod common;

use common::{assert_same, drawn, expect_incomplete, gpu, line, matches_cpu, polygon, scene};
use trazo::gpu::GpuError;
use trazo::render::Variant;
use trazo::scene::file::Limits;
use trazo::scene::{file3d, FillRule, LineAlgorithm, Scene2D, Shape, COORD_MARGIN};

const F: i32 = 256;

/// compute == cpu, exactly; returns the number of pixels drawn, so callers
/// can check the scene really drew what it was built to draw.
fn compute_matches_cpu(name: &str, s: &Scene2D) -> usize {
    matches_cpu("compute", name, s)
}

#[test]
fn maximal_lines_of_every_algorithm_in_one_scene() {
    // 16383 steps each, one line per algorithm, on different rows.
    let shapes: Vec<Shape> = LineAlgorithm::ALL
        .iter()
        .enumerate()
        .map(|(i, &a)| line([0, i as i32], [16383, 7 - i as i32], a, i))
        .collect();
    let n = compute_matches_cpu("maximal-lines-mixed", &scene(16384, 8, shapes));
    assert!(n > 30_000, "only {n} pixels drawn");
}

#[test]
fn three_maximal_lines_two_bresenham_one_dda() {
    let shapes = vec![
        line([0, 0], [16383, 7], LineAlgorithm::Bresenham, 0),
        line([0, 7], [16383, 0], LineAlgorithm::Bresenham, 1),
        line([0, 3], [16383, 4], LineAlgorithm::Dda, 2),
    ];
    let n = compute_matches_cpu("three-maximal-lines", &scene(16384, 8, shapes));
    assert!(n > 30_000, "only {n} pixels drawn");
}

#[test]
fn longest_lines_the_coordinates_allow_every_algorithm_mixed() {
    // From one end of the coordinate range to the other (32768 steps), eight
    // of them (a full SIMD vector), every algorithm twice, both directions.
    let (w, h) = (16384, 4);
    let m = COORD_MARGIN;
    let shapes: Vec<Shape> = (0..8)
        .map(|i| {
            let a = LineAlgorithm::ALL[i % 4];
            let (x0, x1) = (-m, w + m);
            let (y0, y1) = (i as i32 % h, h - 1 - i as i32 % h);
            if i < 4 {
                line([x0, y0], [x1, y1], a, i)
            } else {
                line([x1, y0], [x0, y1], a, i)
            }
        })
        .collect();
    let n = compute_matches_cpu("longest-lines-mixed", &scene(w as u32, h as u32, shapes));
    assert!(n > 20_000, "only {n} pixels drawn");
}

/// An even-odd polygon whose every row, from y0 to y1, has `tiny` one-pixel
/// spans at x0, x0 + 2, ... and then one span to x1: vertical edges joined
/// by horizontal ones (which cross no scanline).
fn comb(tiny: i32, x0: i32, x1: i32, y0: i32, y1: i32) -> Vec<[i32; 2]> {
    let mut xs = Vec::new();
    for k in 0..tiny {
        xs.push(x0 + 2 * k);
        xs.push(x0 + 2 * k + 1);
    }
    xs.push(x0 + 2 * tiny);
    xs.push(x1);
    let mut pts = Vec::new();
    for (k, &x) in xs.iter().enumerate() {
        let (a, b) = if k % 2 == 0 { (y0, y1) } else { (y1, y0) };
        pts.push([x * F, a * F]);
        pts.push([x * F, b * F]);
    }
    pts
}

#[test]
fn wide_multi_span_polygons_mixed_with_tiny_ones() {
    // Polygons whose wide span comes at a different crossing in each: lanes
    // of one vector fill their long spans one after the other unless the
    // fill is one loop per row.
    let (w, h) = (4096, 16);
    let mut shapes = Vec::new();
    for k in 0..8 {
        shapes.push(polygon(
            comb(k, 1, w, 0, h),
            FillRule::EvenOdd,
            shapes.len(),
        ));
        let (x, y) = (100 * k + 3, k % 8);
        let tiny = vec![[x * F, y * F], [(x + 2) * F, y * F], [x * F, (y + 2) * F]];
        shapes.push(polygon(tiny, FillRule::NonZero, shapes.len()));
    }
    let n = compute_matches_cpu("multi-span-polygons", &scene(w as u32, h as u32, shapes));
    assert!(n > 60_000, "only {n} pixels drawn");
}

/// A star with `n` points around (cx, cy), radii alternating r0 and r1.
fn star(n: usize, c: [f64; 2], r0: f64, r1: f64) -> Vec<[i32; 2]> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let r = if k % 2 == 0 { r0 } else { r1 };
            let p = [c[0] + r * a.cos(), c[1] + r * a.sin()];
            [(p[0] * 256.0).round() as i32, (p[1] * 256.0).round() as i32]
        })
        .collect()
}

#[test]
fn maximal_polygons_mixed_with_tiny_ones() {
    // Polygons with the most points allowed, as wide as a fill chunk and
    // wider, interleaved with one-pixel triangles and 4-point quads.
    let (w, h) = (8192, 24);
    let max = trazo::constants::MAX_POLYGON_POINTS as usize;
    let mut shapes = Vec::new();
    for k in 0..6 {
        let c = [1500.0 * k as f64 + 1000.0, 12.0];
        let rule = [FillRule::EvenOdd, FillRule::NonZero][k % 2];
        shapes.push(polygon(star(max, c, 3000.0, 40.0), rule, shapes.len()));
        let x = 300 * k as i32 + 7;
        let tri = vec![[x * F, 3 * F], [(x + 1) * F, 3 * F], [x * F, 4 * F]];
        shapes.push(polygon(tri, FillRule::NonZero, shapes.len()));
        let quad = vec![[0, 0], [w * F, F / 2], [w * F, 20 * F], [0, 23 * F]];
        shapes.push(polygon(quad, rule, shapes.len()));
    }
    let n = compute_matches_cpu("maximal-polygons", &scene(w as u32, h as u32, shapes));
    assert!(n > 100_000, "only {n} pixels drawn");
}

#[test]
fn wireframes_with_long_edges_match_the_cpu() {
    // A long box across a 16384-pixel-wide target: its edges run past both
    // sides and are clipped to the guard band, about 32 000 pixels each.
    let text = r#"
width = 16384
height = 8
wireframe = "bresenham"
[camera]
type = "look-at"
projection = "parallel"
eye = [0.0, 0.0, 5.0]
center = [0.0, 0.0, 0.0]
window = [-1.0, -1.0, 1.0, 1.0]
near = 1.0
far = 20.0
[materials.white]
kd = [1.0, 1.0, 1.0]
[[objects]]
material = "white"
mesh = { type = "box", size = [8.0, 1.2, 1.0] }
transforms = [{ rotate_x = 25 }, { rotate_z = 4 }]
"#;
    let limits = Limits {
        max_dimension: 16384,
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let base =
        file3d::parse(text, "long-wireframe.toml", &dir, &limits).unwrap_or_else(|e| panic!("{e}"));
    for algorithm in LineAlgorithm::ALL {
        let mut s = base.clone();
        s.wireframe = Some(algorithm);
        let mut g = gpu();
        let cpu = g.render_mesh("cpu", &s, Variant::Specialised);
        let compute = g.render_mesh("compute", &s, Variant::Specialised);
        drop(g);
        let name = format!("long-wireframe-{}", algorithm.name());
        assert_same(
            &name,
            ("cpu", &cpu.frame.image),
            ("compute", &compute.frame.image),
        );
        let n = drawn(&cpu.frame.image, [0, 0, 0]);
        assert!(n > 30_000, "{name}: only {n} pixels drawn");
    }
}

/// A render with `loop_budget` and `sentinel_passes` in place of the real
/// ones, which are restored before the result is looked at.
fn with_limits<T>(
    loop_budget: u64,
    sentinel_passes: u32,
    render: impl FnOnce(&mut trazo::render::Renderer) -> T,
) -> T {
    let mut g = gpu();
    g.inner()
        .set_compute_limits_for_tests(loop_budget, sentinel_passes);
    let r = render(g.inner());
    g.inner()
        .set_compute_limits_for_tests(trazo::constants::LOOP_BUDGET, 2);
    r
}

fn assert_incomplete<T>(what: &str, r: Result<T, GpuError>, pass: &str) {
    let msg = expect_incomplete(what, r, pass).to_string();
    assert!(
        msg.contains("loop limit") && !msg.contains('\n'),
        "{what}: {msg}"
    );
}

#[test]
fn polygon_items_sized_past_the_loop_limit_fail_instead_of_drawing_less() {
    // With no budget, items get BAND_ROWS (16) rows; 16 full rows of a
    // 4096-pixel chunk run past 65535 iterations.
    let (w, h) = (4096, 16);
    let quad = vec![[0, 0], [w * F, 0], [w * F, h * F], [0, h * F]];
    let s = scene(
        w as u32,
        h as u32,
        vec![polygon(quad, FillRule::NonZero, 0)],
    );
    let r = with_limits(u64::MAX, 2, |r| r.render("compute", &s, None));
    assert_incomplete("wide quad", r, "polygons");
    // The real budget draws it all.
    let n = compute_matches_cpu("wide-quad", &s);
    assert_eq!(n, (w * h) as usize);
}

#[test]
fn every_compute_pass_reports_work_that_did_not_finish() {
    // A sentinel that itself runs past the limit marks every invocation
    // unfinished: each pass's counter must reach the host's check.
    let lines = scene(64, 8, vec![line([0, 0], [63, 7], LineAlgorithm::Dda, 0)]);
    let r = with_limits(trazo::constants::LOOP_BUDGET, 70_000, |r| {
        r.render("compute", &lines, None)
    });
    assert_incomplete("lines", r, "lines");
    let tri = vec![[0, 0], [60 * F, 0], [0, 8 * F]];
    let polys = scene(64, 8, vec![polygon(tri, FillRule::NonZero, 0)]);
    let r = with_limits(trazo::constants::LOOP_BUDGET, 70_000, |r| {
        r.render("compute", &polys, None)
    });
    assert_incomplete("polygons", r, "polygons");
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/default.toml"),
    )
    .unwrap();
    let limits = Limits {
        max_dimension: 4096,
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let text = text
        .replace("width = 320", "width = 64")
        .replace("height = 240", "height = 48");
    let s3 = file3d::parse(&text, "default.toml", &dir, &limits).unwrap_or_else(|e| panic!("{e}"));
    let r = with_limits(trazo::constants::LOOP_BUDGET, 70_000, |r| {
        r.render_mesh("compute", &s3, Variant::Specialised)
    });
    assert_incomplete("3D visibility", r, "visibility");
    // And with the real sentinel, the same scenes render.
    compute_matches_cpu("sentinel-lines", &lines);
    compute_matches_cpu("sentinel-polygons", &polys);
}
