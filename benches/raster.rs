//! What accuracy costs in time: each raster path and line algorithm on the
//! same scenes. GPU paths are timed with timestamp queries (criterion's
//! `iter_custom` is fed GPU time, not wall clock); the CPU path by wall clock.
//! See benches/README.md.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::raster::RasterKind;
use trazo::render::Renderer;
use trazo::scene::{FillRule, Line, LineAlgorithm, Polygon, Scene2D, Shape};

const SIZE: u32 = 512;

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
    Scene2D {
        width: SIZE,
        height: SIZE,
        background: [0, 0, 0],
        shapes,
    }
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
    Scene2D {
        width: SIZE,
        height: SIZE,
        background: [0, 0, 0],
        shapes,
    }
}

fn timed(
    r: &mut Renderer,
    kind: RasterKind,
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
            b.iter_custom(|n| timed(&mut r, RasterKind::Compute, &lines, Some(alg), n))
        });
        g.bench_function(BenchmarkId::new("cpu", alg.name()), |b| {
            b.iter_custom(|n| timed(&mut r, RasterKind::Cpu, &lines, Some(alg), n))
        });
    }
    g.bench_function(BenchmarkId::new("graphics", "bresenham"), |b| {
        b.iter_custom(|n| timed(&mut r, RasterKind::Graphics, &lines, None, n))
    });
    g.finish();
    for (name, scene) in [
        ("triangles-2048", random_polygons(2048, 3, 2)),
        ("octagons-512", random_polygons(512, 8, 3)),
    ] {
        let mut g = c.benchmark_group(name);
        for kind in RasterKind::ALL {
            g.bench_function(kind.name(), |b| {
                b.iter_custom(|n| timed(&mut r, kind, &scene, None, n))
            });
        }
        g.finish();
    }
}

criterion_group! {
    name = raster;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
    targets = benches
}
criterion_main!(raster);
