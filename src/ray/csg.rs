//! Constructive solid geometry by ray classification (Roth 1982).
//!
//! Each leaf answers a ray with its spans; an inner node merges its two
//! children's sorted spans with one sweep over their boundaries, keeping
//! the parameter intervals where its boolean operation holds. Boundaries at
//! the same parameter are applied together before the operation is
//! evaluated, so identities hold exactly: A - A is empty and A u A = A. When
//! several boundaries coincide, the left operand's surface is the one
//! reported (a fixed tie rule, so A n B and B n A differ only in which of
//! two coincident surfaces they name, never in their intervals).
//!
//! A leaf is a primitive or a closed mesh ([`MeshLeaf`]). A mesh leaf's
//! triangles are placed where the ray is, as plain meshes' are
//! ([`Csg::placed`]), so a mesh leaf sees the same vertices, to the bit,
//! as the same mesh drawn as an object.

use glam::{DMat3, DMat4, DVec3};

use std::sync::Arc;

use super::mesh_leaf::MeshLeaf;
use super::shape::Primitive;
use super::{box_corners, Ray, Span};

/// A span with the leaf whose surface bounds it at each end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub span: Span,
    pub leaf0: u32,
    pub leaf1: u32,
    /// The geometric normal at each end (the span's normals are the
    /// shading normals: equal for primitives, interpolated for meshes).
    pub face0: DVec3,
    pub face1: DVec3,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Op {
    Union,
    Intersection,
    Difference,
}

impl Op {
    fn holds(self, a: bool, b: bool) -> bool {
        match self {
            Op::Union => a || b,
            Op::Intersection => a && b,
            Op::Difference => a && !b,
        }
    }
}

/// A CSG tree; transforms may sit on any node.
#[derive(Clone, Debug, PartialEq)]
pub enum Csg {
    Leaf {
        primitive: Primitive,
        /// Reported with every surface it bounds.
        id: u32,
    },
    Node {
        op: Op,
        left: Box<Csg>,
        right: Box<Csg>,
    },
    Transform(Box<Placed>),
    /// A closed mesh; shared, as its triangles may be many.
    Mesh {
        mesh: Arc<MeshLeaf>,
        id: u32,
    },
}

/// A subtree placed by a transform.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    /// Child space to parent space.
    pub matrix: DMat4,
    pub inverse: DMat4,
    /// Normals, child to parent (the inverse transpose).
    pub normal: DMat3,
    pub child: Csg,
}

impl Csg {
    pub fn leaf(primitive: Primitive, id: u32) -> Csg {
        Csg::Leaf { primitive, id }
    }

    pub fn op(op: Op, left: Csg, right: Csg) -> Csg {
        Csg::Node {
            op,
            left: Box::new(left),
            right: Box::new(right),
        }
    }

    /// `child` placed by `matrix` (invertible, checked by the caller).
    pub fn transformed(matrix: DMat4, child: Csg) -> Csg {
        let inverse = matrix.inverse();
        Csg::Transform(Box::new(Placed {
            matrix,
            inverse,
            normal: DMat3::from_mat4(inverse).transpose(),
            child,
        }))
    }

    /// `self` placed by `m`, for casting rays in the placed space: mesh
    /// leaves get their triangles placed by the product of `m` and the
    /// transforms above them (as [`super::world::place_mesh`] places a
    /// plain mesh), so the ray meets the same vertices a plain mesh under
    /// that matrix has; primitives keep their transforms. A tree without
    /// mesh leaves is just `Csg::transformed(m, self)`.
    pub fn placed(&self, m: DMat4) -> Csg {
        if !self.has_mesh() {
            return Csg::transformed(m, self.clone());
        }
        match self {
            Csg::Leaf { .. } => Csg::transformed(m, self.clone()),
            Csg::Mesh { mesh, id } => Csg::Mesh {
                mesh: Arc::new(mesh.placed(m)),
                id: *id,
            },
            Csg::Transform(t) => t.child.placed(m * t.matrix),
            Csg::Node { op, left, right } => Csg::op(*op, left.placed(m), right.placed(m)),
        }
    }

    /// Whether any leaf is a mesh.
    pub fn has_mesh(&self) -> bool {
        match self {
            Csg::Leaf { .. } => false,
            Csg::Mesh { .. } => true,
            Csg::Transform(t) => t.child.has_mesh(),
            Csg::Node { left, right, .. } => left.has_mesh() || right.has_mesh(),
        }
    }

