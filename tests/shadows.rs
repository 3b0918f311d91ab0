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

/// The three lights of the tests above in one scene: 1 + 1 + 6 faces.
fn three_lights() -> Scene3D {
    let mut scene = box_over_floor(DIRECTIONAL);
    for light in [SPOT, POINT] {
        scene.lights.push(box_over_floor(light).lights[0].clone());
    }
    scene
}

#[test]
fn maps_are_rendered_once_while_only_the_camera_moves() {
    let mut scene = three_lights();
    // Map sizes no other test uses, so nothing is cached yet.
    for l in &mut scene.lights {
        if let Some(s) = &mut l.shadow {
            s.map += 8;
        }
    }
    let orbit = trazo::scene::space::Animation {
        center: glam::DVec3::ZERO,
        axis: glam::DVec3::Y,
        degrees_per_frame: 20.0,
    };
    let camera = scene.camera;
    let mut g = gpu();
    for strategy in ["compute", "graphics"] {
        for frame in 0..4 {
            scene.camera = trazo::orbit::turned(&camera, &orbit, frame);
            let before = g.inner().shadow_stats();
            g.render_mesh(strategy, &scene, Variant::Specialised);
            let d = g.inner().shadow_stats().since(&before);
            let rendered = if frame == 0 { 8 } else { 0 };
            assert_eq!(
                (d.rendered, d.reused),
                (rendered, 8 - rendered),
                "{strategy}, frame {frame}"
            );
        }
    }
}

#[test]
fn a_move_re_renders_exactly_the_maps_it_affects() {
    let mut scene = three_lights();
    let mut g = gpu();
    let renders = |g: &mut common::Gpu, s: &Scene3D| {
        let before = g.inner().shadow_stats();
        g.render_mesh("compute", s, Variant::Specialised);
        let d = g.inner().shadow_stats().since(&before);
        (d.rendered, d.reused)
    };
    renders(&mut g, &scene);
    assert_eq!(renders(&mut g, &scene), (0, 8), "nothing moved");
    // The box moves within the floor's extent (so no fitted view changes):
    // the directional and the spot map see it, and of the point light's
    // cube only the face below the light (-Y), before and after.
    let shift = glam::DMat4::from_translation(glam::DVec3::new(0.2, 0.0, 0.1));
    scene.objects[1].transform = shift * scene.objects[1].transform;
    assert_eq!(renders(&mut g, &scene), (3, 5), "the box moved");
    assert_eq!(renders(&mut g, &scene), (0, 8), "and stayed");
    // A light moves: its own maps only (the point light's six faces).
    if let trazo::scene::space::LightKind::Point { position } = &mut scene.lights[2].kind {
        position.x += 0.1;
    }
    assert_eq!(renders(&mut g, &scene), (6, 2), "the point light moved");
}

/// A box resting on the floor, under a low directional light, with the
/// given bias settings.
fn resting(bias: &str) -> Scene3D {
    let mut scene = box_over_floor(&format!(
        "type = \"directional\"\ndirection = [-1.0, -0.6, 0.5]\nintensity = [0.8, 0.8, 0.8]\nshadows = true\nshadow_map = 128\n{bias}"
    ));
    // Down onto the floor.
    let drop = glam::DMat4::from_translation(glam::DVec3::new(0.0, -0.6, 0.0));
    scene.objects[1].transform = drop * scene.objects[1].transform;
    scene
}

#[test]
fn no_bias_shows_acne_too_much_shows_peter_panning_the_defaults_neither() {
    let mut g = gpu();
    let mut wrong = |bias: &str| {
        let scene = resting(bias);
        let s = states(&mut g, "compute", &scene);
        let m = misclassified(&scene, 0, &s);
        eprintln!("{bias:?}: {m:?}");
        m
    };
    // Acne: lit faces shadow themselves, far from any shadow's edge.
    let acne = wrong("shadow_bias = 0.0\nshadow_slope_bias = 0.0");
    // Peter-panning: 30 texel footprints of bias, and the shadow leaves
    // the box's foot. Those pixels lie in the contact band (the bias is
    // its width), so they are counted there.
    let peter = wrong("shadow_bias = 30.0");
    let defaults = wrong("");
    assert!(acne.outside_band > 50, "acne: {acne:?}");
    assert!(
        peter.in_band > defaults.in_band + 10,
        "peter-panning: {peter:?} against {defaults:?}"
    );
    assert_eq!(defaults.outside_band, 0, "the default bias: {defaults:?}");
}

#[test]
fn bad_shadow_keys_name_the_file_and_field() {
    let limits = trazo::scene::source::Limits {
        max_dimension: 4096,
    };
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/shadows.toml"))
        .unwrap();
    for (from, to, field) in [
        ("shadow_map = 128", "shadow_map = 8", "lights[1].shadow_map"),
        ("pcf = 3", "pcf = 0", "lights[2].pcf"),
        (
            "shadow_map = 128",
            "shadow_map = 128\nshadow_bias = -1.0",
            "lights[1].shadow_bias",
        ),
        (
            "shadow_map = 128",
            "shadow_map = 128\nshadow_slope_bias = nan",
            "lights[1].shadow_slope_bias",
        ),
        (
            "shadows = true\nshadow_map = 128",
            "shadow_map = 128",
            "lights[1].shadow_map",
        ),
        (
            "shading = \"phong\"",
            "shading = \"gouraud\"",
            "lights[0].shadows",
        ),
        (
            "degrees_per_frame = 15",
            "degrees_per_frame = inf",
            "animation.orbit.degrees_per_frame",
        ),
    ] {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let e = trazo::scene::file3d::parse(
            &text,
            "shadows.toml",
            std::path::Path::new("assets"),
            &limits,
        )
        .err()
        .unwrap_or_else(|| panic!("{to}: accepted"))
        .to_string();
        assert!(e.contains("shadows.toml") && e.contains(field), "{to}: {e}");
        assert!(!e.contains('\n'), "one line: {e}");
    }
}

#[test]
fn render_frames_writes_numbered_files_and_counts_the_maps() {
    let dir = std::env::temp_dir().join(format!("trazo-frames-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("orbit.png");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/shadows.toml");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_trazo"))
        .args([
            "--validate",
            "render",
            scene,
            "--frames",
            "3",
            "--stats",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for k in 0..3 {
        assert!(dir.join(format!("orbit-{k:04}.png")).is_file(), "frame {k}");
        let rendered = if k == 0 { 8 } else { 0 };
        let line = format!("shadow maps: {rendered} rendered, {} reused", 8 - rendered);
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(&format!("frame {k}:")) && l.contains(&line)),
            "frame {k}: {stdout}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
