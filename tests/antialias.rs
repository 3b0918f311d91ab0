//! Anti-aliasing: one sample equals the point-sampled image, every strategy
//! agrees on every sampling method, stochastic images depend only on their
//! seed, tiling changes nothing, and each method converges to the exact
//! coverage at the rate theory predicts.

mod common;

use common::{assert_same, gpu, line, polygon, scene};
use image::RgbaImage;
use trazo::aa::render::{cpu_flat, draw_flat, Oracle, Painter};
use trazo::aa::{Antialias, Filter, Method};
use trazo::raster::strategy::Lines;
use trazo::render::Variant;
use trazo::scene::{FillRule, LineAlgorithm, Scene2D, Shape};

const F: i32 = 256;

fn aa(s: &str) -> Antialias {
    Antialias::new(s.parse().unwrap())
}

/// Slanted triangles, a thin sliver, a self-intersecting star under both
/// rules, and lines of every algorithm: the edges anti-aliasing is for.
fn hard_scene() -> Scene2D {
    let mut shapes = vec![
        polygon(
            vec![
                [2 * F + 37, 3 * F + 11],
                [29 * F + 5, 7 * F + 200],
                [9 * F + 77, 27 * F + 3],
            ],
            FillRule::NonZero,
            0,
        ),
        polygon(
            vec![[F, 30 * F], [31 * F, 28 * F + 128], [31 * F, 29 * F + 10]],
            FillRule::EvenOdd,
            1,
        ),
    ];
    let star: Vec<[i32; 2]> = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k * 2) / 5.0 + 0.3;
            [
                ((20.0 + 9.5 * a.cos()) * 256.0) as i32,
                ((16.0 + 9.5 * a.sin()) * 256.0) as i32,
            ]
        })
        .collect();
    shapes.push(polygon(star.clone(), FillRule::EvenOdd, 2));
    let moved: Vec<[i32; 2]> = star.iter().map(|p| [p[0] - 9 * F, p[1] + 3 * F]).collect();
    shapes.push(polygon(moved, FillRule::NonZero, 3));
    for (k, algorithm) in LineAlgorithm::ALL.into_iter().enumerate() {
        let k = k as i32;
        shapes.push(line(
            [1, 2 + 7 * k],
            [30, 5 + 8 * k],
            algorithm,
            4 + k as usize,
        ));
    }
    scene(32, 32, shapes)
}

#[test]
fn one_sample_is_the_point_sampled_image() {
    let s = hard_scene();
    let mut g = gpu();
    for name in g.flat_strategies() {
        let lines_as = (g.inner().strategy(name).unwrap().draws.lines == Lines::BresenhamOnly)
            .then_some(LineAlgorithm::Bresenham);
        let plain = g.inner().render(name, &s, lines_as).unwrap().image;
        let one = g
            .inner()
            .render_aa(name, &s, lines_as, &aa("ssaa:1"))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((one.passes, one.samples_per_pixel), (1, 1));
        assert_same(
            &format!("ssaa1-{name}"),
            ("none", &plain),
            ("ssaa:1", &one.image),
        );
    }
    // 3D too, on the pipeline and the oracle.
    let m = common::mesh_scene(&std::fs::read_to_string("assets/spheres-gouraud.toml").unwrap());
    for name in ["graphics", "cpu"] {
        let plain = g.render_mesh(name, &m, Variant::Specialised).frame.image;
        let one = g
            .inner()
            .render_mesh_aa(name, &m, Variant::Specialised, &aa("ssaa:1:gaussian"))
            .unwrap();
        assert_same(
            &format!("ssaa1-3d-{name}"),
            ("none", &plain),
            ("ssaa:1", &one.image),
        );
    }
}

#[test]
fn every_strategy_agrees_on_every_sampling_method() {
    let s = hard_scene();
    let mut g = gpu();
    let methods = [
        "ssaa:3:tent",
        "ssaa:2:gaussian",
        "jitter:3:box",
        "random:5:tent",
    ];
    for m in methods {
        let a = aa(m);
        let cpu = g.inner().render_aa("cpu", &s, None, &a).unwrap().image;
        // The oracle without a device is the same oracle.
        assert_same(
            &format!("aa-{m}-nodevice"),
            ("cpu", &cpu),
            ("cpu_flat", &cpu_flat(&s, None, &a).unwrap().image),
        );
        for name in g.flat_device_strategies() {
            if name == "binned" && m.starts_with("ssaa:3") {
                continue; // the slow exact strategy: covered by the smaller methods
            }
            let f = g
                .inner()
                .render_aa(name, &s, None, &a)
                .unwrap_or_else(|e| panic!("{name} {m}: {e}"));
            assert_same(&format!("aa-{m}-{name}"), ("cpu", &cpu), (name, &f.image));
        }
    }
}

