//! CSG by conversion to voxels: a solid sampled at the centres of an n^3
//! grid, then rendered by marching rays through the grid (3D DDA) or
//! through an octree built from it, which skips empty space in large
//! steps. The resolution is the accuracy knob: a voxel is either full or
//! empty, so the surface is found to within a voxel, and memory grows as
//! n^3 for the grid (one bit a voxel) against the octree's node count.

use std::collections::HashMap;

use glam::DVec3;

use super::csg::Csg;
use super::Ray;
use crate::scene::mesh::{Mesh, MeshTriangle};

/// A cubic occupancy grid over `[lo, lo + n * cell]^3`.
pub struct Voxels {
    pub lo: DVec3,
    pub cell: f64,
    pub n: usize,
    bits: Vec<u64>,
}

/// A ray's first full voxel: the parameter where it enters it, the face
/// normal it enters through, and how many cells or nodes were visited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelHit {
    pub t: f64,
    pub normal: DVec3,
    pub steps: u32,
}

impl Voxels {
    /// Samples `solid` at every voxel centre of the cube `[lo, hi]` (its
    /// largest side sets the cube) at `n` voxels a side.
    pub fn build(solid: &Csg, lo: DVec3, hi: DVec3, n: usize) -> Voxels {
        let cell = (hi - lo).max_element() / n as f64;
        Voxels::build_cells(solid, lo, cell, n)
    }

