//! Patches to triangles: uniform at a fixed level, or adaptive by de
//! Casteljau subdivision until each sub-patch is flat to a tolerance in
//! world units or in pixels of the projected image; crack-free either way.
//!
//! Each patch is cut into a quadtree of sub-patches on the dyadic grid of
//! parameters k / 2^[`MAX_DEPTH`]. A sub-patch stops splitting when its
//! control points lie within the tolerance of the plane of its corners and
//! its border curves within the tolerance of their chords
//! ([`Patch::flatness`]; planarity alone would pass a flat sub-patch that
//! bulges within its plane). Its polygon is then drawn flat.
//!
//! No cracks: neighbouring sub-patches may stop at different depths, which
//! would leave T-junctions. So each sub-patch's polygon takes, besides its
//! corners, every corner of the finer sub-patches lying on its sides (the
//! edges are stitched), and is fanned from its centre. Across patches, two
//! patches whose borders have bit-equal control points share one edge: its
//! vertex parameters are the union of both sides', and every vertex on a
//! patch border is evaluated from that border curve alone, in one canonical
//! direction, so both patches get bit-identical vertices. Shared vertices
//! then make shared triangle edges, which exact rasterizers cover exactly
//! once.
//!
//! Tolerances in pixels are turned into world units per sub-patch with the
//! largest pixels-per-unit scale of the projection over its control points
//! (a sub-patch with a point at or behind the eye plane is split to the
//! depth limit).

use std::collections::{BTreeSet, HashMap};

use glam::{DMat4, DVec3, DVec4};

use super::bezier::{curve, Patch};
use super::PatchError;
use crate::scene::mesh::{Mesh, MeshTriangle};

/// Deepest subdivision: 2^8 = 256 steps along each patch parameter.
pub const MAX_DEPTH: u32 = 8;
/// Parameter grid steps per patch side.
const R: u32 = 1 << MAX_DEPTH;
/// Most triangles one tessellation may make.
pub const MAX_TRIANGLES: usize = 4_000_000;

/// Where the flatness tolerance is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Object-space units.
    World,
    /// Pixels of the projected image (needs a [`View`]).
    Pixels,
}

/// How patches are cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tessellation {
    /// Every patch into 2^level × 2^level quads (the baseline).
    Uniform { level: u32 },
    /// Subdivide until flat within `tolerance`.
    Adaptive { tolerance: f64, units: Units },
}

/// The projection a pixel tolerance is measured through.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Object space to clip space (camera × object transform).
    pub clip_from_object: DMat4,
    /// Viewport width and height in pixels.
    pub viewport: [f64; 2],
}

impl View {
    /// An upper bound on how many pixels one object unit spans near `p`
    /// (the Frobenius norm of the projection's Jacobian there); infinite at
    /// or behind the eye plane.
    pub fn pixels_per_unit(&self, p: DVec3) -> f64 {
        let m = &self.clip_from_object;
        let c = *m * DVec4::new(p.x, p.y, p.z, 1.0);
        let w_row = m.row(3).truncate();
        let eye_plane = 1e-12 * (w_row.length() * p.length() + m.row(3).w.abs());
        if c.w.is_nan() || c.w <= eye_plane {
            return f64::INFINITY;
        }
        let jx = (m.row(0).truncate() - w_row * (c.x / c.w)) * (0.5 * self.viewport[0] / c.w);
        let jy = (m.row(1).truncate() - w_row * (c.y / c.w)) * (0.5 * self.viewport[1] / c.w);
        (jx.length_squared() + jy.length_squared()).sqrt()
    }
}

/// A tessellation: the mesh, and where each triangle lies in its patch's
/// parameters (grid units of 1 / 2^[`MAX_DEPTH`]).
#[derive(Clone, Debug, Default)]
pub struct Tessellated {
    pub mesh: Mesh,
    /// Patch index and (u, v) of each triangle's corners, as in `mesh`
    /// (before zero-area triangles at collapsed borders were dropped).
    pub uv_triangles: Vec<(u32, [[u32; 2]; 3])>,
    /// Sub-patches drawn.
    pub leaves: usize,
    /// Deepest subdivision reached.
    pub depth: u32,
    /// Shallowest leaf.
    pub min_depth: u32,
}

/// A sub-patch's parameter rectangle: u0, u1, v0, v1 in grid units.
type Rect = [u32; 4];

/// A patch border in canonical form: its control points' bits, ordered so
/// that both patches sharing it produce the same key.
type EdgeKey = [[u64; 3]; 4];

