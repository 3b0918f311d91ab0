//! 3D hard cases that once broke trazo (issue "Hard cases"): scenes far
//! from the origin, extreme near/far ratios, z-fighting between surfaces
//! triangulated differently, identical overlapping objects, and meshes
//! larger than one storage-buffer binding. Visibility is compared as the
//! visible triangle per pixel, which the compute path must pick exactly as
//! the graphics pipeline (lavapipe) does.

mod common;
#[path = "common/separated.rs"]
mod separated;

use std::path::Path;

use common::{coplanar_boxes, failure_dir, gpu, mesh_scene};
use separated::separated;
use trazo::compare::{mesh_figures, write_failure_images};
use trazo::constants::NO_TRIANGLE;
use trazo::geom::stage;
use trazo::raster::cpu::mesh::visibility;
use trazo::raster::strategy::Runs;
use trazo::render::{MeshFrame, Variant};
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::Scene3D;

const LIMITS: Limits = Limits {
    max_dimension: 4096,
};

fn scene(text: &str) -> Scene3D {
    mesh_scene(text)
}

/// Pixels whose visible triangle differs between two frames.
fn visibility_mismatch(a: &MeshFrame, b: &MeshFrame) -> Vec<usize> {
    let (a, b) = (a.visible.as_ref().unwrap(), b.visible.as_ref().unwrap());
    assert_eq!(a.len(), b.len());
    (0..a.len()).filter(|&i| a[i] != b[i]).collect()
}

struct Renders {
    compute: MeshFrame,
    graphics: MeshFrame,
    cpu: MeshFrame,
}

/// Renders on compute, graphics and cpu for the test's own checks; every
/// other registered device strategy that draws meshes must pick the very
/// same triangle as the pipeline at every pixel.
fn render_all(name: &str, s: &Scene3D) -> Renders {
    let mut g = gpu();
    let r = Renders {
        compute: g.render_mesh("compute", s, Variant::Specialised),
        graphics: g.render_mesh("graphics", s, Variant::Specialised),
        cpu: g.render_mesh("cpu", s, Variant::Specialised),
    };
    let bad = visibility_mismatch(&r.compute, &r.graphics);
    if !bad.is_empty() {
        let _ = write_failure_images(
            &failure_dir(),
            name,
            ("compute", &r.compute.frame.image),
            ("graphics", &r.graphics.frame.image),
        );
    }
    let others: Vec<&'static str> = g
        .inner()
        .strategies()
        .iter()
        .filter(|i| i.runs == Runs::Device && i.draws.meshes)
        .map(|i| i.name)
        .filter(|n| !["compute", "graphics"].contains(n))
        .collect();
    for other in others {
        let f = g.render_mesh(other, s, Variant::Specialised);
        let bad = visibility_mismatch(&f, &r.graphics);
        if !bad.is_empty() {
            let _ = write_failure_images(
                &failure_dir(),
                &format!("{name}-{other}"),
                (other, &f.frame.image),
                ("graphics", &r.graphics.frame.image),
            );
        }
        assert!(
            bad.is_empty(),
            "{name}: {other} and graphics see different triangles at {} pixels (first {:?})",
            bad.len(),
            &bad[..bad.len().min(8)]
        );
    }
    r
}

const ORBIT: &str = r#"
[camera]
type = "look-at"
projection = "perspective"
eye = [1.3, 2.1, 2.7]
center = [0.1, 0.0, -0.2]
window = [-0.6, -0.45, 0.6, 0.45]
near = 1.0
far = 9.0
"#;

fn covered(f: &MeshFrame) -> usize {
    let v = f.visible.as_ref().unwrap();
    v.iter().filter(|&&t| t != NO_TRIANGLE).count()
}

