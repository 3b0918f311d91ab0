//! The 3D pipeline on every path: the example scenes agree (coverage
//! exactly, colours within the documented bounds, explained by depth ties),
//! the specialised shader variant matches the all-effects one, and hard
//! cases (cameras, culling, z-buffer ties, degenerate input) stay defined.

mod common;

use std::path::Path;

use common::{assert_same, drawn_strategies, failure_dir, gpu, lit_pairs};
use image::RgbaImage;
use trazo::compare::{compare_mesh, coverage, mesh_figures, write_failure_images};
use trazo::geom::camera::CameraSpec;
use trazo::geom::stage;
use trazo::raster::cpu::mesh::visibility;
use trazo::render::Variant;
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::{Culling, Scene3D};

const LIMITS: Limits = Limits {
    max_dimension: 4096,
};

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Every 3D example in assets/.
fn examples() -> Vec<(String, Scene3D)> {
    let mut out = Vec::new();
    let mut names: Vec<_> = std::fs::read_dir(assets())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    for path in names {
        let text = std::fs::read_to_string(&path).unwrap();
        if file3d::is_3d(&text) {
            let scene = file3d::load(&path, &LIMITS).unwrap_or_else(|e| panic!("{e}"));
            // Mirrors and refraction: every rasterizer refuses them
            // (tests/trace.rs checks those examples on the ray casters).
            if trazo::ray::trace::raster_refusal(&scene).is_some() {
                continue;
            }
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            out.push((name, scene));
        }
    }
    assert!(
        out.len() >= 6,
        "expected the 3D examples, found {}",
        out.len()
    );
    out
}

/// A scene from TOML text (OBJ paths relative to assets/).
fn scene(text: &str) -> Scene3D {
    file3d::parse(text, "test.toml", &assets(), &LIMITS).unwrap_or_else(|e| panic!("{e}"))
}

fn scene_error(text: &str) -> String {
    match file3d::parse(text, "test.toml", &assets(), &LIMITS) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const CAMERA: &str = r#"
[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, 5.0]
center = [0.0, 0.0, 0.0]
window = [-1.0, -1.0, 1.0, 1.0]
near = 2.0
far = 10.0
"#;

#[test]
fn every_example_agrees_on_every_path() {
    let mut g = gpu();
    for (name, scene) in examples() {
        let c = compare_mesh(g.inner(), &scene).unwrap_or_else(|e| panic!("{name}: {e}"));
        for p in &c.pairs {
            println!("{name}: {} vs {}: {}", p.a, p.b, p.figures.summary());
            if !p.pass {
                let dir = failure_dir();
                let _ = write_failure_images(
                    &dir,
                    &format!("{name}-{}-{}", p.a, p.b),
                    (&p.a, &c.frame(&p.a).frame.image),
                    (&p.b, &c.frame(&p.b).frame.image),
                );
                panic!(
                    "{name}: {} vs {} outside the bounds: {} (images in {})",
                    p.a,
                    p.b,
                    p.figures.summary(),
                    dir.display()
                );
            }
        }
        // every pair, and each device strategy against its all-effects
        // variant
        let drawn = drawn_strategies(&name, &g.inner().strategies(), &c.skipped);
        assert_eq!(c.pairs.len(), lit_pairs(&drawn), "{name}");
        // Something is drawn in every example (line pixels for wireframes).
        let drawn = c.covered("compute");
        assert!(drawn > 500, "{name}: only {drawn} pixels covered");
        assert!(drawn < c.pairs[0].figures.pixels, "{name}: all covered");
    }
}

#[test]
fn wireframes_compare_line_pixels_and_other_algorithms_without_graphics() {
    let base = file3d::load(&assets().join("wireframe.toml"), &LIMITS).unwrap();
    let mut g = gpu();
    for algorithm in trazo::scene::LineAlgorithm::ALL {
        let mut s = base.clone();
        s.wireframe = Some(algorithm);
        let c = compare_mesh(g.inner(), &s).unwrap();
        let w = c.wireframe.as_ref().expect("a wireframe comparison");
        assert_eq!(w.edges, stage::wireframe(&s, algorithm).shapes.len());
        assert!(w.edges > 100, "{}", w.edges);
        assert!(c.variant().starts_with("wireframe: "), "{}", c.variant());
        let bresenham = algorithm == trazo::scene::LineAlgorithm::Bresenham;
        assert_eq!(w.graphics_compared_as_bresenham, !bresenham);
        let names: Vec<(&str, &str)> = c
            .pairs
            .iter()
            .map(|p| (p.a.as_str(), p.b.as_str()))
            .collect();
        // Every pair of strategies once, the pipeline (Bresenham lines only)
        // against the others' Bresenham frames; each device strategy
        // against its all-effects variant.
        // Every strategy that draws lines draws a wireframe.
        let all: Vec<_> = g
            .inner()
            .strategies()
            .into_iter()
            .filter(|s| s.draws.lines != trazo::raster::strategy::Lines::None)
            .collect();
        assert_eq!(
            c.skipped.iter().map(|s| s.strategy).collect::<Vec<_>>(),
            g.inner()
                .strategies()
                .iter()
                .filter(|s| s.draws.lines == trazo::raster::strategy::Lines::None)
                .map(|s| s.name)
                .collect::<Vec<_>>()
        );
        let mut expected = Vec::new();
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                let side = |x: &trazo::raster::strategy::StrategyInfo,
                            y: &trazo::raster::strategy::StrategyInfo| {
                    if !bresenham && y.name == "graphics" {
                        format!("{}-bresenham", x.name)
                    } else {
                        x.name.to_string()
                    }
                };
                expected.push((side(a, b), side(b, a)));
            }
        }
        for a in all
            .iter()
            .filter(|a| a.runs == trazo::raster::strategy::Runs::Device)
        {
            expected.push((a.name.to_string(), format!("{}-all", a.name)));
        }
        let names: Vec<(String, String)> = names
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        assert_eq!(names, expected);
        for p in &c.pairs {
            assert_eq!(p.rule, trazo::compare::Rule::Exact);
            assert!(
                p.pass,
                "{} {} vs {}: {}",
                w.algorithm,
                p.a,
                p.b,
                p.figures.summary()
            );
        }
        // Coverage is the line pixels: the same count on every frame, and
        // far from the whole image.
        let lines = c.covered("compute");
        assert_eq!(lines, c.covered("cpu"));
        assert!(
            lines > 1000 && lines < c.pairs[0].figures.pixels / 2,
            "{lines}"
        );
    }
}

