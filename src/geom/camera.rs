//! PHIGS-style and look-at cameras producing Vulkan clip coordinates.
//!
//! Design note: the PHIGS model (VRP, VPN, VUP, PRP, window, d/f/b planes) is
//! the general one: it expresses oblique parallel and off-axis perspective
//! views that a plain look-at cannot. Look-at is therefore only sugar that is
//! translated into an equivalent PHIGS camera, so there is one projection
//! code path to get right. The view matrix and the projection are kept
//! separate because lighting and back-face tests want view-space positions.
//!
//! Clip space follows Vulkan (`-w <= x, y <= w`, `0 <= z <= w`) with y up in
//! NDC (`+1` at `vmax`); flipping for a y-down framebuffer is the caller's job.

use glam::{DMat4, DVec3, DVec4};

use crate::geom::{check_finite, unit, GeomError};

const CTX: &str = "camera";

/// How projectors run: parallel to one direction, or through a centre of projection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    /// Parallel projection along DOP = CW - PRP (orthographic or oblique).
    Parallel,
    /// Perspective projection from the centre of projection COP = PRP.
    Perspective,
}

/// A rectangle on the view plane, in view-reference (u, v) coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Left edge (maps to x_ndc = -1).
    pub umin: f64,
    /// Bottom edge (maps to y_ndc = -1).
    pub vmin: f64,
    /// Right edge (maps to x_ndc = +1).
    pub umax: f64,
    /// Top edge (maps to y_ndc = +1).
    pub vmax: f64,
}

impl Window {
    /// Centre of the window in (u, v).
    fn centre(&self) -> (f64, f64) {
        (0.5 * (self.umin + self.umax), 0.5 * (self.vmin + self.vmax))
    }

    /// Half extents in u and v.
    fn half(&self) -> (f64, f64) {
        (0.5 * (self.umax - self.umin), 0.5 * (self.vmax - self.vmin))
    }

    fn validate(&self) -> Result<(), GeomError> {
        check_finite(
            self.umin.is_finite()
                && self.umax.is_finite()
                && self.vmin.is_finite()
                && self.vmax.is_finite(),
            CTX,
            "window",
        )?;
        if self.umin >= self.umax {
            return Err(GeomError::NotIncreasing {
                lower: "umin",
                lo: self.umin,
                upper: "umax",
                hi: self.umax,
            });
        }
        if self.vmin >= self.vmax {
            return Err(GeomError::NotIncreasing {
                lower: "vmin",
                lo: self.vmin,
                upper: "vmax",
                hi: self.vmax,
            });
        }
        let (hu, hv) = self.half();
        if !(hu > 0.0 && hv > 0.0) {
            // umin < umax yet the half width rounds to zero (subnormal window).
            return Err(GeomError::ZeroVector {
                context: CTX,
                quantity: "window extent",
            });
        }
        Ok(())
    }
}

/// A PHIGS view: view reference point, normal and up, plus the view volume in VRC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phigs {
    /// View reference point (origin of VRC), world space.
    pub vrp: DVec3,
    /// View-plane normal (the n axis; the viewer looks toward -n), world space.
    pub vpn: DVec3,
    /// View-up vector, world space; its projection onto the view plane is +v.
    pub vup: DVec3,
    /// Projection reference point in VRC (u, v, n).
    pub prp: DVec3,
    /// Window on the view plane, in (u, v).
    pub window: Window,
    /// d: n coordinate of the view (projection) plane.
    pub view_plane: f64,
    /// f: n coordinate of the front clipping plane (z_ndc = 1: reversed Z).
    pub front: f64,
    /// b: n coordinate of the back clipping plane (z_ndc = 0); must be below `front`.
    pub back: f64,
    /// Parallel or perspective.
    pub projection: Projection,
}

/// A look-at camera: eye looking at center, window at distance `near`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookAt {
    /// Eye position (centre of projection for perspective), world space.
    pub eye: DVec3,
    /// Point looked at, world space.
    pub center: DVec3,
    /// Approximate up direction, world space.
    pub up: DVec3,
    /// Window on the projection plane (which lies at distance `near` from the eye).
    pub window: Window,
    /// Distance to the front clipping plane, which is also the projection plane.
    pub near: f64,
    /// Distance to the back clipping plane.
    pub far: f64,
    /// Parallel (orthographic) or perspective.
    pub projection: Projection,
}