    /// Samples `solid` at the voxel centres of the cube of `n` cells of
    /// side `cell` from `lo`. Grids built with the same `lo` and `cell`
    /// sample their common voxels at the same points, so a larger grid
    /// (an octree's power of two) holds a smaller one's voxels exactly.
    pub fn build_cells(solid: &Csg, lo: DVec3, cell: f64, n: usize) -> Voxels {
        let mut v = Voxels {
            lo,
            cell,
            n,
            bits: vec![0; (n * n * n).div_ceil(64)],
        };
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let c = lo + (DVec3::new(x as f64, y as f64, z as f64) + 0.5) * cell;
                    if solid.contains(c) {
                        let i = v.index(x, y, z);
                        v.bits[i / 64] |= 1 << (i % 64);
                    }
                }
            }
        }
        v
    }

    fn index(&self, x: usize, y: usize, z: usize) -> usize {
        (z * self.n + y) * self.n + x
    }

    pub fn full(&self, x: usize, y: usize, z: usize) -> bool {
        let i = self.index(x, y, z);
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }

    /// The boundary of the full voxels as a triangle mesh: two triangles
    /// per face between a full voxel and an empty one (or the grid's edge),
    /// counter-clockwise from outside, corners shared, each face with its
    /// axis normal. This is what the rasterizers draw for a voxelised
    /// solid, so they show exactly the surface [`Voxels::first_hit`] marches
    /// to. Closed wherever no two voxels meet only along an edge.
    pub fn surface(&self) -> Mesh {
        let mut mesh = Mesh {
            normals: (0..6)
                .map(|k| {
                    let mut n = DVec3::ZERO;
                    n[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
                    n
                })
                .collect(),
            ..Mesh::default()
        };
        let mut corners: HashMap<[usize; 3], u32> = HashMap::new();
        let n = self.n;
        let full = |i: [usize; 3]| self.full(i[0], i[1], i[2]);
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let idx = [x, y, z];
                    if !full(idx) {
                        continue;
                    }
                    for a in 0..3 {
                        for positive in [true, false] {
                            let open = if positive {
                                idx[a] + 1 == n || !full(neighbour(idx, a, 1))
                            } else {
                                idx[a] == 0 || !full(neighbour(idx, a, -1))
                            };
                            if open {
                                self.face(&mut mesh, &mut corners, idx, a, positive);
                            }
                        }
                    }
                }
            }
        }
        mesh
    }

    /// Appends voxel `idx`'s face on axis `a` (its far side if `positive`).
    fn face(
        &self,
        mesh: &mut Mesh,
        corners: &mut HashMap<[usize; 3], u32>,
        idx: [usize; 3],
        a: usize,
        positive: bool,
    ) {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        let mut corner = |u: usize, v: usize| {
            let mut k = idx;
            k[a] += usize::from(positive);
            k[b] += u;
            k[c] += v;
            *corners.entry(k).or_insert_with(|| {
                let p = DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64);
                mesh.positions.push(self.lo + p * self.cell);
                mesh.positions.len() as u32 - 1
            })
        };
        // e_b x e_c = e_a: (00, 10, 11, 01) turns counter-clockwise about +a.
        let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
        let q = if positive {
            q
        } else {
            [q[0], q[3], q[2], q[1]]
        };
        let normal = (2 * a + usize::from(!positive)) as u32;
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            mesh.triangles.push(MeshTriangle {
                positions: t,
                normals: [normal; 3],
                material: 0,
            });
        }
    }

    /// Bytes of occupancy (one bit a voxel).
    pub fn memory_bytes(&self) -> usize {
        self.bits.len() * 8
    }

    /// The voxel form the rasterizers draw for `solid` at `n` voxels along
    /// its bounding box's longest side, with one empty voxel of margin on
    /// every side (`n + 2` a side), as `scene::file3d::shape` voxelises a
    /// tree; None for an unbounded, empty or flat solid.
    pub fn for_solid(solid: &Csg, n: u32) -> Option<Voxels> {
        let (lo, hi) = solid.bounds();
        let side = (hi - lo).max_element();
        let flat = side.is_nan() || side <= 0.0;
        if !(lo.is_finite() && hi.is_finite()) || lo.cmpgt(hi).any() || flat {
            return None;
        }
        let cell = side / f64::from(n);
        Some(Voxels::build(solid, lo - cell, hi + cell, n as usize + 2))
    }

    /// The occupancy for the GPU: bit `i % 32` of word `i / 32` is voxel
    /// `i = (z n + y) n + x`, the same bits as the host's 64-bit words.
    pub fn words(&self) -> Vec<u32> {
        self.bits
            .iter()
            .flat_map(|w| [*w as u32, (*w >> 32) as u32])
            .collect()
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        (self.lo, self.lo + DVec3::splat(self.cell * self.n as f64))
    }

    /// The first full voxel along `ray` by 3D DDA (Amanatides & Woo).
    pub fn first_hit(&self, ray: &Ray, t_max: f64) -> Option<VoxelHit> {
        let (lo, hi) = self.bounds();
        let (t_enter, t_exit, enter_axis) = clip_box(ray, lo, hi, t_max)?;
        let p = ray.at(t_enter);
        let mut idx = [0i64; 3];
        let (mut step, mut t_next, mut t_delta) =
            ([0i64; 3], [f64::INFINITY; 3], [f64::INFINITY; 3]);
        let n = self.n as i64;
        for a in 0..3 {
            idx[a] = (((p[a] - lo[a]) / self.cell).floor() as i64).clamp(0, n - 1);
            let d = ray.dir[a];
            if d != 0.0 {
                step[a] = if d > 0.0 { 1 } else { -1 };
                let edge = lo[a] + (idx[a] + i64::from(d > 0.0)) as f64 * self.cell;
                t_next[a] = (edge - ray.origin[a]) / d;
                t_delta[a] = self.cell / d.abs();
            }
        }
        let mut t = t_enter;
        let mut axis = enter_axis;
        let mut steps = 0;
        loop {
            steps += 1;
            if self.full(idx[0] as usize, idx[1] as usize, idx[2] as usize) {
                let mut normal = DVec3::ZERO;
                normal[axis] = -ray.dir[axis].signum();
                return Some(VoxelHit { t, normal, steps });
            }
            let a = (0..3)
                .min_by(|&i, &j| t_next[i].total_cmp(&t_next[j]))
                .unwrap();
            if t_next[a] > t_exit {
                return None;
            }
            idx[a] += step[a];
            if idx[a] < 0 || idx[a] >= n {
                return None;
            }
            t = t_next[a];
            axis = a;
            t_next[a] += t_delta[a];
        }
    }
}

/// `idx` moved by `d` along axis `a` (the caller keeps it in the grid).
fn neighbour(mut idx: [usize; 3], a: usize, d: isize) -> [usize; 3] {
    idx[a] = idx[a].wrapping_add_signed(d);
    idx
}

/// The ray's parameter range inside the box and the axis it enters across.
fn clip_box(ray: &Ray, lo: DVec3, hi: DVec3, t_max: f64) -> Option<(f64, f64, usize)> {
    let (mut t0, mut t1, mut axis) = (0.0f64, t_max, 0);
    for a in 0..3 {
        let d = ray.dir[a];
        if d == 0.0 {
            if ray.origin[a] < lo[a] || ray.origin[a] > hi[a] {
                return None;
            }
            continue;
        }
        let (mut ta, mut tb) = ((lo[a] - ray.origin[a]) / d, (hi[a] - ray.origin[a]) / d);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        if ta > t0 {
            t0 = ta;
            axis = a;
        }
        t1 = t1.min(tb);
    }
    (t0 <= t1).then_some((t0, t1, axis))
}

/// An octree over a [`Voxels`] grid (n a power of two): empty and full
/// regions are single nodes.
pub struct Octree {
    lo: DVec3,
    size: f64,
    nodes: Vec<Octant>,
}

