//! MSAA 4x on the graphics pipeline against a supersample at the same
//! sample positions.
//!
//! Vulkan's standard 4-sample locations (`aa::method::STANDARD_4`), from
//! the pixel's top-left corner: (0.375, 0.125), (0.875, 0.375),
//! (0.125, 0.625), (0.625, 0.875). `Method::Pattern` of those positions
//! draws the scene moved by each offset on a strategy that does not
//! multisample and box-filters the four images on the host; MSAA samples
//! them in the rasterizer and averages in the resolve. Both round an
//! average of 8-bit values, so for white on black the number of covered
//! samples k (0..=4) is recovered from either image as round(4 v / 255)
//! and must be the same at every pixel; the bytes themselves may differ by
//! the rounding of k * 255 / 4.

mod common;

use common::{failure_dir, gpu, line, mesh_scene, scene};
use image::RgbaImage;
use trazo::aa::method::STANDARD_4;
use trazo::aa::render::MSAA_BYTES_PER_SAMPLE;
use trazo::aa::{Antialias, Method};
use trazo::compare::write_failure_images;
use trazo::gpu::GpuError;
use trazo::raster::geometry::GeometryStage;
use trazo::render::Variant;
use trazo::scene::file::Limits;
use trazo::scene::load::{load_any, AnyScene};
use trazo::scene::space::Scene3D;
use trazo::scene::{FillRule, LineAlgorithm, Polygon, Scene2D, Shape};

const F: i32 = 256; // trazo::constants::FIXED_ONE: pixels in fixed point

fn msaa() -> Antialias {
    Antialias::new(Method::Msaa { samples: 4 })
}

fn pattern() -> Antialias {
    Antialias::new(Method::Pattern(STANDARD_4.to_vec()))
}

fn white(points: Vec<[i32; 2]>, rule: FillRule) -> Shape {
    Shape::Polygon(Polygon {
        points,
        rule,
        color: [255, 255, 255],
    })
}

/// A deterministic stream of numbers in 0..n (xorshift).
struct Stream(u64);

impl Stream {
    fn below(&mut self, n: i32) -> i32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as i32
    }
}

/// Per pixel, the covered samples (0..=4) of a white-on-`background`
/// image resolved from 4 samples, with the channel that carries it; panics
/// where a value is not one a 4-sample average can round to.
fn counts(name: &str, image: &RgbaImage, channel: usize) -> Vec<u8> {
    image
        .enumerate_pixels()
        .map(|(x, y, p)| {
            let v = f64::from(p.0[channel]);
            let k = (v * 4.0 / 255.0).round();
            assert!(
                (v - k * 255.0 / 4.0).abs() <= 1.0,
                "{name}: pixel ({x},{y}) = {:?} is no average of 4 samples",
                p.0
            );
            k as u8
        })
        .collect()
}

/// Asserts equal sample counts per pixel; writes failure images otherwise.
fn assert_same_counts(
    name: &str,
    (an, a): (&str, &RgbaImage),
    (bn, b): (&str, &RgbaImage),
    channel: usize,
) {
    let (ca, cb) = (counts(name, a, channel), counts(name, b, channel));
    let w = a.width() as usize;
    let bad: Vec<String> = (0..ca.len())
        .filter(|&i| ca[i] != cb[i])
        .map(|i| format!("({},{}) {an}={} {bn}={}", i % w, i / w, ca[i], cb[i]))
        .collect();
    if !bad.is_empty() {
        let _ = write_failure_images(&failure_dir(), name, (an, a), (bn, b));
        panic!(
            "{name}: {} pixels cover different sample counts:\n  {}",
            bad.len(),
            bad.iter()
                .take(40)
                .cloned()
                .collect::<Vec<_>>()
                .join("\n  ")
        );
    }
}

/// How many pixels cover 0, 1, 2, 3 and 4 samples.
fn histogram(c: &[u8]) -> [usize; 5] {
    let mut h = [0; 5];
    for &k in c {
        h[usize::from(k)] += 1;
    }
    h
}

