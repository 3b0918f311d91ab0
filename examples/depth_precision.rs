//! How close two surfaces may lie and still be told apart by the depth
//! test, with near = 1e-4 and far = 1e6: two squares facing the camera at
//! distance D, the nearer red, the farther blue, `gap` apart. For each D it
//! prints the smallest gap (of a halving sweep) at which the red square
//! wins every pixel on the compute and graphics paths.
//!
//!     cargo run --release --example depth_precision

use std::path::Path;

use trazo::render::{Renderer, Variant};
use trazo::scene::file::Limits;
use trazo::scene::file3d;

#[path = "../tests/common/separated.rs"]
mod separated;

fn main() -> anyhow::Result<()> {
    let mut renderer = Renderer::new()?;
    let limits = Limits { max_dimension: 64 };
    println!("near = 1e-4, far = 1e6; smallest gap resolved at every pixel");
    println!("{:>10} {:>14} {:>14}", "distance", "compute", "graphics");
    for distance in [0.01, 1.0, 10.0, 1000.0, 100000.0] {
        let mut row = Vec::new();
        for kind in ["compute", "graphics"] {
            let mut smallest = None;
            let mut gap = distance;
            while gap > distance * 1e-12 {
                let text = separated::separated(distance, gap);
                let s = file3d::parse(&text, "sweep.toml", Path::new("."), &limits)?;
                let image = renderer
                    .render_mesh(kind, &s, Variant::Specialised)?
                    .frame
                    .image;
                if image.pixels().any(|p| p[0] != 255) {
                    break;
                }
                smallest = Some(gap);
                gap /= 2.0;
            }
            row.push(smallest.map_or("none".to_string(), |g| format!("{g:.3e}")));
        }
        println!("{distance:>10} {:>14} {:>14}", row[0], row[1]);
    }
    Ok(())
}