/// Two squares in one plane, the second turned 90 degrees about the
/// plane's normal so that its diagonal runs the other way, both tilted off
/// the axes: every covered pixel is a z-fight between triangles of
/// different shape.
#[test]
fn differently_triangulated_coplanar_surfaces_pick_the_same_triangle() {
    let s = scene(&coplanar_boxes(160, 120, ORBIT, "{ rotate_y = 90 }"));
    let r = render_all("coplanar-quads", &s);
    let covered = covered(&r.graphics);
    // The second square wins where f32 rounding puts it in front: a real
    // z-fight, not a tie that every pixel resolves the same way.
    let blue = r
        .graphics
        .frame
        .image
        .pixels()
        .filter(|p| p[2] > p[0])
        .count();
    let mismatch = visibility_mismatch(&r.compute, &r.graphics);
    let oracle = visibility_mismatch(&r.compute, &r.cpu);
    eprintln!(
        "coplanar: covered {covered}, second square wins {blue}, compute vs graphics {}, compute vs cpu {}",
        mismatch.len(),
        oracle.len()
    );
    assert!(covered > 5000, "the squares cover the view ({covered})");
    assert!(
        blue > 50,
        "the scene z-fights ({blue} pixels to the second square)"
    );
    assert_eq!(mismatch, Vec::<usize>::new(), "visible triangle differs");
    assert_oracle_differs_only_at_ties(&s, &oracle);
}

/// Every pixel whose visible triangle differs from the oracle's is one the
/// oracle itself calls a depth tie.
fn assert_oracle_differs_only_at_ties(s: &Scene3D, oracle: &[usize]) {
    let geometry = stage::run(s);
    let vis = visibility(&geometry.triangles, s.width, s.height);
    let unexplained: Vec<usize> = oracle.iter().copied().filter(|&i| !vis.tie(i)).collect();
    assert_eq!(
        unexplained,
        Vec::<usize>::new(),
        "oracle differs away from ties"
    );
}

#[test]
fn a_coplanar_back_face_z_fights_the_same_way_on_both_paths() {
    // The second surface is a square facing away (culling off): its screen
    // area is negative (lavapipe then sets its plane up from (v0, v2, v1),
    // which the set-up's symmetry makes bit-identical).
    let text = coplanar_boxes(160, 120, ORBIT, "{ rotate_y = 90 }")
        .replace(
            "shading = \"flat\"",
            "shading = \"flat\"\nculling = \"none\"",
        )
        .replace(
            "mesh = { type = \"box\", size = [3.0, 0.0001, 3.0] }\ntransforms = [{ rotate_y = 90 }, ",
            "mesh = { type = \"obj\", path = \"hard-quad-down.obj\" }\ntransforms = [",
        );
    assert!(text.contains("hard-quad-down.obj"), "scene edited");
    let s = scene(&text);
    let r = render_all("coplanar-back-face", &s);
    let blue = r
        .graphics
        .frame
        .image
        .pixels()
        .filter(|p| p[2] > p[0])
        .count();
    let mismatch = visibility_mismatch(&r.compute, &r.graphics);
    eprintln!(
        "back face: second wins {blue} of {}, mismatch {}",
        covered(&r.graphics),
        mismatch.len()
    );
    assert!(
        blue > 50,
        "the scene z-fights ({blue} pixels to the second square)"
    );
    assert_eq!(mismatch, Vec::<usize>::new(), "visible triangle differs");
    assert_oracle_differs_only_at_ties(&s, &visibility_mismatch(&r.compute, &r.cpu));
}

#[test]
fn identical_overlapping_boxes_go_to_the_first_on_every_path() {
    let s = scene(&coplanar_boxes(
        160,
        120,
        ORBIT,
        "{ translate = [0.0, 0.0, 0.0] }",
    ));
    let r = render_all("identical-boxes", &s);
    for (name, f) in [
        ("compute", &r.compute),
        ("graphics", &r.graphics),
        ("cpu", &r.cpu),
    ] {
        let red = f.frame.image.pixels().filter(|p| p[0] > p[2]).count();
        let blue = f.frame.image.pixels().filter(|p| p[2] > p[0]).count();
        assert!(red > 1000, "{name}: the first box is visible");
        assert_eq!(blue, 0, "{name}: the second, identical box won pixels");
    }
    assert_eq!(
        visibility_mismatch(&r.compute, &r.graphics),
        Vec::<usize>::new()
    );
}

