//! 3x3 homogeneous transforms of the plane, for 2D scenes (`p' = M p`,
//! column vectors, as in `transform`).
//!
//! Why a module of its own: 2D shapes carry their own transform lists
//! (the course's 2D chapter), composed into one matrix in f64 and applied
//! before anything is snapped, so a long list rounds once, not per step.
//!
//! Conventions: angles are degrees, measured from +x toward +y of the
//! coordinates the shape is written in. In a pixel scene (y down) a positive
//! rotation therefore turns clockwise on screen; in a scene with a world
//! window (y up) it turns counter-clockwise. A list applies in the order it
//! is written: `[a, b]` is `M = B A`, so `a` acts first.

use glam::{DMat3, DVec2, DVec3};

use crate::geom::{check_finite, GeomError};

const CTX: &str = "transform";

/// One elementary 2D transform, as written in a scene file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform2 {
    /// Translation by a vector.
    Translate(DVec2),
    /// Scaling by per-axis factors about a fixed point.
    Scale { factors: DVec2, about: DVec2 },
    /// Rotation by `degrees` about a fixed point.
    Rotate { degrees: f64, about: DVec2 },
    /// Reflection in the line through `through` at `degrees` to the x axis:
    /// the Householder matrix `I - 2 u uᵀ` with `u` the line's unit normal,
    /// which is `[[cos 2α, sin 2α], [sin 2α, -cos 2α]]`, conjugated by the
    /// translation to `through`.
    Reflect { degrees: f64, through: DVec2 },
}

impl Transform2 {
    /// The homogeneous matrix; `Err` when an input or the result is not finite.
    pub fn matrix(&self) -> Result<DMat3, GeomError> {
        let m = match *self {
            Transform2::Translate(d) => {
                check_finite(d.is_finite(), CTX, "translation")?;
                translate(d)
            }
            Transform2::Scale { factors, about } => {
                check_finite(factors.is_finite(), CTX, "scale factors")?;
                check_finite(about.is_finite(), CTX, "fixed point")?;
                about_point(DMat3::from_diagonal(factors.extend(1.0)), about)
            }
            Transform2::Rotate { degrees, about } => {
                check_finite(degrees.is_finite(), CTX, "angle")?;
                check_finite(about.is_finite(), CTX, "fixed point")?;
                about_point(rotation(degrees.to_radians()), about)
            }
            Transform2::Reflect { degrees, through } => {
                check_finite(degrees.is_finite(), CTX, "angle")?;
                check_finite(through.is_finite(), CTX, "point on the line")?;
                about_point(householder(degrees.to_radians()), through)
            }
        };
        check_finite(m.is_finite(), CTX, "matrix")?;
        Ok(m)
    }
}

/// The list composed into one matrix, the first entry applied first.
pub fn compose2(list: &[Transform2]) -> Result<DMat3, GeomError> {
    let mut m = DMat3::IDENTITY;
    for t in list {
        m = t.matrix()? * m;
        check_finite(m.is_finite(), CTX, "composed matrix")?;
    }
    Ok(m)
}

/// `M p` for a point (w = 1); the matrices here are affine, so no divide.
pub fn apply(m: &DMat3, p: DVec2) -> DVec2 {
    (*m * DVec3::new(p.x, p.y, 1.0)).truncate()
}

pub fn translate(d: DVec2) -> DMat3 {
    DMat3::from_translation(d)
}

/// Rotation by `rad` from +x toward +y about the origin.
pub fn rotation(rad: f64) -> DMat3 {
    let (s, c) = rad.sin_cos();
    DMat3::from_cols(DVec3::new(c, s, 0.0), DVec3::new(-s, c, 0.0), DVec3::Z)
}

/// Reflection in the line through the origin at `rad` to the x axis, as the
/// Householder matrix `I - 2 u uᵀ`, `u = (-sin α, cos α)` the unit normal.
pub fn householder(rad: f64) -> DMat3 {
    let (s, c) = rad.sin_cos();
    let u = DVec2::new(-s, c);
    let a = |i: usize, j: usize| f64::from(u8::from(i == j)) - 2.0 * u[i] * u[j];
    DMat3::from_cols(
        DVec3::new(a(0, 0), a(1, 0), 0.0),
        DVec3::new(a(0, 1), a(1, 1), 0.0),
        DVec3::Z,
    )
}

/// `T(p) L T(-p)`: `linear` acting about point `p` instead of the origin.
pub fn about_point(linear: DMat3, p: DVec2) -> DMat3 {
    translate(p) * linear * translate(-p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DMat3, b: DMat3, tol: f64) -> bool {
        a.to_cols_array()
            .iter()
            .zip(b.to_cols_array())
            .all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn householder_is_the_double_angle_matrix() {
        for deg in [0.0, 17.0, 45.0, 90.0, 133.3, -60.0] {
            let a = f64::to_radians(2.0 * deg);
            let want = DMat3::from_cols(
                DVec3::new(a.cos(), a.sin(), 0.0),
                DVec3::new(a.sin(), -a.cos(), 0.0),
                DVec3::Z,
            );
            assert!(
                close(householder(f64::to_radians(deg)), want, 1e-15),
                "{deg}"
            );
        }
    }

    #[test]
    fn reflection_fixes_its_line_and_flips_its_normal() {
        let through = DVec2::new(3.0, -2.0);
        let m = Transform2::Reflect {
            degrees: 30.0,
            through,
        }
        .matrix()
        .unwrap();
        let dir = DVec2::new(30f64.to_radians().cos(), 30f64.to_radians().sin());
        let normal = dir.perp();
        for t in [-5.0, 0.0, 2.5] {
            let on = through + dir * t;
            assert!((apply(&m, on) - on).length() < 1e-12);
            let off = on + normal * 1.5;
            assert!((apply(&m, off) - (on - normal * 1.5)).length() < 1e-12);
        }
        assert!((m.determinant() + 1.0).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_quantity() {
        let e = Transform2::Rotate {
            degrees: f64::NAN,
            about: DVec2::ZERO,
        }
        .matrix()
        .unwrap_err();
        assert_eq!(e.to_string(), "transform: angle is not finite");
        let huge = Transform2::Scale {
            factors: DVec2::splat(1e300),
            about: DVec2::splat(1e300),
        };
        assert!(compose2(&[huge, huge]).is_err());
    }
}