    /// A box holding the solid, `(lo, hi)`; infinite along any axis it is
    /// unbounded in (a half-space not cut by a bounded operand). Leaves are
    /// bounded by their canonical extents, transforms by their boxes'
    /// transformed corners, so the box is conservative, not tight.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let everything = (DVec3::NEG_INFINITY, DVec3::INFINITY);
        match self {
            Csg::Leaf { primitive, .. } => primitive.bounds(),
            Csg::Mesh { mesh, .. } => (mesh.lo, mesh.hi),
            Csg::Transform(t) => {
                let (lo, hi) = t.child.bounds();
                if !(lo.is_finite() && hi.is_finite()) {
                    return everything;
                }
                box_corners(lo, hi).fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), c| {
                    let p = t.matrix.transform_point3(c);
                    (a.min(p), b.max(p))
                })
            }
            Csg::Node { op, left, right } => {
                let (a, b) = (left.bounds(), right.bounds());
                match op {
                    Op::Union => (a.0.min(b.0), a.1.max(b.1)),
                    Op::Intersection => (a.0.max(b.0), a.1.min(b.1)),
                    Op::Difference => a,
                }
            }
        }
    }

    /// Whether point `p` lies in the solid.
    pub fn contains(&self, p: DVec3) -> bool {
        match self {
            Csg::Leaf { primitive, .. } => primitive.contains(p),
            Csg::Mesh { mesh, .. } => mesh.contains(p),
            Csg::Transform(t) => t.child.contains(t.inverse.transform_point3(p)),
            Csg::Node { op, left, right } => op.holds(left.contains(p), right.contains(p)),
        }
    }

    /// The intervals of `ray` inside the solid, in order, disjoint.
    pub fn intervals(&self, ray: &Ray) -> Vec<Interval> {
        match self {
            Csg::Leaf { primitive, id } => primitive
                .spans(ray)
                .into_iter()
                .map(|span| Interval {
                    span,
                    leaf0: *id,
                    leaf1: *id,
                    face0: span.n0,
                    face1: span.n1,
                })
                .collect(),
            Csg::Mesh { mesh, id } => mesh
                .spans(ray)
                .into_iter()
                .map(|(span, face0, face1)| Interval {
                    span,
                    leaf0: *id,
                    leaf1: *id,
                    face0,
                    face1,
                })
                .collect(),
            Csg::Transform(p) => {
                let Placed {
                    inverse,
                    normal,
                    child,
                    ..
                } = &**p;
                let local = Ray {
                    origin: inverse.transform_point3(ray.origin),
                    dir: inverse.transform_vector3(ray.dir),
                };
                let map = |n: DVec3| (*normal * n).normalize_or_zero();
                child
                    .intervals(&local)
                    .into_iter()
                    .map(|mut i| {
                        i.span.n0 = map(i.span.n0);
                        i.span.n1 = map(i.span.n1);
                        i.face0 = map(i.face0);
                        i.face1 = map(i.face1);
                        i
                    })
                    .collect()
            }
            Csg::Node { op, left, right } => {
                combine(*op, &left.intervals(ray), &right.intervals(ray))
            }
        }
    }
}

/// The first surface crossing of `intervals` strictly after `t_min` (as
/// [`super::first_crossing`]): its parameter, shading normal and face
/// normal.
pub fn first_crossing(intervals: &[Interval], t_min: f64) -> Option<(f64, DVec3, DVec3)> {
    for i in intervals {
        let s = &i.span;
        if s.t0 > t_min {
            return Some((s.t0, s.n0, i.face0));
        }
        if s.t1 > t_min && s.t1.is_finite() {
            return Some((s.t1, s.n1, i.face1));
        }
    }
    None
}

/// One boundary in the sweep.
struct Boundary {
    t: f64,
    /// The left operand's (else the right's).
    left: bool,
    entering: bool,
    normal: DVec3,
    face: DVec3,
    leaf: u32,
}