/// A scene like the default one (floor, sphere, torus, box; directional,
/// attenuated point and spot lights; Phong), everything moved by `o` along
/// (1, 1, 1): camera, lights and objects.
fn far_away(o: f64) -> String {
    let p = |x: f64, y: f64, z: f64| format!("[{:?}, {:?}, {:?}]", x + o, y + o, z + o);
    format!(
        r#"
width = 128
height = 96
background = [18, 20, 28, 255]
shading = "phong"
culling = "camera"
ambient = [0.12, 0.12, 0.14]

[camera]
type = "look-at"
projection = "perspective"
eye = {eye}
center = {center}
window = [-0.8, -0.6, 0.8, 0.6]
near = 2.0
far = 20.0

[[lights]]
type = "directional"
direction = [-0.4, -1.0, -0.6]
intensity = [0.55, 0.55, 0.5]

[[lights]]
type = "point"
position = {point}
intensity = [0.6, 0.6, 0.7]
attenuation = [1.0, 0.05, 0.01]

[[lights]]
type = "spot"
position = {spot}
direction = [0.55, -1.0, -0.3]
exponent = 8
cutoff = 30
intensity = [0.9, 0.7, 0.4]

[materials.red]
kd = [0.8, 0.15, 0.12]
ks = [0.6, 0.6, 0.6]
ns = 48

[materials.gold]
kd = [0.75, 0.6, 0.2]
ks = [0.9, 0.8, 0.5]
ns = 24

[materials.floor]
kd = [0.55, 0.55, 0.5]

[[objects]]
material = "floor"
mesh = {{ type = "box", size = [8.0, 0.2, 6.0] }}
transforms = [{{ translate = {floor} }}]

[[objects]]
material = "red"
mesh = {{ type = "sphere", radius = 0.8, segments = 24, rings = 12 }}
transforms = [{{ translate = {ball} }}]

[[objects]]
material = "gold"
mesh = {{ type = "torus", major = 0.7, minor = 0.22, segments = 32, sides = 12 }}
transforms = [{{ rotate_x = 70 }}, {{ translate = {ring} }}]
"#,
        eye = p(0.0, 2.2, 6.5),
        center = p(0.0, 0.4, 0.0),
        point = p(2.5, 2.5, 2.5),
        spot = p(-2.5, 3.5, 1.5),
        floor = p(0.0, -0.1, -0.5),
        ball = p(-1.1, 0.8, 0.3),
        ring = p(1.2, 0.95, 0.2),
    )
}

fn max_channel_diff(a: &image::RgbaImage, b: &image::RgbaImage) -> u8 {
    a.pixels()
        .zip(b.pixels())
        .map(|(p, q)| (0..4).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0))
        .max()
        .unwrap_or(0)
}

#[test]
fn a_scene_far_from_the_origin_renders_as_at_the_origin() {
    let near = scene(&far_away(0.0));
    let reference = render_all("far-away-0", &near);
    for o in [1e5, 1e6, 1e7] {
        let s = scene(&far_away(o));
        let r = render_all(&format!("far-away-{o:e}"), &s);
        for (name, a, b) in [
            ("compute", &reference.compute, &r.compute),
            ("graphics", &reference.graphics, &r.graphics),
            ("cpu", &reference.cpu, &r.cpu),
        ] {
            let d = max_channel_diff(&a.frame.image, &b.frame.image);
            let moved = visibility_mismatch(a, b).len();
            eprintln!(
                "offset {o:e}, {name}: max diff {d}/255, visibility changed at {moved} pixels"
            );
            if d > 2 {
                let _ = write_failure_images(
                    &failure_dir(),
                    &format!("far-away-{o:e}-{name}"),
                    ("origin", &a.frame.image),
                    ("far", &b.frame.image),
                );
            }
            assert!(d <= 2, "offset {o:e}, {name}: images differ by {d}/255");
            assert_eq!(moved, 0, "offset {o:e}, {name}: visibility changed");
        }
        assert_eq!(
            visibility_mismatch(&r.compute, &r.graphics),
            Vec::<usize>::new()
        );
        let f = mesh_figures(&r.compute.frame.image, &r.graphics.frame.image, |_| false);
        assert!(
            f.max_channel_diff <= 2,
            "offset {o:e}: compute vs graphics {}",
            f.summary()
        );
    }
}

