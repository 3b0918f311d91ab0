//! An engine's frame loop on trazo: the default 3D scene stays resident on
//! the device while the camera orbits it; each frame prints its GPU time
//! (timestamps) and what it copied to the device.
//!
//! ```sh
//! cargo run --release --example engine [FRAMES] [STRATEGY] [--save DIR]
//! ```
//!
//! With `graphics` (the default) the geometry stage runs on the GPU and the
//! meshes are uploaded once: later frames copy only the camera, the
//! objects' camera-relative matrices and the lights. Any other strategy
//! gets the host stage's screen triangles, uploaded every frame the camera
//! moves. The loop itself is `trazo::orbit::run` (tested in tests/orbit.rs).

use std::path::PathBuf;

use anyhow::{bail, Context};
use trazo::orbit::{self, Orbit};
use trazo::render::Renderer;
use trazo::scene::file3d;
use trazo::scene::source::Limits;

fn main() -> anyhow::Result<()> {
    let mut frames = 8usize;
    let mut strategy = "graphics".to_string();
    let mut save: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--save" => save = Some(args.next().context("--save needs a folder")?.into()),
            n if n.parse::<usize>().is_ok() => frames = n.parse()?,
            s if !s.starts_with('-') => strategy = s.to_string(),
            other => bail!("unknown argument {other:?} (FRAMES, STRATEGY or --save DIR)"),
        }
    }
    // Validation as TRAZO_VALIDATION says (off by default).
    let mut renderer = Renderer::new()?;
    let info = &renderer.gpu().info;
    println!(
        "{} ({}), validation {}",
        info.name,
        info.driver_info,
        if info.validation { "on" } else { "off" }
    );
    let limits = Limits {
        max_dimension: info.max_image_dimension_2d,
    };
    let mut scene = file3d::default_scene(&limits)?;
    let orbit = Orbit::around_default_scene(frames);
    let out = orbit::run(&mut renderer, &strategy, &mut scene, &orbit, frames)?;
    println!(
        "{frames} frames of the default scene ({}x{}), {strategy}, camera turning {:.1} degrees a frame",
        scene.width, scene.height, orbit.degrees_per_frame
    );
    println!(
        "{:>5} {:>10} {:>9} {:>12} {:>14} {:>11}  geometry",
        "frame", "GPU ms", "triangles", "scene bytes", "per-frame bytes", "allocations"
    );
    for (k, f) in out.iter().enumerate() {
        println!(
            "{k:>5} {:>10.3} {:>9} {:>12} {:>14} {:>11}  {:?}",
            f.gpu_ms,
            f.triangles,
            f.uploads.scene_bytes(),
            f.uploads.per_frame_bytes,
            f.uploads.allocations,
            f.geometry
        );
        if let Some(dir) = &save {
            std::fs::create_dir_all(dir)?;
            f.image.save(dir.join(format!("frame-{k:03}.png")))?;
        }
    }
    let later: u64 = out.iter().skip(1).map(|f| f.uploads.scene_bytes()).sum();
    println!(
        "after the first frame: {later} bytes of scene data re-uploaded, {} bytes of per-frame data",
        out.iter()
            .skip(1)
            .map(|f| f.uploads.per_frame_bytes)
            .sum::<u64>()
    );
    if let Some(f) = out.first() {
        println!("first frame's passes (GPU timestamps):");
        for p in &f.passes {
            println!("  {:<24} {:>8.3} ms", p.pass, p.ms);
        }
    }
    Ok(())
}
