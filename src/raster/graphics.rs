//! The graphics strategy: the ordinary Vulkan pipeline, dynamic rendering.
//!
//! Lines use VK_EXT_line_rasterization's Bresenham mode. Triangles are drawn
//! as they are. Other polygons are filled exactly with the stencil buffer: a
//! triangle fan from the first vertex inverts the stencil (even-odd) or
//! increments/decrements it by facing (non-zero), then a cover quad writes
//! colour where the stencil is non-zero and resets it. Under the top-left
//! rule every sample is decided consistently, so fan parity and winding equal
//! the polygon's at every pixel centre, ties included.
//!
//! Under MSAA (`Context::msaa` > 1) the same draws go to the target's
//! multisampled colour and depth/stencil (`gpu::multisample`) with
//! pipelines of that sample count, made on first use. Stencil is kept per
//! sample, so the fan's parity or winding and the cover's test hold at
//! every sample as they do at every pixel centre at 1x; the resolve
//! averages each pixel's samples into the target. Bresenham lines stay
//! lines: Vulkan lets them treat every sample as at the pixel centre, so
//! they cover all samples of the very pixels they cover at 1x (lavapipe
//! does; `tests/msaa.rs`), and MSAA leaves them aliased.

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::graphics_mesh::GraphicsMesh;
use super::strategy::{
    Context, Drawn, Draws, Job, Lines, RasterStrategy, Registration, Runs, StrategyInfo, TargetUse,
};
use super::PassTime;
use crate::constants::{FIXED_ONE, NO_TRIANGLE};
use crate::gpu::image::Image;
use crate::gpu::multisample;
use crate::gpu::pipeline::{self, GraphicsDesc, Pipeline, StencilMode};
use crate::gpu::resident::Resident;
use crate::gpu::shader::spirv;
use crate::gpu::sync::{barrier, image_barrier, Access};
use crate::gpu::target::Target;
use crate::gpu::{buffer::Buffer, Gpu, GpuError, GpuResult};
use crate::scene::{FillRule, Scene2D, Shape};

/// The ordinary Vulkan pipeline: Bresenham lines (VK_EXT_line_rasterization),
/// stencil-filled polygons, 3D with a depth attachment.
pub const REGISTRATION: Registration = Registration {
    info: StrategyInfo {
        name: "graphics",
        about: "the Vulkan graphics pipeline: Bresenham lines, stencil-filled polygons, 3D with a D32 reversed-Z depth buffer",
        draws: Draws {
            lines: Lines::BresenhamOnly,
            polygons: true,
            meshes: true,
            msaa: true,
            rays: false,
            circles: false,
        },
        runs: Runs::Device,
    },
    make: |gpu| {
        Ok(Box::new(GraphicsStrategy {
            flat: GraphicsRaster::new(gpu)?,
            mesh: GraphicsMesh::default(),
        }))
    },
};

struct GraphicsStrategy {
    flat: GraphicsRaster,
    mesh: GraphicsMesh,
}

impl RasterStrategy for GraphicsStrategy {
    fn draw(&mut self, cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        Ok(Drawn::Target(match job {
            Job::Flat { scene, .. } => self.flat.render(cx, scene)?,
            Job::Mesh(m) => self.mesh.render(cx, m)?,
        }))
    }

    fn takes_device_geometry(&self) -> bool {
        true
    }