#[test]
fn stochastic_images_depend_only_on_the_seed() {
    let s = hard_scene();
    let mut g = gpu();
    for m in ["jitter:2:gaussian", "random:4"] {
        let a = aa(m);
        let first = g.inner().render_aa("compute", &s, None, &a).unwrap().image;
        let again = g.inner().render_aa("compute", &s, None, &a).unwrap().image;
        assert_same(&format!("seed-{m}"), ("first", &first), ("again", &again));
        let other = g
            .inner()
            .render_aa("compute", &s, None, &a.clone().with_seed(12345))
            .unwrap()
            .image;
        assert_ne!(first, other, "{m}: another seed must move the samples");
        let pipeline = g.inner().render_aa("graphics", &s, None, &a).unwrap().image;
        assert_same(
            &format!("seed-{m}-graphics"),
            ("compute", &first),
            ("graphics", &pipeline),
        );
    }
}

/// Draws through the driver with tiles at most `max` px a side.
fn tiled(s: &Scene2D, a: &Antialias, max: u32) -> (RgbaImage, u32) {
    let mut o = Oracle {
        variant: Variant::Specialised,
    };
    let f = draw_flat(s, a, max, |x: &Scene2D| o.flat(x, None, 1)).unwrap();
    (f.image, f.tiles)
}

#[test]
fn tiling_a_supersample_changes_no_pixel() {
    let s = hard_scene();
    for m in ["ssaa:4:box", "ssaa:3:gaussian"] {
        let a = aa(m);
        let (whole, one) = tiled(&s, &a, 4096);
        let (cut, many) = tiled(&s, &a, 40);
        assert_eq!(one, 1);
        assert!(many > 4, "{m}: {many} tiles");
        assert_same(&format!("tiles-{m}"), ("whole", &whole), ("tiled", &cut));
    }
    // And on the device, through the renderer.
    let mut g = gpu();
    let a = aa("ssaa:4:tent");
    let dev = g.inner().render_aa("compute", &s, None, &a).unwrap().image;
    assert_same(
        "tiles-device",
        ("cpu tiled", &tiled(&s, &a, 40).0),
        ("compute", &dev),
    );
}

/// Exact coverage of a convex polygon (f64 pixels) over each pixel, by
/// clipping it to the pixel square: an independent ground truth.
fn convex_coverage(poly: &[[f64; 2]], width: u32, height: u32) -> Vec<f64> {
    let mut out = vec![0.0; (width * height) as usize];
    for y in 0..height {
        for x in 0..width {
            let (x0, y0) = (f64::from(x), f64::from(y));
            let mut p = poly.to_vec();
            for (axis, at, keep_above) in [
                (0, x0, true),
                (0, x0 + 1.0, false),
                (1, y0, true),
                (1, y0 + 1.0, false),
            ] {
                let inside = |q: &[f64; 2]| {
                    if keep_above {
                        q[axis] >= at
                    } else {
                        q[axis] <= at
                    }
                };
                let mut next = Vec::new();
                for i in 0..p.len() {
                    let (a, b) = (p[i], p[(i + 1) % p.len()]);
                    if inside(&a) {
                        next.push(a);
                    }
                    if inside(&a) != inside(&b) {
                        let t = (at - a[axis]) / (b[axis] - a[axis]);
                        next.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                    }
                }
                p = next;
                if p.is_empty() {
                    break;
                }
            }
            let mut area = 0.0;
            for i in 0..p.len() {
                let (a, b) = (p[i], p[(i + 1) % p.len()]);
                area += a[0] * b[1] - b[0] * a[1];
            }
            out[(y * width + x) as usize] = (area / 2.0).abs();
        }
    }
    out
}

/// A white convex polygon on black, and its exact coverage.
fn convergence_scene() -> (Scene2D, Vec<f64>) {
    // Near-horizontal edges: the case where a regular grid's n samples in
    // a row switch together, so its error is the textbook 1/n.
    let pts = [[1.3, 3.7], [30.6, 4.45], [30.2, 27.1], [1.6, 26.3]];
    let fixed: Vec<[i32; 2]> = pts
        .iter()
        .map(|p: &[f64; 2]| [(p[0] * 256.0) as i32, (p[1] * 256.0) as i32])
        .collect();
    let exact: Vec<[f64; 2]> = fixed
        .iter()
        .map(|q| [f64::from(q[0]) / 256.0, f64::from(q[1]) / 256.0])
        .collect();
    let mut s = scene(32, 32, vec![]);
    s.shapes.push(Shape::Polygon(trazo::scene::Polygon {
        points: fixed,
        rule: FillRule::NonZero,
        color: [255, 255, 255],
    }));
    (s, convex_coverage(&exact, 32, 32))
}