/// Either kind of camera description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraSpec {
    /// A full PHIGS view specification.
    Phigs(Phigs),
    /// A look-at shorthand.
    LookAt(LookAt),
}

/// Where the viewer is, for lighting and back-face tests, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Viewer {
    /// Centre of projection (perspective).
    Point(DVec3),
    /// Unit vector from the scene toward the viewer (parallel).
    Direction(DVec3),
}

/// A built camera: view and projection matrices plus the viewer for shading.
///
/// Clip space uses reversed Z: the front (near) plane maps to depth 1 and
/// the back (far) plane to 0, so a 32-bit float depth keeps its relative
/// precision where perspective depth crowds together, near the far plane.
///
/// Everything that reaches f32 is expressed relative to [`Camera::origin`]
/// (the VRP), subtracted in f64 before any rotation or projection, as
/// large-world engines do: a scene translated by 1e7 then feeds the GPU the
/// same small numbers as the original.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World -> VRC (u, v, n) rigid transform.
    pub view: DMat4,
    /// VRC -> Vulkan clip space (reversed Z).
    pub projection: DMat4,
    /// The viewer in world space.
    pub viewer: Viewer,
    /// The world point GPU data is relative to: the VRP (the eye of a
    /// look-at camera).
    pub origin: DVec3,
    /// The VRC rotation alone: view = rotation * T(-origin).
    pub rotation: DMat4,
    /// The viewer relative to the origin (the eye's offset is computed from
    /// the PRP directly, never as a difference of large numbers).
    pub relative_viewer: Viewer,
}

impl Camera {
    /// World -> clip: `projection * view`.
    pub fn clip_from_world(&self) -> DMat4 {
        self.projection * self.view
    }

    /// Origin-relative world (world minus [`Camera::origin`]) -> clip.
    pub fn clip_from_relative(&self) -> DMat4 {
        self.projection * self.rotation
    }

    /// Object -> origin-relative world for an object with world transform
    /// `m`: the translation is subtracted in the matrix itself (exactly,
    /// when the object and camera are moved by the same offset), so vertex
    /// coordinates never pass through large world values.
    pub fn relative_from(&self, m: &DMat4) -> DMat4 {
        DMat4::from_translation(-self.origin) * *m
    }
}

impl CameraSpec {
    /// Validates the description and builds the matrices.
    pub fn build(&self) -> Result<Camera, GeomError> {
        match self {
            CameraSpec::Phigs(p) => p.build(),
            CameraSpec::LookAt(l) => l.build(),
        }
    }
}

impl LookAt {
    /// The equivalent PHIGS camera.
    ///
    /// vrp = eye, vpn = eye - center, vup = up, d = f = -near, b = -far.
    /// Perspective: prp = (0, 0, 0), the eye. Parallel: prp = (cu, cv, 1 - near),
    /// one unit behind the window centre, so DOP = (0, 0, -1) is along -n
    /// (orthographic) whatever the sign of `near`.
    pub fn to_phigs(&self) -> Phigs {
        let d = -self.near;
        let prp = match self.projection {
            Projection::Perspective => DVec3::ZERO,
            Projection::Parallel => {
                let (cu, cv) = self.window.centre();
                DVec3::new(cu, cv, d + 1.0)
            }
        };
        Phigs {
            vrp: self.eye,
            vpn: self.eye - self.center,
            vup: self.up,
            prp,
            window: self.window,
            view_plane: d,
            front: d,
            back: -self.far,
            projection: self.projection,
        }
    }

    fn build(&self) -> Result<Camera, GeomError> {
        check_finite(self.eye.is_finite(), CTX, "eye")?;
        check_finite(self.center.is_finite(), CTX, "center")?;
        check_finite(self.up.is_finite(), CTX, "up")?;
        check_finite(self.near.is_finite(), CTX, "near")?;
        check_finite(self.far.is_finite(), CTX, "far")?;
        self.window.validate()?;
        if self.eye == self.center {
            return Err(GeomError::EyeAtCenter);
        }
        if self.projection == Projection::Perspective && self.near <= 0.0 {
            return Err(GeomError::NearNotPositive(self.near));
        }
        if self.near >= self.far {
            return Err(GeomError::NotIncreasing {
                lower: "near",
                lo: self.near,
                upper: "far",
                hi: self.far,
            });
        }
        self.to_phigs().build()
    }
}

