//! Back-face tests (meshes are counter-clockwise when seen from outside).
//!
//! Design note: two tests exist because they answer at different stages. The
//! object-space N·V test runs before projection and also serves lighting; the
//! screen-space area sign runs after the divide, where it is exact for what is
//! actually rasterised. For vertices in front of the eye the two agree (the
//! tests check this), so either may be used for culling.

use glam::{DVec2, DVec3};

use crate::geom::camera::Viewer;

/// N·V test in world/camera space: N = (b-a)×(c-a); V = eye - a (Viewer::Point) or the direction (Viewer::Direction). true when N·V > 0.
///
/// Degenerate triangles and NaN input give `false`.
pub fn faces_viewer(tri: [DVec3; 3], viewer: &Viewer) -> bool {
    let [a, b, c] = tri;
    let n = (b - a).cross(c - a);
    let v = match *viewer {
        Viewer::Point(eye) => eye - a,
        Viewer::Direction(dir) => dir,
    };
    n.dot(v) > 0.0
}

/// Twice the signed area in framebuffer coordinates (x right, **y down**).
///
/// This is the plain shoelace sum `(p1 - p0) x (p2 - p0)`; because y points
/// down, a triangle that looks counter-clockwise on screen gives a negative value.
pub fn signed_area2(p: [DVec2; 3]) -> f64 {
    (p[1] - p[0]).perp_dot(p[2] - p[0])
}

