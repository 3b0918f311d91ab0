//! Bicubic patches end to end: the teapot from its `.bpt` file renders
//! NaN-free and identically covered on every strategy, its tessellation is
//! watertight except at the model's own open borders, a closed patch model
//! drawn with culling off covers every pixel inside its silhouette exactly
//! once from the front and once from the back on the exact rasterizer,
//! subdivision converges below its tolerance, degenerate corners get unit
//! normals, and malformed patch input is a one-line error.

mod common;

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

use common::gpu;
use glam::DVec3;
use trazo::compare::compare_mesh;
use trazo::geom::stage;
use trazo::patch::bezier::curve;
use trazo::patch::tessellate::{chordal_error, tessellate, Tessellation, Units, View};
use trazo::patch::{bpt, Patch};
use trazo::raster::cpu::polygon_spans;
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::mesh::Mesh;
use trazo::scene::space::Scene3D;
use trazo::scene::{FillRule, Polygon};

const LIMITS: Limits = Limits {
    max_dimension: 4096,
};

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

fn teapot() -> Vec<Patch> {
    bpt::read(&assets().join("teapot.bpt"), "teapot.bpt").unwrap()
}

fn scene(text: &str) -> Scene3D {
    file3d::parse(text, "test.toml", &assets(), &LIMITS).unwrap_or_else(|e| panic!("{e}"))
}

fn scene_error(text: &str, dir: &Path) -> String {
    match file3d::parse(text, "test.toml", dir, &LIMITS) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => {
            let e = e.to_string();
            assert!(!e.contains('\n'), "{e}");
            e
        }
    }
}

/// A 64x64 scene around `object` (the object's TOML lines), culling off.
fn small(eye: &str, up: &str, window: f64, object: &str) -> String {
    format!(
        r#"
width = 64
height = 64
shading = "phong"
culling = "none"
[camera]
type = "look-at"
projection = "perspective"
eye = {eye}
center = [0.0, 0.0, 1.2]
up = {up}
window = [-{window}, -{window}, {window}, {window}]
near = 1.0
far = 40.0
[[lights]]
type = "directional"
direction = [-0.4, 0.6, -0.7]
intensity = [1.0, 1.0, 1.0]
[materials.m]
kd = [0.6, 0.6, 0.9]
ks = [0.5, 0.5, 0.5]
ns = 30
[[objects]]
material = "m"
{object}
"#
    )
}

/// Per pixel, how many triangles of the geometry stage's output cover it
/// with each winding (exact coverage, the oracle's fill).
fn counts(s: &Scene3D, drop: Option<usize>) -> (Vec<u32>, Vec<u32>) {
    let g = stage::run(s);
    let n = (s.width * s.height) as usize;
    let (mut ccw, mut cw) = (vec![0u32; n], vec![0u32; n]);
    for (i, t) in g.triangles.iter().enumerate() {
        if Some(i) == drop {
            continue;
        }
        let f = t.v.map(|v| [i64::from(v.fixed[0]), i64::from(v.fixed[1])]);
        let area =
            (f[1][0] - f[0][0]) * (f[2][1] - f[0][1]) - (f[1][1] - f[0][1]) * (f[2][0] - f[0][0]);
        let poly = Polygon {
            points: t.v.iter().map(|v| v.fixed).collect(),
            rule: FillRule::NonZero,
            color: [0; 3],
        };
        let target = if area > 0 { &mut ccw } else { &mut cw };
        polygon_spans(&poly, s.width, s.height, &mut |y, x0, x1| {
            for x in x0..x1 {
                target[(y as u32 * s.width + x as u32) as usize] += 1;
            }
        });
    }
    (ccw, cw)
}

/// Whether every uncovered pixel is connected to the image border through
/// uncovered pixels (the covered region has no holes).
fn no_holes(covered: &[bool], w: usize, h: usize) -> bool {
    let mut seen = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w * h)
        .filter(|&i| (i % w == 0 || i % w == w - 1 || i / w == 0 || i / w == h - 1) && !covered[i])
        .collect();
    while let Some(i) = stack.pop() {
        if seen[i] || covered[i] {
            continue;
        }
        seen[i] = true;
        let (x, y) = (i % w, i / w);
        if x > 0 {
            stack.push(i - 1);
        }
        if x + 1 < w {
            stack.push(i + 1);
        }
        if y > 0 {
            stack.push(i - w);
        }
        if y + 1 < h {
            stack.push(i + w);
        }
    }
    (0..w * h).all(|i| covered[i] || seen[i])
}

