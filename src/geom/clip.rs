//! Clipping in homogeneous clip space and against screen rectangles.
//!
//! Design note: polygons are clipped before the perspective divide, against
//! the Vulkan view volume plus a guard plane `w >= W_MIN`, so the divide that
//! follows can never see `w <= 0` (points behind the eye cannot wrap around).
//! Every edge/plane intersection is computed from the edge's inside endpoint,
//! whichever direction the edge is walked in; an edge shared by two triangles
//! therefore yields bitwise identical new vertices, which keeps meshes
//! watertight after clipping. New vertices are then snapped exactly onto the
//! plane that made them.

use glam::{DVec2, DVec3, DVec4};

/// Attributes carried through clipping (linear in homogeneous clip space).
pub trait Lerp: Copy {
    /// `a + (b - a) * t`; `t = 0` gives `a`.
    fn lerp(a: &Self, b: &Self, t: f64) -> Self;
}

impl Lerp for () {
    fn lerp(_: &Self, _: &Self, _: f64) -> Self {}
}

impl Lerp for f64 {
    fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        a + (b - a) * t
    }
}

impl Lerp for DVec2 {
    fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        *a + (*b - *a) * t
    }
}

impl Lerp for DVec3 {
    fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        *a + (*b - *a) * t
    }
}

impl Lerp for DVec4 {
    fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        *a + (*b - *a) * t
    }
}

impl<A: Lerp, B: Lerp> Lerp for (A, B) {
    fn lerp(a: &Self, b: &Self, t: f64) -> Self {
        (A::lerp(&a.0, &b.0, t), B::lerp(&a.1, &b.1, t))
    }
}

/// A polygon vertex in clip space with its attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex<A> {
    /// Homogeneous clip-space position.
    pub clip: DVec4,
    /// Attributes, interpolated linearly in clip space.
    pub attr: A,
}

/// Smallest `w` that survives clipping (guard plane `w >= W_MIN`).
pub const W_MIN: f64 = 1e-12;

/// Number of clipping planes: six view-volume planes plus the guard plane.
const PLANES: usize = 7;

/// Per-plane distances for a clip-space point (inside when all >= 0).
///
/// Order: `w+x`, `w-x`, `w+y`, `w-y`, `z`, `w-z`, `w-W_MIN`.
pub fn plane_distances(p: DVec4) -> [f64; 7] {
    [
        p.w + p.x,
        p.w - p.x,
        p.w + p.y,
        p.w - p.y,
        p.z,
        p.w - p.z,
        p.w - W_MIN,
    ]
}

fn distance(p: DVec4, plane: usize) -> f64 {
    match plane {
        0 => p.w + p.x,
        1 => p.w - p.x,
        2 => p.w + p.y,
        3 => p.w - p.y,
        4 => p.z,
        5 => p.w - p.z,
        _ => p.w - W_MIN,
    }
}

/// Puts `p` exactly on `plane` (it is already there up to rounding).
fn snap(p: &mut DVec4, plane: usize) {
    match plane {
        0 => p.x = -p.w,
        1 => p.x = p.w,
        2 => p.y = -p.w,
        3 => p.y = p.w,
        4 => p.z = 0.0,
        5 => p.z = p.w,
        _ => p.w = W_MIN,
    }
}

/// Intersection of edge (inside `a`, outside `b`) with `plane`; `da > 0 > db`.
fn intersect<A: Lerp>(
    a: &ClipVertex<A>,
    da: f64,
    b: &ClipVertex<A>,
    db: f64,
    plane: usize,
) -> ClipVertex<A> {
    let t = da / (da - db);
    let mut clip = a.clip + (b.clip - a.clip) * t;
    snap(&mut clip, plane);
    ClipVertex {
        clip,
        attr: A::lerp(&a.attr, &b.attr, t),
    }
}

