//! The one seam every raster strategy plugs into.
//!
//! A strategy is a [`RasterStrategy`] plus a [`StrategyInfo`] saying what it
//! is called and what it draws. [`BUILTIN`] lists the strategies trazo ships;
//! `Renderer`, `compare`, the CLI, the benches and the tests all iterate it
//! (and whatever a library user adds with `Renderer::register`), so a new
//! strategy is one module plus one line there. Nothing matches on names.
//!
//! A GPU strategy draws into the context's target inside the one submission
//! it makes with [`Context::submit`], which adds the readback only when an
//! image is wanted. Data it keeps on the device across frames lives in
//! [`crate::gpu::resident::Resident`] buffers, so an unchanged scene is not
//! uploaded again.

use ash::vk;
use image::RgbaImage;

use crate::geom::stage::ScreenTriangle;
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::resident::{Resident, Uploads};
use crate::gpu::shader::ShaderCompiler;
use crate::gpu::sync::Access;
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuResult};
use crate::raster::geometry::GeometryBuffers;
use crate::raster::PassTime;
use crate::scene::space::Scene3D;
use crate::scene::{LineAlgorithm, Scene2D, Shape};
use crate::shade::Effects;

/// Which line algorithms a strategy draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Lines {
    None,
    /// Bresenham only (the pipeline's line rasterization): scenes are
    /// compared with it after every line is redrawn as Bresenham.
    BresenhamOnly,
    /// Every `LineAlgorithm`.
    All,
}

/// The primitives a strategy draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Draws {
    pub lines: Lines,
    /// 2D polygons (triangles included).
    pub polygons: bool,
    /// 3D meshes (the geometry stage's screen triangles).
    pub meshes: bool,
    /// Multisampled targets (`Context::msaa` > 1): anti-aliasing by MSAA.
    pub msaa: bool,
    /// 3D scenes by casting rays through the scene itself (exact shapes
    /// included) instead of drawing the geometry stage's triangles: its
    /// visibility agrees with the rasterizers' away from edges only, and it
    /// writes no visible-triangle ids.
    pub rays: bool,
    /// 2D circles and arcs (every `CircleAlgorithm`).
    pub circles: bool,
}

impl Draws {
    pub const EVERYTHING: Draws = Draws {
        lines: Lines::All,
        polygons: true,
        meshes: true,
        msaa: false,
        rays: false,
        circles: true,
    };

    /// Whether it draws any 2D primitive (the ray casters draw 3D scenes
    /// only).
    pub fn flat(&self) -> bool {
        self.lines != Lines::None || self.polygons || self.circles
    }

    /// Why this strategy cannot draw `job`, if it cannot.
    pub fn refuses(&self, job: &Job) -> Option<String> {
        match job {
            Job::Flat { scene, lines_as } => {
                let lines = scene
                    .shapes
                    .iter()
                    .filter(|s| matches!(s, Shape::Line(_)))
                    .count();
                let circles = scene
                    .shapes
                    .iter()
                    .filter(|s| matches!(s, Shape::Circle(_)))
                    .count();
                let polygons = scene.shapes.len() - lines - circles;
                let non_bresenham = scene.shapes.iter().any(|s| match s {
                    Shape::Line(l) => lines_as.unwrap_or(l.algorithm) != LineAlgorithm::Bresenham,
                    Shape::Polygon(_) | Shape::Circle(_) => false,
                });
                if lines > 0 && self.lines == Lines::None {
                    Some(format!("draws no lines (the scene has {lines})"))
                } else if non_bresenham && self.lines == Lines::BresenhamOnly {
                    Some("draws Bresenham lines only".into())
                } else if polygons > 0 && !self.polygons {
                    Some(format!("draws no polygons (the scene has {polygons})"))
                } else if circles > 0 && !self.circles {
                    Some(format!("draws no circles (the scene has {circles})"))
                } else {
                    None
                }
            }
            Job::Mesh(_) if !self.meshes && !self.rays => Some("draws no 3D meshes".into()),
            Job::Mesh(_) => None,
        }
    }

    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        match self.lines {
            Lines::All => parts.push("lines (every algorithm)"),
            Lines::BresenhamOnly => parts.push("lines (bresenham)"),
            Lines::None => {}
        }
        if self.polygons {
            parts.push("polygons");
        }
        if self.circles {
            parts.push("circles");
        }
        if self.meshes {
            parts.push("3D meshes");
        }
        if self.rays {
            parts.push("3D scenes by ray casting");
        }
        if self.msaa {
            parts.push("MSAA");
        }
        parts.join(", ")
    }
}

