//! Textures: perspective-correct texture coordinates on a steep quad, the
//! same texels on every path, nearest sampling against the oracle, and a
//! missing texture as bad input.

mod common;

use std::process::Command;
use std::sync::Arc;

use common::{gpu, mesh_scene};
use glam::{DMat4, DVec2, DVec3, DVec4};
use image::RgbaImage;
use trazo::compare::compare_mesh;
use trazo::raster::cpu::explain::{Oracle, TEXEL_MARGIN};
use trazo::render::{cpu_mesh, Variant};
use trazo::scene::mesh::{Mesh, MeshTriangle};
use trazo::scene::space::Scene3D;
use trazo::scene::texture::{Filter, MaterialTexture, Texture};
use trazo::shade::texture::{nearest_edge_distance, surface_uv};

/// Texels of the coordinate texture: red 4i, green 4j for texel (i, j).
const SIZE: u32 = 64;

fn coordinate_texture() -> Texture {
    let texels = (0..SIZE * SIZE)
        .map(|k| [(4 * (k % SIZE)) as u8, (4 * (k / SIZE)) as u8, 128, 255])
        .collect();
    Texture::from_rgba("coordinates", SIZE, SIZE, texels)
}

/// An 8 x 8 checkerboard of black and white texels.
fn checkerboard() -> Texture {
    let texels = (0..64)
        .map(|k| {
            if (k % 8 + k / 8) % 2 == 0 {
                [0, 0, 0, 255]
            } else {
                [255; 4]
            }
        })
        .collect();
    Texture::from_rgba("checkerboard", 8, 8, texels)
}

/// The floor quad y = 0, x in [-1, 1], z in [Z_FAR, Z_NEAR], with
/// u = (x + 1) / 2 and v = REPEAT (Z_NEAR - z) / (Z_NEAR - Z_FAR).
const Z_NEAR: f64 = 1.0;
const Z_FAR: f64 = -6.0;
const REPEAT: f64 = 4.0;

fn floor_uv(x: f64, z: f64) -> DVec2 {
    DVec2::new((x + 1.0) / 2.0, REPEAT * (Z_NEAR - z) / (Z_NEAR - Z_FAR))
}

fn floor_mesh() -> Mesh {
    let corners = [(-1.0, Z_NEAR), (1.0, Z_NEAR), (1.0, Z_FAR), (-1.0, Z_FAR)];
    let positions: Vec<DVec3> = corners
        .iter()
        .map(|&(x, z)| DVec3::new(x, 0.0, z))
        .collect();
    let uv: Vec<DVec2> = corners.iter().map(|&(x, z)| floor_uv(x, z)).collect();
    let tri = |p: [u32; 3]| MeshTriangle {
        positions: p,
        normals: [0; 3],
        material: 0,
    };
    Mesh {
        positions,
        normals: vec![DVec3::Y],
        triangles: vec![tri([0, 1, 2]), tri([0, 2, 3])],
        uvs: vec![[uv[0], uv[1], uv[2]], [uv[0], uv[2], uv[3]]],
    }
}

/// The floor seen at a grazing angle from 0.5 above it (the near edge is
/// clipped by the near plane); lit by the ambient term alone with Ka = 1,
/// so every pixel's colour is its texel's.
fn steep_floor(texture: Texture, filter: Filter, mipmaps: bool, lit: bool) -> Scene3D {
    let light = if lit {
        "[[lights]]\ntype = \"directional\"\ndirection = [0.3, -1.0, -0.2]\nintensity = [0.6, 0.6, 0.6]\n"
    } else {
        ""
    };
    let (ambient, kd) = if lit { ("0.5", "0.6") } else { ("1.0", "0.0") };
    let text = format!(
        r#"
width = 64
height = 64
background = [0, 0, 0, 0]
ambient = [{ambient}, {ambient}, {ambient}]
culling = "none"
[camera]
type = "look-at"
projection = "perspective"
eye = [0.2, 0.5, 2.0]
center = [0.0, 0.0, -2.0]
window = [-0.6, -0.6, 0.6, 0.6]
near = 1.2
far = 20.0
[materials.m]
ka = [1.0, 1.0, 1.0]
kd = [{kd}, {kd}, {kd}]
{light}
[[objects]]
material = "m"
mesh = {{ type = "box", size = [1.0, 1.0, 1.0] }}
"#
    );
    let mut scene = mesh_scene(&text);
    scene.objects[0].mesh = floor_mesh();
    scene.objects[0].transform = DMat4::IDENTITY;
    scene.textures = vec![Arc::new(texture)];
    scene.materials[0].texture = Some(MaterialTexture {
        texture: 0,
        filter,
        mipmaps,
    });
    scene
}

