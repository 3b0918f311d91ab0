//! The geometry stage: world -> camera -> clip -> screen, on the CPU.
//!
//! It runs on the host, once per frame, so that both GPU raster paths (and
//! the CPU oracle) receive the very same snapped framebuffer vertices and
//! therefore the same coverage; only depth interpolation and shading then
//! differ between them. Per triangle it: transforms to world space (fixing
//! the winding of mirrored objects), drops zero-area triangles, culls by
//! N.V (or later by projected area), clips in homogeneous clip space with
//! Sutherland-Hodgman, divides by w (> 0 by construction), maps the window
//! to the viewport, snaps x, y to the 1/256 grid and sets up the depth
//! plane the compute path evaluates (lavapipe's, see `depth.rs`).
//!
//! World positions come out relative to the camera's origin (the VRP),
//! subtracted in f64 inside each object's matrix, so what later reaches
//! f32 is small however far from the world origin the scene lies.

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};
use rayon::prelude::*;

use super::depth::DepthPlane;

use super::clip::{clip_polygon, clip_segment_depth, cohen_sutherland, ClipVertex, Lerp, Rect};
use super::cull::{faces_viewer, front_facing_on_screen};
use super::transform::normal_matrix;
use crate::scene::mesh::{Mesh, MeshTriangle};
use crate::scene::space::{Culling, Object, Scene3D, ShadingModel};
use crate::scene::{snap, Line, LineAlgorithm, Scene2D, Shape, COORD_MARGIN};

/// One vertex after the geometry stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenVertex {
    /// Framebuffer position in fixed point (1/FIXED_ONE pixel), y down.
    pub fixed: [i32; 2],
    /// Reversed-Z depth in [0, 1] (1 on the front plane).
    pub depth: f32,
    /// 1 / w_clip.
    pub inv_w: f32,
    /// Position relative to the camera's origin (world minus
    /// `Camera::origin`) and unit shading normal, in world axes (flat:
    /// centroid, face normal).
    pub world: DVec3,
    pub normal: DVec3,
    /// Texture coordinates; (0, 0) unless the triangle's material has a
    /// texture (so untextured scenes hand on exactly what they did before).
    pub uv: DVec2,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenTriangle {
    pub v: [ScreenVertex; 3],
    /// Unit geometric normal in world space.
    pub face: DVec3,
    pub material: u32,
    /// The depth plane the rasterizers evaluate.
    pub plane: DepthPlane,
}

/// What the stage did, for `--stats`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct GeometryStats {
    /// Mesh triangles in.
    pub input: usize,
    /// Zero-area in world space (duplicate or collinear vertices).
    pub degenerate: usize,
    /// Back faces removed (by the scene's culling test).
    pub culled: usize,
    /// Wholly outside the view volume.
    pub outside: usize,
    /// Crossed at least one clip plane.
    pub clipped: usize,
    /// Zero-area after snapping to the pixel grid.
    pub vanished: usize,
    /// Triangles out.
    pub output: usize,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    pub triangles: Vec<ScreenTriangle>,
    pub stats: GeometryStats,
}

/// World position, normal and texture coordinates, carried through
/// clipping (interpolated linearly in clip space, like the position).
#[derive(Clone, Copy, Debug)]
struct Attr {
    world: DVec3,
    normal: DVec3,
    uv: DVec2,
}

impl Lerp for Attr {
    fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        Attr {
            world: <DVec3 as Lerp>::lerp(&a.world, &b.world, t),
            normal: <DVec3 as Lerp>::lerp(&a.normal, &b.normal, t),
            uv: <DVec2 as Lerp>::lerp(&a.uv, &b.uv, t),
        }
    }
}

/// Mesh triangles per rayon task: enough to amortise a task, few enough
/// that two cores share even a small mesh.
const CHUNK: usize = 2048;