impl Phigs {
    /// The orthonormal VRC basis (u, v, n) in world space.
    fn basis(&self) -> Result<(DVec3, DVec3, DVec3), GeomError> {
        let n = unit(self.vpn, CTX, "VPN")?;
        let up = unit(self.vup, CTX, "VUP")?;
        let x = up.cross(n);
        if x.length() <= 1e-9 {
            return Err(GeomError::VupParallelToVpn);
        }
        let u = x.normalize();
        let v = n.cross(u);
        Ok((u, v, n))
    }

    fn build(&self) -> Result<Camera, GeomError> {
        check_finite(self.vrp.is_finite(), CTX, "VRP")?;
        check_finite(self.vpn.is_finite(), CTX, "VPN")?;
        check_finite(self.vup.is_finite(), CTX, "VUP")?;
        check_finite(self.prp.is_finite(), CTX, "PRP")?;
        check_finite(self.view_plane.is_finite(), CTX, "view plane d")?;
        check_finite(self.front.is_finite(), CTX, "front f")?;
        check_finite(self.back.is_finite(), CTX, "back b")?;
        self.window.validate()?;
        if self.back >= self.front {
            return Err(GeomError::NotIncreasing {
                lower: "back",
                lo: self.back,
                upper: "front",
                hi: self.front,
            });
        }
        let (u, v, n) = self.basis()?;

        // World -> VRC: rows u, v, n after moving VRP to the origin.
        let rot = DMat4::from_cols(
            DVec4::new(u.x, v.x, n.x, 0.0),
            DVec4::new(u.y, v.y, n.y, 0.0),
            DVec4::new(u.z, v.z, n.z, 0.0),
            DVec4::W,
        );
        let view = rot * DMat4::from_translation(-self.vrp);
        let to_world = |p: DVec3| self.vrp + u * p.x + v * p.y + n * p.z;

        let offset = |p: DVec3| u * p.x + v * p.y + n * p.z;
        let (projection, viewer, relative_viewer) = match self.projection {
            Projection::Perspective => (
                self.perspective()?,
                Viewer::Point(to_world(self.prp)),
                Viewer::Point(offset(self.prp)),
            ),
            Projection::Parallel => {
                let (proj, dop) = self.parallel()?;
                let toward = Viewer::Direction(unit(-offset(dop), CTX, "DOP")?);
                (proj, toward, toward)
            }
        };
        check_finite(view.is_finite(), CTX, "view matrix")?;
        check_finite(projection.is_finite(), CTX, "projection matrix")?;
        Ok(Camera {
            view,
            projection,
            viewer,
            origin: self.vrp,
            rotation: rot,
            relative_viewer,
        })
    }

    /// VRC -> clip for perspective: T(-PRP), shear CW onto the axis, then project.
    fn perspective(&self) -> Result<DMat4, GeomError> {
        let prp = self.prp;
        let d = self.view_plane;
        let dd = prp.z - d;
        if dd <= 0.0 {
            return Err(GeomError::ViewPlaneNotInFrontOfPrp { d, prp_n: prp.z });
        }
        let near = prp.z - self.front;
        if near <= 0.0 {
            return Err(GeomError::FrontPlaneBehindCop {
                f: self.front,
                prp_n: prp.z,
            });
        }
        let far = prp.z - self.back; // > near because front > back
        let (cu, cv) = self.window.centre();
        let (hu, hv) = self.window.half();

        // After T(-PRP) the window centre sits at (cu - pu, cv - pv, -D);
        // x' = x + shx z sends it to x' = 0.
        let shx = (cu - prp.x) / dd;
        let shy = (cv - prp.y) / dd;
        let shear = DMat4::from_cols(DVec4::X, DVec4::Y, DVec4::new(shx, shy, 1.0, 0.0), DVec4::W);
        // Reversed Z: z_ndc = near (far - w) / (w (far - near)), 1 on the
        // front plane and 0 on the back plane, with w = -z.
        let k = near / (far - near);
        let persp = DMat4::from_cols(
            DVec4::new(dd / hu, 0.0, 0.0, 0.0),
            DVec4::new(0.0, dd / hv, 0.0, 0.0),
            DVec4::new(0.0, 0.0, k, -1.0),
            DVec4::new(0.0, 0.0, k * far, 0.0),
        );
        Ok(persp * shear * DMat4::from_translation(-prp))
    }