/// Where the ray through pixel (x, y)'s centre meets the floor, and the
/// floor's uv there, in f64 from the camera alone (not from the geometry
/// stage's triangles); None where it misses the quad.
fn ray_uv(scene: &Scene3D, x: u32, y: u32) -> Option<DVec2> {
    let ndc = DVec2::new(
        (f64::from(x) + 0.5) / f64::from(scene.width) * 2.0 - 1.0,
        1.0 - (f64::from(y) + 0.5) / f64::from(scene.height) * 2.0,
    );
    let inv = scene.camera.clip_from_relative().inverse();
    let at = |z: f64| {
        let p = inv * DVec4::new(ndc.x, ndc.y, z, 1.0);
        p.truncate() / p.w + scene.camera.origin
    };
    let (a, b) = (at(1.0), at(0.5));
    let t = a.y / (a.y - b.y);
    if t.is_nan() || t <= 0.0 {
        return None;
    }
    let p = a + (b - a) * t;
    let inside = p.x.abs() < 1.0 && p.z > Z_FAR && p.z < Z_NEAR;
    inside.then(|| floor_uv(p.x, p.z))
}

/// The device strategies that draw meshes.
fn mesh_strategies(g: &mut common::Gpu) -> Vec<&'static str> {
    let names = g.device_strategies();
    names
        .into_iter()
        .filter(|n| g.inner().strategy(n).unwrap().draws.meshes)
        .collect()
}

/// The texel index a pixel of the coordinate texture shows.
fn texel_shown(image: &RgbaImage, x: u32, y: u32) -> Option<[u32; 2]> {
    let p = image.get_pixel(x, y);
    (p[3] != 0).then(|| [u32::from(p[0]) / 4, u32::from(p[1]) / 4])
}

#[test]
fn a_steep_textured_quad_is_perspective_correct_on_every_path() {
    let scene = steep_floor(coordinate_texture(), Filter::Nearest, false, false);
    let mut g = gpu();
    let mut renders: Vec<(String, RgbaImage)> = Vec::new();
    for n in mesh_strategies(&mut g) {
        let f = g.render_mesh(n, &scene, Variant::Specialised);
        renders.push((n.to_string(), f.frame.image));
    }
    renders.push((
        "cpu".into(),
        cpu_mesh(&scene, Variant::Specialised).frame.image,
    ));
    let size = f64::from(SIZE);
    let (mut checked, mut near_edge) = (0, 0);
    for y in 0..scene.height {
        for x in 0..scene.width {
            let Some(uv) = ray_uv(&scene, x, y) else {
                continue;
            };
            // Snapping the vertices to 1/256 pixel moves uv by up to the
            // texels a pixel spans / 256; keep clear of texel edges by that
            // and a margin.
            let step = [(1, 0), (0, 1)]
                .iter()
                .filter_map(|&(dx, dy)| ray_uv(&scene, x + dx, y + dy))
                .map(|n| ((n - uv) * size).abs().max_element())
                .fold(0.0, f64::max);
            let t = (uv - uv.floor()) * size;
            let edge = (t - t.round()).abs().min_element();
            if edge < 0.02 + step / 128.0 || step == 0.0 {
                near_edge += 1;
                continue;
            }
            let expected = [t.x.floor() as u32, t.y.floor() as u32];
            for (name, image) in &renders {
                assert_eq!(
                    texel_shown(image, x, y),
                    Some(expected),
                    "{name}: pixel ({x}, {y}), uv {uv}"
                );
            }
            checked += 1;
        }
    }
    // Most of the floor is checked (the far rows, where a pixel spans many
    // texels, lie near some edge more often): on lavapipe 889 of 1175.
    assert!(
        3 * checked > 2 * (checked + near_edge),
        "checked {checked}, near an edge {near_edge}"
    );
}

