//! `trazo bench partitions`: what each spatial partition costs and buys for
//! first-hit ray queries on the GPU, per mesh size.
//!
//! The meshes are one generated surface (a wavy vase by revolution, see
//! [`large_mesh`]) at 1k to 1M triangles. Every structure is built on the
//! host (build time: median wall clock), flattened (memory: the bytes of its
//! arrays, triangles not counted) and traversed on the GPU by
//! `raster::partitions` (rays per second: median GPU timestamps of resident
//! data). The rays are the primary rays of a fixed camera over the mesh plus
//! as many random rays, fewer at the biggest size so the run stays
//! affordable on a CPU driver (rays per second stay comparable); brute
//! force, whose cost grows with rays times triangles, casts an evenly
//! spaced subset of them within a test budget, on which every structure's
//! hits are checked against it (`mismatches`, 0 when right).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use glam::{DVec2, DVec3};
use plotters::style::RGBColor;
use rand::{Rng, SeedableRng};

use super::chart::{log_lines, LogChart};
use super::median;
use super::report::{write_error, ReportError};
use crate::gpu::{Gpu, GpuError, GpuResult};
use crate::raster::partitions::PartitionCaster;
use crate::ray::partition::{Flat, Grid, KdTree, Split, Triangles};
use crate::ray::Ray;
use crate::scene::mesh::{self, Mesh};

/// The structures, in report order ("brute" has none).
pub const STRUCTURES: [&str; 5] = ["brute", "grid", "octree", "kd-sah", "kd-median"];
/// The grid's mean triangles per cell.
pub const GRID_PER_CELL: f64 = 2.0;
/// Rays are cast to `t < T_MAX` (they span the scene at t = 1).
const T_MAX: f64 = 1e30;

/// One mesh size of a plan.
#[derive(Clone, Debug)]
pub struct Size {
    /// Triangles, about.
    pub triangles: usize,
    /// The camera's rays are side x side; as many random rays again.
    pub side: u32,
    /// Timed casts per structure (after one warm-up); the median is kept.
    pub runs: usize,
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct Plan {
    pub sizes: Vec<Size>,
    /// Brute force casts at most this many ray-triangle tests per run (and
    /// at least 16 rays).
    pub brute_tests: u64,
}

impl Plan {
    /// 1k to 1M triangles: 18 432 rays a structure up to 100k, 8 192 and 3
    /// timed casts at 1M (a cast there takes seconds on lavapipe).
    pub fn standard() -> Plan {
        let size = |triangles, side, runs| Size {
            triangles,
            side,
            runs,
        };
        Plan {
            sizes: vec![
                size(1_000, 96, 5),
                size(10_000, 96, 5),
                size(100_000, 96, 5),
                size(1_000_000, 64, 3),
            ],
            brute_tests: 20_000_000,
        }
    }

    pub fn quick() -> Plan {
        Plan {
            sizes: [1_000, 10_000, 100_000]
                .map(|triangles| Size {
                    triangles,
                    side: 48,
                    runs: 3,
                })
                .to_vec(),
            brute_tests: 10_000_000,
        }
    }

    /// Every size's timed casts (`--runs`).
    pub fn set_runs(&mut self, runs: usize) {
        for s in &mut self.sizes {
            s.runs = runs;
        }
    }
}

/// One structure on one mesh.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Row {
    pub device: String,
    pub structure: String,
    pub triangles: usize,
    /// Host build, median wall clock (0 for brute force).
    pub build_ms: f64,
    /// Bytes of the flattened structure (cells or nodes and index lists).
    pub bytes: usize,
    pub rays: usize,
    /// Median GPU time of one cast of `rays`.
    pub gpu_ms: f64,
    pub rays_per_s: f64,
    /// Means over the rays, from the traversal's counters.
    pub steps_per_ray: f64,
    pub tests_per_ray: f64,
    /// Rays that hit the mesh.
    pub hit_fraction: f64,
    /// Rays of brute force's subset where this structure's first hit (t
    /// bits or index) differs from brute force's on the GPU.
    pub mismatches: usize,
    /// Why the structure was not traversed (empty when it was): a device
    /// limit, such as an array past one storage-buffer binding.
    pub note: String,
    /// The host's 1-minute load average when the row was measured (0 where
    /// the system does not say): other work on a CPU driver's cores slows
    /// every figure.
    pub load: f64,
}

