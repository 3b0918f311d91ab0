//! Pixel comparison shared by `trazo compare` and the tests: exact pixel
//! sets for 2D scenes and wireframes; for lit 3D scenes identical coverage,
//! and colours within [`SHADING_BOUND`] except where the CPU oracle
//! explains the difference (a depth tie, or a lighting discontinuity; see
//! [`crate::raster::cpu::explain`]). Every rule lives in
//! [`MeshFigures::passes`], so the CLI and the tests apply the same one.

use std::path::Path;

use image::{Rgba, RgbaImage};

use crate::geom::stage;
use crate::gpu::{GpuError, GpuResult};
use crate::raster::cpu::explain::{Explanation, Oracle};
use crate::raster::strategy::{Lines, Runs, StrategyInfo};
use crate::raster::Frame;
use crate::render::{MeshFrame, Renderer, Variant};
use crate::scene::space::Scene3D;
use crate::scene::{LineAlgorithm, Scene2D, Shape};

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

/// Largest per-channel difference allowed where the oracle explains
/// nothing: f32 against f32 or f64 shading of the same surface point
/// (lavapipe measured at most 1/255 on every example).
pub const SHADING_BOUND: u8 = 2;
/// Largest per-channel difference between a path's specialised and
/// all-effects shader variants (the same arithmetic, minus dead terms).
pub const VARIANT_BOUND: u8 = 1;

/// Which rule a pair of renders is held to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rule {
    /// Identical images (2D lines: wireframes).
    Exact,
    /// Compute against graphics: identical coverage, the same visible
    /// triangle wherever both report one, and every pixel beyond
    /// [`SHADING_BOUND`] at a depth tie or a lighting discontinuity (both
    /// paths light in f32, but interpolate positions and normals with
    /// different arithmetic, so a point on a discontinuity may fall on
    /// either side).
    GpuPair,
    /// A GPU path (f32) against the CPU oracle (f64): identical coverage,
    /// and every pixel beyond [`SHADING_BOUND`] at a depth tie or a
    /// lighting discontinuity.
    Oracle,
    /// Specialised against all-effects variant: identical coverage, within
    /// [`VARIANT_BOUND`] everywhere.
    Variants,
    /// A ray caster against the host's f64 ray cast of the same rays:
    /// identical coverage, within [`SHADING_BOUND`] except where the host's
    /// hit lies within `LIGHTING_MARGIN` of a lighting discontinuity (the
    /// device lights in f32). Ray casters
    /// are not paired with rasterizers, whose snapped triangles and
    /// tessellated shapes they do not see.
    Rays,
}

impl Rule {
    /// Whether a lighting discontinuity explains a difference under this
    /// rule (the lit pairs).
    pub fn lighting_explains(self) -> bool {
        matches!(self, Rule::Oracle | Rule::GpuPair | Rule::Rays)
    }

    pub fn describe(self) -> &'static str {
        match self {
            Rule::Exact => "identical pixels",
            Rule::GpuPair => {
                "identical coverage and visible triangles; beyond 2/255 only at depth ties or lighting discontinuities"
            }
            Rule::Oracle => {
                "identical coverage; beyond 2/255 only at depth ties or lighting discontinuities"
            }
            Rule::Variants => "identical coverage; within 1/255",
            Rule::Rays => {
                "identical coverage; within 2/255 (against the host ray cast) except near lighting discontinuities"
            }
        }
    }
}

/// How coverage is read from an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coverage {
    /// Covered where alpha is non-zero (meshes on a transparent background).
    Alpha,
    /// Covered where the colour differs from this background, which no
    /// drawn shape uses (2D lines write alpha 255 everywhere).
    NotBackground([u8; 3]),
}

impl Coverage {
    pub fn covered(self, p: &Rgba<u8>) -> bool {
        match self {
            Coverage::Alpha => p[3] != 0,
            Coverage::NotBackground(bg) => p.0[..3] != bg,
        }
    }
}

/// How two renders of one 3D scene differ.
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
    /// ... of those beyond the bound: explained by a depth tie,
    pub explained_tie: usize,
    /// by a lighting discontinuity (only under [`Rule::Oracle`]),
    pub explained_lighting: usize,
    /// by a nearest-sampled texel edge (only against the oracle),
    pub explained_texel: usize,
    /// by a shadow's edge band (only against the oracle, `shadow::oracle`),
    pub explained_shadow: usize,
    /// and by nothing (any one fails the lit-scene rules).
    pub unexplained: usize,
    /// Largest channel difference at an unexplained pixel.
    pub max_unexplained_diff: u8,
    /// Pixels where the two frames' visible triangle ids differ; None when
    /// either frame does not report ids.
    pub visibility_mismatch: Option<usize>,
}

