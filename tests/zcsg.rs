//! Z-buffer CSG (`zcsg`) against the host's exact f64 ray cast
//! (`ray::render`): which object each pixel sees and at what depth, on the
//! classic part at two leaf resolutions, the set identities on the image,
//! a camera inside a leaf, coincident faces, and the layer bound. The
//! strategy is not in `strategy::BUILTIN` yet, so the tests register it
//! (with its depth probe) through the seam, as a library user would.
//! Numbers are lavapipe's (Mesa 22.3.6).

mod common;

use trazo::gpu::GpuError;
use trazo::raster::zcsg::{self, DepthImage, DepthProbe, NONE, PLAIN};
use trazo::ray::cast::MISS;
use trazo::ray::render;
use trazo::render::Variant;
use trazo::scene::space::Scene3D;

const NAME: &str = "zcsg-probe";

/// The probed strategy, registered once per test binary: its probe.
fn probe(g: &mut common::Gpu) -> DepthProbe {
    static PROBE: std::sync::OnceLock<DepthProbe> = std::sync::OnceLock::new();
    PROBE
        .get_or_init(|| {
            let (info, strategy, probe) = zcsg::probed(NAME);
            g.inner().register(info, strategy).unwrap();
            probe
        })
        .clone()
}

fn draw(scene: &Scene3D) -> (image::RgbaImage, DepthImage) {
    let mut g = common::gpu();
    let p = probe(&mut g);
    let frame = g.render_mesh(NAME, scene, Variant::Specialised);
    (frame.frame.image, p.take().expect("a depth image"))
}

/// A 48x48 scene of one `shape` object seen from `eye`.
fn scene(shape: &str, eye: [f64; 3], near: f64) -> Scene3D {
    common::mesh_scene(&format!(
        "width = 48\nheight = 48\nbackground = [0, 0, 0]\nshading = \"phong\"\n\
         [camera]\ntype = \"look-at\"\nprojection = \"perspective\"\neye = {eye:?}\n\
         center = [0, 0, 0]\nwindow = [-0.35, -0.35, 0.35, 0.35]\nnear = {near}\nfar = 20\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -1, -0.5]\nintensity = [1, 1, 1]\n\
         [materials.m]\nkd = [0.7, 0.6, 0.5]\nks = [0.3, 0.3, 0.3]\nns = 20\n\
         [[objects]]\nmaterial = \"m\"\nshape = {shape}\n"
    ))
}

/// Against the host cast: (pixels whose object differs, pixels seen by
/// both whose depth differs by more than `bound` (world units along the
/// ray), mean depth error over the pixels both see).
fn against_host(scene: &Scene3D, bound: f64) -> (usize, usize, f64) {
    let (_, depth) = draw(scene);
    let host = render::render(scene);
    let t = depth.t(scene);
    let inverse = scene.camera.clip_from_relative().inverse();
    let (mut object, mut deep, mut sum, mut both) = (0, 0, 0.0, 0);
    for (i, &o) in depth.object.iter().enumerate() {
        assert_ne!(o, PLAIN, "only CSG objects in these scenes");
        let mine = (o != NONE).then_some(o);
        let theirs = (host.object[i] != MISS).then_some(host.object[i]);
        if mine != theirs {
            object += 1;
            continue;
        }
        if mine.is_none() {
            continue;
        }
        let (x, y) = (i as u32 % scene.width, i as u32 / scene.width);
        let ray =
            trazo::ray::cast::primary(scene, &inverse, f64::from(x) + 0.5, f64::from(y) + 0.5);
        let err = (t[i] - host.t[i]).abs() * ray.dir.length();
        sum += err;
        both += 1;
        if err > bound {
            if std::env::var("ZCSG_DEBUG").is_ok() {
                eprintln!("({x},{y}) mine {} host {} err {err}", t[i], host.t[i]);
            }
            deep += 1;
        }
    }
    (object, deep, sum / both.max(1) as f64)
}

