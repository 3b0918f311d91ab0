//! The shadow buffer as `shadow.glsl` reads it: one array of 16-byte words
//! (header, per light, per face, then the depths), rebuilt each frame
//! because the face matrices are relative to the camera's origin, like
//! every other position the shaders see.

use glam::{DMat4, DVec3};

use super::view::Face;
use crate::scene::space::Scene3D;

/// Words per face: a matrix, the axis, the footprint, where its depths are.
pub const FACE_WORDS: usize = 7;

/// The buffer of a frame without shadows: a header describing no light.
pub fn none() -> Vec<u8> {
    vec![0; 16]
}

/// The buffer for `scene`, whose light i has faces `faces[i]` with depths
/// `depths[i][f]` (the nearest caster's axis distance per texel, row by
/// row; f32::MAX where nothing is).
pub fn pack(scene: &Scene3D, faces: &[Vec<Face>], depths: &[Vec<&[f32]>]) -> Vec<u8> {
    let lights = scene.lights.len();
    let face_count: usize = faces.iter().map(Vec::len).sum();
    let face_base = 1 + 2 * lights;
    let depth_base = face_base + FACE_WORDS * face_count;
    let mut words: Vec<[u32; 4]> = Vec::with_capacity(depth_base);
    words.push([lights as u32, face_base as u32, 0, 0]);
    let mut first_face = 0u32;
    for (i, light) in scene.lights.iter().enumerate() {
        let shadow = light.shadow.unwrap_or_default();
        let n = faces[i].len() as u32;
        words.push([first_face, n, shadow.pcf, 0]);
        words.push(f4([shadow.bias as f32, shadow.slope_bias as f32, 0.0, 0.0]));
        first_face += n;
    }
    let origin = scene.camera.origin;
    let mut first_depth = (depth_base * 4) as u32;
    for (i, light_faces) in faces.iter().enumerate() {
        for (f, face) in light_faces.iter().enumerate() {
            // Camera-relative p: world = p + origin.
            let m = face.map_from_world() * DMat4::from_translation(origin);
            for c in 0..4 {
                let col = m.col(c);
                words.push(f4([col.x as f32, col.y as f32, col.z as f32, col.w as f32]));
            }
            let a = face.axis;
            let w = a.dot(origin - face.eye);
            words.push(f4([a.x as f32, a.y as f32, a.z as f32, w as f32]));
            words.push(f4([face.texel0 as f32, face.texel1 as f32, 0.0, 0.0]));
            words.push([first_depth, face.size, 0, 0]);
            first_depth += depths[i][f].len() as u32;
        }
    }
    words[0][2] = (depth_base * 4) as u32;
    let mut bytes: Vec<u8> = bytemuck::cast_slice(&words).to_vec();
    for light_depths in depths {
        for d in light_depths {
            bytes.extend_from_slice(bytemuck::cast_slice(d));
        }
    }
    // Whole words.
    while !bytes.len().is_multiple_of(16) {
        bytes.push(0);
    }
    bytes
}

fn f4(v: [f32; 4]) -> [u32; 4] {
    v.map(f32::to_bits)
}

/// The axis distance `face` gives world point `p` (for tests).
pub fn distance(face: &Face, p: DVec3) -> f64 {
    face.axis.dot(p - face.eye)
}
