//! The strategy seam itself: a strategy registered through the public API
//! joins `compare`; resident data is uploaded once while a scene is
//! unchanged (a counter, not a timing); every registered strategy is
//! listed and refuses what it does not draw with a typed error.

mod common;

use common::{assert_same, gpu, scene};
use trazo::bench::workload;
use trazo::compare::{compare_flat, compare_mesh};
use trazo::gpu::{Gpu, GpuError, GpuResult};
use trazo::raster::strategy::{
    Context, Drawn, Draws, Job, Lines, RasterStrategy, Runs, StrategyInfo, BUILTIN,
};
use trazo::render::Variant;
use trazo::scene::{Line, LineAlgorithm, Shape};

/// The simplest strategy there is: it draws 2D scenes on the host with the
/// oracle's own code.
struct HostCopy;

impl RasterStrategy for HostCopy {
    fn draw(&mut self, _cx: &mut Context<'_>, job: &Job<'_>) -> GpuResult<Drawn> {
        let Job::Flat { scene, lines_as } = job else {
            unreachable!("declares no meshes, so the renderer never asks")
        };
        Ok(Drawn::Host {
            image: trazo::raster::cpu::render(&scene.with_lines_as(*lines_as)),
            ms: 0.0,
            visible: None,
        })
    }

    fn destroy(self: Box<Self>, _gpu: &Gpu) {}
}

const HOST_COPY: StrategyInfo = StrategyInfo {
    name: "host-copy",
    about: "a test strategy",
    draws: Draws {
        lines: Lines::All,
        polygons: true,
        meshes: false,
        msaa: false,
        rays: false,
        circles: false,
    },
    runs: Runs::Device,
};

fn lines_scene() -> trazo::scene::Scene2D {
    let shapes = LineAlgorithm::ALL
        .iter()
        .enumerate()
        .map(|(i, &algorithm)| {
            Shape::Line(Line {
                from: [2 * 256 + 128, (3 + 5 * i as i32) * 256 + 128],
                to: [40 * 256 + 128, (9 + 5 * i as i32) * 256 + 128],
                algorithm,
                color: [200, 10 * i as u8, 50],
            })
        })
        .collect();
    scene(48, 32, shapes)
}

#[test]
fn a_strategy_registered_through_the_seam_joins_compare() {
    // Its own renderer (registering changes it), validation on.
    let mut r = common::renderer();
    r.register(HOST_COPY, Box::new(HostCopy)).unwrap();
    assert!(r.strategies().iter().any(|s| s.name == "host-copy"));
    // Names are unique.
    let again = r.register(HOST_COPY, Box::new(HostCopy));
    assert!(matches!(again, Err(GpuError::Limit(m)) if m.contains("host-copy")));
    let s = lines_scene();
    let c = compare_flat(&mut r, &s).unwrap();
    assert!(c.frame("host-copy").is_some());
    let with_it: Vec<_> = c
        .pairs
        .iter()
        .filter(|p| p.a.starts_with("host-copy") || p.b.starts_with("host-copy"))
        .collect();
    // Paired with every other strategy (graphics through its Bresenham
    // frame), and exact.
    let flat = r.strategies().iter().filter(|s| s.draws.flat()).count();
    assert_eq!(with_it.len(), flat - 1, "{:?}", c.pairs);
    assert!(
        with_it.iter().all(|p| p.differing_pixels == 0),
        "{with_it:?}"
    );
    assert!(c
        .pairs
        .iter()
        .any(|p| p.a == "graphics" && p.b == "host-copy-bresenham"
            || p.b == "graphics" && p.a == "host-copy-bresenham"));
    // It draws no meshes: a 3D compare leaves it out, saying so.
    let s3 = workload::grid_mesh(8, 50.0, 32, 32).unwrap();
    let c3 = compare_mesh(&mut r, &s3).unwrap();
    let skipped = c3
        .skipped
        .iter()
        .find(|s| s.strategy == "host-copy")
        .unwrap();
    assert!(skipped.reason.contains("3D meshes"), "{}", skipped.reason);
    assert!(c3.ok());
}