/// The part of `assets/csg-part.toml` alone, at a third of its size, its
/// leaves at `segments`.
fn part(segments: u32) -> Scene3D {
    let mut s = common::mesh_scene(&std::fs::read_to_string("assets/csg-part.toml").unwrap());
    s.objects.truncate(1);
    s.width /= 3;
    s.height /= 3;
    for v in [
        &mut s.viewport.x,
        &mut s.viewport.y,
        &mut s.viewport.width,
        &mut s.viewport.height,
    ] {
        *v /= 3.0;
    }
    s.objects[0].exact.as_mut().unwrap().leaf_segments = segments;
    s
}

/// The largest distance between a leaf's tessellation and its exact
/// surface for the part (sphere radius 1.05, cylinders 0.45): the sagitta
/// r (1 - cos(pi / k)) of the coarsest circle, k = segments / 2 for the
/// sphere's rings.
fn sagitta(segments: u32) -> f64 {
    let rings = f64::from(segments / 2);
    1.05 * (1.0 - (std::f64::consts::PI / rings).cos())
}

#[test]
fn the_classic_part_converges_to_the_ray_cast() {
    let mut last = f64::INFINITY;
    let mut results = Vec::new();
    for segments in [16, 64] {
        let scene = part(segments);
        // Along a ray the surfaces differ by the sagitta over the cosine of
        // the incidence angle: four sagittas is an incidence up to 75.5°.
        let bound = 4.0 * sagitta(segments);
        let (object, deep, mean) = against_host(&scene, bound);
        eprintln!(
            "part at {segments} segments ({}x{}): {object} pixels see another object, {deep} beyond {bound:.4}, mean depth error {mean:.5}",
            scene.width, scene.height
        );
        results.push((object, deep, mean));
        assert!(mean < last, "the depth error shrinks with the resolution");
        last = mean;
    }
    // lavapipe, 64x42: at 16 segments 5 pixels see another object (the
    // background, or the part where the host sees none), none is beyond
    // the bound, mean depth error 0.0167; at 64 segments 0 / 0 / 0.00114.
    let [(o16, d16, _), (o64, d64, _)] = results[..] else {
        unreachable!()
    };
    assert!(o16 <= 5 && d16 == 0, "{results:?}");
    assert!(o64 == 0 && d64 == 0, "{results:?}");
}

#[test]
fn set_identities_hold_on_the_image() {
    let a = "{ type = \"sphere\", radius = 0.8, transforms = [{ translate = [0.2, 0, 0] }] }";
    let b = "{ type = \"box\", size = [1.2, 1.2, 1.2], transforms = [{ rotate_y = 30 }] }";
    let eye = [1.0, 1.5, 4.0];
    let tree = |op: &str, l: &str, r: &str| {
        format!("{{ type = \"{op}\", segments = 32, left = {l}, right = {r} }}")
    };
    // A - A is empty.
    let (image, depth) = draw(&scene(&tree("difference", a, a), eye, 1.0));
    assert!(depth.object.iter().all(|&o| o == NONE));
    assert!(image.pixels().all(|p| p.0 == [0, 0, 0, 255]));
    // A u A = A: the tree draws exactly the primitive's pixels (the same
    // mesh; one the pipeline's depth test resolves, the other the lists).
    let a32 = a.replace(" }] }", " }], segments = 32 }");
    let (union, depth) = draw(&scene(&tree("union", a, a), eye, 1.0));
    let (alone, _) = draw(&scene(&a32, eye, 1.0));
    let seen = depth.object.iter().filter(|&&o| o != NONE).count();
    assert!(seen > 500, "{seen}");
    common::assert_same("a u a = a", ("a u a", &union), ("a", &alone));
    // A n B = B n A: the same pixels at the same depths.
    let (ab, dab) = draw(&scene(&tree("intersection", a, b), eye, 1.0));
    let (ba, dba) = draw(&scene(&tree("intersection", b, a), eye, 1.0));
    assert_eq!(dab, dba);
    assert!(dab.object.iter().filter(|&&o| o != NONE).count() > 300);
    common::assert_same("a n b = b n a", ("a n b", &ab), ("b n a", &ba));
}

