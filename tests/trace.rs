//! Ray-traced effects (mirrors, refraction, shadow rays): the scene keys
//! and their errors, the rasterizers' refusal, and the example scenes on
//! the host oracle. The optics themselves are unit-tested in `ray::trace`
//! and `ray::optics`.

mod common;

use trazo::gpu::GpuError;
use trazo::ray::render::render;
use trazo::ray::trace::{raster_refusal, DEFAULT_DEPTH, MAX_DEPTH};
use trazo::render::Variant;
use trazo::scene::file3d;
use trazo::scene::source::Limits;

const LIMITS: Limits = Limits { max_dimension: 64 };

const BASE: &str = "width = 16\nheight = 16\n[camera]\ntype = \"look-at\"\nprojection = \"perspective\"\n\
    eye = [0.0, 0.0, 5.0]\ncenter = [0.0, 0.0, 0.0]\nwindow = [-1.0, -1.0, 1.0, 1.0]\nnear = 2.0\nfar = 10.0\n\
    [[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nintensity = [1.0, 1.0, 1.0]\n";

fn with(extra: &str, material: &str) -> String {
    format!(
        "{BASE}{extra}[materials.m]\n{material}\n[[objects]]\nname = \"ball\"\nmaterial = \"m\"\n\
         shape = {{ type = \"sphere\", radius = 0.8 }}\n"
    )
}

fn error(text: &str) -> String {
    match file3d::parse(text, "t.toml", std::path::Path::new("."), &LIMITS) {
        Ok(_) => panic!("expected an error:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_mirror_refraction_and_depth_values_are_one_line_errors_naming_the_field() {
    for (extra, material, field, what) in [
        ("", "kr = 1.5", "materials.m.kr", "outside 0..=1"),
        ("", "kr = -0.1", "materials.m.kr", "outside 0..=1"),
        ("", "kr = nan", "materials.m.kr", "finite"),
        ("", "kt = 0.5\neta = 0.0", "materials.m.eta", "positive"),
        ("", "kt = 0.5\neta = -1.5", "materials.m.eta", "positive"),
        ("", "kt = 0.5\neta = inf", "materials.m.eta", "finite"),
        ("", "eta = 1.5", "materials.m.eta", "needs `kt`"),
        ("", "kt = 0.0\neta = 1.5", "materials.m.kt", "(0, 1]"),
        (
            "",
            "kt = 0.5\neta = 1.5\not = [1.0, 0.5, 0.5]",
            "materials.m.ot",
            "filtered",
        ),
        ("[rays]\ndepth = 9\n", "", "rays.depth", "out of range"),
        ("[rays]\ndepth = -1\n", "", "rays.depth", "out of range"),
        ("[rays]\nbounces = 2\n", "", "bounces", "unknown field"),
    ] {
        let e = error(&with(extra, material));
        assert!(!e.contains('\n'), "one line: {e}");
        assert!(e.contains("t.toml"), "{e}");
        assert!(e.contains(field) && e.contains(what), "{field}: {e}");
    }
    let ok = |extra: &str, material: &str| {
        file3d::parse(
            &with(extra, material),
            "t.toml",
            std::path::Path::new("."),
            &LIMITS,
        )
        .unwrap_or_else(|e| panic!("{e}"))
    };
    assert_eq!(ok("", "").ray_depth, DEFAULT_DEPTH);
    assert_eq!(ok("[rays]\ndepth = 8\n", "").ray_depth, MAX_DEPTH);
    let glass = ok("", "kt = 0.9\neta = 1.5\nkr = 0.25");
    let m = &glass.materials[glass.objects[0].material as usize];
    assert_eq!(m.kr, 0.25);
    assert_eq!(m.refraction.map(|r| (r.kt, r.eta)), Some((0.9, 1.5)));
    assert!(m.transmission.is_none(), "no blend form named");
}

#[test]
fn rasterizers_refuse_mirrors_and_unblended_refraction_by_name() {
    let mut g = common::gpu();
    let mirror = common::mesh_scene(&with("", "kr = 0.5"));
    let glass = common::mesh_scene(&with("", "kt = 0.5\neta = 1.5"));
    let blended = common::mesh_scene(&with(
        "",
        "kt = 0.5\neta = 1.5\ntransparency = \"interpolated\"",
    ));
    for name in g.strategies() {
        for (scene, key) in [(&mirror, "`kr`"), (&glass, "`eta`")] {
            match g.inner().render_mesh(name, scene, Variant::Specialised) {
                Err(GpuError::Unsupported { strategy, reason }) => {
                    assert_eq!(strategy, name);
                    assert!(
                        reason.contains("object `ball`") && reason.contains(key),
                        "{name}: {reason}"
                    );
                }
                other => panic!("{name}: {key} not refused: {:?}", other.map(|_| ())),
            }
        }
        // With a blend form named, the rasterizers blend (Kt as written).
        g.inner()
            .render_mesh(name, &blended, Variant::Specialised)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    // The GPU ray caster casts no secondary rays yet: it refuses too.
    if g.inner().strategy("rays").is_err() {
        let reg = &trazo::raster::rays::REGISTRATION;
        let made = (reg.make)(g.inner().gpu()).unwrap();
        g.inner().register(reg.info, made).unwrap();
    }
    for (scene, what) in [(&mirror, "mirrors (kr)"), (&glass, "refraction (eta)")] {
        match g.inner().render_mesh("rays", scene, Variant::Specialised) {
            Err(GpuError::Unsupported { reason, .. }) => assert!(reason.contains(what), "{reason}"),
            other => panic!("rays: {what} not refused: {:?}", other.map(|_| ())),
        }
    }
}

#[test]
fn the_effect_examples_load_and_trace_on_the_host() {
    for (file, min_depth) in [("assets/glass-sphere.toml", 2), ("assets/mirror.toml", 1)] {
        let big = Limits {
            max_dimension: 4096,
        };
        let scene = file3d::load(std::path::Path::new(file), &big).unwrap();
        assert!(scene.ray_depth >= min_depth, "{file}");
        assert!(raster_refusal(&scene).is_some(), "{file}");
        let cast = render(&scene);
        let covered = cast.object.iter().filter(|&&o| o != u32::MAX).count();
        assert!(covered > 1000, "{file}: {covered}");
        // Without the effects (depth 0: primary rays only) the image changes.
        let mut flat = scene.clone();
        flat.ray_depth = 0;
        let differ = render(&flat)
            .image
            .pixels()
            .zip(cast.image.pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(differ > 100, "{file}: {differ}");
    }
}
