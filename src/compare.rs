//! Pixel comparison shared by `trazo compare` and the tests: exact pixel
//! sets for 2D scenes, and for 3D scenes identical coverage plus colour
//! bounds that are explained by depth ties (found by the CPU oracle).

use std::path::Path;

use image::{Rgba, RgbaImage};

use crate::geom::stage;
use crate::gpu::GpuResult;
use crate::raster::cpu::mesh::visibility;
use crate::raster::RasterKind;
use crate::render::{MeshFrame, Renderer, Variant};
use crate::scene::space::Scene3D;

/// Coordinates of every pixel where `a` and `b` differ (sizes must match).
pub fn differing_pixels(a: &RgbaImage, b: &RgbaImage) -> Vec<(u32, u32)> {
    assert_eq!(
        a.dimensions(),
        b.dimensions(),
        "compared images differ in size"
    );
    a.enumerate_pixels()
        .filter(|(x, y, p)| b.get_pixel(*x, *y) != *p)
        .map(|(x, y, _)| (x, y))
        .collect()
}

/// Black where equal, red where different (green where only `b` is non-black
/// background-wise is not guessed at: a diff is a diff).
pub fn diff_image(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    RgbaImage::from_fn(a.width(), a.height(), |x, y| {
        if a.get_pixel(x, y) == b.get_pixel(x, y) {
            let p = a.get_pixel(x, y);
            Rgba([p[0] / 4, p[1] / 4, p[2] / 4, 255])
        } else {
            Rgba([255, 0, 0, 255])
        }
    })
}

/// Writes `<stem>-<a_name>-actual.png`, `<stem>-<b_name>-actual.png` and
/// `<stem>-diff.png` into `dir`.
pub fn write_failure_images(
    dir: &Path,
    stem: &str,
    (a_name, a): (&str, &RgbaImage),
    (b_name, b): (&str, &RgbaImage),
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let save =
        |img: &RgbaImage, name: String| img.save(dir.join(name)).map_err(std::io::Error::other);
    save(a, format!("{stem}-{a_name}-actual.png"))?;
    save(b, format!("{stem}-{b_name}-actual.png"))?;
    save(&diff_image(a, b), format!("{stem}-diff.png"))
}

/// Largest per-channel difference the two GPU paths' shading may show away
/// from depth ties (the bound; lavapipe measured below it).
pub const SHADING_BOUND: u8 = 2;
/// Largest share of pixels that may differ by more than [`SHADING_BOUND`]
/// (and each of those must be a depth tie).
pub const MAX_TIE_SHARE: f64 = 0.001;

/// How two renders of one 3D scene differ. Coverage is read from alpha:
/// compare renders with a transparent background (alpha 0), and covered
/// pixels always have alpha 255.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct MeshFigures {
    pub pixels: usize,
    /// Pixels covered in one image and not in the other.
    pub coverage_mismatch: usize,
    /// Covered pixels whose colour differs at all.
    pub differing: usize,
    /// Largest per-channel difference.
    pub max_channel_diff: u8,
    /// Pixels differing by more than SHADING_BOUND.
    pub beyond_bound: usize,
    /// ... of which the CPU oracle does not see a depth tie.
    pub beyond_bound_not_tie: usize,
}

impl MeshFigures {
    pub fn differing_share(&self) -> f64 {
        self.differing as f64 / self.pixels.max(1) as f64
    }

    /// The rule between the two GPU paths: identical coverage; pixels
    /// beyond the shading bound are at most MAX_TIE_SHARE of the image and
    /// all at depth ties.
    pub fn acceptable(&self) -> bool {
        self.acceptable_against_oracle() && self.beyond_bound_not_tie == 0
    }

    /// The rule between a GPU path (f32) and the CPU oracle (f64): identical
    /// coverage and at most MAX_TIE_SHARE of the pixels beyond the shading
    /// bound, which may also lie where the lighting itself is
    /// discontinuous (a spot cone's cutoff, the N.L = 0 terminator where the
    /// specular term switches off) and f32 and f64 fall on either side.
    pub fn acceptable_against_oracle(&self) -> bool {
        self.coverage_mismatch == 0
            && (self.beyond_bound as f64) <= MAX_TIE_SHARE * self.pixels as f64
    }

    pub fn summary(&self) -> String {
        format!(
            "coverage mismatch {}, differing {} ({:.4}%), max diff {}/255, beyond {}/255: {} ({} not at a depth tie)",
            self.coverage_mismatch,
            self.differing,
            100.0 * self.differing_share(),
            self.max_channel_diff,
            SHADING_BOUND,
            self.beyond_bound,
            self.beyond_bound_not_tie
        )
    }
}

