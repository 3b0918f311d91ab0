//! The library's front door: one device, three strategies, one target.
//!
//! A `Renderer` owns the Vulkan device and everything made from it, reuses
//! its pipelines (and the target, while the size stays the same) across
//! renders, and destroys it all, in order, when dropped.

use std::time::Instant;

use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuResult};
use crate::raster::compute::ComputeRaster;
use crate::raster::graphics::GraphicsRaster;
use crate::raster::{cpu, Frame, PassTime, RasterKind};
use crate::scene::{LineAlgorithm, Scene2D};

/// Timestamps a render starts with; the compute path asks for more when it
/// draws a large target in many id-buffer slices.
const TIMESTAMPS: u32 = 16;

pub struct Renderer {
    parts: Option<Parts>,
    gpu: Gpu,
}

struct Parts {
    submitter: Submitter,
    timer: Timer,
    compute: ComputeRaster,
    graphics: GraphicsRaster,
    target: Option<Target>,
}

impl Renderer {
    pub fn new() -> GpuResult<Renderer> {
        Renderer::with_gpu(Gpu::new()?)
    }

    pub fn with_gpu(gpu: Gpu) -> GpuResult<Renderer> {
        let submitter = Submitter::new(&gpu)?;
        let timer = match Timer::new(&gpu, TIMESTAMPS) {
            Ok(t) => t,
            Err(e) => {
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        let compute = match ComputeRaster::new(&gpu) {
            Ok(c) => c,
            Err(e) => {
                timer.destroy(&gpu);
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        let graphics = match GraphicsRaster::new(&gpu) {
            Ok(g) => g,
            Err(e) => {
                compute.destroy(&gpu);
                timer.destroy(&gpu);
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        Ok(Renderer {
            parts: Some(Parts {
                submitter,
                timer,
                compute,
                graphics,
                target: None,
            }),
            gpu,
        })
    }

    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Renders `scene` with `kind`. `lines_as` draws every line with one
    /// algorithm instead of its own (the graphics path always uses Bresenham).
    pub fn render(
        &mut self,
        kind: RasterKind,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Frame> {
        if kind == RasterKind::Cpu {
            return Ok(cpu_frame(scene, lines_as));
        }
        let gpu = &self.gpu;
        let parts = self.parts.as_mut().expect("parts live until drop");
        let reuse =
            matches!(&parts.target, Some(t) if t.width == scene.width && t.height == scene.height);
        if !reuse {
            if let Some(old) = parts.target.take() {
                gpu.wait_idle()?;
                old.destroy(gpu);
            }
            parts.target = Some(Target::new(gpu, scene.width, scene.height)?);
        }
        let target = parts.target.as_ref().expect("just made");
        match kind {
            RasterKind::Compute => parts.compute.render(
                gpu,
                &mut parts.submitter,
                &mut parts.timer,
                target,
                scene,
                lines_as,
            ),
            RasterKind::Graphics => {
                parts
                    .graphics
                    .render(gpu, &mut parts.submitter, &mut parts.timer, target, scene)
            }
            RasterKind::Cpu => unreachable!("handled above"),
        }
    }
}

/// The CPU oracle, timed by wall clock; needs no device.
pub fn cpu_frame(scene: &Scene2D, lines_as: Option<LineAlgorithm>) -> Frame {
    let start = Instant::now();
    let scene = with_lines_as(scene, lines_as);
    let image = cpu::render(scene.as_ref());
    let ms = start.elapsed().as_secs_f64() * 1e3;
    Frame {
        image,
        passes: vec![PassTime {
            pass: "cpu".into(),
            ms,
        }],
        total_ms: ms,
    }
}

fn with_lines_as(
    scene: &Scene2D,
    lines_as: Option<LineAlgorithm>,
) -> std::borrow::Cow<'_, Scene2D> {
    match lines_as {
        None => std::borrow::Cow::Borrowed(scene),
        Some(algorithm) => {
            let mut s = scene.clone();
            for shape in &mut s.shapes {
                if let crate::scene::Shape::Line(l) = shape {
                    l.algorithm = algorithm;
                }
            }
            std::borrow::Cow::Owned(s)
        }
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.gpu.wait_idle();
        if let Some(p) = self.parts.take() {
            if let Some(t) = p.target {
                t.destroy(&self.gpu);
            }
            p.graphics.destroy(&self.gpu);
            p.compute.destroy(&self.gpu);
            p.timer.destroy(&self.gpu);
            p.submitter.destroy(&self.gpu);
        }
        // `gpu` drops after this, destroying the device last.
    }
}
