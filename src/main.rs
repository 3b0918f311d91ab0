//! The `trazo` command line: render, compare, bench, info, completions.
//!
//! Exit status: 0 on success, 1 when `compare` finds differing pixels, 2 for
//! bad input (scene files, sizes, device limits, output files), 3 when the
//! GPU fails or, with validation on (`--validate`, `TRAZO_VALIDATION=1`),
//! the layer reports anything.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use clap::{CommandFactory, Parser, Subcommand};
use trazo::aa::{AaFrame, Antialias, Method};
use trazo::bench;
use trazo::compare::{compare_flat, compare_mesh, write_failure_images, Skipped};
use trazo::gpu::context::{self, MessageCounter};
use trazo::gpu::{GpuError, GpuOptions};
use trazo::output::{Format, Output, OutputError};
use trazo::raster::geometry::GeometryStage;
use trazo::raster::strategy::{self, Lines, Runs};
use trazo::raster::Frame;
use trazo::render::{MeshFrame, Renderer, Variant};
use trazo::scene::load::{load as load_scene, AnyScene};
use trazo::scene::settings::Settings;
use trazo::scene::source::{Limits, SceneError};
use trazo::scene::space::Scene3D;
use trazo::scene::{examples, file3d};
use trazo::scene::{LineAlgorithm, Scene2D};

const EXAMPLES_HELP: &str = "\
Examples:
  trazo render                                  the built-in 3D scene to out.png
  trazo render assets/lines.toml -o lines.png --raster graphics
  trazo render assets/default.toml -o hdr.exr --raster cpu   linear HDR floats
  trazo render --list-examples                  the example scenes
  trazo compare assets/polygons.toml --diff-dir diffs
  trazo bench accuracy --out report             what each accuracy knob costs
  trazo bench partitions --out parts            spatial partitions for ray casting
  trazo --validate render assets/shapes.toml    with the Vulkan validation layer
  trazo info
  trazo completions bash > ~/.local/share/bash-completion/completions/trazo

Environment:
  TRAZO_DEVICE=NAME    use the device whose name contains NAME
  TRAZO_VALIDATION=1   as --validate

Exit status: 0 success, 1 compare found differences, 2 bad input (scene,
sizes, device limits, output file), 3 GPU failure or any validation message.";

#[derive(Parser)]
#[command(
    name = "trazo",
    version,
    about = "Headless Vulkan renderer: compute, graphics and CPU raster paths",
    after_help = EXAMPLES_HELP
)]
struct Cli {
    /// Turn the Vulkan validation layer on (also TRAZO_VALIDATION=1); with
    /// it on, any message it reports makes the command fail (exit 3).
    #[arg(long, global = true)]
    validate: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the built-in 3D scene when none is given) to a PNG,
    /// JPEG or EXR file.
    #[command(after_help = RENDER_HELP)]
    Render {
        /// The scene file (TOML; a `[camera]` table makes it 3D). Default:
        /// the built-in 3D scene (assets/default.toml).
        #[arg(value_name = "SCENE.toml")]
        scene: Option<PathBuf>,
        /// The image file; its extension picks the format: .png, .jpg/.jpeg
        /// (no alpha) or .exr (32-bit float, linear). Checked before
        /// rendering; an existing file is replaced only by a complete image.
        #[arg(short, long, default_value = "out.png", value_name = "FILE")]
        output: PathBuf,
        /// Any shipped strategy (`trazo info` lists them); `zcsg`, `voxels`
        /// and `voxels-octree` are the optional CSG renderings.
        #[arg(long, default_value = "compute", value_parser = clap::builder::PossibleValuesParser::new(strategy::shipped_names()))]
        raster: String,
        /// Print the GPU time of each pass (and, for 3D scenes, the shader
        /// variant and what the geometry stage did).
        #[arg(long)]
        stats: bool,
        /// 3D scenes: light with the all-effects shader variant instead of
        /// the one specialised to the scene.
        #[arg(long)]
        all_effects: bool,
        /// 3D scenes: run the geometry stage on the host (`cpu`) or as f64
        /// compute passes (`gpu`, bit-identical; the pipeline draws their
        /// output directly, other strategies get the host's triangles).
        #[arg(long, default_value = "cpu", value_parser = ["cpu", "gpu"])]
        geometry: String,
        #[command(flatten)]
        aa: AaArgs,
        /// Print the built-in and shipped example scenes, and exit.
        #[arg(long, conflicts_with = "scene")]
        list_examples: bool,
        /// 3D scenes: render N frames of the scene's `[animation]` (the
        /// camera orbiting; a scene without one stays still), written as
        /// numbered files beside -o (out.png -> out-0000.png, ...). Shadow
        /// maps are rendered once while their lights and casters stay put;
        /// --stats counts them per frame.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100000))]
        frames: Option<u32>,
    },
    /// Render with every registered strategy and compare every pair.
    #[command(after_help = "Example:\n  trazo compare assets/default.toml --json")]
    Compare {
        /// The scene file (TOML) to render with every strategy.
        #[arg(value_name = "SCENE.toml")]
        scene: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// Write actual and diff PNGs for differing pairs into this folder.
        #[arg(long)]
        diff_dir: Option<PathBuf>,
        #[command(flatten)]
        aa: AaArgs,
    },
    /// Time every registered strategy: `bench strategies --out DIR` runs
    /// the area x count sweep (CSV, Markdown, SVG plots); `bench accuracy
    /// --out DIR` measures what each accuracy knob costs in time (CSV,
    /// Markdown, SVG plots, PNG strips); `bench partitions --out DIR`
    /// times spatial partitions for ray casting (CSV, Markdown, SVG plot);
    /// `bench SCENE.toml` gives per-strategy medians for one scene.
    Bench {
        /// `strategies` (the sweep), `accuracy` (the accuracy report),
        /// `partitions` (the spatial partitions bench), or a scene file to
        /// time.
        #[arg(value_name = "strategies|accuracy|SCENE.toml")]
        what: PathBuf,
        /// Sweep, accuracy report and partitions bench: the folder they
        /// write into.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Timed frames per strategy after warm-up (the median is
        /// reported); default 11 (the accuracy report: 5 per setting; the
        /// partitions bench: 5 casts, 3 with --quick).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
        runs: Option<u32>,
        /// One scene: print JSON.
        #[arg(long)]
        json: bool,
        /// Sweep, accuracy report and partitions bench: a small plan (a
        /// smoke test, not figures to quote).
        #[arg(long)]
        quick: bool,
    },
    /// Print the device, the driver, the limits that matter, whether
    /// validation is on and the registered strategies.
    Info,
    /// Print a shell completion script (e.g. `trazo completions bash >
    /// ~/.local/share/bash-completion/completions/trazo`).
    Completions {
        /// The shell to complete for.
        shell: clap_complete::Shell,
    },
}

