//! The `trazo` command line: render, compare and info.
//!
//! Exit status: 0 on success, 1 when `compare` finds differing pixels, 2 for
//! bad input (scene files, sizes, device limits), 3 when the GPU fails or
//! the validation layer reports anything during `render` or `compare`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use clap::{Parser, Subcommand};
use trazo::compare::{compare_mesh, differing_pixels, write_failure_images, Skipped};
use trazo::gpu::context::MessageCounter;
use trazo::gpu::GpuError;
use trazo::raster::{Frame, RasterKind};
use trazo::render::{MeshFrame, Renderer, Variant};
use trazo::scene::file::{self, AnyScene, Limits, SceneError};
use trazo::scene::file3d;
use trazo::scene::space::Scene3D;
use trazo::scene::{LineAlgorithm, Scene2D, Shape};

#[derive(Parser)]
#[command(
    name = "trazo",
    version,
    about = "Headless Vulkan renderer: compute, graphics and CPU raster paths"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the embedded default scene when none is given) to PNG.
    Render {
        scene: Option<PathBuf>,
        #[arg(short, long, default_value = "out.png")]
        output: PathBuf,
        #[arg(long, value_enum, default_value = "compute")]
        raster: RasterKind,
        /// Print the GPU time of each pass (and, for 3D scenes, the shader
        /// variant and what the geometry stage did).
        #[arg(long)]
        stats: bool,
        /// 3D scenes: light with the all-effects shader variant instead of
        /// the one specialised to the scene.
        #[arg(long)]
        all_effects: bool,
    },
    /// Render with all three paths and count differing pixels per pair.
    Compare {
        scene: PathBuf,
        #[arg(long)]
        json: bool,
        /// Write actual and diff PNGs for differing pairs into this folder.
        #[arg(long)]
        diff_dir: Option<PathBuf>,
    },
    /// Print the device, the driver and the limits that matter.
    Info,
}

