//! The library's front door: one device, three strategies, one target.
//!
//! A `Renderer` owns the Vulkan device and everything made from it, reuses
//! its pipelines (and the target, while the size stays the same) across
//! renders, and destroys it all, in order, when dropped.

use std::time::Instant;

use image::Rgba32FImage;

use crate::aa::{self, AaFrame, Antialias};
use crate::geom::stage::{self, GeometryStats};
use crate::gpu::commands::{Submitter, Timer};
use crate::gpu::resident::Uploads;
use crate::gpu::shader::ShaderCompiler;
use crate::gpu::target::Target;
use crate::gpu::{Gpu, GpuError, GpuOptions, GpuResult};
use crate::raster::geometry::{
    run_on_device, GeometryBuffers, GeometryStage, GpuGeometry, Precision,
};
use crate::raster::strategy::{
    Context, Drawn, Job, MeshJob, RasterStrategy, Runs, StrategyInfo, BUILTIN,
};
use crate::raster::{cpu, Frame, PassTime};
use crate::scene::space::Scene3D;
use crate::scene::{LineAlgorithm, Scene2D};
use crate::shade::Effects;
use crate::shadow::maps::{self, MapCache, ShadowStats};
use crate::shadow::{pack, view};

/// Timestamps a render starts with; the compute path asks for more when it
/// draws a large target in many id-buffer slices.
const TIMESTAMPS: u32 = 16;

pub struct Renderer {
    parts: Option<Parts>,
    /// Where 3D renders run the geometry stage.
    geometry: GeometryStage,
    /// Whether 3D renders on the GPU paths report `MeshFrame::visible`.
    visibility: bool,
    /// MSAA samples for the next frame (only while `render_aa` draws one).
    msaa: u32,
    /// Shadow maps kept between frames, and their counters.
    shadow_maps: MapCache,
    /// The shadow buffer the next 3D frame binds (`shadow::pack`).
    frame_shadows: Vec<u8>,
    gpu: Gpu,
}

struct Parts {
    submitter: Submitter,
    timer: Timer,
    uploads: Uploads,
    /// Registry order: the built-ins, then what `register` added.
    strategies: Vec<(StrategyInfo, Box<dyn RasterStrategy>)>,
    compiler: ShaderCompiler,
    target: Option<Target>,
    /// The GPU geometry stage's pipelines, made by `set_geometry`.
    gpu_geometry: Option<GpuGeometry>,
    /// Its inputs and outputs for the last scene, reused while unchanged.
    geometry_held: Option<GeometryBuffers>,
}

/// How much has been copied to the device so far (see `gpu::resident`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct UploadStats {
    /// Copies made, of any data.
    pub uploads: u64,
    pub bytes: u64,
    /// Device buffers (re)allocated.
    pub allocations: u64,
    /// Of `uploads`, updates of per-frame data: what a moving camera (or a
    /// moved object) changes, the camera, the camera-relative object
    /// matrices of the GPU geometry stage and the camera-relative lights.
    pub per_frame: u64,
    /// Of `bytes`, those updates' bytes. `bytes - per_frame_bytes` is the
    /// scene data (meshes, materials, screen triangles) copied.
    pub per_frame_bytes: u64,
}

impl UploadStats {
    /// Bytes of scene data (everything but per-frame data) copied.
    pub fn scene_bytes(&self) -> u64 {
        self.bytes - self.per_frame_bytes
    }

    /// What was copied after `earlier` (counters only grow).
    pub fn since(&self, earlier: &UploadStats) -> UploadStats {
        UploadStats {
            uploads: self.uploads - earlier.uploads,
            bytes: self.bytes - earlier.bytes,
            allocations: self.allocations - earlier.allocations,
            per_frame: self.per_frame - earlier.per_frame,
            per_frame_bytes: self.per_frame_bytes - earlier.per_frame_bytes,
        }
    }
}

