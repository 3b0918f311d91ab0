//! Exact shapes (`shape = { ... }`): the host ray caster's image of the
//! exact solid against the rasterizers' tessellation of it. Tessellation
//! is the accuracy knob, so the pixels where they disagree must shrink as
//! it is refined; set identities must hold on the rendered image.

mod common;

use trazo::geom::stage;
use trazo::ray::cast::MISS;
use trazo::ray::render;
use trazo::render::{cpu_mesh, Variant};
use trazo::scene::space::Scene3D;

const SIZE: u32 = 64;

fn scene(shape: &str) -> Scene3D {
    common::mesh_scene(&format!(
        "width = {SIZE}\nheight = {SIZE}\nambient = [0.3, 0.3, 0.3]\n\
         [camera]\ntype = \"look-at\"\nprojection = \"perspective\"\neye = [1.5, 2.0, 5.0]\n\
         center = [0, 0, 0]\nwindow = [-0.6, -0.6, 0.6, 0.6]\nnear = 2.0\nfar = 20.0\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -1, -0.5]\nintensity = [0.7, 0.7, 0.7]\n\
         [[objects]]\nshape = {shape}\ntransforms = [{{ rotate_y = 25 }}]\n"
    ))
}

/// Pixels where the ray caster sees the solid and the rasterizer does not,
/// or the other way round.
fn disagreement(scene: &Scene3D) -> usize {
    let rays = render::render(scene);
    let visible = cpu_mesh(scene, Variant::Specialised).visible.unwrap();
    let geometry = stage::run(scene);
    assert!(geometry.triangles.len() < 1 << 22);
    rays.object
        .iter()
        .zip(&visible)
        .filter(|(&r, &v)| (r == MISS) != (v == u32::MAX))
        .count()
}

#[test]
fn tessellated_primitives_converge_to_the_exact_solid() {
    for (name, shape) in [
        ("sphere", "type = \"sphere\", radius = 1.2"),
        ("ellipsoid", "type = \"ellipsoid\", radii = [1.3, 0.8, 0.6]"),
        (
            "cylinder",
            "type = \"cylinder\", radius = 0.8, height = 1.8",
        ),
        ("cone", "type = \"cone\", radius = 1.0, height = 2.0"),
        ("torus", "type = \"torus\", major = 1.0, minor = 0.35"),
    ] {
        let counts: Vec<usize> = [6, 24, 96]
            .iter()
            .map(|n| disagreement(&scene(&format!("{{ {shape}, segments = {n} }}"))))
            .collect();
        eprintln!("{name}: {counts:?}");
        assert!(
            counts[0] > counts[1] && counts[1] >= counts[2],
            "{name}: {counts:?}"
        );
        // At 96 segments the chord error is under a tenth of a pixel here,
        // so only pixels whose centres lie that close to the silhouette
        // may differ: far fewer than the silhouette's length (~150 px).
        assert!(counts[2] <= 20, "{name}: {counts:?}");
    }
    // The box is exact at any resolution: only centres on its edges differ.
    let cube = disagreement(&scene("{ type = \"box\", size = [1.5, 1.2, 1.0] }"));
    assert!(cube <= 2, "box: {cube}");
}

#[test]
fn a_voxelised_csg_tree_converges_to_the_ray_cast_tree() {
    let part = |n: u32| {
        format!(
            "{{ type = \"difference\", voxels = {n}, \
             left = {{ type = \"intersection\", left = {{ type = \"box\", size = [1.6, 1.6, 1.6] }}, \
             right = {{ type = \"sphere\", radius = 1.05 }} }}, \
             right = {{ type = \"cylinder\", radius = 0.45, height = 2.4 }} }}"
        )
    };
    let counts: Vec<usize> = [8, 16, 32, 64]
        .iter()
        .map(|&n| disagreement(&scene(&part(n))))
        .collect();
    eprintln!("voxels 8/16/32/64: {counts:?}");
    assert!(counts.windows(2).all(|w| w[0] > w[1]), "{counts:?}");
}

#[test]
fn set_identities_hold_on_the_rendered_image() {
    let a = "{ type = \"torus\", major = 1.0, minor = 0.4 }";
    let b = "{ type = \"box\", size = [1.4, 1.4, 1.4] }";
    let cast = |s: String| render::render(&scene(&s));
    let alone = cast(a.to_string());
    let union = cast(format!("{{ type = \"union\", left = {a}, right = {a} }}"));
    assert_eq!(union.image, alone.image, "A u A = A");
    let empty = cast(format!(
        "{{ type = \"difference\", left = {a}, right = {a} }}"
    ));
    assert!(empty.object.iter().all(|&o| o == MISS), "A - A is empty");
    let ab = cast(format!(
        "{{ type = \"intersection\", left = {a}, right = {b} }}"
    ));
    let ba = cast(format!(
        "{{ type = \"intersection\", left = {b}, right = {a} }}"
    ));
    assert_eq!(ab.object, ba.object, "A n B covers what B n A covers");
    assert!(ab.object.iter().any(|&o| o != MISS));
    for (x, y) in ab.t.iter().zip(&ba.t) {
        assert!(
            x == y || (x - y).abs() < 1e-12,
            "A n B and B n A meet at {x} and {y}"
        );
    }
}