/// Sutherland-Hodgman against the six planes w+x>=0, w-x>=0, w+y>=0, w-y>=0, z>=0, w-z>=0, plus a guard plane w >= W_MIN (tiny, e.g. 1e-12) so nothing is ever divided by w <= 0.
/// Input: a convex or concave polygon as a closed cyclic vertex list. Output: a closed cyclic list (first vertex not repeated) with >= 3 vertices, or empty when nothing remains.
///
/// Points exactly on a plane count as inside, so a polygon lying in a plane is
/// returned unchanged. Consecutive identical positions are merged. A concave
/// polygon cut into several pieces comes back as one polygon joined by
/// zero-area edges along the plane (its signed area is still right). Any
/// non-finite input coordinate yields an empty result.
pub fn clip_polygon<A: Lerp>(poly: &[ClipVertex<A>]) -> Vec<ClipVertex<A>> {
    if poly.len() < 3 || poly.iter().any(|v| !v.clip.is_finite()) {
        return Vec::new();
    }
    let mut cur: Vec<ClipVertex<A>> = poly.to_vec();
    let mut next: Vec<ClipVertex<A>> = Vec::with_capacity(poly.len() + PLANES);
    for plane in 0..PLANES {
        let dist: Vec<f64> = cur.iter().map(|v| distance(v.clip, plane)).collect();
        if dist.iter().all(|&d| d >= 0.0) {
            continue;
        }
        next.clear();
        let n = cur.len();
        for i in 0..n {
            let j = (i + n - 1) % n; // edge j -> i
            let (ds, de) = (dist[j], dist[i]);
            let (s_in, e_in) = (ds >= 0.0, de >= 0.0);
            if s_in != e_in {
                // Canonical order: always from the inside end. An inside end
                // lying on the plane is itself the intersection.
                let (a, da, b, db) = if s_in {
                    (&cur[j], ds, &cur[i], de)
                } else {
                    (&cur[i], de, &cur[j], ds)
                };
                if da > 0.0 {
                    next.push(intersect(a, da, b, db, plane));
                }
            }
            if e_in {
                next.push(cur[i]);
            }
        }
        std::mem::swap(&mut cur, &mut next);
        if cur.is_empty() {
            return cur;
        }
    }
    cur.dedup_by(|b, a| a.clip == b.clip);
    while cur.len() > 1 && cur[0].clip == cur[cur.len() - 1].clip {
        cur.pop();
    }
    if cur.len() < 3 || cur.iter().any(|v| !v.clip.is_finite()) {
        return Vec::new();
    }
    cur
}

/// Parametric (Liang-Barsky style) clip of a segment in homogeneous space against the same planes: the kept t-range, or None.
///
/// The kept part is `a + (b - a) t` for `t` in the returned `(t0, t1)`,
/// `0 <= t0 <= t1 <= 1`. Non-finite input gives `None`.
pub fn clip_segment(a: DVec4, b: DVec4) -> Option<(f64, f64)> {
    clip_segment_planes(a, b, 0..7)
}

/// [`clip_segment`] against the depth planes and the guard plane only
/// (z >= 0, w - z >= 0, w >= W_MIN): what must happen before the divide by w,
/// leaving x and y to a 2D clipper such as Cohen-Sutherland.
pub fn clip_segment_depth(a: DVec4, b: DVec4) -> Option<(f64, f64)> {
    clip_segment_planes(a, b, 4..7)
}

