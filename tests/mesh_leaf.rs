//! CSG leaves that are closed meshes (`type = "mesh"` in a tree): the host
//! cast against the same mesh drawn plain, z-buffer CSG and the voxel
//! forms against the host cast, and the GPU ray caster. Numbers are
//! lavapipe's (Mesa 22.3.6), 48x48 images.

mod common;

use trazo::bench::accuracy::csg::{agreement, at_resolution};
use trazo::gpu::GpuError;
use trazo::raster::voxels::{host_march, march_on_device, March};
use trazo::raster::zcsg::{self, NONE};
use trazo::ray::cast::MISS;
use trazo::ray::render;
use trazo::render::Variant;
use trazo::scene::space::Scene3D;

/// A 48x48 scene of one object (`object` is its body after `[[objects]]`).
fn scene(object: &str) -> Scene3D {
    common::mesh_scene(&format!(
        "width = 48\nheight = 48\nbackground = [0, 0, 0]\nshading = \"phong\"\n\
         [camera]\ntype = \"look-at\"\nprojection = \"perspective\"\neye = [1.0, 1.5, 4.0]\n\
         center = [0, 0, 0]\nwindow = [-0.35, -0.35, 0.35, 0.35]\nnear = 1\nfar = 20\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -1, -0.5]\nintensity = [1, 1, 1]\n\
         [materials.m]\nkd = [0.7, 0.6, 0.5]\nks = [0.3, 0.3, 0.3]\nns = 20\n\
         [[objects]]\nmaterial = \"m\"\n{object}\n"
    ))
}

const BALL: &str = "{ type = \"sphere\", radius = 0.9, segments = 16, rings = 8 }";

/// A sphere mesh as the leaves of A u A is the plain mesh, pixel for pixel
/// and t for t: both place the same triangles by the same function and
/// the watertight test finds the same first crossing.
#[test]
fn a_mesh_leaf_is_the_mesh_drawn_plain() {
    let plain = scene(&format!(
        "mesh = {BALL}\ntransforms = [{{ rotate_y = 20 }}]"
    ));
    let leaf = format!("{{ type = \"mesh\", mesh = {BALL} }}");
    let tree = scene(&format!(
        "shape = {{ type = \"union\", voxels = 8, left = {leaf}, right = {leaf} }}\ntransforms = [{{ rotate_y = 20 }}]"
    ));
    let (a, b) = (render::render(&plain), render::render(&tree));
    let seen = a.object.iter().filter(|&&o| o != MISS).count();
    assert!(seen > 500, "{seen}");
    assert_eq!(a.object, b.object);
    assert_eq!(a.t, b.t);
    common::assert_same("mesh leaf", ("plain", &a.image), ("leaf", &b.image));
}

/// (box mesh - sphere) is (box - sphere) to rounding when the mesh is
/// exactly the box; A - A draws nothing.
#[test]
fn a_box_mesh_minus_a_sphere_is_the_box_primitive_minus_it() {
    let cut = "right = { type = \"sphere\", radius = 0.75, transforms = [{ translate = [0.3, 0.3, 0.3] }] }";
    let exact = scene(&format!(
        "shape = {{ type = \"difference\", voxels = 8, left = {{ type = \"box\", size = [1.2, 1.2, 1.2] }}, {cut} }}"
    ));
    let meshed = scene(&format!(
        "shape = {{ type = \"difference\", voxels = 8, left = {{ type = \"mesh\", mesh = {{ type = \"box\", size = [1.2, 1.2, 1.2] }} }}, {cut} }}"
    ));
    let (e, m) = (render::render(&exact), render::render(&meshed));
    assert_eq!(e.object, m.object, "coverage");
    assert!(e.object.iter().filter(|&&o| o != MISS).count() > 400);
    for (x, y) in e.t.iter().zip(&m.t) {
        assert!(x == y || (x - y).abs() < 1e-12, "{x} vs {y}");
    }
    let leaf = "{ type = \"mesh\", mesh = { type = \"box\", size = [1.2, 1.2, 1.2] } }";
    let empty = scene(&format!(
        "shape = {{ type = \"difference\", voxels = 8, left = {leaf}, right = {leaf} }}"
    ));
    assert!(render::render(&empty).object.iter().all(|&o| o == MISS));
}

/// The tree every device rendering is checked on: a box mesh with a
/// sphere mesh and a cylinder primitive cut out.
fn cut_box(segments: u32) -> Scene3D {
    scene(&format!(
        "transforms = [{{ rotate_y = 30 }}]\n[objects.shape]\ntype = \"difference\"\nvoxels = 16\nsegments = {segments}\n\
         left = {{ type = \"mesh\", mesh = {{ type = \"box\", size = [1.2, 1.2, 1.2] }} }}\n\
         right = {{ type = \"union\", left = {{ type = \"mesh\", mesh = {{ type = \"sphere\", radius = 0.75, segments = 24, rings = 12 }}, transforms = [{{ translate = [0.3, 0.3, 0.3] }}] }}, \
         right = {{ type = \"cylinder\", radius = 0.25, height = 2 }} }}"
    ))
}

