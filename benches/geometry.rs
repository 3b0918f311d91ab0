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

const RUNS: usize = 11;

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

struct Gpus {
    gpu: Gpu,
    submitter: Submitter,
    timer: Timer,
    stages: Vec<GpuGeometry>,
}

fn main() {
    if !std::env::args().any(|a| a == "--bench") {
        // `cargo test --benches` runs this without `--bench`: the million
        // triangles are for `cargo bench` only.
        return;
    }
    let limits = Limits {
        max_dimension: 4096,
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let scene = file3d::parse(SCENE, "sphere.toml", &dir, &limits).expect("scene");
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let all = rayon::ThreadPoolBuilder::new().build().expect("pool");
    let gpu = Gpu::new().expect("gpu");
    let mut compiler = ShaderCompiler::new().expect("shaderc");
    let mut g = Gpus {
        submitter: Submitter::new(&gpu).expect("submitter"),
        timer: Timer::new(&gpu, 8).expect("timer"),
        stages: [Precision::F64, Precision::F32]
            .map(|p| GpuGeometry::new(&gpu, &mut compiler, p).expect("stage"))
            .into(),
        gpu,
    };
    // Runs interleaved, so that a busy machine slows every variant alike:
    // cpu on 1 thread, cpu on the pool, gpu f64, gpu f32.
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); 4];
    let mut passes: Vec<Vec<Vec<(String, f64)>>> = vec![Vec::new(); 2];
    let mut outputs = Vec::new();
    let mut stats = None;
    for run in 0..=RUNS {
        let mut ms = Vec::new();
        for pool in [&one, &all] {
            let t = Instant::now();
            let geometry = pool.install(|| stage::run(&scene));
            ms.push(t.elapsed().as_secs_f64() * 1e3);
            stats = Some(geometry.stats);
        }
        outputs.clear();
        for (k, stage) in g.stages.iter().enumerate() {
            let (out, p) = run_and_read(&g.gpu, stage, &mut g.submitter, &mut g.timer, &scene)
                .expect("gpu stage");
            ms.push(p.iter().map(|p| p.ms).sum());
            if run > 0 {
                passes[k].push(p.into_iter().map(|p| (p.pass, p.ms)).collect());
            }
            outputs.push(out);
        }
        if run > 0 {
            for (t, m) in times.iter_mut().zip(ms) {
                t.push(m);
            }
        }
    }
    let stats = stats.expect("ran");
    let med: Vec<f64> = times.iter().map(|t| median(t.clone())).collect();
    let ratio = |k: usize| median(times[k].iter().zip(&times[0]).map(|(a, b)| a / b).collect());
    println!("scene: {stats:?}");
    println!("medians of {RUNS} interleaved runs after a warm-up; ratios are medians of per-run ratios to the 1-thread CPU stage");
    println!("cpu stage, 1 thread:   {:8.1} ms", med[0]);
    println!(
        "cpu stage, {} threads:  {:8.1} ms  ({:.2}x)",
        all.current_num_threads(),
        med[1],
        ratio(1)
    );
    for (k, name) in ["f64", "f32"].iter().enumerate() {
        let per_pass: Vec<String> = (0..passes[k][0].len())
            .map(|i| {
                let ms = median(passes[k].iter().map(|p| p[i].1).collect());
                format!("{} {ms:.1} ms", passes[k][0][i].0)
            })
            .collect();
        println!(
            "gpu stage {name} ({}): {:8.1} ms  ({:.2}x; {})",
            g.gpu.info.name,
            med[2 + k],
            ratio(2 + k),
            per_pass.join(", ")
        );
    }
    let r = snap_moves(&outputs[0], &outputs[1]);
    println!(
        "f32 knob: {} of {} snapped vertices moved (at most {} / 256 px); {} of {} triangles changed their output count",
        r.moved, r.vertices, r.max_move, r.changed_triangles, stats.input
    );
    let t = Instant::now();
    let buffers = g.stages[0].prepare(&g.gpu, &scene, None).expect("prepare");
    println!(
        "packing + upload of the f64 inputs (host, once per scene): {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    buffers.destroy(&g.gpu);
    for s in g.stages {
        s.destroy(&g.gpu);
    }
    g.timer.destroy(&g.gpu);
    g.submitter.destroy(&g.gpu);
}