const RENDER_HELP: &str = "\
Output formats (by extension): .png 8-bit RGBA; .jpg/.jpeg 8-bit RGB, quality
95 (alpha dropped); .exr 32-bit float RGBA, linear: with --raster cpu a 3D
scene's lighting before the 8-bit conversion (unclamped, HDR), otherwise the
8-bit values / 255. The file is written to a temporary file beside it and
renamed over it, so a failed render leaves an existing file as it was; an
unknown extension or a missing or unwritable directory is bad input (exit 2),
found before rendering.

Examples:
  trazo render
  trazo render assets/revolution.toml -o vase.jpg --raster graphics --stats
  trazo render assets/default.toml -o hdr.exr --raster cpu
  trazo render assets/polygons.toml --aa ssaa:4:tent -o aa.png";

/// Anti-aliasing on the command line; each overrides the scene file's
/// `antialias` / `seed`.
#[derive(clap::Args, Clone, Debug)]
struct AaArgs {
    /// Anti-aliasing: none, ssaa:N[:FILTER], jitter:N[:FILTER],
    /// random:COUNT[:FILTER], area, area-conflated or msaa:4 (FILTER: box,
    /// tent, gaussian). Default: the scene's `antialias`, else none.
    #[arg(long, value_name = "METHOD", value_parser = parse_method)]
    aa: Option<Method>,
    /// Seed of jittered and random sample positions (default: the scene's
    /// `seed`, else a fixed one).
    #[arg(long)]
    seed: Option<u64>,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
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
    /// The output file cannot be written: bad input, like a bad scene.
    #[error("{0}")]
    Output(#[from] OutputError),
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
    let mut device = Device {
        validate: cli.validate,
        counter: &mut counter,
    };
    let result = match cli.command {
        Command::Render {
            list_examples: true,
            ..
        } => list_examples(),
        Command::Render {
            scene,
            output,
            raster,
            stats,
            all_effects,
            geometry,
            aa,
            list_examples: false,
            frames,
        } => render(
            scene.as_deref(),
            &output,
            &raster,
            RenderOptions {
                stats,
                all_effects,
                gpu_geometry: geometry == "gpu",
                aa,
                frames,
            },
            &mut device,
        ),
        Command::Compare {
            scene,
            json,
            diff_dir,
            aa,
        } => compare(&scene, json, diff_dir.as_deref(), &aa, &mut device),
        Command::Bench {
            what,
            out,
            runs,
            json,
            quick,
        } => bench(
            &what,
            out.as_deref(),
            runs.map(|r| r as usize),
            json,
            quick,
            &mut device,
        ),
        Command::Info => info(&mut device),
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "trazo", &mut std::io::stdout());
            Ok(0)
        }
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
                Failure::Input(_) | Failure::Output(_) => 2,
                Failure::Gpu(
                    GpuError::Limit(_) | GpuError::Unsupported { .. } | GpuError::Environment(_),
                ) => 2,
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

/// How commands get their device: validation as asked (`--validate`, else
/// `TRAZO_VALIDATION`), and the counter of its messages kept for `main`.
struct Device<'a> {
    validate: bool,
    counter: &'a mut Option<Arc<MessageCounter>>,
}

impl Device<'_> {
    fn options(&self) -> Result<GpuOptions, Failure> {
        let mut options = GpuOptions::from_env()?;
        options.validation |= self.validate;
        Ok(options)
    }

    fn renderer(&mut self) -> Result<Renderer, Failure> {
        let r = Renderer::with_options(&self.options()?)?;
        *self.counter = Some(r.gpu().message_counter());
        Ok(r)
    }

    /// Validation messages so far (0 with validation off).
    fn messages(&self) -> u32 {
        self.counter.as_ref().map_or(0, |c| c.count())
    }
}

