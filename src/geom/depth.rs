//! Depth: reversed Z, and each triangle's depth plane as lavapipe sets it up.
//!
//! Clip space is reversed Z (the camera maps the front plane to 1 and the
//! back plane to 0), stored as 32-bit float and tested with GREATER against
//! a clear of 0: floats are densest near 0, where perspective depth crowds.
//!
//! For identical visibility the compute path must compute the very depths
//! the graphics pipeline compares. On lavapipe (Mesa 22.3.6, traced in
//! `shared/notes/lavapipe-depth.md` and checked by the z-fighting tests) a
//! triangle's depth is a plane set up in separately rounded f32 operations
//! from the window positions (here exactly the snapped fixed-point values),
//! in a vertex order picked by the sign of the fixed-point area, anchored at
//! framebuffer pixel (0, 0), then evaluated per pixel as two fused
//! multiply-adds at the integer pixel coordinates, and clamped to [0, 1].
//! [`DepthPlane::lavapipe`] is that set-up, done once on the host;
//! `shaders/include/depth.glsl` is the per-pixel evaluation, and
//! [`DepthPlane::eval`] its twin on the CPU.
//!
//! The CPU oracle instead evaluates the exact plane through the three f32
//! vertex depths in f64 ([`exact_depth`]); [`DepthPlane::error_bound`]
//! bounds how far the f32 evaluation may stray from it, so the oracle can
//! tell a depth tie (either triangle may win in f32) from a real order.

use crate::constants::FIXED_ONE;

/// z = a0 + dzdx * x + dzdy * y at integer pixel (x, y): lavapipe's plane,
/// with the pixel centre folded into `a0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthPlane {
    pub dzdx: f32,
    pub dzdy: f32,
    pub a0: f32,
    /// Sum of the magnitudes of the terms dzdx and dzdy were computed from,
    /// for [`DepthPlane::error_bound`].
    pub dzdx_terms: f32,
    pub dzdy_terms: f32,
}

/// f32 unit roundoff.
const EPS: f64 = f32::EPSILON as f64 / 2.0;

impl DepthPlane {
    /// The plane through window positions `fixed` (1/FIXED_ONE pixel) with
    /// depths `z`, set up as llvmpipe's `lp_state_setup.c` does it: every
    /// step a separately rounded f32 operation (Rust never fuses them).
    /// None for a triangle without area, which the rasterizer drops.
    pub fn lavapipe(fixed: [[i32; 2]; 3], z: [f32; 3]) -> Option<DepthPlane> {
        let one = FIXED_ONE as f32;
        // lavapipe snaps (x - 1/2) * 256; the half pixel cancels in the area.
        let area = {
            let f = |k: usize, a: usize| i64::from(fixed[k][a]);
            (f(0, 0) - f(1, 0)) * (f(2, 1) - f(0, 1)) - (f(2, 0) - f(0, 0)) * (f(0, 1) - f(1, 1))
        };
        if area == 0 {
            return None;
        }
        // Area < 0: vertices 1 and 2 swap (flatshade_first, Vulkan's rule).
        // The set-up below is exactly symmetric under that swap (e and f
        // trade places, every difference only changes sign), so the plane
        // comes out bit-identical either way; the order is kept to mirror
        // llvmpipe, and the tests show no pixel depends on it.
        let order = if area > 0 { [0, 1, 2] } else { [0, 2, 1] };
        let p = order.map(|k| (fixed[k][0] as f32 / one, fixed[k][1] as f32 / one, z[k]));
        let [(x0, y0, z0), (x1, y1, z1), (x2, y2, z2)] = p;
        let e = (x0 - x1) * (y2 - y0);
        let f = (y0 - y1) * (x2 - x0);
        let ooa = 1.0 / (e - f);
        let dx20o = (x2 - x0) * ooa;
        let dy20o = (y2 - y0) * ooa;
        let dx01o = (x0 - x1) * ooa;
        let dy01o = (y0 - y1) * ooa;
        let dz01 = z0 - z1;
        let dz20 = z2 - z0;
        let dzdx = dz01 * dy20o - dz20 * dy01o;
        let dzdy = dz20 * dx01o - dz01 * dx20o;
        let pc = 0.5f32;
        let a0 = z0 - ((dzdx * (x0 - pc)) + (dzdy * (y0 - pc)));
        Some(DepthPlane {
            dzdx,
            dzdy,
            a0,
            dzdx_terms: (dz01 * dy20o).abs() + (dz20 * dy01o).abs(),
            dzdy_terms: (dz20 * dx01o).abs() + (dz01 * dx20o).abs(),
        })
    }

