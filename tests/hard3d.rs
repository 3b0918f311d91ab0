//! 3D hard cases that once broke trazo (issue "Hard cases"): scenes far
//! from the origin, extreme near/far ratios, z-fighting between surfaces
//! triangulated differently, identical overlapping objects, and meshes
//! larger than one storage-buffer binding. Visibility is compared as the
//! visible triangle per pixel, which the compute path must pick exactly as
//! the graphics pipeline (lavapipe) does.

mod common;

use std::path::Path;

use common::{failure_dir, gpu};
use trazo::compare::{mesh_figures, write_failure_images};
use trazo::constants::NO_TRIANGLE;
use trazo::raster::RasterKind;
use trazo::render::{MeshFrame, Variant};
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::Scene3D;

const LIMITS: Limits = Limits {
    max_dimension: 4096,
};

fn scene(text: &str) -> Scene3D {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    file3d::parse(text, "test.toml", &assets, &LIMITS).unwrap_or_else(|e| panic!("{e}"))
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

fn render_all(name: &str, s: &Scene3D) -> Renders {
    let mut g = gpu();
    let r = Renders {
        compute: g.render_mesh(RasterKind::Compute, s, Variant::Specialised),
        graphics: g.render_mesh(RasterKind::Graphics, s, Variant::Specialised),
        cpu: g.render_mesh(RasterKind::Cpu, s, Variant::Specialised),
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
    r
}

/// Two squares in the plane y = 0, the second turned 90 degrees about y so
/// that its diagonal runs the other way: every pixel is a z-fight between
/// triangles of different shape.
fn coplanar(camera: &str, turn: &str) -> String {
    format!(
        r#"
width = 96
height = 72
background = [0, 0, 0, 255]
shading = "flat"
{camera}
[[lights]]
type = "directional"
direction = [0.3, -1.0, -0.4]
intensity = [1.0, 1.0, 1.0]

[materials.red]
kd = [0.9, 0.1, 0.1]
[materials.blue]
kd = [0.1, 0.1, 0.9]

[[objects]]
material = "red"
mesh = {{ type = "box", size = [2.0, 0.0001, 2.0] }}

[[objects]]
material = "blue"
mesh = {{ type = "box", size = [2.0, 0.0001, 2.0] }}
transforms = [{turn}]
"#
    )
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

#[test]
fn differently_triangulated_coplanar_surfaces_pick_the_same_triangle() {
    let s = scene(&coplanar(ORBIT, "{ rotate_y = 90 }"));
    let r = render_all("coplanar-quads", &s);
    let covered = r
        .graphics
        .visible
        .as_ref()
        .unwrap()
        .iter()
        .filter(|&&t| t != NO_TRIANGLE)
        .count();
    let mismatch = visibility_mismatch(&r.compute, &r.graphics);
    let oracle = visibility_mismatch(&r.compute, &r.cpu);
    eprintln!(
        "coplanar: covered {covered}, compute vs graphics {}, compute vs cpu {}",
        mismatch.len(),
        oracle.len()
    );
    assert!(covered > 1000, "the squares cover the view");
    assert_eq!(mismatch, Vec::<usize>::new(), "visible triangle differs");
}

#[test]
fn identical_overlapping_boxes_go_to_the_first_on_every_path() {
    let s = scene(&coplanar(ORBIT, "{ translate = [0.0, 0.0, 0.0] }"));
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