#[test]
fn specialised_variants_leave_out_what_the_scene_lacks() {
    let examples = examples();
    let by_name = |n: &str| &examples.iter().find(|(name, _)| name == n).unwrap().1;
    let e = trazo::shade::Effects::of(by_name("oblique"));
    assert!(e.directional && !e.point && !e.spot && !e.specular && !e.attenuation);
    let e = trazo::shade::Effects::of(by_name("spheres-gouraud"));
    assert!(!e.directional && e.point && !e.spot && e.specular && e.attenuation);
    let e = trazo::shade::Effects::of(by_name("revolution"));
    assert!(!e.directional && !e.point && e.spot && e.specular && e.attenuation);
    let e = trazo::shade::Effects::of(by_name("default"));
    assert!(e.directional && e.point && e.spot && e.specular && e.attenuation);
    assert_eq!(e.all().describe(), "phong/blinn: all effects");
    // A shiny material nobody uses asks for no specular term.
    let s = scene(&format!(
        "width = 8\nheight = 8\n{CAMERA}\n[materials.shiny]\nks = [1.0, 1.0, 1.0]\n\
         [materials.matte]\nkd = [0.5, 0.5, 0.5]\n\
         [[objects]]\nmaterial = \"matte\"\nmesh = {{ type = \"box\" }}\n"
    ));
    assert!(!trazo::shade::Effects::of(&s).specular);
    let mut shiny = s.clone();
    shiny.objects[0].material = 1; // [materials] are numbered in name order
    assert!(trazo::shade::Effects::of(&shiny).specular);
}

fn render(kind: &str, scene: &Scene3D) -> RgbaImage {
    gpu()
        .render_mesh(kind, scene, Variant::Specialised)
        .frame
        .image
}

