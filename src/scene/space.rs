//! 3D scenes: objects, materials, lights and a camera, already validated.
//!
//! A `Scene3D` is what the geometry stage reads. The loader
//! ([`super::file3d`]) builds meshes, composes each object's transform list
//! into one matrix and builds the camera, so everything here is finite and
//! consistent; nothing downstream re-checks it.

use glam::{DMat4, DVec3};

use super::mesh::Mesh;
use super::texture::{MaterialTexture, Texture};
use super::LineAlgorithm;
use crate::geom::camera::Camera;
use crate::ray::csg::Csg;

/// How surfaces are shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadingModel {
    /// One intensity per polygon, lit at its centroid with its face normal.
    Flat,
    /// Intensities lit at the vertices and interpolated.
    Gouraud,
    /// Normals interpolated, renormalised and lit per pixel.
    Phong,
}

/// The specular term's form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpecularForm {
    /// Blinn's halfway vector: (N.H)^ns.
    Blinn,
    /// Phong's reflection vector: (R.V)^ns.
    Phong,
}

/// Which back-face test the geometry stage applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Culling {
    /// Draw both sides.
    None,
    /// N.V in world space before clipping (N from the triangle's winding,
    /// V toward the viewer).
    Camera,
    /// The sign of the projected (framebuffer) area after clipping.
    Screen,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub ka: DVec3,
    pub kd: DVec3,
    pub ks: DVec3,
    pub ns: f64,
    /// None: opaque (also for `kt = 0`).
    pub transmission: Option<Transmission>,
    /// Multiplies Ka and Kd per pixel (Phong shading only).
    pub texture: Option<MaterialTexture>,
    /// Kr, the mirror coefficient in [0, 1] (`kr`): ray casters add Kr times
    /// the light along the reflected ray; the rasterizers refuse Kr > 0.
    pub kr: f64,
    /// Refraction (`eta` with `kt` > 0): ray casters bend the transmitted
    /// ray by Snell's law instead of blending what lies behind.
    pub refraction: Option<Refraction>,
}

/// A refracting material: Kt in (0, 1] weights the transmitted ray, `eta`
/// (> 0) is the index of refraction of the medium inside the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refraction {
    pub kt: f64,
    pub eta: f64,
}

/// How a transparent surface lets through I2, what lies behind it
/// (`crate::shade::transparency`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransparencyForm {
    /// I = (1 - Kt) I1 + Kt I2.
    Interpolated,
    /// I = I1 + Kt Ot I2.
    Filtered,
}

/// A transparent material's transmission: Kt in (0, 1], Ot per channel in
/// [0, 1] (only read by the filtered form).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transmission {
    pub form: TransparencyForm,
    pub kt: f64,
    pub ot: DVec3,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// `direction` is the unit direction the light travels.
    Directional {
        direction: DVec3,
    },
    Point {
        position: DVec3,
    },
    /// Warn's model: intensity (-L.F)^exponent inside `cutoff_degrees` of
    /// the unit axis `direction` F.
    Spot {
        position: DVec3,
        direction: DVec3,
        exponent: f64,
        cutoff_degrees: f64,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub intensity: DVec3,
    /// a0, a1, a2 of f(d) = min(1, 1 / (a0 + a1 d + a2 d^2)).
    pub attenuation: [f64; 3],
    /// Shadow mapping for this light (`shadows = true`), or none.
    pub shadow: Option<Shadow>,
}

/// A light's shadow map settings (`docs/shadows.md`): the bias is in units
/// of the map's texel footprint at the shaded point, so the defaults fit
/// any scene scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shadow {
    /// Texels per side of the map (of each cube face for point lights).
    pub map: u32,
    /// Constant bias, in texel footprints.
    pub bias: f64,
    /// Slope-scaled bias: times tan of the angle between the face normal
    /// and the light, in texel footprints.
    pub slope_bias: f64,
    /// Percentage-closer filtering over K x K texels; 1 is a hard shadow.
    pub pcf: u32,
}

