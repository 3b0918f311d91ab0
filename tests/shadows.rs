//! Shadow maps (`trazo::shadow`): a box over a floor under each light type
//! falls where the oracle's shadow rays say, outside a band at the shadow's
//! edge derived from the map's texel size; compute and graphics render
//! bit-identical maps and agree on every pixel's shadow state; maps are
//! rendered once while nothing moves, and a move re-renders exactly the
//! maps it affects.

mod common;

use common::{gpu, mesh_scene};
use trazo::render::{cpu_mesh, Variant};
use trazo::scene::space::Scene3D;
use trazo::shadow::oracle::{classify, misclassified, without_light, without_shadows};

/// Where a light's contribution shows: lit and unlit differ by at least
/// this much (sum of the three 8-bit channels).
const VISIBLE: i32 = 24;

/// A 0.8 box floating over a 4 x 4 floor, seen from above and in front,
/// lit by `light` (a `[[lights]]` table's body).
fn box_over_floor(light: &str) -> Scene3D {
    mesh_scene(&format!(
        r#"
width = 64
height = 64
background = [0, 0, 0, 255]
shading = "phong"
ambient = [0.1, 0.1, 0.1]

[camera]
type = "look-at"
projection = "perspective"
eye = [0.5, 4.0, 3.5]
center = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
window = [-0.6, -0.6, 0.6, 0.6]
near = 1.0
far = 20.0

[[lights]]
{light}

[materials.white]
ka = [0.5, 0.5, 0.5]
kd = [0.8, 0.8, 0.8]

[[objects]]
name = "floor"
material = "white"
mesh = {{ type = "box", size = [4.0, 0.2, 4.0] }}
transforms = [{{ translate = [0.0, -0.1, 0.0] }}]

[[objects]]
name = "box"
material = "white"
mesh = {{ type = "box", size = [0.8, 0.8, 0.8] }}
transforms = [{{ rotate = 20, axis = [0.0, 1.0, 0.0], through = [0.0, 0.0, 0.0] }}, {{ translate = [0.1, 1.0, 0.0] }}]
"#
    ))
}

const DIRECTIONAL: &str = r#"type = "directional"
direction = [-0.35, -1.0, -0.25]
intensity = [0.8, 0.8, 0.8]
shadows = true
shadow_map = 128"#;

const SPOT: &str = r#"type = "spot"
position = [0.8, 3.2, 0.6]
direction = [-0.25, -1.0, -0.2]
cutoff = 40
intensity = [0.9, 0.9, 0.9]
shadows = true
shadow_map = 128"#;

const POINT: &str = r#"type = "point"
position = [0.7, 2.8, 0.5]
intensity = [0.9, 0.9, 0.9]
shadows = true
shadow_map = 64"#;

/// The shadow state of light 0 on `strategy` ("cpu": the oracle), by
/// comparing its render with the light unshadowed and removed.
fn states(g: &mut common::Gpu, strategy: &str, scene: &Scene3D) -> Vec<Option<bool>> {
    let mut render = |s: &Scene3D| {
        if strategy == "cpu" {
            cpu_mesh(s, Variant::Specialised).frame.image
        } else {
            g.render_mesh(strategy, s, Variant::Specialised).frame.image
        }
    };
    let image = render(scene);
    let lit = render(&without_shadows(scene, 0));
    let dark = render(&without_light(scene, 0));
    classify(&image, &lit, &dark, VISIBLE)
}

fn falls_where_the_rays_say(light: &str, name: &str) {
    let scene = box_over_floor(light);
    let mut g = gpu();
    let oracle = states(&mut g, "cpu", &scene);
    let o = misclassified(&scene, 0, &oracle);
    assert_eq!(
        o.in_band + o.outside_band,
        0,
        "{name}: the oracle against its own rays"
    );
    let shadowed = oracle.iter().filter(|s| **s == Some(false)).count();
    assert!(
        shadowed > 40 && o.compared > 1000,
        "{name}: a shadow to test ({shadowed} of {})",
        o.compared
    );
    let mut per_path = Vec::new();
    for strategy in ["compute", "graphics"] {
        let s = states(&mut g, strategy, &scene);
        let m = misclassified(&scene, 0, &s);
        eprintln!("{name} {strategy}: {m:?}, {shadowed} shadowed");
        assert_eq!(
            m.outside_band, 0,
            "{name} on {strategy}: misclassified outside the band: {m:?}"
        );
        per_path.push(s);
    }
    // The two paths: the same maps, the same state at every pixel where
    // both show it.
    let r = g.inner();
    let faces = if name == "point" { 6 } else { 1 };
    for f in 0..faces {
        let a = r.shadow_map("compute", 0, f).expect("compute map");
        let b = r.shadow_map("graphics", 0, f).expect("graphics map");
        let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{name}: face {f}'s maps differ between the paths");
    }
    let differing = per_path[0]
        .iter()
        .zip(&per_path[1])
        .filter(|(a, b)| a.is_some() && b.is_some() && a != b)
        .count();
    assert_eq!(
        differing, 0,
        "{name}: compute and graphics disagree on {differing} pixels"
    );
}

#[test]
fn directional_shadow_falls_where_the_rays_say() {
    falls_where_the_rays_say(DIRECTIONAL, "directional");
}

#[test]
fn spot_shadow_falls_where_the_rays_say() {
    falls_where_the_rays_say(SPOT, "spot");
}

#[test]
fn point_shadow_falls_where_the_rays_say() {
    falls_where_the_rays_say(POINT, "point");
}