/// Where a strategy runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Runs {
    /// On the Vulkan device.
    Device,
    /// On the host: the CPU oracle every device strategy is checked against.
    Oracle,
}

/// What a strategy is, independent of any device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct StrategyInfo {
    /// Its `--raster` name.
    pub name: &'static str,
    /// One line for `trazo info` and `--help`.
    pub about: &'static str,
    pub draws: Draws,
    pub runs: Runs,
}

impl StrategyInfo {
    /// Why this strategy cannot draw `job`, if it cannot: a primitive its
    /// [`Draws`] leaves out, or, for a device rasterizer, mirrors and
    /// refraction (the CPU oracle traces those with the host tracer, and
    /// no device rasterizer can draw them).
    pub fn refuses(&self, job: &Job) -> Option<String> {
        self.draws.refuses(job).or_else(|| match job {
            Job::Mesh(m) if !self.draws.rays && self.runs == Runs::Device => {
                crate::ray::trace::raster_refusal(m.scene)
            }
            _ => None,
        })
    }
}

/// A strategy as shipped: its info and how to make it on a device.
pub struct Registration {
    pub info: StrategyInfo,
    pub make: fn(&Gpu) -> GpuResult<Box<dyn RasterStrategy>>,
}

/// Every strategy trazo ships, in the order `compare` lists them. The
/// pipeline comes first among device strategies: the others are timed
/// against it.
pub const BUILTIN: &[Registration] = &[
    crate::raster::graphics::REGISTRATION,
    crate::raster::compute::REGISTRATION,
    crate::raster::binned::REGISTRATION,
    crate::raster::line_spans::REGISTRATION,
    crate::raster::per_triangle::REGISTRATION,
    crate::raster::hybrid::REGISTRATION,
    crate::raster::rays::REGISTRATION,
    crate::raster::cpu::REGISTRATION,
];

/// Strategies trazo ships but does not run unless named (`--raster NAME`;
/// `trazo info` lists them): the CSG renderings by z-buffer and by voxels.
/// Each draws a tree its own approximate way, so `compare`'s pair rules
/// (identical coverage) cannot hold for them; their agreement with the
/// exact cast is measured by the accuracy report's csg family instead.
/// [`Renderer::enable`](crate::render::Renderer::enable) adds one.
pub const OPTIONAL: &[Registration] = &[
    crate::raster::zcsg::REGISTRATION,
    crate::raster::voxels::REGISTRATION,
    crate::raster::voxels::REGISTRATION_OCTREE,
];

/// The built-in strategy called `name`.
pub fn builtin(name: &str) -> Option<&'static Registration> {
    BUILTIN.iter().find(|r| r.info.name == name)
}

/// The shipped strategy called `name`: built in or optional.
pub fn shipped(name: &str) -> Option<&'static Registration> {
    BUILTIN.iter().chain(OPTIONAL).find(|r| r.info.name == name)
}

/// The names of every shipped strategy: the built-ins, then the optional.
pub fn shipped_names() -> Vec<&'static str> {
    BUILTIN
        .iter()
        .chain(OPTIONAL)
        .map(|r| r.info.name)
        .collect()
}

/// The names of the built-in strategies, in registry order.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|r| r.info.name).collect()
}

/// A 3D frame: the geometry stage's triangles, lit by `effects`.
pub struct MeshJob<'a> {
    pub scene: &'a Scene3D,
    /// The CPU stage's triangles; empty when `device_geometry` holds them.
    pub triangles: &'a [ScreenTriangle],
    /// The GPU geometry stage's output, already on the device: given only
    /// to strategies whose `takes_device_geometry` is true.
    pub device_geometry: Option<&'a GeometryBuffers>,
    pub effects: Effects,
    /// Write each pixel's visible triangle into the target's id image.
    pub ids: bool,
}