fn limits(renderer: Option<&Renderer>) -> Limits {
    Limits {
        max_dimension: renderer.map_or(16384, |r| r.gpu().info.max_image_dimension_2d),
    }
}

fn load(path: Option<&Path>, limits: &Limits) -> Result<(AnyScene, Settings), Failure> {
    Ok(match path {
        Some(p) => load_scene(p, limits)?,
        None => (
            AnyScene::Space(Box::new(file3d::default_scene(limits)?)),
            Settings::default(),
        ),
    })
}

/// Names the scene in errors that arise after loading (e.g. a device limit).
fn in_scene(path: Option<&Path>, e: GpuError) -> Failure {
    let name = path.map_or("default scene".to_string(), |p| p.display().to_string());
    match e {
        GpuError::Limit(msg) => Failure::Input(format!("{name}: {msg}")),
        e @ GpuError::Unsupported { .. } => Failure::Input(format!("{name}: {e}")),
        other => Failure::Gpu(other),
    }
}

/// How `render` draws, besides the scene and the strategy.
struct RenderOptions {
    stats: bool,
    all_effects: bool,
    gpu_geometry: bool,
    aa: AaArgs,
    frames: Option<u32>,
}

fn render(
    path: Option<&Path>,
    output: &Path,
    raster: &str,
    options: RenderOptions,
    device: &mut Device,
) -> Result<u8, Failure> {
    let RenderOptions {
        stats,
        all_effects,
        gpu_geometry,
        aa,
        frames,
    } = options;
    let info = strategy::shipped(raster)
        .map(|r| r.info)
        .ok_or_else(|| Failure::Input(format!("--raster: no strategy called '{raster}'")))?;
    if let Some(n) = frames {
        if aa.aa.is_some() {
            return Err(Failure::Input(
                "--frames: not with --aa (frames are rendered without anti-aliasing)".into(),
            ));
        }
        let variant = if all_effects {
            Variant::AllEffects
        } else {
            Variant::Specialised
        };
        return render_frames(
            path,
            output,
            (raster, info.runs),
            n,
            (variant, stats, gpu_geometry),
            device,
        );
    }
    // Before any work: a file that cannot be written fails now.
    let out = Output::create(output)?;
    // The oracle needs no device.
    let mut renderer = if info.runs == Runs::Oracle {
        None
    } else {
        let mut r = device.renderer()?;
        r.enable(raster)?;
        Some(r)
    };
    let (scene, settings) = load(path, &limits(renderer.as_ref()))?;
    let aa = settings.antialias(aa.aa, aa.seed);
    if aa.method != Method::None {
        let frame = render_aa(
            path,
            (raster, info.draws.lines),
            &scene,
            &aa,
            renderer.as_mut(),
        )?;
        if out.format() == Format::Exr {
            note_exr_quantised(output, &format!("antialias {aa} filters 8-bit samples"));
        }
        finish(out, device, &frame.image, None)?;
        if stats {
            print_aa_stats(&frame);
        }
        let (w, h) = frame.image.dimensions();
        println!(
            "wrote {} ({w}x{h}, {raster} raster, antialias {aa})",
            output.display()
        );
        return Ok(0);
    }
    if gpu_geometry {
        match (renderer.as_mut(), &scene) {
            (Some(r), AnyScene::Space(_)) => r.set_geometry(GeometryStage::Gpu)?,
            (None, _) => eprintln!(
                "trazo: note: --geometry gpu needs a device strategy; the cpu oracle runs the host stage"
            ),
            (_, AnyScene::Flat(_)) => {
                eprintln!("trazo: note: --geometry only applies to 3D scenes; this one is 2D")
            }
        }
    }
    let variant = if all_effects {
        Variant::AllEffects
    } else {
        Variant::Specialised
    };
    if all_effects && matches!(scene, AnyScene::Flat(_)) {
        eprintln!("trazo: note: --all-effects only applies to 3D scenes; this one is 2D");
    }
    let exr = out.format() == Format::Exr;
    // EXR from the oracle: its lighting before the 8-bit conversion.
    let mut linear = None;
    let (frame, size) = match &scene {
        AnyScene::Flat(s) => {
            let lines_as = bresenham_only(info.draws.lines, s, raster);
            (
                match renderer.as_mut() {
                    Some(r) => r
                        .render(raster, s, lines_as)
                        .map_err(|e| in_scene(path, e))?,
                    None => trazo::render::cpu_frame(s, lines_as),
                },
                (s.width, s.height),
            )
        }
        AnyScene::Space(s) => {
            let redrawn = bresenham_wireframe(info.draws.lines, s, raster);
            let s = redrawn.as_ref().unwrap_or(s);
            let m = match renderer.as_mut() {
                Some(r) => r
                    .render_mesh(raster, s, variant)
                    .map_err(|e| in_scene(path, e))?,
                None if exr => {
                    let (m, l) = trazo::render::cpu_mesh_linear(s, variant);
                    linear = Some(l);
                    m
                }
                None => trazo::render::cpu_mesh(s, variant),
            };
            if exr && linear.is_none() && s.wireframe.is_none() {
                note_exr_quantised(
                    output,
                    &format!("the {raster} strategy draws into an 8-bit target"),
                );
            }
            if stats {
                print_mesh_stats(&m, info.runs);
            }
            (m.frame, (s.width, s.height))
        }
    };
    finish(out, device, &frame.image, linear.as_ref())?;
    if stats {
        print_stats(raster, info.runs, &frame);
    }
    println!(
        "wrote {} ({}x{}, {} raster)",
        output.display(),
        size.0,
        size.1,
        raster
    );
    Ok(0)
}