/// [`Octree::words`]' empty node.
pub const OCTREE_EMPTY: u32 = 0;
/// [`Octree::words`]' full node.
pub const OCTREE_FULL: u32 = u32::MAX;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Octant {
    Empty,
    Full,
    /// Index of the first of eight children (x fastest, then y, then z).
    Split(u32),
}

impl Octree {
    pub fn build(v: &Voxels) -> Octree {
        assert!(v.n.is_power_of_two(), "octree needs a power-of-two grid");
        let mut nodes = vec![Octant::Empty];
        let root = build_node(v, [0, 0, 0], v.n, &mut nodes);
        nodes[0] = root;
        Octree {
            lo: v.lo,
            size: v.cell * v.n as f64,
            nodes,
        }
    }

    pub fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// The nodes for the GPU, one word each: [`OCTREE_EMPTY`],
    /// [`OCTREE_FULL`], or the index of the first of eight children (never
    /// 0, the root), in the host's order.
    pub fn words(&self) -> Vec<u32> {
        self.nodes
            .iter()
            .map(|n| match n {
                Octant::Empty => OCTREE_EMPTY,
                Octant::Full => OCTREE_FULL,
                Octant::Split(first) => *first,
            })
            .collect()
    }

    /// The cube it covers: its low corner and side.
    pub fn cube(&self) -> (DVec3, f64) {
        (self.lo, self.size)
    }

    /// Bytes of nodes (4 each, as a GPU would store them).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * 4
    }

    /// The first full leaf along `ray`, children visited front to back.
    pub fn first_hit(&self, ray: &Ray, t_max: f64) -> Option<VoxelHit> {
        let mut steps = 0;
        let hi = self.lo + DVec3::splat(self.size);
        let (t0, t1, axis) = clip_box(ray, self.lo, hi, t_max)?;
        self.visit(0, self.lo, self.size, ray, t0, t1, axis, &mut steps)
            .map(|(t, normal)| VoxelHit { t, normal, steps })
    }

    #[allow(clippy::too_many_arguments)]
    fn visit(
        &self,
        node: usize,
        lo: DVec3,
        size: f64,
        ray: &Ray,
        t0: f64,
        t1: f64,
        axis: usize,
        steps: &mut u32,
    ) -> Option<(f64, DVec3)> {
        *steps += 1;
        match self.nodes[node] {
            Octant::Empty => None,
            Octant::Full => {
                let mut normal = DVec3::ZERO;
                normal[axis] = -ray.dir[axis].signum();
                Some((t0, normal))
            }
            Octant::Split(first) => {
                let half = size / 2.0;
                let mut children: Vec<(f64, f64, usize, usize, DVec3)> = Vec::with_capacity(8);
                for k in 0..8 {
                    let off =
                        DVec3::new((k & 1) as f64, (k >> 1 & 1) as f64, (k >> 2 & 1) as f64) * half;
                    let clo = lo + off;
                    if let Some((a, b, ax)) = clip_box(ray, clo, clo + DVec3::splat(half), t1) {
                        if b >= t0 {
                            children.push((a.max(t0), b, ax, first as usize + k, clo));
                        }
                    }
                }
                children.sort_by(|x, y| x.0.total_cmp(&y.0));
                for (a, b, ax, child, clo) in children {
                    // Entering at the parent's entry keeps the parent's axis.
                    let ax = if a == t0 { axis } else { ax };
                    if let Some(hit) = self.visit(child, clo, half, ray, a, b, ax, steps) {
                        return Some(hit);
                    }
                }
                None
            }
        }
    }
}

