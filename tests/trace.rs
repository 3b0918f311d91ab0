//! Ray-traced effects (mirrors, refraction, shadow rays): the scene keys
//! and their errors, the rasterizers' refusal, the example scenes on the
//! host oracle, and the GPU ray caster's shadow rays and secondary rays
//! against the host tracer (identical coverage, within 2/255 on lavapipe).
//! The optics themselves are unit-tested in `ray::trace` and
//! `ray::optics`.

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
    let rasterizers: Vec<&str> = g
        .inner()
        .strategies()
        .iter()
        .filter(|i| !i.draws.rays && i.runs == trazo::raster::strategy::Runs::Device)
        .map(|i| i.name)
        .collect();
    // The CPU oracle draws them with the host tracer: its image is
    // `ray::render`'s.
    for scene in [&mirror, &glass] {
        let cpu = g
            .inner()
            .render_mesh("cpu", scene, Variant::Specialised)
            .unwrap();
        common::assert_same(
            "cpu-traces",
            ("cpu", &cpu.frame.image),
            ("host tracer", &render(scene).image),
        );
    }
    for name in rasterizers {
        for (scene, key) in [(&mirror, "`kr`"), (&glass, "`eta`")] {
            match g.inner().render_mesh(name, scene, Variant::Specialised) {
                Err(GpuError::Unsupported { strategy, reason }) => {
                    assert_eq!(strategy, name);
                    assert!(
                        reason.contains("object `ball`")
                            && reason.contains(key)
                            && reason.contains("--raster rays"),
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
    // The GPU ray caster traces them (tests below).
    for scene in [&mirror, &glass] {
        rays(&mut g)
            .render_mesh("rays", scene, Variant::Specialised)
            .unwrap();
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

/// The GPU ray caster, registered through the seam (not built in yet).
fn rays(g: &mut common::Gpu) -> &mut trazo::render::Renderer {
    if g.inner().strategy("rays").is_err() {
        let reg = &trazo::raster::rays::REGISTRATION;
        let made = (reg.make)(g.inner().gpu()).unwrap();
        g.inner().register(reg.info, made).unwrap();
    }
    g.inner()
}

/// A ball, a mesh box and a post over a checkered floor of exact tiles,
/// lit by a directional and a point light; `shadows` on both or neither.
fn shadow_scene(shadows: bool) -> String {
    let mut s = format!(
        "width = 40\nheight = 32\nbackground = [10, 20, 40]\n\
         [camera]\ntype = \"look-at\"\nprojection = \"perspective\"\n\
         eye = [0.5, 3.0, 4.5]\ncenter = [0.0, 0.0, 0.0]\nwindow = [-1.25, -1.0, 1.25, 1.0]\nnear = 2.0\nfar = 20.0\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-0.5, -1.0, -0.3]\nintensity = [0.6, 0.6, 0.6]\nshadows = {shadows}\n\
         [[lights]]\ntype = \"point\"\nposition = [1.5, 2.5, 1.0]\nintensity = [0.5, 0.5, 0.4]\nshadows = {shadows}\n\
         [materials.light]\nkd = [0.8, 0.8, 0.75]\n[materials.dark]\nkd = [0.3, 0.1, 0.1]\n\
         [materials.red]\nkd = [0.8, 0.1, 0.1]\nks = [0.4, 0.4, 0.4]\nns = 20\n\
         [[objects]]\nname = \"ball\"\nmaterial = \"red\"\nshape = {{ type = \"sphere\", radius = 0.45 }}\n\
         transforms = [{{ translate = [-0.3, 0.55, 0.2] }}]\n\
         [[objects]]\nname = \"crate\"\nmaterial = \"red\"\nmesh = {{ type = \"box\", size = [0.5, 0.5, 0.5] }}\n\
         transforms = [{{ rotate_y = 30 }}, {{ translate = [0.8, 0.35, -0.4] }}]\n\
         [[objects]]\nname = \"post\"\nmaterial = \"red\"\nshape = {{ type = \"cylinder\", radius = 0.12, height = 0.8 }}\n\
         transforms = [{{ rotate_x = 20 }}, {{ translate = [-1.0, 0.5, -0.6] }}]\n"
    );
    for i in 0..4 {
        for j in 0..4 {
            let m = if (i + j) % 2 == 0 { "light" } else { "dark" };
            let (x, z) = (-1.5 + f64::from(i), -1.5 + f64::from(j));
            s += &format!(
                "[[objects]]\nname = \"tile\"\nmaterial = \"{m}\"\n\
                 shape = {{ type = \"box\", size = [1.0, 0.1, 1.0] }}\n\
                 transforms = [{{ translate = [{x:?}, 0.05, {z:?}] }}]\n"
            );
        }
    }
    s
}

/// (pixels covered by one and not the other, covered pixels beyond the
/// shading bound) of the GPU ray caster against the host's trace, and the
/// GPU's pass names.
fn against_host(
    g: &mut common::Gpu,
    scene: &trazo::scene::space::Scene3D,
) -> (usize, usize, Vec<String>) {
    let frame = rays(g)
        .render_mesh("rays", scene, Variant::Specialised)
        .unwrap();
    let host = render(scene);
    let (mut coverage, mut shading) = (0, 0);
    for (i, (a, b)) in frame
        .frame
        .image
        .pixels()
        .zip(host.image.pixels())
        .enumerate()
    {
        if (a.0 != scene.background) != (host.object[i] != u32::MAX) {
            coverage += 1;
        } else if a
            .0
            .iter()
            .zip(b.0)
            .any(|(x, y)| x.abs_diff(y) > trazo::compare::SHADING_BOUND)
        {
            shading += 1;
        }
    }
    for p in &frame.frame.passes {
        eprintln!("{}: {:.2} ms", p.pass, p.ms);
    }
    let mut passes: Vec<String> = frame.frame.passes.iter().map(|p| p.pass.clone()).collect();
    passes.dedup();
    (coverage, shading, passes)
}

#[test]
fn gpu_shadow_rays_agree_with_the_host_and_run_only_on_demand() {
    let mut g = common::gpu();
    let lit = common::mesh_scene(&shadow_scene(false));
    let shadowed = common::mesh_scene(&shadow_scene(true));
    // The host's shadows darken some pixels.
    let differ = render(&lit)
        .image
        .pixels()
        .zip(render(&shadowed).image.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differ > 20, "{differ}");
    let (coverage, shading, plain) = against_host(&mut g, &lit);
    assert_eq!((coverage, shading), (0, 0), "without shadows");
    let (coverage, shading, passes) = against_host(&mut g, &shadowed);
    eprintln!("shadow rays: passes {passes:?}");
    assert_eq!((coverage, shading), (0, 0), "with shadow rays");
    assert_eq!(
        plain,
        ["geometry (cpu)", "cast", "shade"],
        "no shadowing light: today's passes"
    );
    assert_eq!(passes, ["geometry (cpu)", "cast", "shadow rays", "shade"]);
}

/// The host trace as an anti-aliasing painter: the oracle of `--aa` on rays.
struct HostRays;

impl trazo::aa::render::Painter for HostRays {
    fn flat(
        &mut self,
        _: &trazo::scene::Scene2D,
        _: Option<trazo::scene::LineAlgorithm>,
        _: u32,
    ) -> trazo::gpu::GpuResult<trazo::raster::Frame> {
        Err(GpuError::Unsupported {
            strategy: "rays-host",
            reason: "3D only".into(),
        })
    }

    fn space(
        &mut self,
        scene: &trazo::scene::space::Scene3D,
        _: u32,
    ) -> trazo::gpu::GpuResult<trazo::raster::Frame> {
        Ok(trazo::raster::Frame::wall_clock(render(scene).image, 0.0))
    }
}

#[test]
fn stochastic_sampling_takes_the_ray_caster_with_its_shadow_rays() {
    let mut g = common::gpu();
    let scene = common::mesh_scene(&shadow_scene(true));
    let aa = trazo::aa::Antialias::new("jitter:2".parse().unwrap());
    let info = rays(&mut g).strategy("rays").unwrap();
    let gpu = rays(&mut g)
        .render_mesh_aa("rays", &scene, Variant::Specialised, &aa)
        .unwrap();
    assert_eq!(gpu.samples_per_pixel, 4);
    let host = trazo::aa::render::space(&info, &scene, &aa, 4096, &mut HostRays).unwrap();
    // Each sample within the rays bound, so their weighted mean too.
    let beyond = gpu
        .image
        .pixels()
        .zip(host.image.pixels())
        .filter(|(a, b)| {
            a.0.iter()
                .zip(b.0)
                .any(|(x, y)| x.abs_diff(y) > trazo::compare::SHADING_BOUND)
        })
        .count();
    assert_eq!(beyond, 0);
    // The jittered samples are not the pixel centres.
    let centres = render(&scene).image;
    assert_ne!(gpu.image, centres);
}

#[test]
fn the_shadows_example_casts_the_host_s_shadow_rays_on_the_gpu() {
    // assets/shadows.toml at a quarter of its size: three shadowing lights
    // (directional, point, spot) over mesh objects.
    let mut s = common::mesh_scene(&std::fs::read_to_string("assets/shadows.toml").unwrap());
    s.width /= 4;
    s.height /= 4;
    s.viewport.x /= 4.0;
    s.viewport.y /= 4.0;
    s.viewport.width /= 4.0;
    s.viewport.height /= 4.0;
    let mut g = common::gpu();
    let (coverage, shading, passes) = against_host(&mut g, &s);
    eprintln!("shadows.toml: coverage {coverage}, shading {shading}");
    assert!(passes.contains(&"shadow rays".to_string()));
    assert_eq!((coverage, shading), (0, 0));
}

// ---- Secondary rays on the GPU (`rays`) against the host tracer ----

/// A checkered floor of exact tiles under a directional light (shadowing
/// when `shadows`), `depth` bounces, and `body` (materials and objects).
fn traced_scene(depth: u32, shadows: bool, body: &str) -> String {
    let mut s = format!(
        "width = 48\nheight = 36\nbackground = [10, 20, 40]\n\
         [camera]\ntype = \"look-at\"\nprojection = \"perspective\"\n\
         eye = [0.6, 2.4, 4.2]\ncenter = [0.0, 0.4, 0.0]\nwindow = [-1.2, -0.9, 1.2, 0.9]\nnear = 2.0\nfar = 20.0\n\
         [rays]\ndepth = {depth}\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-0.4, -1.0, -0.5]\nintensity = [0.8, 0.8, 0.75]\nshadows = {shadows}\n\
         [materials.light]\nkd = [0.8, 0.8, 0.75]\n[materials.dark]\nkd = [0.3, 0.1, 0.1]\n\
         [materials.red]\nka = [0.5, 0.1, 0.1]\nkd = [0.8, 0.1, 0.1]\nks = [0.4, 0.4, 0.4]\nns = 20\n\
         [materials.mirror]\nka = [0.02, 0.02, 0.02]\nkd = [0.05, 0.05, 0.06]\nkr = 0.85\n\
         [materials.glass]\nka = [0.02, 0.02, 0.02]\nkd = [0.02, 0.02, 0.02]\nks = [0.5, 0.5, 0.5]\nns = 60\nkr = 0.1\nkt = 0.85\neta = 1.5\n\
         [materials.solid-glass]\nka = [0.02, 0.02, 0.02]\nkd = [0.02, 0.02, 0.02]\nkt = 0.9\neta = 1.5\n\
         [materials.air]\nka = [0.0, 0.0, 0.0]\nkd = [0.0, 0.0, 0.0]\nkt = 1.0\neta = 1.0\n\
         {body}"
    );
    for i in 0..4 {
        for j in 0..4 {
            let m = if (i + j) % 2 == 0 { "light" } else { "dark" };
            let (x, z) = (-1.5 + f64::from(i), -1.5 + f64::from(j));
            s += &format!(
                "[[objects]]\nname = \"tile\"\nmaterial = \"{m}\"\n\
                 shape = {{ type = \"box\", size = [1.0, 0.1, 1.0] }}\n\
                 transforms = [{{ translate = [{x:?}, -0.05, {z:?}] }}]\n"
            );
        }
    }
    s
}

const BALL: &str = "[[objects]]\nname = \"ball\"\nmaterial = \"red\"\n\
    shape = { type = \"sphere\", radius = 0.35 }\ntransforms = [{ translate = [-0.7, 0.35, 0.3] }]\n\
    [[objects]]\nname = \"crate\"\nmaterial = \"red\"\nmesh = { type = \"box\", size = [0.4, 0.4, 0.4] }\n\
    transforms = [{ rotate_y = 30 }, { translate = [0.9, 0.2, 0.5] }]\n";

const MIRROR: &str = "[[objects]]\nname = \"mirror\"\nmaterial = \"mirror\"\n\
    shape = { type = \"box\", size = [3.0, 1.6, 0.1] }\n\
    transforms = [{ rotate_y = 10 }, { translate = [0.0, 0.8, -1.3] }]\n";

const GLASS_BALL: &str = "[[objects]]\nname = \"glass\"\nmaterial = \"glass\"\n\
    shape = { type = \"sphere\", radius = 0.55 }\ntransforms = [{ translate = [0.1, 0.55, 0.2] }]\n";

/// What the GPU's traced image does against the host tracer's.
#[derive(Debug, Default, PartialEq)]
struct Traced {
    coverage: usize,
    /// Covered pixels beyond SHADING_BOUND, away from the host's lighting
    /// edges.
    beyond: usize,
    /// Pixels at the host's lighting edges, and the largest channel
    /// difference elsewhere.
    edges: usize,
    max_diff: u8,
}

fn traced_against_host(
    g: &mut common::Gpu,
    scene: &trazo::scene::space::Scene3D,
) -> (Traced, Vec<String>, image::RgbaImage) {
    let frame = rays(g)
        .render_mesh("rays", scene, Variant::Specialised)
        .unwrap();
    let host = render(scene);
    let mut out = Traced::default();
    for (i, (a, b)) in frame
        .frame
        .image
        .pixels()
        .zip(host.image.pixels())
        .enumerate()
    {
        let d =
            a.0.iter()
                .zip(b.0)
                .map(|(x, y)| x.abs_diff(y))
                .max()
                .unwrap();
        if (a.0 != scene.background) != (host.object[i] != u32::MAX) {
            out.coverage += 1;
        } else if host.lighting_edge[i] {
            out.edges += 1;
        } else {
            out.max_diff = out.max_diff.max(d);
            if d > trazo::compare::SHADING_BOUND {
                out.beyond += 1;
            }
        }
    }
    let mut passes: Vec<String> = frame.frame.passes.iter().map(|p| p.pass.clone()).collect();
    passes.dedup();
    (out, passes, frame.frame.image)
}

/// Pixels of the host's trace that the effects change (against depth 0).
fn effect_pixels(scene: &trazo::scene::space::Scene3D) -> usize {
    let mut flat = scene.clone();
    flat.ray_depth = 0;
    render(scene)
        .image
        .pixels()
        .zip(render(&flat).image.pixels())
        .filter(|(a, b)| a != b)
        .count()
}

fn assert_traced(name: &str, t: &Traced) {
    eprintln!("{name}: {t:?}");
    assert_eq!((t.coverage, t.beyond), (0, 0), "{name}: {t:?}");
}

#[test]
fn gpu_mirrors_agree_with_the_host_tracer_shadow_rays_seen_in_them_included() {
    let mut g = common::gpu();
    for shadows in [false, true] {
        let s = common::mesh_scene(&traced_scene(2, shadows, &format!("{MIRROR}{BALL}")));
        assert!(effect_pixels(&s) > 200, "the mirror shows something");
        let (t, passes, _) = traced_against_host(&mut g, &s);
        assert_traced(&format!("mirror, shadows {shadows}"), &t);
        let expect: &[&str] = if shadows {
            &["geometry (cpu)", "cast", "shadow rays", "shade"]
        } else {
            &["geometry (cpu)", "cast", "shade"]
        };
        assert_eq!(passes, expect);
    }
}

#[test]
fn gpu_refraction_agrees_with_the_host_tracer_at_every_depth() {
    let mut g = common::gpu();
    // A glass ball (mirror and refraction both: 2^(d+1) - 1 waves) on the
    // checkered floor, at depths 0, 1 and 3.
    for depth in [0, 1, 3] {
        let s = common::mesh_scene(&traced_scene(depth, true, &format!("{GLASS_BALL}{BALL}")));
        let changed = effect_pixels(&s);
        eprintln!("glass ball, depth {depth}: {changed} pixels changed by the effects");
        assert_eq!(changed > 50, depth > 0, "{depth}: {changed}");
        let (t, _, _) = traced_against_host(&mut g, &s);
        assert_traced(&format!("glass ball, depth {depth}"), &t);
    }
}

#[test]
fn gpu_nested_media_and_the_deepest_chain_agree_with_the_host_tracer() {
    let mut g = common::gpu();
    // An air bubble in a glass ball in a glass ball of the same index, at
    // the most bounces a scene may ask for (a chain: no material both
    // mirrors and refracts).
    let nested = format!(
        "{BALL}[[objects]]\nname = \"outer\"\nmaterial = \"solid-glass\"\n\
         shape = {{ type = \"sphere\", radius = 0.7 }}\ntransforms = [{{ translate = [0.1, 0.7, 0.0] }}]\n\
         [[objects]]\nname = \"inner\"\nmaterial = \"solid-glass\"\n\
         shape = {{ type = \"sphere\", radius = 0.45 }}\ntransforms = [{{ translate = [0.15, 0.7, 0.05] }}]\n\
         [[objects]]\nname = \"bubble\"\nmaterial = \"air\"\n\
         mesh = {{ type = \"sphere\", radius = 0.2 }}\ntransforms = [{{ translate = [0.2, 0.75, 0.1] }}]\n"
    );
    let s = common::mesh_scene(&traced_scene(MAX_DEPTH, false, &nested));
    assert_eq!(trazo::raster::rays::waves(&s), MAX_DEPTH + 1);
    assert!(effect_pixels(&s) > 100);
    let (t, _, _) = traced_against_host(&mut g, &s);
    assert_traced("nested media, depth 8", &t);
}

#[test]
fn an_eta_one_slab_changes_no_gpu_pixel_but_its_coverage() {
    let mut g = common::gpu();
    // Kt = 1, eta = 1 and no local light: the same ray goes on past it, so
    // every pixel is the image without the slab, bit for bit; only which
    // object the primary ray met first differs.
    let slab = "[[objects]]\nname = \"slab\"\nmaterial = \"air\"\n\
        shape = { type = \"box\", size = [1.6, 0.3, 1.6] }\ntransforms = [{ rotate_y = 25 }, { translate = [0.2, 0.4, 0.3] }]\n";
    let base = common::mesh_scene(&traced_scene(3, false, BALL));
    let with = common::mesh_scene(&traced_scene(3, false, &format!("{BALL}{slab}")));
    let (_, plain, a) = traced_against_host(&mut g, &base);
    let (t, passes, b) = traced_against_host(&mut g, &with);
    assert_traced("eta 1 slab", &t);
    assert_eq!(plain, passes);
    assert!(render(&with).object.contains(&18), "the slab is in view");
    common::assert_same("eta-one", ("without", &a), ("with the slab", &b));
}

#[test]
fn gpu_total_internal_reflection_in_a_glass_block_agrees_with_the_host() {
    use trazo::ray::trace::{Crossing, Leg, Tracer};
    let block = "[[objects]]\nname = \"block\"\nmaterial = \"solid-glass\"\n\
        shape = { type = \"box\", size = [1.2, 0.8, 1.2] }\ntransforms = [{ rotate_y = 40 }, { rotate_x = 15 }, { translate = [0.0, 0.6, 0.0] }]\n";
    let s = common::mesh_scene(&traced_scene(4, false, &format!("{BALL}{block}")));
    // Some primary rays are totally reflected inside the block.
    let tracer = Tracer::new(&s);
    let inverse = s.camera.clip_from_relative().inverse();
    let mut tir = 0;
    for y in 0..s.height {
        for x in 0..s.width {
            let ray =
                trazo::ray::cast::primary(&s, &inverse, f64::from(x) + 0.5, f64::from(y) + 0.5);
            let leg = Leg {
                ray,
                t_min: 0.0,
                t_max: 1.0,
                primary: true,
            };
            let path = tracer.transmitted_path(leg, 4);
            tir += usize::from(
                path.iter()
                    .any(|(_, c)| matches!(c, Some(Crossing::Reflected(..)))),
            );
        }
    }
    assert!(tir > 20, "{tir}");
    let mut g = common::gpu();
    let (t, _, _) = traced_against_host(&mut g, &s);
    assert_traced(&format!("glass block ({tir} pixels reflect totally)"), &t);
}