#[test]
fn extreme_near_and_far_still_resolve_close_surfaces() {
    // Reversed Z in f32 keeps about 2^-24 relative precision in 1 / depth:
    // at 10 units with near = 1e-4 and far = 1e6, surfaces 1e-4 apart
    // (1e-5 of the distance) still resolve on every path. With standard Z
    // the same f32 depth resolved only 0.02 units there (measured by
    // examples/depth_precision.rs).
    for (distance, gap) in [(10.0, 1e-4), (1000.0, 1e-2), (0.01, 1e-7)] {
        let s = scene(&separated(distance, gap));
        let r = render_all(&format!("separated-{distance}"), &s);
        for (name, f) in [
            ("compute", &r.compute),
            ("graphics", &r.graphics),
            ("cpu", &r.cpu),
        ] {
            let red = f.frame.image.pixels().filter(|p| p[0] == 255).count();
            let blue = f.frame.image.pixels().filter(|p| p[2] == 255).count();
            assert_eq!(
                blue, 0,
                "{name}: distance {distance}, gap {gap}: the far square showed through"
            );
            assert_eq!(red, 48 * 36, "{name}: the near square covers the target");
        }
    }
}

/// Intersecting objects seen with near = 1e-4, far = 1e6.
const NEAR_FAR: &str = r#"
width = 128
height = 96
background = [0, 0, 0, 255]
shading = "gouraud"

[camera]
type = "look-at"
projection = "perspective"
eye = [0.3, 1.2, 4.0]
center = [0.0, 0.0, 0.0]
window = [-0.00005, -0.0000375, 0.00005, 0.0000375]
near = 0.0001
far = 1000000.0

[[lights]]
type = "directional"
direction = [-0.3, -1.0, -0.5]
intensity = [1.0, 1.0, 1.0]

[materials.red]
kd = [0.9, 0.2, 0.1]
[materials.blue]
kd = [0.1, 0.3, 0.9]
[materials.grey]
kd = [0.6, 0.6, 0.6]

[[objects]]
material = "grey"
mesh = { type = "box", size = [4.0, 0.2, 4.0] }
transforms = [{ translate = [0.0, -0.5, 0.0] }]

[[objects]]
material = "red"
mesh = { type = "sphere", radius = 0.7, segments = 24, rings = 12 }
transforms = [{ translate = [-0.3, -0.2, 0.0] }]

[[objects]]
material = "blue"
mesh = { type = "torus", major = 0.6, minor = 0.2, segments = 32, sides = 12 }
transforms = [{ rotate_x = 60 }, { translate = [0.35, -0.3, 0.1] }]
"#;

#[test]
fn intersections_under_extreme_near_and_far_agree_on_every_path() {
    let s = scene(NEAR_FAR);
    let r = render_all("near-far", &s);
    let mismatch = visibility_mismatch(&r.compute, &r.graphics);
    let oracle = visibility_mismatch(&r.compute, &r.cpu);
    eprintln!(
        "near-far: compute vs graphics {}, compute vs cpu {}",
        mismatch.len(),
        oracle.len()
    );
    assert_eq!(mismatch, Vec::<usize>::new());
    let f = mesh_figures(&r.compute.frame.image, &r.graphics.frame.image, |_| false);
    assert_eq!(f.coverage_mismatch, 0);
    assert!(f.max_channel_diff <= 2, "{}", f.summary());
}

