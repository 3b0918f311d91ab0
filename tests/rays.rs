//! The GPU ray caster (`rays`) against the host's f64 ray cast
//! (`ray::render`): the same rays, tests and tie rule, so coverage must be
//! identical and colours within the f32 lighting bound.

mod common;

use trazo::compare::SHADING_BOUND;
use trazo::ray::cast::MISS;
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
    let mut g = common::gpu();
    let gpu = g
        .inner()
        .render_mesh("rays", scene, Variant::Specialised)
        .unwrap();
    let host = render::render(scene);
    let (mut coverage, mut shading) = (0, 0);
    let bg = scene.background;
    for (i, (a, b)) in gpu
        .frame
        .image
        .pixels()
        .zip(host.image.pixels())
        .enumerate()
    {
        let gpu_covered = a.0 != bg;
        let host_covered = host.object[i] != MISS;
        if gpu_covered != host_covered {
            coverage += 1;
        } else if a
            .0
            .iter()
            .zip(b.0)
            .any(|(x, y)| x.abs_diff(y) > SHADING_BOUND)
        {
            shading += 1;
        }
    }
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
