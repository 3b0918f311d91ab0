//! Texture sampling on the host: the buffers the shaders sample from, and
//! the CPU oracle's f64 twin of `shaders/include/texture.glsl`.
//!
//! The rule, the same on every path (so the oracle differs from the GPU
//! only by f32 rounding, and the two GPU paths not at all):
//! - uv at the pixel centre, perspective-correct, from the triangle's exact
//!   integer edge functions: uv = sum(l_k q_k uv_k) / sum(l_k q_k) with
//!   q_k = 1/w_k; its screen derivatives from the edge functions' integer
//!   gradients (analytic, no neighbouring pixels needed).
//! - repeat: u and v taken modulo 1; `Nearest` takes texel
//!   floor(frac(u) W), floor(frac(v) H); `Bilinear` the four texels around
//!   frac(u) W - 0.5, frac(v) H - 0.5 (wrapping), weighted by the fractions.
//! - mipmaps: lod = log2(rho), rho the longer of the two screen steps in
//!   level-0 texels; lod <= 0 (or rho not > 1) uses level 0, otherwise the
//!   levels floor(lod) and floor(lod) + 1 (at most the last) are sampled and
//!   blended by the fraction (trilinear with `Bilinear`).

use glam::{DVec2, DVec3};

use crate::constants::{FIXED_ONE, TEXTURE_BILINEAR, TEXTURE_MIPMAPS, TEXTURE_NONE};
use crate::geom::stage::ScreenTriangle;
use crate::scene::space::Scene3D;
use crate::scene::texture::{Filter, Level, MaterialTexture, Texture};

/// The `TexInfo` and `Texels` buffers of `texture.glsl`.
pub struct Packed {
    pub info: Vec<[u32; 4]>,
    pub texels: Vec<u32>,
}

/// Packs every texture level of `scene` and each material's entry.
pub fn pack(scene: &Scene3D) -> Packed {
    let m = scene.materials.len() as u32;
    let mut levels = Vec::new();
    let mut texels = Vec::new();
    let mut first = Vec::with_capacity(scene.textures.len());
    for t in &scene.textures {
        first.push(m + levels.len() as u32);
        for l in &t.levels {
            levels.push([texels.len() as u32, l.width, l.height, 0]);
            texels.extend(l.texels.iter().map(|&c| u32::from_le_bytes(c)));
        }
    }
    let mut info: Vec<[u32; 4]> = scene
        .materials
        .iter()
        .map(|mat| match mat.texture {
            None => [TEXTURE_NONE, 0, 0, 0],
            Some(mt) => {
                let t = &scene.textures[mt.texture as usize];
                let used = if mt.mipmaps { t.levels.len() as u32 } else { 1 };
                [first[mt.texture as usize], used, mode(mt), 0]
            }
        })
        .collect();
    info.extend(levels);
    if texels.is_empty() {
        texels.push(0);
    }
    if info.is_empty() {
        info.push([TEXTURE_NONE, 0, 0, 0]);
    }
    Packed { info, texels }
}

fn mode(mt: MaterialTexture) -> u32 {
    let mut m = 0;
    if mt.filter == Filter::Bilinear {
        m |= TEXTURE_BILINEAR;
    }
    if mt.mipmaps {
        m |= TEXTURE_MIPMAPS;
    }
    m
}

/// Texture coordinates at a pixel and their change per pixel step in x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceUv {
    pub uv: DVec2,
    pub ddx: DVec2,
    pub ddy: DVec2,
}

/// [`SurfaceUv`] of triangle `t` at the centre of pixel (x, y), in f64.
pub fn surface_uv(t: &ScreenTriangle, x: u32, y: u32) -> SurfaceUv {
    let one = i64::from(FIXED_ONE);
    let p = [i64::from(x) * one + one / 2, i64::from(y) * one + one / 2];
    let f = t.v.map(|v| [i64::from(v.fixed[0]), i64::from(v.fixed[1])]);
    let edge =
        |a: [i64; 2], b: [i64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    let l = [edge(f[1], f[2]), edge(f[2], f[0]), edge(f[0], f[1])].map(|e| e as f64);
    let (a, b, c) = (f[0], f[1], f[2]);
    let gx = [b[1] - c[1], c[1] - a[1], a[1] - b[1]].map(|g| g as f64);
    let gy = [c[0] - b[0], a[0] - c[0], b[0] - a[0]].map(|g| g as f64);
    let q = t.v.map(|v| f64::from(v.inv_w));
    // The uv the shaders read: f32 in the vertex buffer.
    let uv =
        t.v.map(|v| DVec2::new(f64::from(v.uv.x as f32), f64::from(v.uv.y as f32)));
    let sum =
        |w: [f64; 3], val: &dyn Fn(usize) -> DVec2| (0..3).map(|k| val(k) * w[k]).sum::<DVec2>();
    let num = |w: [f64; 3]| sum(w, &|k| uv[k] * q[k]);
    let den = |w: [f64; 3]| (0..3).map(|k| w[k] * q[k]).sum::<f64>();
    let d = den(l);
    let at = num(l) / d;
    let step = f64::from(FIXED_ONE);
    SurfaceUv {
        uv: at,
        ddx: (num(gx) - at * den(gx)) / d * step,
        ddy: (num(gy) - at * den(gy)) / d * step,
    }
}

fn fetch(l: &Level, i: i64, j: i64) -> DVec3 {
    let i = i.clamp(0, i64::from(l.width) - 1);
    let j = j.clamp(0, i64::from(l.height) - 1);
    let c = l.texels[(j * i64::from(l.width) + i) as usize];
    DVec3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2])) / 255.0
}

