//! The measurement behind the `hybrid` strategy's size threshold, and the
//! load-balance comparison of the per-triangle work orders.
//!
//! 2D scenes of random triangles of one screen area each, from 0.5 px² to
//! the full target, drawn by every device strategy and the CPU oracle.
//! Each is timed with `Renderer::time` (GPU timestamps of its passes on
//! resident data, no readback; wall clock for the oracle): one warm-up
//! frame, then the median of `--frames` (default 11), round-robin across
//! strategies so drifting load hits them alike. Then the same for 3D-like
//! mixes with the per-triangle pass in each `Order`.
//!
//!     cargo run --release --example triangle_sweep [-- --frames 11 --size 512]

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::raster::compute::with_routing;
use trazo::raster::per_triangle::{Order, Routing};
use trazo::raster::strategy::{Draws, Job, Runs, StrategyInfo};
use trazo::render::Renderer;
use trazo::scene::{snap, FillRule, Polygon, Scene2D, Shape};

fn arg(name: &str, default: u32) -> u32 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map_or(default, |v| v.parse().expect("a number"))
}

/// `count` random triangles of area `area` px² each (a random rotation of
/// one shape, centres anywhere on the target).
fn triangles(size: u32, area: f64, count: usize, seed: u64) -> Vec<Shape> {
    let mut rng = Pcg64::seed_from_u64(seed);
    // an acute triangle of unit area, scaled
    let unit = [[0.0, 0.0], [1.6, 0.3], [0.5, 1.4]];
    let unit_area = 0.5 * (1.6f64 * 1.4 - 0.3 * 0.5);
    let k = (area / unit_area).sqrt();
    (0..count)
        .map(|i| {
            let c = [
                rng.random_range(0.0..f64::from(size)),
                rng.random_range(0.0..f64::from(size)),
            ];
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            let (s, co) = a.sin_cos();
            let points = unit
                .iter()
                .map(|p| {
                    let (x, y) = ((p[0] - 0.7) * k, (p[1] - 0.57) * k);
                    [snap(c[0] + co * x - s * y), snap(c[1] + s * x + co * y)]
                })
                .collect();
            Shape::Polygon(Polygon {
                points,
                rule: FillRule::NonZero,
                color: [(i % 251) as u8, 100, 200],
            })
        })
        .collect()
}

fn scene(size: u32, shapes: Vec<Shape>) -> Scene2D {
    Scene2D {
        width: size,
        height: size,
        background: [0, 0, 0],
        shapes,
        clip: None,
    }
}

/// Medians (ms) of `frames` frames of `job` on each strategy, round-robin.
fn medians(r: &mut Renderer, names: &[&str], job: &Job, frames: u32) -> Vec<f64> {
    let total = |r: &mut Renderer, n: &str| -> f64 {
        r.time(n, job)
            .unwrap_or_else(|e| panic!("{n}: {e}"))
            .iter()
            .filter(|p| p.pass != "readback")
            .map(|p| p.ms)
            .sum()
    };
    for n in names {
        total(r, n);
    }
    let mut times = vec![Vec::new(); names.len()];
    for _ in 0..frames {
        for (t, n) in times.iter_mut().zip(names) {
            t.push(total(r, n));
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect()
}

fn main() -> anyhow::Result<()> {
    let frames = arg("--frames", 11);
    let size = arg("--size", 512);
    let mut r = Renderer::new()?;
    println!("device: {}", r.gpu().info.name);
    let names: Vec<&str> = r
        .strategies()
        .iter()
        .filter(|s| s.draws.polygons)
        .map(|s| s.name)
        .collect();
    println!("size {size}x{size}, medians of {frames} frames after one warm-up, ms");
    print!("| area px² | triangles |");
    for n in &names {
        print!(" {n} |");
    }
    println!(" per-triangle / compute |");
    let full = f64::from(size * size);
    let mut areas: Vec<f64> = (0..=12).map(|k| 0.5 * 4f64.powf(f64::from(k) / 2.0)).collect();
    areas.retain(|&a| a < full);
    areas.push(full);
    for area in areas {
        let count = (400_000.0 / area).round().clamp(20.0, 20_000.0) as usize;
        let s = scene(size, triangles(size, area, count, area.to_bits()));
        let job = Job::Flat {
            scene: &s,
            lines_as: None,
        };
        let m = medians(&mut r, &names, &job, frames);
        print!("| {area:.1} | {count} |");
        for t in &m {
            print!(" {t:.3} |");
        }
        let at = |n: &str| names.iter().position(|&x| x == n).map(|i| m[i]);
        if let (Some(p), Some(c)) = (at("per-triangle"), at("compute")) {
            print!(" {:.2} |", p / c);
        }
        println!();
    }

    // Load balance: the per-triangle pass alone (every triangle routed
    // there) on a mix of many small triangles and a few large ones, the
    // large ones last in scene order, in each work order.
    let orders = [
        ("pt-scene-order", Order::Scene),
        ("pt-sorted", Order::Sorted),
        ("pt-balanced", Order::Balanced),
    ];
    for (name, order) in orders {
        let strategy = with_routing(
            r.gpu(),
            Routing {
                below_px2: f64::INFINITY,
                order,
            },
        )?;
        r.register(
            StrategyInfo {
                name,
                about: "per-triangle with a given work order (sweep only)",
                draws: Draws::EVERYTHING,
                runs: Runs::Device,
            },
            strategy,
        )?;
    }
    let order_names: Vec<&str> = orders.iter().map(|o| o.0).collect();
    println!("\nwork order of the per-triangle pass (medians of {frames}, ms; ratio to scene order)");
    for (label, small, large, large_area) in [
        ("20000 x 2 px² then 40 x 2000 px²", 20_000, 40, 2000.0),
        ("20000 x 8 px² then 200 x 1000 px²", 20_000, 200, 1000.0),
        ("5000 x 32 px² then 20 x 20000 px²", 5_000, 20, 20_000.0),
    ] {
        let small_area = if small == 5_000 {
            32.0
        } else if large == 40 {
            2.0
        } else {
            8.0
        };
        let mut shapes = triangles(size, small_area, small, 1);
        shapes.extend(triangles(size, large_area, large, 2));
        let s = scene(size, shapes);
        let job = Job::Flat {
            scene: &s,
            lines_as: None,
        };
        let m = medians(&mut r, &order_names, &job, frames);
        println!(
            "| {label} | scene {:.3} | sorted {:.3} ({:.2}) | balanced {:.3} ({:.2}) |",
            m[0],
            m[1],
            m[1] / m[0],
            m[2],
            m[2] / m[0]
        );
    }
    Ok(())
}
