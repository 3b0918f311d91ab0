//! Drawing one anti-aliased image: the sample scenes of `sampling`, drawn
//! by any strategy, then filtered on the host.
//!
//! The filter runs on the host in f64 for every strategy, so two strategies
//! that draw the same sample images give the same anti-aliased image, byte
//! for byte. Filters average the stored 8-bit values, as Vulkan's resolve
//! of a UNORM target does (no linear-light conversion). What a method costs
//! is reported per frame: the strategy's raster time summed over every
//! sample pass, the host filter time, and the memory of the largest target
//! one pass needed.

use std::time::Instant;

use image::RgbaImage;

use super::method::{Antialias, Method, Sample};
use super::sampling::{lines_as_regions, scaled_tile, scaled_tile_3d, shifted, shifted_3d, tiles};
use crate::gpu::{GpuError, GpuResult};
use crate::raster::strategy::{Runs, StrategyInfo};
use crate::raster::Frame;
use crate::scene::space::Scene3D;
use crate::scene::{LineAlgorithm, Scene2D, Shape};

/// Bytes per target pixel: RGBA8 colour, R32 ids, D32S8 depth/stencil (as
/// 8), plus the readback's 4.
pub const TARGET_BYTES_PER_PIXEL: u64 = 20;

/// The largest supersampled tile side: 4096 px keeps one tile's target
/// near 320 MiB.
pub const MAX_TILE: u32 = 4096;

/// An anti-aliased image and what it cost.
#[derive(Clone, Debug)]
pub struct AaFrame {
    pub image: RgbaImage,
    /// The strategy's raster time summed over every sample pass (GPU
    /// timestamps on device strategies, wall clock on the oracle).
    pub raster_ms: f64,
    /// Host time spent filtering the samples.
    pub resolve_ms: f64,
    /// Renders made (sample passes times tiles).
    pub passes: u32,
    /// Tiles the supersampled image was cut into (1 when it fit).
    pub tiles: u32,
    pub samples_per_pixel: u32,
    /// Bytes of the largest target one pass used.
    pub target_bytes: u64,
}

/// How the driver reaches a strategy: draw one (sample) scene.
pub trait Draw2D: FnMut(&Scene2D) -> GpuResult<Frame> {}
impl<F: FnMut(&Scene2D) -> GpuResult<Frame>> Draw2D for F {}

/// Draws `scene` anti-aliased by `aa` with `draw`; `max_dimension` is the
/// device's largest target side. Area sampling and MSAA are not sampling
/// methods: `Unsupported` (the renderer handles them before this).
pub fn draw_flat(
    scene: &Scene2D,
    aa: &Antialias,
    max_dimension: u32,
    mut draw: impl Draw2D,
) -> GpuResult<AaFrame> {
    let spp = aa.samples_per_pixel();
    if aa.is_point_sampled() {
        let f = draw(scene)?;
        return Ok(single(f, scene.width, scene.height, spp));
    }
    let regions = lines_as_regions(scene);
    let forms = Forms {
        scaled: |n, tile| scaled_tile(&regions, n, tile),
        shifted: |dx, dy| shifted(&regions, dx, dy),
    };
    sample(
        scene.width,
        scene.height,
        aa,
        max_dimension,
        forms,
        &mut draw,
    )
}

/// Draws a 3D scene anti-aliased by `aa`; `draw` renders one sample scene
/// (the geometry stage and a strategy). Wireframes are 2D scenes: the
/// renderer sends them to [`draw_flat`].
pub fn draw_space(
    scene: &Scene3D,
    aa: &Antialias,
    max_dimension: u32,
    mut draw: impl FnMut(&Scene3D) -> GpuResult<Frame>,
) -> GpuResult<AaFrame> {
    let spp = aa.samples_per_pixel();
    if aa.is_point_sampled() {
        let f = draw(scene)?;
        return Ok(single(f, scene.width, scene.height, spp));
    }
    if let Method::Supersample { n, .. } = aa.method {
        let (w, h) = (scene.width * n, scene.height * n);
        if w.max(h) > SPACE_SUPERSAMPLE_MAX {
            return Err(GpuError::Limit(format!(
                "antialias: {aa} on a {}x{} target needs a {w}x{h} supersample; 3D supersampling stops at {SPACE_SUPERSAMPLE_MAX} px a side (jitter:{n} takes as many samples at the target's size)",
                scene.width, scene.height
            )));
        }
    }
    let forms = Forms {
        scaled: |n, tile| scaled_tile_3d(scene, n, tile),
        shifted: |dx, dy| shifted_3d(scene, dx, dy),
    };
    sample(
        scene.width,
        scene.height,
        aa,
        max_dimension,
        forms,
        &mut draw,
    )
}

