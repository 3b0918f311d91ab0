//! Lights and materials as the shaders read them (`lighting.glsl`).

use bytemuck::{Pod, Zeroable};

use crate::constants::{LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};
use crate::geom::camera::Viewer;
use crate::scene::space::{LightKind, Scene3D};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuLight {
    pub position: [f32; 4],
    pub intensity: [f32; 4],
    pub direction: [f32; 4],
    pub attenuation: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuLight>() == 64);

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuMaterial {
    pub ka: [f32; 4],
    pub kd: [f32; 4],
    pub ks: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == 48);

/// The head of the `Lights` block; the lights follow it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LightsHeader {
    pub ambient: [f32; 4],
    pub viewer: [f32; 4],
    pub counts: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<LightsHeader>() == 48);

fn v4(v: glam::DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

/// The bytes of the `Lights` buffer. Positions (the eye's, the lights')
/// are relative to the camera's origin, like the vertices, subtracted in
/// f64 before they become f32.
pub fn lights(scene: &Scene3D) -> Vec<u8> {
    let origin = scene.camera.origin;
    let viewer = match scene.camera.relative_viewer {
        Viewer::Point(p) => v4(p, 1.0),
        Viewer::Direction(d) => v4(d, 0.0),
    };
    let header = LightsHeader {
        ambient: v4(scene.ambient, 0.0),
        viewer,
        counts: [scene.lights.len() as u32, 0, 0, 0],
    };
    let mut bytes = bytemuck::bytes_of(&header).to_vec();
    for light in &scene.lights {
        let zero = glam::DVec3::ZERO;
        let (kind, position, direction, exponent, cos_cut) = match light.kind {
            LightKind::Directional { direction } => (LIGHT_DIRECTIONAL, zero, direction, 0.0, 0.0),
            LightKind::Point { position } => (LIGHT_POINT, position - origin, zero, 0.0, 0.0),
            LightKind::Spot {
                position,
                direction,
                exponent,
                cutoff_degrees,
            } => (
                LIGHT_SPOT,
                position - origin,
                direction,
                exponent,
                cutoff_degrees.to_radians().cos(),
            ),
        };
        let [a0, a1, a2] = light.attenuation;
        let gpu = GpuLight {
            position: v4(position, kind as f32),
            intensity: v4(light.intensity, exponent as f32),
            direction: v4(direction, cos_cut as f32),
            attenuation: [a0 as f32, a1 as f32, a2 as f32, 0.0],
        };
        bytes.extend_from_slice(bytemuck::bytes_of(&gpu));
    }
    bytes
}

/// The `Materials` buffer.
pub fn materials(scene: &Scene3D) -> Vec<GpuMaterial> {
    scene
        .materials
        .iter()
        .map(|m| GpuMaterial {
            ka: v4(m.ka, 0.0),
            kd: v4(m.kd, 0.0),
            ks: v4(m.ks, m.ns as f32),
        })
        .collect()
}