#[test]
fn every_builtin_is_listed_once_and_refuses_what_it_does_not_draw() {
    let mut g = gpu();
    let names = g.strategies();
    let builtin: Vec<_> = BUILTIN.iter().map(|r| r.info.name).collect();
    assert_eq!(names, builtin);
    let mut sorted = names.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len(), "{names:?}");
    let s = lines_scene();
    for info in g.inner().strategies() {
        let drawn = g.inner().render(info.name, &s, None);
        match info.draws.lines {
            Lines::All => {
                drawn.unwrap();
            }
            Lines::BresenhamOnly | Lines::None => {
                assert!(
                    matches!(drawn, Err(GpuError::Unsupported { strategy, .. }) if strategy == info.name),
                    "{}",
                    info.name
                );
            }
        }
    }
    let unknown = g.inner().render("no-such-strategy", &s, None);
    assert!(
        matches!(&unknown, Err(GpuError::UnknownStrategy { known, .. }) if known.contains("compute")),
        "{unknown:?}"
    );
}

#[test]
fn an_unchanged_scene_is_uploaded_once_per_strategy() {
    let mut g = gpu();
    let flat = workload::flat_triangles(300, 20.0, 64, 64, 7);
    let mut changed = flat.clone();
    changed.shapes.truncate(299);
    let space = workload::grid_mesh(300, 20.0, 64, 64).unwrap();
    for name in g.device_strategies() {
        let r = g.inner();
        let draws = r.strategy(name).unwrap().draws;
        if draws.flat() {
            let before = r.uploads();
            let first = r.render(name, &flat, None).unwrap();
            let after_first = r.uploads();
            let second = r.render(name, &flat, None).unwrap();
            let after_second = r.uploads();
            assert!(
                after_first.uploads > before.uploads,
                "{name}: nothing uploaded"
            );
            assert_eq!(
                after_second, after_first,
                "{name}: the unchanged scene was uploaded again"
            );
            assert_same(name, ("first", &first.image), ("second", &second.image));
            r.render(name, &changed, None).unwrap();
            assert!(
                r.uploads().uploads > after_second.uploads,
                "{name}: a change was not uploaded"
            );
        }
        if draws.meshes || draws.rays {
            r.render_mesh(name, &space, Variant::Specialised).unwrap();
            let once = r.uploads();
            r.render_mesh(name, &space, Variant::Specialised).unwrap();
            assert_eq!(
                r.uploads(),
                once,
                "{name}: the unchanged 3D scene was uploaded again"
            );
        }
    }
}

#[test]
fn the_gpu_geometry_stage_uploads_an_unchanged_scene_once() {
    use trazo::raster::geometry::GeometryStage;
    let mut g = gpu();
    let r = g.inner();
    r.set_geometry(GeometryStage::Gpu).unwrap();
    let s = workload::grid_mesh(300, 20.0, 64, 64).unwrap();
    let first = r.render_mesh("graphics", &s, Variant::Specialised);
    let after_first = r.uploads();
    let second = r.render_mesh("graphics", &s, Variant::Specialised);
    let after_second = r.uploads();
    let mut moved = s.clone();
    moved.objects[0].transform = glam::DMat4::from_translation(glam::DVec3::new(1.5, 0.0, 0.0));
    let third = r.render_mesh("graphics", &moved, Variant::Specialised);
    let after_third = r.uploads();
    r.set_geometry(GeometryStage::Cpu).unwrap();
    let (first, second) = (first.unwrap(), second.unwrap());
    assert_eq!(first.geometry, GeometryStage::Gpu);
    assert_eq!(
        after_second, after_first,
        "the unchanged scene was uploaded again"
    );
    assert_same(
        "gpu-geometry",
        ("first", &first.frame.image),
        ("second", &second.frame.image),
    );
    // A moved object changes its matrix, per-frame data: the meshes stay.
    // (Moved partly out of the window, its clipped triangles outgrow the
    // output buffers, which grow once.)
    let third = third.unwrap();
    let moved_by = after_third.since(&after_second);
    assert_eq!(
        (moved_by.uploads, moved_by.per_frame, moved_by.allocations),
        (1, 1, 1),
        "a moved object: {moved_by:?}"
    );
    assert_eq!(moved_by.scene_bytes(), 0, "the meshes were uploaded again");
    assert_ne!(
        third.frame.image, first.frame.image,
        "the object did not move"
    );
    let host = r
        .render_mesh("graphics", &moved, Variant::Specialised)
        .unwrap();
    assert_same(
        "gpu-geometry-moved",
        ("gpu stage", &third.frame.image),
        ("host stage", &host.frame.image),
    );
}
