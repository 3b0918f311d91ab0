//! Uniform bicubic B-spline patches, converted to Bézier patches.
//!
//! A uniform cubic B-spline segment over control points G0..G3 is the cubic
//! Bézier curve with control points M·G, where (rows, ×1/6)
//!
//! ```text
//! M = 1/6 [ 1 4 1 0 ]     M⁻¹ = [ 6 -7  2 0 ]
//!         [ 0 4 2 0 ]           [ 0  2 -1 0 ]
//!         [ 0 2 4 0 ]           [ 0 -1  2 0 ]
//!         [ 0 1 4 1 ]           [ 0  2 -7 6 ]
//! ```
//!
//! and a bicubic patch over a 4×4 window of the control grid is M·G·Mᵀ.
//! Neighbouring windows share three rows (or columns) of the grid, so the
//! curves they make meet with equal position, first and second derivatives:
//! a B-spline net is C2 everywhere without any condition on its control
//! points, where a Bézier net is only C0 unless its border control points
//! are chosen collinear (C1). The price is that a B-spline surface does not
//! pass through its control points. Shared borders come out bit for bit
//! equal, since both sides sum the same products in the same order (the
//! zero weights add exact zeros), which the crack-free tessellation needs.

use glam::DVec3;

use super::{Patch, PatchError};

/// Bézier control points from B-spline control points, per row of `M`.
const M: [[f64; 4]; 4] = [
    [1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0, 0.0],
    [0.0, 4.0 / 6.0, 2.0 / 6.0, 0.0],
    [0.0, 2.0 / 6.0, 4.0 / 6.0, 0.0],
    [0.0, 1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0],
];

/// B-spline control points from Bézier control points (`M⁻¹`).
const M_INV: [[f64; 4]; 4] = [
    [6.0, -7.0, 2.0, 0.0],
    [0.0, 2.0, -1.0, 0.0],
    [0.0, -1.0, 2.0, 0.0],
    [0.0, 2.0, -7.0, 6.0],
];

fn apply(m: &[[f64; 4]; 4], g: &[[DVec3; 4]; 4]) -> [[DVec3; 4]; 4] {
    // Rows first (m·g), then columns ((m·g)·mᵀ), always summing k = 0..3.
    let mut t = [[DVec3::ZERO; 4]; 4];
    for (r, row) in m.iter().enumerate() {
        for c in 0..4 {
            let mut s = DVec3::ZERO;
            for (k, w) in row.iter().enumerate() {
                s += g[k][c] * *w;
            }
            t[r][c] = s;
        }
    }
    let mut out = [[DVec3::ZERO; 4]; 4];
    for r in 0..4 {
        for (c, row) in m.iter().enumerate() {
            let mut s = DVec3::ZERO;
            for (k, w) in row.iter().enumerate() {
                s += t[r][k] * *w;
            }
            out[r][c] = s;
        }
    }
    out
}

/// The Bézier patch of one 4×4 B-spline window.
pub fn to_bezier(g: &[[DVec3; 4]; 4]) -> Patch {
    Patch { p: apply(&M, g) }
}

/// The B-spline window whose surface is the Bézier patch `b`.
pub fn from_bezier(b: &Patch) -> [[DVec3; 4]; 4] {
    apply(&M_INV, &b.p)
}

/// The Bézier patches of a uniform B-spline surface over a `rows` × `columns`
/// grid (row-major `points`); `wrap_u` / `wrap_v` close it around the rows /
/// columns (a tube or torus), making rows (columns) patches instead of rows − 3.
pub fn surface(
    points: &[DVec3],
    rows: usize,
    columns: usize,
    wrap_u: bool,
    wrap_v: bool,
) -> Result<Vec<Patch>, PatchError> {
    if points.len() != rows * columns {
        return Err(PatchError::Invalid(format!(
            "a {rows} x {columns} grid needs {} points, got {}",
            rows * columns,
            points.len()
        )));
    }
    let need = |n: usize, wrap: bool, what: &str| {
        let min = if wrap { 3 } else { 4 };
        if n < min {
            Err(PatchError::Invalid(format!(
                "at least {min} {what} (got {n})"
            )))
        } else {
            Ok(if wrap { n } else { n - 3 })
        }
    };
    let pu = need(rows, wrap_u, "rows")?;
    let pv = need(columns, wrap_v, "columns")?;
    let mut out = Vec::with_capacity(pu * pv);
    for i in 0..pu {
        for j in 0..pv {
            let mut g = [[DVec3::ZERO; 4]; 4];
            for (r, row) in g.iter_mut().enumerate() {
                for (c, q) in row.iter_mut().enumerate() {
                    *q = points[((i + r) % rows) * columns + (j + c) % columns];
                }
            }
            out.push(to_bezier(&g));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(seed: u64) -> [[DVec3; 4]; 4] {
        let mut g = [[DVec3::ZERO; 4]; 4];
        let mut x = seed;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for q in g.iter_mut().flatten() {
            *q = DVec3::new(next(), next(), next());
        }
        g
    }

    #[test]
    fn bezier_round_trip() {
        for seed in 1..20 {
            let g = grid(seed);
            let back = from_bezier(&to_bezier(&g));
            for (a, b) in g.iter().flatten().zip(back.iter().flatten()) {
                assert!((*a - *b).length() < 1e-12, "seed {seed}: {a} vs {b}");
            }
            let b = Patch { p: g };
            let again = to_bezier(&from_bezier(&b));
            for (a, c) in b.p.iter().flatten().zip(again.p.iter().flatten()) {
                assert!((*a - *c).length() < 1e-12);
            }
        }
    }

    #[test]
    fn neighbours_join_c2_with_bit_equal_borders() {
        let mut pts = Vec::new();
        for k in 0..5 * 4 {
            let (r, c) = ((k / 4) as f64, (k % 4) as f64);
            pts.push(DVec3::new(r, c, (r * 1.7 + c * 0.3).sin()));
        }
        let ps = surface(&pts, 5, 4, false, false).unwrap();
        assert_eq!(ps.len(), 2);
        let (a, b) = (ps[0], ps[1]);
        assert_eq!(a.p[3], b.p[0], "shared border bit for bit");
        let h = 1e-4;
        for &v in &[0.0, 0.37, 1.0] {
            assert!((a.du(1.0, v) - b.du(0.0, v)).length() < 1e-12);
            // Second derivative by differences of first derivatives.
            let dda = (a.du(1.0, v) - a.du(1.0 - h, v)) / h;
            let ddb = (b.du(h, v) - b.du(0.0, v)) / h;
            assert!((dda - ddb).length() < 1e-2, "{dda} vs {ddb}");
        }
    }

    #[test]
    fn wrong_grid_is_refused() {
        let pts = vec![DVec3::ZERO; 11];
        assert!(surface(&pts, 3, 4, false, false).is_err());
        assert!(surface(&pts[..9], 3, 3, false, false).is_err());
        assert_eq!(surface(&pts[..9], 3, 3, true, true).unwrap().len(), 9);
    }
}