/// Runs the stage for a filled (non-wireframe) render.
///
/// Chunks of each object's triangles run in parallel (rayon); their
/// outputs are concatenated in order, so the result is the same as one
/// thread's, triangle order included. Triangles of transparent materials
/// then move after the opaque ones, each group keeping its order
/// (`shade::transparency::partition`; a no-op without transparency).
pub fn run(scene: &Scene3D) -> Geometry {
    let mut out = Geometry::default();
    for object in &scene.objects {
        let m = scene.camera.relative_from(&object.transform);
        let job = ObjectJob {
            scene,
            object,
            m,
            mirrored: m.determinant() < 0.0,
            normals: normal_matrix(&m).unwrap_or(DMat3::ZERO),
            clip_from_world: scene.camera.clip_from_relative(),
        };
        let parts: Vec<Geometry> = object
            .mesh
            .triangles
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let mut part = Geometry::default();
                for (i, tri) in chunk.iter().enumerate() {
                    job.triangle(tri, c * CHUNK + i, &mut part);
                }
                part
            })
            .collect();
        out.triangles
            .reserve(parts.iter().map(|p| p.triangles.len()).sum());
        for part in parts {
            out.triangles.extend_from_slice(&part.triangles);
            out.stats.add(&part.stats);
        }
    }
    out.stats.output = out.triangles.len();
    if scene.materials.iter().any(|m| m.transmission.is_some()) {
        crate::shade::transparency::partition(scene, &mut out.triangles);
    }
    out
}

impl GeometryStats {
    /// Adds another part's counts (`output` is set at the end).
    fn add(&mut self, other: &GeometryStats) {
        self.input += other.input;
        self.degenerate += other.degenerate;
        self.culled += other.culled;
        self.outside += other.outside;
        self.clipped += other.clipped;
        self.vanished += other.vanished;
    }
}

/// What every triangle of one object shares.
struct ObjectJob<'a> {
    scene: &'a Scene3D,
    object: &'a Object,
    /// Object -> camera-relative world.
    m: DMat4,
    mirrored: bool,
    normals: DMat3,
    clip_from_world: DMat4,
}

impl ObjectJob<'_> {
    /// Runs mesh triangle `tri` (number `index` of its mesh) through the
    /// stage into `out`.
    fn triangle(&self, tri: &MeshTriangle, index: usize, out: &mut Geometry) {
        let scene = self.scene;
        let mesh = &self.object.mesh;
        out.stats.input += 1;
        let Some((p, order, face)) = world_triangle(&self.m, self.mirrored, mesh, tri) else {
            out.stats.degenerate += 1;
            return;
        };
        if scene.culling == Culling::Camera && !faces_viewer(p, &scene.camera.relative_viewer) {
            out.stats.culled += 1;
            return;
        }
        let material = self.object.material_of(tri.material);
        let uv: [DVec2; 3] = match mesh.uvs.get(index) {
            Some(t) if scene.materials[material as usize].texture.is_some() => order.map(|k| t[k]),
            _ => [DVec2::ZERO; 3],
        };
        let wn: [(DVec3, DVec3); 3] = match scene.shading {
            ShadingModel::Flat => {
                let c = (p[0] + p[1] + p[2]) / 3.0;
                [(c, face); 3]
            }
            _ => {
                let n = order.map(|k| {
                    let raw = mesh
                        .normals
                        .get(tri.normals[k] as usize)
                        .map(|&n| self.normals * n)
                        .unwrap_or(DVec3::ZERO);
                    let l = raw.length();
                    if l > 0.0 && l.is_finite() {
                        raw / l
                    } else {
                        face // zero-length or missing normal
                    }
                });
                [(p[0], n[0]), (p[1], n[1]), (p[2], n[2])]
            }
        };
        let attrs: [Attr; 3] = std::array::from_fn(|k| Attr {
            world: wn[k].0,
            normal: wn[k].1,
            uv: uv[k],
        });
        let poly: [ClipVertex<Attr>; 3] = std::array::from_fn(|k| ClipVertex {
            clip: self.clip_from_world * p[k].extend(1.0),
            attr: attrs[k],
        });
        let clipped = clip_polygon(&poly);
        if clipped.len() < 3 {
            out.stats.outside += 1;
            return;
        }
        if clipped.len() != 3 || clipped.iter().zip(&poly).any(|(a, b)| a.clip != b.clip) {
            out.stats.clipped += 1;
        }
        let screen: Vec<(DVec2, ScreenVertex)> =
            clipped.iter().map(|v| to_screen(scene, v)).collect();
        for k in 1..screen.len() - 1 {
            let fan = [&screen[0], &screen[k], &screen[k + 1]];
            if scene.culling == Culling::Screen
                && !front_facing_on_screen([fan[0].0, fan[1].0, fan[2].0])
            {
                out.stats.culled += 1;
                continue;
            }
            match triangle([fan[0].1, fan[1].1, fan[2].1], face, material) {
                Some(t) => out.triangles.push(t),
                None => out.stats.vanished += 1,
            }
        }
    }
}

