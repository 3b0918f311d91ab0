//! Runs only the CSG family of `trazo bench accuracy` (standard plan) and
//! writes its share of docs/accuracy: `csg.csv`, `csg.md`, `csg.svg` and
//! `csg-cost.svg`. A full `trazo bench accuracy --out docs/accuracy` has
//! the same rows in `accuracy.csv` and `report.md`.
//!
//!     cargo run --release --example accuracy_csg [-- OUT_DIR]

use std::path::Path;

use trazo::bench::accuracy::{csg, output, Plan};
use trazo::render::Renderer;

fn main() -> anyhow::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or("docs/accuracy".into());
    let report = csg::standalone(&mut Renderer::new()?, &Plan::standard())?;
    let wrote = output::write_family(Path::new(&dir), &report, "csg", "The CSG knob alone")?;
    println!("wrote {wrote}");
    Ok(())
}
