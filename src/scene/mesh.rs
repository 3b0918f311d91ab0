//! Triangle meshes: the indexed [`Mesh`] every loader produces, and
//! generated primitives (sphere, box, surfaces of revolution, swept tubes,
//! torus, helix spring). Files are read by [`super::obj`] and [`super::gltf`].
//!
//! Design note: a [`Mesh`] indexes positions and shading normals separately,
//! so one shared set of positions can carry flat shading (box, gem) as well as
//! smooth shading (sphere, tube); closedness and volume are judged on position
//! indices alone. Every generator returns a closed mesh, counter-clockwise
//! from outside, without zero-area triangles, so the renderer may treat each
//! one as a solid with a well-defined inside.

use std::collections::HashSet;
use std::f64::consts::{PI, TAU};

use glam::{DQuat, DVec2, DVec3};

/// Smallest number of segments, sides or steps per turn a generator accepts.
pub const MIN_DIVISIONS: u32 = 3;
/// Largest number of segments, rings, sides or steps per turn a generator accepts.
pub const MAX_DIVISIONS: u32 = 4096;
/// Largest number of positions a generator produces (2^24).
pub const MAX_VERTICES: usize = 1 << 24;
/// Largest coordinate magnitude, size or radius accepted, generated or read.
pub const MAX_COORDINATE: f64 = 1e12;

/// Profile turns up to 60° (cosine 0.5) are shaded smoothly by [`revolution`].
const CREASE_COS: f64 = 0.5;
/// Radii and distances up to this fraction of the largest coordinate of a
/// profile or path count as zero (rounding, as in `sin(π)`).
const SNAP: f64 = 1e-9;
/// Miter scaling of swept rings is capped at 1 / 0.25 (a turn of about 151°).
const MITER_MIN_COS: f64 = 0.25;

/// Why a mesh could not be generated or loaded; `Display` is one line naming the culprit.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// A generator argument is out of range.
    #[error("{shape}: {message}")]
    InvalidArgument {
        /// The generator, e.g. `"sphere"`.
        shape: &'static str,
        /// What is wrong, e.g. `radius must be finite and in (0, 1e12] (got -1)`.
        message: String,
    },
    /// A file could not be read at all.
    #[error("{file}: cannot read file: {message}")]
    Io {
        /// The path as given.
        file: String,
        /// The operating system's error.
        message: String,
    },
    /// An OBJ file is malformed or refers to something missing (MTL libraries included).
    #[error("{file}: {message}")]
    Obj {
        /// The OBJ file name.
        file: String,
        /// What is wrong and where, e.g. `vertex 7: coordinate is not finite (NaN)`.
        message: String,
    },
    /// An MTL file is malformed.
    #[error("{file}: {message}")]
    Mtl {
        /// The MTL file name.
        file: String,
        /// What is wrong and where, e.g. `line 3: Kd: expected 1 or 3 numbers, got 2`.
        message: String,
    },
    /// A glTF file is malformed or refers to something missing (buffers included).
    #[error("{file}: {message}")]
    Gltf {
        /// The glTF file name.
        file: String,
        /// What is wrong and where, e.g. `meshes[2].primitives[0]: mode LINES is not supported`.
        message: String,
    },
}

/// A material a mesh file brings (all optional; None where the file omits
/// it, and the scene's defaults apply).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshMaterial {
    /// The file's name for it (MTL `newmtl`, glTF `name` or `materials[i]`);
    /// empty for the default material added by a loader.
    pub name: String,
    /// Ambient colour (`Ka`).
    pub ka: Option<DVec3>,
    /// Diffuse colour (`Kd`).
    pub kd: Option<DVec3>,
    /// Specular colour (`Ks`).
    pub ks: Option<DVec3>,
    /// Specular exponent (`Ns`).
    pub ns: Option<f64>,
    /// Diffuse texture file (MTL `map_Kd`), relative to the working
    /// directory (the loader joins it to the MTL file's folder).
    pub texture: Option<String>,
}

/// Indexed triangle mesh. Triangles are counter-clockwise seen from outside
/// (outward normals, right-handed coordinates).
///
/// Meshes read from files may contain zero-area triangles and triangles
/// that use a position twice; they are kept as they are (the renderer drops
/// them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Unit shading normals; a zero vector means "use the face normal".
    pub normals: Vec<DVec3>,
    /// Triangles, indexing `positions` and `normals` separately.
    pub triangles: Vec<MeshTriangle>,
    /// Texture coordinates (u, v) of each triangle's corners, parallel to
    /// `triangles`; empty for a mesh without them (they then read as 0).
    /// Per corner rather than indexed, so a seam (u = 0 and 1 at one
    /// position) needs no duplicated positions.
    pub uvs: Vec<[DVec2; 3]>,
}

/// One triangle of a [`Mesh`]: three position indices, three normal indices, a material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshTriangle {
    /// Indices into [`Mesh::positions`], counter-clockwise seen from outside.
    pub positions: [u32; 3],
    /// Indices into [`Mesh::normals`], one per corner.
    pub normals: [u32; 3],
    /// Index into the loader's material list; 0 for generated meshes.
    pub material: u32,
}

impl Mesh {
    /// Every edge (by position index) is used exactly twice, once in each direction.
    ///
    /// A mesh without triangles, or with a triangle that repeats a position
    /// index or indexes past `positions`, is not closed.
    pub fn is_closed(&self) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let count = self.positions.len();
        let mut edges: HashSet<(u32, u32)> = HashSet::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            let [a, b, c] = t.positions;
            if a == b || b == c || c == a || [a, b, c].iter().any(|&i| i as usize >= count) {
                return false;
            }
            for edge in [(a, b), (b, c), (c, a)] {
                if !edges.insert(edge) {
                    return false;
                }
            }
        }
        edges.iter().all(|&(a, b)| edges.contains(&(b, a)))
    }

    /// Signed volume (divergence theorem); positive for outward-CCW closed meshes.
    ///
    /// Triangles with out-of-range indices are skipped. Computed about the
    /// centre of the bounding box, which keeps rounding small for meshes far
    /// from the origin.
    pub fn signed_volume(&self) -> f64 {
        let Some(&first) = self.positions.first() else {
            return 0.0;
        };
        let (lo, hi) = self
            .positions
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let centre = (lo + hi) * 0.5;
        let corner = |i: u32| self.positions.get(i as usize).map(|&p| p - centre);
        let sum: f64 = self
            .triangles
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.positions;
                Some(corner(a)?.dot(corner(b)?.cross(corner(c)?)))
            })
            .sum();
        sum / 6.0
    }
}

fn triangle(positions: [u32; 3], normals: [u32; 3]) -> MeshTriangle {
    MeshTriangle {
        positions,
        normals,
        material: 0,
    }
}