/// Z-buffer CSG draws a mesh leaf by its own triangles, which the host
/// casts exactly: only the cylinder's tessellation and the vertex snapping
/// separate the two.
#[test]
fn zcsg_draws_mesh_leaves_by_their_triangles() {
    const NAME: &str = "zcsg-mesh-leaf";
    let mut g = common::gpu();
    static PROBE: std::sync::OnceLock<zcsg::DepthProbe> = std::sync::OnceLock::new();
    let probe = PROBE
        .get_or_init(|| {
            let (info, strategy, probe) = zcsg::probed(NAME);
            g.inner().register(info, strategy).unwrap();
            probe
        })
        .clone();
    let mut results = Vec::new();
    for segments in [16, 64] {
        let s = cut_box(segments);
        g.render_mesh(NAME, &s, Variant::Specialised);
        let depth = probe.take().expect("a depth image");
        let host = render::render(&s);
        let t = depth.t(&s);
        let seen: Vec<(u32, f64)> = depth
            .object
            .iter()
            .zip(&t)
            .map(|(&o, &t)| {
                if o == NONE {
                    (MISS, f64::INFINITY)
                } else {
                    (o, t)
                }
            })
            .collect();
        let a = agreement(&s, &host, &seen);
        eprintln!("zcsg, mesh leaves, cylinder at {segments} segments: {a:?}");
        assert!(a.compared > 400, "{a:?}");
        results.push(a);
    }
    // lavapipe, 48x48, 457 pixels on the part: no pixel sees another
    // object at either resolution; mean depth error 3.7e-4 at 16
    // segments, 7.9e-5 at 64 (the mesh leaves' share is the snapping).
    assert!(results.iter().all(|a| a.differing == 0), "{results:?}");
    assert!(results[1].mean_depth < 1.5e-4, "{results:?}");
    assert!(results[1].mean_depth < results[0].mean_depth, "{results:?}");
}

/// Voxels sample mesh leaves by their inside test: the device march is
/// the host's, hit for hit, and the error shrinks with the resolution.
#[test]
fn voxels_of_mesh_leaves_converge_to_the_exact_cast() {
    let mut g = common::gpu();
    let base = cut_box(32);
    let exact = render::render(&base);
    let mut last = None;
    for n in [8, 16, 32] {
        let s = at_resolution(&base, n);
        let host = host_march(&s, March::Grid);
        if n == 16 {
            let device = march_on_device(g.inner().gpu(), &s, March::Grid).unwrap();
            assert_eq!(device.pixels, host, "device march at {n}");
        }
        let pixels: Vec<(u32, f64)> = host
            .iter()
            .map(|p| p.map_or((MISS, f64::INFINITY), |p| (p.object, p.t)))
            .collect();
        let a = agreement(&s, &exact, &pixels);
        eprintln!("voxels {n}: {a:?}");
        if let Some((d, m)) = last {
            assert!(a.mean_depth < m, "{n}: {a:?}");
            assert!(a.differing <= d, "{n}: {a:?}");
        }
        last = Some((a.differing, a.mean_depth));
    }
    // At 8, 16, 32 voxels: 5, 1, 0 pixels differ, mean depth error 0.055,
    // 0.027, 0.015 (host march; the device's is identical).
    assert_eq!(last.map(|l| l.0), Some(0));
}

/// The GPU ray caster walks a mesh leaf's triangles with the host's
/// watertight test and winding sweep: identical coverage, colours within
/// the f32 lighting bound (2/255), on the cut box and the example.
#[test]
fn the_gpu_ray_caster_casts_mesh_leaves_as_the_host_does() {
    let example = common::mesh_scene(&std::fs::read_to_string("assets/csg-mesh.toml").unwrap());
    for (name, s) in [("cut box", cut_box(32)), ("csg-mesh.toml", example)] {
        let (coverage, shading, both) = common::rays_against_host(&s);
        eprintln!("{name}: coverage {coverage}, shading {shading}, {both} pixels");
        assert!(both > 400, "{name}: {both}");
        assert_eq!((coverage, shading), (0, 0), "{name}");
    }
}

/// A mesh leaf the shader's lists could not hold is refused at pack time,
/// naming the object: a non-convex mesh may cross a ray half its
/// triangles' times.
#[test]
fn the_gpu_ray_caster_refuses_a_mesh_leaf_past_its_lists() {
    let s = scene(
        "name = \"ring\"\nshape = { type = \"union\", voxels = 8, left = { type = \"mesh\", mesh = { type = \"torus\", major = 0.6, minor = 0.2, segments = 12, sides = 6 } }, right = { type = \"box\", size = [0.1, 0.1, 0.1] } }",
    );
    let mut g = common::gpu();
    let err = match g.inner().render_mesh("rays", &s, Variant::Specialised) {
        Err(e) => e,
        Ok(_) => panic!("a torus mesh leaf was cast"),
    };
    assert!(
        matches!(&err, GpuError::Unsupported { reason, .. } if reason.contains("object `ring`") && reason.contains("intervals")),
        "{err}"
    );
    // Convex leaves too big together for the loop budget: refused, not
    // left to hang.
    let ball = "{ type = \"mesh\", mesh = { type = \"sphere\", segments = 60, rings = 26 } }";
    let s = scene(&format!(
        "name = \"ball\"\nshape = {{ type = \"union\", voxels = 4, left = {ball}, right = {{ type = \"union\", left = {ball}, right = {ball} }} }}"
    ));
    let err = match g.inner().render_mesh("rays", &s, Variant::Specialised) {
        Err(e) => e,
        Ok(_) => panic!("a 16k-triangle mesh leaf was cast"),
    };
    assert!(
        matches!(&err, GpuError::Unsupported { reason, .. } if reason.contains("object `ball`") && reason.contains("loop steps")),
        "{err}"
    );
}