impl Row {
    /// A structure built but not traversed, and why (`note`, after "not
    /// traversed: "); build time, bytes and load 0 until set.
    pub fn not_traversed(device: &str, structure: &str, triangles: usize, why: String) -> Row {
        Row {
            device: device.to_string(),
            structure: structure.to_string(),
            triangles,
            build_ms: 0.0,
            bytes: 0,
            rays: 0,
            gpu_ms: 0.0,
            rays_per_s: 0.0,
            steps_per_ray: 0.0,
            tests_per_ray: 0.0,
            hit_fraction: 0.0,
            mismatches: 0,
            note: format!("not traversed: {why}"),
            load: 0.0,
        }
    }
}

/// The host's 1-minute load average (Linux), or 0.
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0.0)
}

/// The host's CPU model and core count, for the report (Linux; "unknown
/// CPU" elsewhere).
pub fn host_cpu() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{model}, {cores} cores available")
}

/// A wavy vase by revolution with about `triangles` triangles: a profile of
/// `p` points revolved by `s` segments gives 2 s (p - 2) + 2 s triangles
/// (the caps are fans).
pub fn large_mesh(triangles: usize) -> Result<Mesh, mesh::MeshError> {
    let t = triangles.max(64) as f64;
    let segments = (t / 2.0).sqrt().round().clamp(8.0, 4096.0) as u32;
    let rows = ((t / (2.0 * f64::from(segments))).round() as usize).max(3);
    let mut profile = vec![DVec2::new(0.0, 0.0)];
    for k in 0..rows - 1 {
        let y = 2.0 * k as f64 / (rows - 2) as f64;
        let r = 0.55 + 0.18 * (3.1 * y).sin() + 0.04 * (17.0 * y).sin();
        profile.push(DVec2::new(r, y));
    }
    profile.push(DVec2::new(0.0, 2.0));
    mesh::revolution(&profile, segments)
}

/// `mesh`'s triangles as the partitions take them.
pub fn triangles_of(m: &Mesh) -> Triangles {
    Triangles {
        v: m.triangles
            .iter()
            .map(|t| t.positions.map(|i| m.positions[i as usize]))
            .collect(),
    }
}

/// Primary rays of a pinhole camera looking at the mesh's box from a fixed
/// corner, `side` x `side`, then as many random rays (origins around the
/// box, aimed into it).
pub fn bench_rays(tris: &Triangles, side: u32, seed: u64) -> Vec<Ray> {
    let (lo, hi) = tris
        .v
        .iter()
        .flatten()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), &p| {
            (a.min(p), b.max(p))
        });
    let centre = 0.5 * (lo + hi);
    let radius = 0.5 * (hi - lo).length().max(1e-9);
    let eye = centre + DVec3::new(1.2, 0.7, 2.0).normalize() * 3.0 * radius;
    let forward = (centre - eye).normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let up = right.cross(forward);
    let half = 0.4;
    let mut rays = Vec::new();
    for j in 0..side {
        for i in 0..side {
            let u = ((f64::from(i) + 0.5) / f64::from(side) * 2.0 - 1.0) * half;
            let v = (1.0 - (f64::from(j) + 0.5) / f64::from(side) * 2.0) * half;
            rays.push(Ray {
                origin: eye,
                dir: (forward + right * u + up * v) * 4.0 * radius,
            });
        }
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let around = |rng: &mut rand_pcg::Pcg64, grow: f64| {
        let s = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        centre + s * (0.5 * (hi - lo) * grow)
    };
    for _ in 0..side * side {
        let origin = around(&mut rng, 3.0);
        let target = around(&mut rng, 1.0);
        rays.push(Ray {
            origin,
            dir: target - origin,
        });
    }
    rays
}

fn build(tris: &Triangles, structure: &str) -> Option<Flat> {
    match structure {
        "grid" => Some(Grid::build(tris, GRID_PER_CELL).flatten()),
        "octree" => Some(KdTree::build(tris, Split::Octree).flatten()),
        "kd-sah" => Some(KdTree::build(tris, Split::Sah).flatten()),
        "kd-median" => Some(KdTree::build(tris, Split::Median).flatten()),
        _ => None,
    }
}