/// Which shader variant lights a 3D scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variant {
    /// Only the effects the scene calls for (the default).
    Specialised,
    /// Every effect compiled in: the reference the specialised variant is
    /// proven against, and the baseline of its bench.
    AllEffects,
}

/// A rendered 3D scene, with what the geometry stage did and which shader
/// variant lit it.
#[derive(Clone, Debug)]
pub struct MeshFrame {
    pub frame: Frame,
    pub effects: Effects,
    pub stats: GeometryStats,
    /// Wireframe scenes are drawn as 2D lines.
    pub wireframe_lines: Option<usize>,
    /// Per pixel (row-major), the index of the geometry-stage triangle that
    /// is visible there (`NO_TRIANGLE` where none is): always from the CPU
    /// oracle, from the GPU paths when [`Renderer::report_visibility`] is
    /// on. `compare` checks that every strategy picks the same triangle.
    /// None for MSAA frames, which write no ids.
    pub visible: Option<Vec<u32>>,
    /// Where the geometry stage ran for this frame: `Gpu` only when the
    /// renderer was set to it and the strategy draws its output.
    pub geometry: GeometryStage,
}

impl Renderer {
    /// A renderer on the device the environment names (`TRAZO_DEVICE`),
    /// without the validation layer unless `TRAZO_VALIDATION=1`: the
    /// library's default is off, so a program built on trazo does not pay
    /// for validation unless its developer asks ([`Renderer::with_options`]).
    pub fn new() -> GpuResult<Renderer> {
        Renderer::with_gpu(Gpu::new()?)
    }

    /// A renderer on a device made as `options` say (validation on or off,
    /// which device), whatever the environment says.
    pub fn with_options(options: &GpuOptions) -> GpuResult<Renderer> {
        Renderer::with_gpu(Gpu::with_options(options)?)
    }