    fn destroy(self: Box<Self>, gpu: &Gpu) {
        self.mesh.destroy(gpu);
        self.flat.destroy(gpu);
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Vertex {
    pos: [i32; 2],
    color: [u8; 4],
}
const _: () = assert!(std::mem::size_of::<Vertex>() == 12);

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct Push {
    center_fixed: [f32; 2],
    inv_half_fixed: f32,
    pad: f32,
}
const _: () = assert!(std::mem::size_of::<Push>() == 16);

/// A run of vertices drawn with one pipeline.
#[derive(Clone, Copy, Debug)]
enum Draw {
    Triangles {
        first: u32,
        count: u32,
    },
    Lines {
        first: u32,
        count: u32,
    },
    Polygon {
        rule: FillRule,
        fan_first: u32,
        fan_count: u32,
        cover_first: u32,
    },
}

/// The 2D pipelines for one sample count.
struct Pipelines {
    triangles: Pipeline,
    lines: Pipeline,
    invert: Pipeline,
    winding: Pipeline,
    cover: Pipeline,
}

impl Pipelines {
    fn new(gpu: &Gpu, samples: vk::SampleCountFlags) -> GpuResult<Pipelines> {
        let vert = spirv("raster2d.vert")?;
        let frag = spirv("raster2d.frag")?;
        let make = |topology, stencil| {
            pipeline::graphics(
                gpu,
                &GraphicsDesc {
                    vert: &vert,
                    frag: &frag,
                    topology,
                    attributes: &[
                        (vk::Format::R32G32_SINT, 0),
                        (vk::Format::R8G8B8A8_UNORM, 8),
                    ],
                    stride: 12,
                    stencil,
                    bindings: &[],
                    depth_test: false,
                    write_ids: false,
                    cull_back: false,
                    push_size: std::mem::size_of::<Push>() as u32,
                    samples,
                },
            )
        };
        let tri = vk::PrimitiveTopology::TRIANGLE_LIST;
        let mut made = Vec::new();
        for (topology, stencil) in [
            (tri, StencilMode::Off),
            (vk::PrimitiveTopology::LINE_LIST, StencilMode::Off),
            (tri, StencilMode::Invert),
            (tri, StencilMode::Winding),
            (tri, StencilMode::Cover),
        ] {
            match make(topology, stencil) {
                Ok(p) => made.push(p),
                Err(e) => {
                    made.into_iter().for_each(|p| p.destroy(gpu));
                    return Err(e);
                }
            }
        }
        let mut it = made.into_iter();
        let mut next = || it.next().expect("five pipelines");
        Ok(Pipelines {
            triangles: next(),
            lines: next(),
            invert: next(),
            winding: next(),
            cover: next(),
        })
    }

    fn destroy(self, gpu: &Gpu) {
        for p in [
            self.triangles,
            self.lines,
            self.invert,
            self.winding,
            self.cover,
        ] {
            p.destroy(gpu);
        }
    }
}

pub struct GraphicsRaster {
    vertices: Resident,
    /// By sample count: 1 made with the strategy, MSAA counts on first use.
    pipelines: Vec<(u32, Pipelines)>,
}

impl GraphicsRaster {
    pub fn new(gpu: &Gpu) -> GpuResult<GraphicsRaster> {
        Ok(GraphicsRaster {
            vertices: Resident::new("graphics vertices", vk::BufferUsageFlags::VERTEX_BUFFER),
            pipelines: vec![(1, Pipelines::new(gpu, vk::SampleCountFlags::TYPE_1)?)],
        })
    }

    pub fn destroy(self, gpu: &Gpu) {
        self.vertices.destroy(gpu);
        for (_, p) in self.pipelines {
            p.destroy(gpu);
        }
    }

    /// The pipelines for `samples` per pixel, made on first use.
    fn pipelines(&mut self, gpu: &Gpu, samples: u32) -> GpuResult<usize> {
        if let Some(i) = self.pipelines.iter().position(|(n, _)| *n == samples) {
            return Ok(i);
        }
        let flag = multisample::check(gpu, samples)?;
        self.pipelines.push((samples, Pipelines::new(gpu, flag)?));
        Ok(self.pipelines.len() - 1)
    }

    /// Draws `scene` into the context's target (which matches its size).
    pub fn render(&mut self, cx: &mut Context, scene: &Scene2D) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let pipelines = self.pipelines(gpu, cx.msaa)?;
        let attachments = Attachments::of(cx.target, cx.msaa, false)?;
        let (vertices, draws) = build(scene);
        let push = viewport_push(
            gpu,
            scene.width,
            scene.height,
            vertices.iter().map(|v| v.pos),
        )?;
        cx.hold(&mut self.vertices, bytemuck::cast_slice(&vertices))?;
        let pipelines = &self.pipelines[pipelines].1;
        let vbuf = self.vertices.buffer();
        cx.submit(|cmd, timer| {
            timer.reset(gpu, cmd);
            timer.mark(gpu, cmd, "start")?;
            record(
                gpu,
                cmd,
                &attachments,
                pipelines,
                scene,
                vbuf,
                &draws,
                &push,
            );
            timer.mark(gpu, cmd, "draw")?;
            Ok(TargetUse {
                color: Access::COLOR_ATTACHMENT,
                ids: None,
            })
        })?;
        cx.timer.passes(gpu)
    }
}

/// Records the draws of one 2D frame with `pipes`.
#[allow(clippy::too_many_arguments)]
fn record(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    attachments: &Attachments,
    pipes: &Pipelines,
    scene: &Scene2D,
    vbuf: &Buffer,
    draws: &[Draw],
    push: &(Push, vk::Viewport),
) {
    let d = &gpu.device;
    let [r, g, b] = scene.background;
    begin_rendering(
        gpu,
        cmd,
        attachments,
        [r, g, b, 255],
        push.1,
        scene.clip_rect(),
    );
    let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    // SAFETY: recording state; attachments are in the layouts named above;
    // every draw stays inside the vertex buffer built with `draws`.
    unsafe {
        d.cmd_bind_vertex_buffers(cmd, 0, &[vbuf.raw], &[0]);
        let mut bound: Option<vk::Pipeline> = None;
        let mut use_pipeline = |p: &Pipeline| {
            if bound != Some(p.raw) {
                p.bind(gpu, cmd, None);
                p.push(gpu, cmd, stages, &push.0);
                bound = Some(p.raw);
            }
        };
        for draw in draws {
            match *draw {
                Draw::Triangles { first, count } => {
                    use_pipeline(&pipes.triangles);
                    d.cmd_draw(cmd, count, 1, first, 0);
                }
                Draw::Lines { first, count } => {
                    use_pipeline(&pipes.lines);
                    d.cmd_draw(cmd, count, 1, first, 0);
                }
                Draw::Polygon {
                    rule,
                    fan_first,
                    fan_count,
                    cover_first,
                } => {
                    use_pipeline(match rule {
                        FillRule::EvenOdd => &pipes.invert,
                        FillRule::NonZero => &pipes.winding,
                    });
                    d.cmd_draw(cmd, fan_count, 1, fan_first, 0);
                    use_pipeline(&pipes.cover);
                    d.cmd_draw(cmd, 6, 1, cover_first, 0);
                }
            }
        }
        d.cmd_end_rendering(cmd);
    }
}

/// The images one frame renders into: the target's own, or (MSAA) its
/// multisampled colour and depth/stencil, the colour resolved into the
/// target's as rendering ends.
pub(super) struct Attachments<'a> {
    color: &'a Image,
    depth: &'a Image,
    ids: Option<&'a Image>,
    /// Under MSAA: the target's colour image, resolved into.
    resolve: Option<&'a Image>,
    /// Store the depth for later passes (transparent layers test against
    /// it); otherwise it is discarded.
    pub(super) keep_depth: bool,
}

