//! Lines: compute == graphics == cpu, pixel for pixel, for every algorithm
//! (the graphics path has Bresenham lines only; see `assert_all_paths_agree`).

mod common;

use common::{assert_all_paths_agree, check_tiled, gpu, scene};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::scene::{Line, LineAlgorithm, Scene2D, Shape};

fn line(from: [i32; 2], to: [i32; 2], algorithm: LineAlgorithm, index: usize) -> Shape {
    // distinct colours, so a pixel drawn by the wrong line shows as a diff
    let c = (index as u32).wrapping_mul(2_654_435_761);
    let color = [(c >> 24) as u8 | 1, (c >> 16) as u8, (c >> 8) as u8];
    Shape::Line(Line {
        from,
        to,
        algorithm,
        color,
    })
}

fn for_each_algorithm(name: &str, make: impl Fn(LineAlgorithm) -> Scene2D) {
    for algorithm in LineAlgorithm::ALL {
        assert_all_paths_agree(&format!("{name}-{}", algorithm.name()), &make(algorithm));
    }
}

#[test]
fn all_octants_horizontal_vertical_and_diagonal() {
    let c = [32, 32];
    let ends: Vec<[i32; 2]> = vec![
        [60, 32],
        [4, 32],
        [32, 60],
        [32, 4], // horizontal, vertical
        [60, 60],
        [4, 4],
        [60, 4],
        [4, 60], // 45 degrees
        [60, 45],
        [60, 19],
        [4, 45],
        [4, 19], // x-major, four octants
        [45, 60],
        [19, 60],
        [45, 4],
        [19, 4], // y-major, four octants
    ];
    for_each_algorithm("octants", |a| {
        // one line per render row so none hides another
        let shapes = ends
            .iter()
            .enumerate()
            .map(|(i, &e)| line(c, e, a, i))
            .collect();
        scene(64, 64, shapes)
    });
    // and each alone, so overlaps near the centre hide nothing
    for (i, &e) in ends.iter().enumerate() {
        for_each_algorithm(&format!("octant-{i}"), |a| {
            scene(64, 64, vec![line(c, e, a, 0)])
        });
    }
}

#[test]
fn zero_length_draws_nothing() {
    for_each_algorithm("zero-length", |a| {
        scene(16, 16, vec![line([5, 5], [5, 5], a, 0)])
    });
    let mut g = gpu();
    for algorithm in LineAlgorithm::ALL {
        let img = g.render(
            "cpu",
            &scene(16, 16, vec![line([5, 5], [5, 5], algorithm, 0)]),
            None,
        );
        assert!(
            img.pixels().all(|p| p.0 == [0, 0, 0, 255]),
            "{} drew a zero-length line",
            algorithm.name()
        );
    }
}

#[test]
fn exact_ties_slope_one_half_and_others() {
    // Slopes whose ideal line passes exactly between two pixel centres.
    let cases: Vec<([i32; 2], [i32; 2])> = vec![
        ([2, 2], [12, 7]),   // 1/2
        ([12, 7], [2, 2]),   // 1/2 reversed
        ([2, 20], [12, 15]), // -1/2
        ([3, 3], [9, 6]),    // 1/2
        ([3, 30], [7, 20]),  // y-major 2/5 ... includes ties at odd steps
        ([20, 3], [30, 9]),  // 3/5
        ([20, 30], [26, 21]),
        ([40, 40], [46, 43]),
        ([41, 41], [47, 44]), // same line shifted by one pixel
        ([50, 10], [44, 7]),
        ([50, 20], [47, 26]),
    ];
    for (i, (a, b)) in cases.iter().enumerate() {
        for_each_algorithm(&format!("tie-{i}"), |alg| {
            scene(64, 40, vec![line(*a, *b, alg, 0)])
        });
    }
}

#[test]
fn lines_running_off_every_edge_are_clipped() {
    let cases: Vec<([i32; 2], [i32; 2])> = vec![
        ([10, 10], [-20, 14]),
        ([10, 10], [40, -30]),
        ([10, 10], [60, 13]),
        ([10, 10], [12, 50]),
        ([-5, -5], [40, 30]),
        ([-100, 7], [100, 9]),  // crosses the whole target
        ([-30, -30], [-2, -1]), // wholly outside
        ([7, -100], [9, 100]),
    ];
    for_each_algorithm("off-edge", |alg| {
        let shapes = cases
            .iter()
            .enumerate()
            .map(|(i, (a, b))| line(*a, *b, alg, i))
            .collect();
        scene(32, 24, shapes)
    });
    for (i, (a, b)) in cases.iter().enumerate() {
        for_each_algorithm(&format!("off-edge-{i}"), |alg| {
            scene(32, 24, vec![line(*a, *b, alg, 0)])
        });
    }
}