impl MeshFigures {
    pub fn differing_share(&self) -> f64 {
        self.differing as f64 / self.pixels.max(1) as f64
    }

    /// Whether the figures satisfy `rule`.
    pub fn passes(&self, rule: Rule) -> bool {
        let coverage = self.coverage_mismatch == 0;
        match rule {
            Rule::Exact => coverage && self.differing == 0,
            Rule::Variants => coverage && self.max_channel_diff <= VARIANT_BOUND,
            Rule::GpuPair => {
                coverage && self.unexplained == 0 && self.visibility_mismatch.unwrap_or(0) == 0
            }
            Rule::Oracle => coverage && self.unexplained == 0,
            Rule::Rays => coverage && self.unexplained == 0,
        }
    }

    /// [`Rule::GpuPair`].
    pub fn acceptable(&self) -> bool {
        self.passes(Rule::GpuPair)
    }

    /// [`Rule::Oracle`].
    pub fn acceptable_against_oracle(&self) -> bool {
        self.passes(Rule::Oracle)
    }

    pub fn summary(&self) -> String {
        let ids = match self.visibility_mismatch {
            Some(n) => format!(", visible triangle differs at {n}"),
            None => String::new(),
        };
        let texel = match self.explained_texel {
            0 => String::new(),
            n => format!(", texel edge {n}"),
        };
        let shadow = if self.explained_shadow > 0 {
            format!(", shadow edge {}", self.explained_shadow)
        } else {
            String::new()
        };
        format!(
            "coverage mismatch {}, differing {} ({:.4}%), max diff {}/255, beyond {}/255: {} (depth tie {}, lighting discontinuity {}{texel}{shadow}, unexplained {}){ids}",
            self.coverage_mismatch,
            self.differing,
            100.0 * self.differing_share(),
            self.max_channel_diff,
            SHADING_BOUND,
            self.beyond_bound,
            self.explained_tie,
            self.explained_lighting,
            self.unexplained,
        )
    }
}

/// Compares `a` and `b` (coverage from alpha); `tie(i)` says whether
/// row-major pixel i is a depth tie according to the CPU oracle.
pub fn mesh_figures(a: &RgbaImage, b: &RgbaImage, tie: impl Fn(usize) -> bool) -> MeshFigures {
    mesh_figures_with(a, b, Coverage::Alpha, |i| {
        tie(i).then_some(Explanation::DepthTie)
    })
}

/// Compares `a` and `b`; `explain(i)` is asked only about pixels beyond
/// [`SHADING_BOUND`], and says why row-major pixel i may differ there.
pub fn mesh_figures_with(
    a: &RgbaImage,
    b: &RgbaImage,
    coverage: Coverage,
    explain: impl Fn(usize) -> Option<Explanation>,
) -> MeshFigures {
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
        if coverage.covered(p) != coverage.covered(q) {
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
            match explain(i) {
                Some(Explanation::DepthTie) => f.explained_tie += 1,
                Some(Explanation::Lighting) => f.explained_lighting += 1,
                Some(Explanation::Texel) => f.explained_texel += 1,
                Some(Explanation::ShadowEdge) => f.explained_shadow += 1,
                None => {
                    f.unexplained += 1;
                    f.max_unexplained_diff = f.max_unexplained_diff.max(d);
                }
            }
        }
    }
    f.beyond_bound_not_tie = f.beyond_bound - f.explained_tie;
    f
}

/// Pixels where the visible triangle ids differ, when both frames have ids.
pub fn visibility_mismatch(a: Option<&[u32]>, b: Option<&[u32]>) -> Option<usize> {
    let (a, b) = (a?, b?);
    assert_eq!(a.len(), b.len(), "compared id buffers differ in size");
    Some(a.iter().zip(b).filter(|(x, y)| x != y).count())
}

/// Pixels where alpha says "covered" (non-zero), row-major.
pub fn coverage(image: &RgbaImage) -> Vec<bool> {
    image.pixels().map(|p| p[3] != 0).collect()
}