#[test]
fn equivalent_phigs_and_look_at_cameras_render_the_same_image() {
    let text = format!(
        "width = 96\nheight = 72\n{CAMERA}\n[[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nintensity = [1.0, 1.0, 1.0]\n\
         [[objects]]\nmesh = {{ type = \"torus\", major = 1.0, minor = 0.4, segments = 24, sides = 12 }}\ntransforms = [{{ rotate_x = 50 }}, {{ rotate_y = 20 }}]\n"
    );
    for projection in ["perspective", "parallel"] {
        let look = scene(&text.replace("\"perspective\"", &format!("\"{projection}\"")));
        let CameraSpec::LookAt(spec) = look_at_spec(&text, projection) else {
            unreachable!()
        };
        let p = spec.to_phigs();
        let phigs_text = text.replace(
            &CAMERA.to_string(),
            &format!(
                "\n[camera]\ntype = \"phigs\"\nprojection = \"{projection}\"\nvrp = {:?}\nvpn = {:?}\nvup = {:?}\nprp = {:?}\nwindow = [-1.0, -1.0, 1.0, 1.0]\nd = {:?}\nf = {:?}\nb = {:?}\n",
                p.vrp.to_array(),
                p.vpn.to_array(),
                p.vup.to_array(),
                p.prp.to_array(),
                p.view_plane,
                p.front,
                p.back
            ),
        );
        let phigs = scene(&phigs_text);
        for kind in ["compute", "graphics"] {
            let a = render(kind, &look);
            let b = render(kind, &phigs);
            assert_same(
                &format!("cameras-{projection}-{}", kind),
                ("look-at", &a),
                ("phigs", &b),
            );
        }
    }
}

fn look_at_spec(_text: &str, projection: &str) -> CameraSpec {
    use glam::DVec3;
    use trazo::geom::camera::{LookAt, Projection, Window};
    CameraSpec::LookAt(LookAt {
        eye: DVec3::new(0.0, 0.0, 5.0),
        center: DVec3::ZERO,
        up: DVec3::Y,
        window: Window {
            umin: -1.0,
            vmin: -1.0,
            umax: 1.0,
            vmax: 1.0,
        },
        near: 2.0,
        far: 10.0,
        projection: if projection == "parallel" {
            Projection::Parallel
        } else {
            Projection::Perspective
        },
    })
}

#[test]
fn culling_changes_only_the_work_on_closed_meshes() {
    for (name, base) in examples() {
        if base.wireframe.is_some() {
            continue;
        }
        // Open surfaces show their back faces: only the patch examples
        // (the teapot's open rim, a swept ribbon) and the textured OBJ's
        // single-sided quads have them.
        if base.objects.iter().any(|o| !o.mesh.is_closed()) {
            assert!(
                ["teapot", "swept-patches", "textured"].contains(&name.as_str()),
                "{name}: an example with an open mesh"
            );
            continue;
        }
        let mut images = Vec::new();
        for culling in [Culling::None, Culling::Camera, Culling::Screen] {
            let mut s = base.clone();
            s.culling = culling;
            let g = stage::run(&s);
            if culling == Culling::None {
                assert_eq!(g.stats.culled, 0);
            } else {
                assert!(g.stats.culled > 0, "{name}: {culling:?} culled nothing");
            }
            println!(
                "{name}: culling {culling:?}: {} of {} triangles drawn",
                g.stats.output, g.stats.input
            );
            images.push((culling, render("compute", &s), render("graphics", &s)));
        }
        if trazo::shade::Effects::of(&base).transparency() {
            // A transparent closed mesh's back faces are layers seen through
            // its front: culling them changes the image, the same way for
            // both culling tests.
            let differ =
                |a: &RgbaImage, b: &RgbaImage| !trazo::compare::differing_pixels(a, b).is_empty();
            assert!(differ(&images[0].1, &images[1].1), "{name}: compute");
            assert!(differ(&images[0].2, &images[1].2), "{name}: graphics");
            assert_same(
                &format!("{name}-culling-camera-screen-compute"),
                ("camera", &images[1].1),
                ("screen", &images[2].1),
            );
            assert_same(
                &format!("{name}-culling-camera-screen-graphics"),
                ("camera", &images[1].2),
                ("screen", &images[2].2),
            );
            continue;
        }
        for (culling, c, gr) in &images[1..] {
            assert_same(
                &format!("{name}-culling-{culling:?}-compute"),
                ("no culling", &images[0].1),
                ("culling", c),
            );
            assert_same(
                &format!("{name}-culling-{culling:?}-graphics"),
                ("no culling", &images[0].2),
                ("culling", gr),
            );
        }
    }
}

