//! Mirror and refraction directions, and where a secondary ray starts.
//!
//! Conventions: `i` is the unit direction the light travels (towards the
//! surface), `n` the unit normal on the side the ray comes from (n.i < 0),
//! and `eta` = eta_from / eta_to. Snell's law in vector form gives the
//! transmitted direction T = eta I + (eta c - sqrt(1 - eta^2 (1 - c^2))) N
//! with c = -N.I, which is the textbook's
//! T = (eta (N.L) - sqrt(1 - eta^2 (1 - (N.L)^2))) N - eta L for L = -I.
//! Past the critical angle the root's argument is negative: the light is
//! totally reflected, and [`refract`] says so instead of returning NaN.

use glam::DVec3;

/// The mirror direction of `i` about `n`.
pub fn reflect(i: DVec3, n: DVec3) -> DVec3 {
    i - 2.0 * i.dot(n) * n
}

/// What happens to light crossing a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bend {
    /// It passes, in this unit direction.
    Transmitted(DVec3),
    /// Total internal reflection: it is reflected, in this direction.
    Reflected(DVec3),
}

/// Snell's law for unit `i` hitting unit `n` (facing the incoming side)
/// with `eta` = eta_from / eta_to.
pub fn refract(i: DVec3, n: DVec3, eta: f64) -> Bend {
    let c = -n.dot(i);
    // 1 - eta^2 (1 - c^2), arranged so eta = 1 gives c^2 exactly (and the
    // ray goes straight on) and grazing angles lose no digits.
    let k = (1.0 - eta * eta) + eta * eta * c * c;
    if k < 0.0 {
        return Bend::Reflected(reflect(i, n));
    }
    let t = eta * i + (eta * c - k.sqrt()) * n;
    if eta == 1.0 {
        // Unchanged media: the direction itself, bit for bit.
        return Bend::Transmitted(t);
    }
    Bend::Transmitted(t.normalize())
}

/// Where a ray leaving a surface point `p` starts so it cannot hit the same
/// surface again through rounding: moved off the surface along the normal
/// by an amount scaled to the point's magnitude (floating-point spacing
/// grows with it), onto the side the ray leaves towards.
pub fn offset_origin(p: DVec3, n: DVec3, dir: DVec3) -> DVec3 {
    let scale = p.abs().max_element().max(1.0);
    let eps = 1e-9 * scale;
    if dir.dot(n) >= 0.0 {
        p + n * eps
    } else {
        p - n * eps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(deg: f64) -> DVec3 {
        let a = deg.to_radians();
        // Travelling down onto the plane y = 0 at angle a from the normal.
        DVec3::new(a.sin(), -a.cos(), 0.0)
    }

    #[test]
    fn eta_one_goes_straight_through() {
        for deg in [0.0, 10.0, 45.0, 89.9] {
            match refract(dir(deg), DVec3::Y, 1.0) {
                Bend::Transmitted(t) => assert!((t - dir(deg)).length() < 1e-15, "{deg}"),
                b => panic!("{deg}: {b:?}"),
            }
        }
    }

    #[test]
    fn a_glass_slab_shifts_a_ray_sideways_by_the_closed_form() {
        // Slab of thickness d and index n2 in air: the exit ray is parallel
        // to the entry ray, displaced by d sin(a - b) / cos(b).
        let (n2, d) = (1.5, 2.0);
        for deg in [0.0, 15.0, 40.0, 70.0, 89.0] {
            let i = dir(deg);
            let Bend::Transmitted(inside) = refract(i, DVec3::Y, 1.0 / n2) else {
                panic!("{deg}: no transmission into glass");
            };
            // Down through the slab to y = -d.
            let entry = DVec3::ZERO;
            let exit_point = entry + inside * (d / -inside.y);
            let Bend::Transmitted(out) = refract(inside, DVec3::Y, n2) else {
                panic!("{deg}: reflected leaving the slab");
            };
            assert!(
                (out - i).length() < 1e-12,
                "{deg}: exit not parallel: {out} vs {i}"
            );
            let (a, b) = (deg.to_radians(), (deg.to_radians().sin() / n2).asin());
            let expect = d * (a - b).sin() / b.cos();
            // Distance between the entry line and the exit line.
            let shift = (exit_point - entry).cross(i).length();
            assert!(
                (shift - expect).abs() < 1e-12,
                "{deg}: shift {shift} vs {expect}"
            );
        }
    }

    #[test]
    fn past_the_critical_angle_light_is_reflected_never_nan() {
        let n2: f64 = 1.5;
        let critical = (1.0 / n2).asin().to_degrees();
        for deg in [critical + 1e-6, critical + 1.0, 60.0, 89.999] {
            // Inside glass, going up into air.
            let i = DVec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
            match refract(i, DVec3::NEG_Y, n2) {
                Bend::Reflected(r) => {
                    assert!(r.is_finite());
                    assert!((r - DVec3::new(i.x, -i.y, 0.0)).length() < 1e-12);
                }
                b => panic!("{deg}: {b:?}"),
            }
        }
        // Just below it, light still leaves, grazing.
        let deg = critical - 1e-3;
        let i = DVec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
        assert!(matches!(refract(i, DVec3::NEG_Y, n2), Bend::Transmitted(t) if t.is_finite()));
    }

    #[test]
    fn offset_origins_leave_the_surface_on_the_ray_side() {
        for p in [
            DVec3::new(1e6, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::new(-3.0, 1e-7, 2.0),
        ] {
            let up = offset_origin(p, DVec3::Y, DVec3::new(0.3, 0.5, 0.0));
            let down = offset_origin(p, DVec3::Y, DVec3::new(0.3, -0.5, 0.0));
            assert!(up.y > p.y && down.y < p.y);
        }
    }
}
