//! Shading normals for faces whose file gives none: OBJ smoothing groups
//! where the file has them, otherwise a crease angle.
//!
//! Design note: averaging every face around a position melts a cube's edges,
//! so normals are averaged only where the file says the surface is smooth
//! (the same non-zero `s` group) or, lacking that, across edges whose two
//! faces turn by less than the crease angle. The rule works on faces as the
//! file wrote them (polygons, before triangulation), each weighted by its
//! Newell vector (area times unit normal), so a quad counts once, like a
//! triangle of the same area. Corners are joined by union-find across shared
//! edges, so the result does not depend on the order faces are listed in,
//! and a crease is a property of an edge, not of a vertex.

use std::collections::HashMap;

use glam::DVec3;

use super::polygon::newell;

/// The crease angle used when a scene does not set one: edges whose faces
/// turn by 40° or more stay sharp.
pub const DEFAULT_CREASE_DEGREES: f64 = 40.0;

/// How faces without normals share them.
#[derive(Clone, Copy, Debug)]
pub enum Smoothing<'a> {
    /// Faces sharing an edge share normals at its ends when their normals
    /// differ by less than this many degrees (0: every face flat).
    Crease(f64),
    /// One OBJ smoothing group per face: faces of the same non-zero group
    /// share a normal at every position they share; group 0 is flat.
    Groups(&'a [u32]),
}

/// Faces as runs of position indices: face `f` is
/// `corners[starts[f]..starts[f + 1]]` (so `starts` has one entry more than
/// there are faces).
#[derive(Clone, Copy, Debug)]
pub struct Faces<'a> {
    pub corners: &'a [u32],
    pub starts: &'a [usize],
}

impl Faces<'_> {
    fn count(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    fn range(&self, f: usize) -> std::ops::Range<usize> {
        self.starts[f]..self.starts[f + 1]
    }
}

/// Union-find over face corners, with path halving; the smaller index is the root.
struct Sets(Vec<u32>);

impl Sets {
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let up = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = up;
            x = up;
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        let (lo, hi) = (a.min(b), a.max(b));
        self.0[hi as usize] = lo;
    }
}