/// A mesh triangle in world space, wound so that its normal faces out (a
/// mirrored object's order is turned round): the positions, which mesh
/// corner each came from, and the unit geometric normal. None when it has
/// no area (duplicate or collinear vertices).
fn world_triangle(
    m: &DMat4,
    mirrored: bool,
    mesh: &Mesh,
    tri: &MeshTriangle,
) -> Option<([DVec3; 3], [usize; 3], DVec3)> {
    let order = if mirrored { [0, 2, 1] } else { [0, 1, 2] };
    let p = order.map(|k| m.transform_point3(mesh.positions[tri.positions[k] as usize]));
    let cross = (p[1] - p[0]).cross(p[2] - p[0]);
    let len = cross.length();
    if len.is_nan() || len <= 0.0 || len.is_infinite() {
        return None;
    }
    Some((p, order, cross / len))
}

/// Window -> viewport: x right, y down, both in pixels.
fn viewport_map(scene: &Scene3D, ndc: DVec2) -> DVec2 {
    let vp = scene.viewport;
    DVec2::new(
        vp.x + (ndc.x + 1.0) * 0.5 * vp.width,
        vp.y + (1.0 - ndc.y) * 0.5 * vp.height,
    )
}

fn to_screen(scene: &Scene3D, v: &ClipVertex<Attr>) -> (DVec2, ScreenVertex) {
    let c = v.clip;
    // The clipper keeps w >= W_MIN > 0, so this never divides by w <= 0.
    let inv_w = 1.0 / c.w;
    let fb = viewport_map(scene, DVec2::new(c.x * inv_w, c.y * inv_w));
    let vertex = ScreenVertex {
        fixed: [snap(fb.x), snap(fb.y)],
        depth: (c.z * inv_w).clamp(0.0, 1.0) as f32,
        inv_w: inv_w as f32,
        world: v.attr.world,
        normal: v.attr.normal,
        uv: v.attr.uv,
    };
    (fb, vertex)
}

/// A drawable triangle, or None when it has no area on the pixel grid.
fn triangle(v: [ScreenVertex; 3], face: DVec3, material: u32) -> Option<ScreenTriangle> {
    let plane = DepthPlane::lavapipe(v.map(|v| v.fixed), v.map(|v| v.depth))?;
    Some(ScreenTriangle {
        v,
        face,
        material,
        plane,
    })
}

/// The wireframe of a scene as 2D lines: each edge of every triangle that
/// survives culling (by N.V), clipped in homogeneous space against the near
/// and far planes (so nothing behind the eye is divided by w), then in the
/// framebuffer with Cohen-Sutherland, and rounded to pixel indices. Shared
/// edges are drawn once.
///
/// Cohen-Sutherland rejects every edge that misses the viewport and cuts the
/// rest to a guard band (the target plus `GUARD` pixels each side), which
/// keeps coordinates within what the 2D line set-up takes. It does not cut
/// edges at the viewport itself: a cut end point would have to be rounded
/// to the pixel grid, which moves the line and changes its pixels at
/// rounding ties. Instead the 2D scene's clip rectangle (a scissor) keeps
/// the pixels inside the viewport, so a clipped edge draws exactly the
/// unclipped edge's pixels there, as the classic advice for clipping
/// Bresenham lines asks. (Only an edge reaching past the guard band is
/// moved by rounding, and only by up to half a pixel that far out.)
pub fn wireframe(scene: &Scene3D, algorithm: LineAlgorithm) -> Scene2D {
    let clip_from_world = scene.camera.clip_from_relative();
    let viewer = scene.camera.relative_viewer;
    let viewport = viewport_rect(scene);
    let mut shapes = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (index, object) in scene.objects.iter().enumerate() {
        let m = scene.camera.relative_from(&object.transform);
        let mirrored = m.determinant() < 0.0;
        let mesh = &object.mesh;
        for tri in &mesh.triangles {
            let Some((p, order, _)) = world_triangle(&m, mirrored, mesh, tri) else {
                continue;
            };
            if scene.culling != Culling::None && !faces_viewer(p, &viewer) {
                continue;
            }
            let kd = scene.materials[object.material_of(tri.material) as usize].kd;
            let color = [kd.x, kd.y, kd.z].map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
            let ids = order.map(|k| tri.positions[k]);
            for k in 0..3 {
                let (a, b) = (ids[k], ids[(k + 1) % 3]);
                if !seen.insert((index, a.min(b), a.max(b))) {
                    continue;
                }
                let ca = clip_from_world * p[k].extend(1.0);
                let cb = clip_from_world * p[(k + 1) % 3].extend(1.0);
                if let Some(line) = edge_line(scene, ca, cb, &viewport, algorithm, color) {
                    shapes.push(Shape::Line(line));
                }
            }
        }
    }
    let [r, g, b, _] = scene.background;
    Scene2D {
        width: scene.width,
        height: scene.height,
        background: [r, g, b],
        shapes,
        clip: Some(pixel_rect(&viewport, scene.width, scene.height)),
    }
}

