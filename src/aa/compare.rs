//! Comparing strategies under one anti-aliasing method.
//!
//! Sampling methods draw the same sample scenes on every strategy and
//! filter them identically, so 2D images must agree byte for byte. 3D
//! samples agree in coverage but are lit in f32 or f64 by different
//! arithmetic, so a 3D pair is held to identical alpha (coverage, on a
//! transparent background) and its colour differences are reported.

use super::render::{refuses, AaFrame};
use super::Antialias;
use crate::compare::{cannot_draw, Skipped};
use crate::gpu::GpuResult;
use crate::raster::strategy::Runs;
use crate::render::{Renderer, Variant};
use crate::scene::load::AnyScene;

/// One pair of strategies under one method.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AaPair {
    pub a: String,
    pub b: String,
    /// Pixels whose RGBA differ at all.
    pub differing_pixels: usize,
    /// Pixels whose alpha differs (coverage).
    pub coverage_differs: usize,
    pub max_difference: u8,
}

/// Every strategy that can draw the method, compared pairwise.
pub struct AaComparison {
    pub antialias: String,
    pub frames: Vec<(String, AaFrame)>,
    pub pairs: Vec<AaPair>,
    pub skipped: Vec<Skipped>,
    /// 2D: pairs must be identical; 3D: identical coverage.
    pub flat: bool,
}

impl AaComparison {
    pub fn ok(&self) -> bool {
        self.pairs.iter().all(|p| {
            if self.flat {
                p.differing_pixels == 0
            } else {
                p.coverage_differs == 0
            }
        })
    }

    pub fn frame(&self, name: &str) -> Option<&AaFrame> {
        self.frames.iter().find(|(n, _)| n == name).map(|(_, f)| f)
    }
}

/// Renders `scene` anti-aliased by `aa` on every registered strategy that
/// can, and compares every pair.
pub fn compare(
    renderer: &mut Renderer,
    scene: &AnyScene,
    aa: &Antialias,
) -> GpuResult<AaComparison> {
    let mut frames = Vec::new();
    let mut skipped = Vec::new();
    for info in renderer.strategies() {
        if let Some(reason) = refuses(&info, aa) {
            skipped.push(Skipped {
                strategy: info.name,
                reason,
            });
            continue;
        }
        let draw = |r: &mut Renderer| match scene {
            AnyScene::Flat(s) => r.render_aa(info.name, s, None, aa),
            AnyScene::Space(s) => r.render_mesh_aa(info.name, s, Variant::Specialised, aa),
        };
        // Device strategies draw once to warm up (pipelines made, shaders
        // compiled at the sample targets' sizes); the second is timed.
        let drawn = match info.runs {
            Runs::Device => draw(renderer).and_then(|_| draw(renderer)),
            Runs::Oracle => draw(renderer),
        };
        match drawn {
            Ok(f) => frames.push((info.name.to_string(), f)),
            Err(e) => match cannot_draw(&e) {
                Some(reason) => skipped.push(Skipped {
                    strategy: info.name,
                    reason,
                }),
                None => return Err(e),
            },
        }
    }
    let mut pairs = Vec::new();
    for i in 0..frames.len() {
        for j in i + 1..frames.len() {
            let (a, b) = (&frames[i].1.image, &frames[j].1.image);
            let (mut differing, mut coverage, mut max) = (0, 0, 0u8);
            for (p, q) in a.pixels().zip(b.pixels()) {
                if p != q {
                    differing += 1;
                }
                if p.0[3] != q.0[3] {
                    coverage += 1;
                }
                for c in 0..4 {
                    max = max.max(p.0[c].abs_diff(q.0[c]));
                }
            }
            pairs.push(AaPair {
                a: frames[i].0.clone(),
                b: frames[j].0.clone(),
                differing_pixels: differing,
                coverage_differs: coverage,
                max_difference: max,
            });
        }
    }
    Ok(AaComparison {
        antialias: aa.to_string(),
        frames,
        pairs,
        skipped,
        flat: matches!(scene, AnyScene::Flat(_)),
    })
}