#[test]
fn a_camera_inside_a_leaf_starts_inside_it() {
    // The eye inside a big box with a hollow sphere cut out round it: the
    // near plane starts inside both (outside the part), and the visible
    // surface is the sphere's inside, seen leaving the subtracted leaf.
    let hollow =
        "{ type = \"difference\", segments = 48, left = { type = \"box\", size = [6, 6, 6] }, \
                  right = { type = \"sphere\", radius = 1.5 } }";
    let s = scene(hollow, [0.0, 0.0, 0.5], 0.3);
    let (object, deep, mean) =
        against_host(&s, 4.0 * 1.5 * (1.0 - (std::f64::consts::PI / 24.0).cos()));
    eprintln!("inside a subtracted sphere: {object} / {deep} / {mean:.5}");
    assert_eq!((object, deep), (0, 0));
    // The eye inside the part itself (a box minus a small ball beside the
    // view): the near plane starts inside, so the first surface met is
    // where the rays leave it, as on the host.
    let part = "{ type = \"difference\", segments = 48, left = { type = \"box\", size = [3, 3, 3] }, \
                right = { type = \"sphere\", radius = 0.4, transforms = [{ translate = [0.3, 0.2, -0.5] }] } }";
    let s = scene(part, [0.0, 0.0, 0.8], 0.2);
    let (object, deep, mean) =
        against_host(&s, 4.0 * 0.4 * (1.0 - (std::f64::consts::PI / 24.0).cos()));
    eprintln!("inside the part: {object} / {deep} / {mean:.5}");
    assert_eq!((object, deep), (0, 0));
}

/// What snapping vertices to 1/256 px does to depth, in world units along
/// the ray, for a scene of [`scene`] whose surfaces lie within `distance`
/// of the eye: a vertex moves up to 1/512 px along each axis, and a face
/// seen at incidence up to 75.5° (tan < 4) moves along the ray by up to
/// 4 sqrt(2) / 512 < 4 / 256 of a pixel's footprint there.
fn snap_bound(scene: &Scene3D, distance: f64) -> f64 {
    let footprint = distance * 0.7 / f64::from(scene.width);
    footprint * 4.0 / 256.0
}

#[test]
fn coincident_faces_are_one_layer() {
    // A box minus a box sharing four faces with it (and meeting it at x = 0):
    // the remaining half has no speckles where the faces coincide.
    let cut = "{ type = \"difference\", left = { type = \"box\", size = [2, 2, 2] }, \
               right = { type = \"box\", size = [1, 2, 2], transforms = [{ translate = [0.5, 0, 0] }] } }";
    let eye = [2.5, 2.0, 3.5];
    let s = scene(cut, eye, 1.0);
    let bound = snap_bound(&s, 6.5);
    let (object, deep, mean) = against_host(&s, bound);
    eprintln!("coincident difference: {object} / {deep} / {mean:.2e}");
    assert_eq!((object, deep), (0, 0));
    // Two boxes meeting face to face: the faces inside the union cancel.
    let joined = "{ type = \"union\", left = { type = \"box\", size = [1, 2, 2], transforms = [{ translate = [-0.5, 0, 0] }] }, \
                  right = { type = \"box\", size = [1, 2, 2], transforms = [{ translate = [0.5, 0, 0] }] } }";
    let (object, deep, mean) = against_host(&scene(joined, eye, 1.0), bound);
    eprintln!("coincident union: {object} / {deep} / {mean:.2e}");
    assert_eq!((object, deep), (0, 0));
}