/// A closed patch model: a cube's six faces, each one bicubic Bézier patch
/// whose control points are the face's 4x4 grid pushed onto the unit
/// sphere. Shared borders come from the same cube points, so they are
/// bit-equal.
fn cube_sphere() -> Vec<Patch> {
    let g = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
    let mut out = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut p = [[DVec3::ZERO; 4]; 4];
            for (r, row) in p.iter_mut().enumerate() {
                for (c, q) in row.iter_mut().enumerate() {
                    let mut a = [0.0; 3];
                    a[axis] = sign;
                    a[i] = g[r];
                    a[j] = g[c];
                    *q = DVec3::from_array(a).normalize();
                }
            }
            let mut patch = Patch { p };
            if axis == 2 && sign > 0.0 {
                // A bump on one face: its middle is cut deeper than its
                // borders and than the other faces.
                for r in 1..3 {
                    for c in 1..3 {
                        patch.p[r][c] *= 1.6;
                    }
                }
            }
            if patch.normal(0.5, 0.5).dot(patch.eval(0.5, 0.5)) < 0.0 {
                let q = patch.p;
                patch.p = std::array::from_fn(|r| std::array::from_fn(|c| q[c][r]));
            }
            out.push(patch);
        }
    }
    out
}

fn inline_points(patches: &[Patch]) -> String {
    let pts: Vec<String> = patches
        .iter()
        .flat_map(|p| p.p.iter().flatten())
        .map(|q| format!("[{:?}, {:?}, {:?}]", q.x, q.y, q.z))
        .collect();
    pts.join(", ")
}

/// Directed edges by position index, and how often each is used.
fn edge_uses(mesh: &Mesh) -> HashMap<(u32, u32), u32> {
    let mut uses = HashMap::new();
    for t in &mesh.triangles {
        let [a, b, c] = t.positions;
        for e in [(a, b), (b, c), (c, a)] {
            *uses.entry(e).or_insert(0) += 1;
        }
    }
    uses
}

#[test]
fn a_closed_patch_model_covers_each_inside_pixel_once_from_each_side() {
    let patches = cube_sphere();
    let object = format!(
        "transforms = [{{ scale = [1.0, 1.5, 0.8] }}, {{ translate = [0.0, 0.0, 1.2] }}]\npatches = {{ tolerance = 0.4, points = [{}] }}",
        inline_points(&patches)
    );
    let text = small("[2.2, -2.6, 3.0]", "[0.0, 0.0, 1.0]", 0.42, &object);
    let s = scene(&text);
    let mesh = &s.objects[0].mesh;
    // Neighbours really are cut to different depths (the pixel tolerance
    // is finer near the eye), so stitching is exercised.
    let view = View {
        clip_from_object: s.camera.clip_from_world() * s.objects[0].transform,
        viewport: [64.0, 64.0],
    };
    let how = Tessellation::Adaptive {
        tolerance: 0.4,
        units: Units::Pixels,
    };
    let t = tessellate(&patches, &how, Some(&view)).unwrap();
    assert_eq!(
        &t.mesh, mesh,
        "the scene's mesh is the library's tessellation"
    );
    assert!(
        t.min_depth < t.depth,
        "depths {}..={}",
        t.min_depth,
        t.depth
    );
    assert!(mesh.is_closed(), "every edge used once in each direction");
    let (ccw, cw) = counts(&s, None);
    let covered: Vec<bool> = ccw.iter().map(|&c| c > 0).collect();
    let inside = covered.iter().filter(|&&c| c).count();
    assert!(inside > 600, "{inside} pixels covered");
    for i in 0..ccw.len() {
        assert!(
            ccw[i] <= 1 && ccw[i] == cw[i],
            "pixel ({}, {}): covered {} times front and {} times back",
            i % 64,
            i / 64,
            ccw[i],
            cw[i]
        );
    }
    assert!(no_holes(&covered, 64, 64), "a hole inside the silhouette");
    // The check has teeth: one missing triangle shows.
    let (ccw, cw) = counts(&s, Some(stage::run(&s).triangles.len() / 3));
    assert!(ccw.iter().zip(&cw).any(|(a, b)| a != b));
}