/// MSAA on graphics against the pattern on compute and cpu: equal counts,
/// and every partial count present (the scene really tests edges).
fn check_2d(name: &str, s: &Scene2D) {
    let mut g = gpu();
    let r = g.inner();
    let m = r.render_aa("graphics", s, None, &msaa()).expect("msaa");
    let c = r
        .render_aa("compute", s, None, &pattern())
        .expect("compute pattern");
    let o = r
        .render_aa("cpu", s, None, &pattern())
        .expect("cpu pattern");
    drop(g);
    assert_eq!(m.samples_per_pixel, 4);
    assert_eq!(m.passes, 1, "MSAA is one render");
    assert_eq!(c.passes, 4, "the pattern is one render per sample");
    assert_same_counts(
        name,
        ("graphics-msaa", &m.image),
        ("compute-pattern", &c.image),
        0,
    );
    assert_same_counts(
        name,
        ("graphics-msaa", &m.image),
        ("cpu-pattern", &o.image),
        0,
    );
    let h = histogram(&counts(name, &m.image, 0));
    assert!(
        h[1..4].iter().all(|&n| n > 0),
        "{name}: partial coverage missing, histogram {h:?}"
    );
    let bytes = m
        .image
        .pixels()
        .zip(c.image.pixels())
        .filter(|(a, b)| a != b)
        .count();
    println!("{name}: samples-covered histogram {h:?}; {bytes} pixels differ in bytes only by resolve rounding");
}

#[test]
fn random_triangles_cover_the_same_samples() {
    // One triangle per 16x16 cell, vertices anywhere on the 1/256 grid.
    let mut rng = Stream(0x9e37_79b9_7f4a_7c15);
    let mut shapes = Vec::new();
    for cell in 0..16 {
        let (ox, oy) = ((cell % 4) * 16 * F, (cell / 4) * 16 * F);
        let mut p = || [ox + rng.below(16 * F), oy + rng.below(16 * F)];
        shapes.push(white(vec![p(), p(), p()], FillRule::EvenOdd));
    }
    check_2d("random triangles", &scene(64, 64, shapes));
}

#[test]
fn slivers_and_ties_cover_the_same_samples() {
    let mut shapes = Vec::new();
    // Slivers: a tenth of a pixel to half a pixel thick, at shallow and
    // steep slopes.
    for i in 0..6 {
        let y = (2 + 5 * i) * F + 37 * i;
        let t = 26 + 20 * i; // thickness in 1/256 px
        shapes.push(white(
            vec![[F, y], [60 * F, y + 3 * F], [F, y + t]],
            FillRule::EvenOdd,
        ));
        let x = (2 + 5 * i) * F + 11 * i;
        shapes.push(white(
            vec![
                [x + 32 * F, 34 * F],
                [x + 32 * F + t, 34 * F],
                [x + 33 * F, 63 * F],
            ],
            FillRule::NonZero,
        ));
    }
    // Ties: vertices on the 1/8-pixel grid, so edges run exactly through
    // sample positions (the standard locations are multiples of 1/8).
    let e = F / 8;
    for i in 0..5 {
        let (x, y) = (2 * F + 6 * i * F, 40 * F + (i % 2) * 8 * F);
        shapes.push(white(
            vec![
                [x + e, y + 3 * e],
                [x + 5 * F + 3 * e, y + e],
                [x + 2 * F + 5 * e, y + 7 * F],
            ],
            FillRule::EvenOdd,
        ));
        // Axis-aligned edges through sample rows and columns.
        shapes.push(white(
            vec![
                [x + 3 * e, y + 8 * F + 5 * e],
                [x + 3 * F + 7 * e, y + 8 * F + 5 * e],
                [x + 3 * F + 7 * e, y + 10 * F + e],
                [x + 3 * e, y + 10 * F + e],
            ],
            FillRule::NonZero,
        ));
    }
    check_2d("slivers and ties", &scene(64, 64, shapes));
}