    /// VRC -> clip for parallel projection along DOP; also returns DOP (in VRC).
    fn parallel(&self) -> Result<(DMat4, DVec3), GeomError> {
        let d = self.view_plane;
        let (cu, cv) = self.window.centre();
        let (hu, hv) = self.window.half();
        let dop = DVec3::new(cu, cv, d) - self.prp;
        check_finite(dop.is_finite(), CTX, "DOP")?;
        let len = dop.abs().max_element();
        if len == 0.0 {
            return Err(GeomError::ZeroVector {
                context: CTX,
                quantity: "DOP",
            });
        }
        if dop.z.abs() <= 1e-12 * len {
            return Err(GeomError::DopParallelToViewPlane);
        }
        if dop.z > 0.0 {
            // Projectors would run from behind the view plane: the viewer would
            // be on the -n side, contradicting the front/back depth order.
            return Err(GeomError::ViewPlaneNotInFrontOfPrp {
                d,
                prp_n: self.prp.z,
            });
        }
        let kx = dop.x / dop.z;
        let ky = dop.y / dop.z;
        let depth = self.front - self.back;
        // x_p = x + (d - z) kx ; x_ndc = (x_p - cu) / hu ; reversed Z:
        // z_ndc = (z - b) / (f - b), 1 on the front plane.
        let m = DMat4::from_cols(
            DVec4::new(1.0 / hu, 0.0, 0.0, 0.0),
            DVec4::new(0.0, 1.0 / hv, 0.0, 0.0),
            DVec4::new(-kx / hu, -ky / hv, 1.0 / depth, 0.0),
            DVec4::new(
                (d * kx - cu) / hu,
                (d * ky - cv) / hv,
                -self.back / depth,
                1.0,
            ),
        );
        Ok((m, dop))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ndc(cam: &Camera, p: DVec3) -> DVec3 {
        let c = cam.clip_from_world() * p.extend(1.0);
        assert!(c.w > 0.0, "w = {}", c.w);
        c.truncate() / c.w
    }

    /// A standard (near 0, far 1) clip matrix turned into reversed Z:
    /// z' = w - z.
    fn reversed_z(m: DMat4) -> DMat4 {
        let t = m.transpose();
        DMat4::from_cols(t.x_axis, t.y_axis, t.w_axis - t.z_axis, t.w_axis).transpose()
    }

    fn max_diff(a: &DMat4, b: &DMat4) -> f64 {
        (0..4)
            .map(|i| (a.col(i) - b.col(i)).abs().max_element())
            .fold(0.0, f64::max)
    }

    fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
        (a - b).abs().max_element() <= tol
    }

    fn look_at(projection: Projection) -> LookAt {
        LookAt {
            eye: DVec3::new(3.0, 4.0, 5.0),
            center: DVec3::new(-1.0, 0.5, 0.0),
            up: DVec3::new(0.1, 1.0, 0.0),
            window: Window {
                umin: -0.4,
                vmin: -0.3,
                umax: 0.6,
                vmax: 0.5,
            },
            near: 0.5,
            far: 40.0,
            projection,
        }
    }

