//! The command line as a user meets it: exit codes, one-line errors that
//! name the file and the field, and no panics.

mod common;

use std::path::PathBuf;
use std::process::Command;

use trazo::raster::strategy::BUILTIN;

fn trazo(args: &[&str]) -> (i32, String, String) {
    trazo_env(args, &[])
}

/// Runs trazo on lavapipe (unless TRAZO_DEVICE names another device) with
/// the validation layer on, as every test wants (`env` may turn it off).
fn trazo_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let device = std::env::var("TRAZO_DEVICE").unwrap_or_else(|_| "llvmpipe".into());
    let out = Command::new(env!("CARGO_BIN_EXE_trazo"))
        .args(args)
        .env("TRAZO_DEVICE", device)
        .env("TRAZO_VALIDATION", "1")
        .envs(env.iter().copied())
        .output()
        .expect("run trazo");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trazo-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The (a, b) names of every pair in `compare --json` output.
/// The compared pairs, each ordered by name (compare lists them in
/// registry order, which this should not depend on).
fn pair_names(v: &serde_json::Value) -> Vec<(String, String)> {
    let name = |p: &serde_json::Value, k: &str| p[k].as_str().unwrap().to_string();
    v["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let (a, b) = (name(p, "a"), name(p, "b"));
            if a <= b {
                (a, b)
            } else {
                (b, a)
            }
        })
        .collect()
}

/// The JSON of the pair of `a` and `b`, in either order.
fn pair<'v>(v: &'v serde_json::Value, a: &str, b: &str) -> &'v serde_json::Value {
    v["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| {
            let (x, y) = (p["a"].as_str().unwrap(), p["b"].as_str().unwrap());
            (x, y) == (a, b) || (x, y) == (b, a)
        })
        .unwrap_or_else(|| panic!("no pair {a} vs {b}: {v}"))
}

/// Asserts a bad-input failure: exit 2, one line naming file and field.
fn assert_bad_input(file: &str, text: &str, field: &str) {
    let path = temp(file, text);
    for raster in ["cpu", "compute"] {
        let out = path.with_extension("png");
        let (code, _, err) = trazo(&[
            "render",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--raster",
            raster,
        ]);
        assert_eq!(code, 2, "{file} ({raster}): exit code; stderr: {err}");
        assert!(!err.contains("panicked"), "{file}: panicked: {err}");
        assert!(
            !err.contains("validation"),
            "{file}: validation message: {err}"
        );
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{file}: expected one line, got: {err}");
        assert!(
            lines[0].contains(file),
            "{file}: error does not name the file: {err}"
        );
        assert!(
            lines[0].contains(field),
            "{file}: error does not name the field {field:?}: {err}"
        );
    }
}

#[test]
fn syntax_error_and_unknown_key() {
    assert_bad_input("syntax.toml", "width = 16\nheight = = 3\n", "line 2");
    assert_bad_input(
        "unknown.toml",
        "width = 16\nheight = 16\n[[lines]]\nfrom = [0, 0]\nto = [3, 3]\ncolour = [1, 2, 3]\n",
        "colour",
    );
}

#[test]
fn nan_and_infinite_coordinates() {
    assert_bad_input(
        "nan.toml",
        "width = 16\nheight = 16\n[[polygons]]\npoints = [[0.0, 0.0], [nan, 3.0], [5.0, 5.0]]\n",
        "polygons[0].points[1]",
    );
    assert_bad_input(
        "inf.toml",
        "width = 16\nheight = 16\n[[polygons]]\npoints = [[0.0, 0.0], [3.0, inf], [5.0, 5.0]]\n",
        "polygons[0].points[1]",
    );
}

#[test]
fn zero_oversized_and_past_device_limit_targets() {
    assert_bad_input("zero.toml", "width = 0\nheight = 16\n", "width");
    assert_bad_input("huge.toml", "width = 16\nheight = 1000000\n", "height");
    assert_bad_input("past-limit.toml", "width = 16385\nheight = 4\n", "width");
}

#[test]
fn polygon_with_too_few_points() {
    assert_bad_input(
        "two.toml",
        "width = 16\nheight = 16\n[[polygons]]\npoints = [[0.0, 0.0], [3.0, 3.0]]\n",
        "polygons[0].points",
    );
}