/// Why the program stopped; each maps to an exit status.
#[derive(Debug, thiserror::Error)]
enum Failure {
    #[error("{0}")]
    Input(String),
    #[error("{0}")]
    Gpu(#[from] GpuError),
    #[error("{0}")]
    Io(String),
}

impl From<SceneError> for Failure {
    fn from(e: SceneError) -> Failure {
        Failure::Input(e.to_string())
    }
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    // Filled by the command once it has a device: validation messages may
    // still arrive while the device is destroyed, so it is read afterwards.
    let mut counter = None;
    let result = match cli.command {
        Command::Render {
            scene,
            output,
            raster,
            stats,
            all_effects,
        } => render(
            scene.as_deref(),
            &output,
            raster,
            stats,
            all_effects,
            &mut counter,
        ),
        Command::Compare {
            scene,
            json,
            diff_dir,
        } => compare(&scene, json, diff_dir.as_deref(), &mut counter),
        Command::Info => info(),
    };
    let messages = counter.map_or(0, |c: Arc<MessageCounter>| c.count());
    let (code, message) = outcome(result, messages);
    if let Some(m) = message {
        eprintln!("trazo: {m}");
    }
    ExitCode::from(code)
}

/// The exit status and the error line for a command's result, given how
/// many validation messages it caused (each already printed on stderr by
/// the layer's callback): any message is a GPU failure, exit 3.
fn outcome(result: Result<u8, Failure>, validation_messages: u32) -> (u8, Option<String>) {
    let (code, message) = match result {
        Ok(code) => (code, None),
        Err(e) => (
            match e {
                Failure::Input(_) => 2,
                Failure::Gpu(GpuError::Limit(_)) => 2,
                Failure::Gpu(_) | Failure::Io(_) => 3,
            },
            Some(e.to_string()),
        ),
    };
    if validation_messages == 0 {
        return (code, message);
    }
    let v = format!(
        "{validation_messages} Vulkan validation message(s) (printed above); any message fails the command"
    );
    (3, Some(message.map_or(v.clone(), |m| format!("{m}; {v}"))))
}

fn limits(renderer: Option<&Renderer>) -> Limits {
    Limits {
        max_dimension: renderer.map_or(16384, |r| r.gpu().info.max_image_dimension_2d),
    }
}

fn load(path: Option<&Path>, limits: &Limits) -> Result<AnyScene, Failure> {
    Ok(match path {
        Some(p) => file::load_any(p, limits)?,
        None => AnyScene::Space(Box::new(file3d::default_scene(limits)?)),
    })
}

/// Names the scene in errors that arise after loading (e.g. a device limit).
fn in_scene(path: Option<&Path>, e: GpuError) -> Failure {
    let name = path.map_or("default scene".to_string(), |p| p.display().to_string());
    match e {
        GpuError::Limit(msg) => Failure::Input(format!("{name}: {msg}")),
        other => Failure::Gpu(other),
    }
}

fn render(
    path: Option<&Path>,
    output: &Path,
    raster: RasterKind,
    stats: bool,
    all_effects: bool,
    counter: &mut Option<Arc<MessageCounter>>,
) -> Result<u8, Failure> {
    let mut renderer = if raster == RasterKind::Cpu {
        None
    } else {
        let r = Renderer::new()?;
        *counter = Some(r.gpu().message_counter());
        Some(r)
    };
    let scene = load(path, &limits(renderer.as_ref()))?;
    let variant = if all_effects {
        Variant::AllEffects
    } else {
        Variant::Specialised
    };
    if all_effects && matches!(scene, AnyScene::Flat(_)) {
        eprintln!("trazo: note: --all-effects only applies to 3D scenes; this one is 2D");
    }
    let (frame, size) = match &scene {
        AnyScene::Flat(s) => (
            match renderer.as_mut() {
                Some(r) => r.render(raster, s, None).map_err(|e| in_scene(path, e))?,
                None => trazo::render::cpu_frame(s, None),
            },
            (s.width, s.height),
        ),
        AnyScene::Space(s) => {
            let m = match renderer.as_mut() {
                Some(r) => r
                    .render_mesh(raster, s, variant)
                    .map_err(|e| in_scene(path, e))?,
                None => trazo::render::cpu_mesh(s, variant),
            };
            if stats {
                print_mesh_stats(&m, raster);
            }
            (m.frame, (s.width, s.height))
        }
    };
    frame
        .image
        .save(output)
        .map_err(|e| Failure::Io(format!("{}: cannot write PNG: {e}", output.display())))?;
    if stats {
        print_stats(raster, &frame);
    }
    println!(
        "wrote {} ({}x{}, {} raster)",
        output.display(),
        size.0,
        size.1,
        raster.name()
    );
    Ok(0)
}

fn print_mesh_stats(m: &MeshFrame, raster: RasterKind) {
    match m.wireframe_lines {
        Some(n) => println!("wireframe: {n} clipped edges drawn as 2D lines (no lighting)"),
        None => {
            if raster == RasterKind::Cpu {
                println!("lighting: the cpu oracle's f64 model (every effect; no shader variant)");
            } else {
                println!("shader variant: {}", m.effects.describe());
            }
            let s = m.stats;
            println!(
                "geometry: {} triangles in, {} degenerate, {} culled, {} outside, {} clipped, {} vanished on the pixel grid, {} drawn",
                s.input, s.degenerate, s.culled, s.outside, s.clipped, s.vanished, s.output
            );
        }
    }
}

fn print_stats(kind: RasterKind, frame: &Frame) {
    let clock = if kind == RasterKind::Cpu {
        "wall clock"
    } else {
        "GPU timestamps"
    };
    println!("{} passes ({clock}):", kind.name());
    for p in &frame.passes {
        println!("  {:<16} {:>10.3} ms", p.pass, p.ms);
    }
    println!("  {:<16} {:>10.3} ms", "raster", frame.total_ms);
}

fn compare(
    path: &Path,
    json: bool,
    diff_dir: Option<&Path>,
    counter: &mut Option<Arc<MessageCounter>>,
) -> Result<u8, Failure> {
    let mut renderer = Renderer::new()?;
    *counter = Some(renderer.gpu().message_counter());
    match load(Some(path), &limits(Some(&renderer)))? {
        AnyScene::Flat(scene) => compare_2d(&mut renderer, &scene, path, json, diff_dir),
        AnyScene::Space(scene) => compare_3d(&mut renderer, &scene, path, json, diff_dir),
    }
}

fn compare_2d(
    renderer: &mut Renderer,
    scene: &Scene2D,
    path: &Path,
    json: bool,
    diff_dir: Option<&Path>,
) -> Result<u8, Failure> {
    let other_lines: Vec<&'static str> = {
        let mut names: Vec<_> = scene
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Line(l) if l.algorithm != LineAlgorithm::Bresenham => {
                    Some(l.algorithm.name())
                }
                _ => None,
            })
            .collect();
        names.sort();
        names.dedup();
        names
    };
    let mut render = |kind, lines_as| {
        renderer
            .render(kind, scene, lines_as)
            .map_err(|e| in_scene(Some(path), e))
    };
    // One warm-up frame per GPU path, so the times below are not dominated
    // by the driver compiling pipelines on first use. A path that cannot
    // draw the scene exactly (a device limit) is left out, with the reason.
    render(RasterKind::Compute, None)?;
    let mut skipped = Vec::new();
    match renderer.render(RasterKind::Graphics, scene, None) {
        Ok(_) => {}
        Err(GpuError::Limit(reason)) => skipped.push(Skipped {
            strategy: "graphics",
            reason,
        }),
        Err(e) => return Err(in_scene(Some(path), e)),
    }
    let mut render = |kind, lines_as| {
        renderer
            .render(kind, scene, lines_as)
            .map_err(|e| in_scene(Some(path), e))
    };
    let compute = render(RasterKind::Compute, None)?;
    let graphics = if skipped.is_empty() {
        Some(render(RasterKind::Graphics, None)?)
    } else {
        None
    };
    let cpu = render(RasterKind::Cpu, None)?;
    // The graphics path has Bresenham lines only: its pairs compare against
    // the other paths drawing every line as Bresenham.
    let (compute_b, cpu_b) = if other_lines.is_empty() || graphics.is_none() {
        (None, None)
    } else {
        let b = Some(LineAlgorithm::Bresenham);
        (
            Some(render(RasterKind::Compute, b)?),
            Some(render(RasterKind::Cpu, b)?),
        )
    };
    let compute_g = compute_b.as_ref().unwrap_or(&compute);
    let cpu_g = cpu_b.as_ref().unwrap_or(&cpu);
    let mut pairs = vec![("compute", &compute, "cpu", &cpu)];
    if let Some(g) = &graphics {
        pairs.insert(0, ("compute", compute_g, "graphics", g));
        pairs.push(("graphics", g, "cpu", cpu_g));
    }
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
    let mut any_differ = false;
    let mut rows = Vec::new();
    for (a_name, a, b_name, b) in pairs {
        let n = differing_pixels(&a.image, &b.image).len();
        any_differ |= n > 0;
        if n > 0 {
            if let Some(dir) = diff_dir {
                write_failure_images(
                    dir,
                    &format!("{stem}-{a_name}-{b_name}"),
                    (a_name, &a.image),
                    (b_name, &b.image),
                )
                .map_err(|e| Failure::Io(format!("{}: {e}", dir.display())))?;
            }
        }
        rows.push((a_name, b_name, n));
    }
    let graphics_ms = graphics.as_ref().map(|g| g.total_ms);
    if json {
        let value = serde_json::json!({
            "pairs": rows.iter().map(|(a, b, n)| serde_json::json!({"a": a, "b": b, "differing_pixels": n})).collect::<Vec<_>>(),
            "timings_ms": {"compute": compute.total_ms, "graphics": graphics_ms, "cpu": cpu.total_ms},
            "lines_compared_as_bresenham_with_graphics": other_lines,
            "skipped": skipped,
        });
        println!("{value}");
    } else {
        println!(
            "{} ({}x{}, {} shapes)",
            path.display(),
            scene.width,
            scene.height,
            scene.shapes.len()
        );
        print_skipped(&skipped);
        if !other_lines.is_empty() && graphics.is_some() {
            println!(
                "note: lines drawn with {} are compared between compute and cpu only; \
                 the pairs with graphics draw every line as bresenham",
                other_lines.join(", ")
            );
        }
        for (a, b, n) in &rows {
            println!("  {a:>8} vs {b:<8} {n:>8} differing pixels");
        }
        println!(
            "  raster time after a warm-up frame: compute {:.3} ms (GPU), graphics {} (GPU), \
             cpu {:.3} ms (wall clock)",
            compute.total_ms,
            graphics_ms.map_or("-".into(), |ms| format!("{ms:.3} ms")),
            cpu.total_ms
        );
    }
    Ok(u8::from(any_differ))
}

