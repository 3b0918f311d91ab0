//! Why two renders of a 3D scene may differ at a pixel, as the CPU oracle
//! sees it.
//!
//! The comparison lets a pixel differ by more than the shading bound only
//! when this module explains it: the oracle finds a depth tie there (either
//! triangle may legitimately win in f32), or the surface point(s) whose
//! lighting makes the pixel's colour lie within [`LIGHTING_MARGIN`] of a
//! discontinuity of the lighting, where f32 and f64 may fall on either side.
//! The surface data are the oracle's own: the winning triangle and its
//! perspective-correct weights, exactly as `mesh::render` uses them.

use glam::DVec3;

use super::mesh::{layer_ties, visibility, weights, Visibility};
use crate::geom::stage::ScreenTriangle;
use crate::scene::space::{Scene3D, ShadingModel};
use crate::shade::model::discontinuity_distance_relative;
use crate::shade::texture;
use crate::shade::transparency;
use crate::shade::Effects;
use crate::shadow::oracle::{in_band, Rays};
use crate::shadow::view::{all_faces, Face};

/// How close (in cosine units) to a lighting discontinuity a surface point
/// must be for a colour difference there to count as explained. The GPU
/// paths compute the cosines in f32 from f32 positions and normals
/// (interpolated in f32 for Phong), the oracle in f64 from the same f32
/// inputs. Measured on lavapipe (`examples/lighting_margin.rs`, every lit
/// example at 16x its size): the 9 pixels where a GPU path and the oracle
/// differ beyond the bound off depth ties lie between 8e-9 and 1.1e-5 from
/// a discontinuity; the margin leaves a factor of nine over the largest,
/// and at 1x only 63 of 156 658 covered pixels lie within it.
pub const LIGHTING_MARGIN: f64 = 1e-4;

/// How close (in texels) to a nearest-sampling texel edge a pixel's
/// texture coordinates must lie for a colour difference there to count as
/// explained: the GPU paths compute uv in f32, the oracle in f64, from the
/// same f32 vertex data, so a point on an edge may pick either texel.
/// (The two GPU paths compute uv with the same code and agree bit for
/// bit, so this explains only differences against the oracle.) uv's f32
/// error is a few ulp of its terms, far below the margin for textures up
/// to 4096 texels repeated a few hundred times; on lavapipe no pixel
/// needed it yet (0 flips on `tests/textures.rs`'s steep 64 x 64-texel
/// floor and on the textured example at 640 x 480).
pub const TEXEL_MARGIN: f64 = 1e-3;

/// Why a pixel may differ beyond the shading bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Explanation {
    /// Another triangle lies within the tie bound of the winner's depth.
    DepthTie,
    /// The pixel's lighting is within [`LIGHTING_MARGIN`] of a discontinuity.
    Lighting,
    /// Its nearest-sampled texture coordinates lie within [`TEXEL_MARGIN`]
    /// of a texel edge (against the oracle only).
    Texel,
    /// A shadow's edge passes within the band where a shadow map and the
    /// oracle's shadow ray may decide differently (`shadow::oracle`; only
    /// against the oracle).
    ShadowEdge,
}

/// The oracle's view of one scene: visibility plus what it needs to find
/// lighting discontinuities.
pub struct Oracle<'a> {
    scene: &'a Scene3D,
    triangles: &'a [ScreenTriangle],
    pub visibility: Visibility,
    /// Pixels whose transparent layers are depth ties (`mesh::layer_ties`).
    layer_ties: Vec<bool>,
    /// The shadow rays and map views, when some light casts shadows.
    shadows: Option<(Rays, Vec<Vec<Face>>)>,
}