/// How far past the target (pixels) a wireframe edge may reach before
/// Cohen-Sutherland cuts it: within the 2D scenes' COORD_MARGIN.
pub const GUARD: i32 = COORD_MARGIN - 2;

/// The viewport cut to the target, in framebuffer coordinates.
fn viewport_rect(scene: &Scene3D) -> Rect {
    let vp = scene.viewport;
    Rect {
        x0: vp.x.max(0.0),
        y0: vp.y.max(0.0),
        x1: (vp.x + vp.width).min(f64::from(scene.width)),
        y1: (vp.y + vp.height).min(f64::from(scene.height)),
    }
}

/// The pixels whose centres lie in `r` (half-open), as [x0, y0, x1, y1].
pub fn pixel_rect(r: &Rect, width: u32, height: u32) -> [u32; 4] {
    let first = |v: f64, size: u32| ((v - 0.5).ceil().max(0.0) as u32).min(size);
    [
        first(r.x0, width),
        first(r.y0, height),
        first(r.x1, width),
        first(r.y1, height),
    ]
}

/// One edge (clip-space end points) as a 2D line, or None when no part of
/// it is visible in `viewport`.
pub fn edge_line(
    scene: &Scene3D,
    a: DVec4,
    b: DVec4,
    viewport: &Rect,
    algorithm: LineAlgorithm,
    color: [u8; 3],
) -> Option<Line> {
    let (t0, t1) = clip_segment_depth(a, b)?;
    let screen = |t: f64| {
        let c = a + (b - a) * t;
        viewport_map(scene, DVec2::new(c.x / c.w, c.y / c.w))
    };
    let (p0, p1) = (screen(t0), screen(t1));
    // Misses the viewport: nothing to draw.
    cohen_sutherland(p0, p1, viewport)?;
    let g = f64::from(GUARD);
    let guard = Rect {
        x0: -g,
        y0: -g,
        x1: f64::from(scene.width) + g,
        y1: f64::from(scene.height) + g,
    };
    let (p0, p1) = cohen_sutherland(p0, p1, &guard)?;
    let pixel = |p: DVec2| [p.x.floor() as i32, p.y.floor() as i32];
    let (from, to) = (pixel(p0), pixel(p1));
    if from == to {
        return None;
    }
    Some(Line {
        from,
        to,
        algorithm,
        color,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::file::Limits;
    use crate::scene::file3d;

    #[test]
    fn parallel_chunks_give_the_one_thread_result() {
        // Several chunks per object, a mirrored object, clipping (the eye
        // is near the spheres) and screen culling.
        let text = r#"
width = 320
height = 240
shading = "phong"
culling = "screen"

[camera]
type = "look-at"
projection = "perspective"
eye = [0.0, 0.3, 1.8]
center = [0.9, 0.0, 0.0]
window = [-1.0, -0.75, 1.0, 0.75]
near = 1.0
far = 30.0

[materials.m]
kd = [0.5, 0.5, 0.5]

[[objects]]
material = "m"
mesh = { type = "sphere", radius = 1.0, segments = 120, rings = 60 }

[[objects]]
material = "m"
mesh = { type = "sphere", radius = 0.5, segments = 80, rings = 40 }
transforms = [{ scale = [-1.0, 1.0, 1.0] }, { translate = [1.2, 0.0, 0.0] }]
"#;
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let limits = Limits {
            max_dimension: 4096,
        };
        let scene = file3d::parse(text, "test.toml", &dir, &limits).unwrap();
        assert!(scene.objects[0].mesh.triangles.len() > 4 * CHUNK);
        let pool = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let one = pool(1).install(|| run(&scene));
        let four = pool(4).install(|| run(&scene));
        assert!(
            one.stats.clipped > 0 && one.stats.culled > 0,
            "{:?}",
            one.stats
        );
        assert_eq!(one.stats, four.stats);
        assert!(
            one.triangles == four.triangles,
            "the order or a triangle differs"
        );
    }
}
