//! The GPU ray caster (`rays`) against the host's f64 ray cast
//! (`ray::render`): the same rays, tests and tie rule, so coverage must be
//! identical and colours within the f32 lighting bound.

mod common;

use trazo::compare::SHADING_BOUND;
use trazo::ray::render;
use trazo::render::Variant;
use trazo::scene::space::Scene3D;

fn scaled(file: &str, factor: u32) -> Scene3D {
    let mut m = common::mesh_scene(&std::fs::read_to_string(file).unwrap());
    m.width /= factor;
    m.height /= factor;
    let f = f64::from(factor);
    m.viewport.x /= f;
    m.viewport.y /= f;
    m.viewport.width /= f;
    m.viewport.height /= f;
    m
}

/// (pixels covered by one and not the other, covered pixels beyond the
/// shading bound).
fn against_host(scene: &Scene3D) -> (usize, usize) {
    let (coverage, shading, _) = common::rays_against_host(scene);
    (coverage, shading)
}

#[test]
fn the_gpu_ray_caster_sees_what_the_host_ray_caster_sees() {
    for (file, factor) in [
        ("assets/csg-part.toml", 3),
        ("assets/spheres-gouraud.toml", 8),
        ("assets/obj-models.toml", 8),
        ("assets/oblique.toml", 8),
    ] {
        let scene = scaled(file, factor);
        let start = std::time::Instant::now();
        let (coverage, shading) = against_host(&scene);
        eprintln!("{file}: {:?}", start.elapsed());
        eprintln!("{file}: coverage {coverage}, shading {shading}");
        assert_eq!(coverage, 0, "{file}");
        assert_eq!(shading, 0, "{file}");
    }
}

/// Two spheres of one tessellation at one place, the second in another
/// colour, with a third one's triangles in every tie: the hierarchy walks
/// each mesh in SAH order, not mesh order, yet every pixel must go to the
/// earlier object, as on the host.
#[test]
fn coincident_meshes_go_to_the_earlier_object_whatever_order_the_hierarchy_walks() {
    let text = r#"
width = 48
height = 36
background = [0, 0, 0]
[camera]
type = "look-at"
projection = "perspective"
eye = [0.3, 0.8, 5.0]
center = [0.0, 0.0, 0.0]
window = [-1.0, -0.75, 1.0, 0.75]
near = 2.0
far = 20.0
[[lights]]
type = "directional"
direction = [-0.3, -0.5, -1.0]
intensity = [1.0, 1.0, 1.0]
[materials.red]
kd = [0.9, 0.1, 0.1]
[materials.blue]
kd = [0.1, 0.1, 0.9]
[[objects]]
material = "red"
mesh = { type = "sphere", radius = 1.2, segments = 40, rings = 20 }
[[objects]]
material = "blue"
mesh = { type = "sphere", radius = 1.2, segments = 40, rings = 20 }
"#;
    let scene = common::mesh_scene(text);
    assert!(
        scene.objects[0].mesh.triangles.len() > 32 * 8,
        "deep enough for SAH splits"
    );
    let (coverage, shading) = against_host(&scene);
    assert_eq!((coverage, shading), (0, 0));
    let mut g = common::gpu();
    let image = g
        .inner()
        .render_mesh("rays", &scene, Variant::Specialised)
        .unwrap()
        .frame
        .image;
    let red = image.pixels().filter(|p| p.0[0] > p.0[2]).count();
    let blue = image.pixels().filter(|p| p.0[2] > p.0[0]).count();
    assert!(red > 300, "{red} red pixels");
    assert_eq!(blue, 0, "pixels won by the later, coincident sphere");
}

/// Stochastic sampling is the ray caster's natural anti-aliasing: jittered
/// and random samples (the accuracy issue's seeded generator) move every
/// pixel's ray off its centre. The device image must be the host cast's
/// image at the same sample positions, filtered the same way.
#[test]
fn jittered_and_random_rays_match_the_host_cast_at_the_same_samples() {
    use trazo::aa::method::Antialias;
    use trazo::aa::render::Accumulator;
    use trazo::aa::sampling::shifted_3d;
    let scene = scaled("assets/csg-part.toml", 4);
    let plain = render::render(&scene).image;
    let mut g = common::gpu();
    for method in ["jitter:3", "random:5:tent"] {
        let a = Antialias::new(method.parse().unwrap()).with_seed(7);
        let device = g
            .inner()
            .render_mesh_aa("rays", &scene, Variant::Specialised, &a)
            .unwrap();
        assert_eq!(device.samples_per_pixel, a.samples_per_pixel());
        let mut acc = Accumulator::new(scene.width, scene.height);
        for s in a.samples() {
            acc.add_weighted(
                &render::render(&shifted_3d(&scene, s.dx, s.dy)).image,
                s.weight,
            );
        }
        let host = acc.image();
        // Each sample within SHADING_BOUND with identical coverage (the test
        // above), so the filtered values are too; rounding the two averages
        // adds at most one more.
        let worst = device
            .image
            .pixels()
            .zip(host.pixels())
            .flat_map(|(a, b)| a.0.into_iter().zip(b.0).map(|(x, y)| x.abs_diff(y)))
            .max()
            .unwrap();
        assert!(
            worst <= SHADING_BOUND + 1,
            "{method}: {worst}/255 off the host"
        );
        let smoothed = device
            .image
            .pixels()
            .zip(plain.pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            smoothed > 50,
            "{method}: only {smoothed} pixels changed by sampling"
        );
        eprintln!("{method}: max {worst}/255 off the host, {smoothed} pixels anti-aliased");
    }
}