/// How a scene of either kind becomes its sample scenes.
struct Forms<A, B> {
    /// The part in a tile of the n-times supersampled image.
    scaled: A,
    /// Moved so that pixel centres sample (dx, dy) from themselves.
    shifted: B,
}

/// The sampling methods, for any kind of scene: draws each sample scene
/// and filters the results into a `width` x `height` image.
fn sample<S, A, B>(
    width: u32,
    height: u32,
    aa: &Antialias,
    max_dimension: u32,
    forms: Forms<A, B>,
    draw: &mut dyn FnMut(&S) -> GpuResult<Frame>,
) -> GpuResult<AaFrame>
where
    A: Fn(u32, [u32; 4]) -> S,
    B: Fn(f64, f64) -> S,
{
    let spp = aa.samples_per_pixel();
    let mut acc = Accumulator::new(width, height);
    let mut out = Cost::default();
    match &aa.method {
        Method::Supersample { n, .. } => {
            let n = *n;
            let weights = grid_weights(&aa.samples(), n);
            for tile in tiles(width * n, height * n, tile_side(n, max_dimension)) {
                let f = draw(&(forms.scaled)(n, tile))?;
                out.add(&f, tile, true);
                let t = Instant::now();
                acc.add_block(&f.image, n, tile, &weights);
                out.resolve_ms += t.elapsed().as_secs_f64() * 1e3;
            }
        }
        Method::Jittered { .. } | Method::Random { .. } | Method::Pattern(_) => {
            for s in aa.samples() {
                let f = draw(&(forms.shifted)(s.dx, s.dy))?;
                out.add(&f, [0, 0, width, height], false);
                let t = Instant::now();
                acc.add_weighted(&f.image, s.weight);
                out.resolve_ms += t.elapsed().as_secs_f64() * 1e3;
            }
        }
        _ => return Err(not_sampling(aa)),
    }
    Ok(out.finish(acc, spp))
}

/// The largest side of a 3D supersampled image: the geometry stage's
/// screen coordinates then stay inside the rasterizers' 2^15 px budget
/// wherever a tile's origin lies.
pub const SPACE_SUPERSAMPLE_MAX: u32 = 16384;

fn not_sampling(aa: &Antialias) -> GpuError {
    GpuError::Limit(format!("antialias: {aa} is not a sampling method"))
}

/// The tile side for factor `n`: a multiple of n, so each pixel's n x n
/// block lies in one tile.
fn tile_side(n: u32, max_dimension: u32) -> u32 {
    let max = max_dimension.min(MAX_TILE).max(n);
    (max / n) * n
}

/// The n x n weights, row-major by sub-pixel.
fn grid_weights(samples: &[Sample], n: u32) -> Vec<f64> {
    debug_assert_eq!(samples.len() as u32, n * n);
    samples.iter().map(|s| s.weight).collect()
}

fn single(f: Frame, width: u32, height: u32, spp: u32) -> AaFrame {
    AaFrame {
        raster_ms: f.total_ms,
        resolve_ms: 0.0,
        passes: 1,
        tiles: 1,
        samples_per_pixel: spp,
        target_bytes: u64::from(width) * u64::from(height) * TARGET_BYTES_PER_PIXEL,
        image: f.image,
    }
}

#[derive(Default)]
struct Cost {
    raster_ms: f64,
    resolve_ms: f64,
    passes: u32,
    tiles: u32,
    target_bytes: u64,
}

impl Cost {
    /// One render of `area` (a tile of a supersample, or the whole target
    /// for a stochastic pass).
    fn add(&mut self, f: &Frame, area: [u32; 4], is_tile: bool) {
        self.raster_ms += f.total_ms;
        self.passes += 1;
        self.tiles += u32::from(is_tile);
        let px = u64::from(area[2] - area[0]) * u64::from(area[3] - area[1]);
        self.target_bytes = self.target_bytes.max(px * TARGET_BYTES_PER_PIXEL);
    }

