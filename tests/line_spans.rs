//! The `spans` line strategy where its splitting could go wrong: lines
//! whose spans end exactly on, just before and just after span boundaries
//! in every octant, lines of length 0 and 1, the longest lines the
//! coordinates allow (a thousand spans each, far outside the target),
//! lines clipped by the scene's clip rectangle (whose spans off the clip
//! are not dispatched), and truncation reported as an error. Every check is
//! an exact pixel comparison with the cpu oracle (and, through
//! `assert_all_paths_agree`, with every other strategy).

mod common;

use common::{assert_all_paths_agree, expect_incomplete, gpu, line, matches_cpu, scene};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::constants::{LINE_SPAN, LOOP_BUDGET};
use trazo::scene::{LineAlgorithm, Scene2D, COORD_MARGIN};

/// spans == cpu, exactly; the number of pixels drawn.
fn spans_match_cpu(name: &str, s: &Scene2D) -> usize {
    matches_cpu("spans", name, s)
}

/// The eight octants' directions (and the axes and diagonals between them)
/// scaled so the major axis has `len` steps.
fn directions(len: i32) -> Vec<[i32; 2]> {
    let minor = [0, len / 3, len / 2, len - 1, len];
    let mut v = Vec::new();
    for &m in &minor {
        for (sx, sy) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
            v.push([sx * len, sy * m]);
            v.push([sx * m, sy * len]);
        }
    }
    v.sort_unstable();
    v.dedup();
    v
}

#[test]
fn lines_ending_around_span_boundaries_in_every_octant() {
    let span = LINE_SPAN as i32;
    for algorithm in LineAlgorithm::ALL {
        for len in [
            span - 1,
            span,
            span + 1,
            2 * span,
            2 * span + 1,
            3 * span - 1,
        ] {
            // one line per 200x200 tile, from the tile's centre
            let dirs = directions(len);
            let per_row = 8;
            let tile = 2 * 3 * span + 8;
            let shapes = dirs
                .iter()
                .enumerate()
                .map(|(i, d)| {
                    let c = [
                        (i as i32 % per_row) * tile + tile / 2,
                        (i as i32 / per_row) * tile + tile / 2,
                    ];
                    line(c, [c[0] + d[0], c[1] + d[1]], algorithm, i)
                })
                .collect();
            let rows = (dirs.len() as i32 + per_row - 1) / per_row;
            let s = scene((per_row * tile) as u32, (rows * tile) as u32, shapes);
            let name = format!("span-boundaries-{}-{len}", algorithm.name());
            assert_all_paths_agree(&name, &s);
        }
    }
}

#[test]
fn lines_of_length_zero_and_one() {
    for algorithm in LineAlgorithm::ALL {
        let mut shapes = vec![line([8, 8], [8, 8], algorithm, 0)];
        for (i, d) in directions(1).into_iter().enumerate() {
            let c = [4 + 6 * (i as i32 % 4), 20 + 6 * (i as i32 / 4)];
            shapes.push(line(c, [c[0] + d[0], c[1] + d[1]], algorithm, i + 1));
        }
        let s = scene(32, 40, shapes);
        assert_all_paths_agree(&format!("length-0-1-{}", algorithm.name()), &s);
    }
}

#[test]
fn longest_lines_the_coordinates_allow_every_algorithm_mixed() {
    // 32768 steps each (1024 spans), from one end of the coordinate range
    // to the other, both directions, x-major and y-major: spans far outside
    // the target on both sides, and f32 lines whose set-up steps the whole
    // line before any span plots.
    let (w, h) = (16384i32, 8i32);
    let m = COORD_MARGIN;
    let mut shapes = Vec::new();
    for i in 0..8 {
        let a = LineAlgorithm::ALL[i % 4];
        let (y0, y1) = (i as i32 % h, h - 1 - i as i32 % h);
        let (from, to) = if i < 4 {
            ([-m, y0], [w + m, y1])
        } else {
            ([w + m, y0], [-m, y1])
        };
        shapes.push(line(from, to, a, i));
    }
    let n = spans_match_cpu("spans-longest-x", &scene(w as u32, h as u32, shapes));
    assert!(n > 20_000, "only {n} pixels drawn");
    // y-major ones on a narrow, tall target: 16 392 steps
    let (w, h) = (8i32, 8i32);
    let shapes = (0..8)
        .map(|i| {
            let a = LineAlgorithm::ALL[i % 4];
            let x = i as i32;
            if i % 2 == 0 {
                line([x, -m], [w - 1 - x, h + m], a, i)
            } else {
                line([x - 3, h + m], [x, -m], a, i)
            }
        })
        .collect();
    let n = spans_match_cpu("spans-longest-y", &scene(w as u32, h as u32, shapes));
    assert!(n > 16, "only {n} pixels drawn");
}

#[test]
fn random_long_lines_far_outside_the_target() {
    let mut rng = Pcg64::seed_from_u64(0x5350_414e);
    let (w, h) = (512i32, 64i32);
    let m = COORD_MARGIN;
    for batch in 0..4 {
        let shapes = (0..256)
            .map(|i| {
                let mut p = || [rng.random_range(-m..w + m), rng.random_range(-m..h + m)];
                let (a, b) = (p(), p());
                line(a, b, LineAlgorithm::ALL[(i + batch) % 4], i)
            })
            .collect();
        let s = scene(w as u32, h as u32, shapes);
        spans_match_cpu(&format!("spans-random-long-{batch}"), &s);
    }
}

#[test]
fn lines_cut_by_the_clip_rectangle() {
    // Lines across a clip rectangle, along it, and wholly outside it on
    // either side of the major axis: spans off the clip are never
    // dispatched, and those that are still clip per pixel.
    let mut shapes = Vec::new();
    let ends = [
        ([-100, 10], [300, 50]),
        ([300, 52], [-100, 12]),
        ([20, -200], [60, 300]),
        ([62, 300], [22, -200]),
        ([0, 0], [199, 99]),
        ([5, 80], [30, 95]),   // left of the clip
        ([150, 2], [190, 20]), // right of it
        ([40, 2], [41, 200]),
        ([-8000, 30], [8000, 31]),
    ];
    for algorithm in LineAlgorithm::ALL {
        for (i, (a, b)) in ends.iter().enumerate() {
            shapes.push(line(*a, *b, algorithm, shapes.len() + i));
        }
    }
    let mut s = scene(200, 100, shapes);
    s.clip = Some([33, 17, 121, 70]);
    assert_all_paths_agree("spans-clipped", &s);
    let n = spans_match_cpu("spans-clipped-vs-cpu", &s);
    assert!(n > 200, "only {n} pixels drawn");
}

#[test]
fn truncated_work_is_an_error_not_a_wrong_image() {
    // A sentinel that itself runs past lavapipe's loop limit marks every
    // invocation unfinished: the render must fail, naming the pass.
    let s = scene(
        64,
        8,
        vec![line([0, 0], [63, 7], LineAlgorithm::Bresenham, 0)],
    );
    let mut g = gpu();
    g.inner().set_compute_limits_for_tests(LOOP_BUDGET, 70_000);
    let r = g.inner().render("spans", &s, None);
    g.inner().set_compute_limits_for_tests(LOOP_BUDGET, 2);
    drop(g);
    expect_incomplete("spans sentinel", r, "spans");
    // and with the real limits the same scene draws
    assert_eq!(spans_match_cpu("spans-sentinel", &s), 63);
}