/// One tiled batch of lines against every device strategy that draws them.
fn check_lines(name: &str, width: u32, tile: i32, lines: &[(Shape, [i32; 2])]) {
    check_tiled(name, width, tile, lines);
}

/// Every line from a pixel centre to each offset in [-31, 31]^2 (the 3969
/// lines DESIGN.md measured), at three absolute positions, against both GPU
/// paths.
#[test]
fn exhaustive_short_lines_match_lavapipe() {
    let tile = 66;
    let per_row = 16;
    let width = (tile * per_row) as u32;
    let batch = (per_row * per_row) as usize;
    for shift in 0..3 {
        let mut lines = Vec::new();
        for dy in -31..=31 {
            for dx in -31..=31 {
                let t = (lines.len() % batch) as i32;
                let origin = [(t % per_row) * tile, (t / per_row) * tile];
                let from = [origin[0] + 32 + shift, origin[1] + 33 - shift];
                let k = lines.len();
                lines.push((
                    line(
                        from,
                        [from[0] + dx, from[1] + dy],
                        LineAlgorithm::Bresenham,
                        k,
                    ),
                    origin,
                ));
                if lines.len() == batch {
                    check_lines("exhaustive-lines", width, tile, &lines);
                    lines.clear();
                }
            }
        }
        if !lines.is_empty() {
            check_lines("exhaustive-lines", width, tile, &lines);
        }
    }
}

/// One random line per 32x32 tile of a 512x512 target (256 lines).
fn random_tile_lines(rng: &mut Pcg64, algorithm: LineAlgorithm) -> Vec<(Shape, [i32; 2])> {
    let tile = 32;
    let per_row = 512 / tile;
    (0..per_row * per_row)
        .map(|t| {
            let origin = [(t % per_row) * tile, (t / per_row) * tile];
            let mut p = || {
                [
                    origin[0] + rng.random_range(0..tile),
                    origin[1] + rng.random_range(0..tile),
                ]
            };
            let (a, b) = (p(), p());
            (line(a, b, algorithm, t as usize), origin)
        })
        .collect()
}

/// Seeded random lines, one per 32x32 tile: 10 240 over the four algorithms
/// (compute vs cpu; the Bresenham ones also vs graphics), then 10 240 more
/// Bresenham lines against the pipeline.
#[test]
fn random_lines_property() {
    let mut rng = Pcg64::seed_from_u64(0x7261_7a6f);
    for batch in 0..40 {
        let algorithm = LineAlgorithm::ALL[batch % 4];
        let lines = random_tile_lines(&mut rng, algorithm);
        check_lines(&format!("random-lines-{batch}"), 512, 32, &lines);
    }
    for batch in 0..40 {
        let lines = random_tile_lines(&mut rng, LineAlgorithm::Bresenham);
        check_lines(&format!("random-bresenham-{batch}"), 512, 32, &lines);
    }
}

/// Where lavapipe breaks the Vulkan rule, shown exactly: a line starting on a
/// pixel centre must draw that pixel (the diamond-exit rule), but lavapipe
/// drops the first pixel of every y-major line going up. `bresenham` follows
/// the pipeline; `bresenham-classic` keeps it.
#[test]
fn lavapipe_drops_the_first_pixel_of_upward_y_major_lines() {
    let mut g = gpu();
    let pixels = |img: &image::RgbaImage| -> Vec<(u32, u32)> {
        img.enumerate_pixels()
            .filter(|(_, _, p)| p.0[..3] != [0, 0, 0])
            .map(|(x, y, _)| (x, y))
            .collect()
    };
    let up = |a| scene(8, 16, vec![line([3, 12], [3, 8], a, 0)]);
    let graphics = pixels(&g.render("graphics", &up(LineAlgorithm::Bresenham), None));
    assert_eq!(graphics, vec![(3, 9), (3, 10), (3, 11)]);
    let classic = pixels(&g.render("cpu", &up(LineAlgorithm::BresenhamClassic), None));
    assert_eq!(classic, vec![(3, 9), (3, 10), (3, 11), (3, 12)]);
    // the same line going down keeps its first pixel and drops its last
    let down = scene(
        8,
        16,
        vec![line([3, 8], [3, 12], LineAlgorithm::Bresenham, 0)],
    );
    let graphics = pixels(&g.render("graphics", &down, None));
    assert_eq!(graphics, vec![(3, 8), (3, 9), (3, 10), (3, 11)]);
    // a y-major diagonal-ish line going up: first pixel (5, 20) missing
    let steep = scene(
        16,
        24,
        vec![line([5, 20], [8, 10], LineAlgorithm::Bresenham, 0)],
    );
    let graphics = pixels(&g.render("graphics", &steep, None));
    assert!(
        !graphics.contains(&(5, 20)) && graphics.len() == 9,
        "{graphics:?}"
    );
}