/// The file of frame `k` of an animation written to `output`:
/// `out.png` -> `out-0007.png`.
fn numbered(output: &Path, k: u32) -> PathBuf {
    let stem = output
        .file_stem()
        .map_or("out".into(), |s| s.to_string_lossy().into_owned());
    let ext = output
        .extension()
        .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
    output.with_file_name(format!("{stem}-{k:04}{ext}"))
}

/// `render --frames N`: the scene's animation, frame by frame, each to its
/// numbered file; with --stats, what each frame did with the shadow maps.
fn render_frames(
    path: Option<&Path>,
    output: &Path,
    (raster, runs): (&str, Runs),
    n: u32,
    (variant, stats, gpu_geometry): (Variant, bool, bool),
    device: &mut Device,
) -> Result<u8, Failure> {
    // Every file checked before any work.
    let outs = (0..n)
        .map(|k| Output::create(&numbered(output, k)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut renderer = if runs == Runs::Oracle {
        None
    } else {
        let mut r = device.renderer()?;
        r.enable(raster)?;
        Some(r)
    };
    let (scene, _) = load(path, &limits(renderer.as_ref()))?;
    let AnyScene::Space(mut scene) = scene else {
        return Err(Failure::Input(
            "--frames: only 3D scenes animate; this one is 2D".into(),
        ));
    };
    if gpu_geometry {
        if let Some(r) = renderer.as_mut() {
            r.set_geometry(GeometryStage::Gpu)?;
        }
    }
    if scene.animation.is_none() {
        eprintln!("trazo: note: the scene declares no [animation]; every frame is the same view");
    }
    let camera = scene.camera;
    for (k, out) in outs.into_iter().enumerate() {
        if let Some(a) = &scene.animation {
            scene.camera = trazo::orbit::turned(&camera, a, k);
        }
        let before = renderer.as_ref().map(|r| r.shadow_stats());
        let m = match renderer.as_mut() {
            Some(r) => r
                .render_mesh(raster, &scene, variant)
                .map_err(|e| in_scene(path, e))?,
            None => trazo::render::cpu_mesh(&scene, variant),
        };
        let file = out.path().to_path_buf();
        finish(out, device, &m.frame.image, None)?;
        if stats {
            match (renderer.as_ref(), before) {
                (Some(r), Some(b)) => {
                    let d = r.shadow_stats().since(&b);
                    println!(
                        "frame {k}: {:.3} ms (GPU), shadow maps: {} rendered, {} reused",
                        m.frame.total_ms, d.rendered, d.reused
                    );
                }
                _ => println!(
                    "frame {k}: {:.3} ms (wall clock), shadows by rays (no maps)",
                    m.frame.total_ms
                ),
            }
        }
        println!(
            "wrote {} ({}x{}, {raster} raster)",
            file.display(),
            scene.width,
            scene.height
        );
    }
    Ok(0)
}

/// Says that an EXR file gets 8-bit values (as floats) and why.
fn note_exr_quantised(output: &Path, why: &str) {
    eprintln!(
        "trazo: note: {} holds 8-bit values / 255 ({why}); `--raster cpu` without --aa writes a 3D scene's unquantised linear lighting",
        output.display()
    );
}

/// Writes the finished image over the output file, unless the validation
/// layer reported anything (the image may then be wrong, and the file is
/// left as it was).
fn finish(
    out: Output,
    device: &Device,
    image: &image::RgbaImage,
    linear: Option<&image::Rgba32FImage>,
) -> Result<(), Failure> {
    if device.messages() > 0 {
        return Err(Failure::Io(format!(
            "{}: not written",
            out.path().display()
        )));
    }
    Ok(out.write(image, linear)?)
}

/// `render` with anti-aliasing: the filtered frame.
fn render_aa(
    path: Option<&Path>,
    (raster, lines): (&str, Lines),
    scene: &AnyScene,
    aa: &Antialias,
    renderer: Option<&mut Renderer>,
) -> Result<AaFrame, Failure> {
    let variant = Variant::Specialised;
    // MSAA draws lines as lines (the others draw their regions): a strategy
    // with Bresenham lines only redraws the others as Bresenham, as
    // without anti-aliasing.
    let as_lines = !aa.lines_as_regions();
    let redrawn = match scene {
        AnyScene::Space(s) if as_lines => bresenham_wireframe(lines, s, raster),
        _ => None,
    };
    let frame = match (scene, renderer) {
        (AnyScene::Flat(s), Some(r)) => {
            let lines_as = as_lines.then(|| bresenham_only(lines, s, raster)).flatten();
            r.render_aa(raster, s, lines_as, aa)
        }
        (AnyScene::Flat(s), None) => trazo::aa::render::cpu_flat(s, None, aa),
        (AnyScene::Space(s), Some(r)) => {
            r.render_mesh_aa(raster, redrawn.as_ref().unwrap_or(s), variant, aa)
        }
        (AnyScene::Space(s), None) => trazo::aa::render::cpu_space(s, variant, aa),
    };
    frame.map_err(|e| in_scene(path, e))
}

/// `render --list-examples`.
fn list_examples() -> Result<u8, Failure> {
    let shipped = examples::shipped_dir();
    println!("built into the binary:");
    for e in examples::EXAMPLES {
        if let Some(how) = e.built_in {
            println!("  {:<22} {}  {how}", e.file, e.dimension());
        }
    }
    match &shipped {
        Some(dir) => println!(
            "shipped in {} (`trazo render {}/NAME.toml`):",
            dir.display(),
            dir.display()
        ),
        None => println!(
            "shipped in the source tree's assets/ (not found from here: run from a checkout):"
        ),
    }
    for e in examples::EXAMPLES {
        println!("  {:<22} {}  {}", e.file, e.dimension(), e.summary(72));
    }
    Ok(0)
}

fn print_aa_stats(f: &AaFrame) {
    println!("antialias cost:");
    println!("  {:<22} {}", "samples per pixel", f.samples_per_pixel);
    println!("  {:<22} {}", "renders", f.passes);
    println!("  {:<22} {}", "tiles", f.tiles);
    println!(
        "  {:<22} {:.1} MiB",
        "largest target",
        f.target_bytes as f64 / (1024.0 * 1024.0)
    );
    println!("  {:<22} {:>10.3} ms", "raster (all samples)", f.raster_ms);
    println!("  {:<22} {:>10.3} ms", "filter (host)", f.resolve_ms);
}

/// For a strategy with Bresenham lines only: the wireframe scene `s` with
/// its edges drawn as Bresenham, saying so, when they are of another
/// algorithm.
fn bresenham_wireframe(lines: Lines, s: &Scene3D, raster: &str) -> Option<Scene3D> {
    let a = s.wireframe?;
    if a == LineAlgorithm::Bresenham || lines != Lines::BresenhamOnly {
        return None;
    }
    eprintln!(
        "trazo: note: {raster} draws Bresenham lines only; the wireframe's {} edges are drawn as bresenham",
        a.name()
    );
    let mut b = s.clone();
    b.wireframe = Some(LineAlgorithm::Bresenham);
    Some(b)
}

/// For a strategy with Bresenham lines only: draw every line as Bresenham,
/// saying so, when the scene has lines of another algorithm.
fn bresenham_only(lines: Lines, scene: &Scene2D, raster: &str) -> Option<LineAlgorithm> {
    if lines != Lines::BresenhamOnly {
        return None;
    }
    let (others, n) = scene.non_bresenham_lines();
    if others.is_empty() {
        return None;
    }
    eprintln!(
        "trazo: note: {raster} draws Bresenham lines only; {n} lines drawn with {} are drawn as bresenham",
        others.join(", ")
    );
    Some(LineAlgorithm::Bresenham)
}

fn print_mesh_stats(m: &MeshFrame, runs: Runs) {
    match m.wireframe_lines {
        Some(n) => println!("wireframe: {n} clipped edges drawn as 2D lines (no lighting)"),
        None => {
            if runs == Runs::Oracle {
                println!("lighting: the cpu oracle's f64 model (every effect; no shader variant)");
            } else {
                println!("shader variant: {}", m.effects.describe());
            }
            let s = m.stats;
            let stage = match m.geometry {
                GeometryStage::Cpu => "host",
                GeometryStage::Gpu => "GPU, f64",
            };
            println!(
                "geometry ({stage}): {} triangles in, {} degenerate, {} culled, {} outside, {} clipped, {} vanished on the pixel grid, {} drawn",
                s.input, s.degenerate, s.culled, s.outside, s.clipped, s.vanished, s.output
            );
            if let Some(l) = m.frame.layers {
                println!(
                    "transparency: {} transparent triangles peeled, up to {} layers per pixel; {} pixels had more (their farther layers not drawn)",
                    l.triangles, l.bound, l.overflowed
                );
            }
        }
    }
}

fn print_stats(name: &str, runs: Runs, frame: &Frame) {
    let clock = if runs == Runs::Oracle {
        "wall clock"
    } else {
        "GPU timestamps"
    };
    println!("{name} passes ({clock}):");
    for p in &frame.passes {
        println!("  {:<16} {:>10.3} ms", p.pass, p.ms);
    }
    println!("  {:<16} {:>10.3} ms", "raster", frame.total_ms);
}

fn compare(
    path: &Path,
    json: bool,
    diff_dir: Option<&Path>,
    aa: &AaArgs,
    device: &mut Device,
) -> Result<u8, Failure> {
    let mut renderer = device.renderer()?;
    let (scene, settings) = load(Some(path), &limits(Some(&renderer)))?;
    let aa = settings.antialias(aa.aa.clone(), aa.seed);
    if aa.method != Method::None {
        return compare_aa(&mut renderer, &scene, &aa, path, json);
    }
    match scene {
        AnyScene::Flat(scene) => compare_2d(&mut renderer, &scene, path, json, diff_dir),
        AnyScene::Space(scene) => compare_3d(&mut renderer, &scene, path, json, diff_dir),
    }
}

/// `compare` under anti-aliasing: every strategy that can draw the method;
/// the ones that cannot are listed with the reason.
fn compare_aa(
    renderer: &mut Renderer,
    scene: &AnyScene,
    aa: &Antialias,
    path: &Path,
    json: bool,
) -> Result<u8, Failure> {
    let c =
        trazo::aa::compare::compare(renderer, scene, aa).map_err(|e| in_scene(Some(path), e))?;
    if json {
        let costs: serde_json::Map<String, serde_json::Value> = c
            .frames
            .iter()
            .map(|(n, f)| {
                (
                    n.clone(),
                    serde_json::json!({
                        "raster_ms": f.raster_ms,
                        "resolve_ms": f.resolve_ms,
                        "renders": f.passes,
                        "tiles": f.tiles,
                        "samples_per_pixel": f.samples_per_pixel,
                        "target_bytes": f.target_bytes,
                    }),
                )
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "antialias": c.antialias,
                "pairs": c.pairs,
                "costs": costs,
                "skipped": c.skipped,
            })
        );
    } else {
        println!("{} (antialias {})", path.display(), c.antialias);
        for s in &c.skipped {
            println!(
                "note: {} cannot draw antialias {}: {}",
                s.strategy, c.antialias, s.reason
            );
        }
        let rule = if c.flat {
            "identical pixels"
        } else {
            "identical coverage (alpha); colour differences are f32/f64 lighting"
        };
        println!("  rule: {rule}");
        for p in &c.pairs {
            println!(
                "  {:>14} vs {:<14} {:>8} differing pixels, {:>6} in coverage, max {:>3}/255",
                p.a, p.b, p.differing_pixels, p.coverage_differs, p.max_difference
            );
        }
        println!("  raster time over all samples (GPU timestamps; cpu: wall clock):");
        for (n, f) in &c.frames {
            println!(
                "    {n:<14} {:>10.3} ms in {} renders, filter {:.3} ms",
                f.raster_ms, f.passes, f.resolve_ms
            );
        }
    }
    Ok(u8::from(!c.ok()))
}

fn compare_2d(
    renderer: &mut Renderer,
    scene: &Scene2D,
    path: &Path,
    json: bool,
    diff_dir: Option<&Path>,
) -> Result<u8, Failure> {
    let c = compare_flat(renderer, scene).map_err(|e| in_scene(Some(path), e))?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
    for p in c.pairs.iter().filter(|p| p.differing_pixels > 0) {
        if let Some(dir) = diff_dir {
            let (fa, fb) = (c.frame(&p.a), c.frame(&p.b));
            let (Some(fa), Some(fb)) = (fa, fb) else {
                continue;
            };
            write_failure_images(
                dir,
                &format!("{stem}-{}-{}", p.a, p.b),
                (&p.a, &fa.image),
                (&p.b, &fb.image),
            )
            .map_err(|e| Failure::Io(format!("{}: {e}", dir.display())))?;
        }
    }
    let timings: serde_json::Map<String, serde_json::Value> = c
        .frames
        .iter()
        .map(|(n, f)| (n.clone(), serde_json::json!(f.total_ms)))
        .collect();
    if json {
        let value = serde_json::json!({
            "pairs": c.pairs,
            "timings_ms": timings,
            "lines_compared_as_bresenham_with_graphics": c.other_lines,
            "skipped": c.skipped,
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
        print_skipped(&c.skipped);
        if !c.other_lines.is_empty() {
            println!(
                "note: lines drawn with {} are compared among the strategies that draw them; \
                 a strategy with Bresenham lines only is compared with the others drawing every line as bresenham",
                c.other_lines.join(", ")
            );
        }
        for p in &c.pairs {
            println!(
                "  {:>20} vs {:<20} {:>8} differing pixels",
                p.a, p.b, p.differing_pixels
            );
        }
        println!("  raster time after a warm-up frame (GPU timestamps; cpu: wall clock):");
        for (n, f) in &c.frames {
            println!("    {n:<20} {:>10.3} ms", f.total_ms);
        }
    }
    Ok(u8::from(!c.ok()))
}

fn print_skipped(skipped: &[Skipped]) {
    for s in skipped {
        println!(
            "note: {} left out (cannot draw this scene): {}; the other pairs are compared",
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
    if c.frames.is_empty() {
        // Every strategy refused (mirrors and refraction, which only the
        // host tracer draws today): nothing to compare.
        let why: Vec<String> = c
            .skipped
            .iter()
            .map(|s| format!("{}: {}", s.strategy, s.reason))
            .collect();
        return Err(Failure::Input(format!(
            "{}: no strategy draws this scene ({})",
            path.display(),
            why.join("; ")
        )));
    }
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
    for p in &c.pairs {
        if p.figures.differing + p.figures.coverage_mismatch > 0 {
            if let Some(dir) = diff_dir {
                write_failure_images(
                    dir,
                    &format!("{stem}-{}-{}", p.a, p.b),
                    (&p.a, &c.frame(&p.a).frame.image),
                    (&p.b, &c.frame(&p.b).frame.image),
                )
                .map_err(|e| Failure::Io(format!("{}: {e}", dir.display())))?;
            }
        }
    }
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
            "timings_ms": c.frames.iter().map(|(n, f)| (n.clone(), serde_json::json!(f.frame.total_ms))).collect::<serde_json::Map<_, _>>(),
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
                    "  note: {} edges are compared among the strategies that draw them; a strategy with Bresenham lines only is compared with the others drawing every edge as bresenham",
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
        println!("  time after a warm-up frame (GPU timestamps; cpu: wall clock):");
        for (n, f) in &c.frames {
            println!("    {n:<22} {:>10.3} ms", f.frame.total_ms);
        }
        println!("  {}", if ok { "PASS" } else { "FAIL" });
    }
    Ok(u8::from(!ok))
}

/// A progress bar on a terminal; nothing otherwise.
fn progress_bar(len: u64) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(len);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// What `bench accuracy` and `bench partitions` take from the command line.
struct BenchArgs<'a> {
    out: Option<&'a Path>,
    runs: Option<usize>,
    quick: bool,
    /// The device and driver, for the closing line.
    device: &'a str,
}

impl BenchArgs<'_> {
    /// The quick or the standard plan, as `--quick` says.
    fn plan<P>(&self, quick: fn() -> P, standard: fn() -> P) -> P {
        if self.quick {
            quick()
        } else {
            standard()
        }
    }
}

/// `bench NAME`'s `--out DIR`, required: what goes there (`files`) is in
/// the error.
fn out_dir<'a>(name: &str, files: &str, out: Option<&'a Path>) -> Result<&'a Path, Failure> {
    out.ok_or_else(|| {
        Failure::Input(format!(
            "bench {name}: --out DIR is required (where {files} go)"
        ))
    })
}

