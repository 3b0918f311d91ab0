//! The graphics strategy for 3D scenes: the ordinary pipeline with a depth
//! attachment (reversed Z: GREATER, cleared to 0) and a second colour
//! attachment that records each pixel's visible triangle.
//!
//! Vertices arrive already projected and snapped by the geometry stage; the
//! vertex shader maps them through the same exact power-of-two viewport as
//! the 2D path, with w = 1, so the rasterizer's coverage equals the compute
//! path's. Hardware culling stays off: culling is the geometry stage's job,
//! so both paths drop the same triangles.
//!
//! Under MSAA depth is tested per sample and each pixel is shaded once, at
//! its centre; the visible-triangle ids are not written (the fragment
//! shader is compiled with `NO_IDS`; see `gpu::multisample` for why).

use std::collections::HashMap;

use ash::vk;

use super::geometry::DRAW_INDIRECT_OFFSET;
use super::graphics::{begin_rendering, viewport_push, Attachments, Push};
use super::mesh::{vertices, GpuVertex};
use super::peel::{transparent_split, Finder, Peel, PeelPush};
use super::strategy::{Context, MeshJob, TargetUse};
use super::textures::TextureBuffers;
use super::PassTime;
use crate::gpu::descriptors::{FramePool, Resource};
use crate::gpu::multisample;
use crate::gpu::pipeline::{self, GraphicsDesc, Pipeline, StencilMode};
use crate::gpu::resident::Resident;
use crate::gpu::shader::ShaderCompiler;
use crate::gpu::sync::Access;
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::scene::snap;
use crate::scene::space::ShadingModel;
use crate::shade::{pack, Effects};

/// The length of a shadow buffer describing no light.
fn pack_none_len() -> usize {
    crate::shadow::pack::none().len()
}

/// `GpuVertex` as vertex attributes: pos, world, normal, face.
const ATTRIBUTES: [(vk::Format, u32); 4] = [
    (vk::Format::R32G32B32A32_SFLOAT, 0),
    (vk::Format::R32G32B32A32_SFLOAT, 16),
    (vk::Format::R32G32B32A32_SFLOAT, 32),
    (vk::Format::R32G32B32A32_SFLOAT, 48),
];

/// How many of [`ATTRIBUTES`] a variant's vertex shader reads: one that
/// lights per vertex with no light at all (ambient only) never reads the
/// normals, and declaring them would be a validation warning.
fn vertex_inputs(effects: Effects) -> usize {
    let lit = !effects.specialised || effects.directional || effects.point || effects.spot;
    if lit || effects.model == ShadingModel::Phong {
        4
    } else {
        2
    }
}

/// What the draw reads: a vertex buffer and its vertex count, or the GPU
/// geometry stage's vertices and the header holding its draw command.
#[derive(Clone, Copy)]
enum Draw {
    Direct(vk::Buffer, u32),
    Indirect(vk::Buffer, vk::Buffer),
}

pub struct GraphicsMesh {
    /// By shader variant and samples per pixel, made on first use.
    variants: HashMap<(Effects, u32), Pipeline>,
    /// Vertices, lights, materials: resident while the scene is unchanged.
    inputs: [Resident; 3],
    textures: TextureBuffers,
    /// The shadow maps and their lookup data (`shadow::pack`).
    shadows: Resident,
    /// The vertices again, as a storage buffer for the shadow test, while
    /// some light casts shadows (a stand-in word otherwise).
    soup: Resident,
    pool: FramePool,
    /// The transparent layers, for scenes that have them.
    peel: Peel,
}

impl Default for GraphicsMesh {
    fn default() -> GraphicsMesh {
        let sb = vk::BufferUsageFlags::STORAGE_BUFFER;
        GraphicsMesh {
            variants: HashMap::new(),
            inputs: [
                // Also a storage buffer: a fragment shader that samples
                // textures reads its triangle's vertices.
                Resident::new(
                    "mesh vertex buffer",
                    vk::BufferUsageFlags::VERTEX_BUFFER | sb,
                ),
                Resident::per_frame("mesh lights", sb),
                Resident::new("mesh materials", sb),
            ],
            textures: TextureBuffers::default(),
            shadows: Resident::per_frame("mesh shadows", sb),
            soup: Resident::new("mesh soup for shadows", sb),
            pool: FramePool::default(),
            peel: Peel::default(),
        }
    }
}

impl GraphicsMesh {
    pub fn destroy(self, gpu: &Gpu) {
        for r in self.inputs {
            r.destroy(gpu);
        }
        self.textures.destroy(gpu);
        self.shadows.destroy(gpu);
        self.soup.destroy(gpu);
        self.pool.destroy(gpu);
        self.peel.destroy(gpu);
        for (_, p) in self.variants {
            p.destroy(gpu);
        }
    }