/// A five-pointed star {5/2}: its centre pentagon has winding 2, filled
/// by non-zero and empty under even-odd.
fn star(cx: f64, cy: f64, r: f64, rule: FillRule) -> Shape {
    let points = (0..5)
        .map(|i| {
            let a =
                std::f64::consts::TAU * f64::from(i * 2 % 5) / 5.0 - std::f64::consts::FRAC_PI_2;
            let f = f64::from(F);
            [
                ((cx + r * a.cos()) * f).round() as i32,
                ((cy + r * a.sin()) * f).round() as i32,
            ]
        })
        .collect();
    white(points, rule)
}

#[test]
fn stars_and_concave_polygons_under_both_rules_cover_the_same_samples() {
    let comb = |x0: i32, y0: i32, rule| {
        // A concave comb with near-horizontal teeth edges.
        let mut pts = vec![[x0, y0]];
        for t in 0..5 {
            let x = x0 + t * 5 * F + 3;
            pts.push([x + 2 * F, y0 + 13 * F + t * 7]);
            pts.push([x + 4 * F + 100, y0 + 1]);
        }
        pts.push([x0 + 28 * F, y0 + 29]);
        pts.push([x0 + 27 * F + 77, y0 + 18 * F]);
        pts.push([x0 + 5, y0 + 17 * F + 131]);
        white(pts, rule)
    };
    let shapes = vec![
        star(16.3, 15.7, 14.2, FillRule::EvenOdd),
        star(48.1, 16.05, 14.7, FillRule::NonZero),
        comb(F + 17, 34 * F + 90, FillRule::EvenOdd),
        comb(33 * F + 201, 40 * F + 3, FillRule::NonZero),
    ];
    let s = scene(64, 64, shapes);
    check_2d("stars and combs", &s);
    // The rules really differ here: the even-odd star leaves its centre.
    let m = gpu()
        .inner()
        .render_aa("graphics", &s, None, &msaa())
        .expect("msaa");
    assert_eq!(m.image.get_pixel(16, 16).0[0], 0, "even-odd star's centre");
    assert_eq!(
        m.image.get_pixel(48, 16).0[0],
        255,
        "non-zero star's centre"
    );
}

#[test]
fn bresenham_lines_cover_every_sample_of_their_pixels() {
    // Vulkan: Bresenham lines may treat every sample as at the pixel
    // centre, so they cover the same pixels at any sample count, all
    // samples of each. MSAA therefore leaves them aliased: the 1x image.
    let ends = [
        ([3, 4], [60, 20]),
        ([60, 24], [2, 30]),
        ([10, 62], [20, 2]),
        ([40, 1], [33, 60]),
        ([5, 40], [45, 40]),
        ([50, 10], [62, 62]),
        ([2, 2], [61, 61]),
    ];
    let shapes = ends
        .iter()
        .enumerate()
        .map(|(i, &(a, b))| line(a, b, LineAlgorithm::Bresenham, i))
        .collect();
    let s = scene(64, 64, shapes);
    let mut g = gpu();
    let one = g.render("graphics", &s, None);
    let m = g
        .inner()
        .render_aa("graphics", &s, None, &msaa())
        .expect("msaa");
    drop(g);
    common::assert_same("bresenham under msaa", ("1x", &one), ("msaa:4", &m.image));
    assert!(common::drawn(&one, s.background) > 300);
}

/// A small lit scene on a transparent background: alpha is coverage.
fn mesh() -> Scene3D {
    mesh_scene(
        r#"
width = 48
height = 40
background = [0, 0, 0, 0]
shading = "gouraud"

[camera]
type = "look-at"
projection = "perspective"
eye = [0.3, 1.2, 4.0]
center = [0.0, 0.1, 0.0]
window = [-0.8, -0.6, 0.8, 0.6]
near = 1.5
far = 20.0

[[lights]]
type = "directional"
direction = [0.3, -1.0, -0.4]
intensity = [1.0, 1.0, 1.0]

[materials.red]
kd = [0.9, 0.2, 0.1]

[materials.blue]
kd = [0.1, 0.3, 0.9]

[[objects]]
material = "red"
mesh = { type = "sphere", radius = 0.7, segments = 16, rings = 8 }
transforms = [{ translate = [-0.5, 0.2, 0.0] }]

[[objects]]
material = "blue"
mesh = { type = "box", size = [0.9, 0.6, 0.7] }
transforms = [{ rotate_y = 33 }, { translate = [0.7, -0.1, 0.3] }]
"#,
    )
}