fn invalid(shape: &'static str, message: String) -> MeshError {
    MeshError::InvalidArgument { shape, message }
}

fn check_size(shape: &'static str, name: &str, value: f64) -> Result<(), MeshError> {
    if value.is_finite() && value > 0.0 && value <= MAX_COORDINATE {
        Ok(())
    } else {
        Err(invalid(
            shape,
            format!("{name} must be finite and in (0, {MAX_COORDINATE:e}] (got {value})"),
        ))
    }
}

fn check_count(shape: &'static str, name: &str, value: u32, min: u32) -> Result<(), MeshError> {
    if (min..=MAX_DIVISIONS).contains(&value) {
        Ok(())
    } else {
        Err(invalid(
            shape,
            format!("{name} must be in {min}..={MAX_DIVISIONS} (got {value})"),
        ))
    }
}

fn check_vertex_count(shape: &'static str, count: usize) -> Result<(), MeshError> {
    if count <= MAX_VERTICES {
        Ok(())
    } else {
        Err(invalid(
            shape,
            format!("would need {count} vertices (more than {MAX_VERTICES})"),
        ))
    }
}

/// `(cos, sin)` of step `j` of `n` around a full turn.
fn turn(j: f64, n: usize) -> (f64, f64) {
    let (s, c) = (TAU * j / n as f64).sin_cos();
    (c, s)
}

/// UV sphere about the origin; poles are single vertices (no zero-area triangles).
///
/// `segments` (around the y axis) must be in 3..=4096, `rings` (pole to
/// pole) in 2..=4096; normals are smooth (radial).
pub fn sphere(radius: f64, segments: u32, rings: u32) -> Result<Mesh, MeshError> {
    const S: &str = "sphere";
    check_size(S, "radius", radius)?;
    check_count(S, "segments", segments, MIN_DIVISIONS)?;
    check_count(S, "rings", rings, 2)?;
    let (seg, rings) = (segments as usize, rings as usize);
    let mut dirs = Vec::with_capacity(seg * (rings - 1) + 2);
    dirs.push(DVec3::Y);
    for i in 1..rings {
        let (st, ct) = (PI * i as f64 / rings as f64).sin_cos();
        for j in 0..seg {
            let (c, s) = turn(j as f64, seg);
            dirs.push(DVec3::new(st * c, ct, st * s));
        }
    }
    dirs.push(DVec3::NEG_Y);
    let south = (dirs.len() - 1) as u32;
    // Ring `i` (1..rings) counts from the north pole.
    let ring = |i: usize, j: usize| (1 + (i - 1) * seg + j % seg) as u32;
    let mut triangles = Vec::with_capacity(2 * seg * (rings - 1));
    let mut uvs = Vec::with_capacity(2 * seg * (rings - 1));
    // Longitude and latitude: u = j / segments, v = i / rings (0 at the
    // north pole); a pole corner takes its triangle's middle u.
    let uv = |i: usize, j: f64| DVec2::new(j / seg as f64, i as f64 / rings as f64);
    let mut push = |p: [u32; 3], t: [DVec2; 3]| {
        triangles.push(triangle(p, p));
        uvs.push(t);
    };
    for j in 0..seg {
        let f = j as f64;
        push(
            [0, ring(1, j + 1), ring(1, j)],
            [uv(0, f + 0.5), uv(1, f + 1.0), uv(1, f)],
        );
    }
    for i in 1..rings - 1 {
        for j in 0..seg {
            let (a, b) = (ring(i, j), ring(i, j + 1));
            let (c, d) = (ring(i + 1, j + 1), ring(i + 1, j));
            let f = j as f64;
            let (ta, tb) = (uv(i, f), uv(i, f + 1.0));
            let (tc, td) = (uv(i + 1, f + 1.0), uv(i + 1, f));
            push([a, b, c], [ta, tb, tc]);
            push([a, c, d], [ta, tc, td]);
        }
    }
    for j in 0..seg {
        let f = j as f64;
        push(
            [ring(rings - 1, j), ring(rings - 1, j + 1), south],
            [uv(rings - 1, f), uv(rings - 1, f + 1.0), uv(rings, f + 0.5)],
        );
    }
    Ok(Mesh {
        positions: dirs.iter().map(|&d| d * radius).collect(),
        normals: dirs,
        triangles,
        uvs,
    })
}

/// Centred box: 8 shared positions, 6 flat face normals, 12 triangles.
pub fn cuboid(size: DVec3) -> Result<Mesh, MeshError> {
    const S: &str = "cuboid";
    check_size(S, "size.x", size.x)?;
    check_size(S, "size.y", size.y)?;
    check_size(S, "size.z", size.z)?;
    let half = size * 0.5;
    // Corner `i` has bit 0/1/2 set where its x/y/z is positive.
    let positions = (0..8)
        .map(|i| {
            let sign = |bit: u32| if i & (1 << bit) != 0 { 1.0 } else { -1.0 };
            DVec3::new(sign(0), sign(1), sign(2)) * half
        })
        .collect();
    let corner =
        |s: DVec3| (s.x > 0.0) as u32 | ((s.y > 0.0) as u32) << 1 | ((s.z > 0.0) as u32) << 2;
    let axes = [DVec3::X, DVec3::Y, DVec3::Z];
    let mut normals = Vec::with_capacity(6);
    let mut triangles = Vec::with_capacity(12);
    let mut uvs = Vec::with_capacity(12);
    for axis in 0..3 {
        for sign in [1.0, -1.0] {
            let n = axes[axis] * sign;
            // u × v = n, so u, then v, runs counter-clockwise about n.
            let (u, v) = (axes[(axis + 1) % 3], axes[(axis + 2) % 3] * sign);
            let quad = [n - u - v, n + u - v, n + u + v, n - u + v].map(corner);
            let ni = normals.len() as u32;
            normals.push(n);
            triangles.push(triangle([quad[0], quad[1], quad[2]], [ni; 3]));
            triangles.push(triangle([quad[0], quad[2], quad[3]], [ni; 3]));
            // Each face the whole unit square, u along `u`, v along `v`.
            let [a, b, c, d] =
                [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(x, y)| DVec2::new(x, y));
            uvs.push([a, b, c]);
            uvs.push([a, c, d]);
        }
    }
    Ok(Mesh {
        positions,
        normals,
        triangles,
        uvs,
    })
}

/// Where a profile point's vertices or normals are: a ring of one per
/// segment, a single one, or (normals only) one per fan triangle.
#[derive(Clone, Copy)]
enum Around {
    Ring(u32),
    Single(u32),
    Fan(u32),
}

impl Around {
    /// Index for the corner at azimuth step `corner` of the triangle at step `step`.
    fn at(self, corner: usize, step: usize, seg: usize) -> u32 {
        match self {
            Around::Ring(base) => base + (corner % seg) as u32,
            Around::Single(index) => index,
            Around::Fan(base) => base + step as u32,
        }
    }
}