    fn variant(
        &mut self,
        gpu: &Gpu,
        compiler: &mut ShaderCompiler,
        effects: Effects,
        samples: u32,
    ) -> GpuResult<&Pipeline> {
        let key = (effects, samples);
        if let std::collections::hash_map::Entry::Vacant(slot) = self.variants.entry(key) {
            // Under MSAA no ids are written (see `gpu::multisample`): the
            // fragment shader is compiled without its id output.
            let write_ids = samples <= 1;
            let samples = match samples {
                0 | 1 => vk::SampleCountFlags::TYPE_1,
                n => multisample::check(gpu, n)?,
            };
            let vert = effects.spirv(compiler, "mesh.vert")?;
            let no_ids: &[(&str, Option<&str>)] = if write_ids { &[] } else { &[("NO_IDS", None)] };
            let frag = effects.spirv_with(compiler, "mesh.frag", no_ids)?;
            let sb = vk::DescriptorType::STORAGE_BUFFER;
            // Lights, materials; the vertices again and the shadow maps, for
            // the shadow test (`shadow.glsl`) and texture coordinates; the
            // texture table and texels when the variant samples textures.
            let bindings: &[vk::DescriptorType] = if effects.samples_textures() {
                &[sb; 6]
            } else {
                &[sb; 4]
            };
            let p = pipeline::graphics(
                gpu,
                &GraphicsDesc {
                    vert: &vert,
                    frag: &frag,
                    topology: vk::PrimitiveTopology::TRIANGLE_LIST,
                    attributes: &ATTRIBUTES[..vertex_inputs(effects)],
                    stride: std::mem::size_of::<GpuVertex>() as u32,
                    stencil: StencilMode::Off,
                    bindings,
                    depth_test: true,
                    write_ids,
                    cull_back: false,
                    push_size: std::mem::size_of::<Push>() as u32,
                    samples,
                },
            )?;
            slot.insert(p);
        }
        Ok(&self.variants[&key])
    }