#[test]
fn a_mesh_covers_the_same_samples_as_the_oracle_pattern() {
    let s = mesh();
    let mut g = gpu();
    let r = g.inner();
    let m = r
        .render_mesh_aa("graphics", &s, Variant::Specialised, &msaa())
        .expect("msaa");
    let o = r
        .render_mesh_aa("cpu", &s, Variant::Specialised, &pattern())
        .expect("cpu pattern");
    // The GPU geometry stage's output (bit-identical triangles, drawn
    // indirectly) gives the very same multisampled image.
    r.set_geometry(GeometryStage::Gpu)
        .expect("GPU geometry stage");
    let d = r.render_mesh_aa("graphics", &s, Variant::Specialised, &msaa());
    r.set_geometry(GeometryStage::Cpu)
        .expect("host geometry stage");
    common::assert_same(
        "msaa, gpu geometry",
        ("cpu stage", &m.image),
        ("gpu stage", &d.expect("msaa").image),
    );
    drop(g);
    // Alpha: 255 on either object, 0 on the background.
    assert_same_counts(
        "mesh coverage",
        ("graphics-msaa", &m.image),
        ("cpu-pattern", &o.image),
        3,
    );
    let h = histogram(&counts("mesh", &m.image, 3));
    assert!(h[1..4].iter().all(|&n| n > 0), "mesh: histogram {h:?}");
    // Colour is not compared: MSAA shades once per pixel (at its centre)
    // in f32, the pattern every sample in f64.
    let max = m
        .image
        .pixels()
        .zip(o.image.pixels())
        .flat_map(|(a, b)| (0..3).map(move |c| a.0[c].abs_diff(b.0[c])))
        .max();
    println!("mesh: samples-covered histogram {h:?}; largest colour difference {max:?}");
}

#[test]
fn msaa_is_the_pipelines_alone() {
    let s = scene(
        16,
        16,
        vec![white(
            vec![[F, F], [14 * F, 3 * F], [5 * F, 15 * F]],
            FillRule::EvenOdd,
        )],
    );
    let mut g = gpu();
    let r = g.inner();
    for info in r.strategies() {
        let got = r.render_aa(info.name, &s, None, &msaa());
        match (info.draws.msaa, got) {
            (true, Ok(_)) => {}
            (false, Err(GpuError::Unsupported { strategy, reason })) => {
                assert_eq!(strategy, info.name);
                assert!(reason.contains("msaa:4"), "{strategy}: {reason}");
            }
            (_, Err(e)) => panic!("{}: {e}", info.name),
            (false, Ok(_)) => panic!("{} multisampled without saying it can", info.name),
        }
    }
    assert!(r.strategy("graphics").unwrap().draws.msaa);
    let err = r.render_aa("compute", &s, None, &msaa()).unwrap_err();
    assert!(err.to_string().contains("compute"), "{err}");
    // `compare` under MSAA leaves every other strategy out, saying why.
    let c = trazo::aa::compare::compare(r, &AnyScene::Flat(s), &msaa()).expect("compare");
    assert_eq!(c.frames.len(), 1);
    assert_eq!(c.skipped.len(), r.strategies().len() - 1);
}

