//! Geometry for the classic pipeline: transforms, cameras, clipping, culling.
//!
//! Design note: everything here is `f64` so that long transform chains and
//! clipping near the eye stay well inside the precision budget; conversion to
//! `f32` happens only when data leaves for the rasteriser or the GPU. Bad input
//! is reported through [`GeomError`] instead of panicking, because camera and
//! transform parameters usually come straight from scene files.

pub mod camera;
pub mod clip;
pub mod cull;
pub mod depth;
pub mod stage;
pub mod transform;
pub mod transform2d;
pub mod viewport;

pub use camera::{Camera, CameraSpec, LookAt, Phigs, Projection, Viewer, Window};
pub use clip::{
    clip_polygon, clip_segment, cohen_sutherland, outcode, plane_distances, ClipVertex, Lerp, Rect,
    W_MIN,
};
pub use cull::{faces_viewer, front_facing_on_screen, signed_area2};
pub use transform::{compose, normal_matrix, reorthonormalize, Transform};

/// Errors from building transforms and cameras.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeomError {
    /// An input quantity is NaN or infinite.
    #[error("{context}: {quantity} is not finite")]
    NonFinite {
        /// Which subsystem complained ("transform", "camera").
        context: &'static str,
        /// The offending quantity.
        quantity: &'static str,
    },
    /// A direction that must be non-zero has zero length.
    #[error("{context}: {quantity} has zero length")]
    ZeroVector {
        /// Which subsystem complained ("transform", "camera").
        context: &'static str,
        /// The offending vector.
        quantity: &'static str,
    },
    /// The view-up vector has no component perpendicular to the view-plane normal.
    #[error("camera: VUP is parallel to VPN")]
    VupParallelToVpn,
    /// A look-at camera whose eye sits on its target.
    #[error("camera: eye and center coincide")]
    EyeAtCenter,
    /// Two bounds are out of order (`lower` must be strictly below `upper`).
    #[error("camera: {lower} ({lo}) must be less than {upper} ({hi})")]
    NotIncreasing {
        /// Name of the quantity that must be smaller.
        lower: &'static str,
        /// Its value.
        lo: f64,
        /// Name of the quantity that must be larger.
        upper: &'static str,
        /// Its value.
        hi: f64,
    },
    /// A perspective look-at camera needs a positive near distance.
    #[error("camera: near ({0}) must be positive for a perspective projection")]
    NearNotPositive(f64),
    /// The view plane is on or behind the PRP (centre of projection / projector origin).
    #[error("camera: view plane (d = {d}) must lie in front of the PRP (n = {prp_n})")]
    ViewPlaneNotInFrontOfPrp {
        /// View-plane position `d` on the n axis.
        d: f64,
        /// n coordinate of the PRP.
        prp_n: f64,
    },
    /// The front clipping plane is on or behind the centre of projection.
    #[error(
        "camera: front plane (f = {f}) must lie in front of the centre of projection (n = {prp_n})"
    )]
    FrontPlaneBehindCop {
        /// Front-plane position `f` on the n axis.
        f: f64,
        /// n coordinate of the PRP.
        prp_n: f64,
    },
    /// A parallel projection whose projectors never meet the view plane.
    #[error("camera: direction of projection is parallel to the view plane")]
    DopParallelToViewPlane,
    /// The upper 3x3 of a matrix cannot be inverted.
    #[error("transform: upper 3x3 is singular (det = {0}); no normal matrix")]
    Singular(f64),
}

/// Finite-check helper shared by the submodules.
pub(crate) fn check_finite(
    ok: bool,
    context: &'static str,
    quantity: &'static str,
) -> Result<(), GeomError> {
    if ok {
        Ok(())
    } else {
        Err(GeomError::NonFinite { context, quantity })
    }
}

/// Normalises `v` without overflow or underflow; rejects non-finite and zero vectors.
pub(crate) fn unit(
    v: glam::DVec3,
    context: &'static str,
    quantity: &'static str,
) -> Result<glam::DVec3, GeomError> {
    check_finite(v.is_finite(), context, quantity)?;
    let m = v.abs().max_element();
    if m == 0.0 {
        return Err(GeomError::ZeroVector { context, quantity });
    }
    // Pre-scaling by the largest component keeps the squared length in range.
    let w = v / m;
    let u = w / w.length();
    if u.is_finite() {
        Ok(u)
    } else {
        Err(GeomError::ZeroVector { context, quantity })
    }
}