    #[test]
    fn look_at_equals_phigs_perspective() {
        let l = look_at(Projection::Perspective);
        let by_hand = Phigs {
            vrp: DVec3::new(3.0, 4.0, 5.0),
            vpn: DVec3::new(4.0, 3.5, 5.0),
            vup: DVec3::new(0.1, 1.0, 0.0),
            prp: DVec3::ZERO,
            window: l.window,
            view_plane: -0.5,
            front: -0.5,
            back: -40.0,
            projection: Projection::Perspective,
        };
        assert_eq!(l.to_phigs(), by_hand);
        let a = CameraSpec::LookAt(l).build().unwrap();
        let b = CameraSpec::Phigs(by_hand).build().unwrap();
        assert!(max_diff(&a.clip_from_world(), &b.clip_from_world()) < 1e-12);
        assert_eq!(a.viewer, Viewer::Point(l.eye));
        assert!(max_diff(&a.view, &DMat4::look_at_rh(l.eye, l.center, l.up)) < 1e-12);

        // A symmetric window must reproduce glam's Vulkan-style perspective.
        let mut sym = l;
        let t = 0.4f64;
        sym.window = Window {
            umin: -1.5 * t * sym.near,
            vmin: -t * sym.near,
            umax: 1.5 * t * sym.near,
            vmax: t * sym.near,
        };
        let c = CameraSpec::LookAt(sym).build().unwrap();
        let reference = reversed_z(DMat4::perspective_rh(
            2.0 * t.atan(),
            1.5,
            sym.near,
            sym.far,
        )) * DMat4::look_at_rh(sym.eye, sym.center, sym.up);
        assert!(max_diff(&c.clip_from_world(), &reference) < 1e-12);
    }

    #[test]
    fn look_at_equals_phigs_parallel() {
        let l = look_at(Projection::Parallel);
        let by_hand = Phigs {
            vrp: DVec3::new(3.0, 4.0, 5.0),
            vpn: DVec3::new(4.0, 3.5, 5.0),
            vup: DVec3::new(0.1, 1.0, 0.0),
            // Window centre (0.1, 0.1), one unit behind the view plane n = -0.5.
            prp: DVec3::new(0.1, 0.1, 0.5),
            window: l.window,
            view_plane: -0.5,
            front: -0.5,
            back: -40.0,
            projection: Projection::Parallel,
        };
        let a = CameraSpec::LookAt(l).build().unwrap();
        let b = CameraSpec::Phigs(by_hand).build().unwrap();
        assert!(max_diff(&a.clip_from_world(), &b.clip_from_world()) < 1e-12);
        let reference = reversed_z(DMat4::orthographic_rh(-0.4, 0.6, -0.3, 0.5, 0.5, 40.0))
            * DMat4::look_at_rh(l.eye, l.center, l.up);
        assert!(max_diff(&a.clip_from_world(), &reference) < 1e-12);
        let toward = (l.eye - l.center).normalize();
        match a.viewer {
            Viewer::Direction(dir) => assert!(close(dir, toward, 1e-12)),
            other => panic!("expected a direction, got {other:?}"),
        }
        // Orthographic look-at works with near = 0 and near < 0 as well.
        for near in [0.0, -2.0] {
            let mut m = l;
            m.near = near;
            assert!(CameraSpec::LookAt(m).build().is_ok(), "near {near}");
        }
    }