    /// A renderer on `gpu` with every built-in strategy.
    pub fn with_gpu(gpu: Gpu) -> GpuResult<Renderer> {
        let submitter = Submitter::new(&gpu)?;
        let timer = match Timer::new(&gpu, TIMESTAMPS) {
            Ok(t) => t,
            Err(e) => {
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        let compiler = match ShaderCompiler::new() {
            Ok(c) => c,
            Err(e) => {
                timer.destroy(&gpu);
                submitter.destroy(&gpu);
                return Err(e);
            }
        };
        let mut parts = Parts {
            submitter,
            timer,
            uploads: Uploads::default(),
            strategies: Vec::new(),
            compiler,
            target: None,
            gpu_geometry: None,
            geometry_held: None,
        };
        for r in BUILTIN {
            match (r.make)(&gpu) {
                Ok(s) => parts.strategies.push((r.info, s)),
                Err(e) => {
                    parts.destroy(&gpu);
                    return Err(e);
                }
            }
        }
        Ok(Renderer {
            parts: Some(parts),
            geometry: GeometryStage::Cpu,
            visibility: false,
            msaa: 1,
            shadow_maps: MapCache::default(),
            frame_shadows: pack::none(),
            gpu,
        })
    }

    /// Adds a strategy after the built-ins: from then on `render`,
    /// `compare` and the benches include it. Its name must be new.
    pub fn register(
        &mut self,
        info: StrategyInfo,
        strategy: Box<dyn RasterStrategy>,
    ) -> GpuResult<()> {
        let parts = self.parts.as_mut().expect("parts live until drop");
        if parts.strategies.iter().any(|(i, _)| i.name == info.name) {
            strategy.destroy(&self.gpu);
            return Err(GpuError::Limit(format!(
                "a raster strategy called '{}' is already registered",
                info.name
            )));
        }
        parts.strategies.push((info, strategy));
        Ok(())
    }

    /// Registers the optional shipped strategy `name`
    /// ([`OPTIONAL`](crate::raster::strategy::OPTIONAL)) if it is not
    /// registered yet; a built-in or already registered name is a no-op.
    pub fn enable(&mut self, name: &str) -> GpuResult<()> {
        if self.strategy(name).is_ok() {
            return Ok(());
        }
        let Some(r) = crate::raster::strategy::OPTIONAL
            .iter()
            .find(|r| r.info.name == name)
        else {
            return self.strategy(name).map(|_| ());
        };
        let made = (r.make)(&self.gpu)?;
        self.register(r.info, made)
    }

    /// Every registered strategy, in registry order.
    pub fn strategies(&self) -> Vec<StrategyInfo> {
        self.parts.as_ref().map_or(Vec::new(), |p| {
            p.strategies.iter().map(|(i, _)| *i).collect()
        })
    }

    /// The registered strategy called `name`.
    pub fn strategy(&self, name: &str) -> GpuResult<StrategyInfo> {
        let all = self.strategies();
        all.iter()
            .find(|i| i.name == name)
            .copied()
            .ok_or_else(|| GpuError::UnknownStrategy {
                name: name.into(),
                known: all.iter().map(|i| i.name).collect::<Vec<_>>().join(", "),
            })
    }

    /// Uploads made so far: an unchanged scene rendered again adds none.
    pub fn uploads(&self) -> UploadStats {
        self.parts
            .as_ref()
            .map_or(UploadStats::default(), |p| UploadStats {
                uploads: p.uploads.count,
                bytes: p.uploads.bytes,
                allocations: p.uploads.allocations,
                per_frame: p.uploads.per_frame,
                per_frame_bytes: p.uploads.per_frame_bytes,
            })
    }

    /// Whether 3D renders on the GPU paths also write and read back the
    /// visible triangle of every pixel (`MeshFrame::visible`): off by
    /// default, so plain renders and their timings do not pay for it;
    /// `compare::compare_mesh` turns it on for its renders. The CPU oracle
    /// always reports it.
    pub fn report_visibility(&mut self, on: bool) {
        self.visibility = on;
    }

    /// See [`Renderer::report_visibility`].
    pub fn reports_visibility(&self) -> bool {
        self.visibility
    }

    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Device memory of the target's multisampled images (0 until an MSAA
    /// frame has made them), as the allocator bound it.
    pub fn multisampled_bytes(&self) -> u64 {
        self.parts
            .as_ref()
            .and_then(|p| p.target.as_ref())
            .and_then(|t| t.multisampled())
            .map_or(0, |m| m.bytes())
    }

    /// Only to test that truncated compute work is detected: the loop
    /// budget that sizes 2D work items (`constants::LOOP_BUDGET` by default)
    /// and the passes of the completion sentinel (2 by default) of every
    /// compute raster pass. Too large a budget or sentinel makes renders
    /// fail with `GpuError::Incomplete`.
    #[doc(hidden)]
    pub fn set_compute_limits_for_tests(&mut self, loop_budget: u64, sentinel_passes: u32) {
        let parts = self.parts.as_mut().expect("parts live until drop");
        for (_, s) in &mut parts.strategies {
            s.set_limits_for_tests(loop_budget, sentinel_passes);
        }
    }

    /// How many shader variants (shader, defines) have been compiled so far:
    /// each effect set is compiled once and then served from the cache.
    pub fn compiled_variants(&self) -> usize {
        self.parts
            .as_ref()
            .map_or(0, |p| p.compiler.cached_variants())
    }

    /// Renders `scene` with the strategy called `name`. `lines_as` draws
    /// every line with one algorithm instead of its own.
    pub fn render(
        &mut self,
        name: &str,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
    ) -> GpuResult<Frame> {
        let job = Job::Flat { scene, lines_as };
        let (frame, _) = self.draw(name, &job, true)?;
        Ok(frame)
    }

    /// Draws `job` with `name` without reading the image back: the pass
    /// times of one frame on resident data, for benches.
    pub fn time(&mut self, name: &str, job: &Job) -> GpuResult<Vec<PassTime>> {
        // A shadowed scene is timed with its maps (rendered once, then cached
        // while nothing moves, as in `render_mesh`).
        if let Job::Mesh(m) = job {
            let runs = self.strategy(name)?.runs;
            self.prepare_shadows(name, m.scene, runs)?;
        }
        Ok(self.draw(name, job, false)?.0.passes)
    }

    /// One frame of `job` on `name`; the image (empty unless `readback` or
    /// drawn on the host) and, for meshes, the visible triangles.
    fn draw(
        &mut self,
        name: &str,
        job: &Job,
        readback: bool,
    ) -> GpuResult<(Frame, Option<Vec<u32>>)> {
        let info = self.strategy(name)?;
        if let Some(reason) = info.refuses(job) {
            return Err(GpuError::Unsupported {
                strategy: info.name,
                reason,
            });
        }
        if self.msaa > 1 && !info.draws.msaa {
            return Err(GpuError::Unsupported {
                strategy: info.name,
                reason: format!("does not multisample ({}x MSAA asked)", self.msaa),
            });
        }
        let gpu = &self.gpu;
        let parts = self.parts.as_mut().expect("parts live until drop");
        let (width, height) = job.size();
        let target = ensure_target(gpu, &mut parts.target, width, height)?;
        // No ids under MSAA (see `gpu::multisample`).
        // Nor from a ray caster, which sees no geometry-stage triangles.
        let ids = matches!(job, Job::Mesh(m) if m.ids) && self.msaa <= 1 && !info.draws.rays;
        if ids && readback {
            target.ensure_id_readback(gpu)?;
        }
        if self.msaa > 1 {
            target.ensure_multisampled(gpu, self.msaa)?;
        }
        let strategy = &mut parts
            .strategies
            .iter_mut()
            .find(|(i, _)| i.name == name)
            .expect("found above")
            .1;
        let mut cx = Context {
            gpu,
            compiler: &mut parts.compiler,
            submitter: &mut parts.submitter,
            timer: &mut parts.timer,
            target,
            uploads: &mut parts.uploads,
            readback,
            msaa: self.msaa,
            layers: None,
            shadows: &self.frame_shadows,
        };
        Ok(match strategy.draw(&mut cx, job)? {
            Drawn::Target(passes) => {
                let image = if readback {
                    target.read_image()
                } else {
                    image::RgbaImage::new(0, 0)
                };
                let visible = (ids && readback).then(|| target.read_ids());
                let mut frame = Frame::new(image, passes);
                frame.layers = cx.layers;
                (frame, visible)
            }
            Drawn::Host { image, ms, visible } => (Frame::wall_clock(image, ms), visible),
        })
    }
}

impl Parts {
    fn destroy(self, gpu: &Gpu) {
        if let Some(t) = self.target {
            t.destroy(gpu);
        }
        if let Some(b) = self.geometry_held {
            b.destroy(gpu);
        }
        if let Some(g) = self.gpu_geometry {
            g.destroy(gpu);
        }
        for (_, s) in self.strategies.into_iter().rev() {
            s.destroy(gpu);
        }
        self.uploads.destroy(gpu);
        self.timer.destroy(gpu);
        self.submitter.destroy(gpu);
    }
}

impl Renderer {
    /// Renders a 3D scene with the strategy called `name`: the geometry
    /// stage on the host, then the strategy's visibility and shading (or,
    /// for a wireframe scene, its 2D line rasterizer).
    pub fn render_mesh(
        &mut self,
        name: &str,
        scene: &Scene3D,
        variant: Variant,
    ) -> GpuResult<MeshFrame> {
        let info = self.strategy(name)?;
        let effects = variant.effects(scene);
        if let Some(algorithm) = scene.wireframe {
            let (lines, geometry_ms) = timed(|| stage::wireframe(scene, algorithm));
            let frame = self.render(name, &lines, None)?;
            return Ok(MeshFrame::wireframe(frame, geometry_ms, effects, &lines));
        }
        // The GPU geometry stage does not partition transparent triangles
        // (see `shade::transparency`), so such scenes take the host's.
        if self.geometry == GeometryStage::Gpu
            && self.takes_device_geometry(name)
            && !effects.transparency()
        {
            return self.render_mesh_on_device_geometry(name, scene, effects, info.runs);
        }
        let shadow_ms = self.prepare_shadows(name, scene, info.runs)?;
        let (geometry, geometry_ms) = timed(|| stage::run(scene));
        let job = Job::Mesh(MeshJob {
            scene,
            triangles: &geometry.triangles,
            device_geometry: None,
            effects,
            ids: self.visibility || info.runs == Runs::Oracle,
        });
        let drawn = self.draw(name, &job, true);
        self.frame_shadows = pack::none();
        let (mut frame, visible) = drawn?;
        with_shadow_pass(&mut frame, shadow_ms);
        with_geometry_pass(&mut frame, geometry_ms);
        Ok(MeshFrame {
            frame,
            effects,
            stats: geometry.stats,
            wireframe_lines: None,
            visible,
            geometry: GeometryStage::Cpu,
        })
    }
}

impl Renderer {
    /// Shadow-map faces rendered and reused so far (counters only grow):
    /// an unchanged light over unchanged casters renders its maps once,
    /// however the camera moves.
    pub fn shadow_stats(&self) -> ShadowStats {
        self.shadow_maps.stats
    }

    /// The depths of face `face` of light `light`'s map as `strategy` last
    /// rendered it (the nearest caster's distance along the face's axis per
    /// texel, row by row; f32::MAX where none is), if it has.
    pub fn shadow_map(&self, strategy: &str, light: usize, face: usize) -> Option<&[f32]> {
        self.shadow_maps.peek(strategy, light, face)
    }

    /// Makes the shadow buffer for a frame of `scene` on `name`: each face
    /// of each shadowing light from the cache, or rendered with `name`'s own
    /// visibility pass when its key changed. The GPU time of the faces
    /// rendered (None when the frame needs no maps). The oracle needs none:
    /// it casts shadow rays.
    fn prepare_shadows(
        &mut self,
        name: &str,
        scene: &Scene3D,
        runs: Runs,
    ) -> GpuResult<Option<f64>> {
        self.frame_shadows = pack::none();
        let wanted = Effects::of(scene).shadows();
        // Ray casters cast shadow rays instead of reading maps.
        let rays = self.strategy(name)?.draws.rays;
        if runs == Runs::Oracle || !wanted || rays {
            return Ok(None);
        }
        let bounds = view::object_bounds(scene);
        let all = bounds.iter().fold(view::Bounds::empty(), |a, b| a.union(b));
        let faces: Vec<Vec<view::Face>> =
            scene.lights.iter().map(|l| view::faces(l, &all)).collect();
        let count: usize = faces.iter().map(Vec::len).sum();
        let texels: u64 = faces
            .iter()
            .flatten()
            .map(|f| u64::from(f.size).pow(2))
            .sum();
        let bytes = 16
            * (1 + 2 * scene.lights.len() as u64 + pack::FACE_WORDS as u64 * count as u64)
            + 4 * texels;
        let range = u64::from(self.gpu.info.max_storage_buffer_range);
        if bytes > range {
            return Err(GpuError::Limit(format!(
                "shadow maps: {count} faces of {texels} texels in all need {bytes} bytes, more than one storage buffer holds here ({range}, maxStorageBufferRange); lower shadow_map"
            )));
        }
        self.shadow_maps.forget_beyond(scene.lights.len());
        let msaa = std::mem::replace(&mut self.msaa, 1);
        let mut ms = 0.0;
        let mut result = Ok(());
        'all: for (i, light_faces) in faces.iter().enumerate() {
            for (f, face) in light_faces.iter().enumerate() {
                let key = maps::key(scene, &scene.lights[i], face, &bounds);
                if self.shadow_maps.get(name, i, f, key).is_some() {
                    continue;
                }
                match self.render_shadow_face(name, scene, face) {
                    Ok((depths, face_ms)) => {
                        ms += face_ms;
                        self.shadow_maps.put(name, i, f, key, depths);
                    }
                    Err(e) => {
                        result = Err(e);
                        break 'all;
                    }
                }
            }
        }
        self.msaa = msaa;
        result?;
        let cache = &self.shadow_maps;
        let depths: Vec<Vec<&[f32]>> = faces
            .iter()
            .enumerate()
            .map(|(i, fs)| (0..fs.len()).map(|f| cache.depths(name, i, f)).collect())
            .collect();
        self.frame_shadows = pack::pack(scene, &faces, &depths);
        Ok(Some(ms))
    }

    /// One face's map, rendered by `name`'s z-buffer: the geometry stage
    /// with the light's camera, the strategy's visibility pass with ids.
    fn render_shadow_face(
        &mut self,
        name: &str,
        scene: &Scene3D,
        face: &view::Face,
    ) -> GpuResult<(Vec<f32>, f64)> {
        let light_scene = face.scene(scene);
        let geometry = stage::run(&light_scene);
        let job = Job::Mesh(MeshJob {
            scene: &light_scene,
            triangles: &geometry.triangles,
            device_geometry: None,
            effects: Effects::of(&light_scene),
            ids: true,
        });
        let (frame, visible) = self.draw(name, &job, true)?;
        let visible = visible.ok_or_else(|| {
            GpuError::Limit(format!(
                "shadow maps: the {name} strategy does not report visible triangles"
            ))
        })?;
        Ok((
            maps::depths(face, &geometry.triangles, &visible),
            frame.total_ms,
        ))
    }

    /// Where 3D renders run the geometry stage: on the host (the default),
    /// or as compute passes in f64 whose output is bit-identical to the
    /// host's and which strategies that take it (the pipeline) draw where
    /// it lies; the others still get the host's triangles. Fails with
    /// `GpuError::MissingFeature` on a device without shaderFloat64,
    /// leaving the stage on the host.
    pub fn set_geometry(&mut self, stage: GeometryStage) -> GpuResult<()> {
        let parts = self.parts.as_mut().expect("parts live until drop");
        if stage == GeometryStage::Gpu && parts.gpu_geometry.is_none() {
            parts.gpu_geometry = Some(GpuGeometry::new(
                &self.gpu,
                &mut parts.compiler,
                Precision::F64,
            )?);
        }
        self.geometry = stage;
        Ok(())
    }

    /// Where 3D renders run the geometry stage (see `set_geometry`).
    pub fn geometry(&self) -> GeometryStage {
        self.geometry
    }

    fn takes_device_geometry(&self, name: &str) -> bool {
        let parts = self.parts.as_ref().expect("parts live until drop");
        parts
            .strategies
            .iter()
            .any(|(i, s)| i.name == name && s.takes_device_geometry())
    }

    /// `render_mesh` with the GPU geometry stage: its passes run in a
    /// submission of their own (timed, listed first among the frame's
    /// passes and counted in its total), then the strategy draws their
    /// output from the device.
    fn render_mesh_on_device_geometry(
        &mut self,
        name: &str,
        scene: &Scene3D,
        effects: Effects,
        runs: Runs,
    ) -> GpuResult<MeshFrame> {
        if Effects::of(scene).textures {
            // The GPU stage carries no texture coordinates.
            return Err(GpuError::Unsupported {
                strategy: "graphics",
                reason: "takes no textured scene from the GPU geometry stage (it carries no texture coordinates); use --geometry cpu".into(),
            });
        }
        let shadow_ms = self.prepare_shadows(name, scene, runs)?;
        let gpu = &self.gpu;
        let parts = self.parts.as_mut().expect("parts live until drop");
        let stage = parts.gpu_geometry.as_ref().expect("made by set_geometry");
        let (header, stage_passes) = run_on_device(
            gpu,
            stage,
            &mut parts.submitter,
            &mut parts.timer,
            scene,
            &mut parts.geometry_held,
            &mut parts.uploads,
        )?;
        // Out of `parts` while the strategy, which borrows the renderer,
        // draws from it; back afterwards, so an unchanged scene's inputs
        // stay resident.
        let buffers = parts.geometry_held.take().expect("left by run_on_device");
        let job = Job::Mesh(MeshJob {
            scene,
            triangles: &[],
            device_geometry: Some(&buffers),
            effects,
            ids: self.visibility || runs == Runs::Oracle,
        });
        let drawn = self.draw(name, &job, true);
        self.frame_shadows = pack::none();
        self.parts
            .as_mut()
            .expect("parts live until drop")
            .geometry_held = Some(buffers);
        let (mut frame, visible) = drawn?;
        with_shadow_pass(&mut frame, shadow_ms);
        frame.total_ms += stage_passes.iter().map(|p| p.ms).sum::<f64>();
        frame.passes.splice(0..0, stage_passes);
        Ok(MeshFrame {
            frame,
            effects,
            stats: header.stats(),
            wireframe_lines: None,
            visible,
            geometry: GeometryStage::Gpu,
        })
    }
}

/// A 3D scene on the CPU oracle (f64 lighting, every effect); needs no
/// device. `variant` is only reported.
pub fn cpu_mesh(scene: &Scene3D, variant: Variant) -> MeshFrame {
    oracle_mesh(scene, variant, |s, t| {
        let (image, visible) = cpu::mesh::render(s, t);
        (image, (), visible)
    })
    .0
}

/// [`cpu_mesh`], with the image before its 8-bit conversion
/// (`cpu::mesh::render_linear`: the f64 lighting as f32, unclamped). A
/// wireframe's lines are 8-bit scene colours, so its image is theirs / 255.
pub fn cpu_mesh_linear(scene: &Scene3D, variant: Variant) -> (MeshFrame, Rgba32FImage) {
    let (m, linear) = oracle_mesh(scene, variant, cpu::mesh::render_linear);
    let linear = linear.unwrap_or_else(|| crate::output::unit_floats(&m.frame.image));
    (m, linear)
}

/// The oracle's 3D frame with `shade`'s extra output (`None` for a
/// wireframe, which is drawn as 2D lines).
fn oracle_mesh<T>(
    scene: &Scene3D,
    variant: Variant,
    shade: impl FnOnce(&Scene3D, &[stage::ScreenTriangle]) -> (image::RgbaImage, T, Vec<u32>),
) -> (MeshFrame, Option<T>) {
    let effects = variant.effects(scene);
    if let Some(algorithm) = scene.wireframe {
        let (lines, geometry_ms) = timed(|| stage::wireframe(scene, algorithm));
        let frame = cpu_frame(&lines, None);
        return (
            MeshFrame::wireframe(frame, geometry_ms, effects, &lines),
            None,
        );
    }
    let (geometry, geometry_ms) = timed(|| stage::run(scene));
    let ((image, extra, visible), ms) = timed(|| shade(scene, &geometry.triangles));
    let mut frame = Frame::wall_clock(image, ms);
    with_geometry_pass(&mut frame, geometry_ms);
    let m = MeshFrame {
        frame,
        effects,
        stats: geometry.stats,
        wireframe_lines: None,
        visible: Some(visible),
        geometry: GeometryStage::Cpu,
    };
    (m, Some(extra))
}

impl Variant {
    /// The effects this variant compiles in for `scene`.
    pub fn effects(self, scene: &Scene3D) -> Effects {
        match self {
            Variant::Specialised => Effects::of(scene),
            Variant::AllEffects => Effects::of(scene).all(),
        }
    }
}

impl MeshFrame {
    fn wireframe(mut frame: Frame, geometry_ms: f64, effects: Effects, lines: &Scene2D) -> Self {
        with_geometry_pass(&mut frame, geometry_ms);
        MeshFrame {
            frame,
            effects,
            stats: GeometryStats::default(),
            wireframe_lines: Some(lines.shapes.len()),
            visible: None,
            geometry: GeometryStage::Cpu,
        }
    }
}

/// Lists the shadow-map renders of the frame (their GPU time, counted in
/// its total), when it had any.
fn with_shadow_pass(frame: &mut Frame, ms: Option<f64>) {
    if let Some(ms) = ms {
        frame.total_ms += ms;
        frame.passes.insert(
            0,
            PassTime {
                pass: "shadow maps".into(),
                ms,
            },
        );
    }
}

/// `f()` and its wall-clock time in milliseconds.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let value = f();
    (value, start.elapsed().as_secs_f64() * 1e3)
}

