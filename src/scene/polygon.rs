//! Triangulating one polygon face (an OBJ face of more than three corners).
//!
//! Design note: a face is cut in its own plane. The Newell normal gives that
//! plane for concave and slightly warped faces alike; the face is projected
//! onto the coordinate plane the normal is most aligned with (an affine map,
//! so containment and the signs of areas survive), and ear clipping cuts it.
//! Ear clipping is correct for every simple polygon whichever corner it starts
//! from, and only non-convex corners can block an ear, so a convex face costs
//! O(n) and comes out as the fan from its first corner (what a fan-splitting
//! reader such as tobj made of it). A face that has no plane or no simple
//! outline is an error, not a guess: a fan would silently fill a notch, and
//! the projection of a strongly warped face can cross itself.

use glam::{DVec2, DVec3};

/// A face is planar when every corner lies within this fraction of the
/// face's size (its bounding-box diagonal) of the plane through the
/// corners' centroid with the Newell normal.
pub const PLANARITY_TOLERANCE: f64 = 0.01;

/// Why a face cannot be cut into triangles.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PolygonError {
    /// A corner lies too far from the face's plane.
    #[error(
        "not planar: corner {corner} lies {distance:.3e} from the face's plane, \
         more than {}% of the face's size ({size:.3e})",
        PLANARITY_TOLERANCE * 100.0
    )]
    NotPlanar {
        /// 1-based corner within the face.
        corner: usize,
        distance: f64,
        size: f64,
    },
    /// Two edges of the outline cross or touch (corners are 1-based; edge
    /// `k` runs from corner `k` to the next one).
    #[error("self-intersecting: edge {first} meets edge {second}")]
    SelfIntersecting { first: usize, second: usize },
    /// The outline turns back on itself along a line.
    #[error("self-intersecting: the outline doubles back at corner {corner}")]
    DoublesBack { corner: usize },
    /// The signed area is zero although the corners span an area (a bow tie).
    #[error("self-intersecting: its signed area is zero")]
    ZeroSignedArea,
    /// Rounding left no ear (a nearly degenerate face).
    #[error("cannot be cut into triangles (nearly degenerate)")]
    NoEar,
}

/// Newell's normal: twice the vector area, robust for concave and warped faces.
pub fn newell(points: &[DVec3]) -> DVec3 {
    let n = points.len();
    let mut sum = DVec3::ZERO;
    for (i, &p) in points.iter().enumerate() {
        let q = points[(i + 1) % n];
        sum += DVec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    sum
}

/// Twice the signed area of the 2D triangle (a, b, c); positive counter-clockwise.
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// `r` lies in the bounding box of segment `p`–`q` (for collinear points).
fn within(p: DVec2, q: DVec2, r: DVec2) -> bool {
    r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
}

/// The closed segments a–b and c–d share a point.
fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    let opposite = |u: f64, v: f64| (u > 0.0 && v < 0.0) || (u < 0.0 && v > 0.0);
    if opposite(d1, d2) && opposite(d3, d4) {
        return true;
    }
    (d1 == 0.0 && within(c, d, a))
        || (d2 == 0.0 && within(c, d, b))
        || (d3 == 0.0 && within(a, b, c))
        || (d4 == 0.0 && within(a, b, d))
}

/// The face projected onto the coordinate plane most aligned with `normal`,
/// oriented so that its signed area is positive.
fn project(points: &[DVec3], normal: DVec3) -> Vec<DVec2> {
    let a = normal.abs();
    // Dropping axis k keeps the next two axes in cyclic order, so the
    // projection is counter-clockwise exactly when normal[k] > 0.
    let (k, u, v) = if a.z >= a.x && a.z >= a.y {
        (2, 0, 1)
    } else if a.x >= a.y {
        (0, 1, 2)
    } else {
        (1, 2, 0)
    };
    let flip = if normal[k] < 0.0 { -1.0 } else { 1.0 };
    points
        .iter()
        .map(|p| DVec2::new(flip * p[u], p[v]))
        .collect()
}

/// Checks that the outline `q` (counter-clockwise, no repeated consecutive
/// points) is simple; `corner[i]` is the 1-based face corner of `q[i]`.
fn check_simple(q: &[DVec2], corner: &[usize]) -> Result<(), PolygonError> {
    let n = q.len();
    for i in 0..n {
        let (a, b, c) = (q[(i + n - 1) % n], q[i], q[(i + 1) % n]);
        if orient(a, b, c) == 0.0 && (b - a).dot(c - b) < 0.0 {
            return Err(PolygonError::DoublesBack { corner: corner[i] });
        }
    }
    // Sort and sweep: only edges whose x ranges overlap are tested.
    let edge = |i: usize| (q[i], q[(i + 1) % n]);
    let mut order: Vec<usize> = (0..n).collect();
    let lo = |i: usize| q[i].x.min(q[(i + 1) % n].x);
    order.sort_by(|&a, &b| lo(a).total_cmp(&lo(b)));
    for (k, &i) in order.iter().enumerate() {
        let (a, b) = edge(i);
        let hi = a.x.max(b.x);
        for &j in &order[k + 1..] {
            if lo(j) > hi {
                break;
            }
            let adjacent = (i + 1) % n == j || (j + 1) % n == i;
            let (c, d) = edge(j);
            if !adjacent && segments_meet(a, b, c, d) {
                let (first, second) = (corner[i.min(j)], corner[i.max(j)]);
                return Err(PolygonError::SelfIntersecting { first, second });
            }
        }
    }
    Ok(())
}

