//! Anti-aliasing: what accuracy costs.
//!
//! [`method`] names the methods and their sample positions; [`sampling`]
//! turns a scene into the scenes its samples need; [`render`] draws those
//! with any strategy and filters them. Supersampling and stochastic
//! sampling therefore work on every strategy; MSAA is the graphics
//! pipeline's own; area sampling ([`area`]) is analytic, on the host.

pub mod area;
pub mod area3d;
pub mod compare;
pub mod method;
pub mod render;
pub mod sampling;

pub use method::{Antialias, Filter, Method, Sample};
pub use render::AaFrame;