/// A 2D profile normal `(r, y)` at azimuth `(cos, sin)`.
fn around_y(n: DVec2, (c, s): (f64, f64)) -> DVec3 {
    DVec3::new(n.x * c, n.y, n.x * s)
}

fn push_ring(normals: &mut Vec<DVec3>, n: DVec2, seg: usize) -> Around {
    let base = normals.len() as u32;
    normals.extend((0..seg).map(|j| around_y(n, turn(j as f64, seg))));
    Around::Ring(base)
}

/// Normals at an axis point for the adjacent segment with 2D normal `n` and
/// unit direction `away` (from the axis point to the segment's other end).
/// The surface continues mirrored on the other side of the axis, so a
/// shallow segment meets its mirror image smoothly (normal along ±y), while a
/// steep one makes a cone tip with one normal per fan triangle.
fn pole_normals(normals: &mut Vec<DVec3>, n: DVec2, away: DVec2, seg: usize) -> Around {
    // Cosine of the turn between the segment and its mirror image.
    if 2.0 * away.x * away.x - 1.0 >= CREASE_COS {
        normals.push(DVec3::new(0.0, n.y.signum(), 0.0));
        Around::Single(normals.len() as u32 - 1)
    } else {
        let base = normals.len() as u32;
        normals.extend((0..seg).map(|j| around_y(n, turn(j as f64 + 0.5, seg))));
        Around::Fan(base)
    }
}

/// Surface of revolution of a profile `(r, y)`, r >= 0, about the y axis.
///
/// Profile points with r == 0 lie on the axis and become single vertices
/// (fans), so a profile that starts and ends on the axis gives a closed mesh;
/// a profile whose last point equals its first is a closed loop (a ring,
/// e.g. a torus). Consecutive equal points are skipped. "Zero" and "equal"
/// allow for rounding: up to 1e-9 × the largest coordinate (as from `sin(π)`).
///
/// Convention: list the profile bottom-to-top along the outside, i.e.
/// counter-clockwise around the solid's half cross-section in the r-y plane
/// (r to the right, y up). Walking along it, the outside is on the right, and
/// a segment with unit direction `(dr, dy)` has the outward normal
/// `(dy, -dr)`. A profile listed the other way gives an inside-out mesh
/// (negative volume).
///
/// Normals are smooth from the profile's tangents; where the profile turns
/// by more than 60°, the two sides get separate normals (a crease, e.g. the
/// rim of a cylinder). At an axis point the normal is ±y if the segment is
/// within 30° of horizontal, otherwise the point is a cone tip.
///
/// Errors: fewer than 2 distinct points (3 for a loop), a point not finite,
/// with r < 0 or beyond 1e12, two consecutive points on the axis, `segments`
/// outside 3..=4096.
pub fn revolution(profile: &[DVec2], segments: u32) -> Result<Mesh, MeshError> {
    const S: &str = "revolution";
    check_count(S, "segments", segments, MIN_DIVISIONS)?;
    for (i, &p) in profile.iter().enumerate() {
        if !p.is_finite() {
            return Err(invalid(S, format!("profile point {i} is not finite ({p})")));
        }
        if p.x < 0.0 {
            return Err(invalid(S, format!("profile point {i} has r < 0 ({p})")));
        }
        if p.abs().max_element() > MAX_COORDINATE {
            return Err(invalid(
                S,
                format!(
                    "profile point {i} is farther than {MAX_COORDINATE:e} from the origin ({p})"
                ),
            ));
        }
    }
    // Radii and distances within rounding (e.g. of sin π) count as zero.
    let tolerance = SNAP
        * profile
            .iter()
            .map(|p| p.abs().max_element())
            .fold(0.0, f64::max);
    let same = |a: DVec2, b: DVec2| (a - b).abs().max_element() <= tolerance;
    let mut pts: Vec<(usize, DVec2)> = Vec::with_capacity(profile.len());
    for (i, &p) in profile.iter().enumerate() {
        let p = if p.x <= tolerance {
            DVec2::new(0.0, p.y)
        } else {
            p
        };
        if pts.last().is_none_or(|&(_, q)| !same(p, q)) {
            pts.push((i, p));
        }
    }
    let cyclic = pts.len() > 2 && same(pts[0].1, pts[pts.len() - 1].1);
    if cyclic {
        pts.pop();
    }
    if pts.len() < 2 || (cyclic && pts.len() < 3) {
        return Err(invalid(
            S,
            format!(
                "profile needs at least 2 distinct points (3 for a closed loop), got {}",
                pts.len()
            ),
        ));
    }
    let seg = segments as usize;
    let n = pts.len();
    let nseg = if cyclic { n } else { n - 1 };
    let vertex_count = pts
        .iter()
        .map(|&(_, p)| if p.x == 0.0 { 1 } else { seg })
        .sum();
    check_vertex_count(S, vertex_count)?;

    let mut dirs = Vec::with_capacity(nseg);
    for s in 0..nseg {
        let ((ia, a), (ib, b)) = (pts[s], pts[(s + 1) % n]);
        if a.x == 0.0 && b.x == 0.0 {
            return Err(invalid(
                S,
                format!("profile points {ia} and {ib} both lie on the axis (r = 0)"),
            ));
        }
        let dir = (b - a).try_normalize().ok_or_else(|| {
            invalid(
                S,
                format!("profile points {ia} and {ib} are too close together"),
            )
        })?;
        dirs.push(dir);
    }
    let seg_normal = |s: usize| DVec2::new(dirs[s].y, -dirs[s].x);

    let mut positions = Vec::with_capacity(vertex_count);
    let mut normals = Vec::new();
    let mut at_point = Vec::with_capacity(n); // positions of each point
    let mut below = Vec::with_capacity(n); // normals for the segment ending at the point
    let mut above = Vec::with_capacity(n); // normals for the segment starting at the point
    for (i, &(_, p)) in pts.iter().enumerate() {
        let incoming = if i > 0 {
            Some(i - 1)
        } else if cyclic {
            Some(nseg - 1)
        } else {
            None
        };
        let outgoing = (i < nseg).then_some(i);
        let unused = Around::Single(0);
        if p.x == 0.0 {
            at_point.push(Around::Single(positions.len() as u32));
            positions.push(DVec3::new(0.0, p.y, 0.0));
            below.push(incoming.map_or(unused, |s| {
                pole_normals(&mut normals, seg_normal(s), -dirs[s], seg)
            }));
            above.push(outgoing.map_or(unused, |s| {
                pole_normals(&mut normals, seg_normal(s), dirs[s], seg)
            }));
            continue;
        }
        at_point.push(Around::Ring(positions.len() as u32));
        positions.extend((0..seg).map(|j| {
            let (c, s) = turn(j as f64, seg);
            DVec3::new(p.x * c, p.y, p.x * s)
        }));
        let (b, a) = match (incoming, outgoing) {
            (Some(si), Some(so)) if dirs[si].dot(dirs[so]) >= CREASE_COS => {
                let smooth = (seg_normal(si) + seg_normal(so))
                    .try_normalize()
                    .unwrap_or(seg_normal(so));
                let ring = push_ring(&mut normals, smooth, seg);
                (ring, ring)
            }
            (Some(si), Some(so)) => (
                push_ring(&mut normals, seg_normal(si), seg),
                push_ring(&mut normals, seg_normal(so), seg),
            ),
            (Some(si), None) => (push_ring(&mut normals, seg_normal(si), seg), unused),
            (None, Some(so)) => (unused, push_ring(&mut normals, seg_normal(so), seg)),
            (None, None) => (unused, unused),
        };
        below.push(b);
        above.push(a);
    }

    let mut triangles = Vec::with_capacity(2 * seg * nseg);
    let mut uvs = Vec::with_capacity(2 * seg * nseg);
    for lo in 0..nseg {
        let hi = (lo + 1) % n;
        let (pl, ph, nl, nh) = (at_point[lo], at_point[hi], above[lo], below[hi]);
        // u = azimuth step / segments, v = profile segment / segments of the
        // profile (an axis corner takes its triangle's middle u).
        for j in 0..seg {
            let corner = |r: Around, k: usize| r.at(k, j, seg);
            let f = j as f64;
            let uv = |point: usize, step: f64, r: Around| {
                let step = if matches!(r, Around::Ring(_)) {
                    step
                } else {
                    f + 0.5
                };
                DVec2::new(step / seg as f64, point as f64 / nseg as f64)
            };
            // Quad (U_j, U_j+1, L_j+1, L_j); a pole collapses one of its halves.
            if matches!(ph, Around::Ring(_)) {
                triangles.push(triangle(
                    [corner(ph, j), corner(ph, j + 1), corner(pl, j + 1)],
                    [corner(nh, j), corner(nh, j + 1), corner(nl, j + 1)],
                ));
                uvs.push([
                    uv(lo + 1, f, ph),
                    uv(lo + 1, f + 1.0, ph),
                    uv(lo, f + 1.0, pl),
                ]);
            }
            if matches!(pl, Around::Ring(_)) {
                triangles.push(triangle(
                    [corner(ph, j), corner(pl, j + 1), corner(pl, j)],
                    [corner(nh, j), corner(nl, j + 1), corner(nl, j)],
                ));
                uvs.push([uv(lo + 1, f, ph), uv(lo, f + 1.0, pl), uv(lo, f, pl)]);
            }
        }
    }
    Ok(Mesh {
        positions,
        normals,
        triangles,
        uvs,
    })
}

