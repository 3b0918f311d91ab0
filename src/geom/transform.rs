//! 4x4 homogeneous modelling transforms (column vectors, `p' = M p`).
//!
//! Design note: the arbitrary-axis rotation is deliberately built from the
//! textbook chain of elementary rotations rather than a closed formula, so the
//! matrices match what a student derives by hand; the tests check it against
//! glam's closed form. Angles in [`Transform`] are degrees because scene files
//! are written by people; the free functions take radians because code calls
//! them.

use glam::{DMat3, DMat4, DVec3, DVec4};

use crate::geom::{check_finite, unit, GeomError};

const CTX: &str = "transform";

/// One elementary modelling transform, as written in a scene description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// Translation by a vector.
    Translate(DVec3),
    /// Non-uniform scaling about a fixed point (zero factors are allowed).
    Scale {
        /// Scale factor per axis.
        factors: DVec3,
        /// The point that stays fixed.
        about: DVec3,
    },
    /// Rotation about the x axis, in degrees (right-handed).
    RotateX(f64),
    /// Rotation about the y axis, in degrees (right-handed).
    RotateY(f64),
    /// Rotation about the z axis, in degrees (right-handed).
    RotateZ(f64),
    /// Rotation about an arbitrary axis through a point, in degrees.
    Rotate {
        /// Axis direction (need not be unit length; must be non-zero).
        axis: DVec3,
        /// A point on the axis.
        through: DVec3,
        /// Angle, right-handed about `axis`.
        degrees: f64,
    },
    /// Mirror in the plane with the given normal through a point.
    Reflect {
        /// Plane normal (need not be unit length; must be non-zero).
        normal: DVec3,
        /// A point on the plane.
        through: DVec3,
    },
}

impl Transform {
    /// The homogeneous matrix of this transform; `Err` on non-finite or degenerate input.
    pub fn matrix(&self) -> Result<DMat4, GeomError> {
        let m = self.raw_matrix()?;
        // Finite inputs can still overflow (e.g. a huge scale about a far point).
        check_finite(m.is_finite(), CTX, "matrix")?;
        Ok(m)
    }

    fn raw_matrix(&self) -> Result<DMat4, GeomError> {
        match *self {
            Transform::Translate(d) => {
                check_finite(d.is_finite(), CTX, "translation")?;
                Ok(translate(d))
            }
            Transform::Scale { factors, about } => {
                check_finite(factors.is_finite(), CTX, "scale factors")?;
                check_finite(about.is_finite(), CTX, "scale fixed point")?;
                Ok(scale_about(factors, about))
            }
            Transform::RotateX(deg) => {
                check_finite(deg.is_finite(), CTX, "rotation angle")?;
                Ok(rotate_x(deg.to_radians()))
            }
            Transform::RotateY(deg) => {
                check_finite(deg.is_finite(), CTX, "rotation angle")?;
                Ok(rotate_y(deg.to_radians()))
            }
            Transform::RotateZ(deg) => {
                check_finite(deg.is_finite(), CTX, "rotation angle")?;
                Ok(rotate_z(deg.to_radians()))
            }
            Transform::Rotate {
                axis,
                through,
                degrees,
            } => {
                check_finite(degrees.is_finite(), CTX, "rotation angle")?;
                rotate_axis(axis, through, degrees.to_radians())
            }
            Transform::Reflect { normal, through } => reflect(normal, through),
        }
    }
}

/// The list applied in order: the first transform acts first (M = Tn * ... * T1).
pub fn compose(list: &[Transform]) -> Result<DMat4, GeomError> {
    let m = list
        .iter()
        .try_fold(DMat4::IDENTITY, |acc, t| Ok(t.matrix()? * acc))?;
    check_finite(m.is_finite(), CTX, "composed matrix")?;
    Ok(m)
}

/// Translation by `d`.
pub fn translate(d: DVec3) -> DMat4 {
    DMat4::from_translation(d)
}