fn bits(c: &[DVec3; 4]) -> EdgeKey {
    c.map(|q| [q.x.to_bits(), q.y.to_bits(), q.z.to_bits()])
}

/// The canonical key of a border curve and whether it runs reversed.
fn canonical(c: &[DVec3; 4]) -> (EdgeKey, bool) {
    let fwd = bits(c);
    let mut rev = fwd;
    rev.reverse();
    if rev < fwd {
        (rev, true)
    } else {
        (fwd, false)
    }
}

/// Tessellates `patches`; `view` is needed for a tolerance in pixels.
pub fn tessellate(
    patches: &[Patch],
    how: &Tessellation,
    view: Option<&View>,
) -> Result<Tessellated, PatchError> {
    let tolerance = |sub: &Patch| -> f64 {
        match how {
            Tessellation::Uniform { .. } => 0.0,
            Tessellation::Adaptive {
                tolerance,
                units: Units::World,
            } => *tolerance,
            Tessellation::Adaptive {
                tolerance,
                units: Units::Pixels,
            } => {
                let view = view.expect("a pixel tolerance needs a view");
                let s = sub
                    .p
                    .iter()
                    .flatten()
                    .map(|q| view.pixels_per_unit(*q))
                    .fold(0.0, f64::max);
                *tolerance / s
            }
        }
    };
    if let Tessellation::Uniform { level } = how {
        if *level > MAX_DEPTH {
            return Err(PatchError::Invalid(format!(
                "level {level} is above the deepest subdivision, {MAX_DEPTH}"
            )));
        }
    }
    for (i, p) in patches.iter().enumerate() {
        if !p.is_finite() {
            return Err(PatchError::Invalid(format!(
                "patch {i} has a control point that is not finite"
            )));
        }
    }
    // Phase 1: the quadtree leaves of every patch.
    let mut leaves: Vec<Vec<Rect>> = Vec::with_capacity(patches.len());
    let mut depth = 0;
    let mut min_depth = u32::MAX;
    let mut count = 0usize;
    for p in patches {
        let mut out = Vec::new();
        let mut stack = vec![(*p, [0, R, 0, R], 0u32)];
        while let Some((sub, rect, d)) = stack.pop() {
            let split = match how {
                Tessellation::Uniform { level } => d < *level,
                Tessellation::Adaptive { .. } => d < MAX_DEPTH && sub.flatness() > tolerance(&sub),
            };
            if !split {
                depth = depth.max(d);
                min_depth = min_depth.min(d);
                out.push(rect);
                continue;
            }
            let [u0, u1, v0, v1] = rect;
            let (um, vm) = ((u0 + u1) / 2, (v0 + v1) / 2);
            let (a, b) = sub.split_u();
            let (a0, a1) = a.split_v();
            let (b0, b1) = b.split_v();
            stack.push((a0, [u0, um, v0, vm], d + 1));
            stack.push((a1, [u0, um, vm, v1], d + 1));
            stack.push((b0, [um, u1, v0, vm], d + 1));
            stack.push((b1, [um, u1, vm, v1], d + 1));
        }
        count += out.len();
        if count * 2 > MAX_TRIANGLES {
            return Err(PatchError::Invalid(format!(
                "the tessellation would make more than {MAX_TRIANGLES} triangles"
            )));
        }
        leaves.push(out);
    }
    // Vertices on each grid line: `rows[u]` holds the v of every vertex on
    // the line u = const, `cols[v]` the u of every vertex on v = const.
    type Lines = HashMap<u32, BTreeSet<u32>>;
    let mut lines: Vec<(Lines, Lines)> = leaves
        .iter()
        .map(|ls| {
            let (mut rows, mut cols) = (Lines::new(), Lines::new());
            for &[u0, u1, v0, v1] in ls {
                for (u, v) in [(u0, v0), (u1, v0), (u1, v1), (u0, v1)] {
                    rows.entry(u).or_default().insert(v);
                    cols.entry(v).or_default().insert(u);
                }
            }
            (rows, cols)
        })
        .collect();
    // Phase 2: union the vertex parameters of shared borders.
    let keys: Vec<[(EdgeKey, bool); 4]> = patches
        .iter()
        .map(|p| p.edges().map(|e| canonical(&e)))
        .collect();
    let side_set = |l: &(Lines, Lines), side: usize| -> Vec<u32> {
        let (rows, cols) = l;
        let set = match side {
            0 => cols.get(&0),
            1 => rows.get(&R),
            2 => cols.get(&R),
            _ => rows.get(&0),
        };
        set.map(|s| s.iter().copied().collect()).unwrap_or_default()
    };
    let mut shared: HashMap<EdgeKey, BTreeSet<u32>> = HashMap::new();
    for (pi, l) in lines.iter().enumerate() {
        for (side, &(key, rev)) in keys[pi].iter().enumerate() {
            let entry = shared.entry(key).or_default();
            for k in side_set(l, side) {
                entry.insert(if rev { R - k } else { k });
            }
        }
    }
    for (pi, (rows, cols)) in lines.iter_mut().enumerate() {
        for (side, &(key, rev)) in keys[pi].iter().enumerate() {
            let set = rows_or_cols(rows, cols, side);
            for &t in &shared[&key] {
                set.insert(if rev { R - t } else { t });
            }
        }
    }
    // Phase 3: vertices and fans.
    let mut out = Tessellated {
        depth,
        min_depth: min_depth.min(depth),
        ..Default::default()
    };
    let mut positions: HashMap<[u64; 3], u32> = HashMap::new();
    for (pi, p) in patches.iter().enumerate() {
        let edges = p.edges();
        let canon: Vec<[DVec3; 4]> = edges
            .iter()
            .zip(&keys[pi])
            .map(|(e, (_, rev))| {
                let mut c = *e;
                if *rev {
                    c.reverse();
                }
                c
            })
            .collect();
        let (rows, cols) = &lines[pi];
        let mut normals: HashMap<[u32; 2], u32> = HashMap::new();
        let mut vertex = |out: &mut Tessellated, [u, v]: [u32; 2]| -> (u32, u32) {
            let on_side = |side: usize, k: u32| {
                let t = if keys[pi][side].1 { R - k } else { k };
                curve(&canon[side], f64::from(t) / f64::from(R))
            };
            let q = if v == 0 {
                on_side(0, u)
            } else if u == R {
                on_side(1, v)
            } else if v == R {
                on_side(2, u)
            } else if u == 0 {
                on_side(3, v)
            } else {
                p.eval(f64::from(u) / f64::from(R), f64::from(v) / f64::from(R))
            };
            let key = [q.x.to_bits(), q.y.to_bits(), q.z.to_bits()];
            let pos = *positions.entry(key).or_insert_with(|| {
                out.mesh.positions.push(q);
                out.mesh.positions.len() as u32 - 1
            });
            let nrm = *normals.entry([u, v]).or_insert_with(|| {
                let n = p.normal(f64::from(u) / f64::from(R), f64::from(v) / f64::from(R));
                out.mesh.normals.push(n);
                out.mesh.normals.len() as u32 - 1
            });
            (pos, nrm)
        };
        for &[u0, u1, v0, v1] in &leaves[pi] {
            let inner = |set: Option<&BTreeSet<u32>>, lo: u32, hi: u32| -> Vec<u32> {
                set.map(|s| s.range(lo + 1..hi).copied().collect())
                    .unwrap_or_default()
            };
            let mut ring = vec![[u0, v0]];
            ring.extend(inner(cols.get(&v0), u0, u1).into_iter().map(|u| [u, v0]));
            ring.push([u1, v0]);
            ring.extend(inner(rows.get(&u1), v0, v1).into_iter().map(|v| [u1, v]));
            ring.push([u1, v1]);
            ring.extend(
                inner(cols.get(&v1), u0, u1)
                    .into_iter()
                    .rev()
                    .map(|u| [u, v1]),
            );
            ring.push([u0, v1]);
            ring.extend(
                inner(rows.get(&u0), v0, v1)
                    .into_iter()
                    .rev()
                    .map(|v| [u0, v]),
            );
            // The ring runs counter-clockwise in (u, v), which is clockwise
            // seen from the front (Qv × Qu): emit each triangle reversed.
            let tris: Vec<[[u32; 2]; 3]> = if ring.len() == 4 {
                vec![[ring[0], ring[2], ring[1]], [ring[0], ring[3], ring[2]]]
            } else {
                let c = [(u0 + u1) / 2, (v0 + v1) / 2];
                (0..ring.len())
                    .map(|i| [c, ring[(i + 1) % ring.len()], ring[i]])
                    .collect()
            };
            out.leaves += 1;
            for uv in tris {
                let corners = uv.map(|c| vertex(&mut out, c));
                let pos = corners.map(|c| c.0);
                out.uv_triangles.push((pi as u32, uv));
                if pos[0] == pos[1] || pos[1] == pos[2] || pos[2] == pos[0] {
                    continue; // a collapsed border: zero area
                }
                out.mesh.triangles.push(MeshTriangle {
                    positions: pos,
                    normals: corners.map(|c| c.1),
                    material: 0,
                });
            }
        }
    }
    Ok(out)
}

