//! Shadows: what each light sees, rendered with trazo's own z-buffers.
//!
//! Design note: "any hidden-surface algorithm tells us what the light
//! sees". Each shadowing light gets one or six views ([`view`]), each
//! rendered by the frame's own strategy through the geometry stage and the
//! strategy's visibility pass into a map of the nearest caster's distance
//! per texel ([`maps`]), kept while its light and the objects it sees stay
//! put. Both GPU paths then look the maps up with one shared GLSL test
//! (`shaders/include/shadow.glsl`) at a point both compute the same way,
//! so given the same maps they agree on every pixel's shadow state; the
//! CPU oracle instead casts an f64 ray to each light ([`oracle`]), and
//! the difference is confined to a band at the shadow's edge whose width
//! follows from the map's texel size. `docs/shadows.md` has the bias
//! policy and the numbers.

pub mod maps;
pub mod oracle;
pub mod pack;
pub mod view;

pub use maps::ShadowStats;