    fn finish(self, acc: Accumulator, spp: u32) -> AaFrame {
        let t = Instant::now();
        let image = acc.image();
        AaFrame {
            image,
            raster_ms: self.raster_ms,
            resolve_ms: self.resolve_ms + t.elapsed().as_secs_f64() * 1e3,
            passes: self.passes,
            tiles: self.tiles.max(1),
            samples_per_pixel: spp,
            target_bytes: self.target_bytes,
        }
    }
}

/// Weighted sums of RGBA per pixel, in f64.
pub struct Accumulator {
    width: u32,
    height: u32,
    sum: Vec<[f64; 4]>,
}

impl Accumulator {
    pub fn new(width: u32, height: u32) -> Accumulator {
        Accumulator {
            width,
            height,
            sum: vec![[0.0; 4]; (width * height) as usize],
        }
    }

    /// Adds a whole sample image with weight `w`.
    pub fn add_weighted(&mut self, image: &RgbaImage, w: f64) {
        assert_eq!(image.dimensions(), (self.width, self.height));
        for (acc, p) in self.sum.iter_mut().zip(image.pixels()) {
            add(acc, w, p.0);
        }
    }

    /// Adds `image`, the tile `tile` of an n-times supersampled image, each
    /// pixel's n x n block filtered by `weights`.
    pub fn add_block(&mut self, image: &RgbaImage, n: u32, tile: [u32; 4], weights: &[f64]) {
        let (ox, oy) = (tile[0] / n, tile[1] / n);
        let (bw, bh) = ((tile[2] - tile[0]) / n, (tile[3] - tile[1]) / n);
        for by in 0..bh {
            for bx in 0..bw {
                let acc = &mut self.sum[((oy + by) * self.width + ox + bx) as usize];
                for j in 0..n {
                    for i in 0..n {
                        let p = image.get_pixel(bx * n + i, by * n + j);
                        add(acc, weights[(j * n + i) as usize], p.0);
                    }
                }
            }
        }
    }

    /// The filtered values, unquantised (0..=255 per channel).
    pub fn values(&self) -> &[[f64; 4]] {
        &self.sum
    }

    /// Rounded to 8 bits.
    pub fn image(&self) -> RgbaImage {
        let mut img = RgbaImage::new(self.width, self.height);
        for (p, s) in img.pixels_mut().zip(&self.sum) {
            p.0 = s.map(|v| v.round().clamp(0.0, 255.0) as u8);
        }
        img
    }
}

fn add(acc: &mut [f64; 4], w: f64, p: [u8; 4]) {
    for (a, v) in acc.iter_mut().zip(p) {
        *a += w * f64::from(v);
    }
}

/// What draws the sample scenes: a strategy on the renderer, or the oracle.
pub trait Painter {
    /// One 2D frame with `msaa` samples per pixel (1: none).
    fn flat(
        &mut self,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
        msaa: u32,
    ) -> GpuResult<Frame>;
    /// One filled 3D frame.
    fn space(&mut self, scene: &Scene3D, msaa: u32) -> GpuResult<Frame>;
}

/// Why the strategy `info` cannot draw with `aa`, if it cannot.
pub fn refuses(info: &StrategyInfo, aa: &Antialias) -> Option<String> {
    match aa.method {
        Method::Msaa { .. } if !info.draws.msaa => {
            Some("does not multisample (MSAA is the graphics pipeline's)".into())
        }
        Method::Area | Method::AreaConflated if info.runs != Runs::Oracle => {
            Some("area sampling is computed analytically on the host (the cpu strategy)".into())
        }
        _ => None,
    }
}

/// A 2D scene anti-aliased by `aa`, drawn by `painter` (strategy `info`).
pub fn flat(
    info: &StrategyInfo,
    scene: &Scene2D,
    lines_as: Option<LineAlgorithm>,
    aa: &Antialias,
    max_dimension: u32,
    painter: &mut dyn Painter,
) -> GpuResult<AaFrame> {
    if let Some(reason) = refuses(info, aa) {
        return Err(GpuError::Unsupported {
            strategy: info.name,
            reason: format!("antialias {aa}: {reason}"),
        });
    }
    if scene.shapes.iter().any(|s| matches!(s, Shape::Circle(_))) {
        return Err(GpuError::Unsupported {
            strategy: info.name,
            reason: format!(
                "antialias {aa}: circles are drawn by pixel algorithms, which have no region to sample"
            ),
        });
    }
    match aa.method {
        Method::Msaa { samples } => {
            let f = painter.flat(scene, lines_as, samples)?;
            let mut a = single(f, scene.width, scene.height, samples);
            a.target_bytes += u64::from(scene.width)
                * u64::from(scene.height)
                * u64::from(samples)
                * MSAA_BYTES_PER_SAMPLE;
            Ok(a)
        }
        Method::Area | Method::AreaConflated => {
            let t = Instant::now();
            let image = super::area::render(scene, aa.method == Method::AreaConflated);
            Ok(AaFrame {
                image,
                raster_ms: t.elapsed().as_secs_f64() * 1e3,
                resolve_ms: 0.0,
                passes: 1,
                tiles: 1,
                samples_per_pixel: 1,
                target_bytes: 0,
            })
        }
        _ => draw_flat(scene, aa, max_dimension, |s| {
            painter.flat(
                s,
                if aa.is_point_sampled() {
                    lines_as
                } else {
                    None
                },
                1,
            )
        }),
    }
}

