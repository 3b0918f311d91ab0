//! Times the line strategies on issue 8's line scene: N random lines of up
//! to 300 px (uniform direction, length uniform in 0..=300, start uniform
//! in the target) on 1024x1024, once with the four algorithms mixed and
//! once all Bresenham (and a third scene of long and short lines, for load
//! balance). Each strategy draws the scene on resident data with
//! `Renderer::time` (GPU timestamps, no readback; wall clock for the cpu
//! oracle): WARM frames of warm-up, then the median of RUNS frames, total
//! and per pass, the strategies' frames alternating. The pipeline has Bresenham lines only, so on the mixed
//! scene it draws every line as Bresenham (the figure did too).
//!
//! Usage: cargo run --release --example lines_bench [-- N RUNS STRATEGY...]
//! (defaults: 100000 lines, 11 runs, spans compute graphics cpu)

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::raster::strategy::Job;
use trazo::render::Renderer;
use trazo::scene::{Line, LineAlgorithm, Scene2D, Shape};

const SIZE: u32 = 1024;
const WARM: usize = 2;

/// The scenes: mixed algorithms, all Bresenham, and (to show load balance)
/// Bresenham lines of which every eleventh is 320 px long and the others
/// 2 px, so long and short lines bring about as many spans each.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Mixed,
    Bresenham,
    LongAndShort,
}

fn random_lines(n: usize, kind: Kind, seed: u64) -> Scene2D {
    let mixed = kind == Kind::Mixed;
    let mut rng = Pcg64::seed_from_u64(seed);
    let shapes = (0..n)
        .map(|i| {
            let from = [
                rng.random_range(0..SIZE as i32),
                rng.random_range(0..SIZE as i32),
            ];
            let angle = rng.random_range(0.0..std::f64::consts::TAU);
            let length = match kind {
                Kind::LongAndShort if i % 11 == 0 => 320.0,
                Kind::LongAndShort => 2.0,
                _ => rng.random_range(0.0..=300.0f64),
            };
            let to = [
                from[0] + (length * angle.cos()).round() as i32,
                from[1] + (length * angle.sin()).round() as i32,
            ];
            let algorithm = if mixed {
                LineAlgorithm::ALL[i % 4]
            } else {
                LineAlgorithm::Bresenham
            };
            let c = (i as u32).wrapping_mul(2_654_435_761);
            Shape::Line(Line {
                from,
                to,
                algorithm,
                color: [(c >> 24) as u8 | 1, (c >> 16) as u8, (c >> 8) as u8],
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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(Ok(100_000), |a| a.parse())?;
    let runs: usize = args.get(1).map_or(Ok(11), |a| a.parse())?;
    let names: Vec<String> = if args.len() > 2 {
        args[2..].to_vec()
    } else {
        ["spans", "compute", "graphics", "cpu"]
            .map(String::from)
            .to_vec()
    };
    let mut renderer = Renderer::new()?;
    println!("device: {}", renderer.gpu().info.name);
    for (kind, label) in [
        (Kind::Mixed, "mixed"),
        (Kind::Bresenham, "bresenham"),
        (
            Kind::LongAndShort,
            "bresenham, 1/11 of 320 px, the rest 2 px",
        ),
    ] {
        let scene = random_lines(n, kind, 8);
        let mixed = kind == Kind::Mixed;
        println!("\n{n} lines, {label}, {SIZE}x{SIZE}, median of {runs} frames after {WARM}:");
        // Frames of the strategies alternate, so a machine shared with
        // other work slows them alike and the ratios stay meaningful.
        let jobs: Vec<Job> = names
            .iter()
            .map(|name| Job::Flat {
                scene: &scene,
                lines_as: (mixed && name == "graphics").then_some(LineAlgorithm::Bresenham),
            })
            .collect();
        let mut totals = vec![Vec::new(); names.len()];
        let mut passes = vec![BTreeMap::<String, Vec<f64>>::new(); names.len()];
        for frame in 0..WARM + runs {
            for (k, (name, job)) in names.iter().zip(&jobs).enumerate() {
                let times = renderer.time(name, job)?;
                if frame < WARM {
                    continue;
                }
                totals[k].push(times.iter().map(|p| p.ms).sum());
                for p in times {
                    passes[k].entry(p.pass).or_default().push(p.ms);
                }
            }
        }
        let base = names.iter().position(|n| n == "graphics");
        let base_ms = base.map(|b| median(totals[b].clone()));
        for (k, name) in names.iter().enumerate() {
            let ms = median(totals[k].clone());
            let detail: Vec<String> = std::mem::take(&mut passes[k])
                .into_iter()
                .map(|(pass, v)| format!("{pass} {:.1}", median(v)))
                .collect();
            let ratio = base_ms.map_or(String::new(), |b| format!("{:.2}x pipeline", ms / b));
            println!(
                "  {name:<10} {ms:>8.1} ms  {ratio:>14}   ({})",
                detail.join(", ")
            );
        }
    }
    Ok(())
}
