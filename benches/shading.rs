//! What simulating only the needed effects saves: every 3D example scene
//! lit by its specialised shader variant and by the all-effects variant, on
//! both GPU paths, plus the three shading models on the default scene and
//! what textures cost on the textured example (each filter, and none). GPU
//! time comes from timestamp queries (criterion's `iter_custom` is fed GPU
//! time). See benches/README.md.

use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, BenchmarkId, Criterion};
use trazo::render::{Renderer, Variant};
use trazo::scene::file::Limits;
use trazo::scene::file3d;
use trazo::scene::space::{Scene3D, ShadingModel};

const RUNS: usize = 21;

/// The filled 3D examples, rendered at twice their size so shading, not
/// set-up, dominates.
fn examples(limits: &Limits) -> Vec<(String, Scene3D)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("assets/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for p in paths {
        let text = std::fs::read_to_string(&p).expect("read");
        if !file3d::is_3d(&text) {
            continue;
        }
        let mut s = file3d::load(&p, limits).expect("scene");
        if s.wireframe.is_some() {
            continue;
        }
        s.width *= 2;
        s.height *= 2;
        s.viewport.x *= 2.0;
        s.viewport.y *= 2.0;
        s.viewport.width *= 2.0;
        s.viewport.height *= 2.0;
        out.push((p.file_stem().unwrap().to_string_lossy().into_owned(), s));
    }
    out
}

