//! The lighting model in plain Rust (f64): the CPU oracle's twin of
//! `shaders/include/lighting.glsl`, written term for term from the same
//! formula so the GPU paths can be checked against an independent
//! implementation. It always evaluates every effect.

use glam::DVec3;

use crate::geom::camera::Viewer;
use crate::scene::space::{Light, LightKind, Scene3D, SpecularForm};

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

/// Where positions are measured from: world space, or relative to the
/// camera's origin as the geometry stage hands them on (which keeps the
/// oracle's f64 exact for scenes far from the world origin).
#[derive(Clone, Copy, Debug)]
struct Space {
    viewer: Viewer,
    origin: DVec3,
}

impl Space {
    fn world(scene: &Scene3D) -> Space {
        Space {
            viewer: scene.camera.viewer,
            origin: DVec3::ZERO,
        }
    }

    fn relative(scene: &Scene3D) -> Space {
        Space {
            viewer: scene.camera.relative_viewer,
            origin: scene.camera.origin,
        }
    }
}

/// Intensity (unclamped RGB) at world point `p` with shading normal `n_in`
/// (`face` where it vanishes) and scene material `material`.
pub fn light_point(scene: &Scene3D, p: DVec3, n_in: DVec3, face: DVec3, material: u32) -> DVec3 {
    light_in(
        scene,
        Space::world(scene),
        At {
            p,
            n_in,
            face,
            material,
            texel: DVec3::ONE,
        },
        &|_| 1.0,
    )
}

/// [`light_point`] at `p` relative to the camera's origin (world minus
/// `Camera::origin`), as the geometry stage's vertices are.
pub fn light_point_relative(
    scene: &Scene3D,
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
) -> DVec3 {
    light_in(
        scene,
        Space::relative(scene),
        At {
            p,
            n_in,
            face,
            material,
            texel: DVec3::ONE,
        },
        &|_| 1.0,
    )
}

/// [`light_point_relative`] with Ka and Kd multiplied by `texel` (the
/// material's texture colour at the point).
pub fn light_point_relative_textured(
    scene: &Scene3D,
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
    texel: DVec3,
) -> DVec3 {
    light_point_relative_lit(scene, p, n_in, face, material, texel, &|_| 1.0)
}

/// [`light_point_relative_textured`] with each light's contribution scaled
/// by `lit(light index)`: 1 where the light reaches `p`, 0 where something
/// shadows it (the oracle's shadow rays).
pub fn light_point_relative_lit(
    scene: &Scene3D,
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
    texel: DVec3,
    lit: &dyn Fn(usize) -> f64,
) -> DVec3 {
    light_in(
        scene,
        Space::relative(scene),
        At {
            p,
            n_in,
            face,
            material,
            texel,
        },
        lit,
    )
}

/// [`light_point_relative_lit`] (untextured) seen along `view`, the unit
/// vector from `p` back toward where the ray came from, instead of from the
/// camera: how a ray tracer lights the hit of a reflected or refracted ray.
pub fn light_point_relative_seen(
    scene: &Scene3D,
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
    view: DVec3,
    lit: &dyn Fn(usize) -> f64,
) -> DVec3 {
    let space = Space {
        viewer: Viewer::Direction(view),
        origin: scene.camera.origin,
    };
    light_in(
        scene,
        space,
        At {
            p,
            n_in,
            face,
            material,
            texel: DVec3::ONE,
        },
        lit,
    )
}

/// The unit vector from `p` toward the viewer, and the unit shading normal
/// (`face` where `n_in` vanishes) before the two-sided flip.
fn view_and_normal(space: Space, p: DVec3, n_in: DVec3, face: DVec3) -> (DVec3, DVec3) {
    let v = match space.viewer {
        Viewer::Direction(d) => d,
        Viewer::Point(e) => (e - p).try_normalize().unwrap_or(DVec3::Z),
    };
    (v, n_in.try_normalize().unwrap_or(face))
}

/// The unit vector from `p` toward `light` (a light at `p` itself shines
/// along the normal `n`) and, for point and spot lights, the distance.
fn toward_light(space: Space, light: &Light, p: DVec3, n: DVec3) -> (DVec3, Option<f64>) {
    match light.kind {
        LightKind::Directional { direction } => (-direction, None),
        LightKind::Point { position } | LightKind::Spot { position, .. } => {
            let to = (position - space.origin) - p;
            let d = to.length();
            (if d > 0.0 { to / d } else { n }, Some(d))
        }
    }
}

/// A point to light: position, shading normal (`face` where it vanishes),
/// scene material, and the texel multiplying Ka and Kd.
struct At {
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
    texel: DVec3,
}

fn light_in(scene: &Scene3D, space: Space, at: At, lit: &dyn Fn(usize) -> f64) -> DVec3 {
    let At {
        p,
        n_in,
        face,
        material,
        texel,
    } = at;
    let mat = &scene.materials[material as usize];
    let (ka, kd) = (mat.ka * texel, mat.kd * texel);
    let (v, mut n) = view_and_normal(space, p, n_in, face);
    if n.dot(v) < 0.0 {
        n = -n;
    }
    let mut color = ka * scene.ambient;
    for (index, light) in scene.lights.iter().enumerate() {
        let (l, distance) = toward_light(space, light, p, n);
        let mut f = 1.0;
        if let Some(d) = distance {
            let [a0, a1, a2] = light.attenuation;
            let q = a0 + a1 * d + a2 * d * d;
            f = if q > 1.0 { 1.0 / q } else { 1.0 };
        }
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
        let ndl = n.dot(l);
        if ndl <= 0.0 {
            continue;
        }
        if light.shadow.is_some() {
            f *= lit(index);
        }
        let c = match scene.specular {
            SpecularForm::Blinn => (l + v).try_normalize().map_or(0.0, |h| n.dot(h)),
            SpecularForm::Phong => (2.0 * n.dot(l) * n - l).dot(v),
        };
        let term = kd * ndl + mat.ks * power(c.min(1.0), mat.ns);
        color += f * light.intensity * term;
    }
    color
}