    #[test]
    fn cavalier_projection_by_hand() {
        // World = VRC. DOP = (0.6, 0.8, -1): the projectors make 45 degrees with
        // the view plane (|DOP_uv| = |DOP_n| = 1), so depth lines keep their length.
        // d = 0.5, window u in [-2, 2], v in [-1.5, 1.5] (centre (0, 0)), f = 1, b = -3.
        // PRP = CW - DOP = (0, 0, 0.5) - (0.6, 0.8, -1) = (-0.6, -0.8, 1.5).
        // x_p = x + (0.5 - z) * 0.6 / -1 = x - 0.3 + 0.6 z ; y_p = y - 0.4 + 0.8 z
        // x_ndc = x_p / 2 ; y_ndc = y_p / 1.5 ; z_ndc = (z + 3) / 4 (reversed).
        let cam = CameraSpec::Phigs(Phigs {
            vrp: DVec3::ZERO,
            vpn: DVec3::Z,
            vup: DVec3::Y,
            prp: DVec3::new(-0.6, -0.8, 1.5),
            window: Window {
                umin: -2.0,
                vmin: -1.5,
                umax: 2.0,
                vmax: 1.5,
            },
            view_plane: 0.5,
            front: 1.0,
            back: -3.0,
            projection: Projection::Parallel,
        })
        .build()
        .unwrap();
        let cases = [
            // (0,0,-1): x_p = -0.9, y_p = -1.2 -> (-0.45, -0.8, 0.5)
            (DVec3::new(0.0, 0.0, -1.0), DVec3::new(-0.45, -0.8, 0.5)),
            // (0.2,-0.3,0.5): x_p = 0.2, y_p = -0.3 -> (0.1, -0.2, 0.875)
            (DVec3::new(0.2, -0.3, 0.5), DVec3::new(0.1, -0.2, 0.875)),
            // (1,1,1) on the front plane: x_p = 1.3, y_p = 1.4 -> (0.65, 14/15, 1)
            (DVec3::new(1.0, 1.0, 1.0), DVec3::new(0.65, 1.4 / 1.5, 1.0)),
            // (0.3,0.4,0.5) on the view plane projects to itself: (0.15, 0.4/1.5, 0.875)
            (
                DVec3::new(0.3, 0.4, 0.5),
                DVec3::new(0.15, 0.4 / 1.5, 0.875),
            ),
            // (-1,0,-3) on the back plane: x_p = -3.1, y_p = -2.8 -> (-1.55, -2.8/1.5, 0)
            (
                DVec3::new(-1.0, 0.0, -3.0),
                DVec3::new(-1.55, -2.8 / 1.5, 0.0),
            ),
        ];
        for (p, want) in cases {
            let got = ndc(&cam, p);
            assert!(close(got, want, 1e-12), "{p}: got {got}, want {want}");
        }
        // Cavalier: a unit segment along -n projects to a unit segment on the plane.
        let a = ndc(&cam, DVec3::new(0.0, 0.0, 0.0));
        let b = ndc(&cam, DVec3::new(0.0, 0.0, -1.0));
        let on_plane = DVec3::new((a.x - b.x) * 2.0, (a.y - b.y) * 1.5, 0.0);
        assert!((on_plane.length() - 1.0).abs() < 1e-12);
        let s = 2f64.sqrt();
        match cam.viewer {
            Viewer::Direction(dir) => {
                assert!(close(dir, DVec3::new(-0.6 / s, -0.8 / s, 1.0 / s), 1e-12))
            }
            other => panic!("expected a direction, got {other:?}"),
        }
    }

    /// A rotated, translated PHIGS camera plus its VRC -> world map.
    fn tilted(prp: DVec3, window: Window) -> (Camera, impl Fn(DVec3) -> DVec3) {
        let spec = Phigs {
            vrp: DVec3::new(1.0, 2.0, 3.0),
            vpn: DVec3::new(1.0, 1.0, 1.0),
            vup: DVec3::new(0.0, 1.0, 0.0),
            prp,
            window,
            view_plane: 1.0,
            front: 2.0,
            back: -10.0,
            projection: Projection::Perspective,
        };
        let n = DVec3::ONE.normalize();
        let u = DVec3::Y.cross(n).normalize();
        let v = n.cross(u);
        let vrp = spec.vrp;
        let cam = CameraSpec::Phigs(spec).build().unwrap();
        (cam, move |p: DVec3| vrp + u * p.x + v * p.y + n * p.z)
    }

    fn check_frustum(prp: DVec3, w: Window) {
        let (cam, to_world) = tilted(prp, w);
        let d = 1.0;
        for (u, v, want) in [
            (w.umin, w.vmin, (-1.0, -1.0)),
            (w.umax, w.vmin, (1.0, -1.0)),
            (w.umin, w.vmax, (-1.0, 1.0)),
            (w.umax, w.vmax, (1.0, 1.0)),
        ] {
            let corner = DVec3::new(u, v, d);
            let got = ndc(&cam, to_world(corner));
            assert!((got.x - want.0).abs() < 1e-12 && (got.y - want.1).abs() < 1e-12);
            // Any point on the projector through the corner lands on the corner.
            let further = prp + (corner - prp) * 3.5;
            let got = ndc(&cam, to_world(further));
            assert!((got.x - want.0).abs() < 1e-12 && (got.y - want.1).abs() < 1e-12);
        }
        let (cu, cv) = w.centre();
        let centre = ndc(&cam, to_world(DVec3::new(cu, cv, d)));
        assert!(centre.x.abs() < 1e-12 && centre.y.abs() < 1e-12);
        // Reversed Z: front plane n = 2 -> z_ndc 1; back plane n = -10 -> 0.
        for (x, y) in [(0.0, 0.0), (0.3, -0.2), (-5.0, 7.0)] {
            let f = ndc(&cam, to_world(DVec3::new(x, y, 2.0)));
            let b = ndc(&cam, to_world(DVec3::new(x, y, -10.0)));
            assert!((f.z - 1.0).abs() < 1e-12, "front z {}", f.z);
            assert!(b.z.abs() < 1e-12, "back z {}", b.z);
        }
        match cam.viewer {
            Viewer::Point(p) => assert!(close(p, to_world(prp), 1e-12)),
            other => panic!("expected a point, got {other:?}"),
        }
    }