/// Carries the frame normal `n` from (`p0`, tangent `t0`) to (`p1`, `t1`) by
/// two reflections, which approximates rotation-minimising transport.
fn transport(n: DVec3, t0: DVec3, p0: DVec3, p1: DVec3, t1: DVec3) -> DVec3 {
    let v1 = p1 - p0;
    let c1 = v1.length_squared();
    let n_mirror = n - v1 * (2.0 / c1 * v1.dot(n));
    let t_mirror = t0 - v1 * (2.0 / c1 * v1.dot(t0));
    let v2 = t1 - t_mirror;
    let c2 = v2.length_squared();
    let n1 = if c2 > 1e-300 {
        n_mirror - v2 * (2.0 / c2 * v2.dot(n_mirror))
    } else {
        n_mirror
    };
    (n1 - t1 * n1.dot(t1))
        .try_normalize()
        .unwrap_or_else(|| t1.any_orthonormal_vector())
}

/// A circular section (`radius`, `sides` points) swept along a path with
/// rotation-minimising (parallel-transport) frames.
///
/// `closed_path` joins the last ring to the first (a torus; the frames'
/// total twist is spread evenly so the seam matches); otherwise the two ends
/// are capped with flat fans, so tubes are closed too. Consecutive equal
/// points are skipped (and, for a closed path, trailing copies of the first),
/// "equal" meaning within 1e-9 × the largest coordinate.
/// At each interior point the ring lies in the plane halfway between the two
/// segments and is stretched across the bend (a miter joint, capped at 4×) so
/// the tube keeps its radius; shading normals are the unstretched ring
/// directions.
///
/// Errors: `radius` not in (0, 1e12], `sides` outside 3..=4096, a point not
/// finite or beyond 1e12, fewer than 2 distinct points (3 if closed), a path
/// that doubles back on itself exactly, more than [`MAX_VERTICES`] vertices.
pub fn sweep(
    path: &[DVec3],
    closed_path: bool,
    radius: f64,
    sides: u32,
) -> Result<Mesh, MeshError> {
    sweep_shape("sweep", path, closed_path, radius, sides)
}