/// Normals for `faces` by `rule`: the unit normals (distinct values, zero
/// where the faces' vectors cancel out) and, per corner, its normal's index.
///
/// Positions that are equal must already share an index: adjacency is by
/// index.
pub fn corner_normals(
    positions: &[DVec3],
    faces: Faces,
    rule: Smoothing,
) -> (Vec<DVec3>, Vec<u32>) {
    let count = faces.count();
    let vectors: Vec<DVec3> = (0..count)
        .map(|f| {
            let points: Vec<DVec3> = faces.corners[faces.range(f)]
                .iter()
                .map(|&p| positions[p as usize])
                .collect();
            newell(&points)
        })
        .collect();
    let units: Vec<DVec3> = vectors.iter().map(|v| v.normalize_or_zero()).collect();
    let corners = faces.corners.len();
    let mut sets = Sets((0..corners as u32).collect());
    match rule {
        Smoothing::Crease(degrees) => {
            let cos = degrees.to_radians().cos();
            // (edge's lower position, higher position, face, corner at the
            // lower position, corner at the higher one), sorted by edge.
            let mut edges: Vec<(u32, u32, u32, u32, u32)> = Vec::with_capacity(corners);
            for f in 0..count {
                let r = faces.range(f);
                let n = r.len();
                for k in 0..n {
                    let (ca, cb) = (r.start + k, r.start + (k + 1) % n);
                    let (a, b) = (faces.corners[ca], faces.corners[cb]);
                    let (ca, cb) = (ca as u32, cb as u32);
                    match a.cmp(&b) {
                        std::cmp::Ordering::Less => edges.push((a, b, f as u32, ca, cb)),
                        std::cmp::Ordering::Greater => edges.push((b, a, f as u32, cb, ca)),
                        std::cmp::Ordering::Equal => {}
                    }
                }
            }
            edges.sort_unstable();
            for run in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
                for (i, x) in run.iter().enumerate() {
                    for y in &run[i + 1..] {
                        let (ux, uy) = (units[x.2 as usize], units[y.2 as usize]);
                        let smooth = x.2 != y.2
                            && ux != DVec3::ZERO
                            && uy != DVec3::ZERO
                            && ux.dot(uy) > cos;
                        if smooth {
                            sets.union(x.3, y.3);
                            sets.union(x.4, y.4);
                        }
                    }
                }
            }
        }
        Smoothing::Groups(groups) => {
            let mut first: HashMap<(u32, u32), u32> = HashMap::new();
            for (f, &group) in groups.iter().enumerate().take(count) {
                if group == 0 {
                    continue;
                }
                for c in faces.range(f) {
                    let root = *first.entry((faces.corners[c], group)).or_insert(c as u32);
                    sets.union(root, c as u32);
                }
            }
        }
    }
    let mut sums = vec![DVec3::ZERO; corners];
    for (f, &vector) in vectors.iter().enumerate() {
        for c in faces.range(f) {
            let root = sets.find(c as u32) as usize;
            sums[root] += vector;
        }
    }
    let mut normals = Vec::new();
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut of_corner = vec![0u32; corners];
    for f in 0..count {
        for c in faces.range(f) {
            let root = sets.find(c as u32) as usize;
            // A corner on its own takes its face's unit normal exactly.
            let n = if root == c && sums[root] == vectors[f] {
                units[f]
            } else {
                sums[root].normalize_or_zero()
            };
            // -0.0 and 0.0 are one normal.
            let key = (n + DVec3::ZERO).to_array().map(f64::to_bits);
            of_corner[c] = *index.entry(key).or_insert_with(|| {
                normals.push(n);
                normals.len() as u32 - 1
            });
        }
    }
    (normals, of_corner)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube's 8 corners (bit 0/1/2 = x/y/z) and its 6 quads,
    /// counter-clockwise from outside.
    fn cube() -> (Vec<DVec3>, Vec<u32>, Vec<usize>) {
        let positions = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64))
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let corners: Vec<u32> = quads.iter().flatten().copied().collect();
        let starts = (0..=6).map(|f| 4 * f).collect();
        (positions, corners, starts)
    }

    #[test]
    fn a_cube_is_flat_below_90_degrees_and_smooth_above() {
        let (positions, corners, starts) = cube();
        let faces = Faces {
            corners: &corners,
            starts: &starts,
        };
        let (normals, of) = corner_normals(&positions, faces, Smoothing::Crease(40.0));
        assert_eq!(normals.len(), 6);
        for f in 0..6 {
            let pts: Vec<DVec3> = corners[4 * f..4 * f + 4]
                .iter()
                .map(|&p| positions[p as usize])
                .collect();
            let face = newell(&pts).normalize();
            for c in 4 * f..4 * f + 4 {
                assert_eq!(normals[of[c] as usize], face);
            }
        }
        // 91°: every corner averages its three faces, (±1, ±1, ±1)/√3.
        let (normals, of) = corner_normals(&positions, faces, Smoothing::Crease(91.0));
        assert_eq!(normals.len(), 8);
        for (c, &p) in corners.iter().enumerate() {
            let want = (positions[p as usize] - DVec3::splat(0.5)).normalize();
            assert!((normals[of[c] as usize] - want).length() < 1e-15);
        }
    }

    #[test]
    fn groups_share_within_a_group_only() {
        let (positions, corners, starts) = cube();
        let faces = Faces {
            corners: &corners,
            starts: &starts,
        };
        // Bottom and front in group 1, top in 2, the rest flat.
        let groups = [1, 2, 1, 0, 0, 0];
        let (normals, of) = corner_normals(&positions, faces, Smoothing::Groups(&groups));
        // Bottom (z = 0) and front (y = 0) share corners 0 and 1.
        let (bottom, front) = (0..4, 8..12);
        let shared = |c: usize| corners[c] == 0 || corners[c] == 1;
        let blend = DVec3::new(0.0, -1.0, -1.0).normalize();
        for c in bottom.chain(front) {
            let n = normals[of[c] as usize];
            if shared(c) {
                assert!((n - blend).length() < 1e-15, "corner {c}: {n}");
            } else {
                assert!(n == DVec3::NEG_Z || n == DVec3::NEG_Y, "corner {c}: {n}");
            }
        }
        for c in 4..8 {
            assert_eq!(normals[of[c] as usize], DVec3::Z, "top is alone in group 2");
        }
        for c in 12..24 {
            let f = c / 4;
            let pts: Vec<DVec3> = corners[4 * f..4 * f + 4]
                .iter()
                .map(|&p| positions[p as usize])
                .collect();
            assert_eq!(normals[of[c] as usize], newell(&pts).normalize());
        }
    }
}
