//! Times the binned strategy against the pipeline, the scanline compute
//! strategy and the CPU oracle over triangle sizes, and the effect of its
//! load balancing (the same strategy with the fine pass's interleaving
//! off, registered as "binned-contiguous").
//!
//! `cargo run --release --example binned_timing [-- RUNS]`: medians of RUNS
//! (default 11) frames after two warm-up frames (`trazo::bench::time_job`),
//! on resident data, no readback (`Renderer::time`: GPU timestamps; the
//! oracle by wall clock).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::bench::time_job;
use trazo::raster::binned::{Binned, REGISTRATION};
use trazo::raster::strategy::{Job, StrategyInfo};
use trazo::render::Renderer;
use trazo::scene::{FillRule, Polygon, Scene2D, Shape};

const SIZE: u32 = 512;

/// `n` right triangles of `area` px² (legs sqrt(2 area)) at random places
/// and orientations, inside rows `rows` of the target where they fit.
fn triangles(n: usize, area: f64, rows: std::ops::Range<f64>, seed: u64) -> Scene2D {
    let mut rng = Pcg64::seed_from_u64(seed);
    let leg = (2.0 * area).sqrt();
    let s = f64::from(SIZE);
    let shapes = (0..n)
        .map(|i| {
            let span = |lo: f64, hi: f64, rng: &mut Pcg64| {
                if hi - lo > leg {
                    rng.random_range(lo..hi - leg)
                } else {
                    lo + (hi - lo - leg) / 2.0
                }
            };
            let x = span(0.0, s, &mut rng);
            let y = span(rows.start, rows.end, &mut rng);
            let f = |v: f64| (v * 256.0).round() as i32;
            let (a, b, c) = match i % 4 {
                0 => ([x, y], [x + leg, y], [x, y + leg]),
                1 => ([x + leg, y], [x + leg, y + leg], [x, y]),
                2 => ([x, y + leg], [x, y], [x + leg, y + leg]),
                _ => ([x + leg, y + leg], [x, y + leg], [x + leg, y]),
            };
            Shape::Polygon(Polygon {
                points: [a, b, c].iter().map(|p| [f(p[0]), f(p[1])]).collect(),
                rule: FillRule::NonZero,
                color: [(i * 37) as u8, (i * 11) as u8 | 1, 200],
            })
        })
        .collect();
    Scene2D {
        width: SIZE,
        height: SIZE,
        background: [0, 0, 0],
        shapes,
        clip: None,
    }
}

/// Median frame time (ms) of `name` on `scene`, and its passes' medians.
fn time(r: &mut Renderer, name: &str, scene: &Scene2D, runs: usize) -> (f64, Vec<(String, f64)>) {
    let job = Job::Flat {
        scene,
        lines_as: None,
    };
    let t = time_job(r, name, &job, runs).expect("timing");
    (t.median_ms, t.passes)
}

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .map_or(11, |a| a.parse().expect("RUNS"));
    let mut r = Renderer::new().expect("a Vulkan device");
    let mut contiguous = Binned::new(r.gpu()).expect("binned");
    contiguous.interleave = 1;
    r.register(
        StrategyInfo {
            name: "binned-contiguous",
            about: "binned without interleaving its fine work items",
            ..REGISTRATION.info
        },
        Box::new(contiguous),
    )
    .expect("register");
    let info = &r.gpu().info;
    println!(
        "device: {}; {SIZE}x{SIZE}; medians of {runs} frames",
        info.name
    );
    println!("| triangles | area px² | graphics ms | compute ms | binned ms | cpu ms | binned/graphics | binned passes |");
    println!("|---|---|---|---|---|---|---|---|");
    let areas = [
        0.5, 2.0, 8.0, 32.0, 100.0, 316.0, 1000.0, 3162.0, 10_000.0, 100_000.0,
    ];
    for n in [20_000usize, 2_000, 200] {
        for &area in &areas {
            // keep each case's coverage to what lavapipe draws in seconds
            if n as f64 * area > 2.1e7 {
                continue;
            }
            let s = triangles(n, area, 0.0..f64::from(SIZE), n as u64 ^ area.to_bits());
            let (g, _) = time(&mut r, "graphics", &s, runs);
            let (c, _) = time(&mut r, "compute", &s, runs);
            let (b, passes) = time(&mut r, "binned", &s, runs);
            let (o, _) = time(&mut r, "cpu", &s, runs.min(5));
            let passes: Vec<String> = passes
                .iter()
                .map(|(p, ms)| format!("{p} {ms:.2}"))
                .collect();
            println!(
                "| {n} | {area} | {g:.2} | {c:.2} | {b:.2} | {o:.2} | {:.2} | {} |",
                b / g,
                passes.join(", ")
            );
        }
    }
    println!();
    println!("Load balance: every triangle in the top quarter of the target");
    println!(
        "| triangles | area px² | binned ms | binned-contiguous ms | fine | fine contiguous |"
    );
    println!("|---|---|---|---|---|---|");
    for (n, area) in [(20_000usize, 8.0), (2_000, 100.0), (200, 1000.0)] {
        let s = triangles(n, area, 0.0..f64::from(SIZE) / 4.0, 99);
        let (b, bp) = time(&mut r, "binned", &s, runs);
        let (c, cp) = time(&mut r, "binned-contiguous", &s, runs);
        let fine = |p: &[(String, f64)]| p.iter().find(|q| q.0 == "fine").map_or(0.0, |q| q.1);
        println!(
            "| {n} | {area} | {b:.2} | {c:.2} | {:.2} | {:.2} |",
            fine(&bp),
            fine(&cp)
        );
    }
}
