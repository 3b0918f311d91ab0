//! The host ray cast (f64, watertight) against the rasterizers' visibility
//! on mesh scenes: the same material at every pixel away from edges.

mod common;

use trazo::geom::stage;
use trazo::ray::cast::{cast_meshes, MISS};
use trazo::render::{cpu_mesh, Variant};

fn half(file: &str) -> trazo::scene::space::Scene3D {
    let mut m = common::mesh_scene(&std::fs::read_to_string(file).unwrap());
    m.width /= 2;
    m.height /= 2;
    m.viewport.x /= 2.0;
    m.viewport.y /= 2.0;
    m.viewport.width /= 2.0;
    m.viewport.height /= 2.0;
    m
}

#[test]
fn rays_see_what_the_rasterizers_see_away_from_edges() {
    for file in [
        "assets/spheres-gouraud.toml",
        "assets/obj-models.toml",
        "assets/oblique.toml",
        "assets/default.toml",
    ] {
        let scene = half(file);
        let geometry = stage::run(&scene);
        let visible = cpu_mesh(&scene, Variant::Specialised).visible.unwrap();
        let raster: Vec<u32> = visible
            .iter()
            .map(|&v| {
                if v == u32::MAX {
                    MISS
                } else {
                    geometry.triangles[v as usize].material
                }
            })
            .collect();
        let traced = cast_meshes(&scene);
        let (w, h) = (scene.width as i64, scene.height as i64);
        let at = |x: i64, y: i64| raster[(y * w + x) as usize];
        let (mut differ, mut interior) = (0, Vec::new());
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if traced.material[i] == raster[i] {
                    continue;
                }
                differ += 1;
                // An edge pixel: a neighbour shows something else.
                let edge = [(-1, 0), (1, 0), (0, -1), (0, 1)].iter().any(|(dx, dy)| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx < 0 || ny < 0 || nx >= w || ny >= h || at(nx, ny) != raster[i]
                });
                if !edge {
                    interior.push((x, y, raster[i], traced.material[i]));
                }
            }
        }
        let covered = raster.iter().filter(|&&m| m != MISS).count();
        eprintln!("{file}: {differ} of {covered} covered pixels differ, all on edges");
        assert!(covered > 100, "{file}: the scene must draw something");
        assert!(interior.is_empty(), "{file}: away from edges: {interior:?}");
    }
}