    /// The depth the rasterizer compares at pixel (x, y): two multiply-adds
    /// (fused where the host has FMA, as llvmpipe's JIT then fuses them),
    /// `+ 0.0`, then the [0, 1] clamp (NaN becomes 1, as x86 `minps` does).
    pub fn eval(&self, x: u32, y: u32, fused: bool) -> f32 {
        let (px, py) = (x as f32, y as f32);
        let z = if fused {
            self.dzdy.mul_add(py, self.dzdx.mul_add(px, self.a0))
        } else {
            self.dzdy * py + (self.dzdx * px + self.a0)
        };
        let z = z + 0.0;
        if z.is_nan() {
            1.0
        } else {
            z.clamp(0.0, 1.0)
        }
    }

    /// A bound on |eval - exact| at pixel (x, y) for a triangle whose first
    /// vertex is at `fixed0`: the set-up's roundings (relative to the
    /// magnitudes of the terms, since dzdx may be a small difference of
    /// large products) carried over the distance from the vertex, plus the
    /// roundings of the anchoring at (0, 0) and of the evaluation. Four
    /// unit roundoffs per operation chain, a factor of about two over the
    /// worst chain.
    pub fn error_bound(&self, fixed0: [i32; 2], z0: f32, x: u32, y: u32) -> f64 {
        let one = f64::from(FIXED_ONE);
        let (x0, y0) = (f64::from(fixed0[0]) / one, f64::from(fixed0[1]) / one);
        let (px, py) = (f64::from(x), f64::from(y));
        let gx = f64::from(self.dzdx).abs();
        let gy = f64::from(self.dzdy).abs();
        let slope = f64::from(self.dzdx_terms) * (px + 0.5 - x0).abs()
            + f64::from(self.dzdy_terms) * (py + 0.5 - y0).abs();
        let anchor = f64::from(z0).abs() + gx * (x0.abs() + px) + gy * (y0.abs() + py);
        8.0 * EPS * (slope + anchor) + f64::from(f32::from_bits(1)) // one subnormal step
    }
}

/// The exact depth at the centre of pixel (x, y) of the plane through the
/// three vertices (fixed-point positions, f32 depths), in f64.
pub fn exact_depth(fixed: [[i32; 2]; 3], z: [f32; 3], x: u32, y: u32) -> f64 {
    let one = f64::from(FIXED_ONE);
    let d = |k: usize, a: usize| f64::from(fixed[k][a] - fixed[0][a]) / one;
    let (dx1, dy1, dx2, dy2) = (d(1, 0), d(1, 1), d(2, 0), d(2, 1));
    let det = dx1 * dy2 - dx2 * dy1;
    let z0 = f64::from(z[0]);
    let dz1 = f64::from(z[1]) - z0;
    let dz2 = f64::from(z[2]) - z0;
    let a = (dz1 * dy2 - dz2 * dy1) / det;
    let b = (dx1 * dz2 - dx2 * dz1) / det;
    let px = f64::from(x) + 0.5 - f64::from(fixed[0][0]) / one;
    let py = f64::from(y) + 0.5 - f64::from(fixed[0][1]) / one;
    z0 + a * px + b * py
}

/// Whether llvmpipe fuses its depth multiply-adds on this host: its JIT
/// targets FMA where the CPU has it (with AVX), and fuses `llvm.fmuladd`
/// there, unless Mesa's `GALLIUM_OVERRIDE_CPU_CAPS` or `GALLIUM_NOSSE` take
/// AVX (and with it FMA) away. Other hosts (and GPUs) are assumed to fuse.
pub fn host_fuses() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let cpu = std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("avx");
        let caps = std::env::var("GALLIUM_OVERRIDE_CPU_CAPS").ok();
        let nosse = std::env::var("GALLIUM_NOSSE").ok();
        cpu && !mesa_drops_fma(caps.as_deref(), nosse.as_deref())
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        true
    }
}

