//! What accuracy costs in time: each raster path and line algorithm on the
//! same scenes. GPU paths are timed with timestamp queries (criterion's
//! `iter_custom` is fed GPU time, not wall clock); the CPU path by wall clock.
//! See benches/README.md.

use std::time::Duration;

use criterion::{criterion_group, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::render::Renderer;
use trazo::scene::{FillRule, Line, LineAlgorithm, Polygon, Scene2D, Shape};

const SIZE: u32 = 512;

fn target(shapes: Vec<Shape>) -> Scene2D {
    Scene2D {
        width: SIZE,
        height: SIZE,
        background: [0, 0, 0],
        shapes,
        clip: None,
    }
}

fn random_lines(n: usize, seed: u64) -> Scene2D {
    let mut rng = Pcg64::seed_from_u64(seed);
    let s = SIZE as i32;
    let shapes = (0..n)
        .map(|i| {
            let mut p = || [rng.random_range(0..s), rng.random_range(0..s)];
            Shape::Line(Line {
                from: p(),
                to: p(),
                algorithm: LineAlgorithm::Bresenham,
                color: [i as u8, 200, 255],
            })
        })
        .collect();
    target(shapes)
}

fn random_polygons(n: usize, points: usize, seed: u64) -> Scene2D {
    let mut rng = Pcg64::seed_from_u64(seed);
    let s = (SIZE * 256) as i32;
    let shapes = (0..n)
        .map(|i| {
            let c = [rng.random_range(0..s), rng.random_range(0..s)];
            let r = 40 * 256;
            let pts = (0..points)
                .map(|_| {
                    [
                        c[0] + rng.random_range(-r..r),
                        c[1] + rng.random_range(-r..r),
                    ]
                })
                .collect();
            Shape::Polygon(Polygon {
                points: pts,
                rule: FillRule::EvenOdd,
                color: [255, i as u8, 64],
            })
        })
        .collect();
    target(shapes)
}

fn timed(
    r: &mut Renderer,
    kind: &str,
    scene: &Scene2D,
    lines_as: Option<LineAlgorithm>,
    iters: u64,
) -> Duration {
    let mut total = Duration::ZERO;
    for _ in 0..iters {
        let frame = r.render(kind, scene, lines_as).expect("render");
        total += Duration::from_secs_f64(frame.total_ms / 1e3);
    }
    total
}

fn benches(c: &mut Criterion) {
    let mut r = Renderer::new().expect("a Vulkan device");
    let lines = random_lines(2048, 1);
    let mut g = c.benchmark_group("lines-2048");
    for alg in LineAlgorithm::ALL {
        g.bench_function(BenchmarkId::new("compute", alg.name()), |b| {
            b.iter_custom(|n| timed(&mut r, "compute", &lines, Some(alg), n))
        });
        g.bench_function(BenchmarkId::new("cpu", alg.name()), |b| {
            b.iter_custom(|n| timed(&mut r, "cpu", &lines, Some(alg), n))
        });
    }
    g.bench_function(BenchmarkId::new("graphics", "bresenham"), |b| {
        b.iter_custom(|n| timed(&mut r, "graphics", &lines, None, n))
    });
    g.finish();
    for (name, scene) in [
        ("triangles-2048", random_polygons(2048, 3, 2)),
        ("octagons-512", random_polygons(512, 8, 3)),
    ] {
        let mut g = c.benchmark_group(name);
        for kind in r.strategies().into_iter().map(|s| s.name) {
            g.bench_function(kind, |b| {
                b.iter_custom(|n| timed(&mut r, kind, &scene, None, n))
            });
        }
        g.finish();
    }
}

/// Medians of `RUNS` frames per case, and ratios to the first case of each
/// group, all from this one run: the numbers worth quoting on a noisy machine.
/// Cases of a group run round-robin, so drift hits them alike.
fn summary() {
    const RUNS: usize = 21;
    let mut r = Renderer::new().expect("a Vulkan device");
    println!(
        "device: {} ({})",
        r.gpu().info.name,
        r.gpu().info.driver_info
    );
    println!("medians of {RUNS} frames; GPU paths by timestamp queries, cpu by wall clock");
    let lines = random_lines(2048, 1);
    let triangles = random_polygons(2048, 3, 2);
    let octagons = random_polygons(512, 8, 3);
    type Case<'a> = (String, &'static str, &'a Scene2D, Option<LineAlgorithm>);
    let mut line_cases: Vec<Case> = Vec::new();
    for kind in ["compute", "cpu"] {
        for alg in [
            LineAlgorithm::BresenhamClassic,
            LineAlgorithm::Bresenham,
            LineAlgorithm::BresenhamFloat,
            LineAlgorithm::Dda,
        ] {
            line_cases.push((format!("{} {}", kind, alg.name()), kind, &lines, Some(alg)));
        }
    }
    line_cases.push(("graphics bresenham".into(), "graphics", &lines, None));
    let names: Vec<&'static str> = r.strategies().iter().rev().map(|s| s.name).collect();
    let poly = |scene| {
        names
            .iter()
            .map(move |&k| (k.to_string(), k, scene, None))
            .collect::<Vec<Case>>()
    };
    for (title, cases) in [
        (
            "2048 lines, 512x512 (ratios to compute bresenham-classic)",
            line_cases,
        ),
        ("2048 triangles, 512x512 (ratios to cpu)", poly(&triangles)),
        ("512 octagons, 512x512 (ratios to cpu)", poly(&octagons)),
    ] {
        let mut times = vec![Vec::with_capacity(RUNS); cases.len()];
        for run in 0..=RUNS {
            for (i, (_, kind, scene, lines_as)) in cases.iter().enumerate() {
                let ms = r.render(kind, scene, *lines_as).expect("render").total_ms;
                if run > 0 {
                    times[i].push(ms); // run 0 warms up
                }
            }
        }
        let medians: Vec<f64> = times
            .iter_mut()
            .map(|t| {
                t.sort_by(f64::total_cmp);
                t[RUNS / 2]
            })
            .collect();
        println!("{title}:");
        for ((label, ..), ms) in cases.iter().zip(&medians) {
            println!("  {label:<28} {ms:>8.3} ms  x{:.2}", ms / medians[0]);
        }
    }
}

criterion_group! {
    name = raster;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
    targets = benches
}

fn main() {
    summary();
    raster();
    Criterion::default().configure_from_args().final_summary();
}