    #[test]
    fn perspective_known_points() {
        let w = Window {
            umin: -1.0,
            vmin: -0.75,
            umax: 1.0,
            vmax: 0.75,
        };
        check_frustum(DVec3::new(0.0, 0.0, 5.0), w);
        // COP = (0,0,5), d = 1: D = 4. A point half-way across the window at
        // u = 0.5 on the plane n = -3 (8 from the COP) projects to u = 0.25 on
        // the view plane, x_ndc = 0.25 ; reversed z_ndc = N (F - 8) / (8 (F - N))
        // with N = 3, F = 15: 3 * 7 / 96 = 0.21875.
        let (cam, to_world) = tilted(DVec3::new(0.0, 0.0, 5.0), w);
        let p = ndc(&cam, to_world(DVec3::new(0.5, 0.0, -3.0)));
        assert!(close(p, DVec3::new(0.25, 0.0, 0.21875), 1e-12), "{p}");
    }

    #[test]
    fn off_axis_perspective() {
        let w = Window {
            umin: -1.0,
            vmin: -2.0,
            umax: 3.0,
            vmax: 1.0,
        };
        check_frustum(DVec3::new(0.7, -0.4, 5.0), w);
        check_frustum(DVec3::new(-4.0, 6.0, 2.5), w);
    }

    fn base_phigs() -> Phigs {
        Phigs {
            vrp: DVec3::ZERO,
            vpn: DVec3::Z,
            vup: DVec3::Y,
            prp: DVec3::new(0.0, 0.0, 5.0),
            window: Window {
                umin: -1.0,
                vmin: -1.0,
                umax: 1.0,
                vmax: 1.0,
            },
            view_plane: 0.0,
            front: 1.0,
            back: -5.0,
            projection: Projection::Perspective,
        }
    }

    fn err_phigs(f: impl FnOnce(&mut Phigs)) -> GeomError {
        let mut p = base_phigs();
        f(&mut p);
        CameraSpec::Phigs(p).build().unwrap_err()
    }

    fn err_look(f: impl FnOnce(&mut LookAt)) -> GeomError {
        let mut l = look_at(Projection::Perspective);
        f(&mut l);
        CameraSpec::LookAt(l).build().unwrap_err()
    }