/// Lists the host's geometry stage first; being wall clock, it is not added
/// to the frame's GPU total.
fn with_geometry_pass(frame: &mut Frame, ms: f64) {
    frame.passes.insert(
        0,
        PassTime {
            pass: "geometry (cpu)".into(),
            ms,
        },
    );
}

/// The target, remade only when the size changes.
fn ensure_target<'a>(
    gpu: &Gpu,
    slot: &'a mut Option<Target>,
    width: u32,
    height: u32,
) -> GpuResult<&'a mut Target> {
    let reuse = matches!(slot, Some(t) if t.width == width && t.height == height);
    if !reuse {
        if let Some(old) = slot.take() {
            gpu.wait_idle()?;
            old.destroy(gpu);
        }
        *slot = Some(Target::new(gpu, width, height)?);
    }
    Ok(slot.as_mut().expect("just made"))
}

/// The CPU oracle, timed by wall clock; needs no device.
pub fn cpu_frame(scene: &Scene2D, lines_as: Option<LineAlgorithm>) -> Frame {
    let (image, ms) = timed(|| cpu::render(&scene.with_lines_as(lines_as)));
    Frame::wall_clock(image, ms)
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.gpu.wait_idle();
        if let Some(p) = self.parts.take() {
            p.destroy(&self.gpu);
        }
        // `gpu` drops after this, destroying the device last.
    }
}