/// Scaling by `s` about the fixed point `p`: T(p) S T(-p).
pub fn scale_about(s: DVec3, p: DVec3) -> DMat4 {
    // Written out so the fixed point is exact: p' = s*(p - p) + p.
    DMat4::from_cols(
        DVec4::new(s.x, 0.0, 0.0, 0.0),
        DVec4::new(0.0, s.y, 0.0, 0.0),
        DVec4::new(0.0, 0.0, s.z, 0.0),
        (p - s * p).extend(1.0),
    )
}

/// Rotation about x given cosine and sine (lets the axis chain avoid atan2).
fn rot_x_cs(c: f64, s: f64) -> DMat4 {
    DMat4::from_cols(
        DVec4::X,
        DVec4::new(0.0, c, s, 0.0),
        DVec4::new(0.0, -s, c, 0.0),
        DVec4::W,
    )
}

/// Rotation about y given cosine and sine.
fn rot_y_cs(c: f64, s: f64) -> DMat4 {
    DMat4::from_cols(
        DVec4::new(c, 0.0, -s, 0.0),
        DVec4::Y,
        DVec4::new(s, 0.0, c, 0.0),
        DVec4::W,
    )
}

/// Rotation about z given cosine and sine.
fn rot_z_cs(c: f64, s: f64) -> DMat4 {
    DMat4::from_cols(
        DVec4::new(c, s, 0.0, 0.0),
        DVec4::new(-s, c, 0.0, 0.0),
        DVec4::Z,
        DVec4::W,
    )
}

/// Right-handed rotation about the x axis by `rad` radians.
pub fn rotate_x(rad: f64) -> DMat4 {
    let (s, c) = rad.sin_cos();
    rot_x_cs(c, s)
}

/// Right-handed rotation about the y axis by `rad` radians.
pub fn rotate_y(rad: f64) -> DMat4 {
    let (s, c) = rad.sin_cos();
    rot_y_cs(c, s)
}

/// Right-handed rotation about the z axis by `rad` radians.
pub fn rotate_z(rad: f64) -> DMat4 {
    let (s, c) = rad.sin_cos();
    rot_z_cs(c, s)
}

/// Rotation about an arbitrary axis built from the five elementary rotations
/// (translate to the origin, Rx to bring the axis into the xz-plane, Ry onto z, Rz(theta), then the inverses).
pub fn rotate_axis(axis: DVec3, through: DVec3, rad: f64) -> Result<DMat4, GeomError> {
    let a = unit(axis, CTX, "rotation axis")?;
    check_finite(through.is_finite(), CTX, "rotation axis point")?;
    check_finite(rad.is_finite(), CTX, "rotation angle")?;

    // Rx: rotate (0, a.y, a.z) onto +z. When the axis is already along x
    // there is nothing to do (and nothing to divide by), so Rx = I.
    let d = a.y.hypot(a.z);
    let rx = if d > 0.0 {
        rot_x_cs(a.z / d, a.y / d)
    } else {
        DMat4::IDENTITY
    };
    // After Rx the axis is (a.x, 0, d) with a.x^2 + d^2 = 1; Ry takes it to +z.
    let ry = rot_y_cs(d, -a.x);
    let (s, c) = rad.sin_cos();
    let rz = rot_z_cs(c, s);
    let to_origin = translate(-through);
    let back = translate(through);
    // Inverses of pure rotations are their transposes.
    Ok(back * rx.transpose() * ry.transpose() * rz * ry * rx * to_origin)
}

/// Reflection in the plane with `normal` through `through` (Householder A = I - 2 u u^T).
pub fn reflect(normal: DVec3, through: DVec3) -> Result<DMat4, GeomError> {
    let u = unit(normal, CTX, "reflection normal")?;
    check_finite(through.is_finite(), CTX, "reflection plane point")?;
    let a = DMat3::IDENTITY - DMat3::from_cols(u * (2.0 * u.x), u * (2.0 * u.y), u * (2.0 * u.z));
    // p' = A (p - q) + q = A p + (q - A q).
    let t = through - a * through;
    Ok(DMat4::from_cols(
        a.x_axis.extend(0.0),
        a.y_axis.extend(0.0),
        a.z_axis.extend(0.0),
        t.extend(1.0),
    ))
}