/// Runs the plan; `progress(done, total, what)` after each row.
pub fn run(
    gpu: &Gpu,
    plan: &Plan,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> GpuResult<Vec<Row>> {
    let device = format!("{} ({})", gpu.info.name, gpu.info.driver_info);
    let total = plan.sizes.len() * STRUCTURES.len();
    let mut rows = Vec::new();
    for size in &plan.sizes {
        let m = large_mesh(size.triangles).map_err(|e| GpuError::Limit(e.to_string()))?;
        let tris = triangles_of(&m);
        let n = tris.v.len();
        let rays = bench_rays(&tris, size.side, 11);
        // Brute force's subset: evenly spaced, within the test budget.
        let keep = ((plan.brute_tests / n.max(1) as u64) as usize).clamp(16, rays.len());
        let stride = rays.len().div_ceil(keep);
        let subset: Vec<Ray> = rays.iter().step_by(stride).copied().collect();
        let mut caster = PartitionCaster::new(gpu, &tris)?;
        let result = (|| -> GpuResult<()> {
            // Brute force's first cast: the truth, and its warm-up.
            progress(rows.len(), total, &format!("brute, {n} triangles"));
            let truth = caster.cast(gpu, &subset, T_MAX)?.hits;
            for name in STRUCTURES {
                progress(rows.len(), total, &format!("{name}, {n} triangles"));
                let load = load_average();
                let builds = if n > 200_000 { 1 } else { 3 };
                let mut times = Vec::new();
                let mut flat = None;
                for _ in 0..builds {
                    let start = Instant::now();
                    flat = build(&tris, name);
                    times.push(start.elapsed().as_secs_f64() * 1e3);
                }
                let build_ms = if flat.is_some() {
                    median(&mut times)
                } else {
                    0.0
                };
                let bytes = flat.as_ref().map_or(0, Flat::bytes);
                match caster.load(gpu, flat.as_ref()) {
                    Err(e @ GpuError::Limit(_)) => {
                        let mut row = Row::not_traversed(&device, name, n, format!("{e}"));
                        (row.build_ms, row.bytes, row.load) = (build_ms, bytes, load);
                        rows.push(row);
                        continue;
                    }
                    other => other?,
                }
                // A structure casts every ray (the subset is every
                // stride-th), brute force the subset (its truth cast was
                // the warm-up).
                let (these, step) = if flat.is_some() {
                    (&rays, stride)
                } else {
                    (&subset, 1)
                };
                let warm_up = usize::from(flat.is_some());
                let mut ms = Vec::new();
                let mut last = None;
                for _ in 0..size.runs.max(1) + warm_up {
                    let c = caster.cast(gpu, these, T_MAX)?;
                    ms.push(c.gpu_ms);
                    last = Some(c);
                }
                ms.drain(..warm_up);
                let c = last.expect("at least one run");
                let mismatches = c
                    .hits
                    .iter()
                    .step_by(step)
                    .zip(&truth)
                    .filter(|(a, b)| {
                        a.map(|(t, i)| (t.to_bits(), i)) != b.map(|(t, i)| (t.to_bits(), i))
                    })
                    .count();
                let gpu_ms = median(&mut ms);
                let count = these.len().max(1) as f64;
                rows.push(Row {
                    device: device.clone(),
                    structure: name.to_string(),
                    triangles: n,
                    build_ms,
                    bytes,
                    rays: these.len(),
                    gpu_ms,
                    rays_per_s: these.len() as f64 / (gpu_ms / 1e3),
                    steps_per_ray: c.work.iter().map(|w| w.steps as f64).sum::<f64>() / count,
                    tests_per_ray: c.work.iter().map(|w| w.tests as f64).sum::<f64>() / count,
                    hit_fraction: c.hits.iter().filter(|h| h.is_some()).count() as f64 / count,
                    mismatches,
                    note: String::new(),
                    load,
                });
            }
            Ok(())
        })();
        caster.destroy(gpu);
        result?;
    }
    progress(total, total, "done");
    Ok(rows)
}

/// The table: one row per (size, structure), after the device, the host
/// (`host`: its CPU) and the load the run shared it with.
pub fn markdown(rows: &[Row], host: &str) -> String {
    let mut s = String::new();
    let mut notes = Vec::new();
    if let Some(r) = rows.first() {
        let _ = writeln!(s, "Device: {}\n", r.device);
        let (lo, hi) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
            (a.min(r.load), b.max(r.load))
        });
        let _ = writeln!(
            s,
            "Host: {host}; 1-minute load average {lo:.1} to {hi:.1} during the run.\n"
        );
        s.push_str(
            "`rays` is what each structure casts at that size (half the primary rays of a fixed camera, \
             half random rays); rays/s stay comparable across sizes. Brute force casts an evenly spaced \
             subset within a budget of ray-triangle tests (its `rays`), and each structure's first hits \
             on that subset must equal brute force's bit for bit (`mismatches`).\n\n",
        );
    }
    s.push_str("| triangles | structure | build (ms) | memory (bytes) | rays | rays/s | steps/ray | tests/ray | hit | mismatches |\n");
    s.push_str("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        if !r.note.is_empty() {
            let _ = writeln!(
                s,
                "| {} | {} | {:.1} | {} | - | - | - | - | - | - |",
                r.triangles, r.structure, r.build_ms, r.bytes
            );
            notes.push(format!(
                "{} at {} triangles: {}",
                r.structure, r.triangles, r.note
            ));
            continue;
        }
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {} | {} | {:.3e} | {:.1} | {:.1} | {:.2} | {} |",
            r.triangles,
            r.structure,
            r.build_ms,
            r.bytes,
            r.rays,
            r.rays_per_s,
            r.steps_per_ray,
            r.tests_per_ray,
            r.hit_fraction,
            r.mismatches
        );
    }
    if !notes.is_empty() {
        s.push('\n');
        for n in notes {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}

const PALETTE: [RGBColor; 5] = [
    RGBColor(0x44, 0x44, 0x44),
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
];

/// Rays per second against triangles, log-log, one curve per structure.
pub fn plot_svg(path: &Path, rows: &[Row]) -> Result<(), ReportError> {
    let these: Vec<&Row> = rows.iter().filter(|r| r.rays_per_s > 0.0).collect();
    let Some(first) = these.first() else {
        return Ok(());
    };
    let series: Vec<(String, Vec<(f64, f64)>)> = STRUCTURES
        .iter()
        .map(|name| {
            let points = these
                .iter()
                .filter(|r| r.structure == *name)
                .map(|r| (r.triangles as f64, r.rays_per_s))
                .collect();
            (name.to_string(), points)
        })
        .collect();
    let chart = LogChart {
        caption: format!(
            "first-hit rays per second vs triangles ({}, gpu timestamps)",
            first.device
        ),
        x_desc: "triangles",
        y_desc: "rays per second (median)",
        y_margin: 2.0,
        palette: &PALETTE,
        extent: None,
    };
    log_lines(path, &chart, &series)
}

/// Writes `partitions.csv`, `partitions.md` and `partitions.svg` into `dir`
/// (made if missing); returns the Markdown. `host` names the CPU.
pub fn write_all(dir: &Path, rows: &[Row], host: &str) -> Result<String, ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e))?;
    let csv_path = dir.join("partitions.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(|e| write_error(&csv_path, e))?;
    for r in rows {
        w.serialize(r).map_err(|e| write_error(&csv_path, e))?;
    }
    w.flush().map_err(|e| write_error(&csv_path, e))?;
    let md = markdown(rows, host);
    let md_path = dir.join("partitions.md");
    std::fs::write(&md_path, &md).map_err(|e| write_error(&md_path, e))?;
    plot_svg(&dir.join("partitions.svg"), rows)?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_large_mesh_has_about_the_triangles_asked_for() {
        for n in [1_000, 10_000, 100_000] {
            let got = large_mesh(n).unwrap().triangles.len();
            assert!(got.abs_diff(n) * 10 < n, "{got} for {n}");
        }
    }

    #[test]
    fn a_structure_not_traversed_is_a_row_with_its_reason() {
        let mut row = Row::not_traversed("d", "kd-median", 10, "too big".into());
        (row.build_ms, row.bytes, row.load) = (1.0, 99, 1.0);
        let md = markdown(&[row], "a CPU");
        assert!(
            md.contains("Host: a CPU; 1-minute load average 1.0 to 1.0"),
            "{md}"
        );
        assert!(md.contains("| 10 | kd-median | 1.0 | 99 | - |"), "{md}");
        assert!(
            md.contains("- kd-median at 10 triangles: not traversed: too big"),
            "{md}"
        );
    }
}