fn build_node(v: &Voxels, at: [usize; 3], size: usize, nodes: &mut Vec<Octant>) -> Octant {
    if size == 1 {
        return if v.full(at[0], at[1], at[2]) {
            Octant::Full
        } else {
            Octant::Empty
        };
    }
    let half = size / 2;
    let first = nodes.len();
    nodes.extend([Octant::Empty; 8]);
    let mut kids = [Octant::Empty; 8];
    for (k, kid) in kids.iter_mut().enumerate() {
        let c = [
            at[0] + (k & 1) * half,
            at[1] + (k >> 1 & 1) * half,
            at[2] + (k >> 2 & 1) * half,
        ];
        *kid = build_node(v, c, half, nodes);
    }
    if kids.iter().all(|k| *k == Octant::Empty) || kids.iter().all(|k| *k == Octant::Full) {
        // Uniform: drop the children (they are the last nodes pushed, as
        // uniform subtrees pushed nothing below them).
        nodes.truncate(first);
        return kids[0];
    }
    nodes[first..first + 8].copy_from_slice(&kids);
    Octant::Split(first as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::csg::Op;
    use crate::ray::first_crossing;
    use crate::ray::shape::Primitive;
    use glam::DMat4;
    use rand::{Rng, SeedableRng};

    /// (cube n sphere) - (three cylinders), the classic part.
    fn part() -> Csg {
        let cube = Csg::transformed(
            DMat4::from_scale(DVec3::splat(0.8)),
            Csg::leaf(Primitive::Box, 0),
        );
        let ball = Csg::leaf(Primitive::Sphere, 1);
        let bar = |m: DMat4, id| {
            Csg::transformed(
                m * DMat4::from_scale(DVec3::new(0.45, 1.2, 0.45)),
                Csg::leaf(Primitive::Cylinder, id),
            )
        };
        let bars = Csg::op(
            Op::Union,
            bar(DMat4::IDENTITY, 2),
            Csg::op(
                Op::Union,
                bar(DMat4::from_rotation_x(std::f64::consts::FRAC_PI_2), 3),
                bar(DMat4::from_rotation_z(std::f64::consts::FRAC_PI_2), 4),
            ),
        );
        Csg::op(Op::Difference, Csg::op(Op::Intersection, cube, ball), bars)
    }

    #[test]
    fn the_surface_mesh_encloses_exactly_the_full_voxels() {
        let v = Voxels::build(&part(), DVec3::splat(-1.0), DVec3::splat(1.0), 16);
        let full = (0..16 * 16 * 16)
            .filter(|i| v.full(i % 16, i / 16 % 16, i / 256))
            .count();
        assert!(full > 0);
        let mesh = v.surface();
        // Divergence theorem: the signed volume of the faces is the
        // voxels' volume, so every face is there and faces out.
        let cell = v.cell;
        let want = full as f64 * cell * cell * cell;
        assert!((mesh.signed_volume() - want).abs() < 1e-9 * want.max(1.0));
        // A single box is a closed manifold.
        let cube = Voxels::build(
            &Csg::leaf(Primitive::Box, 0),
            DVec3::splat(-1.0),
            DVec3::ONE,
            4,
        );
        let m = cube.surface();
        assert!(m.is_closed());
        assert_eq!(m.triangles.len(), 6 * 16 * 2);
        assert_eq!(m.positions.len(), 5 * 5 * 5 - 3 * 3 * 3);
    }

    #[test]
    fn voxel_error_shrinks_as_resolution_grows_and_the_octree_agrees() {
        let solid = part();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        let rays: Vec<Ray> = (0..3000)
            .map(|_| {
                let o = DVec3::new(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    -4.0,
                );
                let target = DVec3::new(
                    rng.random_range(-0.9..0.9),
                    rng.random_range(-0.9..0.9),
                    0.0,
                );
                Ray {
                    origin: o,
                    dir: (target - o).normalize(),
                }
            })
            .collect();
        let mut errors = Vec::new();
        for n in [16, 32, 64, 128] {
            let v = Voxels::build(&solid, DVec3::splat(-1.0), DVec3::splat(1.0), n);
            let tree = Octree::build(&v);
            let (mut sum, mut count, mut disagree) = (0.0, 0, 0);
            for r in &rays {
                let exact = first_crossing(&spans(&solid, r), 0.0).map(|(t, _)| t);
                let grid = v.first_hit(r, 1e9);
                let oct = tree.first_hit(r, 1e9);
                match (grid, oct) {
                    (Some(a), Some(b)) => {
                        assert!((a.t - b.t).abs() < 1e-9, "n {n}: {a:?} vs {b:?}")
                    }
                    (None, None) => {}
                    (a, b) => panic!("n {n}: grid {a:?}, octree {b:?}"),
                }
                match (exact, grid) {
                    (Some(e), Some(g)) => {
                        sum += (e - g.t).abs();
                        count += 1;
                    }
                    (None, None) => {}
                    _ => disagree += 1,
                }
            }
            let mean = sum / f64::from(count);
            errors.push((n, mean, disagree, v.memory_bytes(), tree.memory_bytes()));
        }
        eprintln!(
            "(n, mean depth error, hit/miss disagreements, grid bytes, octree bytes): {errors:?}"
        );
        for w in errors.windows(2) {
            assert!(w[1].1 < w[0].1 && w[1].2 <= w[0].2, "{errors:?}");
        }
        // The surface is found to within a voxel's diagonal.
        for &(n, mean, ..) in &errors {
            assert!(mean < 2.0 / n as f64 * 3f64.sqrt(), "{errors:?}");
        }
    }

    fn spans(solid: &Csg, r: &Ray) -> Vec<crate::ray::Span> {
        solid.intervals(r).into_iter().map(|i| i.span).collect()
    }
}