/// RMS error (0..=255 units) of the red channel over edge pixels (exact
/// coverage strictly between 0 and 1).
fn edge_rmse(image: &RgbaImage, truth: &[f64]) -> f64 {
    let (mut sum, mut n) = (0.0, 0);
    for (p, &c) in image.pixels().zip(truth) {
        if c > 0.0 && c < 1.0 {
            let e = f64::from(p.0[0]) - 255.0 * c;
            sum += e * e;
            n += 1;
        }
    }
    (sum / f64::from(n)).sqrt()
}

/// Log-log slope of error against samples per axis.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let cov: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let var: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    cov / var
}

fn mean_error(s: &Scene2D, truth: &[f64], method: Method, seeds: u64) -> f64 {
    (0..seeds)
        .map(|k| {
            let a = Antialias::new(method.clone()).with_seed(1000 + k);
            edge_rmse(&cpu_flat(s, None, &a).unwrap().image, truth)
        })
        .sum::<f64>()
        / seeds as f64
}

#[test]
fn sampling_converges_to_the_exact_coverage_at_its_theoretical_rate() {
    let (s, truth) = convergence_scene();
    // The point-sampled image's error on edges is about 255 / sqrt(6).
    let ns = [1u32, 2, 4, 8, 16];
    let grid: Vec<(f64, f64)> = ns
        .iter()
        .map(|&n| {
            let e = mean_error(
                &s,
                &truth,
                Method::Supersample {
                    n,
                    filter: Filter::Box,
                },
                1,
            );
            (f64::from(n), e)
        })
        .collect();
    let jitter: Vec<(f64, f64)> = ns
        .iter()
        .map(|&n| {
            let e = mean_error(
                &s,
                &truth,
                Method::Jittered {
                    n,
                    filter: Filter::Box,
                },
                4,
            );
            (f64::from(n), e)
        })
        .collect();
    let random: Vec<(f64, f64)> = ns
        .iter()
        .map(|&n| {
            let e = mean_error(
                &s,
                &truth,
                Method::Random {
                    count: n * n,
                    filter: Filter::Box,
                },
                4,
            );
            (f64::from(n), e)
        })
        .collect();
    let report = format!("grid {grid:.2?}\njitter {jitter:.2?}\nrandom {random:.2?}");
    eprintln!("{report}");
    for series in [&grid, &jitter, &random] {
        for w in series.windows(2) {
            assert!(
                w[1].1 < w[0].1,
                "error must fall as samples rise:\n{report}"
            );
        }
    }
    // Theory, per edge pixel: a regular n x n grid errs by O(1/n); plain
    // random sampling by O(1/sqrt(N)) = O(1/n) with N = n^2 samples;
    // stratified (jittered) by O(N^-3/4) = O(n^-1.5). Margin: +-0.35 on
    // the slope (8-bit rounding flattens the last point).
    let (g, j, r) = (slope(&grid), slope(&jitter), slope(&random));
    eprintln!("slopes: grid {g:.2}, jittered {j:.2}, random {r:.2}");
    assert!((-1.35..=-0.65).contains(&g), "grid slope {g:.2}\n{report}");
    assert!(
        (-1.35..=-0.65).contains(&r),
        "random slope {r:.2}\n{report}"
    );
    assert!(j <= -1.15, "jittered slope {j:.2}\n{report}");
    // At every count above one, stratified beats plain random.
    for (a, b) in jitter.iter().zip(&random).skip(1) {
        assert!(
            a.1 < b.1,
            "jittered must beat random at n = {}:\n{report}",
            a.0
        );
    }
}

#[test]
fn weighted_filters_favour_the_centre() {
    // A pixel half covered by a vertical edge at its centre: box gives 1/2
    // coverage; all three filters are symmetric, so also 1/2; a pixel
    // covered on its outer quarter gets less from tent and gaussian.
    let mut s = scene(4, 1, vec![]);
    s.shapes.push(Shape::Polygon(trazo::scene::Polygon {
        points: vec![[F + 192, 0], [4 * F, 0], [4 * F, F], [F + 192, F]],
        rule: FillRule::NonZero,
        color: [255, 255, 255],
    }));
    let value = |m: &str| cpu_flat(&s, None, &aa(m)).unwrap().image.get_pixel(1, 0).0[0];
    let (b, t, g) = (
        value("ssaa:8:box"),
        value("ssaa:8:tent"),
        value("ssaa:8:gaussian"),
    );
    assert_eq!(b, 64, "box: a quarter of the pixel");
    assert!(t < b && g < b, "box {b}, tent {t}, gaussian {g}");
}

#[test]
fn refusals_name_the_strategy() {
    let s = hard_scene();
    let mut g = gpu();
    let e = g
        .inner()
        .render_aa("compute", &s, None, &aa("area"))
        .unwrap_err();
    assert!(e.to_string().contains("compute"), "{e}");
}

