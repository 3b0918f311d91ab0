//! Shared test harness: one device for the whole test binary, validation
//! checked around every use, and failure images written on mismatch.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};

use image::RgbaImage;
use trazo::compare::{differing_pixels, write_failure_images};
use trazo::gpu::GpuError;
use trazo::raster::strategy::{Job, Runs};
use trazo::render::Renderer;
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::Scene3D;
use trazo::scene::{FillRule, Line, LineAlgorithm, Polygon, Scene2D, Shape};

static RENDERER: OnceLock<Mutex<Renderer>> = OnceLock::new();

/// The shared renderer, locked. Tests in one binary run on several threads;
/// the lock serializes GPU use so validation messages can be attributed to
/// the test that caused them.
pub struct Gpu {
    guard: MutexGuard<'static, Renderer>,
    messages_before: u32,
}

pub fn gpu() -> Gpu {
    let m = RENDERER.get_or_init(|| {
        let mut r = renderer();
        // The tests compare the visible triangle of every pixel.
        r.report_visibility(true);
        assert!(
            r.gpu().info.validation,
            "tests need the validation layer (apt-get install vulkan-validationlayers)"
        );
        Mutex::new(r)
    });
    let guard = m.lock().unwrap_or_else(|p| p.into_inner());
    let messages_before = guard.gpu().validation_messages();
    Gpu {
        guard,
        messages_before,
    }
}

impl Gpu {
    pub fn render(
        &mut self,
        kind: &str,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> RgbaImage {
        self.guard
            .render(kind, scene, lines_as)
            .unwrap_or_else(|e| panic!("{} render failed: {e}", kind))
            .image
    }

    /// The shared renderer itself.
    pub fn inner(&mut self) -> &mut Renderer {
        &mut self.guard
    }

    /// A 3D render; panics on error.
    pub fn render_mesh(
        &mut self,
        kind: &str,
        scene: &trazo::scene::space::Scene3D,
        variant: trazo::render::Variant,
    ) -> trazo::render::MeshFrame {
        self.guard
            .render_mesh(kind, scene, variant)
            .unwrap_or_else(|e| panic!("{} 3D render failed: {e}", kind))
    }

    /// Every registered strategy (the oracle included), in registry order.
    pub fn strategies(&self) -> Vec<&'static str> {
        self.guard.strategies().iter().map(|s| s.name).collect()
    }

    /// Every registered strategy that runs on the device, in registry order.
    pub fn device_strategies(&self) -> Vec<&'static str> {
        self.guard
            .strategies()
            .iter()
            .filter(|s| s.runs == Runs::Device)
            .map(|s| s.name)
            .collect()
    }

    /// Every registered strategy that draws 2D scenes (the ray casters do
    /// not), in registry order.
    pub fn flat_strategies(&self) -> Vec<&'static str> {
        self.guard
            .strategies()
            .iter()
            .filter(|s| s.draws.flat())
            .map(|s| s.name)
            .collect()
    }

    /// [`Gpu::flat_strategies`] that run on the device.
    pub fn flat_device_strategies(&self) -> Vec<&'static str> {
        self.guard
            .strategies()
            .iter()
            .filter(|s| s.draws.flat() && s.runs == Runs::Device)
            .map(|s| s.name)
            .collect()
    }

    /// The device rasterizers (no ray casters), in registry order: what
    /// the effects the ray casters do not trace yet (transparency,
    /// textures) are checked on.
    pub fn raster_device_strategies(&self) -> Vec<&'static str> {
        self.guard
            .strategies()
            .iter()
            .filter(|s| s.runs == Runs::Device && !s.draws.rays)
            .map(|s| s.name)
            .collect()
    }

    /// The device strategies that draw `scene` (the others refuse it).
    pub fn strategies_drawing(&self, scene: &Scene2D) -> Vec<&'static str> {
        let job = Job::Flat {
            scene,
            lines_as: None,
        };
        self.guard
            .strategies()
            .iter()
            .filter(|s| s.runs == Runs::Device && s.draws.refuses(&job).is_none())
            .map(|s| s.name)
            .collect()
    }

    pub fn max_dimension(&self) -> u32 {
        self.guard.gpu().info.max_image_dimension_2d
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        let now = self.guard.gpu().validation_messages();
        if now != self.messages_before && !std::thread::panicking() {
            panic!(
                "{} validation message(s) during this test (printed above)",
                now - self.messages_before
            );
        }
    }
}

/// A scene on a black background.
pub fn scene(width: u32, height: u32, shapes: Vec<Shape>) -> Scene2D {
    Scene2D {
        width,
        height,
        background: [0, 0, 0],
        shapes,
        clip: None,
    }
}

/// A distinct colour per shape index (never black, the background).
pub fn color(index: usize) -> [u8; 3] {
    let c = (index as u32 + 1).wrapping_mul(2_654_435_761);
    [(c >> 24) as u8 | 1, (c >> 16) as u8, (c >> 8) as u8]
}

pub fn line(from: [i32; 2], to: [i32; 2], algorithm: LineAlgorithm, index: usize) -> Shape {
    Shape::Line(Line {
        from,
        to,
        algorithm,
        color: color(index),
    })
}