/// What one frame draws.
pub enum Job<'a> {
    /// A 2D scene; `lines_as` redraws every line with one algorithm.
    Flat {
        scene: &'a Scene2D,
        lines_as: Option<LineAlgorithm>,
    },
    Mesh(MeshJob<'a>),
}

impl Job<'_> {
    pub fn size(&self) -> (u32, u32) {
        match self {
            Job::Flat { scene, .. } => (scene.width, scene.height),
            Job::Mesh(m) => (m.scene.width, m.scene.height),
        }
    }
}

/// What a strategy made of one frame.
pub enum Drawn {
    /// Drawn into the context's target; the times of its GPU passes.
    Target(Vec<PassTime>),
    /// Drawn on the host (the oracle): the image, its wall-clock time and,
    /// for 3D frames, each pixel's visible triangle.
    Host {
        image: RgbaImage,
        ms: f64,
        visible: Option<Vec<u32>>,
    },
}

/// A way to rasterize. Implementations keep their pipelines, and whatever
/// device data they hold across frames, until `destroy`.
pub trait RasterStrategy: Send {
    /// Draws one frame. A device strategy submits its work once through
    /// [`Context::submit`].
    fn draw(&mut self, cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn>;

    /// Only to test truncation detection: see
    /// `Renderer::set_compute_limits_for_tests`.
    #[doc(hidden)]
    fn set_limits_for_tests(&mut self, _loop_budget: u64, _sentinel_passes: u32) {}

    /// Whether it draws a `MeshJob` whose triangles are the GPU geometry
    /// stage's output on the device (`MeshJob::device_geometry`).
    fn takes_device_geometry(&self) -> bool {
        false
    }

    /// Destroys every Vulkan object it made; the device is idle.
    fn destroy(self: Box<Self>, gpu: &Gpu);
}

/// What a strategy may use for one frame: the device, the renderer's
/// submission and timing state, the target, and the upload path.
pub struct Context<'a> {
    pub gpu: &'a Gpu,
    pub compiler: &'a mut ShaderCompiler,
    pub submitter: &'a mut Submitter,
    pub timer: &'a mut Timer,
    pub target: &'a Target,
    pub uploads: &'a mut Uploads,
    /// Copy the colour image (and, for meshes with `ids`, the id image)
    /// back to the host after the frame.
    pub readback: bool,
    /// Samples per pixel of the colour it draws: 1, or the MSAA count for a
    /// strategy whose `Draws::msaa` is true (the renderer checks).
    pub msaa: u32,
    /// Set by a strategy that drew transparent layers: what they found.
    pub layers: Option<crate::raster::peel::LayerStats>,
    /// The bytes of the shadow-map buffer a 3D frame's shading binds
    /// (`shadow::pack`; a header saying "no shadows" when none is cast).
    pub shadows: &'a [u8],
}

/// How the target's images were last used when a recording ends.
#[derive(Clone, Copy, Debug)]
pub struct TargetUse {
    pub color: Access,
    /// The id image, when the frame wrote it.
    pub ids: Option<Access>,
}

impl Context<'_> {
    /// Makes `resident` hold `bytes`, uploading only when they changed.
    pub fn hold(&mut self, resident: &mut Resident, bytes: &[u8]) -> GpuResult<()> {
        resident.hold(self.gpu, self.submitter, self.uploads, bytes)
    }

    /// Records the frame with `record` (which resets the timer, marks its
    /// passes and says how it left the target), adds the readback when the
    /// context asks for one, submits, and waits.
    pub fn submit(
        &mut self,
        record: impl FnOnce(vk::CommandBuffer, &mut Timer) -> GpuResult<TargetUse>,
    ) -> GpuResult<()> {
        let (gpu, target, readback, timer) =
            (self.gpu, self.target, self.readback, &mut *self.timer);
        self.submitter.run(gpu, |cmd| {
            let used = record(cmd, timer)?;
            if readback {
                target.record_readback(gpu, cmd, used.color);
                if let Some(ids) = used.ids {
                    target.record_id_readback(gpu, cmd, ids);
                }
            }
            Ok(())
        })
    }
}
