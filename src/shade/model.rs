//! The lighting model in plain Rust (f64): the CPU oracle's twin of
//! `shaders/include/lighting.glsl`, written term for term from the same
//! formula so the GPU paths can be checked against an independent
//! implementation. It always evaluates every effect.

use glam::DVec3;

use crate::geom::camera::Viewer;
use crate::scene::space::{LightKind, Scene3D, SpecularForm};

/// x^e on [0, 1] with x^0 = 1 and 0^e = 0 for e > 0.
fn power(x: f64, e: f64) -> f64 {
    if e == 0.0 {
        1.0
    } else if x > 0.0 {
        x.powf(e)
    } else {
        0.0
    }
}

/// Intensity (unclamped RGB) at world point `p` with shading normal `n_in`
/// (`face` where it vanishes) and scene material `material`.
pub fn light_point(scene: &Scene3D, p: DVec3, n_in: DVec3, face: DVec3, material: u32) -> DVec3 {
    let mat = &scene.materials[material as usize];
    let v = match scene.camera.viewer {
        Viewer::Direction(d) => d,
        Viewer::Point(e) => (e - p).try_normalize().unwrap_or(DVec3::Z),
    };
    let mut n = n_in.try_normalize().unwrap_or(face);
    if n.dot(v) < 0.0 {
        n = -n;
    }
    let mut color = mat.ka * scene.ambient;
    for light in &scene.lights {
        let (l, f) = match light.kind {
            LightKind::Directional { direction } => (-direction, 1.0),
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                let to = position - p;
                let d = to.length();
                let l = if d > 0.0 { to / d } else { n };
                let [a0, a1, a2] = light.attenuation;
                let q = a0 + a1 * d + a2 * d * d;
                let mut f = if q > 1.0 { 1.0 / q } else { 1.0 };
                if let LightKind::Spot {
                    direction,
                    exponent,
                    cutoff_degrees,
                    ..
                } = light.kind
                {
                    let c = (-l).dot(direction);
                    if c < cutoff_degrees.to_radians().cos() {
                        continue;
                    }
                    f *= power(c, exponent);
                }
                (l, f)
            }
        };
        let ndl = n.dot(l);
        if ndl <= 0.0 {
            continue;
        }
        let c = match scene.specular {
            SpecularForm::Blinn => (l + v).try_normalize().map_or(0.0, |h| n.dot(h)),
            SpecularForm::Phong => (2.0 * n.dot(l) * n - l).dot(v),
        };
        let term = mat.kd * ndl + mat.ks * power(c.min(1.0), mat.ns);
        color += f * light.intensity * term;
    }
    color
}
