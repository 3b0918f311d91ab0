//! Runs only the CSG family of `trazo bench accuracy` (standard plan) and
//! writes its share of docs/accuracy: `csg.csv`, `csg.md` and `csg.svg`.
//! A full `trazo bench accuracy --out docs/accuracy` has the same rows in
//! `accuracy.csv`.
//!
//!     cargo run --release --example accuracy_csg [-- OUT_DIR]

use std::path::PathBuf;

use trazo::bench::accuracy::{csg, output, Plan};
use trazo::render::Renderer;

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/accuracy".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let mut renderer = Renderer::new()?;
    let report = csg::standalone(&mut renderer, &Plan::standard())?;
    output::write_csv(&dir.join("csg.csv"), &report)?;
    csg::write_plot(&dir, &report)?;
    let text = format!(
        "# The CSG knob alone\n\n{} rows on {} ({}), {:.0} s; written by `cargo run --release --example accuracy_csg`.\n\nThe classic part of `assets/csg-part.toml` and a bowl with a nut, each CSG tree as voxels marched on the GPU (grid by 3D DDA, octree front to back), as the voxels' boundary mesh the rasterizers draw, and by z-buffer CSG (`zcsg`: depth peeling with a parity count over the tessellated leaves), against the exact f64 ray cast.\n\n{}\n",
        report.rows.len(),
        report.device,
        report.driver,
        report.wall_s,
        csg::markdown(&report)
    );
    std::fs::write(dir.join("csg.md"), text)?;
    println!("wrote {}/csg.csv, csg.md, csg.svg", dir.display());
    Ok(())
}