impl<'a> Attachments<'a> {
    /// The attachments of a frame with `samples` per pixel, writing the id
    /// image when `ids` (never under MSAA: see `gpu::multisample`). The
    /// renderer makes the multisampled images before it asks for MSAA.
    pub(super) fn of(target: &'a Target, samples: u32, ids: bool) -> GpuResult<Attachments<'a>> {
        if samples <= 1 {
            return Ok(Attachments {
                color: &target.color,
                depth: &target.depth,
                ids: ids.then_some(&target.ids),
                resolve: None,
                keep_depth: false,
            });
        }
        let refuse = |reason: String| GpuError::Unsupported {
            strategy: REGISTRATION.info.name,
            reason,
        };
        if ids {
            return Err(refuse(format!("writes no ids under {samples}x MSAA")));
        }
        let m = target
            .multisampled()
            .filter(|m| m.samples == samples)
            .ok_or_else(|| {
                refuse(format!(
                    "was asked for {samples}x MSAA before the target's multisampled images were made (Target::ensure_multisampled)"
                ))
            })?;
        Ok(Attachments {
            color: &m.color,
            depth: &m.depth,
            ids: None,
            resolve: Some(&target.color),
            keep_depth: false,
        })
    }
}

/// Makes the attachments ready, clears colour to `background`, depth to 0
/// (reversed Z) and any id attachment to NO_TRIANGLE, and begins dynamic
/// rendering with `viewport` and the scissor `clip` ([x0, y0, x1, y1) in
/// pixels). The caller ends rendering, which under MSAA resolves the
/// colour (the average of each pixel's samples).
pub(super) fn begin_rendering(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    attachments: &Attachments,
    background: [u8; 4],
    viewport: vk::Viewport,
    clip: [u32; 4],
) {
    let d = &gpu.device;
    let Attachments {
        color,
        depth,
        ids,
        resolve,
        keep_depth,
    } = *attachments;
    let ds_aspect = vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL;
    let to_attachment = |image: &Image| {
        image_barrier(
            image.raw,
            vk::ImageAspectFlags::COLOR,
            Access::NONE,
            Access::COLOR_ATTACHMENT,
        )
    };
    let mut barriers = vec![
        to_attachment(color),
        image_barrier(
            depth.raw,
            ds_aspect,
            Access::NONE,
            Access::DEPTH_STENCIL_ATTACHMENT,
        ),
    ];
    barriers.extend(ids.map(to_attachment));
    barriers.extend(resolve.map(to_attachment));
    barrier(d, cmd, &[], &barriers);
    let clear = vk::ClearColorValue {
        float32: background.map(|c| f32::from(c) / 255.0),
    };
    let layout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
    let attachment = |image: &Image, clear: vk::ClearColorValue| {
        vk::RenderingAttachmentInfo::default()
            .image_view(image.view)
            .image_layout(layout)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: clear })
    };
    let mut color_attachments = vec![match resolve {
        // Averaged into the target; the samples themselves are not kept.
        Some(into) => attachment(color, clear)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(into.view)
            .resolve_image_layout(layout),
        None => attachment(color, clear),
    }];
    if let Some(id_image) = ids {
        color_attachments.push(attachment(
            id_image,
            vk::ClearColorValue {
                uint32: [NO_TRIANGLE; 4],
            },
        ));
    }
    let depth = vk::RenderingAttachmentInfo::default()
        .image_view(depth.view)
        .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(if keep_depth {
            vk::AttachmentStoreOp::STORE
        } else {
            vk::AttachmentStoreOp::DONT_CARE
        })
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 0.0,
                stencil: 0,
            },
        });
    let area = vk::Rect2D {
        offset: vk::Offset2D { x: 0, y: 0 },
        extent: color.extent,
    };
    let info = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&color_attachments)
        .depth_attachment(&depth)
        .stencil_attachment(&depth);
    // SAFETY: recording state; the attachments are in the layouts named
    // in `info`, made so by the barrier above.
    unsafe {
        d.cmd_begin_rendering(cmd, &info);
        d.cmd_set_viewport(cmd, 0, &[viewport]);
        let scissor = vk::Rect2D {
            offset: vk::Offset2D {
                x: clip[0] as i32,
                y: clip[1] as i32,
            },
            extent: vk::Extent2D {
                width: clip[2] - clip[0],
                height: clip[3] - clip[1],
            },
        };
        d.cmd_set_scissor(cmd, 0, &[scissor]);
    }
}