pub fn polygon(points: Vec<[i32; 2]>, rule: FillRule, index: usize) -> Shape {
    Shape::Polygon(Polygon {
        points,
        rule,
        color: color(index),
    })
}

/// Pixels of `image` that are not `background`.
pub fn drawn(image: &RgbaImage, background: [u8; 3]) -> usize {
    image.pixels().filter(|p| p.0[..3] != background).count()
}

/// `strategy` == cpu, exactly; the pixels the oracle drew (not background),
/// so callers can check the scene really drew what it was built to draw.
pub fn matches_cpu(strategy: &str, name: &str, s: &Scene2D) -> usize {
    let mut g = gpu();
    let cpu = g.render("cpu", s, None);
    let other = g.render(strategy, s, None);
    drop(g);
    assert_same(name, ("cpu", &cpu), (strategy, &other));
    drawn(&cpu, s.background)
}

/// Asserts that `r` is the Incomplete error of `pass` with less finished
/// than expected, and returns the error.
pub fn expect_incomplete<T>(what: &str, r: Result<T, GpuError>, pass: &str) -> GpuError {
    match r {
        Err(e @ GpuError::Incomplete { .. }) => {
            let GpuError::Incomplete {
                pass: p,
                finished,
                expected,
            } = &e
            else {
                unreachable!()
            };
            assert_eq!(*p, pass, "{what}: {e}");
            assert!(finished < expected, "{what}: {e}");
            e
        }
        Err(e) => panic!("{what}: expected an Incomplete error, got: {e}"),
        Ok(_) => panic!("{what}: a truncated render returned an image"),
    }
}

/// A 3D scene file's text, parsed with `assets/` for its mesh files.
pub fn mesh_scene(text: &str) -> Scene3D {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let limits = Limits {
        max_dimension: 4096,
    };
    file3d::parse(text, "test.toml", &assets, &limits).unwrap_or_else(|e| panic!("{e}"))
}

/// Two flat boxes on one tilted plane, red and blue, the blue one turned
/// by `turn` first: where they overlap every pixel is a depth tie.
pub fn coplanar_boxes(width: u32, height: u32, camera: &str, turn: &str) -> String {
    let tilt = "{ rotate = 23, axis = [1.0, 2.0, 3.0], through = [0.1, 0.2, 0.3] }";
    format!(
        r#"
width = {width}
height = {height}
background = [0, 0, 0, 255]
shading = "flat"
{camera}
[[lights]]
type = "directional"
direction = [0.3, -1.0, -0.4]
intensity = [1.0, 1.0, 1.0]

[materials.red]
kd = [0.9, 0.1, 0.1]
[materials.blue]
kd = [0.1, 0.1, 0.9]

[[objects]]
material = "red"
mesh = {{ type = "box", size = [3.0, 0.0001, 3.0] }}
transforms = [{tilt}]

[[objects]]
material = "blue"
mesh = {{ type = "box", size = [3.0, 0.0001, 3.0] }}
transforms = [{turn}, {tilt}]
"#
    )
}

/// The device the exactness tests are defined on: lavapipe, unless
/// `TRAZO_DEVICE` names another.
pub fn device_filter() -> String {
    std::env::var("TRAZO_DEVICE").unwrap_or_else(|_| "llvmpipe".into())
}

/// A renderer of its own on the test device, with the validation layer on
/// whatever the environment says (tests fail on any message).
pub fn renderer() -> Renderer {
    let options = trazo::gpu::GpuOptions {
        validation: true,
        device: Some(device_filter()),
    };
    let gpu = trazo::gpu::Gpu::with_options(&options).expect(
        "a Vulkan device with the validation layer (apt-get install mesa-vulkan-drivers vulkan-validationlayers)",
    );
    Renderer::with_gpu(gpu).expect("renderer")
}

/// Where failure images go: target/test-failures/.
pub fn failure_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("test-failures")
}

/// Asserts two renders are identical; on failure writes actual and diff
/// PNGs and lists (up to 40 of) the differing pixels.
pub fn assert_same(name: &str, a: (&str, &RgbaImage), b: (&str, &RgbaImage)) {
    assert_same_or_explain(name, a, b, |_| String::new());
}

/// As `assert_same`; on failure `explain` turns the differing pixels into
/// extra lines for the message (e.g. the primitives that drew them).
pub fn assert_same_or_explain(
    name: &str,
    (a_name, a): (&str, &RgbaImage),
    (b_name, b): (&str, &RgbaImage),
    explain: impl Fn(&[(u32, u32)]) -> String,
) {
    let diff = differing_pixels(a, b);
    if diff.is_empty() {
        return;
    }
    let dir = failure_dir();
    let _ = write_failure_images(&dir, name, (a_name, a), (b_name, b));
    let shown: Vec<String> = diff
        .iter()
        .take(40)
        .map(|&(x, y)| {
            format!(
                "({x},{y}) {a_name}={:?} {b_name}={:?}",
                &a.get_pixel(x, y).0[..3],
                &b.get_pixel(x, y).0[..3]
            )
        })
        .collect();
    panic!(
        "{name}: {a_name} and {b_name} differ in {} pixels (images in {}):\n  {}\n{}",
        diff.len(),
        dir.display(),
        shown.join("\n  "),
        explain(&diff)
    );
}

