//! trazo: an explicit, headless Vulkan renderer.
//!
//! Data flows one way: scene file -> [`scene::Scene2D`] -> raster strategy
//! ([`raster`]) -> offscreen target ([`gpu::target`]) -> `image::RgbaImage`.
//! 3D scenes ([`scene::space::Scene3D`]) pass through the geometry stage
//! ([`geom::stage`], on the CPU) first, and are lit by a shader variant
//! holding only the effects they use ([`shade::Effects`]); see
//! [`render::Renderer::render_mesh`]. The CPU strategy is the oracle the two
//! GPU strategies are tested against. Strategies plug in through one seam,
//! [`raster::strategy`], and are named by string (`trazo info` lists them).
//! The Vulkan validation layer is off unless asked for
//! ([`gpu::GpuOptions`], or `TRAZO_VALIDATION=1` for [`render::Renderer::new`]).
//!
//! ```no_run
//! use trazo::render::{Renderer, Variant};
//! use trazo::scene::load::{load_any, AnyScene};
//! use trazo::scene::source::Limits;
//!
//! # fn main() -> anyhow::Result<()> {
//! let mut renderer = Renderer::new()?;
//! let limits = Limits { max_dimension: renderer.gpu().info.max_image_dimension_2d };
//! let frame = match load_any("assets/default.toml".as_ref(), &limits)? {
//!     AnyScene::Flat(scene) => renderer.render("compute", &scene, None)?,
//!     AnyScene::Space(scene) => {
//!         let m = renderer.render_mesh("compute", &scene, Variant::Specialised)?;
//!         println!("variant: {}, {} triangles drawn", m.effects.describe(), m.stats.output);
//!         m.frame
//!     }
//! };
//! frame.image.save("out.png")?;
//! for pass in &frame.passes {
//!     println!("{} {:.3} ms", pass.pass, pass.ms);
//! }
//! # Ok(())
//! # }
//! ```

pub mod aa;
pub mod bench;
pub mod compare;
pub mod constants;
pub mod geom;
pub mod gpu;
pub mod orbit;
pub mod output;
pub mod patch;
pub mod raster;
pub mod ray;
pub mod render;
pub mod scene;
pub mod shade;
mod shader_compile;
pub mod shadow;
