//! CSG by voxels on the GPU (`voxels`, `voxels-octree`): the device's
//! march against the host's (`ray::voxel`), hit for hit, and the classic
//! part against the exact ray cast as the resolution grows. The casters
//! are not in `strategy::BUILTIN`, so the tests register them.

mod common;

use trazo::bench::accuracy::csg::{agreement, at_resolution, scenes};
use trazo::raster::voxels::{self, host_march, march_on_device, March};
use trazo::ray::cast::MISS;
use trazo::ray::render;
use trazo::render::Variant;
use trazo::scene::space::Scene3D;

fn register(g: &mut common::Gpu) {
    for reg in [&voxels::REGISTRATION, &voxels::REGISTRATION_OCTREE] {
        if g.inner().strategy(reg.info.name).is_err() {
            let made = (reg.make)(g.inner().gpu()).unwrap();
            g.inner().register(reg.info, made).unwrap();
        }
    }
}

/// The classic part alone, 64 x 42.
fn part() -> Scene3D {
    scenes(64, 42).unwrap().remove(0).1
}

#[test]
fn the_device_marches_to_the_hosts_voxel_at_the_hosts_t() {
    let mut g = common::gpu();
    for n in [16, 64] {
        let scene = at_resolution(&part(), n);
        for march in [March::Grid, March::Octree] {
            let device = march_on_device(g.inner().gpu(), &scene, march).unwrap();
            let host = host_march(&scene, march);
            assert_eq!(device.truncated, 0, "{march:?} at {n}");
            let hits = host.iter().filter(|h| h.is_some()).count();
            assert!(hits > 50, "{march:?} at {n}: {hits} hits");
            // Exactly, t bit for bit: the same operations in f64 on both
            // sides (lavapipe, Mesa 22.3.6).
            for (i, (d, h)) in device.pixels.iter().zip(&host).enumerate() {
                assert_eq!(d, h, "{march:?} at {n}, pixel {i}");
            }
        }
    }
}

#[test]
fn the_classic_part_converges_to_the_exact_cast_as_voxels_shrink() {
    let mut g = common::gpu();
    let base = part();
    let exact = render::render(&base);
    let mut seen = Vec::new();
    for n in [8, 16, 32] {
        let scene = at_resolution(&base, n);
        for march in [March::Grid, March::Octree] {
            let m = march_on_device(g.inner().gpu(), &scene, march).unwrap();
            let pixels: Vec<(u32, f64)> = m
                .pixels
                .iter()
                .map(|p| p.map_or((MISS, f64::INFINITY), |p| (p.object, p.t)))
                .collect();
            seen.push((n, march, agreement(&scene, &exact, &pixels)));
        }
    }
    eprintln!("(voxels, march, agreement): {seen:?}");
    // The grid and the octree hold the same voxels: the same pixels.
    for pair in seen.chunks(2) {
        assert_eq!(pair[0].2.differing, pair[1].2.differing, "{seen:?}");
        assert!((pair[0].2.mean_depth - pair[1].2.mean_depth).abs() < 1e-9);
    }
    let grid: Vec<_> = seen.iter().filter(|s| s.1 == March::Grid).collect();
    for w in grid.windows(2) {
        assert!(w[1].2.differing < w[0].2.differing, "{seen:?}");
        assert!(w[1].2.mean_depth < w[0].2.mean_depth, "{seen:?}");
    }
    // On average within a voxel's diagonal (the part's box is 1.6 wide, so
    // 1.6 sqrt(3) / n); grazing rays may go deeper.
    for (n, _, a) in &seen {
        assert!(
            a.mean_depth < 1.6 * 3f64.sqrt() / f64::from(*n),
            "{n}: {a:?}"
        );
    }
}

#[test]
fn the_voxel_strategies_draw_what_they_march_with_every_other_object_cast_exactly() {
    let mut g = common::gpu();
    register(&mut g);
    // The whole csg-part scene: the voxelised part, an exact torus and an
    // exact ellipsoid (cast as `rays` casts them).
    let file = common::mesh_scene(&std::fs::read_to_string("assets/csg-part.toml").unwrap());
    let scene = trazo::bench::accuracy::scenes::scaled(file, 48, 32);
    for (name, march) in [("voxels", March::Grid), ("voxels-octree", March::Octree)] {
        let frame = g
            .inner()
            .render_mesh(name, &scene, Variant::Specialised)
            .unwrap();
        let probe = march_on_device(g.inner().gpu(), &scene, march).unwrap();
        let bg = scene.background;
        let covered = |i: usize| frame.frame.image.as_raw()[i * 4..i * 4 + 4] != bg;
        for (i, p) in probe.pixels.iter().enumerate() {
            assert_eq!(covered(i), p.is_some(), "{name}: pixel {i}");
        }
        // The exact primitives are where the exact cast puts them.
        let exact = render::render(&scene);
        for (i, p) in probe.pixels.iter().enumerate() {
            let object = p.map_or(MISS, |p| p.object);
            if object != 0 && exact.object[i] != 0 {
                assert_eq!(object, exact.object[i], "{name}: pixel {i}");
            }
        }
        assert!(probe
            .pixels
            .iter()
            .any(|p| p.is_some_and(|p| p.object == 1)));
    }
}