fn lerp(a: DVec3, b: DVec3, t: f64) -> DVec3 {
    a + (b - a) * t
}

/// One level, repeat-wrapped.
pub fn sample_level(l: &Level, uv: DVec2, filter: Filter) -> DVec3 {
    let f = uv - uv.floor();
    let size = DVec2::new(f64::from(l.width), f64::from(l.height));
    let (w, h) = (i64::from(l.width), i64::from(l.height));
    match filter {
        Filter::Nearest => {
            let t = f * size;
            fetch(l, t.x.floor() as i64, t.y.floor() as i64)
        }
        Filter::Bilinear => {
            let t = f * size - 0.5;
            let base = t.floor();
            let wt = t - base;
            let (i0, j0) = (base.x as i64, base.y as i64);
            let (i1, j1) = (i0 + 1, j0 + 1);
            let i0 = if i0 < 0 { w - 1 } else { i0 };
            let j0 = if j0 < 0 { h - 1 } else { j0 };
            let i1 = if i1 >= w { 0 } else { i1 };
            let j1 = if j1 >= h { 0 } else { j1 };
            let bottom = lerp(fetch(l, i0, j0), fetch(l, i1, j0), wt.x);
            let top = lerp(fetch(l, i0, j1), fetch(l, i1, j1), wt.x);
            lerp(bottom, top, wt.y)
        }
    }
}

/// The level of detail the rule picks (0 without mipmaps), for reports.
pub fn lod(t: &Texture, mt: MaterialTexture, s: &SurfaceUv) -> f64 {
    if !mt.mipmaps || t.levels.len() < 2 {
        return 0.0;
    }
    let size = DVec2::new(f64::from(t.width()), f64::from(t.height()));
    let rho = (s.ddx * size).length().max((s.ddy * size).length());
    if rho > 1.0 {
        rho.log2().min((t.levels.len() - 1) as f64)
    } else {
        0.0
    }
}

/// How far (in texels) `s.uv` lies from the nearest texel edge of the
/// levels `mt` samples there, where nearest sampling jumps; `INFINITY` for
/// bilinear sampling, which is continuous.
pub fn nearest_edge_distance(t: &Texture, mt: MaterialTexture, s: &SurfaceUv) -> f64 {
    if mt.filter == Filter::Bilinear {
        return f64::INFINITY;
    }
    let lod = lod(t, mt, s);
    let lo = lod.floor() as usize;
    let last = if lod > lod.floor() { lo + 1 } else { lo };
    let f = s.uv - s.uv.floor();
    (lo..=last)
        .map(|k| {
            let l = &t.levels[k];
            let p = f * DVec2::new(f64::from(l.width), f64::from(l.height));
            let d = (p - p.round()).abs();
            d.x.min(d.y)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The texel colour of texture `t` sampled as `mt` says at `s`.
pub fn sample(t: &Texture, mt: MaterialTexture, s: &SurfaceUv) -> DVec3 {
    let lod = lod(t, mt, s);
    let lo = lod.floor();
    let k = lo as usize;
    let c = sample_level(&t.levels[k], s.uv, mt.filter);
    let frac = lod - lo;
    if frac > 0.0 {
        lerp(c, sample_level(&t.levels[k + 1], s.uv, mt.filter), frac)
    } else {
        c
    }
}

/// The texel colour of material `material` at pixel (x, y) of `t` (1 for
/// a material without a texture).
pub fn texel_at(scene: &Scene3D, t: &ScreenTriangle, x: u32, y: u32) -> DVec3 {
    match scene.texture_of(t.material) {
        Some((texture, mt)) => sample(texture, mt, &surface_uv(t, x, y)),
        None => DVec3::ONE,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Texture {
        // 2 x 2: black, white / white, black.
        let (b, w) = ([0, 0, 0, 255], [255, 255, 255, 255]);
        Texture::from_rgba("t", 2, 2, vec![b, w, w, b])
    }

    #[test]
    fn nearest_repeats() {
        let t = checker();
        let l = &t.levels[0];
        let at = |u, v| sample_level(l, DVec2::new(u, v), Filter::Nearest).x;
        assert_eq!(at(0.25, 0.25), 0.0);
        assert_eq!(at(0.75, 0.25), 1.0);
        assert_eq!(at(1.25, 0.25), 0.0);
        assert_eq!(at(-0.25, 0.25), 1.0);
    }

    #[test]
    fn bilinear_weighs_by_distance_and_wraps() {
        let t = checker();
        let l = &t.levels[0];
        let at = |u, v| sample_level(l, DVec2::new(u, v), Filter::Bilinear).x;
        // A texel centre: that texel alone.
        assert_eq!(at(0.75, 0.25), 1.0);
        // Halfway between two centres.
        assert_eq!(at(0.5, 0.25), 0.5);
        // At u = 0 the neighbours are texel 1 (wrapped) and texel 0.
        assert_eq!(at(0.0, 0.25), 0.5);
    }
}