/// Runs `f` with a progress callback `(done, total, what)` that drives a
/// bar on a terminal, cleared when `f` returns.
fn with_progress<T>(f: impl FnOnce(&mut dyn FnMut(usize, usize, &str)) -> T) -> T {
    let bar = progress_bar(0);
    let out = f(&mut |done, total, what| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        bar.set_message(what.to_string());
    });
    bar.finish_and_clear();
    out
}

/// Frames `bench` times unless `--runs` says otherwise.
const BENCH_RUNS: usize = 11;

fn bench(
    what: &Path,
    out: Option<&Path>,
    runs: Option<usize>,
    json: bool,
    quick: bool,
    device: &mut Device,
) -> Result<u8, Failure> {
    let mut renderer = device.renderer()?;
    let info = &renderer.gpu().info;
    let device = format!("{} ({} {})", info.name, info.driver_name, info.driver_info);
    let args = BenchArgs {
        out,
        runs,
        quick,
        device: &device,
    };
    if what == Path::new("accuracy") {
        return bench_accuracy(&mut renderer, &args);
    }
    if what == Path::new("partitions") {
        return bench_partitions(&renderer, &args);
    }
    let runs = runs.unwrap_or(BENCH_RUNS);
    if what == Path::new("strategies") {
        let dir = out_dir("strategies", "sweep.csv, sweep.md and the plots", out)?;
        let mut plan = if quick {
            bench::SweepPlan::quick()
        } else {
            bench::SweepPlan::standard()
        };
        plan.runs = runs;
        let rows = with_progress(|progress| bench::sweep(&mut renderer, &plan, progress))
            .map_err(|e| in_scene(None, e))?;
        let md = bench::report::write_all(dir, &rows).map_err(|e| Failure::Io(e.to_string()))?;
        println!("{md}");
        println!(
            "wrote {}/sweep.csv, sweep.md, sweep-2d.svg, sweep-3d.svg ({} measurements on {device})",
            dir.display(),
            rows.len()
        );
        return Ok(0);
    }
    let limits = limits(Some(&renderer));
    let (scene, _) = load(Some(what), &limits)?;
    let bar = progress_bar(renderer.strategies().len() as u64);
    let workload = match &scene {
        AnyScene::Flat(s) => bench::Workload::Flat(s),
        AnyScene::Space(s) => bench::Workload::Space(s),
    };
    let t = bench::time_scene(&mut renderer, workload, runs, |name| {
        bar.inc(1);
        bar.set_message(name.to_string());
    })
    .map_err(|e| in_scene(Some(what), e))?;
    bar.finish_and_clear();
    if json {
        let value = serde_json::json!({
            "scene": what.display().to_string(),
            "device": device,
            "runs": runs,
            "warm_up": bench::WARM_UP,
            "geometry_ms": t.geometry_ms,
            "timings": t.timings,
            "skipped": t.skipped,
        });
        println!("{value}");
    } else {
        println!(
            "{} on {device}: medians of {runs} frames after {} warm-up frames, no readback",
            what.display(),
            bench::WARM_UP
        );
        if let Some(g) = t.geometry_ms {
            println!(
                "  {:<16} {g:>10.3} ms  (host geometry stage, wall clock)",
                "geometry"
            );
        }
        let base = t
            .timings
            .iter()
            .find(|m| m.strategy == bench::report::BASELINE)
            .map(|m| m.median_ms);
        for m in &t.timings {
            let ratio = base.map_or(String::new(), |b| {
                format!("  {:.2}x {}", m.median_ms / b, bench::report::BASELINE)
            });
            println!(
                "  {:<16} {:>10.3} ms  [{:.3} .. {:.3}] ({}){ratio}",
                m.strategy, m.median_ms, m.min_ms, m.max_ms, m.clock
            );
        }
        for (name, why) in &t.skipped {
            println!("  {name:<16} skipped: {why}");
        }
    }
    Ok(0)
}