#[test]
fn every_method_renders_every_example_scene_without_validation_messages() {
    use trazo::scene::load::{load_any, AnyScene};
    use trazo::scene::source::Limits;
    let limits = Limits {
        max_dimension: 4096,
    };
    let mut g = gpu();
    let mut examples: Vec<_> = std::fs::read_dir("assets")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    examples.sort();
    assert!(examples.len() >= 10);
    let methods = [
        "ssaa:2:tent",
        "jitter:2:gaussian",
        "random:3",
        "msaa:4",
        "area",
    ];
    let mut drawn = 0;
    for path in &examples {
        let scene = load_any(path, &limits).unwrap_or_else(|e| panic!("{e}"));
        for m in methods {
            let a = aa(m);
            for info in g.inner().strategies() {
                if !matches!(info.name, "graphics" | "compute" | "cpu") {
                    continue;
                }
                if trazo::aa::render::refuses(&info, &a).is_some() {
                    continue;
                }
                let r = match &scene {
                    AnyScene::Flat(s) => g.inner().render_aa(info.name, s, None, &a),
                    AnyScene::Space(s) => {
                        g.inner()
                            .render_mesh_aa(info.name, s, Variant::Specialised, &a)
                    }
                };
                match r {
                    Ok(f) => {
                        assert_eq!(f.samples_per_pixel, a.samples_per_pixel());
                        drawn += 1;
                    }
                    // What cannot be drawn says so with a typed error.
                    Err(e @ trazo::gpu::GpuError::Unsupported { .. }) => {
                        eprintln!("{}: {m} on {}: {e}", path.display(), info.name)
                    }
                    Err(e) => panic!("{}: {m} on {}: {e}", path.display(), info.name),
                }
            }
        }
    }
    assert!(drawn >= examples.len() * 6, "{drawn} renders");
}

#[test]
fn tiling_a_3d_supersample_changes_no_pixel() {
    use trazo::aa::render::draw_space;
    let m = common::mesh_scene(&std::fs::read_to_string("assets/spheres-gouraud.toml").unwrap());
    let a = aa("ssaa:3:tent");
    let mut o = Oracle {
        variant: Variant::Specialised,
    };
    let whole = draw_space(&m, &a, 4096, |s| o.space(s, 1)).unwrap();
    let cut = draw_space(&m, &a, 100, |s| o.space(s, 1)).unwrap();
    assert_eq!(whole.tiles, 1);
    assert!(cut.tiles >= 35, "{} tiles", cut.tiles);
    assert_same("tiles-3d", ("whole", &whole.image), ("tiled", &cut.image));
}

/// RMS error over all channels and pixels where the reference is not flat
/// (differs from a 4-neighbour): the edges.
fn edge_rmse_rgb(image: &RgbaImage, truth: &RgbaImage) -> f64 {
    let (w, h) = truth.dimensions();
    let (mut sum, mut n) = (0.0, 0);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let t = truth.get_pixel(x, y);
            let edge = [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| {
                truth.get_pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32) != t
            });
            if edge {
                let p = image.get_pixel(x, y);
                for c in 0..3 {
                    let e = f64::from(p.0[c]) - f64::from(t.0[c]);
                    sum += e * e;
                    n += 1;
                }
            }
        }
    }
    (sum / f64::from(n)).sqrt()
}

#[test]
fn area_sampling_in_3d_beats_supersampling_against_the_16x16_oracle() {
    use trazo::aa::render::cpu_space;
    let mut m =
        common::mesh_scene(&std::fs::read_to_string("assets/spheres-gouraud.toml").unwrap());
    // A quarter of the size keeps the 256-sample ground truth quick.
    m.width /= 4;
    m.height /= 4;
    m.viewport.width /= 4.0;
    m.viewport.height /= 4.0;
    let v = Variant::Specialised;
    let truth = cpu_space(&m, v, &aa("jitter:16")).unwrap().image;
    let err = |method: &str| edge_rmse_rgb(&cpu_space(&m, v, &aa(method)).unwrap().image, &truth);
    let (none, s2, s4, area) = (err("none"), err("ssaa:2"), err("ssaa:4"), err("area"));
    eprintln!("3D edge RMSE against jitter:16: none {none:.2}, ssaa:2 {s2:.2}, ssaa:4 {s4:.2}, area {area:.2}");
    assert!(
        s2 < none && s4 < s2,
        "none {none}, ssaa:2 {s2}, ssaa:4 {s4}"
    );
    assert!(area < s4, "area {area} against ssaa:4 {s4}");
    let (_, stats) = trazo::aa::area3d::render(&m);
    assert!(stats.exact > 0 && stats.sampled > 0, "{stats:?}");
}