/// One pair of a 3D comparison.
#[derive(Clone, Debug)]
pub struct MeshPair {
    pub a: String,
    pub b: String,
    pub rule: Rule,
    pub figures: MeshFigures,
    pub pass: bool,
}

/// A strategy `compare` left out, and why.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Skipped {
    pub strategy: &'static str,
    pub reason: String,
}

/// What a wireframe comparison drew.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WireframeInfo {
    /// Edges drawn as 2D lines (after culling and clipping).
    pub edges: usize,
    pub algorithm: &'static str,
    /// True when the algorithm is not Bresenham: strategies that draw
    /// Bresenham lines only (the pipeline) are compared against the others
    /// drawing every edge as Bresenham (their `NAME-bresenham` frames), and
    /// the algorithm itself among the strategies that draw it.
    pub graphics_compared_as_bresenham: bool,
}

/// Every path and variant of one 3D scene, compared pairwise.
pub struct MeshComparison {
    /// Every registered strategy by name, and each device strategy's
    /// all-effects variant as `NAME-all` (less what was skipped; plus
    /// `NAME-bresenham` for wireframes whose lines some strategy cannot
    /// draw).
    pub frames: Vec<(String, MeshFrame)>,
    pub pairs: Vec<MeshPair>,
    pub skipped: Vec<Skipped>,
    pub wireframe: Option<WireframeInfo>,
    /// How the frames show coverage.
    pub coverage: Coverage,
}

impl MeshComparison {
    pub fn frame(&self, name: &str) -> &MeshFrame {
        self.try_frame(name).expect("known frame")
    }

    pub fn try_frame(&self, name: &str) -> Option<&MeshFrame> {
        self.frames.iter().find(|(n, _)| *n == name).map(|(_, f)| f)
    }

    pub fn ok(&self) -> bool {
        self.pairs.iter().all(|p| p.pass)
    }

    /// Covered pixels of frame `name` (lines for a wireframe).
    pub fn covered(&self, name: &str) -> usize {
        let c = self.coverage;
        self.frame(name)
            .frame
            .image
            .pixels()
            .filter(|p| c.covered(p))
            .count()
    }

    /// One line saying what this scene's shading is: the shader variant, or
    /// for a wireframe the edges and their algorithm.
    pub fn variant(&self) -> String {
        match &self.wireframe {
            Some(w) => format!(
                "wireframe: {} edges as {} lines (no lighting)",
                w.edges, w.algorithm
            ),
            None => match self.frames.first() {
                Some((_, f)) => f.effects.describe(),
                None => "nothing drawn".into(),
            },
        }
    }
}

/// A background colour that no line of `lines` uses, so a wireframe's
/// coverage can be read from its colours.
pub fn free_background(lines: &Scene2D) -> [u8; 3] {
    let used: std::collections::HashSet<[u8; 3]> = lines.shapes.iter().map(Shape::color).collect();
    (0u32..)
        .map(|n| [(n >> 16) as u8, (n >> 8) as u8, n as u8])
        .find(|c| !used.contains(c))
        .expect("fewer than 2^24 colours in use")
}

/// Renders `scene` on every registered strategy (each device strategy
/// with both shader variants, after a warm-up frame each) with a
/// background that shows coverage, and compares every pair under its
/// [`Rule`]. A strategy that cannot draw the scene (a device limit, e.g.
/// the graphics path's viewport, or a primitive it does not draw) is left
/// out, with the reason, and the other pairs are still compared.
pub fn compare_mesh(renderer: &mut Renderer, scene: &Scene3D) -> GpuResult<MeshComparison> {
    let before = renderer.reports_visibility();
    renderer.report_visibility(true);
    let result = compare_mesh_with_ids(renderer, scene);
    renderer.report_visibility(before);
    result
}

/// The rule a pair of strategies is held to.
fn rule_for(a: &StrategyInfo, b: &StrategyInfo) -> Rule {
    if a.runs == Runs::Oracle || b.runs == Runs::Oracle {
        Rule::Oracle
    } else {
        Rule::GpuPair
    }
}