#[test]
fn compute_and_graphics_pick_the_same_texels_with_the_same_weights() {
    let mut g = gpu();
    for (filter, mipmaps) in [
        (Filter::Nearest, false),
        (Filter::Bilinear, false),
        (Filter::Nearest, true),
        (Filter::Bilinear, true),
    ] {
        let scene = steep_floor(coordinate_texture(), filter, mipmaps, false);
        let reference = g
            .render_mesh("compute", &scene, Variant::Specialised)
            .frame
            .image;
        // The texture shows: many distinct colours.
        let colours: std::collections::HashSet<[u8; 4]> = reference.pixels().map(|p| p.0).collect();
        assert!(
            colours.len() > 200,
            "{filter:?} {mipmaps}: {} colours",
            colours.len()
        );
        for name in mesh_strategies(&mut g) {
            for variant in [Variant::Specialised, Variant::AllEffects] {
                let image = g.render_mesh(name, &scene, variant).frame.image;
                common::assert_same(
                    &format!("textures-{filter:?}-{mipmaps}"),
                    ("compute", &reference),
                    (name, &image),
                );
            }
        }
    }
}

#[test]
fn lit_textures_pass_every_comparison_rule() {
    let mut g = gpu();
    for (filter, mipmaps) in [(Filter::Nearest, false), (Filter::Bilinear, true)] {
        let scene = steep_floor(checkerboard(), filter, mipmaps, true);
        let c = compare_mesh(g.inner(), &scene).unwrap();
        for p in &c.pairs {
            assert!(
                p.pass,
                "{filter:?} {mipmaps}: {} vs {}: {}",
                p.a,
                p.b,
                p.figures.summary()
            );
        }
    }
}

#[test]
fn nearest_sampling_matches_the_oracle_exactly_off_texel_edges() {
    let mut g = gpu();
    // Face-on, each texel 8 x 8 pixels: no pixel centre is near an edge,
    // so every pixel is identical to the oracle's.
    let text = r#"
width = 64
height = 64
background = [0, 0, 0, 0]
ambient = [1.0, 1.0, 1.0]
[camera]
type = "look-at"
projection = "parallel"
eye = [0.0, 0.0, 5.0]
center = [0.0, 0.0, 0.0]
window = [-1.0, -1.0, 1.0, 1.0]
near = 1.0
far = 10.0
[materials.m]
ka = [1.0, 1.0, 1.0]
kd = [0.0, 0.0, 0.0]
[[objects]]
material = "m"
mesh = { type = "box", size = [2.0, 2.0, 0.5] }
"#;
    let mut square = mesh_scene(text);
    square.textures = vec![Arc::new(checkerboard())];
    square.materials[0].texture = Some(MaterialTexture {
        texture: 0,
        filter: Filter::Nearest,
        mipmaps: false,
    });
    let oracle = cpu_mesh(&square, Variant::Specialised).frame.image;
    let black = oracle.pixels().filter(|p| p.0 == [0, 0, 0, 255]).count();
    assert_eq!(black, 32 * 64, "half the face is black");
    for name in ["compute", "graphics"] {
        let image = g
            .render_mesh(name, &square, Variant::Specialised)
            .frame
            .image;
        common::assert_same("checker-face-on", ("cpu", &oracle), (name, &image));
    }
    // At a grazing angle, a GPU path differs from the oracle only where
    // the oracle's uv lies within TEXEL_MARGIN of a texel edge.
    let steep = steep_floor(coordinate_texture(), Filter::Nearest, false, false);
    let oracle_image = cpu_mesh(&steep, Variant::Specialised).frame.image;
    let geometry = trazo::geom::stage::run(&steep);
    let oracle = Oracle::new(&steep, &geometry.triangles);
    let (mut worst, mut differing): (f64, usize) = (0.0, 0);
    for name in ["compute", "graphics"] {
        let image = g
            .render_mesh(name, &steep, Variant::Specialised)
            .frame
            .image;
        for (i, (p, q)) in image.pixels().zip(oracle_image.pixels()).enumerate() {
            if p != q {
                let d = oracle.texel_edge_distance(i);
                assert!(
                    d <= TEXEL_MARGIN,
                    "{name}: pixel {i} differs {d} texels from an edge"
                );
                worst = worst.max(d);
                differing += 1;
            }
        }
    }
    println!(
        "{differing} pixels differ from the oracle; the largest texel-edge distance among them: {worst:e}"
    );
}