/// Compares `a` and `b`; `tie(i)` says whether row-major pixel i is a depth
/// tie according to the CPU oracle.
pub fn mesh_figures(a: &RgbaImage, b: &RgbaImage, tie: impl Fn(usize) -> bool) -> MeshFigures {
    assert_eq!(
        a.dimensions(),
        b.dimensions(),
        "compared images differ in size"
    );
    let mut f = MeshFigures {
        pixels: (a.width() * a.height()) as usize,
        ..MeshFigures::default()
    };
    for (i, (p, q)) in a.pixels().zip(b.pixels()).enumerate() {
        if (p[3] == 0) != (q[3] == 0) {
            f.coverage_mismatch += 1;
            continue;
        }
        if p == q {
            continue;
        }
        f.differing += 1;
        let d = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0);
        f.max_channel_diff = f.max_channel_diff.max(d);
        if d > SHADING_BOUND {
            f.beyond_bound += 1;
            if !tie(i) {
                f.beyond_bound_not_tie += 1;
            }
        }
    }
    f
}

/// Pixels where alpha says "covered" (non-zero), row-major.
pub fn coverage(image: &RgbaImage) -> Vec<bool> {
    image.pixels().map(|p| p[3] != 0).collect()
}

/// One pair of a 3D comparison.
#[derive(Clone, Debug)]
pub struct MeshPair {
    pub a: &'static str,
    pub b: &'static str,
    pub figures: MeshFigures,
    pub pass: bool,
}

/// Every path and variant of one 3D scene, compared pairwise.
pub struct MeshComparison {
    /// compute, graphics, cpu, compute-all, graphics-all.
    pub frames: Vec<(&'static str, MeshFrame)>,
    pub pairs: Vec<MeshPair>,
}

impl MeshComparison {
    pub fn frame(&self, name: &str) -> &MeshFrame {
        &self
            .frames
            .iter()
            .find(|(n, _)| *n == name)
            .expect("known frame")
            .1
    }

    pub fn ok(&self) -> bool {
        self.pairs.iter().all(|p| p.pass)
    }
}

/// Renders `scene` on every path (compute and graphics with both shader
/// variants, after a warm-up frame each) with a transparent background and
/// compares: coverage must be identical everywhere; colours of compute and
/// graphics may differ beyond [`SHADING_BOUND`] only at depth ties and on at
/// most [`MAX_TIE_SHARE`] of the pixels (against the cpu oracle, see
/// [`MeshFigures::acceptable_against_oracle`]); each path's specialised and
/// all-effects variants within 1/255.
pub fn compare_mesh(renderer: &mut Renderer, scene: &Scene3D) -> GpuResult<MeshComparison> {
    let mut scene = scene.clone();
    scene.background[3] = 0;
    // The driver compiles pipelines on first use; keep that out of the times.
    for kind in [RasterKind::Compute, RasterKind::Graphics] {
        for variant in [Variant::Specialised, Variant::AllEffects] {
            renderer.render_mesh(kind, &scene, variant)?;
        }
    }
    let mut frames = Vec::new();
    for (name, kind, variant) in [
        ("compute", RasterKind::Compute, Variant::Specialised),
        ("graphics", RasterKind::Graphics, Variant::Specialised),
        ("cpu", RasterKind::Cpu, Variant::Specialised),
        ("compute-all", RasterKind::Compute, Variant::AllEffects),
        ("graphics-all", RasterKind::Graphics, Variant::AllEffects),
    ] {
        frames.push((name, renderer.render_mesh(kind, &scene, variant)?));
    }
    // Depth ties, from the CPU oracle (a wireframe has none).
    let ties: Vec<bool> = if scene.wireframe.is_some() {
        vec![false; (scene.width * scene.height) as usize]
    } else {
        let geometry = stage::run(&scene);
        let v = visibility(&geometry.triangles, scene.width, scene.height);
        (0..v.winner.len())
            .map(|i| v.covered(i) && v.tie(i))
            .collect()
    };
    let mut c = MeshComparison {
        frames,
        pairs: Vec::new(),
    };
    for (a, b) in [
        ("compute", "graphics"),
        ("compute", "cpu"),
        ("graphics", "cpu"),
        ("compute", "compute-all"),
        ("graphics", "graphics-all"),
    ] {
        let figures = mesh_figures(&c.frame(a).frame.image, &c.frame(b).frame.image, |i| {
            ties[i]
        });
        let pass = if b.ends_with("-all") {
            figures.coverage_mismatch == 0 && figures.max_channel_diff <= 1
        } else if b == "cpu" {
            figures.acceptable_against_oracle()
        } else {
            figures.acceptable()
        };
        c.pairs.push(MeshPair {
            a,
            b,
            figures,
            pass,
        });
    }
    Ok(c)
}