/// Front-facing by the projected area's sign: with y down, a CCW-from-the-viewer triangle has negative shoelace area.
pub fn front_facing_on_screen(p: [DVec2; 3]) -> bool {
    signed_area2(p) < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::camera::{Camera, CameraSpec, LookAt, Phigs, Projection, Window};
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    const W: f64 = 640.0;
    const H: f64 = 480.0;

    /// World point -> framebuffer (y down); `None` when not in front of the eye.
    fn to_fb(cam: &Camera, p: DVec3) -> Option<DVec2> {
        let c = cam.clip_from_world() * p.extend(1.0);
        if c.w <= 1e-9 {
            return None;
        }
        let (x, y) = (c.x / c.w, c.y / c.w);
        Some(DVec2::new((x + 1.0) / 2.0 * W, (1.0 - y) / 2.0 * H))
    }

    /// Unit cube [-1, 1]^3 as 12 triangles, CCW from outside, grouped by face.
    fn cube() -> Vec<[[DVec3; 3]; 2]> {
        let mut faces = Vec::new();
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let mut n = DVec3::ZERO;
                n[axis] = sign;
                // Two in-plane directions with s x t = n (so s, t is CCW seen from outside).
                let s = DVec3::from_array(std::array::from_fn(|i| {
                    if i == (axis + 1) % 3 {
                        1.0
                    } else {
                        0.0
                    }
                }));
                let t = n.cross(s);
                let q = |a: f64, b: f64| n + s * a + t * b;
                let (p0, p1, p2, p3) = (q(-1.0, -1.0), q(1.0, -1.0), q(1.0, 1.0), q(-1.0, 1.0));
                assert!(s.cross(t).dot(n) > 0.0);
                faces.push([[p0, p1, p2], [p0, p2, p3]]);
            }
        }
        faces
    }

    fn window(h: f64) -> Window {
        Window {
            umin: -h,
            vmin: -h,
            umax: h,
            vmax: h,
        }
    }

    #[test]
    fn cube_corner_view_shows_three_faces() {
        for projection in [Projection::Perspective, Projection::Parallel] {
            let eye = DVec3::new(4.0, 3.0, 5.0);
            let cam = CameraSpec::LookAt(LookAt {
                eye,
                center: DVec3::ZERO,
                up: DVec3::Y,
                window: window(if projection == Projection::Perspective {
                    0.5
                } else {
                    3.0
                }),
                near: 1.0,
                far: 50.0,
                projection,
            })
            .build()
            .unwrap();
            let mut by_normal = Vec::new();
            let mut by_area = Vec::new();
            for (i, face) in cube().iter().enumerate() {
                let nv: Vec<bool> = face.iter().map(|t| faces_viewer(*t, &cam.viewer)).collect();
                let sa: Vec<bool> = face
                    .iter()
                    .map(|t| {
                        let p = t.map(|v| to_fb(&cam, v).unwrap());
                        front_facing_on_screen(p)
                    })
                    .collect();
                assert_eq!(nv[0], nv[1]);
                assert_eq!(sa[0], sa[1]);
                if nv[0] {
                    by_normal.push(i);
                }
                if sa[0] {
                    by_area.push(i);
                }
            }
            // Faces +x (1), +y (3), +z (5) face the eye at (4, 3, 5).
            assert_eq!(by_normal, vec![1, 3, 5], "{projection:?}");
            assert_eq!(by_area, vec![1, 3, 5], "{projection:?}");
        }
    }

    #[test]
    fn area_sign_convention() {
        // CCW as seen on a y-down screen: right, then up (smaller y).
        let ccw = [
            DVec2::new(0.0, 0.0),
            DVec2::new(10.0, 0.0),
            DVec2::new(0.0, -10.0),
        ];
        assert_eq!(signed_area2(ccw), -100.0);
        assert!(front_facing_on_screen(ccw));
        let cw = [ccw[0], ccw[2], ccw[1]];
        assert!(!front_facing_on_screen(cw));
        let degenerate = [ccw[0], ccw[1], ccw[1]];
        assert!(!front_facing_on_screen(degenerate));
        let flat = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        assert!(!faces_viewer(flat, &Viewer::Point(DVec3::Z)));
    }

    fn random_camera(rng: &mut Pcg64) -> Camera {
        let r3 = |rng: &mut Pcg64, s: f64| {
            DVec3::new(
                rng.random_range(-s..s),
                rng.random_range(-s..s),
                rng.random_range(-s..s),
            )
        };
        loop {
            let umin = rng.random_range(-1.0..0.5);
            let vmin = rng.random_range(-1.0..0.5);
            let w = Window {
                umin,
                vmin,
                umax: umin + rng.random_range(0.1..1.5),
                vmax: vmin + rng.random_range(0.1..1.5),
            };
            let spec = if rng.random_bool(0.5) {
                CameraSpec::LookAt(LookAt {
                    eye: r3(rng, 10.0),
                    center: r3(rng, 2.0),
                    up: r3(rng, 1.0),
                    window: w,
                    near: rng.random_range(0.1..2.0),
                    far: rng.random_range(20.0..60.0),
                    projection: Projection::Perspective,
                })
            } else {
                // Off-axis PHIGS: PRP anywhere in front of the view plane.
                let d = rng.random_range(-1.0..1.0);
                let prp = DVec3::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    d + rng.random_range(0.5..5.0),
                );
                CameraSpec::Phigs(Phigs {
                    vrp: r3(rng, 10.0),
                    vpn: r3(rng, 1.0),
                    vup: r3(rng, 1.0),
                    prp,
                    window: w,
                    view_plane: d,
                    front: prp.z - 0.1,
                    back: prp.z - 60.0,
                    projection: Projection::Perspective,
                })
            };
            // Random vectors can be degenerate (parallel up); just draw again.
            if let Ok(cam) = spec.build() {
                return cam;
            }
        }
    }

    #[test]
    fn object_and_screen_tests_agree() {
        let mut rng = Pcg64::seed_from_u64(42);
        let mut compared = 0;
        let mut front = 0;
        for _ in 0..200 {
            let cam = random_camera(&mut rng);
            let Viewer::Point(eye) = cam.viewer else {
                panic!("perspective camera without a point viewer");
            };
            // Triangles scattered around the look direction, in front of the eye.
            let inv = cam.view.inverse();
            for _ in 0..100 {
                let tri: [DVec3; 3] = std::array::from_fn(|_| {
                    let local = DVec3::new(
                        rng.random_range(-8.0..8.0),
                        rng.random_range(-8.0..8.0),
                        rng.random_range(-30.0..5.0),
                    );
                    inv.transform_point3(local)
                });
                let Some(fb) = tri
                    .iter()
                    .map(|&p| to_fb(&cam, p))
                    .collect::<Option<Vec<_>>>()
                else {
                    continue;
                };
                let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
                let v = eye - tri[0];
                if n.dot(v).abs() <= 1e-6 * n.length() * v.length() {
                    continue;
                }
                let by_normal = faces_viewer(tri, &cam.viewer);
                let by_area = front_facing_on_screen([fb[0], fb[1], fb[2]]);
                assert_eq!(by_normal, by_area, "tri {tri:?}");
                compared += 1;
                front += usize::from(by_normal);
            }
        }
        assert!(compared > 5000, "only {compared} triangles compared");
        assert!(front > compared / 4 && front < compared * 3 / 4);
    }
}