/// The renderer as the anti-aliasing driver's painter, for one strategy.
struct Painting<'r> {
    renderer: &'r mut Renderer,
    name: &'r str,
    variant: Variant,
}

impl aa::render::Painter for Painting<'_> {
    fn flat(
        &mut self,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
        msaa: u32,
    ) -> GpuResult<Frame> {
        self.renderer.msaa = msaa;
        let r = self.renderer.render(self.name, scene, lines_as);
        self.renderer.msaa = 1;
        r
    }

    fn space(&mut self, scene: &Scene3D, msaa: u32) -> GpuResult<Frame> {
        self.renderer.msaa = msaa;
        let r = self.renderer.render_mesh(self.name, scene, self.variant);
        self.renderer.msaa = 1;
        Ok(r?.frame)
    }
}

impl Renderer {
    /// Renders a 2D scene with `name`, anti-aliased by `aa` (see [`aa`]).
    pub fn render_aa(
        &mut self,
        name: &str,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
        aa: &Antialias,
    ) -> GpuResult<AaFrame> {
        let info = self.strategy(name)?;
        let max = self.gpu.info.max_image_dimension_2d;
        let mut p = Painting {
            renderer: self,
            name,
            variant: Variant::Specialised,
        };
        aa::render::flat(&info, scene, lines_as, aa, max, &mut p)
    }

    /// Renders a 3D scene with `name`, anti-aliased by `aa`.
    pub fn render_mesh_aa(
        &mut self,
        name: &str,
        scene: &Scene3D,
        variant: Variant,
        aa: &Antialias,
    ) -> GpuResult<AaFrame> {
        let info = self.strategy(name)?;
        let max = self.gpu.info.max_image_dimension_2d;
        let mut p = Painting {
            renderer: self,
            name,
            variant,
        };
        aa::render::space(&info, scene, aa, max, &mut p)
    }
}
