//! Runs only the patch family of `trazo bench accuracy` (standard plan)
//! and writes its share of docs/accuracy: `patches.csv`, `patches.md` and
//! `patches.svg`. A full `trazo bench accuracy --out docs/accuracy` has the
//! same rows in `accuracy.csv` and `report.md`.
//!
//!     cargo run --release --example accuracy_patches [-- OUT_DIR]

use std::path::PathBuf;

use trazo::bench::accuracy::{output, patches, Plan};
use trazo::render::Renderer;

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/accuracy".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let mut renderer = Renderer::new()?;
    let report = patches::standalone(&mut renderer, &Plan::standard())?;
    output::write_csv(&dir.join("patches.csv"), &report)?;
    patches::write_plot(&dir, &report)?;
    let md = output::markdown(&report);
    let section = md
        .split("\n## ")
        .find(|s| s.starts_with("patches"))
        .map(|s| format!("## {s}"))
        .unwrap_or_default();
    let text = format!(
        "# The patch knob alone\n\n{} rows on {} ({}), {:.0} s; written by `cargo run --release --example accuracy_patches`.\n\n{section}\n",
        report.rows.len(),
        report.device,
        report.driver,
        report.wall_s
    );
    std::fs::write(dir.join("patches.md"), text)?;
    println!(
        "wrote {}/patches.csv, patches.md, patches.svg",
        dir.display()
    );
    Ok(())
}