    #[test]
    fn error_cases() {
        assert!(CameraSpec::Phigs(base_phigs()).build().is_ok());
        let e = err_phigs(|p| p.vup = DVec3::new(0.0, 0.0, 3.0));
        assert_eq!(e, GeomError::VupParallelToVpn);
        assert_eq!(e.to_string(), "camera: VUP is parallel to VPN");
        let e = err_phigs(|p| p.vup = DVec3::new(1e-12, 0.0, -2.0));
        assert_eq!(e, GeomError::VupParallelToVpn);
        let e = err_phigs(|p| p.vpn = DVec3::ZERO);
        assert_eq!(e.to_string(), "camera: VPN has zero length");
        let e = err_phigs(|p| p.vup = DVec3::ZERO);
        assert_eq!(e.to_string(), "camera: VUP has zero length");
        let e = err_phigs(|p| (p.front, p.back) = (-5.0, 1.0));
        assert_eq!(
            e.to_string(),
            "camera: back (1) must be less than front (-5)"
        );
        let e = err_phigs(|p| p.back = p.front);
        assert!(matches!(e, GeomError::NotIncreasing { .. }));
        let e = err_phigs(|p| p.window.umax = -1.0);
        assert_eq!(
            e.to_string(),
            "camera: umin (-1) must be less than umax (-1)"
        );
        let e = err_phigs(|p| p.window.vmin = 2.0);
        assert_eq!(e.to_string(), "camera: vmin (2) must be less than vmax (1)");
        // COP on and behind the view plane.
        for n in [0.0, -1.0] {
            let e = err_phigs(|p| {
                p.prp.z = n;
                p.front = n - 1.0;
                p.back = n - 2.0;
            });
            assert!(
                matches!(e, GeomError::ViewPlaneNotInFrontOfPrp { .. }),
                "{e}"
            );
        }
        // Front plane on / behind the COP (view plane fine).
        for f in [5.0, 6.0] {
            let e = err_phigs(|p| p.front = f);
            assert!(matches!(e, GeomError::FrontPlaneBehindCop { .. }), "{e}");
            assert!(e.to_string().contains("front plane"));
        }
        // Parallel: DOP parallel to the view plane, zero DOP, DOP pointing +n.
        let e = err_phigs(|p| {
            p.projection = Projection::Parallel;
            p.prp = DVec3::new(1.0, 0.0, 0.0);
        });
        assert_eq!(e, GeomError::DopParallelToViewPlane);
        let e = err_phigs(|p| {
            p.projection = Projection::Parallel;
            p.prp = DVec3::ZERO;
        });
        assert!(matches!(e, GeomError::ZeroVector { .. }), "{e}");
        let e = err_phigs(|p| {
            p.projection = Projection::Parallel;
            p.prp = DVec3::new(0.0, 0.0, -1.0);
        });
        assert!(
            matches!(e, GeomError::ViewPlaneNotInFrontOfPrp { .. }),
            "{e}"
        );

        // Look-at specific.
        let e = err_look(|l| l.center = l.eye);
        assert_eq!(e, GeomError::EyeAtCenter);
        for near in [0.0, -1.0] {
            let e = err_look(|l| l.near = near);
            assert_eq!(e, GeomError::NearNotPositive(near));
        }
        let e = err_look(|l| (l.near, l.far) = (5.0, 2.0));
        assert_eq!(e.to_string(), "camera: near (5) must be less than far (2)");
        let e = err_look(|l| l.far = l.near);
        assert!(matches!(e, GeomError::NotIncreasing { .. }));
        let e = err_look(|l| l.up = l.eye - l.center);
        assert_eq!(e, GeomError::VupParallelToVpn);
        let e = err_look(|l| l.window.umin = 1.0);
        assert!(matches!(e, GeomError::NotIncreasing { .. }));
        let e = err_look(|l| {
            l.projection = Projection::Parallel;
            (l.near, l.far) = (3.0, -3.0)
        });
        assert!(matches!(e, GeomError::NotIncreasing { .. }));
    }

    #[test]
    fn non_finite_inputs_are_errors() {
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for x in bad {
            let phigs_edits: [&dyn Fn(&mut Phigs); 11] = [
                &|p| p.vrp.x = x,
                &|p| p.vpn.y = x,
                &|p| p.vup.z = x,
                &|p| p.prp.x = x,
                &|p| p.window.umin = x,
                &|p| p.window.vmin = x,
                &|p| p.window.umax = x,
                &|p| p.window.vmax = x,
                &|p| p.view_plane = x,
                &|p| p.front = x,
                &|p| p.back = x,
            ];
            for edit in phigs_edits {
                for proj in [Projection::Perspective, Projection::Parallel] {
                    let e = err_phigs(|p| {
                        p.projection = proj;
                        edit(p)
                    });
                    assert!(matches!(e, GeomError::NonFinite { .. }), "{e}");
                }
            }
            let look_edits: [&dyn Fn(&mut LookAt); 7] = [
                &|l| l.eye.x = x,
                &|l| l.center.y = x,
                &|l| l.up.z = x,
                &|l| l.near = x,
                &|l| l.far = x,
                &|l| l.window.umax = x,
                &|l| l.window.vmin = x,
            ];
            for edit in look_edits {
                let e = err_look(edit);
                assert!(matches!(e, GeomError::NonFinite { .. }), "{e}");
            }
        }
        // Finite inputs whose matrices overflow are rejected too.
        let e = err_phigs(|p| {
            p.window.umin = -1e-310;
            p.window.umax = 1e-310;
            p.prp.z = 1e300;
        });
        assert!(matches!(e, GeomError::NonFinite { .. }), "{e}");
    }
}