fn print_skipped(skipped: &[Skipped]) {
    for s in skipped {
        println!(
            "note: {} left out (cannot draw this scene exactly): {}; the other pairs are compared",
            s.strategy, s.reason
        );
    }
}

/// 3D compare: each pair under its rule (see `trazo::compare::Rule`).
fn compare_3d(
    renderer: &mut Renderer,
    scene: &Scene3D,
    path: &Path,
    json: bool,
    diff_dir: Option<&Path>,
) -> Result<u8, Failure> {
    let c = compare_mesh(renderer, scene).map_err(|e| in_scene(Some(path), e))?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
    for p in &c.pairs {
        if p.figures.differing + p.figures.coverage_mismatch > 0 {
            if let Some(dir) = diff_dir {
                write_failure_images(
                    dir,
                    &format!("{stem}-{}-{}", p.a, p.b),
                    (p.a, &c.frame(p.a).frame.image),
                    (p.b, &c.frame(p.b).frame.image),
                )
                .map_err(|e| Failure::Io(format!("{}: {e}", dir.display())))?;
            }
        }
    }
    let ms = |name: &str| c.try_frame(name).map(|f| f.frame.total_ms);
    let cpu = c.frame("cpu");
    // What was drawn: edges for a wireframe, else the geometry stage's
    // triangles (the same on every path).
    let drawn = match &c.wireframe {
        Some(w) => w.edges,
        None => cpu.stats.output,
    };
    let ok = c.ok();
    if json {
        let value = serde_json::json!({
            "variant": c.variant(),
            "geometry": cpu.stats,
            "drawn": drawn,
            "wireframe": c.wireframe,
            "skipped": c.skipped,
            "pairs": c.pairs.iter().map(|p| serde_json::json!({
                "a": p.a, "b": p.b, "rule": p.rule, "figures": p.figures, "pass": p.pass,
            })).collect::<Vec<_>>(),
            "timings_ms": {
                "compute": ms("compute"), "graphics": ms("graphics"), "cpu": ms("cpu"),
                "compute_all_effects": ms("compute-all"), "graphics_all_effects": ms("graphics-all"),
            },
            "pass": ok,
        });
        println!("{value}");
    } else {
        let what = if c.wireframe.is_some() {
            "edges"
        } else {
            "triangles"
        };
        println!(
            "{} ({}x{}, 3D, {} objects, {drawn} {what} drawn)",
            path.display(),
            scene.width,
            scene.height,
            scene.objects.len(),
        );
        println!("  {}", c.variant());
        print_skipped(&c.skipped);
        if let Some(w) = &c.wireframe {
            if w.graphics_compared_as_bresenham {
                println!(
                    "  note: {} edges are compared between compute and cpu only; the pairs with graphics draw every edge as bresenham",
                    w.algorithm
                );
            }
        }
        for p in &c.pairs {
            println!(
                "  {:>17} vs {:<12} {} [{}] {}",
                p.a,
                p.b,
                p.figures.summary(),
                p.rule.describe(),
                if p.pass { "ok" } else { "FAIL" }
            );
        }
        let t = |name: &str| ms(name).map_or("-".into(), |v| format!("{v:.3} ms"));
        println!(
            "  GPU time after a warm-up frame: compute {} (all effects {}), graphics {} (all effects {}); cpu {} wall clock",
            t("compute"),
            t("compute-all"),
            t("graphics"),
            t("graphics-all"),
            t("cpu")
        );
        println!("  {}", if ok { "PASS" } else { "FAIL" });
    }
    Ok(u8::from(!ok))
}