/// Every pair of `drawn` strategies in registry order, as the names of the
/// frames to compare: with `as_bresenham`, a strategy that draws every
/// line algorithm is compared with a Bresenham-only one through its
/// `NAME-bresenham` frame.
fn every_pair(
    drawn: &[StrategyInfo],
    as_bresenham: bool,
) -> Vec<(String, String, &StrategyInfo, &StrategyInfo)> {
    let side = |x: &StrategyInfo, y: &StrategyInfo| {
        if as_bresenham && x.draws.lines == Lines::All && y.draws.lines == Lines::BresenhamOnly {
            format!("{}-bresenham", x.name)
        } else {
            x.name.to_string()
        }
    };
    let mut out = Vec::new();
    for (i, x) in drawn.iter().enumerate() {
        // Ray casters and rasterizers see different geometry (exact shapes
        // against their tessellation, unsnapped against snapped vertices).
        for y in drawn[i + 1..]
            .iter()
            .filter(|y| y.draws.rays == x.draws.rays)
        {
            out.push((side(x, y), side(y, x), x, y));
        }
    }
    out
}

/// The frame name of the host's ray cast, which every ray caster is
/// compared with.
pub const HOST_RAYS: &str = "rays-host";

/// The host's f64 ray cast of `scene` as a frame.
fn host_rays(scene: &Scene3D, effects: crate::shade::Effects) -> (MeshFrame, Vec<bool>) {
    let start = std::time::Instant::now();
    let cast = crate::ray::render::render(scene);
    let frame = MeshFrame {
        frame: Frame::wall_clock(cast.image, start.elapsed().as_secs_f64() * 1e3),
        effects,
        stats: Default::default(),
        wireframe_lines: None,
        visible: None,
        geometry: crate::raster::geometry::GeometryStage::Cpu,
    };
    (frame, cast.lighting_edge)
}

/// Runs `frame` once on every device strategy (the oracle needs no
/// warm-up): the strategies that drew, and those that cannot draw the
/// scene, with the reason. Any other error is returned.
fn warm_up(
    renderer: &mut Renderer,
    mut frame: impl FnMut(&mut Renderer, &StrategyInfo) -> GpuResult<()>,
) -> GpuResult<(Vec<StrategyInfo>, Vec<Skipped>)> {
    let mut drawn = Vec::new();
    let mut skipped = Vec::new();
    for info in renderer.strategies() {
        let warm = match info.runs {
            Runs::Device => frame(renderer, &info),
            Runs::Oracle => Ok(()),
        };
        match warm {
            Ok(()) => drawn.push(info),
            Err(e) => match cannot_draw(&e) {
                Some(reason) => skipped.push(Skipped {
                    strategy: info.name,
                    reason,
                }),
                None => return Err(e),
            },
        }
    }
    Ok((drawn, skipped))
}

/// Whether an error means "this strategy cannot draw this scene" rather
/// than a failure.
pub(crate) fn cannot_draw(e: &GpuError) -> Option<String> {
    match e {
        GpuError::Limit(reason) => Some(reason.clone()),
        GpuError::Unsupported { reason, .. } => Some(reason.clone()),
        _ => None,
    }
}

