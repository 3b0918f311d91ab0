//! Transparency: interpolated and filtered layers against hand-computed
//! pixels, independence from the objects' order on every path, the layer
//! bound's overflow count, the passes an opaque scene does not pay for, and
//! the material keys' errors.

mod common;

use std::path::Path;

use common::{gpu, mesh_scene};
use image::{Rgba, RgbaImage};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use trazo::compare::{compare_mesh, differing_pixels};
use trazo::render::{cpu_mesh, Variant};
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::Scene3D;
use trazo::shade::Effects;

/// Parallel projection down -z onto a 16x16 target, window [-1, 1]^2 (a
/// pixel is 1/8 wide), ambient light 1 and no lights, so a surface's colour
/// is its Ka. Three flat boxes (their back faces culled, their sides edge
/// on): an opaque back plate over the top half, the interpolated `a`
/// (Kt 0.3) over the left half, and the filtered `b` (Kt 0.6, Ot
/// [1, 0.5, 0.2]) over the middle band, nearest.
fn quads(layers: Option<u32>) -> String {
    let bound = layers.map_or(String::new(), |n| format!("transparency_layers = {n}\n"));
    format!(
        r#"width = 16
height = 16
background = [24, 44, 64]
ambient = [1.0, 1.0, 1.0]
{bound}
[camera]
type = "look-at"
projection = "parallel"
eye = [0.0, 0.0, 5.0]
center = [0.0, 0.0, 0.0]
window = [-1.0, -1.0, 1.0, 1.0]
near = 1.0
far = 10.0

[materials.back]
ka = [0.2, 0.4, 0.6]
kd = [0.0, 0.0, 0.0]

[materials.a]
ka = [0.9, 0.5, 0.1]
kd = [0.0, 0.0, 0.0]
kt = 0.3
transparency = "interpolated"

[materials.b]
ka = [0.12, 0.3, 0.5]
kd = [0.0, 0.0, 0.0]
kt = 0.6
ot = [1.0, 0.5, 0.2]
transparency = "filtered"

[[objects]]
material = "b"
mesh = {{ type = "box", size = [1.5, 1.0, 0.01] }}
transforms = [{{ translate = [0.25, 0.0, 1.0] }}]

[[objects]]
material = "back"
mesh = {{ type = "box", size = [2.0, 1.0, 0.01] }}
transforms = [{{ translate = [0.0, 0.5, -1.0] }}]

[[objects]]
material = "a"
mesh = {{ type = "box", size = [1.0, 2.0, 0.01] }}
transforms = [{{ translate = [-0.5, 0.0, 0.0] }}]
"#
    )
}

/// Sample pixels of [`quads`] and their colours, worked by hand in f64 from
/// I = (1 - Kt) I1 + Kt I2 (a) and I = I1 + Kt Ot I2 (b), where I2 at the
/// back is the 8-bit back plate (0.2, 0.4, 0.6) * 255 = (51, 102, 153) or
/// the background, then * 255 rounded. None of the products lies within
/// 0.04 of a rounding boundary, far beyond the f32 error.
const EXPECTED: [((u32, u32), [u8; 3]); 8] = [
    // back plate only
    ((13, 2), [51, 102, 153]),
    // background only
    ((13, 13), [24, 44, 64]),
    // a over back: 0.7 (0.9, 0.5, 0.1) + 0.3 (51, 102, 153) / 255
    //   = (0.69, 0.47, 0.25) -> (175.95, 119.85, 63.75)
    ((2, 2), [176, 120, 64]),
    // a over the background: 0.7 Ka + 0.3 (24, 44, 64) / 255
    //   -> (167.85, 102.45, 37.05)
    ((2, 13), [168, 102, 37]),
    // b over back: (0.12, 0.3, 0.5) + 0.6 (1, 0.5, 0.2) (51, 102, 153) / 255
    //   -> (61.2, 107.1, 145.86)
    ((10, 5), [61, 107, 146]),
    // b over the background -> (45.0, 89.7, 135.18)
    ((10, 10), [45, 90, 135]),
    // b over a over back: Ka_b + 0.6 Ot (0.69, 0.47, 0.25)
    //   -> (136.17, 112.455, 135.15)
    ((5, 5), [136, 112, 135]),
    // b over a over the background -> (131.31, 107.235, 131.946)
    ((5, 10), [131, 107, 132]),
];

fn check_expected(name: &str, image: &RgbaImage) {
    for ((x, y), rgb) in EXPECTED {
        let want = Rgba([rgb[0], rgb[1], rgb[2], 255]);
        assert_eq!(*image.get_pixel(x, y), want, "{name}: pixel ({x}, {y})");
    }
}

#[test]
fn interpolated_and_filtered_layers_match_hand_computed_pixels() {
    let scene = mesh_scene(&quads(None));
    let e = Effects::of(&scene);
    assert!(e.interpolated && e.filtered, "{}", e.describe());
    check_expected("cpu", &cpu_mesh(&scene, Variant::Specialised).frame.image);
    let mut g = gpu();
    for name in g.raster_device_strategies() {
        let m = g.render_mesh(name, &scene, Variant::Specialised);
        check_expected(name, &m.frame.image);
        let layers = m.frame.layers.expect("a frame with transparent layers");
        assert_eq!(layers.bound, 8, "{name}");
        assert_eq!(layers.overflowed, 0, "{name}");
    }
}

