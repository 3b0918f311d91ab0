//! The 3D triangle soup both GPU paths read, packed from the geometry stage.
//!
//! Triangle t is vertices 3t..3t+3 of one vertex buffer (`mesh_vertex.glsl`),
//! which the graphics path binds as its vertex buffer and the compute path
//! as a storage buffer. The compute path also gets the triangles as 2D
//! fixed-point polygons, so it reuses the 2D scanline fill unchanged.

use bytemuck::{Pod, Zeroable};

use crate::geom::stage::ScreenTriangle;

/// Mirrors `MeshVertex` in `shaders/include/mesh_vertex.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuVertex {
    pub pos: [f32; 4],
    pub world: [f32; 4],
    pub normal: [f32; 4],
    pub face: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuVertex>() == 64);

pub fn vertices(triangles: &[ScreenTriangle]) -> Vec<GpuVertex> {
    let mut out = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        push_vertices(&mut out, t);
    }
    out
}

/// Appends the three vertices of `t`.
pub fn push_vertices(out: &mut Vec<GpuVertex>, t: &ScreenTriangle) {
    let material = f32::from_bits(t.material);
    for v in &t.v {
        out.push(GpuVertex {
            pos: [v.fixed[0] as f32, v.fixed[1] as f32, v.depth, v.inv_w],
            world: [
                v.world.x as f32,
                v.world.y as f32,
                v.world.z as f32,
                material,
            ],
            normal: [
                v.normal.x as f32,
                v.normal.y as f32,
                v.normal.z as f32,
                v.uv.x as f32,
            ],
            face: [
                t.face.x as f32,
                t.face.y as f32,
                t.face.z as f32,
                v.uv.y as f32,
            ],
        });
    }
}