impl<'a> Oracle<'a> {
    pub fn new(scene: &'a Scene3D, triangles: &'a [ScreenTriangle]) -> Oracle<'a> {
        Oracle {
            scene,
            triangles,
            // Transparent triangles are layers, not visible triangles.
            visibility: visibility(
                &triangles[..transparency::split(scene, triangles)],
                scene.width,
                scene.height,
            ),
            layer_ties: layer_ties(scene, triangles),
            shadows: Effects::of(scene)
                .shadows()
                .then(|| (Rays::new(scene), all_faces(scene))),
        }
    }

    /// Whether pixel `i` lies in the band at some shadowing light's shadow
    /// edge where a map and the oracle's ray may decide differently.
    pub fn shadow_edge(&self, i: usize) -> bool {
        let Some((rays, faces)) = &self.shadows else {
            return false;
        };
        if !self.visibility.covered(i) {
            return false;
        }
        let w = self.scene.width as usize;
        let (x, y) = ((i % w) as u32, (i / w) as u32);
        let t = &self.triangles[self.visibility.winner[i] as usize];
        let wt = weights(t, x, y);
        let p: DVec3 = (0..3).map(|k| t.v[k].world * wt[k]).sum();
        faces
            .iter()
            .enumerate()
            .any(|(light, f)| !f.is_empty() && in_band(self.scene, rays, light, f, p, t.face))
    }

    /// Whether row-major pixel `i` is covered and a depth tie, or its
    /// transparent layers are.
    pub fn tie(&self, i: usize) -> bool {
        (self.visibility.covered(i) && self.visibility.tie(i)) || self.layer_ties[i]
    }

    /// The nearest lighting discontinuity of pixel `i`'s surface point(s)
    /// (see [`discontinuity_distance`]); `INFINITY` where nothing is drawn.
    pub fn lighting_distance(&self, i: usize) -> f64 {
        if !self.visibility.covered(i) {
            return f64::INFINITY;
        }
        let w = self.scene.width as usize;
        let (x, y) = ((i % w) as u32, (i / w) as u32);
        let t = &self.triangles[self.visibility.winner[i] as usize];
        surface_points(self.scene.shading, t, x, y)
            .into_iter()
            .map(|(p, n)| discontinuity_distance_relative(self.scene, p, n, t.face, t.material))
            .fold(f64::INFINITY, f64::min)
    }

    /// Why pixel `i` may differ beyond the bound, if it may at all. With
    /// `lighting` false only depth ties explain (two f32 paths).
    pub fn explain(&self, i: usize, lighting: bool) -> Option<Explanation> {
        if self.tie(i) {
            Some(Explanation::DepthTie)
        } else if lighting && self.lighting_distance(i) <= LIGHTING_MARGIN {
            Some(Explanation::Lighting)
        } else {
            None
        }
    }

    /// How far (in texels of the levels sampled) pixel `i`'s texture
    /// coordinates lie from the nearest texel edge, where nearest sampling
    /// jumps; `INFINITY` where nothing is drawn or the sampling has no
    /// jumps (no texture, bilinear).
    pub fn texel_edge_distance(&self, i: usize) -> f64 {
        if !self.visibility.covered(i) {
            return f64::INFINITY;
        }
        let w = self.scene.width as usize;
        let (x, y) = ((i % w) as u32, (i / w) as u32);
        let t = &self.triangles[self.visibility.winner[i] as usize];
        match self.scene.texture_of(t.material) {
            Some((texture, mt)) if self.scene.shading == ShadingModel::Phong => {
                texture::nearest_edge_distance(texture, mt, &texture::surface_uv(t, x, y))
            }
            _ => f64::INFINITY,
        }
    }

    /// [`Oracle::explain`], or against the oracle also a texel edge.
    pub fn explain_against_oracle(&self, i: usize) -> Option<Explanation> {
        self.explain(i, true)
            .or_else(|| (self.texel_edge_distance(i) <= TEXEL_MARGIN).then_some(Explanation::Texel))
    }
}

/// The surface points (position relative to the camera's origin, shading
/// normal) whose lighting makes pixel (x, y) of `t`: the first vertex
/// (flat), all three vertices (Gouraud) or the interpolated point (Phong),
/// as in `mesh::render`.
pub fn surface_points(
    shading: ShadingModel,
    t: &ScreenTriangle,
    x: u32,
    y: u32,
) -> Vec<(DVec3, DVec3)> {
    let vertex = |k: usize| (t.v[k].world, t.v[k].normal);
    match shading {
        ShadingModel::Flat => vec![vertex(0)],
        ShadingModel::Gouraud => (0..3).map(vertex).collect(),
        ShadingModel::Phong => {
            let w = weights(t, x, y);
            let world: DVec3 = (0..3).map(|k| t.v[k].world * w[k]).sum();
            let normal: DVec3 = (0..3).map(|k| t.v[k].normal * w[k]).sum();
            vec![(world, normal)]
        }
    }
}