fn sweep_shape(
    shape: &'static str,
    path: &[DVec3],
    closed: bool,
    radius: f64,
    sides: u32,
) -> Result<Mesh, MeshError> {
    check_size(shape, "radius", radius)?;
    check_count(shape, "sides", sides, MIN_DIVISIONS)?;
    for (i, &p) in path.iter().enumerate() {
        if !p.is_finite() {
            return Err(invalid(
                shape,
                format!("path point {i} is not finite ({p})"),
            ));
        }
        if p.abs().max_element() > MAX_COORDINATE {
            return Err(invalid(
                shape,
                format!("path point {i} is farther than {MAX_COORDINATE:e} from the origin ({p})"),
            ));
        }
    }
    let tolerance = SNAP
        * path
            .iter()
            .map(|p| p.abs().max_element())
            .fold(0.0, f64::max);
    let same = |a: DVec3, b: DVec3| (a - b).abs().max_element() <= tolerance;
    let mut pts: Vec<(usize, DVec3)> = Vec::with_capacity(path.len());
    for (i, &p) in path.iter().enumerate() {
        if pts.last().is_none_or(|&(_, q)| !same(p, q)) {
            pts.push((i, p));
        }
    }
    while closed && pts.len() > 1 && same(pts[pts.len() - 1].1, pts[0].1) {
        pts.pop();
    }
    let need = if closed { 3 } else { 2 };
    if pts.len() < need {
        return Err(invalid(
            shape,
            format!(
                "path needs at least {need} distinct points, got {}",
                pts.len()
            ),
        ));
    }
    let n = pts.len();
    let sides = sides as usize;
    check_vertex_count(shape, n.saturating_mul(sides).saturating_add(2))?;
    let nseg = if closed { n } else { n - 1 };
    let mut dirs = Vec::with_capacity(nseg);
    for s in 0..nseg {
        let ((ia, a), (ib, b)) = (pts[s], pts[(s + 1) % n]);
        let v = b - a;
        let len2 = v.length_squared();
        if len2 < f64::MIN_POSITIVE {
            return Err(invalid(
                shape,
                format!("path points {ia} and {ib} are too close together"),
            ));
        }
        dirs.push(v / len2.sqrt());
    }

    // Tangent and optional miter (unit bend direction, stretch) at each point.
    let mut tangents = Vec::with_capacity(n);
    let mut miters = Vec::with_capacity(n);
    for (i, &(orig, _)) in pts.iter().enumerate() {
        let joint = if closed {
            Some(((i + n - 1) % n, i))
        } else if i > 0 && i < n - 1 {
            Some((i - 1, i))
        } else {
            None
        };
        let Some((si, so)) = joint else {
            tangents.push(dirs[if i == 0 { 0 } else { nseg - 1 }]);
            miters.push(None);
            continue;
        };
        let (din, dout) = (dirs[si], dirs[so]);
        if din.dot(dout) <= -1.0 + 1e-12 {
            return Err(invalid(
                shape,
                format!("path doubles back on itself at point {orig}"),
            ));
        }
        let t = (din + dout).normalize();
        tangents.push(t);
        miters.push(
            (dout - din)
                .try_normalize()
                .map(|bend| (bend, 1.0 / t.dot(din).max(MITER_MIN_COS))),
        );
    }

    let mut frames = Vec::with_capacity(n);
    frames.push(tangents[0].any_orthonormal_vector());
    for i in 1..n {
        frames.push(transport(
            frames[i - 1],
            tangents[i - 1],
            pts[i - 1].1,
            pts[i].1,
            tangents[i],
        ));
    }
    if closed {
        let back = transport(
            frames[n - 1],
            tangents[n - 1],
            pts[n - 1].1,
            pts[0].1,
            tangents[0],
        );
        let twist = tangents[0]
            .dot(frames[0].cross(back))
            .atan2(frames[0].dot(back));
        for (i, frame) in frames.iter_mut().enumerate().skip(1) {
            *frame = DQuat::from_axis_angle(tangents[i], -twist * i as f64 / n as f64) * *frame;
        }
    }

    let mut positions = Vec::with_capacity(n * sides + 2);
    let mut normals = Vec::with_capacity(n * sides + 2);
    for (i, &(_, p)) in pts.iter().enumerate() {
        let (t, u) = (tangents[i], frames[i]);
        let v = t.cross(u);
        for k in 0..sides {
            let (c, s) = turn(k as f64, sides);
            let out = u * c + v * s;
            let stretched = match miters[i] {
                Some((bend, scale)) => out + bend * ((scale - 1.0) * out.dot(bend)),
                None => out,
            };
            normals.push(out);
            positions.push(p + stretched * radius);
        }
    }
    let ring = |i: usize, k: usize| (i * sides + k % sides) as u32;
    let mut triangles = Vec::with_capacity(2 * sides * (nseg + 1));
    let mut uvs = Vec::with_capacity(2 * sides * (nseg + 1));
    // u along the path (segment / segments), v around the tube (side /
    // sides); a cap is the disc u, v = 0.5 + 0.5 (cos, sin) of the side.
    let tube = |s: usize, k: usize| DVec2::new(s as f64 / nseg as f64, k as f64 / sides as f64);
    for s in 0..nseg {
        let (i, j) = (s, (s + 1) % n);
        for k in 0..sides {
            let (a, b, c, d) = (ring(i, k), ring(i, k + 1), ring(j, k + 1), ring(j, k));
            triangles.push(triangle([a, b, c], [a, b, c]));
            triangles.push(triangle([a, c, d], [a, c, d]));
            let (ta, tb, tc, td) = (
                tube(s, k),
                tube(s, k + 1),
                tube(s + 1, k + 1),
                tube(s + 1, k),
            );
            uvs.push([ta, tb, tc]);
            uvs.push([ta, tc, td]);
        }
    }
    if !closed {
        let disc = |k: usize| {
            let (c, s) = turn(k as f64, sides);
            DVec2::new(0.5 + 0.5 * c, 0.5 + 0.5 * s)
        };
        for (i, outward, flip) in [(0, -tangents[0], true), (n - 1, tangents[n - 1], false)] {
            let centre = positions.len() as u32;
            positions.push(pts[i].1);
            normals.push(outward);
            for k in 0..sides {
                let ((a, ta), (b, tb)) = if flip {
                    ((ring(i, k + 1), disc(k + 1)), (ring(i, k), disc(k)))
                } else {
                    ((ring(i, k), disc(k)), (ring(i, k + 1), disc(k + 1)))
                };
                triangles.push(triangle([centre, a, b], [centre; 3]));
                uvs.push([DVec2::splat(0.5), ta, tb]);
            }
        }
    }
    Ok(Mesh {
        positions,
        normals,
        triangles,
        uvs,
    })
}

/// Ring torus about the y axis: a tube of radius `minor` swept along a circle
/// of radius `major` in the xz-plane (see [`sweep`]).
///
/// Needs 0 < `minor` < `major`; `segments` (around the circle) and `sides`
/// (around the tube) in 3..=4096.
pub fn torus(major: f64, minor: f64, segments: u32, sides: u32) -> Result<Mesh, MeshError> {
    const S: &str = "torus";
    check_size(S, "major radius", major)?;
    check_size(S, "minor radius", minor)?;
    if minor >= major {
        return Err(invalid(
            S,
            format!("minor radius must be smaller than the major radius (got {minor} >= {major})"),
        ));
    }
    check_count(S, "segments", segments, MIN_DIVISIONS)?;
    let seg = segments as usize;
    let path: Vec<DVec3> = (0..seg)
        .map(|i| {
            let (c, s) = turn(i as f64, seg);
            DVec3::new(major * c, 0.0, major * s)
        })
        .collect();
    sweep_shape(S, &path, true, minor, sides)
}

/// Points of a right-handed helix about +y, starting at (`helix_radius`, 0, 0)
/// and rising `pitch` per turn, for `turns` turns (a path for [`sweep`]).
///
/// The steps are spread evenly, at least `steps_per_turn` (3..=4096) per
/// turn; `helix_radius`, `pitch` and `turns` must be finite and > 0.
pub fn helix_path(
    helix_radius: f64,
    pitch: f64,
    turns: f64,
    steps_per_turn: u32,
) -> Result<Vec<DVec3>, MeshError> {
    const S: &str = "helix";
    check_size(S, "helix radius", helix_radius)?;
    check_size(S, "pitch", pitch)?;
    check_size(S, "turns", turns)?;
    check_count(S, "steps per turn", steps_per_turn, MIN_DIVISIONS)?;
    let steps = (turns * steps_per_turn as f64).ceil();
    if steps >= MAX_VERTICES as f64 {
        return Err(invalid(
            S,
            format!("would need {steps} path points (more than {MAX_VERTICES})"),
        ));
    }
    let steps = (steps as usize).max(1);
    Ok((0..=steps)
        .map(|i| {
            let f = turns * i as f64 / steps as f64;
            let (s, c) = (TAU * f).sin_cos();
            DVec3::new(helix_radius * c, pitch * f, -helix_radius * s)
        })
        .collect())
}

