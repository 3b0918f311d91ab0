//! Corner cases of the binned strategy (src/raster/binned.rs): primitives
//! over many tiles, thousands in one tile (a list split over several fine
//! work items), empty tiles, vertices on tile borders and pixel centres,
//! coordinates at COORD_MARGIN, lines and polygons interleaved in scene
//! order, 3D depth ties, and truncation reported as an error. Every check
//! is an exact pixel set: against the CPU oracle in 2D, and in 3D against
//! the compute strategy's visibility buffer (same rule, same shading
//! pass), whose agreement with the pipeline the other 3D tests check.

mod common;

use common::{
    assert_all_paths_agree, assert_same, color, coplanar_boxes, expect_incomplete, gpu, line,
    matches_cpu, mesh_scene, polygon, scene,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use trazo::gpu::GpuError;
use trazo::render::Variant;
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::Scene3D;
use trazo::scene::{FillRule, LineAlgorithm, Scene2D, Shape, COORD_MARGIN};

const F: i32 = 256;

#[test]
fn primitives_spanning_many_tiles_and_the_whole_target() {
    let (w, h) = (300, 200);
    let shapes = vec![
        // corner to corner, far outside on two sides
        poly(
            vec![[-40 * F, -30 * F], [340 * F, 10 * F], [20 * F, 230 * F]],
            FillRule::NonZero,
            0,
        ),
        // the whole target and more
        poly(
            vec![
                [-5 * F, -5 * F],
                [305 * F, -5 * F],
                [305 * F, 100 * F + 77],
                [-5 * F, 100 * F + 77],
            ],
            FillRule::EvenOdd,
            1,
        ),
        // a thin diagonal sliver across every tile row
        poly(
            vec![[3 * F + 10, F], [297 * F, 199 * F], [297 * F + 90, 199 * F]],
            FillRule::NonZero,
            2,
        ),
        // a self-intersecting star over most tiles
        poly(
            vec![
                [150 * F, 0],
                [240 * F, 200 * F],
                [10 * F, 70 * F],
                [290 * F, 70 * F],
                [60 * F, 200 * F],
            ],
            FillRule::EvenOdd,
            3,
        ),
    ];
    let s = scene(w, h, shapes);
    let n = binned_matches_cpu("binned-many-tiles", &s);
    assert!(n > 40_000, "only {n} pixels drawn");
    assert_all_paths_agree("binned-many-tiles", &s);
}

/// `n` tiny triangles with vertices at random 1/256 positions inside the
/// 8x8 tile at (8, 8), each a different colour.
fn binned_matches_cpu(name: &str, s: &Scene2D) -> usize {
    matches_cpu("binned", name, s)
}

fn poly(points: Vec<[i32; 2]>, rule: FillRule, index: usize) -> Shape {
    polygon(points, rule, index)
}

fn one_tile(n: usize, seed: u64) -> Scene2D {
    let mut rng = Pcg64::seed_from_u64(seed);
    let pt = |rng: &mut Pcg64| {
        [
            rng.random_range(8 * F..16 * F),
            rng.random_range(8 * F..16 * F),
        ]
    };
    let shapes = (0..n)
        .map(|i| {
            let pts = vec![pt(&mut rng), pt(&mut rng), pt(&mut rng)];
            poly(pts, FillRule::NonZero, i)
        })
        .collect();
    scene(32, 32, shapes)
}

#[test]
fn thousands_of_triangles_in_one_tile_split_its_list_exactly() {
    // 30000 entries in one tile: more than one fine work item holds
    // (about 12000 at the real loop budget), so the list is split.
    let s = one_tile(30_000, 7);
    let n = binned_matches_cpu("binned-one-tile", &s);
    assert!(n > 40, "only {n} pixels drawn");
    // A small budget splits it into hundreds of work items; still exact.
    let s = one_tile(3000, 8);
    let mut g = gpu();
    let cpu = g.render("cpu", &s, None);
    g.inner().set_compute_limits_for_tests(400, 2);
    let small = g.inner().render("binned", &s, None);
    g.inner()
        .set_compute_limits_for_tests(trazo::constants::LOOP_BUDGET, 2);
    drop(g);
    let small = small.unwrap_or_else(|e| panic!("small budget: {e}"));
    assert_same(
        "binned-one-tile-small-budget",
        ("cpu", &cpu),
        ("binned", &small.image),
    );
}

#[test]
fn a_list_longer_than_the_loop_limit_is_an_error_not_an_image() {
    // With no budget a tile's 70000 entries would be one work item, whose
    // loop lavapipe cuts at 65535 passes: the render must fail, naming the
    // fine pass. The real budget splits the list and draws it exactly.
    let s = one_tile(70_000, 9);
    let mut g = gpu();
    g.inner().set_compute_limits_for_tests(u64::MAX, 2);
    let r = g.inner().render("binned", &s, None);
    g.inner()
        .set_compute_limits_for_tests(trazo::constants::LOOP_BUDGET, 2);
    drop(g);
    expect_incomplete("70000 in one tile", r, "fine");
    binned_matches_cpu("binned-70000-in-one-tile", &s);
}

#[test]
fn every_binning_pass_reports_work_that_did_not_finish() {
    let tri = poly(vec![[0, 0], [60 * F, 0], [0, 30 * F]], FillRule::NonZero, 0);
    let s = scene(64, 32, vec![tri]);
    let mut g = gpu();
    g.inner()
        .set_compute_limits_for_tests(trazo::constants::LOOP_BUDGET, 70_000);
    let r = g.inner().render("binned", &s, None);
    let text = file3d::DEFAULT_SCENE
        .replace("width = 320", "width = 64")
        .replace("height = 240", "height = 48");
    let s3 = mesh_scene(&text);
    let r3 = g.inner().render_mesh("binned", &s3, Variant::Specialised);
    g.inner()
        .set_compute_limits_for_tests(trazo::constants::LOOP_BUDGET, 2);
    drop(g);
    for (what, r) in [("2D", r.map(|_| ())), ("3D", r3.map(|_| ()))] {
        match r {
            // The first pass with work is the first to fall short.
            Err(e @ GpuError::Incomplete { pass, .. }) => {
                assert_eq!(pass, "bin count", "{what}: {e}");
                assert!(e.to_string().contains("loop limit"), "{what}: {e}");
            }
            Err(e) => panic!("{what}: expected an Incomplete error, got: {e}"),
            Ok(()) => panic!("{what}: a truncated render returned an image"),
        }
    }
    binned_matches_cpu("binned-sentinel", &s);
}

#[test]
fn empty_scenes_and_empty_tiles_are_background() {
    let mut s = scene(37, 21, vec![]);
    s.background = [10, 20, 30];
    assert_eq!(binned_matches_cpu("binned-empty", &s), 0);
    // One triangle in a corner, outside the target, and zero-area ones.
    s.shapes = vec![
        poly(vec![[0, 0], [5 * F, 0], [0, 5 * F]], FillRule::NonZero, 0),
        poly(
            vec![[-90 * F, 3 * F], [-50 * F, 3 * F], [-60 * F, 9 * F]],
            FillRule::NonZero,
            1,
        ),
        poly(
            vec![[9 * F, 9 * F], [20 * F, 9 * F], [30 * F, 9 * F]],
            FillRule::NonZero,
            2,
        ),
        poly(
            vec![[9 * F, 9 * F], [9 * F, 9 * F], [9 * F, 9 * F]],
            FillRule::EvenOdd,
            3,
        ),
    ];
    // centres (x, y) with x + y + 1 < 5, i.e. 10 pixels (the hypotenuse
    // through centres is excluded: a bottom-right edge)
    assert_eq!(binned_matches_cpu("binned-corner", &s), 10);
}

#[test]
fn vertices_on_tile_borders_and_pixel_centres_cover_each_pixel_once() {
    // A 64x48 target tiled by squares of 8 px (exactly the tiles), each cut
    // into two triangles along a diagonal, then a second layer offset to
    // pixel centres; the first layer alone must cover every pixel.
    let (w, h) = (64, 48);
    let mut shapes = Vec::new();
    for ty in 0..h / 8 {
        for tx in 0..w / 8 {
            let (x0, y0, x1, y1) = (tx * 8 * F, ty * 8 * F, (tx + 1) * 8 * F, (ty + 1) * 8 * F);
            let i = shapes.len();
            shapes.push(poly(
                vec![[x0, y0], [x1, y0], [x1, y1]],
                FillRule::NonZero,
                i,
            ));
            shapes.push(poly(
                vec![[x0, y0], [x1, y1], [x0, y1]],
                FillRule::NonZero,
                i + 1,
            ));
        }
    }
    let s = scene(w as u32, h as u32, shapes.clone());
    assert_eq!(
        binned_matches_cpu("binned-tile-borders", &s),
        (w * h) as usize
    );
    // On pixel centres, straddling tile borders: (8k + 0.5) px.
    for ty in 0..h / 8 - 1 {
        for tx in 0..w / 8 - 1 {
            let c = |x: i32, y: i32| [x * 8 * F + 4 * F + 128, y * 8 * F + 4 * F + 128];
            let i = shapes.len();
            shapes.push(poly(
                vec![c(tx, ty), c(tx + 1, ty), c(tx, ty + 1)],
                if i % 2 == 0 {
                    FillRule::EvenOdd
                } else {
                    FillRule::NonZero
                },
                i,
            ));
        }
    }
    let s = scene(w as u32, h as u32, shapes);
    binned_matches_cpu("binned-pixel-centres", &s);
    assert_all_paths_agree("binned-pixel-centres", &s);
}

#[test]
fn coordinates_at_the_margin() {
    let (w, h) = (96, 80);
    let m = COORD_MARGIN * F;
    let (wf, hf) = (w * F, h * F);
    let shapes = vec![
        poly(
            vec![[-m, -m], [wf + m, -m + 40], [30 * F, hf + m]],
            FillRule::NonZero,
            0,
        ),
        poly(
            vec![[-m, 40 * F + 3], [wf + m, 41 * F + 200], [wf + m, 43 * F]],
            FillRule::NonZero,
            1,
        ),
        poly(
            vec![
                [-m, hf + m],
                [wf / 2, -m],
                [wf + m, hf + m],
                [wf / 2, 60 * F],
            ],
            FillRule::EvenOdd,
            2,
        ),
    ];
    let s = scene(w as u32, h as u32, shapes);
    let n = binned_matches_cpu("binned-margin", &s);
    assert!(n > 1000, "only {n} pixels drawn");
    // (the pipeline cannot draw these: they exceed one viewport)
    let compute = gpu().render("compute", &s, None);
    let binned = gpu().render("binned", &s, None);
    assert_same("binned-margin", ("compute", &compute), ("binned", &binned));
}

#[test]
fn lines_and_polygons_compose_in_scene_order() {
    // Polygon, line, polygon, line, ... all over the same pixels: each
    // pixel shows the last shape covering it, whichever pass drew it.
    let (w, h) = (48, 40);
    let mut shapes = Vec::new();
    for k in 0..12 {
        let i = shapes.len();
        let o = k * 3 * F;
        if k % 2 == 0 {
            shapes.push(poly(
                vec![[o, 2 * F], [o + 20 * F, 5 * F + 77], [o + 4 * F, 36 * F]],
                if k % 4 == 0 {
                    FillRule::NonZero
                } else {
                    FillRule::EvenOdd
                },
                i,
            ));
        } else {
            let algorithm = LineAlgorithm::ALL[k as usize / 2 % LineAlgorithm::ALL.len()];
            shapes.push(line([0, k * 3], [47, 39 - k * 2], algorithm, i));
            shapes.push(line([k * 4, 0], [k * 4 + 3, 39], algorithm, i + 1));
        }
    }
    let s = scene(w, h, shapes.clone());
    binned_matches_cpu("binned-interleaved", &s);
    assert_all_paths_agree("binned-interleaved", &s);
    // A line under a polygon is hidden; over it, shown.
    let square = |i| {
        poly(
            vec![[0, 0], [48 * F, 0], [48 * F, 40 * F], [0, 40 * F]],
            FillRule::NonZero,
            i,
        )
    };
    let under = scene(
        w,
        h,
        vec![line([0, 20], [47, 20], LineAlgorithm::Dda, 0), square(1)],
    );
    let img = gpu().render("binned", &under, None);
    assert!(
        img.pixels().all(|p| p.0[..3] == color(1)),
        "the square covers the line"
    );
    let over = scene(
        w,
        h,
        vec![square(0), line([0, 20], [47, 20], LineAlgorithm::Dda, 1)],
    );
    binned_matches_cpu("binned-line-over", &over);
    let img = gpu().render("binned", &over, None);
    let line_px = img.pixels().filter(|p| p.0[..3] == color(1)).count();
    assert!(
        line_px >= 46,
        "the line shows over the square ({line_px} pixels)"
    );
}

/// binned and compute give the same image and the same visible triangle at
/// every pixel.
fn mesh_matches_compute(name: &str, s: &Scene3D) {
    let mut g = gpu();
    let compute = g.render_mesh("compute", s, Variant::Specialised);
    let binned = g.render_mesh("binned", s, Variant::Specialised);
    drop(g);
    let (a, b) = (compute.visible.unwrap(), binned.visible.unwrap());
    let differ = (0..a.len()).filter(|&i| a[i] != b[i]).count();
    assert_eq!(
        differ, 0,
        "{name}: visible triangles differ at {differ} pixels"
    );
    assert_same(
        name,
        ("compute", &compute.frame.image),
        ("binned", &binned.frame.image),
    );
}

#[test]
fn every_3d_example_matches_the_visibility_buffer() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let limits = Limits {
            max_dimension: 4096,
        };
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        // 2D scene files do not parse as 3D scenes
        let Ok(s) = file3d::parse(&text, &name, &dir, &limits) else {
            continue;
        };
        // Mirrors and refraction: every rasterizer refuses them
        // (tests/trace.rs).
        if s.wireframe.is_some() || trazo::ray::trace::raster_refusal(&s).is_some() {
            continue;
        }
        mesh_matches_compute(&name, &s);
        n += 1;
    }
    assert!(n >= 5, "only {n} 3D examples");
}

#[test]
fn depth_ties_and_z_fights_go_to_the_same_triangle() {
    // Two coplanar squares triangulated differently and tilted (z-fights
    // by f32 rounding), and the same square twice (exact ties, to the
    // lower id).
    for turn in ["{ rotate_y = 90 }", "{ rotate_y = 0 }"] {
        let text = coplanar_boxes(
            96,
            72,
            r#"[camera]
type = "look-at"
projection = "perspective"
eye = [1.3, 2.1, 2.7]
center = [0.1, 0.0, -0.2]
window = [-0.6, -0.45, 0.6, 0.45]
near = 1.0
far = 9.0"#,
            turn,
        );
        let s = mesh_scene(&text);
        mesh_matches_compute(&format!("binned-ties-{turn}"), &s);
        let mut g = gpu();
        let graphics = g.render_mesh("graphics", &s, Variant::Specialised);
        let binned = g.render_mesh("binned", &s, Variant::Specialised);
        drop(g);
        let (a, b) = (graphics.visible.unwrap(), binned.visible.unwrap());
        let differ = (0..a.len()).filter(|&i| a[i] != b[i]).count();
        assert_eq!(
            differ, 0,
            "{turn}: binned and the pipeline differ at {differ} pixels"
        );
    }
}