/// [`compare_mesh`], with the renderer already reporting visibility.
fn compare_mesh_with_ids(renderer: &mut Renderer, scene: &Scene3D) -> GpuResult<MeshComparison> {
    let mut scene = scene.clone();
    let wireframe = scene.wireframe.map(|algorithm| {
        let lines = stage::wireframe(&scene, algorithm);
        let [r, g, b] = free_background(&lines);
        scene.background = [r, g, b, 255];
        WireframeInfo {
            edges: lines.shapes.len(),
            algorithm: algorithm.name(),
            graphics_compared_as_bresenham: algorithm != LineAlgorithm::Bresenham,
        }
    });
    let coverage = match wireframe {
        Some(_) => {
            let [r, g, b, _] = scene.background;
            Coverage::NotBackground([r, g, b])
        }
        None => {
            scene.background[3] = 0;
            Coverage::Alpha
        }
    };
    let mut bresenham = scene.clone();
    bresenham.wireframe = Some(LineAlgorithm::Bresenham);
    let as_bresenham = wireframe
        .as_ref()
        .is_some_and(|w| w.graphics_compared_as_bresenham);
    // A Bresenham-only strategy draws a wireframe's edges as Bresenham.
    let own_scene = |info: &StrategyInfo| {
        if as_bresenham && info.draws.lines == Lines::BresenhamOnly {
            &bresenham
        } else {
            &scene
        }
    };
    // The driver compiles pipelines on first use; keep that out of the times.
    let (drawn, skipped) = warm_up(renderer, |r, info| {
        r.render_mesh(info.name, own_scene(info), Variant::Specialised)?;
        r.render_mesh(info.name, own_scene(info), Variant::AllEffects)?;
        Ok(())
    })?;
    let some_bresenham_only = drawn.iter().any(|i| i.draws.lines == Lines::BresenhamOnly);
    let mut frames = Vec::new();
    for info in &drawn {
        let name = info.name;
        frames.push((
            name.to_string(),
            renderer.render_mesh(name, own_scene(info), Variant::Specialised)?,
        ));
        if info.runs == Runs::Device {
            frames.push((
                format!("{name}-all"),
                renderer.render_mesh(name, own_scene(info), Variant::AllEffects)?,
            ));
        }
        if as_bresenham && some_bresenham_only && info.draws.lines == Lines::All {
            frames.push((
                format!("{name}-bresenham"),
                renderer.render_mesh(name, &bresenham, Variant::Specialised)?,
            ));
        }
    }
    let geometry = stage::run(&scene);
    let oracle = wireframe
        .is_none()
        .then(|| Oracle::new(&scene, &geometry.triangles));
    let is_wireframe = wireframe.is_some();
    let lit = |rule| if is_wireframe { Rule::Exact } else { rule };
    let mut pairs: Vec<(String, String, Rule)> = Vec::new();
    for (a, b, x, y) in every_pair(&drawn, as_bresenham) {
        pairs.push((a, b, lit(rule_for(x, y))));
    }
    // Where the host cast's lighting is near a discontinuity (explains a
    // ray caster's difference there, as the oracle does for rasterizers).
    let mut ray_edges: Vec<bool> = Vec::new();
    if !is_wireframe && drawn.iter().any(|i| i.draws.rays) {
        let effects = Variant::Specialised.effects(&scene);
        let (frame, edges) = host_rays(&scene, effects);
        frames.push((HOST_RAYS.to_string(), frame));
        ray_edges = edges;
        for info in drawn.iter().filter(|i| i.draws.rays) {
            pairs.push((info.name.to_string(), HOST_RAYS.to_string(), Rule::Rays));
        }
    }
    for info in drawn.iter().filter(|i| i.runs == Runs::Device) {
        pairs.push((
            info.name.to_string(),
            format!("{}-all", info.name),
            lit(Rule::Variants),
        ));
    }
    let mut c = MeshComparison {
        frames,
        pairs: Vec::new(),
        skipped,
        wireframe,
        coverage,
    };
    for (a, b, rule) in pairs {
        let (Some(fa), Some(fb)) = (c.try_frame(&a), c.try_frame(&b)) else {
            continue;
        };
        let mut figures = mesh_figures_with(&fa.frame.image, &fb.frame.image, coverage, |i| {
            if rule == Rule::Rays {
                return ray_edges[i].then_some(Explanation::Lighting);
            }
            oracle.as_ref().and_then(|o| {
                let seen = match rule {
                    Rule::Oracle => o.explain_against_oracle(i),
                    _ => o.explain(i, rule.lighting_explains()),
                };
                seen.or_else(|| {
                    (rule == Rule::Oracle && o.shadow_edge(i)).then_some(Explanation::ShadowEdge)
                })
            })
        });
        // Reported for every pair; only a GPU pair fails on it.
        figures.visibility_mismatch =
            visibility_mismatch(fa.visible.as_deref(), fb.visible.as_deref());
        let pass = figures.passes(rule);
        c.pairs.push(MeshPair {
            a,
            b,
            rule,
            figures,
            pass,
        });
    }
    Ok(c)
}

/// One pair of a 2D comparison: pixel sets must be equal.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FlatPair {
    pub a: String,
    pub b: String,
    pub differing_pixels: usize,
}

/// Every registered strategy's frame of one 2D scene, compared pairwise.
pub struct FlatComparison {
    /// By strategy name; plus `NAME-bresenham` where some strategy draws
    /// Bresenham lines only and the scene has other lines.
    pub frames: Vec<(String, Frame)>,
    pub pairs: Vec<FlatPair>,
    pub skipped: Vec<Skipped>,
    /// The scene's line algorithms other than Bresenham, compared only
    /// among strategies that draw them.
    pub other_lines: Vec<&'static str>,
}

impl FlatComparison {
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frames.iter().find(|(n, _)| n == name).map(|(_, f)| f)
    }

    pub fn ok(&self) -> bool {
        self.pairs.iter().all(|p| p.differing_pixels == 0)
    }
}