fn rgba([r, g, b]: [u8; 3]) -> [u8; 4] {
    [r, g, b, 255]
}

/// Vertices and draws in scene order; consecutive triangles (and lines) share
/// one draw, which the pipeline still rasterizes in primitive order.
fn build(scene: &Scene2D) -> (Vec<Vertex>, Vec<Draw>) {
    let (w, h) = (
        scene.width as i32 * FIXED_ONE,
        scene.height as i32 * FIXED_ONE,
    );
    let mut vertices: Vec<Vertex> = Vec::new();
    let mut draws: Vec<Draw> = Vec::new();
    let half = FIXED_ONE / 2;
    for shape in &scene.shapes {
        let first = vertices.len() as u32;
        match shape {
            Shape::Line(line) => {
                let color = rgba(line.color);
                for p in [line.from, line.to] {
                    vertices.push(Vertex {
                        pos: [p[0] * FIXED_ONE + half, p[1] * FIXED_ONE + half],
                        color,
                    });
                }
                match draws.last_mut() {
                    Some(Draw::Lines { count, .. }) => *count += 2,
                    _ => draws.push(Draw::Lines { first, count: 2 }),
                }
            }
            Shape::Polygon(poly) if poly.points.len() == 3 => {
                let color = rgba(poly.color);
                vertices.extend(poly.points.iter().map(|&pos| Vertex { pos, color }));
                match draws.last_mut() {
                    Some(Draw::Triangles { count, .. }) => *count += 3,
                    _ => draws.push(Draw::Triangles { first, count: 3 }),
                }
            }
            Shape::Polygon(poly) if poly.points.len() > 3 => {
                let xs = poly.points.iter().map(|p| p[0]);
                let ys = poly.points.iter().map(|p| p[1]);
                // Cover quad: the bounding box grown by a pixel, cut to the target.
                let x0 = (xs.clone().min().unwrap() - FIXED_ONE).max(0);
                let x1 = (xs.max().unwrap() + FIXED_ONE).min(w);
                let y0 = (ys.clone().min().unwrap() - FIXED_ONE).max(0);
                let y1 = (ys.max().unwrap() + FIXED_ONE).min(h);
                if x0 >= x1 || y0 >= y1 {
                    continue; // wholly outside the target: nothing to draw
                }
                let color = rgba(poly.color);
                let p0 = poly.points[0];
                for pair in poly.points[1..].windows(2) {
                    for pos in [p0, pair[0], pair[1]] {
                        vertices.push(Vertex { pos, color });
                    }
                }
                let cover_first = vertices.len() as u32;
                for pos in [[x0, y0], [x1, y0], [x1, y1], [x0, y0], [x1, y1], [x0, y1]] {
                    vertices.push(Vertex { pos, color });
                }
                draws.push(Draw::Polygon {
                    rule: poly.rule,
                    fan_first: first,
                    fan_count: cover_first - first,
                    cover_first,
                });
            }
            Shape::Polygon(_) => {} // fewer than 3 points: rejected by the loader
            // refused by `Draws::refuses` (circles: false) before a frame
            Shape::Circle(_) => {}
        }
    }
    (vertices, draws)
}