#[test]
fn a_bspline_torus_is_closed_and_covered_evenly() {
    let text = std::fs::read_to_string(assets().join("swept-patches.toml")).unwrap();
    let s = scene(&text);
    let torus = s.objects.iter().find(|o| o.name == "torus").unwrap();
    assert!(torus.mesh.is_closed());
    let mut only = s.clone();
    only.objects.retain(|o| o.name == "torus");
    let (ccw, cw) = counts(&only, None);
    assert!(ccw.iter().sum::<u32>() > 1000);
    assert_eq!(ccw, cw, "every pixel entered as often as left");
}

#[test]
fn the_teapot_tessellation_is_watertight_but_for_its_open_borders() {
    let patches = teapot();
    let how = Tessellation::Adaptive {
        tolerance: 0.02,
        units: Units::World,
    };
    let t = tessellate(&patches, &how, None).unwrap();
    assert!(t.min_depth < t.depth);
    let uses = edge_uses(&t.mesh);
    let twice: Vec<_> = uses
        .iter()
        .filter(|(_, &n)| n > 1)
        .map(|(&(a, b), _)| (t.mesh.positions[a as usize], t.mesh.positions[b as usize]))
        .collect();
    assert!(
        twice.is_empty(),
        "edges used twice the same way: {} {:?}",
        twice.len(),
        &twice[..twice.len().min(6)]
    );
    // Open borders: border curves no other patch shares (in either direction).
    let key = |e: &[DVec3; 4]| e.map(|q| q.to_array().map(f64::to_bits));
    let mut shared: HashMap<_, u32> = HashMap::new();
    for p in &patches {
        for e in p.edges() {
            let mut r = e;
            r.reverse();
            *shared.entry(key(&e).min(key(&r))).or_insert(0) += 1;
        }
    }
    let open: Vec<[DVec3; 4]> = patches
        .iter()
        .flat_map(|p| p.edges())
        .filter(|e| {
            let mut r = *e;
            r.reverse();
            shared[&key(e).min(key(&r))] == 1 && e[0] != e[3]
        })
        .collect();
    assert_eq!(open.len(), 16, "the teapot's 16 open borders");
    let on_open = |q: DVec3| {
        open.iter().any(|e| {
            (0..=256).any(|k| {
                let t = f64::from(k) / 256.0;
                (curve(e, t) - q).length() < 1e-12 || (curve(e, 1.0 - t) - q).length() < 1e-12
            })
        })
    };
    let mut lone = 0;
    for &(a, b) in uses.keys() {
        if !uses.contains_key(&(b, a)) {
            lone += 1;
            let (pa, pb) = (t.mesh.positions[a as usize], t.mesh.positions[b as usize]);
            assert!(on_open(pa) && on_open(pb), "a crack between {pa} and {pb}");
        }
    }
    assert!(lone > 0);
}

#[test]
fn the_teapot_renders_defined_and_alike_on_every_strategy() {
    let object = "transforms = [{ translate = [-0.2, 0.0, -0.4] }]\npatches = { file = \"teapot.bpt\", tolerance = 0.5 }";
    let s = scene(&small("[4.0, -6.0, 5.0]", "[0.0, 0.0, 1.0]", 0.3, object));
    let m = &s.objects[0].mesh;
    assert!(m.positions.iter().all(|p| p.is_finite()));
    assert!(m
        .normals
        .iter()
        .all(|n| n.is_finite() && (n.length() - 1.0).abs() < 1e-9));
    let mut g = gpu();
    let c = compare_mesh(g.inner(), &s).unwrap_or_else(|e| panic!("{e}"));
    for p in &c.pairs {
        assert!(p.pass, "{} vs {}: {}", p.a, p.b, p.figures.summary());
    }
    assert!(c.skipped.is_empty(), "{:?}", c.skipped);
    assert!(c.covered("compute") > 500);
    // Every strategy shades every covered pixel (no NaN went black or to
    // the background): identical coverage with the oracle was checked by
    // the pairs; here the oracle's colours are all lit.
    let frame = &c.frame("cpu").frame.image;
    let lit = frame
        .pixels()
        .filter(|p| p.0[..3].iter().any(|&v| v > 0))
        .count();
    assert!(lit >= c.covered("cpu"));
}

