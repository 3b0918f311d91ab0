//! Measures how far from a lighting discontinuity (in cosine units, as the
//! CPU oracle computes it) the pixels lie where a GPU path and the oracle
//! differ beyond the shading bound: the evidence behind
//! `explain::LIGHTING_MARGIN`. Renders each lit 3D example at `SCALE` times
//! its size on compute and graphics.
//!
//! `cargo run --release --example lighting_margin [SCALE]`

use std::path::Path;

use trazo::compare::SHADING_BOUND;
use trazo::geom::stage;
use trazo::raster::cpu::explain::{Oracle, LIGHTING_MARGIN};
use trazo::render::{Renderer, Variant};
use trazo::scene::file::Limits;
use trazo::scene::file3d;

fn main() {
    let scale: u32 = std::env::args()
        .nth(1)
        .map_or(4, |s| s.parse().expect("SCALE is a whole number"));
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut renderer = Renderer::new().expect("a Vulkan device");
    let limits = Limits {
        max_dimension: 16384,
    };
    let mut names: Vec<_> = std::fs::read_dir(&assets)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    let mut worst_explained: f64 = 0.0;
    for path in names {
        let text = std::fs::read_to_string(&path).unwrap();
        if !file3d::is_3d(&text) || text.contains("wireframe =") || text.contains("viewport =") {
            continue;
        }
        let mut text = text;
        for key in ["width", "height"] {
            let line = text
                .lines()
                .find(|l| l.starts_with(&format!("{key} = ")))
                .unwrap()
                .to_string();
            let n: u32 = line.split('=').nth(1).unwrap().trim().parse().unwrap();
            text = text.replace(&line, &format!("{key} = {}", n * scale));
        }
        let mut scene = file3d::parse(&text, "scaled.toml", &assets, &limits).unwrap();
        scene.background[3] = 0;
        let geometry = stage::run(&scene);
        let oracle = Oracle::new(&scene, &geometry.triangles);
        let cpu = trazo::render::cpu_mesh(&scene, Variant::Specialised)
            .frame
            .image;
        let name = path.file_stem().unwrap().to_string_lossy();
        // How much of the image the explanation could cover at all.
        let covered = (0..oracle.visibility.winner.len())
            .filter(|&i| oracle.visibility.covered(i))
            .count();
        let near = (0..oracle.visibility.winner.len())
            .filter(|&i| oracle.lighting_distance(i) <= LIGHTING_MARGIN)
            .count();
        println!("{name} x{scale}: {near} of {covered} covered pixels within {LIGHTING_MARGIN:e} of a discontinuity");
        for kind in ["compute", "graphics"] {
            let gpu = renderer
                .render_mesh(kind, &scene, Variant::Specialised)
                .unwrap()
                .frame
                .image;
            let mut distances = Vec::new();
            for (i, (p, q)) in gpu.pixels().zip(cpu.pixels()).enumerate() {
                let d = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap();
                if d > SHADING_BOUND && !oracle.tie(i) {
                    distances.push((oracle.lighting_distance(i), d));
                }
            }
            distances.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (dist, _) in &distances {
                if dist.is_finite() {
                    worst_explained = worst_explained.max(*dist);
                }
            }
            println!(
                "{name} x{scale} {}: {} pixels beyond {SHADING_BOUND}/255 off depth ties; (distance, diff): {:?}",
                kind,
                distances.len(),
                distances
            );
        }
    }
    println!("largest distance at such a pixel: {worst_explained:e}");
    assert_eq!(renderer.gpu().validation_messages(), 0);
}