/// Two triangles as an OBJ in a temporary file, each with its own material
/// (ambient only, so the colour says which one won).
fn two_triangle_scene(name: &str, obj: &str, extra: &str) -> Scene3D {
    let dir = std::env::temp_dir().join(format!("trazo-3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join(format!("{name}.mtl")),
        "newmtl red\nKa 1 0 0\nKd 0 0 0\nnewmtl blue\nKa 0 0 1\nKd 0 0 0\n",
    )
    .unwrap();
    std::fs::write(
        dir.join(format!("{name}.obj")),
        format!("mtllib {name}.mtl\n{obj}"),
    )
    .unwrap();
    let text = format!(
        "width = 64\nheight = 64\nambient = [1.0, 1.0, 1.0]\nculling = \"none\"\n{extra}\n{CAMERA}\n\
         [[objects]]\nmesh = {{ type = \"obj\", path = \"{}\" }}\n",
        dir.join(format!("{name}.obj")).display()
    );
    file3d::parse(&text, "test.toml", &dir, &LIMITS).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn interpenetrating_triangles_split_along_their_intersection() {
    // A red triangle leaning back and a blue one leaning forward cross at z=0.
    let s = two_triangle_scene(
        "cross",
        "v -1.5 -1.2 -1\nv 1.5 -1.2 -1\nv 0 1.5 1\nv -1.5 1.2 -1\nv 0 -1.5 1\nv 1.5 1.2 -1\n\
         usemtl red\nf 1 2 3\nusemtl blue\nf 4 5 6\n",
        "",
    );
    let g = stage::run(&s);
    let vis = visibility(&g.triangles, s.width, s.height);
    let compute = render("compute", &s);
    let graphics = render("graphics", &s);
    let (mut red, mut blue, mut ties) = (0, 0, 0);
    for i in 0..vis.winner.len() {
        if !vis.covered(i) {
            continue;
        }
        let (x, y) = (i as u32 % s.width, i as u32 / s.width);
        let want = if vis.winner[i] == 0 {
            [255, 0, 0, 255]
        } else {
            [0, 0, 255, 255]
        };
        if vis.tie(i) {
            ties += 1;
            continue;
        }
        if vis.winner[i] == 0 {
            red += 1;
        } else {
            blue += 1;
        }
        for (path, img) in [("compute", &compute), ("graphics", &graphics)] {
            assert_eq!(img.get_pixel(x, y).0, want, "{path} at ({x},{y})");
        }
    }
    println!("interpenetration: red {red}, blue {blue}, depth ties {ties}");
    assert!(red > 200 && blue > 200, "both triangles win somewhere");
    assert!(ties < 40, "ties only along the intersection line");
    let f = mesh_figures(&compute, &graphics, |i| vis.tie(i));
    assert!(f.acceptable(), "{}", f.summary());
}

#[test]
fn coplanar_ties_resolve_the_same_way_on_every_run() {
    // Two overlapping triangles in the same plane: every shared pixel is an
    // exact depth tie, which both paths give to the earlier triangle.
    let s = two_triangle_scene(
        "coplanar",
        "v -1.5 -1.5 0\nv 1.5 -1.5 0\nv 0 1.5 0\nv -1.0 -1.2 0\nv 1.8 -1.0 0\nv 0.5 1.7 0\n\
         usemtl red\nf 1 2 3\nusemtl blue\nf 4 5 6\n",
        "",
    );
    let g = stage::run(&s);
    let vis = visibility(&g.triangles, s.width, s.height);
    let overlap = (0..vis.winner.len())
        .filter(|&i| vis.covered(i) && vis.tie(i))
        .count();
    assert!(
        overlap > 300,
        "the triangles overlap ({overlap} tie pixels)"
    );
    for kind in ["compute", "graphics"] {
        let first = render(kind, &s);
        for run in 0..3 {
            let again = render(kind, &s);
            assert_same(
                &format!("coplanar-{}-run{run}", kind),
                ("first", &first),
                ("again", &again),
            );
        }
        // In the overlap the earlier (red) triangle wins on this path.
        let red = (0..vis.winner.len())
            .filter(|&i| vis.covered(i) && vis.tie(i))
            .filter(|&i| first.get_pixel(i as u32 % 64, i as u32 / 64).0 == [255, 0, 0, 255])
            .count();
        println!("coplanar {}: red wins {red} of {overlap} tie pixels", kind);
        assert_eq!(
            red, overlap,
            "{}: the earlier triangle wins exact ties",
            kind
        );
    }
}

/// Renders `s` on both GPU paths and checks them against the CPU oracle:
/// identical coverage, colours within the bounds (so no NaN turned into a
/// stray value anywhere).
fn assert_defined(name: &str, s: &Scene3D) {
    let mut g = gpu();
    let c = compare_mesh(g.inner(), s).unwrap_or_else(|e| panic!("{name}: {e}"));
    for p in &c.pairs {
        assert!(
            p.pass,
            "{name}: {} vs {}: {}",
            p.a,
            p.b,
            p.figures.summary()
        );
    }
}

const LIT: &str = r#"
[[lights]]
type = "point"
position = [0.0, 0.0, 0.0]
intensity = [1.0, 1.0, 1.0]
attenuation = [0.0, 0.0, 1.0]

[[lights]]
type = "directional"
direction = [0.0, 0.0, -1.0]
intensity = [0.5, 0.5, 0.5]
"#;

#[test]
fn degenerate_triangles_and_duplicate_vertices_are_dropped() {
    let s = two_triangle_scene(
        "degenerate",
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nv 0.5 0.5 0\nv -1 1 0\n\
         usemtl red\nf 1 2 3\nf 1 2 2\nf 1 4 1\nf 1 3 5\nf 4 4 4\nusemtl blue\nf 1 2 4\n",
        "",
    );
    let g = stage::run(&s);
    // f 1 2 2, f 1 4 1 and f 4 4 4 repeat a vertex.
    assert_eq!(g.stats.degenerate, 3, "{:?}", g.stats);
    assert_defined("degenerate", &s);
}

#[test]
fn zero_length_normals_fall_back_to_the_face_normal() {
    let dir = std::env::temp_dir().join(format!("trazo-3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("zero-normals.obj");
    std::fs::write(
        &obj,
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 0 0 0\nvn 0 0 0\nvn 0 0 1\nf 1//1 2//2 3//3\n",
    )
    .unwrap();
    let text = format!(
        "width = 48\nheight = 48\n{CAMERA}\n{LIT}\n[[objects]]\nmesh = {{ type = \"obj\", path = \"{}\" }}\n",
        obj.display()
    );
    for shading in ["flat", "gouraud", "phong"] {
        let s = scene(&format!("shading = \"{shading}\"\n{text}"));
        assert_defined(&format!("zero-normals-{shading}"), &s);
    }
}

#[test]
fn a_light_on_the_surface_and_extreme_exponents_stay_defined() {
    // The point light sits at the quad's centre (d = 0 there) with a0 = 0,
    // so 1/(a0 + a1 d + a2 d^2) would divide by zero; ns = 0 makes
    // (N.H)^0 = 1 even where N.H = 0, and a huge ns underflows to 0.
    for (ns, ks) in [(0.0, 0.5), (1.0, 0.5), (1e30, 1.0)] {
        for shading in ["gouraud", "phong"] {
            let s = scene(&format!(
                "width = 48\nheight = 48\nshading = \"{shading}\"\n{CAMERA}\n{LIT}\n\
                 [materials.m]\nkd = [0.5, 0.5, 0.5]\nks = [{ks}, {ks}, {ks}]\nns = {ns:e}\n\
                 [[objects]]\nmaterial = \"m\"\nmesh = {{ type = \"box\", size = [2.0, 2.0, 0.5] }}\n\
                 transforms = [{{ translate = [0.0, 0.0, -0.25] }}]\n"
            ));
            assert_defined(&format!("light-on-surface-ns{ns}-{shading}"), &s);
        }
    }
    // The oracle's model itself never returns a non-finite value there.
    let s = scene(&format!(
        "width = 8\nheight = 8\n{CAMERA}\n{LIT}\n[materials.m]\nks = [1.0, 1.0, 1.0]\nns = 0.0\n"
    ));
    use glam::DVec3;
    for n in [DVec3::Z, DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0)] {
        let c = trazo::shade::model::light_point(&s, DVec3::ZERO, n, DVec3::Z, 0);
        assert!(c.is_finite(), "{n}: {c}");
    }
}

#[test]
fn an_empty_scene_is_the_background() {
    let s = scene(&format!(
        "width = 32\nheight = 24\nbackground = [1, 2, 3]\n{CAMERA}\n"
    ));
    let kinds = gpu().strategies();
    for kind in kinds {
        let img = render(kind, &s);
        assert!(img.pixels().all(|p| p.0 == [1, 2, 3, 255]), "{}", kind);
    }
}

#[test]
fn bad_cameras_and_meshes_are_one_line_errors_naming_the_field() {
    let cases = [
        (CAMERA.replace("center = [0.0, 0.0, 0.0]", "center = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]"), "camera.up: VUP is parallel to VPN"),
        (CAMERA.replace("near = 2.0", "near = 12.0"), "camera.far: near (12) must be less than far (10)"),
        (CAMERA.replace("center = [0.0, 0.0, 0.0]", "center = [0.0, 0.0, 5.0]"), "camera.center"),
        (CAMERA.replace("near = 2.0", "near = nan"), "camera.near"),
        (CAMERA.replace("window = [-1.0, -1.0, 1.0, 1.0]", "window = [1.0, -1.0, -1.0, 1.0]"), "camera.window"),
        (
            format!("{CAMERA}\n[[objects]]\nmesh = {{ type = \"sphere\", radius = -1.0 }}\n"),
            "objects[0].mesh.radius",
        ),
        (
            format!("{CAMERA}\n[[objects]]\nmesh = {{ type = \"box\", radius = 1.0 }}\n"),
            "objects[0].mesh.radius",
        ),
        (
            format!("{CAMERA}\n[[objects]]\nmesh = {{ type = \"box\" }}\ntransforms = [{{ scale = [0.0, 1.0, 1.0] }}]\n"),
            "objects[0].transforms",
        ),
        (
            format!("{CAMERA}\n[[objects]]\nmesh = {{ type = \"box\" }}\ntransforms = [{{ translate = [1.0, 0.0, 0.0], rotate_x = 3.0 }}]\n"),
            "objects[0].transforms[0]",
        ),
        (
            format!("{CAMERA}\n[[objects]]\nmaterial = \"nope\"\nmesh = {{ type = \"box\" }}\n"),
            "objects[0].material",
        ),
        (
            format!("{CAMERA}\n[[lights]]\ntype = \"spot\"\nposition = [0.0, 0.0, 0.0]\ndirection = [0.0, 0.0, -1.0]\ncutoff = 120.0\nintensity = [1.0, 1.0, 1.0]\n"),
            "lights[0].cutoff",
        ),
        (
            format!("{CAMERA}\n[[objects]]\nmesh = {{ type = \"obj\", path = \"missing.obj\" }}\n"),
            "missing.obj",
        ),
        // An unknown key in a table only a dotted header opens, and one
        // elsewhere in a file that has such a table.
        (
            format!("{CAMERA}\n[materials.shiny]\nkd = [1.0, 1.0, 1.0]\ncolour = [1.0, 0.0, 0.0]\n"),
            "materials.shiny.colour: unknown field `colour`",
        ),
        (
            format!("[materials.m]\nkd = [1.0, 1.0, 1.0]\n{CAMERA}\n[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\ncolour = 1\n"),
            "lights[0].colour: unknown field `colour`",
        ),
    ];
    for (body, field) in cases {
        let m = scene_error(&format!("width = 32\nheight = 24\n{body}"));
        assert!(!m.contains('\n'), "{m}");
        assert!(m.starts_with("test.toml: "), "{m}");
        assert!(m.contains(field), "expected {field:?} in: {m}");
        println!("{m}");
    }
}

#[test]
fn garbage_in_an_obj_is_an_error_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("trazo-3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in [
        ("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"),
        ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        ("junk.obj", "v 0 0 0\nv one 0 0\nv 0 1 0\nf 1 2 3\n"),
    ] {
        std::fs::write(dir.join(name), text).unwrap();
        let body = format!(
            "width = 32\nheight = 24\n{CAMERA}\n[[objects]]\nmesh = {{ type = \"obj\", path = \"{}\" }}\n",
            dir.join(name).display()
        );
        let m = scene_error(&body);
        assert!(!m.contains('\n') && m.contains(name), "{name}: {m}");
        println!("{m}");
    }
}

#[test]
fn clipped_wireframe_lines_draw_a_subset_of_the_unclipped_pixels() {
    let base = file3d::load(&assets().join("wireframe.toml"), &LIMITS).unwrap();
    let (w, h) = (base.width, base.height);
    let mut checked = 0;
    for algorithm in trazo::scene::LineAlgorithm::ALL {
        // The whole target, and a viewport window cut out of it: the same
        // projection (window -> viewport), drawn only inside the cut.
        let mut full = base.clone();
        full.wireframe = Some(algorithm);
        full.viewport = trazo::scene::space::Viewport {
            x: 0.0,
            y: 0.0,
            width: f64::from(w),
            height: f64::from(h),
        };
        let rect = [70u32, 40, 190, 130];
        let lines_full = stage::wireframe(&full, algorithm);
        let mut lines_cut = lines_full.clone();
        lines_cut.clip = Some(rect);
        // Edges that miss the rectangle are not even emitted.
        let mut scissor = full.clone();
        scissor.viewport = trazo::scene::space::Viewport {
            x: 70.0,
            y: 40.0,
            width: 120.0,
            height: 90.0,
        };
        let kinds = gpu().strategies_drawing(&lines_full);
        for kind in kinds.into_iter().chain(["cpu"]) {
            let a = gpu().render(kind, &lines_full, None);
            let b = gpu().render(kind, &lines_cut, None);
            let bg = image::Rgba([0, 0, 0, 255]);
            for (x, y, p) in b.enumerate_pixels() {
                let inside = (rect[0]..rect[2]).contains(&x) && (rect[1]..rect[3]).contains(&y);
                if inside {
                    assert_eq!(
                        p,
                        a.get_pixel(x, y),
                        "{} {}: ({x},{y})",
                        algorithm.name(),
                        kind
                    );
                    checked += usize::from(*p != bg);
                } else {
                    assert_eq!(
                        *p,
                        bg,
                        "{} {}: drawn outside the clip at ({x},{y})",
                        algorithm.name(),
                        kind
                    );
                }
            }
        }
        // The stage drops edges that miss the viewport and keeps the rest.
        let kept = stage::wireframe(&scissor, algorithm);
        assert!(kept.shapes.len() < lines_full.shapes.len());
        assert_eq!(kept.clip, Some(rect));
    }
    assert!(checked > 1000, "only {checked} line pixels inside the cut");
}

#[test]
fn wireframe_edges_behind_the_eye_are_clipped_before_the_divide() {
    let mut s = file3d::load(&assets().join("clipping.toml"), &LIMITS).unwrap();
    s.wireframe = Some(trazo::scene::LineAlgorithm::Bresenham);
    let lines = stage::wireframe(&s, trazo::scene::LineAlgorithm::Bresenham);
    assert!(lines.shapes.len() > 100);
    let cpu = render("cpu", &s);
    // The ray casters draw no lines.
    let kinds = gpu().flat_device_strategies();
    for kind in kinds {
        assert_same(
            &format!("wireframe-clipping-{kind}-cpu"),
            (kind, &render(kind, &s)),
            ("cpu", &cpu),
        );
    }
}

#[test]
fn a_target_larger_than_one_visibility_buffer_slice() {
    // 6000 x 3000 pixels of 8 bytes exceed lavapipe's 128 MiB
    // maxStorageBufferRange, so the compute path works in row slices.
    let text = file3d::DEFAULT_SCENE
        .replace("width = 320", "width = 6000")
        .replace("height = 240", "height = 3000")
        .replace(
            "window = [-0.8, -0.6, 0.8, 0.6]",
            "window = [-1.6, -0.8, 1.6, 0.8]",
        );
    let limits = Limits {
        max_dimension: 16384,
    };
    let mut s = file3d::parse(&text, "big.toml", &assets(), &limits).unwrap();
    s.background[3] = 0;
    let mut g = gpu();
    let range = u64::from(g.inner().gpu().info.max_storage_buffer_range);
    assert!(
        6000 * 3000 * 8 > range,
        "the test needs more than one slice"
    );
    let compute_frame = g.render_mesh("compute", &s, Variant::Specialised);
    let graphics_frame = g.render_mesh("graphics", &s, Variant::Specialised);
    drop(g);
    let (compute, graphics) = (&compute_frame.frame.image, &graphics_frame.frame.image);
    let geometry = stage::run(&s);
    let oracle = trazo::raster::cpu::explain::Oracle::new(&s, &geometry.triangles);
    let rule = trazo::compare::Rule::GpuPair;
    let mut f = trazo::compare::mesh_figures_with(
        compute,
        graphics,
        trazo::compare::Coverage::Alpha,
        |i| oracle.explain(i, rule.lighting_explains()),
    );
    f.visibility_mismatch = trazo::compare::visibility_mismatch(
        compute_frame.visible.as_deref(),
        graphics_frame.visible.as_deref(),
    );
    println!("6000x3000: {}", f.summary());
    assert_eq!(f.visibility_mismatch, Some(0), "{}", f.summary());
    assert!(f.passes(rule), "{}", f.summary());
    let vis = &oracle.visibility;
    let covered = coverage(compute);
    let want = (0..vis.winner.len()).filter(|&i| vis.covered(i)).count();
    assert_eq!(covered.iter().filter(|&&c| c).count(), want);
}

#[test]
fn shader_variants_are_compiled_once_per_effect_set() {
    let examples = examples();
    let by_name = |n: &str| {
        examples
            .iter()
            .find(|(name, _)| name == n)
            .unwrap()
            .1
            .clone()
    };
    let (a, b) = (by_name("oblique"), by_name("spheres-gouraud"));
    assert_ne!(trazo::shade::Effects::of(&a), trazo::shade::Effects::of(&b));
    // A renderer of its own, so the counts are exact whatever other tests ran.
    let mut r = common::renderer();
    let draw = |r: &mut trazo::render::Renderer, kind, s: &Scene3D| {
        r.render_mesh(kind, s, Variant::Specialised)
            .unwrap_or_else(|e| panic!("{}: {e}", kind));
    };
    assert_eq!(r.compiled_variants(), 0);
    for kind in ["compute", "graphics"] {
        draw(&mut r, kind, &a);
    }
    // light_vertices + shade_mesh (compute), mesh.vert + mesh.frag (graphics).
    assert_eq!(r.compiled_variants(), 4, "one effect set: four shaders");
    for _ in 0..3 {
        for kind in ["compute", "graphics"] {
            draw(&mut r, kind, &a);
        }
    }
    assert_eq!(
        r.compiled_variants(),
        4,
        "the same effects compile nothing new"
    );
    for kind in ["compute", "graphics"] {
        draw(&mut r, kind, &b);
    }
    assert_eq!(r.compiled_variants(), 8, "other effects: four more");
    let mut c = b.clone();
    c.lights.clear();
    c.shading = trazo::scene::space::ShadingModel::Phong;
    draw(&mut r, "graphics", &c);
    draw(&mut r, "graphics", &c);
    assert_eq!(r.compiled_variants(), 10, "graphics only: two more, once");
    assert_eq!(r.gpu().validation_messages(), 0);
}

#[test]
fn one_wrong_pixel_fails_unless_the_oracle_explains_it() {
    use trazo::compare::{mesh_figures_with, Coverage, Rule};
    use trazo::raster::cpu::explain::{Explanation, Oracle};
    // The default scene: spot light, specular, many triangles.
    let s = {
        let mut s = file3d::load(&assets().join("default.toml"), &LIMITS).unwrap();
        s.background[3] = 0;
        s
    };
    let geometry = stage::run(&s);
    let oracle = Oracle::new(&s, &geometry.triangles);
    let cpu = trazo::render::cpu_mesh(&s, Variant::Specialised)
        .frame
        .image;
    let compute = render("compute", &s);
    let check = |img: &RgbaImage, rule: Rule| {
        let f = mesh_figures_with(img, &cpu, Coverage::Alpha, |i| {
            oracle.explain(i, rule.lighting_explains())
        });
        (f.passes(rule), f)
    };
    let (ok, f) = check(&compute, Rule::Oracle);
    assert!(ok, "{}", f.summary());
    let n = oracle.visibility.winner.len();
    let same = |i: usize| {
        let (x, y) = (i as u32 % s.width, i as u32 / s.width);
        compute.get_pixel(x, y) == cpu.get_pixel(x, y)
    };
    let plain = (0..n)
        .find(|&i| oracle.visibility.covered(i) && oracle.explain(i, true).is_none() && same(i))
        .unwrap();
    let on_edge = (0..n)
        .find(|&i| oracle.explain(i, true) == Some(Explanation::Lighting))
        .expect("pixels near a lighting discontinuity in the default scene");
    let bump = |i: usize, by: u8| {
        let mut img = compute.clone();
        let (x, y) = (i as u32 % s.width, i as u32 / s.width);
        let p = img.get_pixel_mut(x, y);
        p[1] = if p[1] >= 128 { p[1] - by } else { p[1] + by };
        img
    };
    // One pixel of 76 800, where nothing explains a difference: 2/255 off
    // passes, 3/255 fails (the old rule let 0.1% of the image differ).
    let (ok, f) = check(&bump(plain, 2), Rule::Oracle);
    assert!(ok, "{}", f.summary());
    let (ok, f) = check(&bump(plain, 3), Rule::Oracle);
    assert!(!ok && f.unexplained == 1, "{}", f.summary());
    // At a lighting discontinuity: explained on the lit pairs, not between
    // shader variants, which must agree within 1/255 everywhere.
    let wrong = bump(on_edge, 100);
    for rule in [Rule::Oracle, Rule::GpuPair] {
        let (ok, f) = check(&wrong, rule);
        assert!(ok && f.explained_lighting >= 1, "{rule:?}: {}", f.summary());
    }
    let (ok, f) = check(&wrong, Rule::Variants);
    assert!(!ok, "{}", f.summary());
    // The same pixel off a discontinuity fails both lit pairs.
    let (ok, f) = check(&bump(plain, 100), Rule::GpuPair);
    assert!(!ok && f.unexplained == 1, "{}", f.summary());
}
