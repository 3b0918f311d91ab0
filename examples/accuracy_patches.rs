//! Runs only the patch family of `trazo bench accuracy` (standard plan)
//! and writes its share of docs/accuracy: `patches.csv`, `patches.md` and
//! `patches.svg`. A full `trazo bench accuracy --out docs/accuracy` has the
//! same rows in `accuracy.csv` and `report.md`.
//!
//!     cargo run --release --example accuracy_patches [-- OUT_DIR]

use std::path::Path;

use trazo::bench::accuracy::{output, patches, Plan};
use trazo::render::Renderer;

fn main() -> anyhow::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or("docs/accuracy".into());
    let report = patches::standalone(&mut Renderer::new()?, &Plan::standard())?;
    let title = "The patch knob alone";
    println!(
        "wrote {}",
        output::write_family(Path::new(&dir), &report, "patches", title)?
    );
    Ok(())
}