/// A helix tube (classic "spring"): [`helix_path`] swept with `tube_radius`
/// and `sides` (see [`sweep`]), ends capped.
///
/// The tube must be thinner than the helix radius and must not touch the
/// next coil (when there is more than one turn).
pub fn helix(
    helix_radius: f64,
    pitch: f64,
    turns: f64,
    steps_per_turn: u32,
    tube_radius: f64,
    sides: u32,
) -> Result<Mesh, MeshError> {
    const S: &str = "helix";
    let path = helix_path(helix_radius, pitch, turns, steps_per_turn)?;
    check_size(S, "tube radius", tube_radius)?;
    if tube_radius >= helix_radius {
        return Err(invalid(
            S,
            format!("tube radius must be smaller than the helix radius (got {tube_radius} >= {helix_radius})"),
        ));
    }
    // Vertical extent of the tilted tube's section against the coil spacing.
    let tilt_cos = TAU * helix_radius / (TAU * helix_radius).hypot(pitch);
    if turns > 1.0 && 2.0 * tube_radius / tilt_cos >= pitch {
        return Err(invalid(
            S,
            format!("tube radius {tube_radius} is too thick for pitch {pitch} (coils would touch)"),
        ));
    }
    sweep_shape(S, &path, false, tube_radius, sides)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn corners(m: &Mesh, t: &MeshTriangle) -> [DVec3; 3] {
        t.positions.map(|i| m.positions[i as usize])
    }

    /// Unnormalised face normal (twice the area).
    fn face_normal(m: &Mesh, t: &MeshTriangle) -> DVec3 {
        let [a, b, c] = corners(m, t);
        (b - a).cross(c - a)
    }

    fn centroid(m: &Mesh, t: &MeshTriangle) -> DVec3 {
        let [a, b, c] = corners(m, t);
        (a + b + c) / 3.0
    }

    /// What every generated mesh must satisfy.
    fn check_solid(m: &Mesh, what: &str) {
        assert!(!m.triangles.is_empty(), "{what}: no triangles");
        for t in &m.triangles {
            assert!(
                t.positions
                    .iter()
                    .all(|&i| (i as usize) < m.positions.len()),
                "{what}"
            );
            assert!(
                t.normals.iter().all(|&i| (i as usize) < m.normals.len()),
                "{what}"
            );
            assert_eq!(t.material, 0, "{what}");
        }
        assert!(
            m.positions.iter().all(|p| p.is_finite()),
            "{what}: non-finite position"
        );
        assert!(m.is_closed(), "{what}: not closed");
        assert!(
            m.signed_volume() > 0.0,
            "{what}: volume {}",
            m.signed_volume()
        );
        let scale = m.positions.iter().map(|p| p.length()).fold(0.0, f64::max);
        for t in &m.triangles {
            let fnorm = face_normal(m, t);
            // No zero-area (or near-zero) triangles.
            assert!(
                fnorm.length() > 1e-9 * scale * scale,
                "{what}: degenerate {t:?}"
            );
            let unit = fnorm.normalize();
            for &ni in &t.normals {
                let n = m.normals[ni as usize];
                assert!(
                    (n.length() - 1.0).abs() < 1e-9,
                    "{what}: normal {n} not unit"
                );
                assert!(
                    n.dot(unit) > 0.0,
                    "{what}: normal {n} faces away from {unit}"
                );
            }
        }
    }

    /// Outward orientation for a convex mesh around `centre`.
    fn check_convex_outward(m: &Mesh, centre: DVec3, what: &str) {
        for t in &m.triangles {
            let d = face_normal(m, t).dot(centroid(m, t) - centre);
            assert!(d > 0.0, "{what}: triangle {t:?} faces inward");
        }
    }

    fn rel_err(value: f64, exact: f64) -> f64 {
        (value - exact).abs() / exact
    }

    #[test]
    fn generated_meshes_have_texture_coordinates_at_every_corner() {
        let meshes = [
            ("sphere", sphere(1.0, 8, 4).unwrap()),
            ("box", cuboid(DVec3::ONE).unwrap()),
            ("torus", torus(1.0, 0.25, 8, 6).unwrap()),
            (
                "tube",
                sweep(
                    &[DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0)],
                    false,
                    0.1,
                    6,
                )
                .unwrap(),
            ),
            (
                "revolution",
                revolution(
                    &[
                        DVec2::new(0.0, 0.0),
                        DVec2::new(1.0, 0.0),
                        DVec2::new(1.0, 1.0),
                        DVec2::new(0.0, 1.0),
                    ],
                    8,
                )
                .unwrap(),
            ),
        ];
        for (name, m) in meshes {
            assert_eq!(m.uvs.len(), m.triangles.len(), "{name}");
            for uv in m.uvs.iter().flatten() {
                assert!(
                    (0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y),
                    "{name}: {uv}"
                );
            }
        }
        // The sphere's seam: the last segment runs to u = 1, not back to 0.
        let s = sphere(1.0, 8, 4).unwrap();
        assert!(s.uvs.iter().flatten().any(|uv| uv.x == 1.0));
        // Latitude: v = 0 at the north pole (+y), 1 at the south.
        for (t, uv) in s.triangles.iter().zip(&s.uvs) {
            for (&p, c) in t.positions.iter().zip(uv) {
                let y = s.positions[p as usize].y.clamp(-1.0, 1.0);
                assert!((c.y - y.acos() / PI).abs() < 1e-9, "{y} {c}");
            }
        }
    }

    #[test]
    fn sphere_is_closed_outward_and_converges() {
        let r = 1.7;
        let exact = 4.0 / 3.0 * PI * r * r * r;
        let mut last = f64::INFINITY;
        for (seg, rings) in [(3, 2), (8, 4), (32, 16), (128, 64), (256, 128)] {
            let m = sphere(r, seg, rings).unwrap();
            check_solid(&m, "sphere");
            check_convex_outward(&m, DVec3::ZERO, "sphere");
            assert_eq!(m.positions.len(), seg as usize * (rings as usize - 1) + 2);
            assert_eq!(m.triangles.len(), 2 * seg as usize * (rings as usize - 1));
            let err = rel_err(m.signed_volume(), exact);
            assert!(
                err < last,
                "sphere {seg}x{rings}: error {err} did not shrink"
            );
            last = err;
        }
        // 256 x 128: the inscribed polyhedron is within 0.05 % of 4/3 π r³.
        assert!(last < 5e-4, "sphere volume error {last}");
    }

    #[test]
    fn cuboid_is_exact() {
        let size = DVec3::new(2.0, 3.0, 0.5);
        let m = cuboid(size).unwrap();
        check_solid(&m, "cuboid");
        check_convex_outward(&m, DVec3::ZERO, "cuboid");
        assert_eq!(
            (m.positions.len(), m.normals.len(), m.triangles.len()),
            (8, 6, 12)
        );
        assert!((m.signed_volume() - 3.0).abs() < 1e-12);
        // Each flat normal is the face's own normal.
        for t in &m.triangles {
            let n = m.normals[t.normals[0] as usize];
            assert!((face_normal(&m, t).normalize() - n).length() < 1e-12);
        }
    }

    #[test]
    fn torus_is_closed_outward_and_converges() {
        let (big, small) = (2.0, 0.5);
        let exact = 2.0 * PI * PI * big * small * small;
        let mut last = f64::INFINITY;
        for (seg, sides) in [(3, 3), (12, 6), (48, 24), (96, 48), (384, 192)] {
            let m = torus(big, small, seg, sides).unwrap();
            check_solid(&m, "torus");
            // Outward from the core (the regular polygon the tube follows).
            let n = seg as usize;
            let core: Vec<DVec3> = (0..n)
                .map(|i| {
                    let (s, c) = (TAU * i as f64 / n as f64).sin_cos();
                    DVec3::new(big * c, 0.0, big * s)
                })
                .collect();
            for t in &m.triangles {
                let c = centroid(&m, t);
                let nearest = (0..n)
                    .map(|i| {
                        let (a, b) = (core[i], core[(i + 1) % n]);
                        let f = ((c - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                        a + (b - a) * f
                    })
                    .min_by(|p, q| (c - *p).length().total_cmp(&(c - *q).length()))
                    .unwrap();
                assert!(
                    face_normal(&m, t).dot(c - nearest) > 0.0,
                    "torus: inward {t:?}"
                );
            }
            let err = rel_err(m.signed_volume(), exact);
            assert!(
                err < last,
                "torus {seg}x{sides}: error {err} did not shrink"
            );
            last = err;
        }
        // 384 x 192: within 0.05 % of 2 π² R r².
        assert!(last < 5e-4, "torus volume error {last}");
    }

    #[test]
    fn straight_tube_volume_is_an_exact_prism() {
        let (r, len, sides) = (0.3, 4.0, 12);
        let m = sweep(&[DVec3::ZERO, DVec3::new(0.0, 0.0, len)], false, r, sides).unwrap();
        check_solid(&m, "tube");
        check_convex_outward(&m, DVec3::new(0.0, 0.0, len / 2.0), "tube");
        let n = sides as f64;
        let exact = n / 2.0 * (TAU / n).sin() * r * r * len;
        assert!(rel_err(m.signed_volume(), exact) < 1e-12);
    }

    #[test]
    fn helix_spring_is_closed_and_has_tube_volume() {
        let (hr, pitch, turns, tube) = (1.0, 0.6, 3.5, 0.12);
        let path = helix_path(hr, pitch, turns, 64).unwrap();
        assert!((path[0] - DVec3::new(hr, 0.0, 0.0)).length() < 1e-12);
        let top = path[path.len() - 1];
        assert!((top.y - pitch * turns).abs() < 1e-12);
        // Right-handed about +y: a quarter turn goes from +x to -z.
        let quarter = helix_path(hr, pitch, 0.25, 4).unwrap();
        assert!((quarter[1] - DVec3::new(0.0, pitch / 4.0, -hr)).length() < 1e-12);
        let m = helix(hr, pitch, turns, 64, tube, 24).unwrap();
        check_solid(&m, "helix");
        // Volume ≈ polygonal tube section × path length (Pappus), within 1 %.
        let length: f64 = path.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        let exact = 12.0 * (TAU / 24.0).sin() * tube * tube * length;
        assert!(
            rel_err(m.signed_volume(), exact) < 0.01,
            "{}",
            m.signed_volume()
        );
        assert!(helix(hr, 0.2, 3.0, 32, 0.12, 8).is_err(), "coils touch");
        assert!(
            helix(hr, pitch, 3.0, 32, 1.5, 8).is_err(),
            "tube fatter than helix"
        );
    }

    #[test]
    fn bent_and_closed_sweeps() {
        let l_path = [
            DVec3::ZERO,
            DVec3::X * 2.0,
            DVec3::new(2.0, 2.0, 0.0),
            DVec3::new(2.0, 2.0, 2.0),
        ];
        check_solid(&sweep(&l_path, false, 0.25, 16).unwrap(), "L tube");
        // A non-planar closed loop: the frames' twist must be spread so that the
        // seam quads are no longer than the others.
        let loop_path: Vec<DVec3> = (0..96)
            .map(|i| {
                let a = TAU * i as f64 / 96.0;
                DVec3::new(2.0 * a.cos(), 0.8 * (2.0 * a).sin(), 2.0 * a.sin())
            })
            .collect();
        let sides = 12;
        let m = sweep(&loop_path, true, 0.2, sides).unwrap();
        check_solid(&m, "saddle loop");
        let n = loop_path.len();
        let longest = |i: usize| {
            let j = (i + 1) % n;
            (0..sides as usize)
                .map(|k| {
                    (m.positions[j * sides as usize + k] - m.positions[i * sides as usize + k])
                        .length()
                })
                .fold(0.0, f64::max)
        };
        let typical = longest(n / 2);
        assert!(
            longest(n - 1) < 1.05 * typical,
            "seam {} vs {typical}",
            longest(n - 1)
        );
    }

    #[test]
    fn random_sweeps_stay_solid() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for _ in 0..40 {
            let mut p = DVec3::ZERO;
            let mut dir = DVec3::X;
            let mut path = vec![p];
            for _ in 0..rng.random_range(1..12) {
                // Turn by less than 90° per step.
                let jitter = DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                dir = (dir + jitter * 0.9).normalize();
                p += dir * rng.random_range(0.5..2.0);
                path.push(p);
            }
            let m = sweep(&path, false, 0.1, rng.random_range(3..20)).unwrap();
            assert!(m.is_closed());
            assert!(m.signed_volume() > 0.0);
            assert!(m.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-9));
        }
    }

    #[test]
    fn revolution_closed_profiles() {
        let vase = [
            DVec2::new(0.0, 0.0),
            DVec2::new(0.6, 0.0),
            DVec2::new(0.8, 0.3),
            DVec2::new(0.5, 1.0),
            DVec2::new(0.35, 1.4),
            DVec2::new(0.45, 1.8),
            DVec2::new(0.0, 1.8),
        ];
        check_solid(&revolution(&vase, 32).unwrap(), "vase");
        let spindle = [
            DVec2::new(0.0, -1.0),
            DVec2::new(0.5, 0.0),
            DVec2::new(0.0, 1.0),
        ];
        let m = revolution(&spindle, 24).unwrap();
        check_solid(&m, "spindle");
        check_convex_outward(&m, DVec3::ZERO, "spindle");
        assert_eq!(m.positions.len(), 24 + 2);

        // Cylinder: exactly a prism over a regular n-gon, with creased rims.
        let (r, h, n) = (1.5, 2.0, 20u32);
        let cyl = [
            DVec2::ZERO,
            DVec2::new(r, 0.0),
            DVec2::new(r, h),
            DVec2::new(0.0, h),
        ];
        let m = revolution(&cyl, n).unwrap();
        check_solid(&m, "cylinder");
        let nf = n as f64;
        let exact = nf / 2.0 * (TAU / nf).sin() * r * r * h;
        assert!(rel_err(m.signed_volume(), exact) < 1e-12);
        for t in &m.triangles {
            let f = face_normal(&m, t).normalize();
            for &ni in &t.normals {
                // Facets of the side are cos(π/n) off the radial normal.
                assert!(m.normals[ni as usize].dot(f) > 0.98, "crease not kept");
            }
        }

        // A semicircle converges to the sphere.
        let exact = 4.0 / 3.0 * PI;
        let mut last = f64::INFINITY;
        for k in [4, 16, 64, 256] {
            let profile: Vec<DVec2> = (0..=k)
                .map(|i| {
                    let a = PI * i as f64 / k as f64;
                    DVec2::new(a.sin().abs(), -a.cos())
                })
                .collect();
            let m = revolution(&profile, 2 * k as u32).unwrap();
            check_solid(&m, "semicircle");
            let err = rel_err(m.signed_volume(), exact);
            assert!(err < last);
            last = err;
        }
        assert!(last < 1e-3);

        // A closed loop (last point = first) gives a ring torus.
        let loop_profile: Vec<DVec2> = (0..=64)
            .map(|i| {
                let (s, c) = (TAU * i as f64 / 64.0).sin_cos();
                DVec2::new(2.0 + 0.5 * c, 0.5 * s)
            })
            .collect();
        let m = revolution(&loop_profile, 128).unwrap();
        check_solid(&m, "revolved ring");
        // 64-gon section, 128 segments: about 0.2 % below 2 π² R r².
        let err = rel_err(m.signed_volume(), 2.0 * PI * PI * 2.0 * 0.25);
        assert!(err < 3e-3, "revolved ring volume error {err}");

        // Listed top-to-bottom it is inside out.
        let reversed: Vec<DVec2> = spindle.iter().rev().copied().collect();
        assert!(revolution(&reversed, 8).unwrap().signed_volume() < 0.0);
    }

    #[test]
    fn generator_errors_are_one_line() {
        let errors = [
            sphere(-1.0, 8, 4).unwrap_err(),
            sphere(f64::NAN, 8, 4).unwrap_err(),
            sphere(1.0, 2, 4).unwrap_err(),
            sphere(1.0, 8, 1).unwrap_err(),
            sphere(1.0, 5000, 4).unwrap_err(),
            cuboid(DVec3::new(1.0, 0.0, 1.0)).unwrap_err(),
            cuboid(DVec3::new(1.0, f64::INFINITY, 1.0)).unwrap_err(),
            torus(1.0, 1.0, 8, 8).unwrap_err(),
            torus(2.0, 1.0, 8, 2).unwrap_err(),
            revolution(&[DVec2::new(1.0, 0.0)], 8).unwrap_err(),
            revolution(&[DVec2::new(-1.0, 0.0), DVec2::new(1.0, 1.0)], 8).unwrap_err(),
            revolution(&[DVec2::new(f64::NAN, 0.0), DVec2::new(1.0, 1.0)], 8).unwrap_err(),
            revolution(
                &[DVec2::ZERO, DVec2::new(0.0, 1.0), DVec2::new(1.0, 1.0)],
                8,
            )
            .unwrap_err(),
            revolution(&[DVec2::ZERO, DVec2::new(1.0, 1.0)], 2).unwrap_err(),
            sweep(&[DVec3::ZERO, DVec3::X, DVec3::ZERO], false, 0.1, 8).unwrap_err(),
            sweep(&[DVec3::ZERO, DVec3::ZERO], false, 0.1, 8).unwrap_err(),
            sweep(&[DVec3::ZERO, DVec3::X], true, 0.1, 8).unwrap_err(),
            sweep(&[DVec3::ZERO, DVec3::X], false, 0.0, 8).unwrap_err(),
            sweep(&[DVec3::ZERO, DVec3::splat(f64::NAN)], false, 0.1, 8).unwrap_err(),
            sweep(&[DVec3::ZERO, DVec3::X * 1e13], false, 0.1, 8).unwrap_err(),
            helix_path(1.0, 0.5, 1e9, 64).unwrap_err(),
            helix_path(1.0, -0.5, 2.0, 64).unwrap_err(),
        ];
        for e in errors {
            let text = e.to_string();
            assert!(!text.contains('\n') && text.contains(": "), "{text}");
        }
        assert_eq!(
            sphere(1.0, 2, 4).unwrap_err().to_string(),
            "sphere: segments must be in 3..=4096 (got 2)"
        );
        assert!(sweep(&[DVec3::ZERO, DVec3::X, DVec3::ZERO], false, 0.1, 8)
            .unwrap_err()
            .to_string()
            .contains("doubles back"));
        // Consecutive duplicates are skipped, not errors.
        let m = sweep(
            &[DVec3::ZERO, DVec3::ZERO, DVec3::X, DVec3::X],
            false,
            0.1,
            8,
        )
        .unwrap();
        check_solid(&m, "deduplicated tube");
    }

    #[test]
    fn closedness_and_volume_edge_cases() {
        assert!(!Mesh::default().is_closed());
        assert_eq!(Mesh::default().signed_volume(), 0.0);
        let mut m = cuboid(DVec3::ONE).unwrap();
        m.triangles.pop();
        assert!(!m.is_closed());
        let mut m = cuboid(DVec3::ONE).unwrap();
        m.triangles[0].positions.swap(0, 1);
        assert!(!m.is_closed());
        m.triangles[0].positions = [0, 0, 1];
        assert!(!m.is_closed());
        m.triangles[0].positions = [0, 1, 99];
        assert!(!m.is_closed());
        let _ = m.signed_volume(); // out-of-range index skipped, no panic
    }
}