#[test]
fn a_mesh_larger_than_one_storage_buffer_binding_draws_on_the_compute_path() {
    // 1.6 million triangles, drawn from both sides: 192 bytes of vertices
    // each exceed lavapipe's 128 MiB maxStorageBufferRange twice over, so
    // the compute path draws in batches.
    let s = scene(
        r#"
width = 256
height = 192
background = [0, 0, 0, 255]
shading = "gouraud"
culling = "none"

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, 3.0]
center = [0.0, 0.0, 0.0]
window = [-0.6, -0.45, 0.6, 0.45]
near = 1.0
far = 10.0

[[lights]]
type = "directional"
direction = [-0.3, -0.5, -1.0]
intensity = [1.0, 1.0, 1.0]

[materials.white]
kd = [0.8, 0.8, 0.8]

[[objects]]
material = "white"
mesh = { type = "sphere", radius = 1.0, segments = 1024, rings = 800 }
"#,
    );
    let mut g = gpu();
    let compute = g.render_mesh("compute", &s, Variant::Specialised);
    let range = u64::from(g.inner().gpu().info.max_storage_buffer_range);
    let graphics = g.render_mesh("graphics", &s, Variant::Specialised);
    drop(g);
    let drawn = compute.stats.output as u64;
    eprintln!("big mesh: {drawn} triangles drawn");
    assert!(drawn >= 1_500_000, "only {drawn} triangles drawn");
    assert!(drawn * 192 > range, "the test needs more than one batch");
    let mismatch = visibility_mismatch(&compute, &graphics);
    assert_eq!(
        mismatch.len(),
        0,
        "visible triangle differs at {} pixels",
        mismatch.len()
    );
    let f = mesh_figures(&compute.frame.image, &graphics.frame.image, |_| false);
    assert_eq!(f.coverage_mismatch, 0);
    assert!(f.max_channel_diff <= 2, "{}", f.summary());
    let covered = compute
        .visible
        .as_ref()
        .unwrap()
        .iter()
        .filter(|&&t| t != NO_TRIANGLE)
        .count();
    assert!(
        covered > 256 * 192 * 3 / 10,
        "the sphere fills a third of the view ({covered} pixels)"
    );
}

/// A small lit scene around the origin for the cases below: a sphere, a
/// box and a torus, Phong-lit by `lights` (TOML), seen by `camera`.
fn lit_scene(size: (u32, u32), camera: &str, lights: &str, transforms: &str) -> String {
    format!(
        r#"
width = {w}
height = {h}
background = [10, 10, 20, 255]
shading = "phong"
culling = "none"
ambient = [0.1, 0.1, 0.1]
{camera}
{lights}
[materials.red]
kd = [0.8, 0.2, 0.1]
ks = [0.5, 0.5, 0.5]
ns = 20
[materials.grey]
kd = [0.6, 0.6, 0.6]

[[objects]]
material = "red"
mesh = {{ type = "sphere", radius = 0.8, segments = 24, rings = 12 }}
transforms = [{transforms}]

[[objects]]
material = "grey"
mesh = {{ type = "box", size = [3.0, 0.2, 3.0] }}
transforms = [{{ translate = [0.0, -0.9, 0.0] }}]

[[objects]]
material = "grey"
mesh = {{ type = "torus", major = 0.9, minor = 0.15, segments = 24, sides = 8 }}
transforms = [{{ rotate_x = 60 }}, {{ translate = [0.8, 0.1, 0.4] }}]
"#,
        w = size.0,
        h = size.1,
    )
}

const KEY_LIGHT: &str = r#"
[[lights]]
type = "point"
position = [2.0, 3.0, 2.0]
intensity = [1.0, 1.0, 1.0]
attenuation = [1.0, 0.1, 0.02]
"#;

fn look_at(eye: [f64; 3], center: [f64; 3], up: [f64; 3], near: f64) -> String {
    format!(
        r#"
[camera]
type = "look-at"
projection = "perspective"
eye = {eye:?}
center = {center:?}
up = {up:?}
window = [-0.4, -0.3, 0.4, 0.3]
near = {near:?}
far = 30.0
"#
    )
}

/// compute and graphics pick the same triangle everywhere and agree in
/// colour within 2/255; the oracle covers the same pixels.
fn assert_agree(name: &str, text: &str) {
    let s = scene(text);
    let r = render_all(name, &s);
    let mismatch = visibility_mismatch(&r.compute, &r.graphics);
    assert_eq!(mismatch.len(), 0, "{name}: visible triangle differs");
    let f = mesh_figures(&r.compute.frame.image, &r.graphics.frame.image, |_| false);
    assert!(f.max_channel_diff <= 2, "{name}: {}", f.summary());
    let c = |f: &MeshFrame| -> Vec<bool> {
        f.visible
            .as_ref()
            .unwrap()
            .iter()
            .map(|&t| t != NO_TRIANGLE)
            .collect()
    };
    assert_eq!(
        c(&r.compute),
        c(&r.cpu),
        "{name}: coverage differs from the oracle"
    );
}