fn info() -> Result<u8, Failure> {
    let renderer = Renderer::new()?;
    let i = &renderer.gpu().info;
    let v = i.api_version;
    println!("device: {} ({:?})", i.name, i.device_type);
    println!(
        "driver: {} {} (Vulkan {}.{}.{})",
        i.driver_name,
        i.driver_info,
        ash::vk::api_version_major(v),
        ash::vk::api_version_minor(v),
        ash::vk::api_version_patch(v)
    );
    println!(
        "validation layer: {}",
        if i.validation { "on" } else { "not installed" }
    );
    println!("maxImageDimension2D: {}", i.max_image_dimension_2d);
    println!("maxViewportDimensions: {:?}", i.max_viewport_dimensions);
    println!("viewportBoundsRange: {:?}", i.viewport_bounds_range);
    println!("subPixelPrecisionBits: {}", i.sub_pixel_precision_bits);
    println!(
        "lineSubPixelPrecisionBits: {}",
        i.line_sub_pixel_precision_bits
    );
    println!("maxStorageBufferRange: {}", i.max_storage_buffer_range);
    println!(
        "maxComputeWorkGroupCount: {:?}",
        i.max_compute_work_group_count
    );
    println!(
        "timestampPeriod: {} ns, timestampValidBits: {}",
        i.timestamp_period_ns, i.timestamp_valid_bits
    );
    println!(
        "shaderBufferInt64Atomics: {}",
        i.shader_buffer_int64_atomics
    );
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_validation_message_is_exit_3() {
        assert_eq!(outcome(Ok(0), 0), (0, None));
        assert_eq!(outcome(Ok(1), 0), (1, None));
        let (code, m) = outcome(Ok(0), 1);
        assert_eq!(code, 3);
        assert!(m.unwrap().starts_with("1 Vulkan validation message(s)"));
        // It overrides a difference and a bad-input failure, keeping both reasons.
        assert_eq!(outcome(Ok(1), 2).0, 3);
        let (code, m) = outcome(Err(Failure::Input("a.toml: width: zero".into())), 1);
        assert_eq!(code, 3);
        let m = m.unwrap();
        assert!(m.starts_with("a.toml: width: zero; 1 Vulkan"), "{m}");
        assert!(!m.contains('\n'));
        assert_eq!(outcome(Err(Failure::Input("x".into())), 0).0, 2);
        assert_eq!(outcome(Err(Failure::Io("x".into())), 0).0, 3);
    }
}
