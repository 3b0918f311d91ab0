//! Mesh files as a user brings them: a glTF node hierarchy (.gltf with an
//! external buffer, and .glb) renders exactly as the same scene built from
//! an OBJ, a concave OBJ face keeps its notch on screen, and malformed glTF
//! files are bad input (exit 2) with one line naming the file and element.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{assert_same, gpu};
use trazo::geom::stage;
use trazo::render::Variant;
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::Scene3D;

const LIMITS: Limits = Limits {
    max_dimension: 4096,
};

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

fn load(name: &str) -> Scene3D {
    file3d::load(&assets().join(name), &LIMITS).unwrap_or_else(|e| panic!("{e}"))
}

fn parse(text: &str, dir: &Path) -> Scene3D {
    file3d::parse(text, "test.toml", dir, &LIMITS).unwrap_or_else(|e| panic!("{e}"))
}

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("trazo-mesh-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The geometry stage gives the same screen triangles, with the same
/// materials (by value: the scenes number their materials differently).
fn assert_same_geometry(name: &str, a: &Scene3D, b: &Scene3D) {
    let (ga, gb) = (stage::run(a), stage::run(b));
    assert_eq!(ga.stats, gb.stats, "{name}");
    assert_eq!(ga.triangles.len(), gb.triangles.len(), "{name}");
    for (i, (ta, tb)) in ga.triangles.iter().zip(&gb.triangles).enumerate() {
        assert_eq!(
            (ta.v, ta.face, ta.plane),
            (tb.v, tb.face, tb.plane),
            "{name}: triangle {i}"
        );
        assert_eq!(
            a.materials[ta.material as usize], b.materials[tb.material as usize],
            "{name}: material of triangle {i}"
        );
    }
}

#[test]
fn a_gltf_node_hierarchy_renders_as_the_equivalent_obj_scene() {
    let obj = load("gltf-cubes-obj.toml");
    let gltf = load("gltf-cubes.toml");
    let text = std::fs::read_to_string(assets().join("gltf-cubes.toml")).unwrap();
    assert!(text.contains("\"cubes.gltf\""));
    let glb = parse(&text.replace("\"cubes.gltf\"", "\"cubes.glb\""), &assets());
    // 3 cubes of 12 triangles, about half of them facing the camera.
    let g = stage::run(&obj);
    assert_eq!(g.stats.input, 36);
    assert!(g.stats.output >= 12, "{:?}", g.stats);
    assert_same_geometry("gltf", &obj, &gltf);
    assert_same_geometry("glb", &obj, &glb);
    let mut g = gpu();
    for kind in ["cpu", "compute"] {
        let reference = g.render_mesh(kind, &obj, Variant::Specialised).frame.image;
        // Each cube shows: red, blue and grey pixels.
        let count = |f: fn([u8; 4]) -> bool| reference.pixels().filter(|p| f(p.0)).count();
        let red = count(|p| p[0] > 2 * p[2] && p[0] > 60);
        let blue = count(|p| p[2] > 2 * p[0] && p[2] > 60);
        let grey = count(|p| p[0] == p[1] && p[1] == p[2] && p[0] > 60);
        assert!(
            red > 100 && blue > 100 && grey > 20,
            "{kind}: {red} {blue} {grey}"
        );
        for (name, scene) in [("gltf", &gltf), ("glb", &glb)] {
            let image = g.render_mesh(kind, scene, Variant::Specialised).frame.image;
            assert_same(
                &format!("cubes-{name}-{kind}"),
                ("obj", &reference),
                (name, &image),
            );
        }
    }
}

/// The OBJ pentagon `f 3 4 5 1 2` over (0,0), (2,0), (2,2), (1,0.5),
/// (0,2), seen head-on: exactly the pixels whose centres lie inside it are
/// drawn, so the notch stays empty (a fan would fill it).
#[test]
fn a_concave_obj_face_keeps_its_notch_on_screen() {
    let dir = temp_dir();
    let obj = dir.join("notch.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 1 0.5 0\nv 0 2 0\nf 3 4 5 1 2\n",
    )
    .unwrap();
    // 40 x 40 pixels over [-0.25, 2.25]^2: 16 pixels per unit.
    let text = format!(
        "width = 40\nheight = 40\nambient = [1.0, 1.0, 1.0]\nshading = \"flat\"\n\
         [camera]\ntype = \"look-at\"\nprojection = \"parallel\"\neye = [1.0, 1.0, 5.0]\n\
         center = [1.0, 1.0, 0.0]\nwindow = [-1.25, -1.25, 1.25, 1.25]\nnear = 1.0\nfar = 10.0\n\
         [materials.white]\nka = [1.0, 1.0, 1.0]\nkd = [0.0, 0.0, 0.0]\n\
         [[objects]]\nmaterial = \"white\"\nmesh = {{ type = \"obj\", path = \"{}\" }}\n",
        obj.display()
    );
    let scene = parse(&text, &dir);
    let outline = [(2.0, 2.0), (1.0, 0.5), (0.0, 2.0), (0.0, 0.0), (2.0, 0.0)];
    let inside = |x: f64, y: f64| {
        let mut odd = false;
        for i in 0..5 {
            let ((ax, ay), (bx, by)) = (outline[i], outline[(i + 1) % 5]);
            if (ay > y) != (by > y) && x < ax + (y - ay) / (by - ay) * (bx - ax) {
                odd = !odd;
            }
        }
        odd
    };
    let mut g = gpu();
    for kind in ["cpu", "compute"] {
        let image = g
            .render_mesh(kind, &scene, Variant::Specialised)
            .frame
            .image;
        let mut drawn = 0;
        for (px, py, p) in image.enumerate_pixels() {
            // Pixel centre in the face's plane (y up).
            let x = -0.25 + (px as f64 + 0.5) / 16.0;
            let y = 2.25 - (py as f64 + 0.5) / 16.0;
            let want = inside(x, y);
            assert_eq!(
                p.0[0] == 255,
                want,
                "{kind}: pixel ({px}, {py}) at ({x}, {y})"
            );
            drawn += want as usize;
        }
        // 2.5 square units at 256 pixels each.
        assert_eq!(drawn, 640, "{kind}");
    }
}

fn trazo(args: &[&str]) -> (i32, String) {
    let device = std::env::var("TRAZO_DEVICE").unwrap_or_else(|_| "llvmpipe".into());
    let out = Command::new(env!("CARGO_BIN_EXE_trazo"))
        .args(args)
        .env("TRAZO_DEVICE", device)
        .output()
        .expect("run trazo");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn malformed_gltf_is_bad_input_naming_the_file_and_element() {
    let dir = temp_dir();
    let good = std::fs::read_to_string(assets().join("cubes.gltf")).unwrap();
    std::fs::copy(assets().join("cubes.bin"), dir.join("cubes.bin")).unwrap();
    let glb = std::fs::read(assets().join("cubes.glb")).unwrap();
    let cases: [(&str, Vec<u8>, &str); 5] = [
        (
            "truncated.gltf",
            good.as_bytes()[..good.len() / 2].to_vec(),
            "truncated.gltf: invalid JSON: EOF while parsing",
        ),
        (
            "bad-accessor.gltf",
            good.replacen("\"POSITION\": 0", "\"POSITION\": 9", 1).into(),
            "bad-accessor.gltf: meshes[0].primitives[0].attributes[\"POSITION\"]: index out of range",
        ),
        (
            "no-buffer.gltf",
            good.replace("\"cubes.bin\"", "\"gone.bin\"").into(),
            "no-buffer.gltf: buffers[0]: cannot read",
        ),
        (
            "short-buffer.gltf",
            good.replace("\"byteLength\": 648", "\"byteLength\": 6480").into(),
            "short-buffer.gltf: buffers[0]: holds 648 bytes, byteLength says 6480",
        ),
        (
            "truncated.glb",
            glb[..glb.len() - 100].to_vec(),
            "truncated.glb: GLB container:",
        ),
    ];
    for (file, bytes, want) in cases {
        std::fs::write(dir.join(file), bytes).unwrap();
        let scene = dir.join(format!("{file}.toml"));
        std::fs::write(
            &scene,
            format!(
                "width = 16\nheight = 16\n[camera]\ntype = \"look-at\"\nprojection = \"perspective\"\n\
                 eye = [0.0, 0.0, 5.0]\ncenter = [0.0, 0.0, 0.0]\nwindow = [-1.0, -1.0, 1.0, 1.0]\n\
                 near = 2.0\nfar = 10.0\n[[objects]]\nmesh = {{ type = \"gltf\", path = \"{file}\" }}\n"
            ),
        )
        .unwrap();
        let out = dir.join(format!("{file}.png"));
        let (code, err) = trazo(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--raster",
            "cpu",
        ]);
        assert_eq!(code, 2, "{file}: exit code; stderr: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{file}: expected one line, got: {err}");
        assert!(
            lines[0].contains(&format!("{file}.toml: objects[0].mesh: "))
                && lines[0].contains(want),
            "{file}: expected {want:?} in: {err}"
        );
    }
}