/// How near the lighting at `p` (arguments as for [`light_point`]) is to one
/// of its discontinuities: the smallest of |N.V| (where the two-sided normal
/// flips), |cos angle - cos cutoff| of every spot light (the cone's edge) and,
/// where the material has a specular term, |N.L| of every light (the
/// terminator, where the specular term switches off). All are cosines, so
/// one margin fits them all; `INFINITY` when nothing can switch.
pub fn discontinuity_distance(
    scene: &Scene3D,
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
) -> f64 {
    discontinuity_in(scene, Space::world(scene), p, n_in, face, material)
}

/// [`discontinuity_distance`] at `p` relative to the camera's origin.
pub fn discontinuity_distance_relative(
    scene: &Scene3D,
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
) -> f64 {
    discontinuity_in(scene, Space::relative(scene), p, n_in, face, material)
}

fn discontinuity_in(
    scene: &Scene3D,
    space: Space,
    p: DVec3,
    n_in: DVec3,
    face: DVec3,
    material: u32,
) -> f64 {
    let mat = &scene.materials[material as usize];
    let (v, mut n) = view_and_normal(space, p, n_in, face);
    let mut nearest = n.dot(v).abs();
    if n.dot(v) < 0.0 {
        n = -n;
    }
    let specular = mat.ks.max_element() > 0.0;
    for light in &scene.lights {
        let (l, _) = toward_light(space, light, p, n);
        if let LightKind::Spot {
            direction,
            cutoff_degrees,
            ..
        } = light.kind
        {
            let c = (-l).dot(direction);
            nearest = nearest.min((c - cutoff_degrees.to_radians().cos()).abs());
        }
        if specular {
            nearest = nearest.min(n.dot(l).abs());
        }
    }
    nearest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::file::Limits;
    use crate::scene::file3d;

    fn scene(lights: &str, ks: f64) -> Scene3D {
        let text = format!(
            "width = 8\nheight = 8\n[camera]\ntype = \"look-at\"\nprojection = \"perspective\"\n\
             eye = [0.0, 0.0, 5.0]\ncenter = [0.0, 0.0, 0.0]\nwindow = [-1.0, -1.0, 1.0, 1.0]\n\
             near = 1.0\nfar = 10.0\n[materials.m]\nkd = [0.5, 0.5, 0.5]\nks = [{ks:?}, {ks:?}, {ks:?}]\n{lights}"
        );
        let limits = Limits { max_dimension: 64 };
        file3d::parse(&text, "t.toml", std::path::Path::new("."), &limits)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    const SPOT: &str = "[[lights]]\ntype = \"spot\"\nposition = [0.0, 0.0, 2.0]\n\
        direction = [0.0, 0.0, -1.0]\ncutoff = 30.0\nintensity = [1.0, 1.0, 1.0]\n";

    #[test]
    fn the_spot_cone_edge_is_a_discontinuity() {
        let s = scene(SPOT, 0.0);
        let d = |r: f64| discontinuity_distance(&s, DVec3::new(r, 0.0, 0.0), DVec3::Z, DVec3::Z, 0);
        let edge = 2.0 * 30f64.to_radians().tan();
        assert!(d(edge) < 1e-12, "{}", d(edge));
        // On the axis: 1 - cos 30 away.
        assert!((d(0.0) - (1.0 - 30f64.to_radians().cos())).abs() < 1e-12);
        // The colour really does jump there.
        let inside = light_point(&s, DVec3::new(edge - 1e-9, 0.0, 0.0), DVec3::Z, DVec3::Z, 0);
        let outside = light_point(&s, DVec3::new(edge + 1e-9, 0.0, 0.0), DVec3::Z, DVec3::Z, 0);
        assert!((inside - outside).max_element() > 0.1, "{inside} {outside}");
    }

    #[test]
    fn the_terminator_counts_only_with_a_specular_term() {
        let light = "[[lights]]\ntype = \"directional\"\ndirection = [-1.0, 0.0, 0.0]\n\
            intensity = [1.0, 1.0, 1.0]\n";
        // N.L = 0 at a normal facing the viewer (N.V = 1): the terminator.
        let n = DVec3::Z;
        let shiny = scene(light, 1.0);
        assert!(discontinuity_distance(&shiny, DVec3::ZERO, n, n, 0) < 1e-12);
        let matte = scene(light, 0.0);
        assert!(discontinuity_distance(&matte, DVec3::ZERO, n, n, 0) > 0.9);
        // N.V = 0 flips the two-sided normal, with or without specular.
        let grazing = DVec3::X;
        assert!(discontinuity_distance(&matte, DVec3::ZERO, grazing, grazing, 0) < 1e-12);
    }
}