#[test]
fn past_the_layer_bound_only_the_nearest_layers_are_drawn_and_the_rest_counted() {
    let scene = mesh_scene(&quads(Some(1)));
    // Pixels where b lies over a: x in [-0.5, 0), y in [-0.5, 0.5), 4 x 8.
    let overlap = 4 * 8;
    let mut g = gpu();
    for name in g.raster_device_strategies() {
        let m = g.render_mesh(name, &scene, Variant::Specialised);
        let layers = m.frame.layers.expect("layers");
        assert_eq!(layers.bound, 1, "{name}");
        assert_eq!(layers.overflowed, overlap, "{name}");
        // Only b is folded over the back plate where a lies between them.
        assert_eq!(
            *m.frame.image.get_pixel(5, 5),
            Rgba([61, 107, 146, 255]),
            "{name}"
        );
        // One layer alone is drawn in full.
        assert_eq!(
            *m.frame.image.get_pixel(2, 2),
            Rgba([176, 120, 64, 255]),
            "{name}"
        );
    }
}

/// assets/transparency.toml at 64x48.
fn small_asset() -> Scene3D {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/transparency.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text
        .replace("width = 192", "width = 64")
        .replace("height = 144", "height = 48");
    mesh_scene(&text)
}

#[test]
fn shuffling_the_objects_gives_an_identical_image_on_every_path() {
    let base = small_asset();
    let mut g = gpu();
    let mut names = g.raster_device_strategies();
    names.push("cpu");
    let render = |g: &mut common::Gpu, name: &str, s: &Scene3D| {
        if name == "cpu" {
            cpu_mesh(s, Variant::Specialised).frame.image
        } else {
            g.render_mesh(name, s, Variant::Specialised).frame.image
        }
    };
    let reference: Vec<RgbaImage> = names.iter().map(|n| render(&mut g, n, &base)).collect();
    let mut rng = Pcg64::seed_from_u64(10);
    for round in 0..2 {
        let mut s = base.clone();
        while s.objects == base.objects {
            s.objects.shuffle(&mut rng);
        }
        for (name, want) in names.iter().zip(&reference) {
            let got = render(&mut g, name, &s);
            let differ = differing_pixels(want, &got);
            assert!(
                differ.is_empty(),
                "{name}, shuffle {round}: {differ:?} differ"
            );
        }
    }
}

#[test]
fn the_paths_agree_with_each_other_and_the_oracle() {
    let mut g = gpu();
    for (what, scene) in [
        ("quads", mesh_scene(&quads(None))),
        ("asset", small_asset()),
    ] {
        let c = compare_mesh(g.inner(), &scene).unwrap_or_else(|e| panic!("{what}: {e}"));
        // Only the ray casters, which trace no transparency yet, sit out.
        common::drawn_strategies(what, &g.inner().strategies(), &c.skipped);
        for p in &c.pairs {
            assert!(
                p.pass,
                "{what}: {} vs {}: {}",
                p.a,
                p.b,
                p.figures.summary()
            );
        }
        // The two GPU paths fold with the same passes: identical on lavapipe.
        let pair = c
            .pairs
            .iter()
            .find(|p| p.a == "graphics" && p.b == "compute")
            .expect("graphics vs compute");
        assert_eq!(
            pair.figures.differing,
            0,
            "{what}: {}",
            pair.figures.summary()
        );
    }
}

#[test]
fn an_opaque_scene_runs_no_layer_passes() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/oblique.toml");
    let scene = file3d::load(
        &path,
        &Limits {
            max_dimension: 4096,
        },
    )
    .unwrap();
    assert!(!Effects::of(&scene).transparency());
    let mut g = gpu();
    for name in g.raster_device_strategies() {
        let m = g.render_mesh(name, &scene, Variant::Specialised);
        assert!(m.frame.layers.is_none(), "{name}");
        assert!(
            m.frame.passes.iter().all(|p| !p.pass.contains("layers")),
            "{name}: {:?}",
            m.frame.passes
        );
    }
}

fn error(material: &str) -> String {
    let text = quads(None).replace(
        "[materials.back]",
        &format!("[materials.bad]\n{material}\n\n[materials.back]"),
    );
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    match file3d::parse(
        &text,
        "t.toml",
        &assets,
        &Limits {
            max_dimension: 4096,
        },
    ) {
        Ok(_) => panic!("expected an error for {material}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_transparency_keys_name_the_file_and_field() {
    let cases = [
        ("kt = 1.5", "materials.bad.kt", "outside 0..=1"),
        ("kt = -0.1", "materials.bad.kt", "outside 0..=1"),
        ("kt = nan", "materials.bad.kt", "not a finite number"),
        (
            "transparency = \"filtered\"",
            "materials.bad.transparency",
            "needs `kt`",
        ),
        (
            "kt = 0.5\not = [1.0, 1.0, 1.0]",
            "materials.bad.ot",
            "only the filtered form",
        ),
        (
            "kt = 0.5\ntransparency = \"filtered\"\not = [1.0, 2.0, 1.0]",
            "materials.bad.ot[1]",
            "above 1",
        ),
        (
            "kt = 0.5\ntransparency = \"filtered\"\not = [1.0, -2.0, 1.0]",
            "materials.bad.ot[1]",
            "negative",
        ),
        (
            "kt = 0.5\ntransparency = \"frosted\"",
            "transparency",
            "unknown variant",
        ),
    ];
    for (keys, field, message) in cases {
        let e = error(keys);
        assert!(e.starts_with("t.toml"), "{keys}: {e}");
        assert!(e.contains(field) && e.contains(message), "{keys}: {e}");
    }
    let bound = quads(Some(0));
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let e = file3d::parse(
        &bound,
        "t.toml",
        &assets,
        &Limits {
            max_dimension: 4096,
        },
    )
    .expect_err("an error for 0 layers")
    .to_string();
    assert!(e.contains("transparency_layers"), "{e}");
}
