//! Bicubic patches: Bézier and uniform B-spline surfaces, read from `.bpt`
//! files or built by moving a section along a path, and tessellated into
//! the triangle [`Mesh`](crate::scene::mesh::Mesh) every strategy draws.
//!
//! Design note: patches never reach the rasterizers. They are turned into
//! triangles when the scene is loaded ([`tessellate`]), either uniformly or
//! adaptively to a tolerance in world units or in pixels of the projected
//! image; the tessellation is crack-free by construction (each shared edge
//! gets the same vertices from both sides), so every strategy's exact
//! coverage rules keep a closed patch model watertight.

pub mod bezier;
pub mod bpt;
pub mod bspline;
pub mod sections;
pub mod tessellate;

pub use bezier::Patch;

/// Why a patch set could not be read or built; one line naming the culprit.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PatchError {
    /// A `.bpt` file could not be read.
    #[error("{file}: cannot read file: {message}")]
    Io { file: String, message: String },
    /// A `.bpt` file is malformed, e.g. `line 7: coordinate 2 is not a finite number (NaN)`.
    #[error("{file}: {message}")]
    Bpt { file: String, message: String },
    /// Control points or generator arguments are unusable.
    #[error("{0}")]
    Invalid(String),
}