/// Gram-Schmidt on the upper 3x3 (keeps translation; keeps the handedness / sign of det).
///
/// Degenerate columns are replaced by an arbitrary perpendicular direction;
/// a singular input comes back right-handed.
pub fn reorthonormalize(m: DMat4) -> DMat4 {
    let c0 = m.x_axis.truncate();
    let c1 = m.y_axis.truncate();
    let c2 = m.z_axis.truncate();

    let e0 = c0.try_normalize().unwrap_or(DVec3::X);
    let e1 = (c1 - e0 * e0.dot(c1))
        .try_normalize()
        .unwrap_or_else(|| e0.any_orthonormal_vector());
    // Modified Gram-Schmidt: subtract projections one at a time.
    let r = c2 - e0 * e0.dot(c2);
    let r = r - e1 * e1.dot(r);
    let e2 = r.try_normalize().unwrap_or_else(|| e0.cross(e1));

    DMat4::from_cols(
        e0.extend(m.x_axis.w),
        e1.extend(m.y_axis.w),
        e2.extend(m.z_axis.w),
        m.w_axis,
    )
}

/// max |(A^T A - I)_ij| of the upper 3x3.
pub fn orthonormality_error(m: &DMat4) -> f64 {
    let a = DMat3::from_mat4(*m);
    let g = a.transpose() * a - DMat3::IDENTITY;
    g.x_axis
        .abs()
        .max_element()
        .max(g.y_axis.abs().max_element())
        .max(g.z_axis.abs().max_element())
}

