//! Renders a scene with the graphics path only and prints its lit pixels:
//! a probe for checking lavapipe's rasterization rules by hand.
//! Usage: cargo run --release --example graphics_probe -- SCENE.toml

use trazo::render::Renderer;
use trazo::scene::file::{self, Limits};

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: graphics_probe SCENE.toml"))?;
    let mut renderer = Renderer::new()?;
    let scene = file::load(
        path.as_ref(),
        &Limits {
            max_dimension: renderer.gpu().info.max_image_dimension_2d,
        },
    )?;
    let frame = renderer.render("graphics", &scene, None)?;
    let bg = scene.background;
    for (x, y, p) in frame.image.enumerate_pixels() {
        if p.0[..3] != bg {
            println!("{x} {y} {:?}", &p.0[..3]);
        }
    }
    eprintln!(
        "validation messages: {}",
        renderer.gpu().validation_messages()
    );
    Ok(())
}