fn rows_or_cols<'a>(
    rows: &'a mut HashMap<u32, BTreeSet<u32>>,
    cols: &'a mut HashMap<u32, BTreeSet<u32>>,
    side: usize,
) -> &'a mut BTreeSet<u32> {
    match side {
        0 => cols.entry(0).or_default(),
        1 => rows.entry(R).or_default(),
        2 => cols.entry(R).or_default(),
        _ => rows.entry(0).or_default(),
    }
}

/// The closest point to `p` on triangle `abc` (Ericson, Real-Time Collision
/// Detection, 5.1.5).
fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// The largest chordal error of a tessellation against the exact surface:
/// over `samples` × `samples` barycentric points of every triangle's
/// parameter triangle, the distance from the surface point there to the
/// drawn triangle (an upper bound on the distance to the whole mesh, at the
/// points sampled).
pub fn chordal_error(patches: &[Patch], t: &Tessellated, samples: u32) -> f64 {
    let to = |k: u32| f64::from(k) / f64::from(R);
    let mut worst = 0.0f64;
    let mut cache: HashMap<(u32, [u32; 2]), DVec3> = HashMap::new();
    for &(pi, uv) in &t.uv_triangles {
        let p = &patches[pi as usize];
        // Drawn corners: the mesh's positions (borders by their curve).
        let corner = |c: [u32; 2], cache: &mut HashMap<(u32, [u32; 2]), DVec3>| {
            *cache
                .entry((pi, c))
                .or_insert_with(|| p.eval(to(c[0]), to(c[1])))
        };
        let [a, b, c] = uv.map(|c| corner(c, &mut cache));
        let n = samples.max(1);
        for i in 0..=n {
            for j in 0..=n - i {
                let (wb, wc) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                let wa = 1.0 - wb - wc;
                let u = wa * to(uv[0][0]) + wb * to(uv[1][0]) + wc * to(uv[2][0]);
                let v = wa * to(uv[0][1]) + wb * to(uv[1][1]) + wc * to(uv[2][1]);
                let q = p.eval(u, v);
                worst = worst.max((q - closest_on_triangle(q, a, b, c)).length());
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bump() -> Patch {
        let mut p = [[DVec3::ZERO; 4]; 4];
        for (r, row) in p.iter_mut().enumerate() {
            for (c, q) in row.iter_mut().enumerate() {
                let z = if (1..3).contains(&r) && (1..3).contains(&c) {
                    1.0
                } else {
                    0.0
                };
                *q = DVec3::new(r as f64, c as f64, z);
            }
        }
        Patch { p }
    }

    #[test]
    fn uniform_level_makes_the_grid() {
        let t = tessellate(&[bump()], &Tessellation::Uniform { level: 2 }, None).unwrap();
        assert_eq!(t.leaves, 16);
        assert_eq!(t.mesh.triangles.len(), 32);
        assert_eq!(t.mesh.positions.len(), 25);
    }

    #[test]
    fn subdivision_converges_below_the_tolerance() {
        let patches = [bump()];
        let mut last = f64::INFINITY;
        for tol in [0.5, 0.1, 0.02, 0.004] {
            let how = Tessellation::Adaptive {
                tolerance: tol,
                units: Units::World,
            };
            let t = tessellate(&patches, &how, None).unwrap();
            let e = chordal_error(&patches, &t, 4);
            assert!(e <= tol, "tolerance {tol}: chordal error {e}");
            assert!(e < last, "error must shrink: {e} after {last}");
            last = e;
        }
    }

    #[test]
    fn closest_point_is_on_the_triangle() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let q = closest_on_triangle(DVec3::new(0.2, 0.2, 1.0), a, b, c);
        assert!((q - DVec3::new(0.2, 0.2, 0.0)).length() < 1e-15, "{q}");
        assert_eq!(closest_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c), a);
        assert_eq!(
            closest_on_triangle(DVec3::new(1.0, 1.0, 0.0), a, b, c),
            DVec3::new(0.5, 0.5, 0.0)
        );
    }
}
