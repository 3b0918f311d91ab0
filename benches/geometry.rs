//! The geometry stage of a ~1M-triangle sphere (999 000 triangles, 1024x768,
//! camera culling, partly off-screen so it clips): the CPU stage on one
//! rayon thread and on the default pool, and the GPU stage (f64 and f32)
//! by timestamp queries. Prints medians of RUNS runs after one warm-up,
//! and the f32 knob's report. See benches/README.md.

use std::time::Instant;

use trazo::geom::stage;
use trazo::gpu::commands::{Submitter, Timer};
use trazo::gpu::shader::ShaderCompiler;
use trazo::gpu::Gpu;
use trazo::raster::geometry::{run_and_read, snap_moves, GpuGeometry, Precision};
use trazo::scene::file::Limits;
use trazo::scene::file3d;

const RUNS: usize = 7;

const SCENE: &str = r#"
width = 1024
height = 768
shading = "phong"

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.4, 2.2]
center = [0.6, 0.0, 0.0]
window = [-1.0, -0.75, 1.0, 0.75]
near = 1.25
far = 30.0

[[lights]]
type = "directional"
direction = [-1.0, -1.0, -1.0]
intensity = [1.0, 1.0, 1.0]

[materials.m]
kd = [0.7, 0.5, 0.3]

[[objects]]
material = "m"
mesh = { type = "sphere", radius = 1.0, segments = 1000, rings = 500 }
"#;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo test --benches` asks for the list
    }
    let limits = Limits {
        max_dimension: 4096,
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let scene = file3d::parse(SCENE, "sphere.toml", &dir, &limits).expect("scene");
    let cpu_ms = |threads: Option<usize>| {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            b = b.num_threads(n);
        }
        let pool = b.build().expect("pool");
        let mut times = Vec::new();
        let mut stats = None;
        for run in 0..=RUNS {
            let t = Instant::now();
            let g = pool.install(|| stage::run(&scene));
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if run > 0 {
                times.push(ms);
            }
            stats = Some(g.stats);
        }
        (
            median(times),
            stats.expect("ran"),
            pool.current_num_threads(),
        )
    };
    let (one, stats, _) = cpu_ms(Some(1));
    let (many, _, threads) = cpu_ms(None);
    println!("scene: {stats:?}");
    println!("cpu stage, 1 thread:        {one:8.1} ms (median of {RUNS})");
    println!(
        "cpu stage, {threads} threads:       {many:8.1} ms ({:.2}x of 1 thread)",
        many / one
    );

    let gpu = Gpu::new().expect("gpu");
    let mut compiler = ShaderCompiler::new().expect("shaderc");
    let mut submitter = Submitter::new(&gpu).expect("submitter");
    let mut timer = Timer::new(&gpu, 8).expect("timer");
    let mut outputs = Vec::new();
    for precision in [Precision::F64, Precision::F32] {
        let stage = GpuGeometry::new(&gpu, &mut compiler, precision).expect("stage");
        let mut times = Vec::new();
        let mut passes_by_run = Vec::new();
        let mut prepare = Vec::new();
        let mut last = None;
        for run in 0..=RUNS {
            let t = Instant::now();
            let buffers = stage.prepare(&gpu, &scene, None).expect("prepare");
            let prep_ms = t.elapsed().as_secs_f64() * 1e3;
            buffers.destroy(&gpu);
            let (out, passes) =
                run_and_read(&gpu, &stage, &mut submitter, &mut timer, &scene).expect("run");
            if run > 0 {
                times.push(passes.iter().map(|p| p.ms).sum::<f64>());
                prepare.push(prep_ms);
                passes_by_run.push(passes);
            }
            last = Some(out);
        }
        let per_pass: Vec<String> = (0..passes_by_run[0].len())
            .map(|i| {
                let name = &passes_by_run[0][i].pass;
                let ms = median(passes_by_run.iter().map(|p| p[i].ms).collect());
                format!("{name} {ms:.1} ms")
            })
            .collect();
        let total = median(times);
        println!(
            "gpu stage {precision:?} ({}): {total:8.1} ms ({:.2}x of the 1-thread cpu stage; {}); packing + upload {:.1} ms",
            gpu.info.name,
            total / one,
            per_pass.join(", "),
            median(prepare)
        );
        outputs.push(last.expect("ran"));
        stage.destroy(&gpu);
    }
    let r = snap_moves(&outputs[0], &outputs[1]);
    println!(
        "f32 knob: {} of {} snapped vertices moved (at most {} / 256 px); {} of {} triangles changed their output count",
        r.moved, r.vertices, r.max_move, r.changed_triangles, stats.input
    );
    timer.destroy(&gpu);
    submitter.destroy(&gpu);
}