/// Bytes per sample an MSAA frame adds to the target: multisampled colour
/// (4) and depth/stencil (8), which `gpu::multisample` allocates (no ids).
pub const MSAA_BYTES_PER_SAMPLE: u64 = crate::gpu::multisample::BYTES_PER_SAMPLE;

/// A 3D scene anti-aliased by `aa`. Wireframes are drawn as their 2D
/// lines, anti-aliased as 2D scenes are.
pub fn space(
    info: &StrategyInfo,
    scene: &Scene3D,
    aa: &Antialias,
    max_dimension: u32,
    painter: &mut dyn Painter,
) -> GpuResult<AaFrame> {
    if let Some(algorithm) = scene.wireframe {
        let lines = crate::geom::stage::wireframe(scene, algorithm);
        return flat(info, &lines, None, aa, max_dimension, painter);
    }
    if let Some(reason) = refuses(info, aa) {
        return Err(GpuError::Unsupported {
            strategy: info.name,
            reason: format!("antialias {aa}: {reason}"),
        });
    }
    match aa.method {
        Method::Msaa { samples } => {
            let f = painter.space(scene, samples)?;
            let mut a = single(f, scene.width, scene.height, samples);
            a.target_bytes += u64::from(scene.width)
                * u64::from(scene.height)
                * u64::from(samples)
                * MSAA_BYTES_PER_SAMPLE;
            Ok(a)
        }
        Method::Area => {
            let t = Instant::now();
            let (image, _) = super::area3d::render(scene);
            Ok(AaFrame {
                image,
                raster_ms: t.elapsed().as_secs_f64() * 1e3,
                resolve_ms: 0.0,
                passes: 1,
                tiles: 1,
                samples_per_pixel: 1,
                target_bytes: 0,
            })
        }
        Method::AreaConflated => Err(GpuError::Unsupported {
            strategy: info.name,
            reason: format!(
                "antialias {aa}: conflation is a 2D compositing artifact; 3D area sampling resolves visibility (use area)"
            ),
        }),
        _ => draw_space(scene, aa, max_dimension, |s| painter.space(s, 1)),
    }
}

/// The oracle as a painter: no device.
pub struct Oracle {
    pub variant: crate::render::Variant,
}

impl Painter for Oracle {
    fn flat(
        &mut self,
        scene: &Scene2D,
        lines_as: Option<LineAlgorithm>,
        _msaa: u32,
    ) -> GpuResult<Frame> {
        Ok(crate::render::cpu_frame(scene, lines_as))
    }

    fn space(&mut self, scene: &Scene3D, _msaa: u32) -> GpuResult<Frame> {
        Ok(crate::render::cpu_mesh(scene, self.variant).frame)
    }
}

/// The oracle's anti-aliased 2D image, without a device.
pub fn cpu_flat(
    scene: &Scene2D,
    lines_as: Option<LineAlgorithm>,
    aa: &Antialias,
) -> GpuResult<AaFrame> {
    let info = crate::raster::cpu::REGISTRATION.info;
    let mut o = Oracle {
        variant: crate::render::Variant::Specialised,
    };
    flat(&info, scene, lines_as, aa, u32::MAX, &mut o)
}

/// The oracle's anti-aliased 3D image, without a device.
pub fn cpu_space(
    scene: &Scene3D,
    variant: crate::render::Variant,
    aa: &Antialias,
) -> GpuResult<AaFrame> {
    let info = crate::raster::cpu::REGISTRATION.info;
    space(&info, scene, aa, u32::MAX, &mut Oracle { variant })
}