/// Picks a power-of-two viewport, centred on an integer pixel, that contains
/// every vertex, so NDC -> framebuffer is exact and nothing is clipped
/// geometrically (the scissor does the clipping).
pub(super) fn viewport_push(
    gpu: &Gpu,
    width: u32,
    height: u32,
    positions: impl Iterator<Item = [i32; 2]>,
) -> GpuResult<(Push, vk::Viewport)> {
    let max_dim = gpu.info.max_viewport_dimensions[0].min(gpu.info.max_viewport_dimensions[1]);
    let size = 1i64 << (31 - max_dim.max(1).leading_zeros()); // largest power of two <= max_dim
    let half = size / 2;
    let one = i64::from(FIXED_ONE);
    // the target's pixel centres, then every vertex
    let mut lo = [0i64, 0];
    let mut hi = [i64::from(width) * one - 1, i64::from(height) * one - 1];
    for pos in positions {
        for a in 0..2 {
            lo[a] = lo[a].min(i64::from(pos[a]));
            hi[a] = hi[a].max(i64::from(pos[a]));
        }
    }
    let mut center = [0i64; 2];
    for a in 0..2 {
        center[a] = (lo[a] + hi[a] + one).div_euclid(2 * one);
        let (min, max) = (center[a] - half, center[a] + half);
        if lo[a] < min * one || hi[a] >= max * one {
            return Err(GpuError::Limit(format!(
                "shape coordinates: the graphics path needs every vertex and the target inside one {size}-pixel viewport (the device's maxViewportDimensions) to rasterize exactly, and this scene spans more"
            )));
        }
        let bounds = gpu.info.viewport_bounds_range;
        if (min as f32) < bounds[0] || (max as f32) > bounds[1] {
            return Err(GpuError::Limit(format!(
                "shape coordinates: the scene's viewport [{min}, {max}) leaves the device's viewportBoundsRange"
            )));
        }
    }
    let push = Push {
        center_fixed: [(center[0] * one) as f32, (center[1] * one) as f32],
        inv_half_fixed: 1.0 / (half * one) as f32,
        pad: 0.0,
    };
    let viewport = vk::Viewport {
        x: (center[0] - half) as f32,
        y: (center[1] - half) as f32,
        width: size as f32,
        height: size as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    Ok((push, viewport))
}
