//! Where `bresenham` (lavapipe's pipeline) and `bresenham-classic` (the
//! textbook tie-break) differ, for every line from a pixel centre to each
//! offset in [-31, 31]^2. Prints the account the README quotes.
//! Usage: cargo run --release --example bresenham_ties [-- X Y]

use std::collections::BTreeSet;

use trazo::raster::cpu::line::line_pixels;
use trazo::scene::{Line, LineAlgorithm};

fn pixels(from: [i32; 2], to: [i32; 2], algorithm: LineAlgorithm) -> BTreeSet<(i32, i32)> {
    let mut set = BTreeSet::new();
    line_pixels(
        &Line {
            from,
            to,
            algorithm,
            color: [0; 3],
        },
        &mut |x, y| {
            set.insert((x, y));
        },
    );
    set
}

/// True when the ideal line passes exactly half way between two pixel
/// centres at major-axis step `k` (|dmin| * 2k == |dmaj| mod 2|dmaj|).
fn is_tie(dmaj: i32, dmin: i32, k: i32) -> bool {
    dmaj != 0 && (2 * k * dmin.abs()) % (2 * dmaj.abs()) == dmaj.abs()
}

fn main() {
    let args: Vec<i32> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let c = [*args.first().unwrap_or(&100), *args.get(1).unwrap_or(&100)];
    let (mut total, mut same, mut first_lost, mut tie_lines, mut other) = (0, 0, 0, 0, 0);
    // per octant: (tie pixels where the pipeline takes the larger minor
    // coordinate, the smaller one, ties where both agree with classic)
    let mut octants = std::collections::BTreeMap::<String, [u32; 3]>::new();
    let mut examples = Vec::new();
    for dy in -31..=31 {
        for dx in -31..=31 {
            if dx == 0 && dy == 0 {
                continue;
            }
            total += 1;
            let to = [c[0] + dx, c[1] + dy];
            let pipe = pixels(c, to, LineAlgorithm::Bresenham);
            let classic = pixels(c, to, LineAlgorithm::BresenhamClassic);
            let (dmaj, dmin, x_major) = if dx.abs() >= dy.abs() {
                (dx, dy, true)
            } else {
                (dy, dx, false)
            };
            let octant = format!(
                "{}-major, d{} {}, d{} {}",
                if x_major { "x" } else { "y" },
                if x_major { "x" } else { "y" },
                if dmaj > 0 { "> 0" } else { "< 0" },
                if x_major { "y" } else { "x" },
                if dmin > 0 {
                    "> 0"
                } else if dmin < 0 {
                    "< 0"
                } else {
                    "= 0"
                },
            );
            let entry = octants.entry(octant).or_default();
            // classify each tie step by the pixel the pipeline chose
            for k in 1..dmaj.abs() {
                if !is_tie(dmaj, dmin, k) {
                    continue;
                }
                let at_step = |set: &BTreeSet<(i32, i32)>| -> Vec<(i32, i32)> {
                    let step = |&(x, y): &(i32, i32)| {
                        if x_major {
                            (x - c[0]).abs()
                        } else {
                            (y - c[1]).abs()
                        }
                    };
                    set.iter().filter(|p| step(p) == k).copied().collect()
                };
                let (chosen, classic_at) = (at_step(&pipe), at_step(&classic));
                let minor = |p: (i32, i32)| if x_major { p.1 } else { p.0 };
                if chosen == classic_at {
                    entry[2] += 1;
                } else if minor(chosen[0]) > minor(classic_at[0]) {
                    entry[0] += 1;
                } else {
                    entry[1] += 1;
                }
            }
            if pipe == classic {
                same += 1;
                continue;
            }
            if classic.contains(&(c[0], c[1])) && !pipe.contains(&(c[0], c[1])) {
                first_lost += 1;
            }
            let mut ties = false;
            for &(x, y) in pipe.symmetric_difference(&classic) {
                if (x, y) == (c[0], c[1]) {
                    continue;
                }
                let k = if x_major {
                    (x - c[0]).abs()
                } else {
                    (y - c[1]).abs()
                };
                if is_tie(dmaj, dmin, k) {
                    ties = true;
                } else {
                    other += 1;
                }
            }
            if ties {
                tie_lines += 1;
                if examples.len() < 4 && (examples.is_empty() || x_major) {
                    let missing: Vec<_> = classic.difference(&pipe).collect();
                    let extra: Vec<_> = pipe.difference(&classic).collect();
                    examples.push(format!(
                        "  {c:?} -> {to:?}: classic only {missing:?}, pipeline only {extra:?}"
                    ));
                }
            }
        }
    }
    println!("lines from {c:?} to every offset in [-31, 31]^2: {total}");
    println!("  identical in both: {same}");
    println!("  pipeline drops the first pixel: {first_lost} lines (y-major lines going up)");
    println!("  pipeline breaks an exact tie the other way: {tie_lines} lines");
    println!("  any other difference: {other} pixels");
    println!("tie steps by octant: [pipeline takes the larger minor coordinate, the smaller, same as classic]");
    for (octant, n) in &octants {
        println!("  {octant:<22} {n:?}");
    }
    println!("examples:");
    examples.iter().for_each(|e| println!("{e}"));
}