#[test]
fn msaa_memory_is_what_the_driver_reports() {
    // A size no other test uses, so this target is made here, and whose
    // multisampled images fill whole 4 KiB pages (lavapipe, Mesa 22.3.6,
    // rounds each image's memory up to a page).
    let (w, h) = (64u32, 32u32);
    let triangle = vec![[F, F], [60 * F, 3 * F], [5 * F, 30 * F]];
    let s = scene(w, h, vec![white(triangle, FillRule::EvenOdd)]);
    let samples = u64::from(w * h * 4);
    let mut g = gpu();
    let r = g.inner();
    let one = r
        .render_aa("graphics", &s, None, &Antialias::default())
        .expect("1x");
    assert_eq!(r.multisampled_bytes(), 0, "nothing multisampled yet");
    let m = r.render_aa("graphics", &s, None, &msaa()).expect("msaa");
    assert_eq!(
        m.target_bytes - one.target_bytes,
        samples * MSAA_BYTES_PER_SAMPLE
    );
    assert_eq!(r.multisampled_bytes(), samples * MSAA_BYTES_PER_SAMPLE);
    // A mesh frame adds nothing: no ids under MSAA.
    let mut s3 = mesh();
    s3.width = w;
    s3.height = h;
    s3.viewport = trazo::scene::space::Viewport {
        x: 0.0,
        y: 0.0,
        width: f64::from(w),
        height: f64::from(h),
    };
    let m3 = r
        .render_mesh_aa("graphics", &s3, Variant::Specialised, &msaa())
        .expect("msaa 3D");
    assert_eq!(r.multisampled_bytes(), samples * MSAA_BYTES_PER_SAMPLE);
    assert_eq!(m3.target_bytes, m.target_bytes);
}

#[test]
fn every_example_renders_with_msaa() {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut paths: Vec<_> = std::fs::read_dir(&assets)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 12);
    let limits = Limits {
        max_dimension: 4096,
    };
    for path in paths {
        let scene = load_any(&path, &limits).unwrap_or_else(|e| panic!("{e}"));
        if let AnyScene::Flat(s) = &scene {
            if s.shapes
                .iter()
                .any(|x| matches!(x, trazo::scene::Shape::Circle(_)))
            {
                // the pipeline draws no circles (nor does any anti-aliasing)
                continue;
            }
        }
        let mut g = gpu();
        let r = g.inner();
        let name = path.display();
        let frame = match &scene {
            // The pipeline draws Bresenham lines only, as without MSAA.
            AnyScene::Flat(s) => {
                r.render_aa("graphics", s, Some(LineAlgorithm::Bresenham), &msaa())
            }
            // The pipeline peels transparent layers at one sample per pixel
            // only, and says so (docs/transparency.md).
            AnyScene::Space(s) if trazo::shade::Effects::of(s).transparency() => {
                let e = r
                    .render_mesh_aa("graphics", s, Variant::Specialised, &msaa())
                    .err()
                    .unwrap_or_else(|| panic!("{name}: transparency under MSAA drew"));
                assert!(
                    matches!(e, GpuError::Unsupported { .. }) && e.to_string().contains("MSAA"),
                    "{name}: {e}"
                );
                drop(g);
                continue;
            }
            // Mirrors and refraction: every rasterizer refuses them, by name
            // (tests/trace.rs).
            AnyScene::Space(s) if trazo::ray::trace::raster_refusal(s).is_some() => {
                let e = r
                    .render_mesh_aa("graphics", s, Variant::Specialised, &msaa())
                    .err()
                    .unwrap_or_else(|| panic!("{name}: a mirror or refraction drew"));
                assert!(
                    matches!(e, GpuError::Unsupported { .. })
                        && e.to_string().contains("needs rays"),
                    "{name}: {e}"
                );
                drop(g);
                continue;
            }
            AnyScene::Space(s) => {
                let mut s = (**s).clone();
                if s.wireframe.is_some() {
                    s.wireframe = Some(LineAlgorithm::Bresenham);
                }
                r.render_mesh_aa("graphics", &s, Variant::Specialised, &msaa())
            }
        }
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(frame.samples_per_pixel, 4, "{name}");
        assert!(frame.image.width() > 0, "{name}");
        drop(g); // fails the test on any validation message
    }
}
