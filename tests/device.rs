//! Device lifetime: everything made is destroyed (the validation layer's leak
//! report at vkDestroyDevice counts as a message), and Vulkan-side failures
//! come back as `Err`, not panics.

mod common;

use common::renderer;
use trazo::gpu::GpuError;
use trazo::scene::file::{shapes_scene, Limits};
use trazo::scene::Scene2D;

#[test]
fn a_device_used_by_every_path_is_destroyed_without_leaks() {
    let mut r = renderer();
    assert!(r.gpu().info.validation, "tests need the validation layer");
    let counter = r.gpu().message_counter();
    let scene = shapes_scene(&Limits {
        max_dimension: 4096,
    })
    .unwrap();
    for kind in r.strategies().into_iter().filter(|k| k.draws.flat()) {
        r.render(
            kind.name,
            &scene,
            Some(trazo::scene::LineAlgorithm::Bresenham),
        )
        .unwrap();
    }
    // Every strategy (the ray casters too) on a 3D scene with an exact
    // solid and a mesh.
    let space = common::mesh_scene(
        r#"
width = 24
height = 16
[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 1.0, 5.0]
center = [0.0, 0.0, 0.0]
window = [-1.5, -1.0, 1.5, 1.0]
near = 2.0
far = 10.0
[[lights]]
type = "directional"
direction = [0.3, -1.0, -0.5]
intensity = [1.0, 1.0, 1.0]
[[objects]]
shape = { type = "sphere" }
[[objects]]
mesh = { type = "box", size = [4.0, 0.2, 4.0] }
transforms = [{ translate = [0.0, -1.2, 0.0] }]
"#,
    );
    for kind in r.strategies() {
        r.render_mesh(kind.name, &space, trazo::render::Variant::Specialised)
            .unwrap_or_else(|e| panic!("{}: {e}", kind.name));
    }
    // a size change replaces the target
    let small = Scene2D {
        width: 7,
        height: 5,
        ..scene.clone()
    };
    r.render("compute", &small, None).unwrap();
    r.render(
        "graphics",
        &small,
        Some(trazo::scene::LineAlgorithm::Bresenham),
    )
    .unwrap();
    drop(r);
    assert_eq!(
        counter.count(),
        0,
        "validation messages (leaks are reported at device destruction)"
    );
}

#[test]
fn impossible_targets_are_errors() {
    let mut r = renderer();
    let counter = r.gpu().message_counter();
    let max = r.gpu().info.max_image_dimension_2d;
    for (w, h) in [(0, 4), (4, 0), (max + 1, 4)] {
        let scene = Scene2D {
            width: w,
            height: h,
            background: [0, 0, 0],
            shapes: vec![],
            clip: None,
        };
        for kind in ["compute", "graphics"] {
            match r.render(kind, &scene, None) {
                Err(GpuError::Limit(msg)) => assert!(msg.contains("maxImageDimension2D"), "{msg}"),
                other => panic!(
                    "{w}x{h}: expected a limit error, got {:?}",
                    other.map(|_| ())
                ),
            }
        }
    }
    drop(r);
    assert_eq!(counter.count(), 0);
}

#[test]
fn an_empty_scene_is_its_background() {
    let mut r = renderer();
    let scene = Scene2D {
        width: 9,
        height: 3,
        background: [12, 34, 56],
        shapes: vec![],
        clip: None,
    };
    for kind in r.strategies().into_iter().filter(|k| k.draws.flat()) {
        let img = r.render(kind.name, &scene, None).unwrap().image;
        assert!(
            img.pixels().all(|p| p.0 == [12, 34, 56, 255]),
            "{}",
            kind.name
        );
    }
}