/// Renders shapes laid out one per `tile`-sized square (origin given with
/// each) with the cpu and every registered device strategy that draws
/// them; on a difference, names every shape whose tile differs, with its
/// differing pixels.
pub fn check_tiled(name: &str, width: u32, tile: i32, shapes: &[(Shape, [i32; 2])]) {
    let scene = scene(
        width,
        width,
        shapes.iter().map(|(s, _)| s.clone()).collect(),
    );
    let mut g = gpu();
    let cpu = g.render("cpu", &scene, None);
    let others: Vec<_> = g
        .strategies_drawing(&scene)
        .into_iter()
        .map(|k| (k, g.render(k, &scene, None)))
        .collect();
    drop(g);
    for (kind, other) in &others {
        assert_same_or_explain(name, ("cpu", &cpu), (kind, other), |diff| {
            let mut report = Vec::new();
            for (shape, o) in shapes {
                let hits: Vec<_> = diff
                    .iter()
                    .filter(|&&(x, y)| {
                        let (x, y) = (x as i32, y as i32);
                        x >= o[0] && x < o[0] + tile && y >= o[1] && y < o[1] + tile
                    })
                    .collect();
                if !hits.is_empty() {
                    report.push(format!("{shape:?}: differing pixels {hits:?}"));
                }
            }
            report.join("\n")
        });
    }
}

/// Renders with every registered strategy and asserts every pair equal
/// (`compare::compare_flat`: a strategy with Bresenham lines only is
/// compared with the others drawing every line as Bresenham).
pub fn assert_all_paths_agree(name: &str, scene: &Scene2D) {
    let mut g = gpu();
    let c = trazo::compare::compare_flat(g.inner(), scene)
        .unwrap_or_else(|e| panic!("{name}: compare failed: {e}"));
    let flat = g.flat_strategies();
    drop(g);
    // Only the strategies that draw no 2D at all may sit a 2D scene out.
    assert!(
        c.skipped.iter().all(|s| !flat.contains(&s.strategy)),
        "{name}: strategies left out: {:?}",
        c.skipped
    );
    for p in &c.pairs {
        let fa = c.frame(&p.a).expect("compared frame");
        let fb = c.frame(&p.b).expect("compared frame");
        assert_same(name, (&p.a, &fa.image), (&p.b, &fb.image));
    }
}

/// How many pairs `compare_mesh` compares when `drawn` strategies drew a
/// lit scene: every two rasterizers, every two ray casters, each ray
/// caster against the host's cast, and each device strategy against its
/// all-effects variant.
pub fn lit_pairs(drawn: &[trazo::raster::strategy::StrategyInfo]) -> usize {
    let rays = drawn.iter().filter(|s| s.draws.rays).count();
    let raster = drawn.len() - rays;
    let device = drawn.iter().filter(|s| s.runs == Runs::Device).count();
    raster * raster.saturating_sub(1) / 2 + rays * rays.saturating_sub(1) / 2 + rays + device
}

/// The strategies a comparison drew: those registered less those it left
/// out, each of which must be a ray caster (they refuse effects they do
/// not trace, and wireframes); the rasterizers draw everything.
pub fn drawn_strategies(
    what: &str,
    all: &[trazo::raster::strategy::StrategyInfo],
    skipped: &[trazo::compare::Skipped],
) -> Vec<trazo::raster::strategy::StrategyInfo> {
    for s in skipped {
        let info = all
            .iter()
            .find(|i| i.name == s.strategy)
            .expect("registered");
        assert!(
            info.draws.rays,
            "{what}: {} left out: {}",
            s.strategy, s.reason
        );
    }
    all.iter()
        .filter(|i| !skipped.iter().any(|s| s.strategy == i.name))
        .copied()
        .collect()
}

/// The GPU ray caster (`rays`) against the host's f64 cast of `scene`:
/// (pixels covered by one and not the other, covered pixels beyond the
/// shading bound, pixels covered by both).
pub fn rays_against_host(scene: &Scene3D) -> (usize, usize, usize) {
    let mut g = gpu();
    let gpu = g
        .inner()
        .render_mesh("rays", scene, trazo::render::Variant::Specialised)
        .unwrap();
    let host = trazo::ray::render::render(scene);
    let (mut coverage, mut shading, mut both) = (0, 0, 0);
    let bg = scene.background;
    for (i, (a, b)) in gpu
        .frame
        .image
        .pixels()
        .zip(host.image.pixels())
        .enumerate()
    {
        let gpu_covered = a.0 != bg;
        let host_covered = host.object[i] != trazo::ray::cast::MISS;
        if gpu_covered != host_covered {
            coverage += 1;
        } else if gpu_covered {
            both += 1;
            if a.0
                .iter()
                .zip(b.0)
                .any(|(x, y)| x.abs_diff(y) > trazo::compare::SHADING_BOUND)
            {
                shading += 1;
            }
        }
    }
    (coverage, shading, both)
}