/// GPU ms of a frame: the whole raster time and the lighting passes alone.
fn frame_ms(r: &mut Renderer, kind: &str, s: &Scene3D, v: Variant) -> (f64, f64) {
    let f = r.render_mesh(kind, s, v).expect("render").frame;
    let light: f64 = f
        .passes
        .iter()
        .filter(|p| matches!(p.pass.as_str(), "shade" | "light vertices" | "draw"))
        .map(|p| p.ms)
        .sum();
    (f.total_ms, light)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Medians of RUNS frames, specialised and all-effects round-robin so drift
/// hits both alike, and their ratio, all from this one run.
fn summary() {
    let mut r = Renderer::new().expect("a Vulkan device");
    let limits = Limits {
        max_dimension: r.gpu().info.max_image_dimension_2d,
    };
    println!(
        "device: {} ({})",
        r.gpu().info.name,
        r.gpu().info.driver_info
    );
    println!(
        "medians of {RUNS} frames by timestamp queries; 'lighting' is the shade and light-vertices passes (compute) or the draw (graphics)"
    );
    println!(
        "{:<16} {:<9} {:<44} {:>10} {:>10} {:>7} {:>16}",
        "scene", "path", "specialised variant", "spec ms", "all ms", "all/sp", "lighting all/sp"
    );
    for (name, s) in examples(&limits) {
        for kind in ["compute", "graphics"] {
            let mut t = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
            for run in 0..=RUNS {
                let a = frame_ms(&mut r, kind, &s, Variant::Specialised);
                let b = frame_ms(&mut r, kind, &s, Variant::AllEffects);
                if run > 0 {
                    t[0].push(a.0);
                    t[1].push(b.0);
                    t[2].push(a.1);
                    t[3].push(b.1);
                }
            }
            let [sp, all, sp_l, all_l] = t.map(median);
            println!(
                "{name:<16} {:<9} {:<44} {sp:>10.3} {all:>10.3} {:>7.2} {:>16.2}",
                kind,
                trazo::shade::Effects::of(&s).describe(),
                all / sp,
                all_l / sp_l
            );
        }
    }
    transparency_cost(&mut r, &limits);
    // What shadows cost: assets/shadows.toml with its maps cached (the
    // per-pixel lookups), against the same scene without shadows, and what
    // rendering its 8 map faces takes (when a light or caster moves).
    let (_, shadowed) = examples(&limits)
        .into_iter()
        .find(|(n, _)| n == "shadows")
        .expect("shadows scene");
    let mut plain = shadowed.clone();
    for l in &mut plain.lights {
        l.shadow = None;
    }
    println!("shadows on assets/shadows.toml (8 map faces):");
    for kind in ["compute", "graphics"] {
        let mut t = [Vec::new(), Vec::new(), Vec::new()];
        for run in 0..=RUNS {
            let a = frame_ms(&mut r, kind, &plain, Variant::Specialised).0;
            let b = frame_ms(&mut r, kind, &shadowed, Variant::Specialised).0;
            // A moved light: every map rendered again.
            let mut moved = shadowed.clone();
            if let trazo::scene::space::LightKind::Point { position } = &mut moved.lights[1].kind {
                position.x += 1e-3 * (run as f64 + 1.0);
            }
            for l in &mut moved.lights {
                if let Some(sh) = &mut l.shadow {
                    sh.map += 1 + (run as u32 % 2);
                }
            }
            let f = r
                .render_mesh(kind, &moved, Variant::Specialised)
                .expect("render")
                .frame;
            let maps: f64 = f
                .passes
                .iter()
                .filter(|p| p.pass == "shadow maps")
                .map(|p| p.ms)
                .sum();
            if run > 0 {
                t[0].push(a);
                t[1].push(b);
                t[2].push(maps);
            }
        }
        let [off, on, maps] = t.map(median);
        println!(
            "  {kind:<9} no shadows {off:.3} ms, shadows (maps cached) {on:.3} ms (x{:.2}), rendering the maps {maps:.3} ms",
            on / off
        );
    }
    // What the shading model costs (same scene, same lights).
    let (_, base) = examples(&limits)
        .into_iter()
        .find(|(n, _)| n == "default")
        .expect("default scene");
    println!("shading models on the default scene (ratios to flat):");
    for kind in ["compute", "graphics"] {
        let models = [
            ShadingModel::Flat,
            ShadingModel::Gouraud,
            ShadingModel::Phong,
        ];
        let mut t = vec![Vec::new(); 3];
        for run in 0..=RUNS {
            for (i, m) in models.iter().enumerate() {
                let mut s = base.clone();
                s.shading = *m;
                let ms = frame_ms(&mut r, kind, &s, Variant::Specialised).0;
                if run > 0 {
                    t[i].push(ms);
                }
            }
        }
        let med: Vec<f64> = t.into_iter().map(median).collect();
        println!(
            "  {:<9} flat {:.3} ms, gouraud {:.3} ms (x{:.2}), phong {:.3} ms (x{:.2})",
            kind,
            med[0],
            med[1],
            med[1] / med[0],
            med[2],
            med[2] / med[0]
        );
    }
    texture_costs(&mut r, &limits);
}

/// What textures cost: the textured example as it is, with each filter
/// setting on all its textured materials, and with the textures taken out
/// (what leaving the effect out saves), on both paths.
fn texture_costs(r: &mut Renderer, limits: &Limits) {
    use trazo::scene::texture::Filter;
    let Some((_, base)) = examples(limits).into_iter().find(|(n, _)| n == "textured") else {
        return;
    };
    let with = |filter: Option<(Filter, bool)>| {
        let mut s = base.clone();
        for m in &mut s.materials {
            m.texture = match (m.texture, filter) {
                (Some(t), Some((filter, mipmaps))) => {
                    Some(trazo::scene::texture::MaterialTexture {
                        filter,
                        mipmaps,
                        ..t
                    })
                }
                _ => None,
            };
        }
        s
    };
    let cases = [
        ("no textures", with(None)),
        ("nearest", with(Some((Filter::Nearest, false)))),
        ("bilinear", with(Some((Filter::Bilinear, false)))),
        ("trilinear", with(Some((Filter::Bilinear, true)))),
    ];
    println!("textures on the textured example (ratios to no textures; 'lighting' as above):");
    for kind in ["compute", "graphics"] {
        let mut t = vec![Vec::new(); cases.len()];
        let mut l = vec![Vec::new(); cases.len()];
        for run in 0..=RUNS {
            for (i, (_, s)) in cases.iter().enumerate() {
                let (ms, light) = frame_ms(r, kind, s, Variant::Specialised);
                if run > 0 {
                    t[i].push(ms);
                    l[i].push(light);
                }
            }
        }
        let med: Vec<f64> = t.into_iter().map(median).collect();
        let light: Vec<f64> = l.into_iter().map(median).collect();
        let parts: Vec<String> = cases
            .iter()
            .enumerate()
            .map(|(i, (n, _))| {
                format!(
                    "{n} {:.3} ms (x{:.2}, lighting x{:.2})",
                    med[i],
                    med[i] / med[0],
                    light[i] / light[0]
                )
            })
            .collect();
        println!("  {kind:<9} {}", parts.join(", "));
    }
}

/// What transparency costs: the transparent example as it is, and with
/// every material made opaque (the same triangles, no layer passes).
fn transparency_cost(r: &mut Renderer, limits: &Limits) {
    let Some((_, s)) = examples(limits)
        .into_iter()
        .find(|(n, _)| n == "transparency")
    else {
        return;
    };
    let mut opaque = s.clone();
    for m in &mut opaque.materials {
        m.transmission = None;
    }
    println!(
        "transparency (assets/transparency.toml at 2x, bound {} layers): with its layers, and every material opaque",
        s.transparency_layers
    );
    for kind in ["compute", "graphics"] {
        let mut t = [Vec::new(), Vec::new(), Vec::new()];
        for run in 0..=RUNS {
            let f = r
                .render_mesh(kind, &s, Variant::Specialised)
                .expect("render")
                .frame;
            let layers: f64 = f
                .passes
                .iter()
                .filter(|p| p.pass.contains("layers"))
                .map(|p| p.ms)
                .sum();
            let o = frame_ms(r, kind, &opaque, Variant::Specialised).0;
            if run > 0 {
                t[0].push(f.total_ms);
                t[1].push(layers);
                t[2].push(o);
            }
        }
        let [with, layers, without] = t.map(median);
        println!(
            "  {kind:<9} transparent {with:.3} ms (layer passes {layers:.3} ms), opaque {without:.3} ms: x{:.2}",
            with / without
        );
    }
}

fn benches(c: &mut Criterion) {
    let mut r = Renderer::new().expect("a Vulkan device");
    let limits = Limits {
        max_dimension: r.gpu().info.max_image_dimension_2d,
    };
    for (name, s) in examples(&limits) {
        let mut g = c.benchmark_group(format!("shading-{name}"));
        for kind in ["compute", "graphics"] {
            for (label, v) in [
                ("specialised", Variant::Specialised),
                ("all-effects", Variant::AllEffects),
            ] {
                g.bench_function(BenchmarkId::new(kind, label), |b| {
                    b.iter_custom(|n| {
                        (0..n)
                            .map(|_| Duration::from_secs_f64(frame_ms(&mut r, kind, &s, v).0 / 1e3))
                            .sum()
                    })
                });
            }
        }
        g.finish();
    }
}

criterion_group! {
    name = shading;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
    targets = benches
}

fn main() {
    summary();
    shading();
    Criterion::default().configure_from_args().final_summary();
}