/// Renders a 2D scene on every registered strategy (device strategies after
/// a warm-up frame) and counts differing pixels for every pair. A strategy
/// that draws Bresenham lines only is compared with the others drawing
/// every line as Bresenham.
pub fn compare_flat(renderer: &mut Renderer, scene: &Scene2D) -> GpuResult<FlatComparison> {
    let (other_lines, _) = scene.non_bresenham_lines();
    let as_bresenham = !other_lines.is_empty();
    let b = Some(LineAlgorithm::Bresenham);
    let lines_as = |info: &StrategyInfo| {
        if as_bresenham && info.draws.lines == Lines::BresenhamOnly {
            b
        } else {
            None
        }
    };
    let (drawn, skipped) = warm_up(renderer, |r, info| {
        r.render(info.name, scene, lines_as(info)).map(|_| ())
    })?;
    let some_bresenham_only = drawn.iter().any(|i| i.draws.lines == Lines::BresenhamOnly);
    let mut frames = Vec::new();
    for info in &drawn {
        frames.push((
            info.name.to_string(),
            renderer.render(info.name, scene, lines_as(info))?,
        ));
        if as_bresenham && some_bresenham_only && info.draws.lines == Lines::All {
            frames.push((
                format!("{}-bresenham", info.name),
                renderer.render(info.name, scene, b)?,
            ));
        }
    }
    let mut c = FlatComparison {
        frames,
        pairs: Vec::new(),
        skipped,
        other_lines,
    };
    for (a, b, _, _) in every_pair(&drawn, as_bresenham) {
        let n = match (c.frame(&a), c.frame(&b)) {
            (Some(fa), Some(fb)) => differing_pixels(&fa.image, &fb.image).len(),
            _ => continue,
        };
        c.pairs.push(FlatPair {
            a,
            b,
            differing_pixels: n,
        });
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GREY: Rgba<u8> = Rgba([100, 100, 100, 255]);

    /// A 100x100 covered grey image and a copy with pixel 0 changed to
    /// `p` (10 000 pixels: one is 0.01%, far below the old 0.1% share).
    fn pair(p: Rgba<u8>) -> (RgbaImage, RgbaImage) {
        let a = RgbaImage::from_pixel(100, 100, GREY);
        let mut b = a.clone();
        b.put_pixel(0, 0, p);
        (a, b)
    }

    fn figures(p: Rgba<u8>, why: Option<Explanation>) -> MeshFigures {
        let (a, b) = pair(p);
        mesh_figures_with(&a, &b, Coverage::Alpha, |i| if i == 0 { why } else { None })
    }

    const LIT: [Rule; 2] = [Rule::GpuPair, Rule::Oracle];

    #[test]
    fn within_the_shading_bound_passes_anywhere_and_one_step_over_fails() {
        let f = figures(Rgba([102, 98, 100, 255]), None);
        assert_eq!((f.differing, f.beyond_bound, f.max_channel_diff), (1, 0, 2));
        for rule in LIT {
            assert!(f.passes(rule), "{rule:?}: {}", f.summary());
        }
        // One pixel of 10 000, unexplained, one step beyond: fails.
        let f = figures(Rgba([103, 100, 100, 255]), None);
        assert_eq!(
            (f.beyond_bound, f.unexplained, f.max_unexplained_diff),
            (1, 1, 3)
        );
        for rule in LIT {
            assert!(!f.passes(rule), "{rule:?}: {}", f.summary());
        }
    }

    #[test]
    fn a_depth_tie_explains_any_difference_on_every_lit_pair() {
        let f = figures(Rgba([255, 0, 0, 255]), Some(Explanation::DepthTie));
        assert_eq!(
            (f.explained_tie, f.unexplained, f.beyond_bound_not_tie),
            (1, 0, 0)
        );
        for rule in LIT {
            assert!(f.passes(rule), "{rule:?}: {}", f.summary());
        }
    }

    #[test]
    fn a_lighting_discontinuity_explains_on_the_lit_pairs_only() {
        let f = figures(Rgba([200, 100, 100, 255]), Some(Explanation::Lighting));
        assert_eq!(
            (f.explained_lighting, f.unexplained, f.beyond_bound_not_tie),
            (1, 0, 1)
        );
        for rule in LIT {
            assert!(f.passes(rule), "{rule:?}: {}", f.summary());
            assert!(rule.lighting_explains());
        }
        assert!(!f.passes(Rule::Variants), "{}", f.summary());
        assert!(!f.passes(Rule::Exact), "{}", f.summary());
    }

    #[test]
    fn one_coverage_mismatch_fails_every_rule() {
        let f = figures(Rgba([100, 100, 100, 0]), Some(Explanation::DepthTie));
        assert_eq!((f.coverage_mismatch, f.differing), (1, 0));
        for rule in [Rule::Exact, Rule::GpuPair, Rule::Oracle, Rule::Variants] {
            assert!(!f.passes(rule), "{rule:?}");
        }
        // Same colour, both covered: nothing to report.
        let f = figures(GREY, None);
        for rule in [Rule::Exact, Rule::GpuPair, Rule::Oracle, Rule::Variants] {
            assert!(f.passes(rule), "{rule:?}");
        }
    }

    #[test]
    fn variants_allow_one_step_and_fail_at_two() {
        let f = figures(Rgba([101, 100, 99, 255]), None);
        assert!(f.passes(Rule::Variants), "{}", f.summary());
        let f = figures(Rgba([102, 100, 100, 255]), None);
        assert!(!f.passes(Rule::Variants), "{}", f.summary());
    }

    #[test]
    fn exact_fails_on_one_step_and_reads_line_coverage_from_colour() {
        let f = figures(Rgba([101, 100, 100, 255]), None);
        assert!(!f.passes(Rule::Exact));
        // A wireframe: alpha is 255 everywhere, so coverage comes from the
        // background colour; a missing line pixel is a coverage mismatch.
        let bg = [0, 0, 1];
        let mut a = RgbaImage::from_pixel(8, 8, Rgba([0, 0, 1, 255]));
        a.put_pixel(3, 3, Rgba([255, 255, 255, 255]));
        let b = RgbaImage::from_pixel(8, 8, Rgba([0, 0, 1, 255]));
        let alpha = mesh_figures_with(&a, &b, Coverage::Alpha, |_| None);
        assert_eq!(alpha.coverage_mismatch, 0, "alpha is blind to lines");
        let lines = mesh_figures_with(&a, &b, Coverage::NotBackground(bg), |_| None);
        assert_eq!(lines.coverage_mismatch, 1);
        assert!(!lines.passes(Rule::Exact));
        assert!(
            mesh_figures_with(&a, &a, Coverage::NotBackground(bg), |_| None).passes(Rule::Exact)
        );
    }

    #[test]
    fn differing_visible_triangles_fail_the_gpu_pair_only() {
        let ids: Vec<u32> = vec![0, 1, u32::MAX, 2];
        assert_eq!(visibility_mismatch(Some(&ids), None), None);
        assert_eq!(visibility_mismatch(None, Some(&ids)), None);
        assert_eq!(visibility_mismatch(Some(&ids), Some(&ids)), Some(0));
        let mut other = ids.clone();
        other[1] = 2;
        assert_eq!(visibility_mismatch(Some(&ids), Some(&other)), Some(1));
        let mut f = figures(GREY, None);
        f.visibility_mismatch = Some(0);
        assert!(f.passes(Rule::GpuPair));
        f.visibility_mismatch = Some(1);
        assert!(!f.passes(Rule::GpuPair));
        assert!(f.passes(Rule::Oracle));
        f.visibility_mismatch = None;
        assert!(f.passes(Rule::GpuPair));
    }

    #[test]
    fn the_old_tie_predicate_form_still_counts_ties() {
        let (a, b) = pair(Rgba([0, 0, 0, 255]));
        let f = mesh_figures(&a, &b, |i| i == 0);
        assert!(f.acceptable() && f.acceptable_against_oracle());
        let f = mesh_figures(&a, &b, |_| false);
        assert!(!f.acceptable() && !f.acceptable_against_oracle());
    }

    #[test]
    fn the_free_background_is_no_line_colour() {
        let line = |color| {
            Shape::Line(crate::scene::Line {
                from: [0, 0],
                to: [1, 1],
                algorithm: LineAlgorithm::Bresenham,
                color,
            })
        };
        let lines = Scene2D {
            width: 4,
            height: 4,
            background: [0, 0, 0],
            shapes: vec![line([0, 0, 0]), line([0, 0, 1]), line([0, 0, 3])],
            clip: None,
        };
        assert_eq!(free_background(&lines), [0, 0, 2]);
    }
}