fn clip_segment_planes(a: DVec4, b: DVec4, planes: std::ops::Range<usize>) -> Option<(f64, f64)> {
    if !a.is_finite() || !b.is_finite() {
        return None;
    }
    let da = plane_distances(a);
    let db = plane_distances(b);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (&p, &q) in da[planes.clone()].iter().zip(db[planes].iter()) {
        if p < 0.0 && q < 0.0 {
            return None;
        }
        if p < 0.0 {
            t0 = t0.max(p / (p - q)); // entering
        } else if q < 0.0 {
            t1 = t1.min(p / (p - q)); // leaving
        }
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// Axis-aligned rectangle `x0 <= x <= x1`, `y0 <= y <= y1` (boundary inside).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Minimum x.
    pub x0: f64,
    /// Minimum y.
    pub y0: f64,
    /// Maximum x.
    pub x1: f64,
    /// Maximum y.
    pub y1: f64,
}

/// Outcode bit: `x < x0`.
pub const LEFT: u8 = 1;
/// Outcode bit: `x > x1`.
pub const RIGHT: u8 = 2;
/// Outcode bit: `y < y0` ("bottom" in y-up terms; the top row of a y-down framebuffer).
pub const BOTTOM: u8 = 4;
/// Outcode bit: `y > y1`.
pub const TOP: u8 = 8;

/// Cohen-Sutherland outcode: [`LEFT`] = 1 (x < x0), [`RIGHT`] = 2 (x > x1),
/// [`BOTTOM`] = 4 (y < y0), [`TOP`] = 8 (y > y1); 0 inside or on the boundary.
pub fn outcode(p: DVec2, r: &Rect) -> u8 {
    let mut c = 0;
    if p.x < r.x0 {
        c |= LEFT;
    } else if p.x > r.x1 {
        c |= RIGHT;
    }
    if p.y < r.y0 {
        c |= BOTTOM;
    } else if p.y > r.y1 {
        c |= TOP;
    }
    c
}

/// Cohen-Sutherland line clip: the part of segment `p0 p1` inside `r`, endpoints in the same order.
///
/// `None` when nothing is inside, for non-finite input, or for an inverted rectangle.
/// New endpoints are computed from the original segment and lie exactly on
/// the boundary they were clipped to.
pub fn cohen_sutherland(p0: DVec2, p1: DVec2, r: &Rect) -> Option<(DVec2, DVec2)> {
    let rect_ok = r.x0.is_finite()
        && r.y0.is_finite()
        && r.x1.is_finite()
        && r.y1.is_finite()
        && r.x0 <= r.x1
        && r.y0 <= r.y1;
    if !rect_ok || !p0.is_finite() || !p1.is_finite() {
        return None;
    }
    let d = p1 - p0;
    let at_x = |x: f64| {
        let t = ((x - p0.x) / d.x).clamp(0.0, 1.0);
        DVec2::new(x, p0.y + d.y * t)
    };
    let at_y = |y: f64| {
        let t = ((y - p0.y) / d.y).clamp(0.0, 1.0);
        DVec2::new(p0.x + d.x * t, y)
    };
    let (mut a, mut b) = (p0, p1);
    let (mut ca, mut cb) = (outcode(a, r), outcode(b, r));
    // Each step fixes one coordinate exactly; 8 steps suffice unless rounding
    // makes a corner crossing ping-pong between two edges.
    for _ in 0..16 {
        if ca | cb == 0 {
            return Some((a, b));
        }
        if ca & cb != 0 {
            return None;
        }
        let out = if ca != 0 { ca } else { cb };
        // The other endpoint is not beyond this edge, so the divisor is non-zero.
        let p = if out & TOP != 0 {
            at_y(r.y1)
        } else if out & BOTTOM != 0 {
            at_y(r.y0)
        } else if out & RIGHT != 0 {
            at_x(r.x1)
        } else {
            at_x(r.x0)
        };
        if ca != 0 {
            a = p;
            ca = outcode(a, r);
        } else {
            b = p;
            cb = outcode(b, r);
        }
    }
    // Only reachable through the rounding ping-pong at a corner: both points
    // are within rounding of the rectangle.
    let lo = DVec2::new(r.x0, r.y0);
    let hi = DVec2::new(r.x1, r.y1);
    Some((a.clamp(lo, hi), b.clamp(lo, hi)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn v(x: f64, y: f64, z: f64, w: f64) -> ClipVertex<()> {
        ClipVertex {
            clip: DVec4::new(x, y, z, w),
            attr: (),
        }
    }

    fn inside(p: DVec4, tol: f64) -> bool {
        plane_distances(p).iter().all(|&d| d >= -tol)
    }

    /// Signed area of the projection onto xy after the divide.
    fn area<A>(poly: &[ClipVertex<A>]) -> f64 {
        let n = poly.len();
        (0..n)
            .map(|i| {
                let a = poly[i].clip.truncate() / poly[i].clip.w;
                let b = poly[(i + 1) % n].clip.truncate() / poly[(i + 1) % n].clip.w;
                a.x * b.y - a.y * b.x
            })
            .sum::<f64>()
            * 0.5
    }

    fn cross2(o: DVec2, a: DVec2, b: DVec2) -> f64 {
        (a - o).perp_dot(b - o)
    }

    fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
        let d1 = cross2(a, b, c);
        let d2 = cross2(a, b, d);
        let d3 = cross2(c, d, a);
        let d4 = cross2(c, d, b);
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    }

    /// A closed polygon (after the divide) whose non-adjacent edges do not cross.
    fn assert_simple_closed<A>(poly: &[ClipVertex<A>]) {
        let n = poly.len();
        assert!(n >= 3);
        let p: Vec<DVec2> = poly
            .iter()
            .map(|v| v.clip.truncate().truncate() / v.clip.w)
            .collect();
        for i in 0..n {
            assert!(inside(poly[i].clip, 1e-9 * poly[i].clip.w.abs()));
            assert_ne!(poly[i].clip, poly[(i + 1) % n].clip, "repeated vertex");
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue; // adjacent through the closing edge
                }
                assert!(
                    !segments_cross(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]),
                    "edges {i} and {j} cross"
                );
            }
        }
    }

    #[test]
    fn triangle_crossing_near_plane() {
        // z goes from -1 to 1 along the x = 0 edges; z = 0 halfway.
        let tri = [
            v(0.0, -0.5, -1.0, 2.0),
            v(0.5, 0.5, 1.0, 2.0),
            v(-0.5, 0.5, 1.0, 2.0),
        ];
        let out = clip_polygon(&tri);
        assert_eq!(out.len(), 4);
        assert_simple_closed(&out);
        for p in &out {
            assert!(p.clip.z >= 0.0);
        }
        // The two new vertices are the edge midpoints, exactly on z = 0.
        let news: Vec<DVec4> = out.iter().map(|p| p.clip).filter(|c| c.z == 0.0).collect();
        assert_eq!(news.len(), 2);
        assert!(news.contains(&DVec4::new(0.25, 0.0, 0.0, 2.0)));
        assert!(news.contains(&DVec4::new(-0.25, 0.0, 0.0, 2.0)));
        assert!(area(&out) > 0.0, "orientation kept");
    }

    #[test]
    fn behind_the_eye_is_empty() {
        let tri = [
            v(0.0, 0.0, -0.5, -1.0),
            v(1.0, 0.0, -0.5, -1.0),
            v(0.0, 1.0, -0.5, -2.0),
        ];
        assert!(clip_polygon(&tri).is_empty());
        // Mirror image of a visible triangle through the origin (-p) is also gone.
        let tri = [
            v(-0.1, -0.1, -0.5, -1.0),
            v(-0.2, 0.1, -0.5, -1.0),
            v(0.1, -0.2, -0.5, -1.0),
        ];
        assert!(clip_polygon(&tri).is_empty());
    }

    #[test]
    fn near_zero_w_never_escapes() {
        let tris = [
            [
                v(0.0, 0.0, 0.0, 0.0),
                v(0.5, 0.0, 0.5, 1.0),
                v(0.0, 0.5, 0.5, 1.0),
            ],
            [
                v(0.0, 0.0, 0.0, 1e-15),
                v(1e-15, 1e-15, 1e-16, 1e-15),
                v(0.3, 0.2, 0.1, 1.0),
            ],
            [
                v(1e-13, -1e-13, 0.0, -1e-13),
                v(0.5, 0.0, 0.5, 1.0),
                v(0.0, 0.5, 0.5, 1e-300),
            ],
        ];
        for tri in tris {
            let out = clip_polygon(&tri);
            assert!(!out.is_empty());
            for p in out {
                assert!(p.clip.w >= W_MIN, "w = {}", p.clip.w);
                let ndc = p.clip.truncate() / p.clip.w;
                assert!(ndc.is_finite());
                assert!(inside(p.clip, 1e-9 * p.clip.w));
            }
        }
    }

    #[test]
    fn lying_on_planes_is_kept_unchanged() {
        let on_near = [
            v(0.0, 0.0, 0.0, 1.0),
            v(1.0, 0.0, 0.0, 1.0),
            v(0.0, 1.0, 0.0, 1.0),
        ];
        assert_eq!(clip_polygon(&on_near), on_near.to_vec());
        let on_right = [
            v(2.0, 0.0, 0.5, 2.0),
            v(1.0, -1.0, 0.1, 1.0),
            v(1.0, 1.0, 0.9, 1.0),
        ];
        assert_eq!(clip_polygon(&on_right), on_right.to_vec());
        // The whole view-volume face of the far plane, corners included.
        let far_face = [
            v(-1.0, -1.0, 1.0, 1.0),
            v(1.0, -1.0, 1.0, 1.0),
            v(1.0, 1.0, 1.0, 1.0),
            v(-1.0, 1.0, 1.0, 1.0),
        ];
        assert_eq!(clip_polygon(&far_face), far_face.to_vec());
        // Touching a plane in one vertex or one edge only leaves nothing.
        let touch = [
            v(1.0, 0.0, 0.5, 1.0),
            v(3.0, 0.0, 0.5, 1.0),
            v(3.0, 0.5, 0.5, 1.0),
        ];
        assert!(clip_polygon(&touch).is_empty());
        let touch_edge = [
            v(1.0, 0.0, 0.5, 1.0),
            v(1.0, 0.5, 0.5, 1.0),
            v(3.0, 0.5, 0.5, 1.0),
        ];
        assert!(clip_polygon(&touch_edge).is_empty());
    }

    #[test]
    fn wholly_outside_and_inside() {
        let outside = [
            v(2.0, 0.0, 0.5, 1.0),
            v(3.0, 0.0, 0.5, 1.0),
            v(2.5, 1.0, 0.5, 1.0),
        ];
        assert!(clip_polygon(&outside).is_empty());
        let beyond_far = [
            v(0.0, 0.0, 1.5, 1.0),
            v(0.5, 0.0, 1.5, 1.0),
            v(0.0, 0.5, 1.5, 1.0),
        ];
        assert!(clip_polygon(&beyond_far).is_empty());
        let in_tri = [
            ClipVertex {
                clip: DVec4::new(0.1, 0.2, 0.3, 1.0),
                attr: 1.0,
            },
            ClipVertex {
                clip: DVec4::new(-0.5, 0.2, 0.7, 2.0),
                attr: 2.0,
            },
            ClipVertex {
                clip: DVec4::new(0.0, -0.9, 0.1, 1.0),
                attr: 3.0,
            },
        ];
        assert_eq!(clip_polygon(&in_tri), in_tri.to_vec());
        assert!(clip_polygon::<()>(&[]).is_empty());
        assert!(clip_polygon(&in_tri[..2]).is_empty());
        let mut nan = in_tri;
        nan[1].clip.y = f64::NAN;
        assert!(clip_polygon(&nan).is_empty());
    }

    #[test]
    fn attributes_follow_the_same_t() {
        // attr = clip position: the interpolated attribute must equal the position
        // (before snapping, which only moves it by rounding).
        let mk = |x, y, z, w| {
            let c = DVec4::new(x, y, z, w);
            ClipVertex { clip: c, attr: c }
        };
        let tri = [
            mk(-3.0, 0.1, 0.5, 1.0),
            mk(3.0, -0.2, 0.4, 1.0),
            mk(0.3, 4.0, 0.6, 1.5),
        ];
        let out = clip_polygon(&tri);
        assert!(out.len() > 3);
        for p in out {
            assert!((p.attr - p.clip).abs().max_element() < 1e-12);
        }
    }

    #[test]
    fn area_preserved_by_planes_not_crossed() {
        // A square at w = 1, z = 0.5 crossing only x <= 1: area 1.5 * 1 of 2 * 1.
        let sq = [
            v(-0.5, -0.5, 0.5, 1.0),
            v(1.5, -0.5, 0.5, 1.0),
            v(1.5, 0.5, 0.5, 1.0),
            v(-0.5, 0.5, 0.5, 1.0),
        ];
        let out = clip_polygon(&sq);
        assert_simple_closed(&out);
        assert!((area(&out) - 1.5).abs() < 1e-12);
        // Clipping again crosses nothing: same polygon, same area.
        let again = clip_polygon(&out);
        assert_eq!(again, out);
        // Wholly inside: area identical.
        let small = [
            v(-0.5, -0.5, 0.5, 1.0),
            v(0.5, -0.5, 0.5, 1.0),
            v(0.0, 0.5, 0.5, 1.0),
        ];
        assert_eq!(area(&clip_polygon(&small)), area(&small));
        // Concave U cut through both prongs by y <= 1: area 1.25 - 0.25.
        let u = [
            v(-0.5, -0.5, 0.5, 1.0),
            v(0.5, -0.5, 0.5, 1.0),
            v(0.5, 1.5, 0.5, 1.0),
            v(0.25, 1.5, 0.5, 1.0),
            v(0.25, 0.0, 0.5, 1.0),
            v(-0.25, 0.0, 0.5, 1.0),
            v(-0.25, 1.5, 0.5, 1.0),
            v(-0.5, 1.5, 0.5, 1.0),
        ];
        assert!((area(&u) - 1.25).abs() < 1e-12);
        let out = clip_polygon(&u);
        assert!((area(&out) - 1.0).abs() < 1e-12);
        for p in &out {
            assert!(inside(p.clip, 0.0));
        }
    }

    #[test]
    fn convex_clips_are_simple_closed_polygons() {
        let mut rng = Pcg64::seed_from_u64(99);
        for _ in 0..2000 {
            // A random triangle at constant w (projective images of convex
            // polygons with w > 0 stay convex after the divide).
            let w = rng.random_range(0.5..3.0);
            let tri: Vec<_> = (0..3)
                .map(|_| {
                    v(
                        rng.random_range(-3.0..3.0) * w,
                        rng.random_range(-3.0..3.0) * w,
                        rng.random_range(-1.0..2.0) * w,
                        w,
                    )
                })
                .collect();
            let out = clip_polygon(&tri);
            if !out.is_empty() {
                assert_simple_closed(&out);
                assert!(out.len() <= 3 + 6);
                // Orientation is kept.
                assert!(area(&out) * area(&tri) >= 0.0);
            }
        }
    }

    #[test]
    fn shared_edge_is_watertight() {
        // Tag the shared edge with attr 0 and the apexes with 1: output vertices
        // with attr exactly 0 lie on the shared edge.
        let tag = |c: DVec4, a: f64| ClipVertex { clip: c, attr: a };
        let check = |p: DVec4, q: DVec4, r1: DVec4, r2: DVec4| -> usize {
            let t1 = [tag(p, 0.0), tag(q, 0.0), tag(r1, 1.0)];
            let t2 = [tag(q, 0.0), tag(p, 0.0), tag(r2, 1.0)];
            let o1 = clip_polygon(&t1);
            let o2 = clip_polygon(&t2);
            if o1.is_empty() || o2.is_empty() {
                return 0;
            }
            let on_edge = |o: &[ClipVertex<f64>]| {
                let mut s: Vec<[u64; 4]> = o
                    .iter()
                    .filter(|v| v.attr == 0.0)
                    .map(|v| v.clip.to_array().map(f64::to_bits))
                    .collect();
                s.sort();
                s
            };
            let (e1, e2) = (on_edge(&o1), on_edge(&o2));
            assert_eq!(e1, e2, "p {p} q {q}");
            e1.len()
        };
        // Hand case: the edge crosses x = w and z = 0.
        let n = check(
            DVec4::new(0.1, 0.0, 0.5, 1.0),
            DVec4::new(2.3, 0.2, -0.7, 1.1),
            DVec4::new(0.3, 0.9, 0.5, 1.0),
            DVec4::new(0.3, -0.9, 0.5, 1.0),
        );
        assert_eq!(n, 2);
        let mut rng = Pcg64::seed_from_u64(7);
        let r4 = |rng: &mut Pcg64| {
            DVec4::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-1.0..2.0),
                rng.random_range(-0.5..2.0),
            )
        };
        let mut shared = 0;
        for _ in 0..5000 {
            let (p, q, r1, r2) = (r4(&mut rng), r4(&mut rng), r4(&mut rng), r4(&mut rng));
            shared += check(p, q, r1, r2);
        }
        assert!(
            shared > 1000,
            "fuzz exercised {shared} shared-edge vertices"
        );
    }

    #[test]
    fn random_fuzz_outputs_are_inside() {
        let mut rng = Pcg64::seed_from_u64(1234);
        let mut kept = 0;
        for i in 0..5000 {
            let n = rng.random_range(3..9);
            let scale = if i % 3 == 0 { 1e-10 } else { 1.0 };
            let poly: Vec<_> = (0..n)
                .map(|_| ClipVertex {
                    clip: DVec4::new(
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-2.0..3.0),
                        rng.random_range(-1.0..2.0),
                    ) * scale,
                    attr: DVec3::new(rng.random(), rng.random(), rng.random()),
                })
                .collect();
            let out = clip_polygon(&poly);
            assert!(out.is_empty() || out.len() >= 3);
            kept += usize::from(!out.is_empty());
            for p in &out {
                assert!(p.clip.is_finite() && p.attr.is_finite());
                assert!(p.clip.w >= W_MIN);
                assert!(inside(p.clip, 1e-9 * p.clip.w.abs()), "{}", p.clip);
                assert!((p.clip.truncate() / p.clip.w).is_finite());
                // Attributes are convex combinations of the inputs.
                assert!(p.attr.min_element() >= -1e-12 && p.attr.max_element() <= 1.0 + 1e-12);
            }
        }
        assert!(kept > 500, "only {kept} polygons survived");
    }

    #[test]
    fn segment_clipping() {
        let inside_a = DVec4::new(0.0, 0.0, 0.5, 1.0);
        let inside_b = DVec4::new(0.5, -0.5, 0.2, 1.0);
        assert_eq!(clip_segment(inside_a, inside_b), Some((0.0, 1.0)));
        assert_eq!(clip_segment(inside_a, inside_a), Some((0.0, 1.0)));
        // Crosses x = w at x = 1: from x = 0 to x = 2 -> t = 0.5.
        let out_r = DVec4::new(2.0, 0.0, 0.5, 1.0);
        assert_eq!(clip_segment(inside_a, out_r), Some((0.0, 0.5)));
        assert_eq!(clip_segment(out_r, inside_a), Some((0.5, 1.0)));
        // Through the whole volume along x: -3 .. 3 keeps [1/3, 2/3].
        let (t0, t1) = clip_segment(
            DVec4::new(-3.0, 0.0, 0.5, 1.0),
            DVec4::new(3.0, 0.0, 0.5, 1.0),
        )
        .unwrap();
        assert!((t0 - 1.0 / 3.0).abs() < 1e-15 && (t1 - 2.0 / 3.0).abs() < 1e-15);
        // Wholly outside one plane.
        assert_eq!(clip_segment(out_r, DVec4::new(3.0, 1.0, 0.5, 1.0)), None);
        // Outside different planes but missing the volume (corner cut).
        assert_eq!(
            clip_segment(
                DVec4::new(0.0, 2.5, 0.5, 1.0),
                DVec4::new(2.5, 0.0, 0.5, 1.0)
            ),
            None
        );
        // Both behind the eye.
        assert_eq!(
            clip_segment(
                DVec4::new(0.0, 0.0, -1.0, -1.0),
                DVec4::new(0.1, 0.0, -0.5, -2.0)
            ),
            None
        );
        // From behind the eye into the volume: the kept part has w >= W_MIN.
        let a = DVec4::new(0.0, 0.0, 0.0, -1.0);
        let b = DVec4::new(0.0, 0.0, 0.5, 1.0);
        let (t0, t1) = clip_segment(a, b).unwrap();
        assert_eq!(t1, 1.0);
        assert!((a + (b - a) * t0).w >= W_MIN * (1.0 - 1e-9));
        // Lying exactly in a plane is kept.
        assert_eq!(
            clip_segment(
                DVec4::new(1.0, 0.0, 0.5, 1.0),
                DVec4::new(1.0, 1.0, 0.5, 1.0)
            ),
            Some((0.0, 1.0))
        );
        assert_eq!(clip_segment(DVec4::NAN, inside_a), None);
    }

    const R: Rect = Rect {
        x0: 0.0,
        y0: 0.0,
        x1: 4.0,
        y1: 2.0,
    };

    fn d2(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    /// The clipped segment lies on and within the original, and inside R.
    fn assert_sub_segment(p0: DVec2, p1: DVec2, q0: DVec2, q1: DVec2) {
        let d = p1 - p0;
        for q in [q0, q1] {
            assert_eq!(outcode(q, &R), 0, "{q} outside");
            let rel = q - p0;
            assert!(d.perp_dot(rel).abs() <= 1e-12 * d.length_squared().max(1.0));
            let t = rel.dot(d) / d.length_squared();
            assert!((-1e-12..=1.0 + 1e-12).contains(&t), "t = {t}");
        }
        // Same direction as the original.
        assert!((q1 - q0).dot(d) >= 0.0);
    }

    #[test]
    fn outcodes() {
        assert_eq!(outcode(d2(1.0, 1.0), &R), 0);
        assert_eq!(outcode(d2(0.0, 2.0), &R), 0);
        assert_eq!(outcode(d2(-1.0, 1.0), &R), LEFT);
        assert_eq!(outcode(d2(5.0, 1.0), &R), RIGHT);
        assert_eq!(outcode(d2(1.0, -1.0), &R), BOTTOM);
        assert_eq!(outcode(d2(1.0, 3.0), &R), TOP);
        assert_eq!(outcode(d2(-1.0, 3.0), &R), LEFT | TOP);
        assert_eq!(outcode(d2(5.0, -1.0), &R), RIGHT | BOTTOM);
    }

    #[test]
    fn cohen_sutherland_cases() {
        // Trivial accept returns the input untouched.
        let (a, b) = (d2(0.5, 0.5), d2(3.0, 1.5));
        assert_eq!(cohen_sutherland(a, b, &R), Some((a, b)));
        // Trivial reject (both right), and a rejected line missing a corner.
        assert_eq!(cohen_sutherland(d2(5.0, 0.0), d2(6.0, 3.0), &R), None);
        assert_eq!(cohen_sutherland(d2(-1.0, 1.0), d2(1.0, 3.5), &R), None);
        // Each boundary, crossing from inside.
        let c = d2(2.0, 1.0);
        for (out, want) in [
            (d2(-2.0, 1.0), d2(0.0, 1.0)),
            (d2(6.0, 1.0), d2(4.0, 1.0)),
            (d2(2.0, -3.0), d2(2.0, 0.0)),
            (d2(2.0, 5.0), d2(2.0, 2.0)),
        ] {
            let (q0, q1) = cohen_sutherland(c, out, &R).unwrap();
            assert_eq!((q0, q1), (c, want));
            let (q0, q1) = cohen_sutherland(out, c, &R).unwrap();
            assert_eq!((q0, q1), (want, c));
        }
        // Through the middle, both ends clipped.
        let (p0, p1) = (d2(-1.0, -0.5), d2(5.0, 2.5));
        let (q0, q1) = cohen_sutherland(p0, p1, &R).unwrap();
        assert_sub_segment(p0, p1, q0, q1);
        assert_eq!((q0, q1), (d2(0.0, 0.0), d2(4.0, 2.0)));
        // Corner-crossing lines: exactly through corners and just inside one.
        let (q0, q1) = cohen_sutherland(d2(-1.0, 3.0), d2(1.0, 1.0), &R).unwrap();
        assert_eq!(q0, d2(0.0, 2.0));
        assert_eq!(q1, d2(1.0, 1.0));
        let (p0, p1) = (d2(-1.0, 2.9), d2(5.0, -0.1));
        let (q0, q1) = cohen_sutherland(p0, p1, &R).unwrap();
        assert_sub_segment(p0, p1, q0, q1);
        // Touching a corner only: a single-point segment.
        let (q0, q1) = cohen_sutherland(d2(-1.0, 1.0), d2(1.0, -1.0), &R).unwrap();
        assert_eq!((q0, q1), (d2(0.0, 0.0), d2(0.0, 0.0)));
        // Endpoints on the boundary are inside; segments along an edge too.
        let (a, b) = (d2(0.0, 0.0), d2(4.0, 2.0));
        assert_eq!(cohen_sutherland(a, b, &R), Some((a, b)));
        let (a, b) = (d2(-1.0, 2.0), d2(5.0, 2.0));
        assert_eq!(
            cohen_sutherland(a, b, &R),
            Some((d2(0.0, 2.0), d2(4.0, 2.0)))
        );
        // Bad input.
        assert_eq!(cohen_sutherland(d2(f64::NAN, 0.0), b, &R), None);
        let inverted = Rect {
            x0: 1.0,
            y0: 0.0,
            x1: 0.0,
            y1: 1.0,
        };
        assert_eq!(
            cohen_sutherland(d2(0.5, 0.5), d2(0.6, 0.5), &inverted),
            None
        );
    }

    #[test]
    fn cohen_sutherland_fuzz() {
        let mut rng = Pcg64::seed_from_u64(3);
        for _ in 0..20000 {
            let p0 = d2(rng.random_range(-3.0..7.0), rng.random_range(-3.0..5.0));
            let p1 = d2(rng.random_range(-3.0..7.0), rng.random_range(-3.0..5.0));
            match cohen_sutherland(p0, p1, &R) {
                Some((q0, q1)) => assert_sub_segment(p0, p1, q0, q1),
                None => {
                    // Sample the segment: nothing may be strictly inside.
                    for k in 0..=64 {
                        let q = p0 + (p1 - p0) * (k as f64 / 64.0);
                        let strictly = q.x > R.x0 + 1e-9
                            && q.x < R.x1 - 1e-9
                            && q.y > R.y0 + 1e-9
                            && q.y < R.y1 - 1e-9;
                        assert!(!strictly, "{p0} {p1} rejected but {q} inside");
                    }
                }
            }
        }
    }
}