#[test]
fn missing_file() {
    let (code, _, err) = trazo(&["render", "no-such-scene.toml", "--raster", "cpu"]);
    assert_eq!(code, 2, "stderr: {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("no-such-scene.toml"), "{err}");
}

#[test]
fn default_render_and_compare_every_example() {
    let dir = std::env::temp_dir().join(format!("trazo-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("default.png");
    let (code, stdout, err) = trazo(&["render", "-o", out.to_str().unwrap(), "--stats"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("validation"), "{err}");
    let img = image::open(&out).expect("a PNG").to_rgba8();
    assert_eq!(
        img.dimensions(),
        (320, 240),
        "the default scene is the 3D one"
    );
    assert!(
        img.pixels().any(|p| p.0[..3] != img.get_pixel(0, 0).0[..3]),
        "default scene is blank"
    );
    // --stats names the shader variant and times every pass.
    assert!(
        stdout.contains("shader variant: phong/blinn: directional point spot specular attenuation"),
        "{stdout}"
    );
    for pass in ["geometry (cpu)", "visibility", "shade", "raster"] {
        assert!(stdout.contains(pass), "--stats lacks {pass}: {stdout}");
    }
    let (code, stdout, err) = trazo(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--stats",
        "--all-effects",
        "--raster",
        "graphics",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("shader variant: phong/blinn: all effects"),
        "{stdout}"
    );
    assert!(stdout.contains("draw"), "{stdout}");

    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut scenes: Vec<_> = std::fs::read_dir(&assets)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 4);
    for scene in scenes {
        // Mirrors and refraction: every rasterizer refuses them (one line,
        // exit 2; tests/trace.rs checks those examples on the ray casters).
        let text = std::fs::read_to_string(&scene).unwrap();
        if trazo::scene::file3d::is_3d(&text) {
            let limits = trazo::scene::source::Limits {
                max_dimension: 4096,
            };
            let s = trazo::scene::file3d::load(&scene, &limits).unwrap();
            if trazo::ray::trace::raster_refusal(&s).is_some() {
                let (code, _, err) = trazo(&["render", scene.to_str().unwrap()]);
                assert_eq!(code, 2, "{}: {err}", scene.display());
                assert!(err.contains("needs rays"), "{err}");
                assert_eq!(err.trim().lines().count(), 1, "{err}");
                // The CPU oracle traces them on the host.
                let png = std::env::temp_dir().join(format!(
                    "trazo-cli-traced-{}-{}.png",
                    std::process::id(),
                    scene.file_stem().unwrap().to_string_lossy()
                ));
                let (code, _, err) = trazo(&[
                    "render",
                    scene.to_str().unwrap(),
                    "--raster",
                    "cpu",
                    "-o",
                    png.to_str().unwrap(),
                ]);
                assert_eq!(code, 0, "{}: {err}", scene.display());
                assert!(image::open(&png).is_ok(), "{}", png.display());
                continue;
            }
        }
        let (code, stdout, err) = trazo(&["compare", scene.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{}: {stdout} {err}", scene.display());
        assert!(!err.contains("validation"), "{}: {err}", scene.display());
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
        let pairs = v["pairs"].as_array().unwrap();
        if v.get("variant").is_some() {
            // 3D: every pair of strategies and each device strategy against
            // its all-effects variant, each within its bounds, coverage
            // identical.
            // Only a ray caster may leave a scene out (an effect it does
            // not trace); the rasterizers draw everything.
            let skipped: Vec<trazo::compare::Skipped> = v["skipped"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| trazo::compare::Skipped {
                    strategy: BUILTIN
                        .iter()
                        .map(|r| r.info.name)
                        .find(|n| *n == s["strategy"].as_str().unwrap())
                        .unwrap(),
                    reason: s["reason"].as_str().unwrap().to_string(),
                })
                .collect();
            let all: Vec<_> = BUILTIN.iter().map(|r| r.info).collect();
            let what = scene.display().to_string();
            let drawn = common::drawn_strategies(&what, &all, &skipped);
            assert_eq!(pairs.len(), common::lit_pairs(&drawn), "{what}");
            assert_eq!(v["pass"], true, "{}: {stdout}", scene.display());
            assert!(v["drawn"].as_u64().unwrap() > 0, "{}: {v}", scene.display());
            for p in pairs {
                let f = &p["figures"];
                assert_eq!(f["coverage_mismatch"], 0, "{}: {p}", scene.display());
                assert_eq!(f["unexplained"], 0, "{}: {p}", scene.display());
                for k in ["explained_tie", "explained_lighting", "visibility_mismatch"] {
                    assert!(f.get(k).is_some(), "{}: no {k} in {p}", scene.display());
                }
                assert!(p["rule"].is_string(), "{p}");
            }
        } else {
            // Only circles may leave a strategy out (graphics, binned and
            // spans draw none); every other pair is compared.
            let skipped: Vec<&str> = v["skipped"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| {
                    let reason = s["reason"].as_str().unwrap();
                    let name = s["strategy"].as_str().unwrap();
                    let flat = BUILTIN
                        .iter()
                        .any(|r| r.info.name == name && r.info.draws.flat());
                    assert!(
                        reason.starts_with("draws no circles") || !flat,
                        "{}: {s}",
                        scene.display()
                    );
                    name
                })
                .collect();
            let n = BUILTIN.len() - skipped.len();
            assert_eq!(pairs.len(), n * (n - 1) / 2);
            for p in pairs {
                assert_eq!(p["differing_pixels"], 0, "{}: {p}", scene.display());
            }
        }
        let skipped: Vec<&str> = v["skipped"]
            .as_array()
            .map(|a| a.iter().filter_map(|s| s["strategy"].as_str()).collect())
            .unwrap_or_default();
        for k in BUILTIN
            .iter()
            .map(|r| r.info.name)
            .filter(|k| !skipped.contains(k))
        {
            assert!(
                v["timings_ms"][k].as_f64().is_some(),
                "{}: timing {k}",
                scene.display()
            );
        }
    }
}

#[test]
fn info_names_the_device() {
    let (code, stdout, err) = trazo(&["info"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("device:") && stdout.contains("maxImageDimension2D"),
        "{stdout}"
    );
}

#[test]
fn an_unknown_device_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_trazo"))
        .args(["info"])
        .env("TRAZO_DEVICE", "no-such-gpu-xyz")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(
        err.contains("TRAZO_DEVICE") && err.contains("no-such-gpu-xyz"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn a_scene_wider_than_the_viewport_is_bad_input_for_graphics_only() {
    let path = temp(
        "wide.toml",
        "width = 16\nheight = 16\n[[polygons]]\npoints = [[-8192.0, 0.0], [8192.0, 3.0], [0.0, 10.0]]\n",
    );
    let out = path.with_extension("png");
    let (code, _, err) = trazo(&[
        "render",
        path.to_str().unwrap(),
        "--raster",
        "graphics",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("wide.toml") && err.contains("viewport"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let (code, _, err) = trazo(&[
        "render",
        path.to_str().unwrap(),
        "--raster",
        "compute",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

const CAMERA_3D: &str = "[camera]\ntype = \"look-at\"\nprojection = \"perspective\"\neye = [0.0, 0.0, 5.0]\ncenter = [0.0, 0.0, 0.0]\nwindow = [-1.0, -1.0, 1.0, 1.0]\nnear = 2.0\nfar = 10.0\n";

#[test]
fn bad_3d_scenes_are_one_line_errors() {
    let head = "width = 32\nheight = 32\n";
    assert_bad_input(
        "vup.toml",
        &format!(
            "{head}{}",
            CAMERA_3D.replace("near = 2.0", "up = [0.0, 0.0, 2.0]\nnear = 2.0")
        ),
        "camera",
    );
    assert_bad_input(
        "nearfar.toml",
        &format!("{head}{}", CAMERA_3D.replace("far = 10.0", "far = 1.0")),
        "far",
    );
    assert_bad_input(
        "nan3d.toml",
        &format!("{head}{CAMERA_3D}[[lights]]\ntype = \"point\"\nposition = [0.0, nan, 0.0]\nintensity = [1.0, 1.0, 1.0]\n"),
        "lights[0].position[1]",
    );
    assert_bad_input(
        "mesh3d.toml",
        &format!("{head}{CAMERA_3D}[[objects]]\nmesh = {{ type = \"torus\", major = 1.0, minor = 2.0 }}\n"),
        "objects[0].mesh",
    );
    assert_bad_input(
        "unknown3d.toml",
        &format!("{head}{CAMERA_3D}[[objects]]\nmesh = {{ type = \"cone\" }}\n"),
        "objects[0].mesh.type",
    );
    let obj = temp("broken.obj", "v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n");
    assert_bad_input(
        "obj3d.toml",
        &format!(
            "{head}{CAMERA_3D}[[objects]]\nmesh = {{ type = \"obj\", path = \"{}\" }}\n",
            obj.display()
        ),
        "broken.obj",
    );
}

#[test]
fn an_empty_3d_scene_renders_its_background() {
    let path = temp(
        "empty3d.toml",
        &format!("width = 8\nheight = 6\nbackground = [9, 8, 7]\n{CAMERA_3D}"),
    );
    let out = path.with_extension("png");
    let (code, _, err) = trazo(&[
        "render",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let img = image::open(&out).unwrap().to_rgba8();
    assert!(img.pixels().all(|p| p.0 == [9, 8, 7, 255]));
}

#[test]
fn a_validation_message_during_render_or_compare_is_exit_3() {
    // The layer's best-practices checks, switched on from outside through
    // the layer's own variable, warn about trazo's (valid) timestamp stage
    // masks: a real message, reported by the real layer.
    let env = [(
        "VK_LAYER_ENABLES",
        "VK_VALIDATION_FEATURE_ENABLE_BEST_PRACTICES_EXT",
    )];
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/shapes.toml");
    let out = temp("validation.png", "");
    let runs: [&[&str]; 2] = [
        &[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &["compare", scene.to_str().unwrap()],
    ];
    for args in runs {
        let (code, _, err) = trazo(args);
        assert_eq!(code, 0, "{args:?} without the checks: {err}");
        let (code, _, err) = trazo_env(args, &env);
        assert_eq!(code, 3, "{args:?}: {err}");
        assert!(err.contains("vulkan validation: "), "{err}");
        let last = err.lines().last().unwrap();
        assert!(
            last.starts_with("trazo: ") && last.contains("validation message(s)"),
            "{err}"
        );
    }
}

#[test]
fn compare_leaves_out_a_strategy_that_cannot_draw_the_scene() {
    let path = temp(
        "wide-compare.toml",
        "width = 16\nheight = 16\n[[polygons]]\npoints = [[-8192.0, 0.0], [8192.0, 3.0], [0.0, 10.0]]\n",
    );
    let (code, stdout, err) = trazo(&["compare", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout} {err}");
    assert!(
        stdout.contains("graphics left out") && stdout.contains("viewport"),
        "{stdout}"
    );
    assert!(stdout.contains("compute vs cpu"), "{stdout}");
    let (code, stdout, err) = trazo(&["compare", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
    assert_eq!(v["skipped"][0]["strategy"], "graphics", "{v}");
    assert!(v["skipped"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("16384"));
    // Every pair of the others that draw polygons, exact; none with graphics.
    let pairs = v["pairs"].as_array().unwrap();
    let others = BUILTIN.iter().filter(|r| r.info.draws.polygons).count() - 1;
    assert_eq!(pairs.len(), others * (others - 1) / 2, "{v}");
    assert!(pair_names(&v).contains(&("compute".into(), "cpu".into())));
    for p in pairs {
        assert_ne!(p["a"], "graphics", "{v}");
        assert_ne!(p["b"], "graphics", "{v}");
        assert_eq!(p["differing_pixels"], 0, "{v}");
    }
    assert!(v["timings_ms"]["graphics"].is_null());
}

#[test]
fn a_wireframe_compare_reports_its_edges_and_what_graphics_cannot_draw() {
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/wireframe.toml"),
    )
    .unwrap()
    .replace("wireframe = \"bresenham\"", "wireframe = \"dda\"");
    let path = temp("wire-dda.toml", &text);
    let (code, stdout, err) = trazo(&["compare", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{stdout} {err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
    let edges = v["wireframe"]["edges"].as_u64().unwrap();
    assert!(edges > 100, "{v}");
    assert_eq!(v["drawn"], edges);
    assert_eq!(v["wireframe"]["algorithm"], "dda");
    assert_eq!(v["wireframe"]["graphics_compared_as_bresenham"], true);
    let variant = v["variant"].as_str().unwrap();
    assert!(
        variant.starts_with("wireframe: ") && variant.contains("dda"),
        "{variant}"
    );
    let pairs = pair_names(&v);
    assert!(
        pairs.contains(&("compute".into(), "cpu".into())),
        "{pairs:?}"
    );
    assert!(
        pairs.contains(&("compute-bresenham".into(), "graphics".into())),
        "{pairs:?}"
    );
    assert!(
        pairs.contains(&("cpu-bresenham".into(), "graphics".into())),
        "{pairs:?}"
    );
    let (code, stdout, _) = trazo(&["compare", path.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("compared among the strategies that draw them"),
        "{stdout}"
    );
    assert!(stdout.contains(&format!("{edges} edges drawn")), "{stdout}");
}

#[test]
fn an_unknown_material_key_names_its_key_path() {
    assert_bad_input(
        "material-key.toml",
        &format!("width = 8\nheight = 8\n{CAMERA_3D}[materials.shiny]\nkd = [1.0, 1.0, 1.0]\ncolour = [1.0, 0.0, 0.0]\n"),
        "materials.shiny.colour",
    );
}

#[test]
fn a_3d_compare_leaves_out_graphics_when_the_viewport_spans_more_than_it_can() {
    // The viewport may reach 8192 px past each side of the target, 16 448 px
    // in all: more than the graphics path's exact 16384-px viewport holds.
    let text = format!(
        "width = 64\nheight = 48\nviewport = [-8190.0, 0.0, 16444.0, 48.0]\n{CAMERA_3D}\
         [[lights]]\ntype = \"directional\"\ndirection = [0.0, -1.0, -1.0]\nintensity = [1.0, 1.0, 1.0]\n\
         [materials.m]\nkd = [0.7, 0.7, 0.7]\n\
         [[objects]]\nmaterial = \"m\"\nmesh = {{ type = \"box\", size = [80.0, 0.2, 60.0] }}\n\
         transforms = [{{ translate = [0.0, -1.0, 0.0] }}]\n"
    );
    let path = temp("wide-compare-3d.toml", &text);
    let (code, stdout, err) = trazo(&["compare", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{stdout} {err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
    assert_eq!(v["skipped"][0]["strategy"], "graphics", "{v}");
    let pairs = pair_names(&v);
    assert!(pairs.contains(&("compute".into(), "cpu".into())), "{v}");
    assert!(
        pairs
            .iter()
            .all(|(a, b)| !a.starts_with("graphics") && !b.starts_with("graphics")),
        "{v}"
    );
    assert_eq!(v["pass"], true, "{v}");
}

#[test]
fn without_fma_on_the_host_both_paths_still_pick_the_same_triangles() {
    // Mesa's override takes AVX and FMA from llvmpipe, which then evaluates
    // depth with separate multiplies and adds; the compute path must follow
    // (`geom::depth::host_fuses`). Two differently triangulated, tilted
    // coplanar squares z-fight at thousands of pixels.
    let square = |turn: &str| {
        format!(
            "[[objects]]\nmaterial = \"m\"\nmesh = {{ type = \"box\", size = [3.0, 0.0001, 3.0] }}\n\
             transforms = [{turn}{{ rotate = 23, axis = [1.0, 2.0, 3.0], through = [0.1, 0.2, 0.3] }}]\n"
        )
    };
    let text = format!(
        "width = 96\nheight = 72\nshading = \"flat\"\n\
         [camera]\ntype = \"look-at\"\nprojection = \"perspective\"\neye = [1.3, 2.1, 2.7]\n\
         center = [0.1, 0.0, -0.2]\nwindow = [-0.6, -0.45, 0.6, 0.45]\nnear = 1.0\nfar = 9.0\n\
         [[lights]]\ntype = \"directional\"\ndirection = [0.3, -1.0, -0.4]\nintensity = [1.0, 1.0, 1.0]\n\
         [materials.m]\nkd = [0.9, 0.1, 0.1]\n{}{}",
        square(""),
        square("{ rotate_y = 90 }, ")
    );
    let path = temp("zfight-nofma.toml", &text);
    for caps in ["sse4.1", "avx"] {
        let env = [("GALLIUM_OVERRIDE_CPU_CAPS", caps)];
        let (code, stdout, err) = trazo_env(&["compare", path.to_str().unwrap(), "--json"], &env);
        assert_eq!(code, 0, "{caps}: {stdout} {err}");
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
        let p = pair(&v, "compute", "graphics");
        assert_eq!(p["figures"]["visibility_mismatch"], 0, "{caps}: {v}");
    }
}

#[test]
fn rendering_other_lines_with_the_pipeline_says_they_are_drawn_as_bresenham() {
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/shapes.toml");
    let out = std::env::temp_dir().join("trazo-cli-shapes-graphics.png");
    let (code, stdout, err) = trazo(&[
        "render",
        scene.to_str().unwrap(),
        "--raster",
        "graphics",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout} {err}");
    assert!(
        err.contains("graphics draws Bresenham lines only") && err.contains("dda"),
        "{err}"
    );
    // An unknown strategy is refused by the argument parser, listing the names.
    let (code, _, err) = trazo(&["render", "--raster", "no-such", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("compute") && err.contains("graphics"), "{err}");
}

#[test]
fn bench_writes_the_sweep_and_times_one_scene() {
    let dir = std::env::temp_dir().join("trazo-cli-bench");
    let _ = std::fs::remove_dir_all(&dir);
    let (code, stdout, err) = trazo(&[
        "bench",
        "strategies",
        "--quick",
        "--runs",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout} {err}");
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("device,driver,dim,count,area_px,strategy"),
        "{header}"
    );
    let rows: Vec<&str> = lines.collect();
    // Every registered strategy on every quick case, each row naming the device.
    for name in BUILTIN.iter().map(|r| r.info.name) {
        assert!(
            rows.iter().any(|r| r.contains(&format!(",{name},"))),
            "{name}: {csv}"
        );
    }
    let device = |r: &str| r.split("\",").next().unwrap_or("").to_string();
    assert!(device(rows[0]).len() > 1, "{csv}");
    assert!(rows.iter().all(|r| device(r) == device(rows[0])), "{csv}");
    let md = std::fs::read_to_string(dir.join("sweep.md")).unwrap();
    assert!(
        md.contains("time / graphics") && md.contains("| triangles |"),
        "{md}"
    );
    for plot in ["sweep-2d.svg", "sweep-3d.svg"] {
        let svg = std::fs::read_to_string(dir.join(plot)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("per-triangle"),
            "{plot}"
        );
    }
    // Not a terminal: no progress bar on stderr.
    assert!(!err.contains('█') && !err.contains('░'), "{err}");
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/polygons.toml");
    let (code, stdout, err) = trazo(&["bench", scene.to_str().unwrap(), "--runs", "2", "--json"]);
    assert_eq!(code, 0, "{stdout} {err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
    let timings = v["timings"].as_array().unwrap();
    let drawing = BUILTIN.iter().filter(|r| r.info.draws.polygons).count();
    assert_eq!(timings.len(), drawing, "{v}");
    // The ray caster draws no 2D scenes and says so.
    assert_eq!(
        v["skipped"].as_array().unwrap().len(),
        BUILTIN.len() - drawing,
        "{v}"
    );
    for t in timings {
        assert_eq!(t["frames"], 2, "{t}");
        assert!(t["median_ms"].as_f64().unwrap() >= 0.0, "{t}");
    }
    // --out is required for the sweep; a missing scene is one line naming it.
    let (code, _, err) = trazo(&["bench", "strategies"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out"), "{err}");
    let (code, _, err) = trazo(&["bench", "no-such-scene.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("no-such-scene.toml") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn bench_accuracy_writes_the_csv_markdown_plots_and_strips() {
    let dir = std::env::temp_dir().join(format!("trazo-cli-accuracy-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, stdout, err) = trazo(&[
        "bench",
        "accuracy",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout} {err}");
    assert!(
        stdout.contains("wrote") && stdout.contains("| method |"),
        "{stdout}"
    );
    // Not a terminal: no progress bar on stderr.
    assert!(!err.contains('█') && !err.contains('░'), "{err}");
    let mut csv = csv::Reader::from_path(dir.join("accuracy.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let fixed = [
        "device",
        "driver",
        "knob",
        "scene",
        "setting",
        "strategy",
        "clock",
        "time_ms",
        "error_metric",
        "error",
    ];
    assert_eq!(&header[..fixed.len()], fixed, "{header:?}");
    for column in [
        "rmse_r",
        "rmse_g",
        "rmse_b",
        "rmse_a",
        "max_r",
        "edge_rmse_r",
        "edge_max_b",
        "samples_per_pixel",
        "flicker_range_rel",
        "max_distance_px",
        "missing_pixels",
        "extra_pixels",
        "coverage_mismatch_px",
        "analytic_area_px",
        "normal_max_deg",
        "moved_vertices",
        "max_move_subpx",
        "wrong_px",
        "contested_px",
        "wang_bound",
        "wang_uniform_triangles",
        "max_radial_px",
        "gaps",
    ] {
        assert!(header.iter().any(|h| h == column), "{column}: {header:?}");
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    // Every knob family, each row naming the device and a measured error.
    for knob in [
        "aa-2d",
        "aa-3d",
        "flicker",
        "lines",
        "shading",
        "tessellation",
        "geometry-precision",
        "depth",
        "patches",
        "circles",
    ] {
        assert!(rows.iter().any(|r| &r[col("knob")] == knob), "{knob}");
    }
    let device = rows[0][col("device")].to_string();
    assert!(device.len() > 1);
    for r in &rows {
        assert_eq!(r[col("device")], device);
        assert!(!r[col("driver")].is_empty());
        let e: f64 = r[col("error")].parse().unwrap();
        assert!(e.is_finite() && e >= 0.0, "{r:?}");
        // A time is there exactly when a clock is named.
        assert_eq!(
            r[col("clock")].is_empty(),
            r[col("time_ms")].is_empty(),
            "{r:?}"
        );
    }
    // Both device strategies are timed on the sampling methods.
    for s in ["compute", "graphics"] {
        assert!(
            rows.iter().any(|r| &r[col("knob")] == "aa-2d"
                && &r[col("setting")] == "ssaa:2:box"
                && &r[col("strategy")] == s),
            "{s}"
        );
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for heading in [
        "## Headline",
        "## aa-2d",
        "## aa-3d",
        "## flicker",
        "## lines",
        "## shading",
        "## tessellation",
        "## geometry-precision",
        "## depth",
        "## patches",
        "## circles",
        "## Notes",
    ] {
        assert!(md.contains(heading), "{heading}: {md}");
    }
    for plot in [
        "aa-2d",
        "aa-3d",
        "flicker",
        "lines",
        "shading",
        "tessellation",
        "geometry-precision",
        "depth",
        "patches",
        "circles",
        "overall",
    ] {
        let svg = std::fs::read_to_string(dir.join(format!("{plot}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("log"), "{plot}");
        assert!(md.contains(&format!("({plot}.svg)")), "{plot}");
    }
    for strip in ["strip-zone-plate.png", "strip-abutting.png"] {
        let img = image::open(dir.join(strip)).unwrap();
        // Square tiles side by side, one per method shown plus the truth.
        assert_eq!(img.width() % img.height(), 0, "{strip}");
        assert!(img.width() / img.height() >= 3, "{strip}");
        assert!(md.contains(&format!("({strip})")), "{strip}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    // --out is required.
    let (code, _, err) = trazo(&["bench", "accuracy", "--quick"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out") && err.lines().count() == 1, "{err}");
}

#[test]
fn the_gpu_geometry_stage_renders_the_same_png_and_says_where_it_ran() {
    let dir = std::env::temp_dir();
    let (host, device) = (
        dir.join("trazo-geom-cpu.png"),
        dir.join("trazo-geom-gpu.png"),
    );
    let (code, stdout, err) = trazo(&[
        "render",
        "--raster",
        "graphics",
        "--stats",
        "-o",
        host.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("geometry (host):"), "{stdout}");
    let (code, stdout, err) = trazo(&[
        "render",
        "--raster",
        "graphics",
        "--geometry",
        "gpu",
        "--stats",
        "-o",
        device.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("geometry (GPU, f64):"), "{stdout}");
    let (a, b) = (image::open(&host).unwrap(), image::open(&device).unwrap());
    assert_eq!(a.to_rgba8().as_raw(), b.to_rgba8().as_raw());
}

#[test]
fn antialiasing_from_the_command_line_and_the_scene_file() {
    let scene = "width = 24\nheight = 16\n[[polygons]]\npoints = [[1.3, 1.1], [22.7, 4.2], [9.1, 15.2]]\ncolor = [255, 255, 255]\n";
    let plain = temp("aa-plain.toml", scene);
    let keyed = temp(
        "aa-keyed.toml",
        &format!("antialias = \"jitter:3:tent\"\nseed = 5\n{scene}"),
    );
    let out = |n: &str| plain.with_file_name(n);
    let run = |args: &[&str]| {
        let (code, stdout, err) = trazo(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        stdout
    };
    let p = |x: &PathBuf| x.to_str().unwrap().to_string();
    // --aa on the command line equals the scene's key; --aa overrides it.
    let a = p(&out("aa-a.png"));
    let b = p(&out("aa-b.png"));
    let c = p(&out("aa-c.png"));
    let stdout = run(&[
        "render",
        &p(&plain),
        "-o",
        &a,
        "--aa",
        "jitter:3:tent",
        "--seed",
        "5",
        "--stats",
    ]);
    assert!(stdout.contains("samples per pixel      9"), "{stdout}");
    run(&["render", &p(&keyed), "-o", &b, "--raster", "cpu"]);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    run(&["render", &p(&keyed), "-o", &c, "--aa", "none"]);
    let none = image::open(&c).unwrap().to_rgba8();
    assert!(none.pixels().all(|px| px.0[0] == 0 || px.0[0] == 255));
    // compare under a method leaves out who cannot draw it, and agrees.
    let (code, stdout, err) = trazo(&["compare", &p(&plain), "--aa", "msaa:4", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let skipped: Vec<&str> = v["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["strategy"].as_str().unwrap())
        .collect();
    assert!(skipped.contains(&"compute"), "{stdout}");
    let (code, stdout, err) = trazo(&["compare", &p(&keyed)]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("antialias jitter:3:tent"), "{stdout}");
    // Bad methods: one line, exit 2, naming the file and field.
    let (code, _, err) = trazo(&["render", &p(&plain), "-o", &a, "--aa", "ssaa:99"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--aa") && err.contains("1..=16"), "{err}");
    assert_bad_input(
        "aa-bad.toml",
        &format!("antialias = \"fxaa\"\n{scene}"),
        "antialias",
    );
    assert_bad_input("aa-seed.toml", &format!("seed = \"x\"\n{scene}"), "seed");
    let big = std::fs::read_to_string("assets/spheres-gouraud.toml")
        .unwrap()
        .replace("width = 256", "width = 2000")
        .replace("height = 192", "height = 1500");
    assert_bad_input(
        "aa-huge-3d.toml",
        &format!("antialias = \"ssaa:16\"\n{big}"),
        "antialias",
    );
}

/// The best-practices checks of the layer, switched on from outside: they
/// warn about trazo's (valid) timestamp stage masks, so a render with the
/// layer on gets real messages (see the test above).
const BEST_PRACTICES: (&str, &str) = (
    "VK_LAYER_ENABLES",
    "VK_VALIDATION_FEATURE_ENABLE_BEST_PRACTICES_EXT",
);

#[test]
fn validation_is_off_unless_asked_for() {
    let off = ("TRAZO_VALIDATION", "0");
    let (code, stdout, err) = trazo_env(&["info"], &[off]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("validation layer: off (installed; --validate or TRAZO_VALIDATION=1"),
        "{stdout}"
    );
    for (args, env) in [
        (&["--validate", "info"][..], &[off][..]),
        (&["info", "--validate"][..], &[off][..]),
        (&["info"][..], &[("TRAZO_VALIDATION", "1")][..]),
    ] {
        let (code, stdout, err) = trazo_env(args, env);
        assert_eq!(code, 0, "{err}");
        assert!(
            stdout.contains("validation layer: on"),
            "{args:?}: {stdout}"
        );
    }
    let (code, _, err) = trazo_env(&["info"], &[("TRAZO_VALIDATION", "maybe")]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("TRAZO_VALIDATION") && err.contains("maybe"),
        "{err}"
    );

    // With the layer off, the checks that make it report are not even
    // loaded: the same render that fails with it on passes silently.
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/shapes.toml");
    let out = temp("validation-off.png", "");
    let render = [
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    let (code, _, err) = trazo_env(&render, &[off, BEST_PRACTICES]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("validation"), "{err}");
    assert!(image::open(&out).is_ok());
    let mut on = vec!["--validate"];
    on.extend(render);
    let (code, _, err) = trazo_env(&on, &[off, BEST_PRACTICES]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("vulkan validation: "), "{err}");
}

/// A directory of its own, empty.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trazo-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn listing(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Asserts `args` exit with `code`, that `file` still holds `bytes` and
/// that `dir` holds nothing else than `files` (no partial file left).
fn assert_kept(
    args: &[&str],
    env: &[(&str, &str)],
    code: i32,
    file: &std::path::Path,
    bytes: &[u8],
) {
    let dir = file.parent().unwrap();
    let before = listing(dir);
    let (got, _, err) = trazo_env(args, env);
    assert_eq!(got, code, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let last = err.lines().last().unwrap_or_default();
    assert!(last.starts_with("trazo: "), "{args:?}: {err}");
    assert_eq!(
        std::fs::read(file).unwrap(),
        bytes,
        "{args:?}: the file changed"
    );
    assert_eq!(listing(dir), before, "{args:?}: files left behind");
}

#[test]
fn a_failed_render_leaves_an_existing_file_as_it_was() {
    let dir = fresh_dir("kept");
    let bytes = b"the user's precious image".to_vec();
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/shapes.toml");
    let scene = scene.to_str().unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "width = 0\nheight = 4\n").unwrap();
    let bad = bad.to_str().unwrap();
    for name in ["keep.png", "keep.jpg", "keep.exr", "keep.xyz", "keep"] {
        let file = dir.join(name);
        std::fs::write(&file, &bytes).unwrap();
        let f = file.to_str().unwrap();
        // An unknown extension: found before anything is rendered.
        if matches!(name, "keep.xyz" | "keep") {
            for raster in ["cpu", "compute"] {
                let (code, _, err) = trazo(&["render", scene, "-o", f, "--raster", raster]);
                assert_eq!(code, 2, "{err}");
                assert_eq!(err.lines().count(), 1, "{err}");
                assert!(
                    err.contains(f) && err.contains(".png, .jpg/.jpeg or .exr"),
                    "{err}"
                );
            }
            assert_kept(&["render", scene, "-o", f], &[], 2, &file, &bytes);
            continue;
        }
        // A bad scene, on the oracle and on a device strategy.
        for raster in ["cpu", "compute"] {
            assert_kept(
                &["render", bad, "-o", f, "--raster", raster],
                &[],
                2,
                &file,
                &bytes,
            );
        }
        // A validation message: the image may be wrong, so it is not written.
        assert_kept(
            &["render", scene, "-o", f],
            &[BEST_PRACTICES],
            3,
            &file,
            &bytes,
        );
    }
    // A missing directory, a directory in the way, a file as the directory.
    let (code, _, err) = trazo(&[
        "render",
        scene,
        "-o",
        dir.join("no/such/x.png").to_str().unwrap(),
    ]);
    assert_eq!((code, err.lines().count()), (2, 1), "{err}");
    assert!(
        err.contains("x.png") && err.contains("does not exist"),
        "{err}"
    );
    std::fs::create_dir(dir.join("sub.png")).unwrap();
    let (code, _, err) = trazo(&["render", scene, "-o", dir.join("sub.png").to_str().unwrap()]);
    assert_eq!((code, err.lines().count()), (2, 1), "{err}");
    assert!(err.contains("sub.png: is a directory"), "{err}");
    let under_a_file = dir.join("keep.png").join("x.png");
    let (code, _, err) = trazo(&["render", scene, "-o", under_a_file.to_str().unwrap()]);
    assert_eq!((code, err.lines().count()), (2, 1), "{err}");
    assert!(err.contains("is not a directory"), "{err}");
}

#[test]
fn an_unwritable_directory_is_bad_input_and_keeps_the_file() {
    use std::os::unix::fs::PermissionsExt;
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/shapes.toml");
    let scene = scene.to_str().unwrap();
    // No one, root included, creates files in /proc.
    let (code, _, err) = trazo(&["render", scene, "-o", "/proc/trazo-out.png"]);
    assert_eq!((code, err.lines().count()), (2, 1), "{err}");
    assert!(
        err.contains("/proc/trazo-out.png: cannot create a file in /proc"),
        "{err}"
    );
    // A read-only directory holding the file (root may write there anyway,
    // which the probe shows; then /proc above is the case that runs).
    let dir = fresh_dir("read-only");
    let file = dir.join("keep.png");
    let bytes = b"old".to_vec();
    std::fs::write(&file, &bytes).unwrap();
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o555)).unwrap();
    let probe = dir.join("probe");
    let writable = std::fs::write(&probe, b"").is_ok();
    if !writable {
        assert_kept(
            &["render", scene, "-o", file.to_str().unwrap()],
            &[],
            2,
            &file,
            &bytes,
        );
    } else {
        let _ = std::fs::remove_file(&probe);
        eprintln!("note: running as a user who writes into read-only directories (root); /proc was the unwritable case");
    }
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn renders_write_png_jpeg_and_exr_by_extension() {
    let dir = fresh_dir("formats");
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/shapes.toml");
    let scene = scene.to_str().unwrap();
    let png = dir.join("a.png");
    let (code, _, err) = trazo(&["render", scene, "-o", png.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let reference = image::open(&png).unwrap().to_rgba8();
    // An existing JPEG is replaced (it used to be truncated to 0 bytes by a
    // render that then failed).
    let jpg = dir.join("keep.JPG");
    std::fs::write(&jpg, b"old").unwrap();
    let (code, _, err) = trazo(&["render", scene, "-o", jpg.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let decoded = image::open(&jpg).unwrap();
    assert_eq!(decoded.color(), image::ColorType::Rgb8);
    assert_eq!(decoded.to_rgba8().dimensions(), reference.dimensions());
    // 2D colours are 8-bit scene colours: EXR holds them / 255 exactly.
    let exr = dir.join("a.exr");
    let (code, _, err) = trazo(&["render", scene, "-o", exr.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("note"), "{err}");
    let floats = image::open(&exr).unwrap().to_rgba32f();
    for (f, p) in floats.pixels().zip(reference.pixels()) {
        assert_eq!(f.0, p.0.map(|c| f32::from(c) / 255.0));
    }
    assert_eq!(listing(&dir), ["a.exr", "a.png", "keep.JPG"]);
}

/// Flat shading, no lights: every lit pixel is Ka Ia, known exactly.
const AMBIENT_BOX: &str = r#"
width = 24
height = 16
background = [10, 20, 30, 0]
shading = "flat"
ambient = [3.0, 0.5, 0.2]

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.0, 2.0]
center = [0.0, 0.0, 0.0]
window = [-1.0, -0.75, 1.0, 0.75]
near = 1.0
far = 10.0

[materials.m]
ka = [0.5, 0.25, 1.0]

[[objects]]
material = "m"
mesh = { type = "box", size = [1.0, 1.0, 1.0] }
"#;

#[test]
fn exr_holds_the_oracles_linear_values_before_quantisation() {
    let dir = fresh_dir("exr");
    let scene = dir.join("ambient.toml");
    std::fs::write(&scene, AMBIENT_BOX).unwrap();
    let scene = scene.to_str().unwrap();
    let (exr, png) = (dir.join("a.exr"), dir.join("a.png"));
    for out in [&exr, &png] {
        let (code, _, err) = trazo(&[
            "render",
            scene,
            "--raster",
            "cpu",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(!err.contains("note"), "{err}");
    }
    let floats = image::open(&exr).unwrap().to_rgba32f();
    let bytes = image::open(&png).unwrap().to_rgba8();
    // Ka Ia in f64, then f32: 1.5 (HDR, above 1), 0.125, 0.2.
    let lit = [
        (0.5f64 * 3.0) as f32,
        (0.25f64 * 0.5) as f32,
        (1.0f64 * 0.2) as f32,
        1.0,
    ];
    assert_eq!(lit[0], 1.5);
    let background = [10.0 / 255.0, 20.0 / 255.0, 30.0 / 255.0, 0.0f32];
    let mut covered = 0;
    for (f, p) in floats.pixels().zip(bytes.pixels()) {
        if p.0[3] == 255 {
            covered += 1;
            assert_eq!(f.0, lit);
            // The 8-bit image is the same values clamped and rounded.
            assert_eq!(p.0, [255, 32, 51, 255]);
        } else {
            assert_eq!(f.0, background);
            assert_eq!(p.0, [10, 20, 30, 0]);
        }
    }
    assert!(covered > 20, "the box covers {covered} pixels");

    // A lit scene: every pixel is the oracle's f64 lighting as f32, and
    // the PNG is the same lighting quantised.
    let default = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/default.toml");
    let out = dir.join("default.exr");
    let (code, _, err) = trazo(&[
        "render",
        default.to_str().unwrap(),
        "--raster",
        "cpu",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let written = image::open(&out).unwrap().to_rgba32f();
    let limits = trazo::scene::source::Limits {
        max_dimension: 16384,
    };
    let s = trazo::scene::file3d::default_scene(&limits).unwrap();
    let (m, linear) = trazo::render::cpu_mesh_linear(&s, trazo::render::Variant::Specialised);
    assert_eq!(written, linear);
    let png = dir.join("default.png");
    let (code, _, err) = trazo(&[
        "render",
        default.to_str().unwrap(),
        "--raster",
        "cpu",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(image::open(&png).unwrap().to_rgba8(), m.frame.image);
    assert!(
        linear.pixels().any(|p| p.0[3] == 1.0)
            && linear.pixels().any(|p| p.0[3] == 1.0 && p.0[0] != 0.0),
        "the default scene is lit"
    );

    // A device strategy's EXR is its 8-bit image / 255, and it says so.
    let dev = dir.join("device.exr");
    let (code, _, err) = trazo(&[
        "render",
        scene,
        "--raster",
        "compute",
        "-o",
        dev.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("holds 8-bit values / 255"), "{err}");
    let floats = image::open(&dev).unwrap().to_rgba32f();
    for (f, p) in floats.pixels().zip(bytes.pixels()) {
        assert_eq!(f.0, p.0.map(|c| f32::from(c) / 255.0));
    }
}

#[test]
fn completions_generate_and_examples_are_listed() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let (code, stdout, err) = trazo(&["completions", shell]);
        assert_eq!(code, 0, "{shell}: {err}");
        for word in [
            "render",
            "compare",
            "bench",
            "info",
            "completions",
            "validate",
            "list-examples",
        ] {
            assert!(stdout.contains(word), "{shell}: no {word}");
        }
    }
    let (_, bash, _) = trazo(&["completions", "bash"]);
    assert!(
        bash.contains("complete -F") && bash.contains("--list-examples"),
        "{bash}"
    );
    let (code, _, err) = trazo(&["completions", "tcsh"]);
    assert_eq!(code, 2, "{err}");

    let (code, stdout, err) = trazo(&["render", "--list-examples"]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.starts_with("built into the binary:"), "{stdout}");
    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets");
    for entry in std::fs::read_dir(&assets).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".toml") {
            assert!(stdout.contains(&format!("  {name} ")), "{name}: {stdout}");
        }
    }
    assert!(
        stdout.contains("default.toml") && stdout.contains("`trazo render` with no scene"),
        "{stdout}"
    );
    let (code, _, err) = trazo(&["render", "assets/lines.toml", "--list-examples"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn every_subcommand_help_names_and_explains_every_option() {
    // What each subcommand takes, as a user would look for it.
    let expected: [(&str, &[&str]); 5] = [
        (
            "render",
            &[
                "[SCENE.toml]",
                "--output",
                "--raster",
                "--stats",
                "--all-effects",
                "--geometry",
                "--aa",
                "--seed",
                "--list-examples",
                "--validate",
            ],
        ),
        (
            "compare",
            &[
                "<SCENE.toml>",
                "--json",
                "--diff-dir",
                "--aa",
                "--seed",
                "--validate",
            ],
        ),
        (
            "bench",
            &[
                "<strategies|accuracy|SCENE.toml>",
                "--out",
                "--runs",
                "--json",
                "--quick",
                "--validate",
            ],
        ),
        ("info", &["--validate"]),
        ("completions", &["<SHELL>", "--validate"]),
    ];
    let (code, top, _) = trazo(&["--help"]);
    assert_eq!(code, 0);
    assert!(
        top.contains("Examples:") && top.contains("TRAZO_VALIDATION"),
        "{top}"
    );
    for (sub, options) in expected {
        assert!(
            top.contains(&format!("  {sub} ")),
            "{sub} missing from --help"
        );
        let (code, help, err) = trazo(&[sub, "--help"]);
        assert_eq!(code, 0, "{sub}: {err}");
        for o in options {
            assert!(help.contains(o), "{sub} --help does not name {o}:\n{help}");
        }
        // Every argument and option line has its explanation beside it
        // or on the next line.
        let lines: Vec<&str> = help.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim_start();
            let entry = l.starts_with("  ")
                && !l.starts_with("      ")
                && (t.starts_with('-') || t.starts_with('<') || t.starts_with('['));
            if !entry {
                continue;
            }
            let explained = t.contains("  ")
                || lines
                    .get(i + 1)
                    .is_some_and(|n| n.starts_with("          "));
            assert!(explained, "{sub}: no help text for {t:?}:\n{help}");
        }
    }
    let (_, render, _) = trazo(&["render", "--help"]);
    assert!(
        render.contains(".exr") && render.contains("exit 2"),
        "{render}"
    );
}

#[test]
fn the_optional_csg_renderings_render_from_the_cli() {
    let (code, out, err) = trazo(&["info"]);
    assert_eq!(code, 0, "{err}");
    let dir = std::env::temp_dir().join("trazo-cli-optional");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/csg-part.toml");
    for name in ["zcsg", "voxels", "voxels-octree"] {
        assert!(
            out.contains(&format!("  {name} ")),
            "info lists {name}:\n{out}"
        );
        let png = dir.join(format!("{name}.png"));
        let (code, _, err) = trazo(&[
            "render",
            scene.to_str().unwrap(),
            "--raster",
            name,
            "-o",
            png.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{name}: {err}");
        let img = image::open(&png).unwrap().to_rgba8();
        let bg = [12, 14, 22, 255];
        let drawn = img.pixels().filter(|p| p.0 != bg).count();
        assert!(drawn > 2000, "{name}: {drawn} pixels drawn");
    }
    // What it cannot draw is refused with a one-line error, exit 2.
    let lines = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/lines.toml");
    let png = dir.join("lines.png");
    let (code, _, err) = trazo(&[
        "render",
        lines.to_str().unwrap(),
        "--raster",
        "zcsg",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("zcsg"), "{err}");
}
