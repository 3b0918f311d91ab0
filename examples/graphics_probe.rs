//! Renders a scene with the graphics path only and prints its lit pixels:
//! a probe for checking lavapipe's rasterization rules by hand.
//! Usage: cargo run --release --example graphics_probe -- SCENE.toml

use trazo::gpu::commands::{Submitter, Timer};
use trazo::gpu::target::Target;
use trazo::gpu::Gpu;
use trazo::raster::graphics::GraphicsRaster;
use trazo::scene::file::{self, Limits};

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: graphics_probe SCENE.toml"))?;
    let gpu = Gpu::new()?;
    let scene = file::load(
        path.as_ref(),
        &Limits {
            max_dimension: gpu.info.max_image_dimension_2d,
        },
    )?;
    let mut submitter = Submitter::new(&gpu)?;
    let mut timer = Timer::new(&gpu, 8)?;
    let target = Target::new(&gpu, scene.width, scene.height)?;
    let graphics = GraphicsRaster::new(&gpu)?;
    let frame = graphics.render(&gpu, &mut submitter, &mut timer, &target, &scene)?;
    let bg = scene.background;
    for (x, y, p) in frame.image.enumerate_pixels() {
        if p.0[..3] != bg {
            println!("{x} {y} {:?}", &p.0[..3]);
        }
    }
    graphics.destroy(&gpu);
    target.destroy(&gpu);
    timer.destroy(&gpu);
    submitter.destroy(&gpu);
    eprintln!("validation messages: {}", gpu.validation_messages());
    Ok(())
}
