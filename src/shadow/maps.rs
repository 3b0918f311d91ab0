//! Shadow maps kept between frames, and what decides that one is stale.
//!
//! A map is a function of its light's view and of the objects that view
//! can see, nothing else: the key of each face hashes the face's camera
//! (which follows from the light and, for fitted views, the scene's box),
//! its size, and the transform and mesh of every object whose box the face
//! sees. A moving camera changes no key; moving an object re-renders only
//! the faces that saw it before or see it now (and any view fitted to a
//! box the move changed); moving a light, only that light's faces.
//! Maps are kept per strategy, since each path renders its own with its
//! own z-buffer.

use std::collections::HashMap;

use xxhash_rust::xxh3::Xxh3;

use super::view::{Bounds, Face};
use crate::geom::depth::host_fuses;
use crate::geom::stage::ScreenTriangle;
use crate::scene::space::{Light, LightKind, Scene3D};

/// Shadow-map renders and reuses so far (counters only grow).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ShadowStats {
    /// Faces rendered (a cube map counts 6).
    pub rendered: u64,
    /// Faces reused from the cache.
    pub reused: u64,
}

impl ShadowStats {
    /// What happened after `earlier`.
    pub fn since(&self, earlier: &ShadowStats) -> ShadowStats {
        ShadowStats {
            rendered: self.rendered - earlier.rendered,
            reused: self.reused - earlier.reused,
        }
    }
}

/// One rendered face.
struct Map {
    key: u128,
    depths: Vec<f32>,
}

/// Maps by (strategy, light index, face index).
#[derive(Default)]
pub struct MapCache {
    maps: HashMap<(String, usize, usize), Map>,
    pub stats: ShadowStats,
}

fn hash_f64s(h: &mut Xxh3, v: &[f64]) {
    for x in v {
        h.update(&x.to_bits().to_le_bytes());
    }
}

fn hash_light(h: &mut Xxh3, l: &Light) {
    let s = l.shadow.unwrap_or_default();
    h.update(&[s.map.to_le_bytes(), s.pcf.to_le_bytes()].concat());
    match l.kind {
        LightKind::Directional { direction } => {
            h.update(b"d");
            hash_f64s(h, &direction.to_array());
        }
        LightKind::Point { position } => {
            h.update(b"p");
            hash_f64s(h, &position.to_array());
        }
        LightKind::Spot {
            position,
            direction,
            cutoff_degrees,
            ..
        } => {
            h.update(b"s");
            hash_f64s(h, &position.to_array());
            hash_f64s(h, &direction.to_array());
            hash_f64s(h, &[cutoff_degrees]);
        }
    }
}

/// The key of `face` of light `l`: its view and what it can see.
pub fn key(scene: &Scene3D, l: &Light, face: &Face, bounds: &[Bounds]) -> u128 {
    let mut h = Xxh3::new();
    hash_light(&mut h, l);
    hash_f64s(&mut h, &face.camera.clip_from_world().to_cols_array());
    h.update(&face.size.to_le_bytes());
    for (i, (o, b)) in scene.objects.iter().zip(bounds).enumerate() {
        if !face.sees(b) {
            continue;
        }
        h.update(&(i as u64).to_le_bytes());
        hash_f64s(&mut h, &o.transform.to_cols_array());
        for p in &o.mesh.positions {
            hash_f64s(&mut h, &p.to_array());
        }
        for t in &o.mesh.triangles {
            h.update(bytemuck::cast_slice(&t.positions[..]));
        }
    }
    h.digest128()
}

impl MapCache {
    /// The depths of face `f` of light `light` for `strategy`, if cached
    /// under `key` (counted as reused).
    pub fn get(&mut self, strategy: &str, light: usize, f: usize, key: u128) -> Option<&[f32]> {
        let k = (strategy.to_string(), light, f);
        match self.maps.get(&k) {
            Some(m) if m.key == key => {
                self.stats.reused += 1;
                Some(&self.maps[&k].depths)
            }
            _ => None,
        }
    }

    /// Stores a freshly rendered face (counted as rendered).
    pub fn put(&mut self, strategy: &str, light: usize, f: usize, key: u128, depths: Vec<f32>) {
        self.stats.rendered += 1;
        self.maps
            .insert((strategy.to_string(), light, f), Map { key, depths });
    }

    /// The cached depths (after `get` or `put` made sure they are there).
    pub fn depths(&self, strategy: &str, light: usize, f: usize) -> &[f32] {
        &self.maps[&(strategy.to_string(), light, f)].depths
    }

    /// The depths of a face, if any were rendered.
    pub fn peek(&self, strategy: &str, light: usize, f: usize) -> Option<&[f32]> {
        self.maps
            .get(&(strategy.to_string(), light, f))
            .map(|m| m.depths.as_slice())
    }

    /// Drops maps of lights past `lights` (the scene lost some).
    pub fn forget_beyond(&mut self, lights: usize) {
        self.maps.retain(|(_, l, _), _| *l < lights);
    }
}

/// A face's depths from the visible triangle of every texel, as the
/// strategy's z-buffer picked it: the depth it held there (the triangle's
/// depth plane at the texel centre, lavapipe's arithmetic, which both GPU
/// paths reproduce), turned into the distance ([`Face::distance`]) of the
/// point it stands for. f32::MAX where no triangle is.
pub fn depths(face: &Face, triangles: &[ScreenTriangle], visible: &[u32]) -> Vec<f32> {
    let n = face.size;
    let fused = host_fuses();
    let inverse = face.camera.clip_from_world().inverse();
    let h = f64::from(n) * 0.5;
    let mut out = vec![f32::MAX; (n * n) as usize];
    for y in 0..n {
        for x in 0..n {
            let i = (y * n + x) as usize;
            let Some(t) = triangles.get(visible[i] as usize) else {
                continue;
            };
            let z = t.plane.eval(x, y, fused);
            let ndc = glam::DVec4::new(
                (f64::from(x) + 0.5) / h - 1.0,
                1.0 - (f64::from(y) + 0.5) / h,
                f64::from(z),
                1.0,
            );
            let p = inverse * ndc;
            let p = p.truncate() / p.w;
            out[i] = face.distance(p) as f32;
        }
    }
    out
}
