//! Real roots of low-degree polynomials, robustly, for ray-surface tests.
//!
//! The torus is a quartic in the ray parameter. Closed-form (Ferrari)
//! solutions cancel catastrophically for grazing rays, which is where the
//! classic speckles come from. Here a polynomial's real roots in an
//! interval are isolated by the roots of its derivative (found the same
//! way, down to a line): between consecutive critical points the
//! polynomial is monotone, so a sign change brackets exactly one root,
//! which safeguarded bisection then pins to the last bit. A critical point
//! where the value is zero within rounding is a double root (a tangent
//! ray) and is reported once.

/// Coefficients, lowest degree first: `c[0] + c[1] t + c[2] t^2 + ...`.
pub fn eval(c: &[f64], t: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * t + k)
}

/// A bound on the rounding error of `eval(c, t)` (Higham's running bound
/// for Horner's rule, with a small safety factor).
fn eval_error(c: &[f64], t: f64) -> f64 {
    let at = t.abs();
    let mut e = 0.0;
    let mut p = 0.0;
    for &k in c.iter().rev() {
        p = p * at + k.abs();
        e = e * at + p;
    }
    4.0 * f64::EPSILON * e
}

fn derivative(c: &[f64]) -> Vec<f64> {
    c.iter()
        .enumerate()
        .skip(1)
        .map(|(i, &k)| k * i as f64)
        .collect()
}

/// The real roots of `c` in `[lo, hi]`, ascending; a double root once.
pub fn roots_in(c: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    // Drop vanishing leading coefficients (relative to the others).
    let scale = c.iter().fold(0.0f64, |m, k| m.max(k.abs()));
    if scale == 0.0 {
        return Vec::new();
    }
    let mut c = c.to_vec();
    while c.len() > 1 && c.last().is_some_and(|k| k.abs() <= scale * 1e-300) {
        c.pop();
    }
    match c.len() {
        0 | 1 => Vec::new(),
        2 => {
            let t = -c[0] / c[1];
            if (lo..=hi).contains(&t) {
                vec![t]
            } else {
                Vec::new()
            }
        }
        _ => {
            let mut points = vec![lo];
            points.extend(roots_in(&derivative(&c), lo, hi));
            points.push(hi);
            let last = points.len() - 1;
            let values: Vec<f64> = points.iter().map(|&t| eval(&c, t)).collect();
            // A zero at a point: exact, or within rounding at an interior
            // critical point (a double root: the ray is tangent).
            let zero: Vec<bool> = (0..points.len())
                .map(|i| {
                    values[i] == 0.0
                        || (i > 0 && i < last && values[i].abs() <= eval_error(&c, points[i]))
                })
                .collect();
            let mut out: Vec<f64> = Vec::new();
            for i in 0..points.len() {
                if zero[i] {
                    push_unique(&mut out, points[i]);
                }
                if i < last
                    && !zero[i]
                    && !zero[i + 1]
                    && (values[i] < 0.0) != (values[i + 1] < 0.0)
                {
                    push_unique(&mut out, bisect(&c, points[i], points[i + 1], values[i]));
                }
            }
            out
        }
    }
}

fn push_unique(out: &mut Vec<f64>, t: f64) {
    if out.last().is_none_or(|&l| l != t) {
        out.push(t);
    }
}

/// The root in `[a, b]` where `c` changes sign (`fa` = c(a)), by bisection
/// to adjacent doubles.
fn bisect(c: &[f64], mut a: f64, mut b: f64, fa: f64) -> f64 {
    let negative_at_a = fa < 0.0;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = eval(c, m);
        if fm == 0.0 {
            return m;
        }
        if (fm < 0.0) == negative_at_a {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(r: &[f64]) -> Vec<f64> {
        let mut c = vec![1.0];
        for &x in r {
            let mut next = vec![0.0; c.len() + 1];
            for (i, &k) in c.iter().enumerate() {
                next[i] -= k * x;
                next[i + 1] += k;
            }
            c = next;
        }
        c
    }

    #[test]
    fn finds_simple_and_clustered_roots() {
        for roots in [
            vec![-3.0, -1.0, 2.0, 5.0],
            vec![0.1, 0.1000001, 7.0, 9.0],
            vec![1.0, 2.0],
            vec![-1e-3, 1e-3, 1.0, 1e3],
        ] {
            let c = from_roots(&roots);
            let got = roots_in(&c, -1e4, 1e4);
            assert_eq!(got.len(), roots.len(), "{roots:?} -> {got:?}");
            for (g, r) in got.iter().zip(&roots) {
                assert!(
                    (g - r).abs() <= 1e-9 * r.abs().max(1.0),
                    "{roots:?} -> {got:?}"
                );
            }
        }
    }

    #[test]
    fn a_double_root_is_found_once_and_a_near_miss_not_at_all() {
        // (t - 2)^2 (t + 1)(t - 5): tangent at 2.
        let c = from_roots(&[2.0, 2.0, -1.0, 5.0]);
        let got = roots_in(&c, -10.0, 10.0);
        assert_eq!(got.len(), 3, "{got:?}");
        assert!((got[1] - 2.0).abs() < 1e-6);
        // Lowered a little (f is -9 (t - 2)^2 near 2): no root near 2.
        let mut lifted = c.clone();
        lifted[0] -= 1e-3;
        let got = roots_in(&lifted, 0.0, 4.0);
        assert!(got.is_empty(), "{got:?}");
    }
}