#[test]
fn collapsed_teapot_corners_have_unit_normals() {
    let patches = teapot();
    let mut apexes = 0;
    for p in &patches {
        for (e, (u, v)) in p
            .edges()
            .iter()
            .zip([(0.5, 0.0), (1.0, 0.5), (0.5, 1.0), (0.0, 0.5)])
        {
            if e.iter().all(|q| *q == e[0]) {
                apexes += 1;
                for t in [0.0, 0.25, 0.5, 1.0] {
                    let (uu, vv) = if u == 0.5 { (t, v) } else { (u, t) };
                    let n = p.normal(uu, vv);
                    assert!((n.length() - 1.0).abs() < 1e-12, "{n}");
                    // The lid top faces up, the bottom centre down.
                    let expect = if e[0].z > 1.0 { DVec3::Z } else { -DVec3::Z };
                    assert!(n.dot(expect) > 0.999_999, "at {}: {n}", e[0]);
                }
            }
        }
    }
    assert_eq!(apexes, 8);
}

#[test]
fn subdivision_converges_below_the_tolerance_on_the_teapot() {
    let patches = teapot();
    let mut last = (0, f64::INFINITY);
    for tol in [0.2, 0.05, 0.0125] {
        let how = Tessellation::Adaptive {
            tolerance: tol,
            units: Units::World,
        };
        let t = tessellate(&patches, &how, None).unwrap();
        let e = chordal_error(&patches, &t, 3);
        println!(
            "tolerance {tol}: {} triangles, chordal error {e:.3e}",
            t.mesh.triangles.len()
        );
        assert!(e <= tol, "tolerance {tol}: error {e}");
        assert!(e < last.1 && t.mesh.triangles.len() > last.0);
        last = (t.mesh.triangles.len(), e);
    }
}

#[test]
fn bad_patch_input_is_a_one_line_error() {
    let dir = std::env::temp_dir().join(format!("trazo-patches-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string(assets().join("teapot.bpt")).unwrap();
    let bad = good.replacen("1.3375 0.0 2.53125", "1.3375 nan 2.53125", 1);
    std::fs::write(dir.join("bad.bpt"), bad).unwrap();
    std::fs::write(dir.join("good.bpt"), &good).unwrap();
    std::fs::write(dir.join("short.bpt"), "2\n3 3\n0 0 0\n").unwrap();
    let with = |patches: &str| {
        small(
            "[4.0, -6.0, 5.0]",
            "[0.0, 0.0, 1.0]",
            0.3,
            &format!("patches = {patches}"),
        )
    };
    assert_eq!(
        scene_error(&with(r#"{ file = "bad.bpt" }"#), &dir),
        "test.toml: objects[0].patches.file: bad.bpt: line 7: y: nan is not a finite number within 1e12"
    );
    let e = scene_error(&with(r#"{ file = "short.bpt" }"#), &dir);
    assert!(e.contains("short.bpt: line 3: the file ends"), "{e}");
    let e = scene_error(&with(r#"{ file = "missing.bpt" }"#), &dir);
    assert!(
        e.starts_with("test.toml: objects[0].patches.file: missing.bpt: cannot read file"),
        "{e}"
    );
    let e = scene_error(&with(r#"{ points = [[0.0, 0.0, 0.0]] }"#), &dir);
    assert!(e.contains("16 control points per patch"), "{e}");
    let e = scene_error(&with(r#"{ points = [[0.0, 0.0, nan]] }"#), &dir);
    assert!(e.contains("patches.points[0][2]: NaN"), "{e}");
    let e = scene_error(&with(r#"{ file = "good.bpt", tolerance = -1.0 }"#), &dir);
    assert!(e.contains("patches.tolerance"), "{e}");
    let e = scene_error(&with(r#"{ file = "good.bpt", level = 9 }"#), &dir);
    assert!(
        e.contains("patches.level: 9 is out of range (0..=8)"),
        "{e}"
    );
    let e = scene_error(&with(r#"{ type = "section", file = "a.bpt" }"#), &dir);
    assert!(
        e.contains("patches.file: does not apply to section patches"),
        "{e}"
    );
    // And on the command line: exit 2, one line.
    std::fs::write(dir.join("scene.toml"), with(r#"{ file = "bad.bpt" }"#)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_trazo"))
        .args(["render", dir.join("scene.toml").to_str().unwrap(), "-o"])
        .arg(dir.join("out.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("bad.bpt: line 7"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