#[test]
fn the_oracle_texture_coordinates_follow_the_ray_cast() {
    // The f64 rule's uv (what the oracle samples at) against the ray cast,
    // at every covered pixel: within snapping (1/256 px) of a pixel step.
    let scene = steep_floor(coordinate_texture(), Filter::Nearest, false, false);
    let geometry = trazo::geom::stage::run(&scene);
    let vis = trazo::raster::cpu::mesh::visibility(&geometry.triangles, scene.width, scene.height);
    let mut compared = 0;
    for y in 0..scene.height {
        for x in 0..scene.width {
            let i = (y * scene.width + x) as usize;
            let (Some(expected), true) = (ray_uv(&scene, x, y), vis.covered(i)) else {
                continue;
            };
            let s = surface_uv(&geometry.triangles[vis.winner[i] as usize], x, y);
            let step = s.ddx.abs().max(s.ddy.abs()).max_element();
            let err = (s.uv - expected).abs().max_element();
            assert!(
                err <= step / 64.0 + 1e-9,
                "({x}, {y}): {} vs {expected}",
                s.uv
            );
            compared += 1;
        }
    }
    assert!(compared > 1000, "{compared}");
    // nearest_edge_distance is INFINITY for bilinear sampling.
    let bilinear = MaterialTexture {
        texture: 0,
        filter: Filter::Bilinear,
        mipmaps: false,
    };
    let s = surface_uv(&geometry.triangles[0], 32, 40);
    assert_eq!(
        nearest_edge_distance(&scene.textures[0], bilinear, &s),
        f64::INFINITY
    );
}

#[test]
fn an_unchanged_textured_scene_uploads_once() {
    let scene = steep_floor(checkerboard(), Filter::Bilinear, true, true);
    let mut g = gpu();
    for name in ["compute", "graphics", "binned"] {
        g.render_mesh(name, &scene, Variant::Specialised);
        let once = g.inner().uploads();
        g.render_mesh(name, &scene, Variant::Specialised);
        assert_eq!(g.inner().uploads(), once, "{name}");
    }
}

fn trazo(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_trazo"))
        .args(args)
        .env("TRAZO_VALIDATION", "1")
        .output()
        .expect("run trazo");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_missing_texture_is_bad_input_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("trazo-textures-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let scene = std::fs::read_to_string(assets.join("textured.toml")).unwrap();
    // A scene material naming a file that is not there.
    let missing = dir.join("missing.toml");
    std::fs::write(
        &missing,
        scene.replace("\"checker.png\"", "\"no-such.png\""),
    )
    .unwrap();
    for name in ["textured.obj", "checker.png"] {
        std::fs::copy(assets.join(name), dir.join(name)).unwrap();
    }
    // An MTL whose map_Kd names a missing file.
    let mtl = std::fs::read_to_string(assets.join("textured.mtl")).unwrap();
    std::fs::write(
        dir.join("textured.mtl"),
        mtl.replace("map_Kd checker.png", "map_Kd gone.png"),
    )
    .unwrap();
    let mtl_scene = dir.join("mtl.toml");
    std::fs::write(&mtl_scene, &scene).unwrap();
    // A file that is no image.
    std::fs::write(dir.join("garbage.png"), "not a png").unwrap();
    let garbage = dir.join("garbage.toml");
    std::fs::write(
        &garbage,
        scene.replace("\"checker.png\"", "\"garbage.png\""),
    )
    .unwrap();
    let out = dir.join("out.png");
    for (file, named, field) in [
        (&missing, "no-such.png", "materials.ball.texture"),
        (&mtl_scene, "gone.png", "(material `crate`).map_Kd"),
        (&garbage, "garbage.png", "materials.ball.texture"),
    ] {
        let (code, stderr) = trazo(&[
            "render",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(named) && stderr.contains(field), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert!(!out.exists());
}