impl Shadow {
    pub const DEFAULT_MAP: u32 = 512;
    pub const DEFAULT_BIAS: f64 = 0.2;
    pub const DEFAULT_SLOPE_BIAS: f64 = 1.0;
}

impl Default for Shadow {
    fn default() -> Shadow {
        Shadow {
            map: Shadow::DEFAULT_MAP,
            bias: Shadow::DEFAULT_BIAS,
            slope_bias: Shadow::DEFAULT_SLOPE_BIAS,
            pcf: 1,
        }
    }
}

/// A camera animation (`[animation] orbit = { ... }`): frame k sees the
/// scene with the camera turned by k * `degrees_per_frame` about the axis
/// through `center` along `axis` (`trazo render --frames N`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Animation {
    pub center: DVec3,
    /// Unit axis.
    pub axis: DVec3,
    pub degrees_per_frame: f64,
}

impl Light {
    /// Whether f(d) differs from 1 anywhere (directional lights never
    /// attenuate).
    pub fn attenuates(&self) -> bool {
        !matches!(self.kind, LightKind::Directional { .. }) && self.attenuation != [1.0, 0.0, 0.0]
    }
}

/// One mesh placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub name: String,
    pub mesh: Mesh,
    /// Object to world: the composed transform list.
    pub transform: DMat4,
    /// Scene material of each mesh material index; indices past the end use
    /// `material`.
    pub materials: Vec<u32>,
    pub material: u32,
    /// The exact solid this object's mesh approximates (a `shape` in the
    /// scene file), for the ray casters; None for plain meshes.
    pub exact: Option<Exact>,
}

/// An object's exact form: a CSG tree in object space (a single primitive
/// is a one-leaf tree) and how its rasterized mesh was made from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Exact {
    pub solid: Csg,
    pub tessellation: Tessellation,
    /// Segments around each leaf's mesh where a path draws the leaves
    /// themselves (z-buffer CSG, `raster::zcsg`): the tree's `segments`
    /// (default 48), or a single primitive's own.
    pub leaf_segments: u32,
}

/// How an exact solid became the triangles the rasterizers draw: the one
/// accuracy knob between the exact and the rasterized image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tessellation {
    /// A single primitive's mesh generator at this many segments around
    /// (a plane: one square of side 2 × `extent`).
    Segments(u32),
    /// A CSG tree's voxel grid at this many voxels along its longest side,
    /// drawn as the grid's boundary faces ([`crate::ray::voxel::Voxels::surface`]).
    Voxels(u32),
}

impl Object {
    pub fn material_of(&self, mesh_material: u32) -> u32 {
        self.materials
            .get(mesh_material as usize)
            .copied()
            .unwrap_or(self.material)
    }
}

/// Where the window lands in the target, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    pub x: f64,
    pub y: f64,
    pub width: f64,
    pub height: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene3D {
    pub width: u32,
    pub height: u32,
    /// RGBA8; alpha 0 makes the background transparent.
    pub background: [u8; 4],
    pub camera: Camera,
    pub viewport: Viewport,
    pub shading: ShadingModel,
    pub specular: SpecularForm,
    pub culling: Culling,
    /// Draw edges with this line algorithm instead of filled faces.
    pub wireframe: Option<LineAlgorithm>,
    pub ambient: DVec3,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    /// The camera animation `--frames` plays, if the scene declares one.
    pub animation: Option<Animation>,
    /// Most transparent layers resolved per pixel (`transparency_layers`);
    /// farther ones are counted, not drawn.
    pub transparency_layers: u32,
    /// The images materials' `texture` indexes (shared, so copies of a
    /// scene are cheap).
    pub textures: Vec<std::sync::Arc<Texture>>,
    /// Most bounces a ray caster follows (`[rays] depth`): 0 casts primary
    /// rays only; reflected and refracted rays stop at this depth.
    pub ray_depth: u32,
}

impl Scene3D {
    /// The texture of material `m`, if it has one.
    pub fn texture_of(&self, m: u32) -> Option<(&Texture, MaterialTexture)> {
        let t = self.materials[m as usize].texture?;
        Some((&self.textures[t.texture as usize], t))
    }
}