/// Whether Mesa's CPU-capability overrides clear FMA: every
/// `GALLIUM_OVERRIDE_CPU_CAPS` level below `avx` clears AVX, and FMA with
/// it, as does a true `GALLIUM_NOSSE`.
fn mesa_drops_fma(override_caps: Option<&str>, nosse: Option<&str>) -> bool {
    let below_avx = matches!(
        override_caps,
        Some("nosse" | "sse" | "sse2" | "sse3" | "ssse3" | "sse4.1")
    );
    let no_sse = nosse.is_some_and(|v| {
        matches!(
            v.to_ascii_lowercase().as_str(),
            "1" | "true" | "t" | "yes" | "y"
        )
    });
    below_avx || no_sse
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: [[i32; 2]; 3] = [
        [256 * 3 + 17, 256 * 2 + 5],
        [256 * 40 + 3, 256 * 9],
        [256 * 12, 256 * 30 + 77],
    ];
    const Z: [f32; 3] = [0.25, 0.375, 0.8];

    #[test]
    fn plane_matches_exact_depth_within_its_bound() {
        for tri in [TRI, [TRI[0], TRI[2], TRI[1]]] {
            let z = if tri == TRI { Z } else { [Z[0], Z[2], Z[1]] };
            let p = DepthPlane::lavapipe(tri, z).unwrap();
            for (x, y) in [(3, 2), (10, 10), (20, 15), (12, 29)] {
                let exact = exact_depth(tri, z, x, y);
                for fused in [false, true] {
                    let got = f64::from(p.eval(x, y, fused));
                    let bound = p.error_bound(tri[0], z[0], x, y);
                    assert!(
                        (got - exact).abs() <= bound,
                        "{x},{y}: {got} vs {exact}, bound {bound}"
                    );
                    assert!(bound < 1e-5, "bound {bound} is not tight");
                }
            }
        }
    }

    #[test]
    fn vertex_order_follows_the_area_sign() {
        // Swapping two vertices gives the other winding; lavapipe then sets
        // the plane up from (v0, v2, v1), i.e. the same triangle as before.
        let a = DepthPlane::lavapipe(TRI, Z).unwrap();
        let b = DepthPlane::lavapipe([TRI[0], TRI[2], TRI[1]], [Z[0], Z[2], Z[1]]).unwrap();
        assert_eq!(a, b);
        assert!(DepthPlane::lavapipe([TRI[0], TRI[0], TRI[1]], Z).is_none());
    }

    #[test]
    fn a_vertex_evaluates_to_its_own_depth() {
        // A vertex at a pixel centre: the plane returns its depth up to f32
        // rounding of the set-up.
        let tri = [
            [256 * 4 + 128, 256 * 4 + 128],
            [256 * 30 + 128, 256 * 6 + 128],
            [256 * 8 + 128, 256 * 28 + 128],
        ];
        let p = DepthPlane::lavapipe(tri, Z).unwrap();
        let got = p.eval(4, 4, true);
        assert!((got - Z[0]).abs() <= 4.0 * f32::EPSILON, "{got}");
        assert_eq!(exact_depth(tri, Z, 4, 4), f64::from(Z[0]));
    }

    #[test]
    fn mesa_overrides_below_avx_turn_fusing_off() {
        assert!(!mesa_drops_fma(None, None));
        assert!(!mesa_drops_fma(Some("avx"), None));
        assert!(!mesa_drops_fma(None, Some("false")));
        for level in ["nosse", "sse", "sse2", "sse3", "ssse3", "sse4.1"] {
            assert!(mesa_drops_fma(Some(level), None), "{level}");
        }
        assert!(mesa_drops_fma(None, Some("TRUE")));
    }

    #[test]
    fn clamps_and_turns_nan_to_one() {
        let p = DepthPlane {
            dzdx: f32::NAN,
            dzdy: 0.0,
            a0: 0.0,
            dzdx_terms: 0.0,
            dzdy_terms: 0.0,
        };
        assert_eq!(p.eval(1, 1, true), 1.0);
        let q = DepthPlane {
            dzdx: 1.0,
            a0: -5.0,
            ..p
        };
        assert_eq!(q.eval(1, 0, true), 0.0);
        assert_eq!(q.eval(9, 0, false), 1.0);
    }
}