    /// Draws the job's geometry-stage triangles with its variant.
    pub fn render(&mut self, cx: &mut Context, job: &MeshJob) -> GpuResult<Vec<PassTime>> {
        let gpu = cx.gpu;
        let MeshJob {
            scene,
            triangles,
            device_geometry,
            effects,
            ids,
        } = *job;
        // Transparent triangles (a partitioned suffix of the host stage's
        // output) are peeled after the opaque ones are drawn.
        let split = transparent_split(scene, triangles);
        if effects.transparency() && (device_geometry.is_some() || cx.msaa > 1) {
            return Err(GpuError::Unsupported {
                strategy: super::graphics::REGISTRATION.info.name,
                reason:
                    "draws transparent layers only from the host geometry stage and without MSAA"
                        .into(),
            });
        }
        self.variant(gpu, cx.compiler, effects, cx.msaa)?;
        // Without MSAA the pipeline always writes ids (the renderer reads
        // them back only when the job asks); under MSAA it writes none.
        let write_ids = cx.msaa <= 1;
        let mut attachments = Attachments::of(cx.target, cx.msaa, write_ids)?;
        attachments.keep_depth = split.is_some();
        let [vbuf, lbuf, mbuf] = &mut self.inputs;
        // The vertex buffer: the CPU stage's triangles, uploaded while they
        // change, or the GPU stage's output where it lies, drawn with the
        // count that stage wrote (vkCmdDrawIndirect).
        // The shadow test reads the soup only while the buffer describes
        // some light (`pack::none` is one word of zeros).
        let shadowed = cx.shadows.len() > pack_none_len();
        let (push, viewport, draw) = match device_geometry {
            None => {
                let verts = vertices(triangles);
                let soup: &[u8] = if shadowed {
                    bytemuck::cast_slice(&verts)
                } else {
                    &[0; 16]
                };
                cx.hold(&mut self.soup, soup)?;
                let (push, viewport) = viewport_push(
                    gpu,
                    scene.width,
                    scene.height,
                    triangles.iter().flat_map(|t| t.v.iter().map(|v| v.fixed)),
                )?;
                cx.hold(vbuf, bytemuck::cast_slice(&verts))?;
                let opaque = 3 * split.unwrap_or(triangles.len()) as u32;
                (push, viewport, Draw::Direct(vbuf.buffer().raw, opaque))
            }
            Some(g) => {
                // Clipped vertices lie in the scene's viewport (a fixed-point
                // step of rounding aside), so its corners bound them.
                let vp = scene.viewport;
                let corners = [
                    [snap(vp.x) - 2, snap(vp.y) - 2],
                    [snap(vp.x + vp.width) + 2, snap(vp.y + vp.height) + 2],
                ];
                let (push, viewport) =
                    viewport_push(gpu, scene.width, scene.height, corners.into_iter())?;
                (
                    push,
                    viewport,
                    Draw::Indirect(g.vertices().raw, g.header().raw),
                )
            }
        };
        let lights = pack::lights(scene);
        let materials = pack::materials(scene);
        cx.hold(lbuf, &lights)?;
        cx.hold(mbuf, bytemuck::cast_slice(&materials))?;
        let textures = effects.samples_textures();
        // Whether some material in use has a texture (the all-effects
        // variant samples textures on any scene).
        let textured = Effects::of(scene).textures;
        if textures {
            if textured && device_geometry.is_some() {
                return Err(crate::gpu::GpuError::Unsupported {
                    strategy: "graphics",
                    reason: "samples no textures on the GPU geometry stage's output (it carries no texture coordinates)".into(),
                });
            }
            self.textures.hold(cx, scene)?;
        }
        if let Some(split) = split {
            self.peel.prepare(
                cx,
                scene,
                triangles,
                split,
                effects,
                scene.height,
                Finder::Graphics,
                [lbuf.buffer(), mbuf.buffer()],
            )?;
            cx.timer.ensure_capacity(gpu, 4)?;
        }
        let peel = split.map(|_| &self.peel);
        let peel_push = {
            let mut words: [u32; 4] = bytemuck::cast(push);
            words[3] = scene.width;
            bytemuck::cast::<[u32; 4], PeelPush>(words)
        };
        let shadows = cx.shadows;
        cx.hold(&mut self.shadows, shadows)?;
        let soup = match device_geometry {
            Some(g) if shadowed => g.vertices(),
            Some(_) => {
                cx.hold(&mut self.soup, &[0; 16])?;
                self.soup.buffer()
            }
            None => self.soup.buffer(),
        };
        let pipe = &self.variants[&(effects, cx.msaa)];
        let pool = self.pool.begin(gpu, 1)?;
        {
            // The vertices: the shader reads them for a textured material
            // or the shadow test; otherwise the soup's stand-in fills the
            // binding, so a large plain scene needs no vertex binding in range.
            let verts = if textures && textured {
                vbuf.buffer()
            } else {
                soup
            };
            let mut resources = vec![
                Resource::Buffer(lbuf.buffer()),
                Resource::Buffer(mbuf.buffer()),
                Resource::Buffer(verts),
                Resource::Buffer(self.shadows.buffer()),
            ];
            if textures {
                let [info, texels] = self.textures.buffers();
                resources.extend([Resource::Buffer(info), Resource::Buffer(texels)]);
            }
            let set = pool.set(gpu, pipe.set_layout, &resources)?;
            let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
            let target = cx.target;
            cx.submit(|cmd, timer| {
                timer.reset(gpu, cmd);
                timer.mark(gpu, cmd, "start")?;
                let whole = [0, 0, scene.width, scene.height];
                begin_rendering(gpu, cmd, &attachments, scene.background, viewport, whole);
                pipe.bind(gpu, cmd, Some(set));
                pipe.push(gpu, cmd, stages, &push);
                // SAFETY: recording inside the rendering begun above; the
                // draw reads exactly the vertices in the bound buffer (the
                // GPU stage's count never exceeds its buffer's capacity).
                unsafe {
                    match draw {
                        Draw::Direct(buffer, count) => {
                            gpu.device.cmd_bind_vertex_buffers(cmd, 0, &[buffer], &[0]);
                            gpu.device.cmd_draw(cmd, count, 1, 0, 0);
                        }
                        Draw::Indirect(buffer, header) => {
                            gpu.device.cmd_bind_vertex_buffers(cmd, 0, &[buffer], &[0]);
                            gpu.device.cmd_draw_indirect(
                                cmd,
                                header,
                                DRAW_INDIRECT_OFFSET,
                                1,
                                std::mem::size_of::<vk::DrawIndirectCommand>() as u32,
                            );
                        }
                    }
                    gpu.device.cmd_end_rendering(cmd);
                }
                timer.mark(gpu, cmd, "draw")?;
                let mut color = Access::COLOR_ATTACHMENT;
                if let (Some(p), Draw::Direct(buffer, _)) = (peel, draw) {
                    p.record_graphics(
                        gpu, cmd, timer, scene, effects, target, viewport, peel_push, buffer,
                    )?;
                    color = Access::COMPUTE_RW;
                }
                Ok(TargetUse {
                    color,
                    ids: (ids && write_ids).then_some(Access::COLOR_ATTACHMENT),
                })
            })?;
        }
        if let Some(p) = peel {
            cx.layers = Some(p.finish(scene, 1)?);
        }
        cx.timer.passes(gpu)
    }
}