/// The counts in a sample-count mask, e.g. "1, 4".
fn sample_counts(mask: ash::vk::SampleCountFlags) -> String {
    (0..7)
        .map(|i| 1u32 << i)
        .filter(|&n| mask.contains(ash::vk::SampleCountFlags::from_raw(n)))
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// `bench accuracy --out DIR`: every accuracy knob's error and time.
fn bench_accuracy(renderer: &mut Renderer, args: &BenchArgs) -> Result<u8, Failure> {
    let files = "accuracy.csv, report.md, the plots and the strips";
    let dir = out_dir("accuracy", files, args.out)?;
    let mut plan = args.plan(
        bench::accuracy::Plan::quick,
        bench::accuracy::Plan::standard,
    );
    if let Some(r) = args.runs {
        plan.runs = r;
    }
    let quick = args.quick;
    let report = with_progress(|progress| bench::accuracy::run(renderer, &plan, quick, progress))
        .map_err(|e| in_scene(None, e))?;
    bench::accuracy::output::write_all(dir, &report).map_err(|e| Failure::Io(e.to_string()))?;
    println!("{}", bench::accuracy::output::headline(&report));
    println!(
        "wrote {}/accuracy.csv, report.md, {} plots and {} strips ({} measurements on {} in {:.0} s)",
        dir.display(),
        bench::accuracy::output::PLOT_COUNT,
        report.strips.len(),
        report.rows.len(),
        args.device,
        report.wall_s
    );
    Ok(0)
}

/// `bench partitions --out DIR`: build time, memory, rays per second and
/// work per ray of each spatial partition, per mesh size.
fn bench_partitions(renderer: &Renderer, args: &BenchArgs) -> Result<u8, Failure> {
    let files = "partitions.csv, partitions.md and partitions.svg";
    let dir = out_dir("partitions", files, args.out)?;
    let mut plan = args.plan(
        bench::partitions::Plan::quick,
        bench::partitions::Plan::standard,
    );
    if let Some(r) = args.runs {
        plan.set_runs(r);
    }
    let start = std::time::Instant::now();
    let rows = with_progress(|progress| bench::partitions::run(renderer.gpu(), &plan, progress))
        .map_err(|e| in_scene(None, e))?;
    let md = bench::partitions::write_all(dir, &rows, &bench::partitions::host_cpu())
        .map_err(|e| Failure::Io(e.to_string()))?;
    println!("{md}");
    println!(
        "wrote {}/partitions.csv, partitions.md, partitions.svg ({} measurements on {} in {:.0} s)",
        dir.display(),
        rows.len(),
        args.device,
        start.elapsed().as_secs_f64()
    );
    Ok(0)
}

fn info(device: &mut Device) -> Result<u8, Failure> {
    let renderer = device.renderer()?;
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
    let validation = match (i.validation, i.validation_installed) {
        (true, _) => "on (any message fails render, compare and bench: exit 3)".to_string(),
        (false, true) => format!(
            "off (installed; --validate or {}=1 turns it on)",
            context::VALIDATION_ENV
        ),
        (false, false) => {
            "off (not installed: apt-get install vulkan-validationlayers)".to_string()
        }
    };
    println!("validation layer: {validation}");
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
    let c = i.sample_counts;
    println!(
        "framebuffer sample counts (MSAA): colour {}, depth {}, stencil {}, integer colour {}",
        sample_counts(c.color),
        sample_counts(c.depth),
        sample_counts(c.stencil),
        sample_counts(c.integer_color)
    );
    println!("raster strategies (--raster NAME):");
    let line = |s: &strategy::StrategyInfo| {
        println!(
            "  {:<14} {} [draws {}]",
            s.name,
            s.about,
            s.draws.describe()
        )
    };
    for s in renderer.strategies() {
        line(&s);
    }
    println!("optional CSG renderings (--raster NAME; not run by compare or bench):");
    for r in strategy::OPTIONAL {
        line(&r.info);
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_argument_has_help_text() {
        let cli = Cli::command();
        cli.clone().debug_assert();
        let mut seen = 0;
        for sub in cli.get_subcommands() {
            assert!(sub.get_about().is_some(), "{}", sub.get_name());
            for arg in sub.get_arguments() {
                seen += 1;
                let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
                assert!(
                    !help.trim().is_empty(),
                    "{} {}: no help text",
                    sub.get_name(),
                    arg.get_id()
                );
            }
        }
        assert!(seen >= 20, "{seen} arguments");
    }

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