/// Cuts a face into triangles of its corner indices, counter-clockwise
/// about the face's (Newell) normal like the face itself.
///
/// Three corners are returned as they are. Repeated consecutive corners
/// (equal points) are skipped; a face whose corners are all collinear or
/// equal has no area and comes back as its fan (zero-area triangles, which
/// the renderer drops). Errors: not planar within [`PLANARITY_TOLERANCE`],
/// a self-intersecting outline (edges that cross or touch, an outline that
/// doubles back, a bow tie whose signed area is zero).
pub fn triangulate(points: &[DVec3]) -> Result<Vec<[usize; 3]>, PolygonError> {
    let n = points.len();
    let fan = || (1..n.saturating_sub(1)).map(|i| [0, i, i + 1]).collect();
    if n <= 3 {
        return Ok(fan());
    }
    let keep: Vec<usize> = (0..n)
        .filter(|&i| points[i] != points[(i + n - 1) % n])
        .collect();
    let kept: Vec<DVec3> = keep.iter().map(|&i| points[i]).collect();
    let normal = newell(&kept);
    if normal == DVec3::ZERO || !normal.is_finite() {
        let spans_area = kept.len() >= 3
            && (1..kept.len() - 1)
                .any(|i| (kept[i] - kept[0]).cross(kept[i + 1] - kept[0]) != DVec3::ZERO);
        return if spans_area {
            Err(PolygonError::ZeroSignedArea)
        } else {
            Ok(fan())
        };
    }
    if kept.len() == 3 {
        return Ok(vec![[keep[0], keep[1], keep[2]]]);
    }
    let unit = normal.normalize();
    let centroid = kept.iter().sum::<DVec3>() / kept.len() as f64;
    let (lo, hi) = kept
        .iter()
        .fold((kept[0], kept[0]), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let size = (hi - lo).length();
    for (&i, &p) in keep.iter().zip(&kept) {
        let distance = (p - centroid).dot(unit).abs();
        if distance > PLANARITY_TOLERANCE * size {
            return Err(PolygonError::NotPlanar {
                corner: i + 1,
                distance,
                size,
            });
        }
    }
    let q = project(&kept, normal);
    let corners: Vec<usize> = keep.iter().map(|i| i + 1).collect();
    check_simple(&q, &corners)?;
    Ok(ear_clip(&q)
        .ok_or(PolygonError::NoEar)?
        .into_iter()
        .map(|t| t.map(|k| keep[k]))
        .collect())
}

/// Ear clipping of a simple counter-clockwise outline, starting at corner 1
/// so that a convex outline gives the fan from corner 0.
fn ear_clip(q: &[DVec2]) -> Option<Vec<[usize; 3]>> {
    let n = q.len();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let convex =
        |prev: &[usize], next: &[usize], i: usize| orient(q[prev[i]], q[i], q[next[i]]) > 0.0;
    let mut reflex: Vec<bool> = (0..n).map(|i| !convex(&prev, &next, i)).collect();
    let mut reflex_count = reflex.iter().filter(|&&r| r).count();
    let mut out = Vec::with_capacity(n - 2);
    let (mut remaining, mut i, mut failures) = (n, 1 % n, 0);
    while remaining > 3 {
        let (a, c) = (prev[i], next[i]);
        let mut ear = !reflex[i];
        if ear && reflex_count > 0 {
            // Only a non-convex corner can lie in a convex corner's triangle.
            let mut j = next[c];
            while j != a {
                if reflex[j]
                    && orient(q[a], q[i], q[j]) >= 0.0
                    && orient(q[i], q[c], q[j]) >= 0.0
                    && orient(q[c], q[a], q[j]) >= 0.0
                {
                    ear = false;
                    break;
                }
                j = next[j];
            }
        }
        if !ear {
            failures += 1;
            if failures > remaining {
                return None;
            }
            i = c;
            continue;
        }
        out.push([a, i, c]);
        next[a] = c;
        prev[c] = a;
        remaining -= 1;
        failures = 0;
        for k in [a, c] {
            let now = !convex(&prev, &next, k);
            if now != reflex[k] {
                reflex[k] = now;
                if now {
                    reflex_count += 1;
                } else {
                    reflex_count -= 1;
                }
            }
        }
        i = c;
    }
    out.push([prev[i], i, next[i]]);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of a 2D outline placed in the plane z = 0.
    fn flat(points: &[(f64, f64)]) -> Vec<DVec3> {
        points.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect()
    }

    /// Even-odd point in polygon (2D).
    fn inside(poly: &[DVec2], p: DVec2) -> bool {
        let mut odd = false;
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                odd = !odd;
            }
        }
        odd
    }

    fn strictly_inside_triangle(t: [DVec2; 3], p: DVec2) -> bool {
        orient(t[0], t[1], p) > 0.0 && orient(t[1], t[2], p) > 0.0 && orient(t[2], t[0], p) > 0.0
    }

    /// The triangles tile the face exactly: each is counter-clockwise about
    /// the face's normal, their areas add up to the face's, and every
    /// sample point of a fine grid (off the edges) is inside as many
    /// triangles as the face (0 or 1), so none lies outside it or overlaps
    /// another.
    fn check_tiling(points: &[DVec3], what: &str) {
        let triangles = triangulate(points).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(triangles.len(), points.len() - 2, "{what}");
        let normal = newell(points);
        let mut area = 0.0;
        for t in &triangles {
            let [a, b, c] = t.map(|k| points[k]);
            let n = (b - a).cross(c - a);
            assert!(
                n.dot(normal) > 0.0,
                "{what}: triangle {t:?} is not counter-clockwise"
            );
            area += n.length() / 2.0;
        }
        let face = normal.length() / 2.0;
        assert!(
            (area - face).abs() <= 1e-12 * face,
            "{what}: area {area} != {face}"
        );
        let q = project(points, normal);
        let (lo, hi) = q
            .iter()
            .fold((q[0], q[0]), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let steps = 97;
        for i in 0..=steps {
            for j in 0..=steps {
                // An irrational offset keeps samples off edges and corners.
                let f = DVec2::new(
                    (i as f64 + 0.372_819_451) / (steps + 1) as f64,
                    (j as f64 + 0.231_457_913) / (steps + 1) as f64,
                );
                let p = lo + (hi - lo) * f;
                let covering = triangles
                    .iter()
                    .filter(|t| strictly_inside_triangle(t.map(|k| q[k]), p))
                    .count();
                assert_eq!(
                    covering,
                    inside(&q, p) as usize,
                    "{what}: sample {p} is covered by {covering} triangles"
                );
            }
        }
    }

    /// Every rotation of the corner list, in each of a few planes (z = 0,
    /// upside down, and a tilted plane), tiles the face.
    fn check_every_rotation(outline: &[(f64, f64)], what: &str) {
        let base = flat(outline);
        let tilt = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 1.1);
        type Place = Box<dyn Fn(DVec3) -> DVec3>;
        let planes: [(&str, Place); 4] = [
            ("z=0", Box::new(|p| p)),
            ("facing -z", Box::new(|p: DVec3| DVec3::new(p.x, -p.y, 0.0))),
            ("x=3", Box::new(|p: DVec3| DVec3::new(3.0, p.x, p.y))),
            (
                "tilted",
                Box::new(move |p| tilt * p + DVec3::new(5.0, -2.0, 1.0)),
            ),
        ];
        for (plane, map) in &planes {
            let face: Vec<DVec3> = base.iter().map(|&p| map(p)).collect();
            for r in 0..face.len() {
                let mut rotated = face.clone();
                rotated.rotate_left(r);
                check_tiling(&rotated, &format!("{what} ({plane}, rotation {r})"));
            }
        }
    }

    /// The OBJ pentagon `f 3 4 5 1 2` over (0,0), (2,0), (2,2), (1,0.5),
    /// (0,2): a square with a notch cut into its top edge.
    const NOTCHED: [(f64, f64); 5] = [(2.0, 2.0), (1.0, 0.5), (0.0, 2.0), (0.0, 0.0), (2.0, 0.0)];

    #[test]
    fn the_notched_pentagon_keeps_its_notch_in_every_rotation() {
        check_every_rotation(&NOTCHED, "notched pentagon");
        // Area 4 - 1.5: the fan from the first corner would make it 4.
        let t = triangulate(&flat(&NOTCHED)).unwrap();
        let area: f64 = t
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| flat(&NOTCHED)[k]);
                (b - a).cross(c - a).z / 2.0
            })
            .sum();
        assert_eq!(area, 2.5);
        // The notch's tip is a corner of every triangle that reaches the
        // top edge's middle, and no triangle covers (1, 1.5).
        let q: Vec<DVec2> = NOTCHED.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
        for t in &t {
            assert!(!strictly_inside_triangle(
                t.map(|k| q[k]),
                DVec2::new(1.0, 1.5)
            ));
        }
    }

    #[test]
    fn other_concave_faces_in_every_rotation() {
        let shapes: [(&str, Vec<(f64, f64)>); 5] = [
            (
                "L",
                vec![
                    (0.0, 0.0),
                    (3.0, 0.0),
                    (3.0, 1.0),
                    (1.0, 1.0),
                    (1.0, 3.0),
                    (0.0, 3.0),
                ],
            ),
            (
                "comb",
                vec![
                    (0.0, 0.0),
                    (5.0, 0.0),
                    (5.0, 3.0),
                    (4.0, 3.0),
                    (4.0, 1.0),
                    (3.0, 1.0),
                    (3.0, 3.0),
                    (2.0, 3.0),
                    (2.0, 1.0),
                    (1.0, 1.0),
                    (1.0, 3.0),
                    (0.0, 3.0),
                ],
            ),
            (
                "arrow",
                vec![(0.0, 0.0), (2.0, 1.0), (4.0, 0.0), (2.0, 3.0)],
            ),
            (
                "star",
                (0..10)
                    .map(|i| {
                        let r = if i % 2 == 0 { 2.0 } else { 0.8 };
                        let a = std::f64::consts::TAU * i as f64 / 10.0;
                        (r * a.cos(), r * a.sin())
                    })
                    .collect(),
            ),
            (
                "collinear corners",
                vec![
                    (0.0, 0.0),
                    (1.0, 0.0),
                    (2.0, 0.0),
                    (2.0, 2.0),
                    (1.0, 1.0),
                    (0.0, 2.0),
                ],
            ),
        ];
        for (name, outline) in &shapes {
            check_every_rotation(outline, name);
        }
    }

    #[test]
    fn convex_faces_are_fans_from_the_first_corner() {
        let hexagon: Vec<(f64, f64)> = (0..6)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / 6.0;
                (a.cos(), a.sin())
            })
            .collect();
        let t = triangulate(&flat(&hexagon)).unwrap();
        assert_eq!(t, [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]);
        check_every_rotation(&hexagon, "hexagon");
    }

    #[test]
    fn bad_faces_are_rejected() {
        let bow_tie = flat(&[(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)]);
        assert_eq!(triangulate(&bow_tie), Err(PolygonError::ZeroSignedArea));
        // A bow tie with unequal loops has a non-zero signed area.
        let lopsided = flat(&[(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 1.0)]);
        assert!(matches!(
            triangulate(&lopsided),
            Err(PolygonError::SelfIntersecting {
                first: 1,
                second: 3
            })
        ));
        let pentagram: Vec<(f64, f64)> = (0..5)
            .map(|i| {
                let a = std::f64::consts::TAU * (2 * i) as f64 / 5.0;
                (a.cos(), a.sin())
            })
            .collect();
        assert!(matches!(
            triangulate(&flat(&pentagram)),
            Err(PolygonError::SelfIntersecting { .. })
        ));
        // Touching itself at a corner, and doubling back along an edge.
        let touching = flat(&[
            (0.0, 0.0),
            (4.0, 0.0),
            (2.0, 2.0),
            (4.0, 4.0),
            (0.0, 4.0),
            (2.0, 2.0),
        ]);
        assert!(matches!(
            triangulate(&touching),
            Err(PolygonError::SelfIntersecting { .. })
        ));
        let spike = flat(&[(0.0, 0.0), (2.0, 0.0), (3.0, 0.0), (1.0, 0.0), (1.0, 1.0)]);
        assert!(matches!(
            triangulate(&spike),
            Err(PolygonError::DoublesBack { corner: 3 })
        ));
        // A quad with one corner lifted 5% of its size out of the plane.
        let mut warped = flat(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
        warped[2].z = 0.05 * 2f64.sqrt();
        let e = triangulate(&warped).unwrap_err();
        assert!(matches!(e, PolygonError::NotPlanar { .. }), "{e}");
        assert!(e.to_string().starts_with("not planar: corner "), "{e}");
        // Within the tolerance it is cut as usual.
        warped[2].z = 0.002;
        assert_eq!(triangulate(&warped).unwrap(), [[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn degenerate_faces_come_back_as_fans() {
        let line = flat(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]);
        assert_eq!(triangulate(&line).unwrap(), [[0, 1, 2], [0, 2, 3]]);
        let point = vec![DVec3::ONE; 4];
        assert_eq!(triangulate(&point).unwrap().len(), 2);
        // A repeated corner is skipped: a triangle written with 4 corners.
        let repeated = flat(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (0.0, 1.0)]);
        assert_eq!(triangulate(&repeated).unwrap(), [[0, 1, 3]]);
        assert_eq!(
            triangulate(&flat(&[(0.0, 0.0), (1.0, 0.0)])).unwrap(),
            Vec::<[usize; 3]>::new()
        );
    }
}