/// Roth's merge of two sorted interval lists under `op`.
pub fn combine(op: Op, a: &[Interval], b: &[Interval]) -> Vec<Interval> {
    let mut events = Vec::with_capacity(2 * (a.len() + b.len()));
    for (list, left) in [(a, true), (b, false)] {
        for i in list {
            events.push(Boundary {
                t: i.span.t0,
                left,
                entering: true,
                normal: i.span.n0,
                face: i.face0,
                leaf: i.leaf0,
            });
            events.push(Boundary {
                t: i.span.t1,
                left,
                entering: false,
                normal: i.span.n1,
                face: i.face1,
                leaf: i.leaf1,
            });
        }
    }
    // Stable: the left operand's boundaries stay first at equal t.
    events.sort_by(|x, y| x.t.total_cmp(&y.t).then(y.left.cmp(&x.left)));
    let (mut in_a, mut in_b) = (false, false);
    let mut out = Vec::new();
    let mut open: Option<(f64, DVec3, DVec3, u32)> = None;
    let mut k = 0;
    while k < events.len() {
        let t = events[k].t;
        let before = op.holds(in_a, in_b);
        let mut end = k;
        while end < events.len() && events[end].t == t {
            let e = &events[end];
            if e.left {
                in_a = e.entering;
            } else {
                in_b = e.entering;
            }
            end += 1;
        }
        let after = op.holds(in_a, in_b);
        if before != after {
            // The surface: the first boundary here whose own change moves
            // the result the same way.
            let surface = events[k..end]
                .iter()
                .find(|e| {
                    let (ca, cb) = if e.left {
                        (e.entering, in_b)
                    } else {
                        (in_a, e.entering)
                    };
                    op.holds(ca, cb) == after
                })
                .unwrap_or(&events[k]);
            // The subtracted solid's surfaces face the other way.
            let flip = op == Op::Difference && !surface.left;
            let (normal, face) = if flip {
                (-surface.normal, -surface.face)
            } else {
                (surface.normal, surface.face)
            };
            if after {
                open = Some((t, normal, face, surface.leaf));
            } else if let Some((t0, n0, f0, leaf0)) = open.take() {
                if t0 < t {
                    out.push(Interval {
                        span: Span::new(t0, n0, t, normal),
                        leaf0,
                        leaf1: surface.leaf,
                        face0: f0,
                        face1: face,
                    });
                }
            }
        }
        k = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn rays(n: usize) -> Vec<Ray> {
        let mut rng = Pcg64::seed_from_u64(3);
        (0..n)
            .map(|_| {
                let o = DVec3::new(
                    rng.random_range(-4.0..4.0),
                    rng.random_range(-4.0..4.0),
                    -6.0,
                );
                let target = DVec3::new(
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                );
                Ray {
                    origin: o,
                    dir: target - o,
                }
            })
            .collect()
    }

    fn spans(i: &[Interval]) -> Vec<(f64, f64)> {
        i.iter().map(|i| (i.span.t0, i.span.t1)).collect()
    }

    fn a() -> Csg {
        Csg::transformed(
            DMat4::from_rotation_y(0.4) * DMat4::from_scale(DVec3::new(1.2, 0.8, 1.0)),
            Csg::leaf(Primitive::Box, 0),
        )
    }

    fn b() -> Csg {
        Csg::transformed(
            DMat4::from_translation(DVec3::new(0.5, 0.3, 0.0)),
            Csg::leaf(Primitive::Sphere, 1),
        )
    }

    #[test]
    fn set_identities_hold_on_every_ray() {
        let torus = Csg::leaf(
            Primitive::Torus {
                major: 1.0,
                minor: 0.4,
            },
            2,
        );
        for r in rays(2000) {
            for x in [a(), b(), torus.clone()] {
                let same = spans(&x.intervals(&r));
                let minus = Csg::op(Op::Difference, x.clone(), x.clone()).intervals(&r);
                assert!(minus.is_empty(), "A - A = {minus:?}");
                let union = Csg::op(Op::Union, x.clone(), x.clone()).intervals(&r);
                assert_eq!(spans(&union), same, "A u A");
                let both = Csg::op(Op::Intersection, x.clone(), x.clone()).intervals(&r);
                assert_eq!(spans(&both), same, "A n A");
            }
            let ab = Csg::op(Op::Intersection, a(), b()).intervals(&r);
            let ba = Csg::op(Op::Intersection, b(), a()).intervals(&r);
            assert_eq!(spans(&ab), spans(&ba), "A n B = B n A");
            let u1 = Csg::op(Op::Union, a(), b()).intervals(&r);
            let u2 = Csg::op(Op::Union, b(), a()).intervals(&r);
            assert_eq!(spans(&u1), spans(&u2), "A u B = B u A");
        }
    }

    fn mesh(m: crate::scene::mesh::Mesh, id: u32) -> Csg {
        Csg::Mesh {
            mesh: Arc::new(MeshLeaf::new(m).unwrap()),
            id,
        }
    }

    fn close(a: &[Interval], b: &[Interval]) -> bool {
        a.len() == b.len()
            && a.iter().zip(b).all(|(x, y)| {
                (x.span.t0 - y.span.t0).abs() < 1e-9 && (x.span.t1 - y.span.t1).abs() < 1e-9
            })
    }

    #[test]
    fn set_identities_hold_with_mesh_leaves() {
        use crate::scene::mesh;
        let ball = Csg::transformed(
            DMat4::from_translation(DVec3::new(0.4, 0.2, 0.0)),
            mesh(mesh::sphere(1.0, 16, 8).unwrap(), 0),
        );
        let ring = Csg::transformed(
            DMat4::from_rotation_x(0.7),
            mesh(mesh::torus(1.0, 0.4, 16, 8).unwrap(), 1),
        );
        for r in rays(2000) {
            for x in [ball.clone(), ring.clone()] {
                let same = spans(&x.intervals(&r));
                let minus = Csg::op(Op::Difference, x.clone(), x.clone()).intervals(&r);
                assert!(minus.is_empty(), "A - A = {minus:?}");
                let union = Csg::op(Op::Union, x.clone(), x.clone()).intervals(&r);
                assert_eq!(spans(&union), same, "A u A");
            }
            for (p, q) in [
                (ball.clone(), ring.clone()),
                (ball.clone(), a()),
                (b(), ring.clone()),
            ] {
                let pq = Csg::op(Op::Intersection, p.clone(), q.clone()).intervals(&r);
                let qp = Csg::op(Op::Intersection, q, p).intervals(&r);
                assert_eq!(spans(&pq), spans(&qp), "A n B = B n A");
            }
        }
    }

    /// A mesh of exactly the canonical box, minus a sphere, is the box
    /// primitive minus the sphere to rounding, on every ray, placed or not.
    #[test]
    fn a_box_mesh_leaf_is_the_box_primitive() {
        let cut = || {
            Csg::transformed(
                DMat4::from_translation(DVec3::new(0.6, 0.5, -0.4)),
                Csg::leaf(Primitive::Sphere, 1),
            )
        };
        let place = DMat4::from_rotation_y(0.3) * DMat4::from_scale(DVec3::new(1.5, 1.0, 0.8));
        let exact = Csg::transformed(
            place,
            Csg::op(Op::Difference, Csg::leaf(Primitive::Box, 0), cut()),
        );
        let meshed = Csg::transformed(
            place,
            Csg::op(
                Op::Difference,
                mesh(crate::scene::mesh::cuboid(DVec3::splat(2.0)).unwrap(), 0),
                cut(),
            ),
        );
        let camera = DMat4::from_translation(DVec3::new(0.1, -0.2, 0.3));
        let baked = meshed.placed(camera);
        let mut nonempty = 0;
        for r in rays(3000) {
            let e = exact.intervals(&r);
            let m = meshed.intervals(&r);
            assert!(close(&e, &m), "{e:?} vs {m:?}");
            // The baked tree sees the same solid through the placed ray.
            let moved = Ray {
                origin: camera.transform_point3(r.origin),
                dir: camera.transform_vector3(r.dir),
            };
            assert!(close(&m, &baked.intervals(&moved)));
            for (x, y) in e.iter().zip(&m) {
                assert!((x.span.n0 - y.span.n0).length() < 1e-9);
                assert!((x.face1 - y.face1).length() < 1e-9);
            }
            nonempty += usize::from(!e.is_empty());
        }
        assert!(nonempty > 500, "{nonempty}");
    }

    #[test]
    fn difference_faces_the_cavity_outward() {
        // A unit box minus a sphere of radius 0.5 at its centre, seen along z.
        let hollow = Csg::op(
            Op::Difference,
            Csg::leaf(Primitive::Box, 0),
            Csg::transformed(
                DMat4::from_scale(DVec3::splat(0.5)),
                Csg::leaf(Primitive::Sphere, 1),
            ),
        );
        let r = Ray {
            origin: DVec3::new(0.0, 0.0, -5.0),
            dir: DVec3::Z,
        };
        let i = hollow.intervals(&r);
        assert_eq!(spans(&i), vec![(4.0, 4.5), (5.5, 6.0)]);
        // Leaving the box's material into the cavity: the normal points
        // into the cavity, towards +z here (away from the material).
        assert_eq!(i[0].span.n1, DVec3::Z);
        assert_eq!((i[0].leaf0, i[0].leaf1), (0, 1));
    }
}
