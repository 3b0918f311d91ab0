//! The measurement behind the `hybrid` strategy's size threshold, and the
//! load-balance comparison of the per-triangle work orders.
//!
//! Scenes of random triangles of one screen area each (the bench
//! workloads: `flat_triangles` in 2D, `grid_mesh` in 3D), from 0.5 px² to
//! the full target in 13 log-spaced steps, drawn by every registered
//! strategy. Each is timed with `Renderer::time` (GPU timestamps of its
//! passes on resident data, no readback; wall clock for the oracle): one
//! warm-up frame, then the median of `--frames` (default 11), round-robin
//! across strategies so drifting load hits them alike. Then mixes of many
//! small and a few large triangles with the per-triangle pass in each
//! `Order`.
//!
//!     cargo run --release --example triangle_sweep [-- --frames 11 --size 512]
//!         [--min-area A] [--max-area A] [--skip-3d] [--skip-order] [--min]

use trazo::bench::workload::{flat_triangles, grid_mesh};
use trazo::geom::stage;
use trazo::raster::compute::with_routing;
use trazo::raster::per_triangle::{Order, Routing};
use trazo::raster::strategy::{Draws, Job, MeshJob, Runs, StrategyInfo};
use trazo::render::{Renderer, Variant};
use trazo::scene::Scene2D;

fn arg(name: &str, default: u32) -> u32 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map_or(default, |v| v.parse().expect("a number"))
}

fn concat(mut a: Scene2D, b: Scene2D) -> Scene2D {
    a.shapes.extend(b.shapes);
    a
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
            // --min: the fastest frame instead, the least disturbed by
            // other load on a shared machine
            if std::env::args().any(|a| a == "--min") {
                t[0]
            } else {
                t[t.len() / 2]
            }
        })
        .collect()
}

fn print_row(names: &[&str], area: f64, count: usize, m: &[f64]) {
    print!("| {area:.1} | {count} |");
    for t in m {
        print!(" {t:.3} |");
    }
    let at = |n: &str| names.iter().position(|&x| x == n).map(|i| m[i]);
    if let (Some(p), Some(c)) = (at("per-triangle"), at("compute")) {
        print!(" {:.2} |", p / c);
    }
    println!();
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
    let mut areas: Vec<f64> = (0..=12)
        .map(|k| 0.5 * 4f64.powf(f64::from(k) / 2.0))
        .collect();
    areas.retain(|&a| a < full);
    areas.push(full);
    // --min-area, --max-area: only the sizes between; --skip-3d, --skip-order
    let max_area = f64::from(arg("--max-area", u32::MAX));
    let min_area = f64::from(arg("--min-area", 0));
    areas.retain(|&a| a <= max_area && a >= min_area);
    let flag = |f: &str| std::env::args().any(|a| a == f);
    let counts = |area: f64| (400_000.0 / area).round().clamp(20.0, 20_000.0) as usize;
    for area in &areas {
        let count = counts(*area);
        let s = flat_triangles(count, *area, size, size, area.to_bits());
        let job = Job::Flat {
            scene: &s,
            lines_as: None,
        };
        let m = medians(&mut r, &names, &job, frames);
        print_row(&names, *area, count, &m);
    }
    if !flag("--skip-3d") {
        println!("\n3D grids (Gouraud), the same columns");
        let mesh_names: Vec<&str> = r
            .strategies()
            .iter()
            .filter(|s| s.draws.meshes)
            .map(|s| s.name)
            .collect();
        for area in &areas {
            let count = counts(*area);
            let scene = grid_mesh(count, *area, size, size)?;
            let g = stage::run(&scene);
            let job = Job::Mesh(MeshJob {
                scene: &scene,
                triangles: &g.triangles,
                device_geometry: None,
                effects: Variant::Specialised.effects(&scene),
                ids: false,
            });
            let m = medians(&mut r, &mesh_names, &job, frames);
            print_row(&mesh_names, *area, g.triangles.len(), &m);
        }
    }
    if flag("--skip-order") {
        return Ok(());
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
    println!(
        "\nwork order of the per-triangle pass (medians of {frames}, ms; ratio to scene order)"
    );
    for (label, small, small_area, large, large_area) in [
        ("20000 x 2 px² then 40 x 2000 px²", 20_000, 2.0, 40, 2000.0),
        (
            "20000 x 8 px² then 200 x 1000 px²",
            20_000,
            8.0,
            200,
            1000.0,
        ),
        (
            "5000 x 32 px² then 20 x 20000 px²",
            5_000,
            32.0,
            20,
            20_000.0,
        ),
        ("20000 x 1 px² then 4 x full screen", 20_000, 1.0, 4, full),
    ] {
        let s = concat(
            flat_triangles(small, small_area, size, size, 1),
            flat_triangles(large, large_area, size, size, 2),
        );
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
