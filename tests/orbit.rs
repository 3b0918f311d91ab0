//! The engine loop (`trazo::orbit`, run by examples/engine.rs): a resident
//! scene under a moving camera copies only per-frame data after the first
//! frame, and every frame is the image the host stage gives.

mod common;

use common::{assert_same, gpu};
use trazo::constants::{GEOMETRY_OBJECT_VEC4S, GEOMETRY_PARAM_VEC4S};
use trazo::geom::camera::CameraSpec;
use trazo::orbit::{self, Orbit};
use trazo::raster::geometry::GeometryStage;
use trazo::render::Variant;
use trazo::scene::file3d::{self, DEFAULT_SCENE};
use trazo::scene::source::Limits;
use trazo::scene::space::Scene3D;

/// The default scene at 64x48.
fn small_default() -> Scene3D {
    let text = DEFAULT_SCENE.replace("width = 320\nheight = 240", "width = 64\nheight = 48");
    assert_ne!(text, DEFAULT_SCENE);
    let limits = Limits {
        max_dimension: 4096,
    };
    file3d::parse(
        &text,
        "default.toml",
        std::path::Path::new("assets"),
        &limits,
    )
    .unwrap()
}

#[test]
fn the_orbit_starts_at_the_default_scenes_camera_and_comes_back() {
    let o = Orbit::around_default_scene(6);
    let scene = small_default();
    assert_eq!(
        CameraSpec::LookAt(o.look_at(0)).build().unwrap(),
        scene.camera
    );
    let turned = o.look_at(6);
    assert!((turned.eye - o.start.eye).length() < 1e-12, "{turned:?}");
    let half = o.look_at(3);
    assert!(
        (half.eye - glam::DVec3::new(0.0, 2.2, -6.5)).length() < 1e-12,
        "{half:?}"
    );
}

#[test]
fn a_moving_camera_rewrites_only_per_frame_data() {
    let mut g = gpu();
    let r = g.inner();
    let mut scene = small_default();
    let frames = 4;
    let o = Orbit::around_default_scene(frames);
    let out = orbit::run(r, "graphics", &mut scene, &o, frames).unwrap();
    assert_eq!(r.geometry(), GeometryStage::Cpu, "the stage is set back");
    assert_eq!(out.len(), frames);
    // What a camera move changes: the stage's camera parameters and object
    // matrices (f64), and the camera-relative lights.
    let view_bytes = 8 * 4 * u64::from(GEOMETRY_PARAM_VEC4S)
        + scene.objects.len() as u64 * 8 * 4 * u64::from(GEOMETRY_OBJECT_VEC4S);
    let lights = trazo::shade::pack::lights(&scene).len() as u64;
    for (k, f) in out.iter().enumerate() {
        assert_eq!(f.geometry, GeometryStage::Gpu);
        assert!(f.gpu_ms > 0.0 && f.passes.iter().any(|p| p.pass == "geometry emit"));
        let u = f.uploads;
        if k == 0 {
            continue;
        }
        assert_eq!(
            u.scene_bytes(),
            0,
            "frame {k}: scene data re-uploaded: {u:?}"
        );
        assert_eq!(u.allocations, 0, "frame {k}: {u:?}");
        assert_eq!((u.uploads, u.per_frame), (2, 2), "frame {k}: {u:?}");
        assert_eq!(u.per_frame_bytes, view_bytes + lights, "frame {k}: {u:?}");
        assert_ne!(
            f.image,
            out[k - 1].image,
            "frame {k}: the camera did not move"
        );
    }
    // The first frame has the meshes; the scene may have been resident
    // from an earlier test, so only the per-frame data is certain.
    assert!(out[0].uploads.per_frame >= 1 || out[0].uploads.scene_bytes() > 0);

    // Each frame is the image of the host stage for its camera (the GPU
    // stage is bit-identical, so the pipeline draws the same pixels).
    for (k, f) in out.iter().enumerate() {
        scene.camera = CameraSpec::LookAt(o.look_at(k)).build().unwrap();
        let host = r
            .render_mesh("graphics", &scene, Variant::Specialised)
            .unwrap();
        assert_eq!(host.geometry, GeometryStage::Cpu);
        assert_same(
            &format!("orbit-{k}"),
            ("gpu stage", &f.image),
            ("host stage", &host.frame.image),
        );
    }

    // The host stage re-uploads the camera's screen triangles every frame.
    let host = orbit::run(r, "compute", &mut scene, &o, 2).unwrap();
    assert_eq!(host[1].geometry, GeometryStage::Cpu);
    assert!(host[1].uploads.scene_bytes() > 0, "{:?}", host[1].uploads);
}