/// The matrix that transforms normals: inverse transpose of the upper 3x3; Err if singular (e.g. zero scale).
///
/// "Singular" is judged scale-free: |det| against the product of the column lengths.
pub fn normal_matrix(m: &DMat4) -> Result<DMat3, GeomError> {
    check_finite(m.is_finite(), CTX, "matrix")?;
    let a = DMat3::from_mat4(*m);
    let det = a.determinant();
    let scale = a.x_axis.length() * a.y_axis.length() * a.z_axis.length();
    if det == 0.0 || !det.is_finite() || det.abs() <= 1e-12 * scale {
        return Err(GeomError::Singular(det));
    }
    let n = a.inverse().transpose();
    if n.is_finite() {
        Ok(n)
    } else {
        Err(GeomError::Singular(det))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat4;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn rand_vec(rng: &mut Pcg64, r: f64) -> DVec3 {
        DVec3::new(
            rng.random_range(-r..r),
            rng.random_range(-r..r),
            rng.random_range(-r..r),
        )
    }

    fn rand_axis(rng: &mut Pcg64) -> DVec3 {
        loop {
            let v = rand_vec(rng, 1.0);
            if v.length() > 0.1 {
                return v;
            }
        }
    }

    fn max_diff(a: &DMat4, b: &DMat4) -> f64 {
        (0..4)
            .map(|i| (a.col(i) - b.col(i)).abs().max_element())
            .fold(0.0, f64::max)
    }

    fn reference_rotation(axis: DVec3, p: DVec3, rad: f64) -> DMat4 {
        DMat4::from_translation(p)
            * DMat4::from_axis_angle(axis.normalize(), rad)
            * DMat4::from_translation(-p)
    }

    #[test]
    fn arbitrary_axis_matches_closed_form() {
        let mut rng = Pcg64::seed_from_u64(0x7261_7a6f);
        for _ in 0..2000 {
            let axis = rand_axis(&mut rng) * rng.random_range(0.01..100.0);
            let p = rand_vec(&mut rng, 50.0);
            let rad = rng.random_range(-10.0..10.0);
            let m = rotate_axis(axis, p, rad).unwrap();
            let r = reference_rotation(axis, p, rad);
            assert!(max_diff(&m, &r) < 1e-6, "axis {axis} p {p} rad {rad}");
        }
    }

    #[test]
    fn arbitrary_axis_special_cases() {
        let p = DVec3::new(1.0, -2.0, 3.0);
        let axes = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
            DVec3::new(2.5, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 1e-200),
            DVec3::new(1e200, 0.0, 0.0),
        ];
        for axis in axes {
            for rad in [0.0, 0.3, -1.2, std::f64::consts::PI, 7.0] {
                let m = rotate_axis(axis, p, rad).unwrap();
                assert!(m.is_finite());
                let r = reference_rotation(axis / axis.abs().max_element(), p, rad);
                assert!(max_diff(&m, &r) < 1e-6, "axis {axis} rad {rad}");
            }
        }
        // The elementary rotations agree with the axis form.
        let t = 0.7;
        let o = DVec3::ZERO;
        assert!(max_diff(&rotate_x(t), &rotate_axis(DVec3::X, o, t).unwrap()) < 1e-15);
        assert!(max_diff(&rotate_y(t), &rotate_axis(DVec3::Y, o, t).unwrap()) < 1e-15);
        assert!(max_diff(&rotate_z(t), &rotate_axis(DVec3::Z, o, t).unwrap()) < 1e-15);
        assert!(max_diff(&rotate_x(t), &DMat4::from_rotation_x(t)) < 1e-15);
        assert!(max_diff(&rotate_y(t), &DMat4::from_rotation_y(t)) < 1e-15);
        assert!(max_diff(&rotate_z(t), &DMat4::from_rotation_z(t)) < 1e-15);
    }

    #[test]
    fn reflections_are_involutions() {
        let mut rng = Pcg64::seed_from_u64(11);
        for _ in 0..1000 {
            let n = rand_axis(&mut rng);
            let q = rand_vec(&mut rng, 10.0);
            let r = reflect(n, q).unwrap();
            assert!(max_diff(&(r * r), &DMat4::IDENTITY) < 1e-12);
            let det = DMat3::from_mat4(r).determinant();
            assert!((det + 1.0).abs() < 1e-12, "det {det}");
            // Points on the plane are fixed; the normal flips.
            let on = q + n.normalize().any_orthonormal_vector() * 3.0;
            assert!((r.transform_point3(on) - on).length() < 1e-12);
            let off = q + n;
            assert!((r.transform_point3(off) - (q - n)).length() < 1e-12);
        }
    }

    #[test]
    fn scaling_keeps_fixed_point() {
        let mut rng = Pcg64::seed_from_u64(5);
        for _ in 0..1000 {
            let s = rand_vec(&mut rng, 4.0);
            let p = rand_vec(&mut rng, 100.0);
            let m = Transform::Scale {
                factors: s,
                about: p,
            }
            .matrix()
            .unwrap();
            assert!((m.transform_point3(p) - p).length() < 1e-12);
            let q = p + DVec3::new(1.0, 2.0, 3.0);
            let expect = p + s * DVec3::new(1.0, 2.0, 3.0);
            assert!((m.transform_point3(q) - expect).length() < 1e-12);
        }
        // Zero factors are a valid (flattening) transform but have no normal matrix.
        let flat = Transform::Scale {
            factors: DVec3::new(1.0, 0.0, 1.0),
            about: DVec3::ONE,
        }
        .matrix()
        .unwrap();
        assert!(matches!(normal_matrix(&flat), Err(GeomError::Singular(_))));
    }

    #[test]
    fn normal_matrix_keeps_normals_perpendicular() {
        let m = compose(&[
            Transform::Scale {
                factors: DVec3::new(2.0, 0.5, 3.0),
                about: DVec3::ZERO,
            },
            Transform::Rotate {
                axis: DVec3::new(1.0, 1.0, 0.0),
                through: DVec3::new(0.0, 1.0, 0.0),
                degrees: 33.0,
            },
            Transform::Translate(DVec3::new(4.0, 5.0, 6.0)),
        ])
        .unwrap();
        let nm = normal_matrix(&m).unwrap();
        let tangent = DVec3::new(1.0, -1.0, 0.5);
        let normal = DVec3::new(1.0, 1.0, 0.0);
        assert!(tangent.dot(normal).abs() < 1e-15);
        let t2 = m.transform_vector3(tangent);
        let n2 = nm * normal;
        assert!(t2.dot(n2).abs() < 1e-12);
        // A tiny but honest uniform scale is not singular.
        assert!(normal_matrix(&DMat4::from_scale(DVec3::splat(1e-6))).is_ok());
        assert!(normal_matrix(&DMat4::from_scale(DVec3::new(1.0, 1.0, 0.0))).is_err());
        let mut nan = DMat4::IDENTITY;
        nan.x_axis.x = f64::NAN;
        assert!(normal_matrix(&nan).is_err());
    }

    #[test]
    fn compose_applies_first_transform_first() {
        let list = [
            Transform::Translate(DVec3::new(1.0, 0.0, 0.0)),
            Transform::RotateZ(90.0),
        ];
        let m = compose(&list).unwrap();
        // (0,0,0) -> (1,0,0) -> rotated 90 deg about z -> (0,1,0).
        let p = m.transform_point3(DVec3::ZERO);
        assert!((p - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-15);
        let expect = list[1].matrix().unwrap() * list[0].matrix().unwrap();
        assert!(max_diff(&m, &expect) < 1e-15);
        assert_eq!(compose(&[]).unwrap(), DMat4::IDENTITY);

        let three = [
            Transform::Scale {
                factors: DVec3::splat(2.0),
                about: DVec3::ZERO,
            },
            Transform::Translate(DVec3::new(0.0, 0.0, 1.0)),
            Transform::RotateX(90.0),
        ];
        // (1,1,1) -> (2,2,2) -> (2,2,3) -> Rx90: (x, -z, y) = (2,-3,2).
        let p = compose(&three).unwrap().transform_point3(DVec3::ONE);
        assert!((p - DVec3::new(2.0, -3.0, 2.0)).length() < 1e-14);
    }

    #[test]
    fn non_finite_inputs_are_errors() {
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        let v = DVec3::new(1.0, nan, 0.0);
        let bad = [
            Transform::Translate(v),
            Transform::Scale {
                factors: v,
                about: DVec3::ZERO,
            },
            Transform::Scale {
                factors: DVec3::ONE,
                about: DVec3::splat(inf),
            },
            Transform::RotateX(nan),
            Transform::RotateY(inf),
            Transform::RotateZ(-inf),
            Transform::Rotate {
                axis: v,
                through: DVec3::ZERO,
                degrees: 1.0,
            },
            Transform::Rotate {
                axis: DVec3::X,
                through: v,
                degrees: 1.0,
            },
            Transform::Rotate {
                axis: DVec3::X,
                through: DVec3::ZERO,
                degrees: nan,
            },
            Transform::Reflect {
                normal: v,
                through: DVec3::ZERO,
            },
            Transform::Reflect {
                normal: DVec3::X,
                through: v,
            },
        ];
        for t in bad {
            let e = t.matrix().unwrap_err();
            assert!(matches!(e, GeomError::NonFinite { .. }), "{t:?}: {e}");
        }
        assert!(compose(&[Transform::RotateX(1.0), Transform::RotateX(nan)]).is_err());
        // Finite but overflowing.
        let huge = Transform::Scale {
            factors: DVec3::splat(1e300),
            about: DVec3::splat(1e300),
        };
        assert!(huge.matrix().is_err());
        let big = Transform::Scale {
            factors: DVec3::splat(1e200),
            about: DVec3::ZERO,
        };
        assert!(compose(&[big, big]).is_err());
        // Zero directions.
        let e = rotate_axis(DVec3::ZERO, DVec3::ZERO, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "transform: rotation axis has zero length");
        let e = reflect(DVec3::ZERO, DVec3::ZERO).unwrap_err();
        assert_eq!(
            e.to_string(),
            "transform: reflection normal has zero length"
        );
        assert!(reflect(DVec3::new(1e-300, 0.0, 0.0), DVec3::ZERO).is_ok());
    }

    #[test]
    fn reorthonormalize_keeps_translation_and_handedness() {
        let skew = DMat4::from_cols(
            DVec4::new(1.0, 0.1, 0.0, 0.0),
            DVec4::new(0.2, 1.0, 0.05, 0.0),
            DVec4::new(0.0, 0.3, 1.1, 0.0),
            DVec4::new(7.0, 8.0, 9.0, 1.0),
        );
        let r = reorthonormalize(skew);
        assert!(orthonormality_error(&r) < 1e-15);
        assert_eq!(r.w_axis, skew.w_axis);
        assert!(DMat3::from_mat4(r).determinant() > 0.0);
        let mirrored = reflect(DVec3::new(1.0, 2.0, 3.0), DVec3::ZERO).unwrap() * skew;
        let r = reorthonormalize(mirrored);
        assert!(orthonormality_error(&r) < 1e-15);
        assert!(DMat3::from_mat4(r).determinant() < 0.0);
        // Degenerate input still comes back orthonormal.
        let r = reorthonormalize(DMat4::from_scale(DVec3::new(1.0, 0.0, 0.0)));
        assert!(orthonormality_error(&r) < 1e-15);
    }

    // Drift of 10^6 composed small rotations (seed 2024, random unit axes,
    // angles uniform in +-0.01 rad), measured as orthonormality_error at the end:
    //   (a) f64, never re-orthonormalised:                 1.34e-13
    //   (b) f32 (glam Mat4), never re-orthonormalised:     2.35e-3
    //   (c) f64, reorthonormalize every 1000 steps, worst
    //       error seen just before a re-orthonormalisation: 1.43e-14
    // So f64 alone stays far below 1e-5 over 10^6 steps; f32 does not.
    #[test]
    fn drift_of_many_small_rotations() {
        const STEPS: usize = 1_000_000;
        const SEED: u64 = 2024;
        let steps = |seed: u64| {
            let mut rng = Pcg64::seed_from_u64(seed);
            (0..STEPS).map(move |_| {
                let axis = rand_axis(&mut rng).normalize();
                let rad = rng.random_range(-0.01..0.01);
                (axis, rad)
            })
        };

        // (a) f64, no re-orthonormalisation.
        let mut m = DMat4::IDENTITY;
        for (axis, rad) in steps(SEED) {
            m = DMat4::from_axis_angle(axis, rad) * m;
        }
        let drift_f64 = orthonormality_error(&m);
        eprintln!("drift f64 (no reorth, 1e6 steps): {drift_f64:e}");

        // (b) f32, no re-orthonormalisation.
        let mut m32 = Mat4::IDENTITY;
        for (axis, rad) in steps(SEED) {
            m32 = Mat4::from_axis_angle(axis.as_vec3(), rad as f32) * m32;
        }
        let drift_f32 = orthonormality_error(&m32.as_dmat4());
        eprintln!("drift f32 (no reorth, 1e6 steps): {drift_f32:e}");

        // (c) f64 with reorthonormalize every 1000 steps.
        let mut m = DMat4::IDENTITY;
        let mut worst = 0.0f64;
        for (i, (axis, rad)) in steps(SEED).enumerate() {
            m = DMat4::from_axis_angle(axis, rad) * m;
            if (i + 1) % 1000 == 0 {
                worst = worst.max(orthonormality_error(&m));
                m = reorthonormalize(m);
            }
        }
        worst = worst.max(orthonormality_error(&m));
        eprintln!("drift f64 (reorth every 1000, worst before reorth): {worst:e}");

        assert!(worst < 1e-5);
        assert!(drift_f64 < 1e-5);
    }
}