#[test]
fn cases_that_already_held_keep_holding() {
    // The camera inside the sphere: triangles all around, behind the eye.
    assert_agree(
        "inside",
        &lit_scene(
            (64, 48),
            &look_at([0.1, 0.05, 0.2], [1.0, 0.0, -2.0], [0.0, 1.0, 0.0], 0.05),
            KEY_LIGHT,
            "",
        ),
    );
    // w ~ 0: a near plane 1e-9 from the eye, geometry crossing the eye plane.
    assert_agree(
        "w-near-zero",
        &lit_scene(
            (64, 48),
            &look_at([0.0, 0.2, 1.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0], 1e-9),
            KEY_LIGHT,
            "",
        ),
    );
    // VUP a hair (1e-6 rad) from the VPN.
    assert_agree(
        "vup-near-vpn",
        &lit_scene(
            (64, 48),
            &look_at([0.0, 5.0, 0.0], [0.0, 0.0, 0.0], [1e-6, 1.0, 0.0], 1.0),
            KEY_LIGHT,
            "",
        ),
    );
    // An oblique, off-axis PHIGS parallel projection.
    let phigs = r#"
[camera]
type = "phigs"
projection = "parallel"
vrp = [0.0, 0.0, 0.0]
vpn = [0.3, 0.4, 1.0]
vup = [0.0, 1.0, 0.0]
prp = [0.9, 0.6, 3.0]
window = [-1.6, -1.2, 1.9, 1.4]
d = 0.0
f = 3.0
b = -3.0
"#;
    assert_agree("phigs-oblique", &lit_scene((64, 48), phigs, KEY_LIGHT, ""));
    // 301 small transforms composed into one matrix.
    let chain: Vec<String> = (0..301)
        .map(|k| match k % 3 {
            0 => "{ rotate_y = 1.19 }".to_string(),
            1 => "{ translate = [0.0001, -0.0002, 0.0001] }".to_string(),
            _ => "{ rotate = 0.7, axis = [1.0, 1.0, 0.0], through = [0.0, 0.1, 0.0] }".to_string(),
        })
        .collect();
    let eye = look_at([0.5, 1.5, 4.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1.0);
    assert_agree(
        "chain-301",
        &lit_scene((64, 48), &eye, KEY_LIGHT, &chain.join(", ")),
    );
    // Degenerate lights: zero intensity, a light inside the sphere, a
    // spot with a 90-degree cone and exponent 0, no attenuation at all.
    let odd = r#"
[[lights]]
type = "point"
position = [0.0, 0.0, 0.0]
intensity = [0.0, 0.0, 0.0]

[[lights]]
type = "point"
position = [0.1, 0.1, 0.1]
intensity = [1.0, 1.0, 1.0]
attenuation = [0.0, 0.0, 0.0]

[[lights]]
type = "spot"
position = [0.0, 3.0, 0.0]
direction = [0.0, -1.0, 0.0]
exponent = 0
cutoff = 90
intensity = [0.5, 0.5, 0.5]
"#;
    assert_agree("degenerate-lights", &lit_scene((64, 48), &eye, odd, ""));
    // 240 lights.
    let many: String = (0..240)
        .map(|k| {
            let a = k as f64 * 0.37;
            format!(
                "[[lights]]\ntype = \"point\"\nposition = [{:?}, 2.0, {:?}]\nintensity = [0.01, 0.01, 0.01]\n",
                3.0 * a.cos(),
                3.0 * a.sin()
            )
        })
        .collect();
    assert_agree("240-lights", &lit_scene((48, 36), &eye, &many, ""));
    // 1x1 and 4096x16 targets.
    assert_agree("one-pixel", &lit_scene((1, 1), &eye, KEY_LIGHT, ""));
    assert_agree("wide", &lit_scene((4096, 16), &eye, KEY_LIGHT, ""));
}

/// A soup of `n` seeded random triangles in [-1, 1]^3 as OBJ text: they
/// cross each other everywhere (depth order decided along intersection
/// lines by the last bits), face both ways, and every fourth one is
/// repeated with its vertices rotated, a coplanar twin set up from another
/// first vertex.
fn soup(seed: u64, n: usize) -> String {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut obj = String::new();
    let mut faces = String::new();
    let mut v = 0;
    for k in 0..n {
        let p: Vec<[f64; 3]> = (0..3)
            .map(|_| [0; 3].map(|_| rng.random_range(-1.0..1.0)))
            .collect();
        for q in &p {
            obj.push_str(&format!("v {:?} {:?} {:?}\n", q[0], q[1], q[2]));
        }
        faces.push_str(&format!("f {} {} {}\n", v + 1, v + 2, v + 3));
        if k % 4 == 0 {
            faces.push_str(&format!("f {} {} {}\n", v + 2, v + 3, v + 1));
        }
        v += 3;
    }
    obj + &faces
}

#[test]
fn random_triangle_soups_pick_the_same_triangle_on_both_paths() {
    let dir = failure_dir().join("soups");
    std::fs::create_dir_all(&dir).unwrap();
    for seed in 0..6u64 {
        let path = dir.join(format!("soup-{seed}.obj"));
        std::fs::write(&path, soup(seed, 300)).unwrap();
        let text = format!(
            r#"
width = 96
height = 72
background = [0, 0, 0, 255]
shading = "flat"
culling = "none"
ambient = [1.0, 1.0, 1.0]

[camera]
type = "look-at"
projection = "{projection}"
eye = [0.4, 0.7, 3.1]
center = [0.0, 0.0, 0.0]
window = [-0.5, -0.375, 0.5, 0.375]
near = {near:?}
far = 6.0

[[objects]]
mesh = {{ type = "obj", path = "{path}" }}
"#,
            projection = if seed % 2 == 0 {
                "perspective"
            } else {
                "parallel"
            },
            near = if seed % 2 == 0 { 1.5 } else { -2.0 },
            path = path.display(),
        );
        let s = scene(&text);
        let r = render_all(&format!("soup-{seed}"), &s);
        let mismatch = visibility_mismatch(&r.compute, &r.graphics);
        let oracle = visibility_mismatch(&r.compute, &r.cpu);
        eprintln!(
            "soup {seed}: {} covered, compute vs graphics {}, vs cpu {}",
            covered(&r.graphics),
            mismatch.len(),
            oracle.len()
        );
        assert_eq!(
            mismatch,
            Vec::<usize>::new(),
            "soup {seed}: visible triangle differs"
        );
        assert_oracle_differs_only_at_ties(&s, &oracle);
    }
}

#[test]
fn every_pair_agrees_1e15_from_the_origin() {
    // So far out that f64 itself rounds the scene (to 1/8 unit), yet every
    // path, the oracle included, works relative to the camera and agrees.
    let s = scene(&far_away(1e15));
    let mut g = gpu();
    let c = trazo::compare::compare_mesh(g.inner(), &s).unwrap();
    for p in &c.pairs {
        assert!(p.pass, "{} vs {}: {}", p.a, p.b, p.figures.summary());
    }
}

#[test]
fn more_lights_than_a_shader_loop_may_run_is_an_error() {
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nintensity = [0.001, 0.001, 0.001]\n";
    let eye = look_at([0.5, 1.5, 4.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1.0);
    let ok = lit_scene((8, 8), &eye, &light.repeat(4096), "");
    assert_eq!(scene(&ok).lights.len(), 4096);
    let text = lit_scene((8, 8), &eye, &light.repeat(4097), "");
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let err = file3d::parse(&text, "lights.toml", &assets, &LIMITS)
        .expect_err("4097 lights are refused")
        .to_string();
    assert!(
        err.contains("lights.toml") && err.contains("lights: at most 4096 lights"),
        "{err}"
    );
}

#[test]
fn visibility_ids_are_reported_only_when_asked_for() {
    let s = scene(&far_away(0.0));
    let mut r = common::renderer();
    for kind in ["compute", "graphics"] {
        let plain = r.render_mesh(kind, &s, Variant::Specialised).unwrap();
        assert!(plain.visible.is_none(), "{}: ids without asking", kind);
        r.report_visibility(true);
        let with = r.render_mesh(kind, &s, Variant::Specialised).unwrap();
        r.report_visibility(false);
        assert_eq!(
            plain.frame.image, with.frame.image,
            "{}: ids change the image",
            kind
        );
        assert!(covered(&with) > 1000, "{}", kind);
    }
    assert_eq!(r.gpu().validation_messages(), 0);
}