#[test]
fn a_tree_deeper_than_the_lists_is_refused() {
    // Twenty spheres in a row along the view: forty fragments a pixel.
    let mut shapes: Vec<String> = (0..20)
        .map(|k| {
            format!(
                "{{ type = \"sphere\", radius = 0.2, transforms = [{{ translate = [0, 0, {}] }}] }}",
                -0.3 * f64::from(k)
            )
        })
        .collect();
    while shapes.len() > 1 {
        shapes = shapes
            .chunks(2)
            .map(|p| match p {
                [l, r] => format!("{{ type = \"union\", left = {l}, right = {r} }}"),
                [one] => one.clone(),
                _ => unreachable!(),
            })
            .collect();
    }
    let shape = &shapes[0];
    let mut g = common::gpu();
    let _ = probe(&mut g);
    let Err(err) = g.inner().render_mesh(
        NAME,
        &scene(shape, [0.0, 0.0, 3.0], 1.0),
        Variant::Specialised,
    ) else {
        panic!("a frame needing 40 layers was drawn");
    };
    assert!(
        matches!(&err, GpuError::Unsupported { reason, .. } if reason.contains("40 CSG leaf fragments, more than the 32")),
        "{err}"
    );
}

#[test]
fn the_example_part_composes_with_its_plain_neighbours() {
    // assets/csg-part.toml whole: the torus and the ellipsoid are plain
    // (tessellated) objects the graphics pipeline draws; the part is the
    // only tree. Where the host sees the part, so does zcsg.
    let s = common::mesh_scene(&std::fs::read_to_string("assets/csg-part.toml").unwrap());
    let (depth, ms) = {
        let mut g = common::gpu();
        let p = probe(&mut g);
        let frame = g.render_mesh(NAME, &s, Variant::Specialised);
        let graphics = g.render_mesh("graphics", &s, Variant::Specialised);
        eprintln!(
            "csg-part.toml {}x{}: zcsg {:.1} ms, graphics (voxelised part) {:.1} ms",
            s.width, s.height, frame.frame.total_ms, graphics.frame.total_ms
        );
        eprintln!("zcsg passes: {:?}", frame.frame.passes);
        (p.take().expect("a depth image"), frame.frame.total_ms)
    };
    assert!(ms > 0.0);
    let host = render::render(&s);
    let (mut part, mut plain, mut differ) = (0, 0, 0);
    for (i, &o) in depth.object.iter().enumerate() {
        match o {
            0 => part += 1,
            PLAIN => plain += 1,
            _ => {}
        }
        let mine = o == 0;
        let theirs = host.object[i] == 0;
        differ += usize::from(mine != theirs);
    }
    eprintln!("csg-part.toml: part {part}, plain {plain}, differ {differ}");
    // lavapipe: the part 1341 pixels, the plain objects 880, 2 differ (on
    // the part's silhouette, where the tessellated leaves fall inside the
    // exact solid).
    assert!(part > 1000 && plain > 500, "{part} {plain}");
    assert!(differ <= 2, "{differ}");
}

#[test]
fn plain_meshes_draw_as_the_graphics_strategy_draws_them() {
    // No tree: the graphics strategy's pixels and visible triangles. With
    // the part beside a plain mesh: the mesh's pixels where it is nearer.
    let text = std::fs::read_to_string("assets/spheres-gouraud.toml").unwrap();
    let mut s = common::mesh_scene(&text);
    s.width = 48;
    s.height = 32;
    s.viewport.width = 48.0;
    s.viewport.height = 32.0;
    s.viewport.x = 0.0;
    s.viewport.y = 0.0;
    let mut g = common::gpu();
    let _ = probe(&mut g);
    let mine = g.render_mesh(NAME, &s, Variant::Specialised);
    let theirs = g.render_mesh("graphics", &s, Variant::Specialised);
    common::assert_same(
        "no tree",
        ("zcsg", &mine.frame.image),
        ("graphics", &theirs.frame.image),
    );
    assert_eq!(mine.visible, theirs.visible);
}
