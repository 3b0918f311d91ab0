//! 3D scene files (TOML): objects, materials, lights, a camera.
//!
//! Same two-step loading as the 2D format ([`super::file`]): serde, with
//! `deny_unknown_fields`, checks the document's shape (with line, column and
//! key path); then every value is checked, meshes are generated or read
//! (OBJ/MTL and glTF files, paths relative to the scene file), transform lists
//! are composed and the camera is built. Each error is one line naming the
//! file and the field. The format is described in `docs/scene-format.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DVec2, DVec3};
use serde::Deserialize;

use super::mesh::{self, Mesh, MeshMaterial};
use super::normals::DEFAULT_CREASE_DEGREES;
use super::source::{read_text, show, target_size, toml_error, Limits, SceneError};
use super::space::{
    Animation, Culling, Light, LightKind, Material, Object, Refraction, Scene3D, ShadingModel,
    Shadow, SpecularForm, Transmission, TransparencyForm, Viewport,
};
use super::texture::{Filter, MaterialTexture, Texture};
use super::{gltf, obj};
use super::{LineAlgorithm, COORD_MARGIN};
use crate::geom::camera::{CameraSpec, LookAt, Phigs, Projection, Window};
use crate::geom::transform::{compose, Transform};
use crate::geom::GeomError;

pub(crate) mod shape;

/// Most triangles all objects together may have.
const MAX_TRIANGLES: usize = 4_000_000;
/// Most lights a scene may have: every shaded point loops over all of
/// them, and lavapipe silently cuts a shader invocation's loops after 65535
/// iterations in all, so a scene with more lights would be lit wrongly.
const MAX_LIGHTS: usize = 4096;
/// Largest specular exponent (it must stay finite in f32).
const MAX_NS: f64 = 1e30;

type V3 = [f64; 3];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    width: i64,
    height: i64,
    background: Option<Vec<i64>>,
    camera: RawCamera,
    viewport: Option<[f64; 4]>,
    shading: Option<ShadingModel>,
    specular: Option<SpecularForm>,
    culling: Option<Culling>,
    wireframe: Option<LineAlgorithm>,
    /// Render settings, read by `settings`.
    #[allow(dead_code)]
    antialias: Option<serde::de::IgnoredAny>,
    #[allow(dead_code)]
    seed: Option<serde::de::IgnoredAny>,
    ambient: Option<V3>,
    transparency_layers: Option<i64>,
    /// Ray-tracing settings (`[rays]`).
    rays: Option<RawRays>,
    #[serde(default)]
    lights: Vec<RawLight>,
    #[serde(default)]
    materials: BTreeMap<String, RawMaterial>,
    #[serde(default)]
    objects: Vec<RawObject>,
    animation: Option<RawAnimation>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRays {
    /// Most bounces of reflected and refracted rays.
    depth: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnimation {
    orbit: RawOrbit,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOrbit {
    center: V3,
    axis: Option<V3>,
    degrees_per_frame: f64,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum CameraKind {
    LookAt,
    Phigs,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum RawProjection {
    Parallel,
    Perspective,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    #[serde(rename = "type")]
    kind: CameraKind,
    projection: RawProjection,
    window: [f64; 4],
    // look-at
    eye: Option<V3>,
    center: Option<V3>,
    up: Option<V3>,
    near: Option<f64>,
    far: Option<f64>,
    // PHIGS
    vrp: Option<V3>,
    vpn: Option<V3>,
    vup: Option<V3>,
    prp: Option<V3>,
    d: Option<f64>,
    f: Option<f64>,
    b: Option<f64>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum LightType {
    Directional,
    Point,
    Spot,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    #[serde(rename = "type")]
    kind: LightType,
    intensity: V3,
    position: Option<V3>,
    direction: Option<V3>,
    attenuation: Option<V3>,
    exponent: Option<f64>,
    cutoff: Option<f64>,
    shadows: Option<bool>,
    shadow_map: Option<i64>,
    shadow_bias: Option<f64>,
    shadow_slope_bias: Option<f64>,
    pcf: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    ka: Option<V3>,
    kd: Option<V3>,
    ks: Option<V3>,
    ns: Option<f64>,
    kt: Option<f64>,
    ot: Option<V3>,
    transparency: Option<TransparencyForm>,
    /// Mirror coefficient (ray casters only).
    kr: Option<f64>,
    /// Index of refraction, with `kt` > 0 (ray casters refract).
    eta: Option<f64>,
    /// An image file (relative to the scene file) multiplying Ka and Kd.
    texture: Option<String>,
    filter: Option<Filter>,
    mipmaps: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: Option<String>,
    material: Option<String>,
    /// Exactly one of `mesh`, `shape` and `patches`.
    mesh: Option<RawMesh>,
    /// An exact primitive or CSG tree ([`shape`]), instead of `mesh`.
    shape: Option<shape::RawShape>,
    /// Bicubic patches ([`super::patches`]), tessellated at load.
    patches: Option<super::patches::RawPatches>,
    #[serde(default)]
    transforms: Vec<RawTransform>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "lowercase")]
enum MeshType {
    Sphere,
    Box,
    Torus,
    Tube,
    Helix,
    Revolution,
    Obj,
    Gltf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    #[serde(rename = "type")]
    kind: MeshType,
    radius: Option<f64>,
    segments: Option<i64>,
    rings: Option<i64>,
    sides: Option<i64>,
    size: Option<V3>,
    major: Option<f64>,
    minor: Option<f64>,
    path: Option<toml::Value>,
    closed: Option<bool>,
    profile: Option<Vec<[f64; 2]>>,
    helix_radius: Option<f64>,
    pitch: Option<f64>,
    turns: Option<f64>,
    steps: Option<i64>,
    crease: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTransform {
    translate: Option<V3>,
    scale: Option<V3>,
    about: Option<V3>,
    rotate_x: Option<f64>,
    rotate_y: Option<f64>,
    rotate_z: Option<f64>,
    rotate: Option<f64>,
    axis: Option<V3>,
    through: Option<V3>,
    reflect: Option<V3>,
}

/// Whether scene text is a 3D scene: it has a `[camera]` table.
pub fn is_3d(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("camera"))
}

/// Reads and parses the 3D scene file at `path`.
pub fn load(path: &Path, limits: &Limits) -> Result<Scene3D, SceneError> {
    let (file, text) = read_text(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, &file, &dir, limits)
}

/// Parses 3D scene text; `file` names it in errors and `dir` is where
/// relative OBJ paths start.
pub fn parse(text: &str, file: &str, dir: &Path, limits: &Limits) -> Result<Scene3D, SceneError> {
    let raw: RawScene = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
    Checker {
        file,
        dir,
        textures: Default::default(),
    }
    .scene(raw, limits)
}

struct Checker<'a> {
    file: &'a str,
    dir: &'a Path,
    /// Textures read so far, and each file's index among them (a file
    /// named by several materials is read once).
    textures: std::cell::RefCell<TextureTable>,
}

/// The textures read, and each file's index among them.
type TextureTable = (Vec<Arc<Texture>>, BTreeMap<PathBuf, u32>);

impl Checker<'_> {
    fn invalid(&self, path: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::invalid(self.file, path, message)
    }

    fn finite(&self, path: &str, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.invalid(path, format!("{} is not a finite number", show(v))))
        }
    }

    fn vec3(&self, path: &str, v: V3) -> Result<DVec3, SceneError> {
        for (i, c) in v.iter().enumerate() {
            self.finite(&format!("{path}[{i}]"), *c)?;
        }
        Ok(DVec3::from_array(v))
    }

    fn non_negative3(&self, path: &str, v: V3) -> Result<DVec3, SceneError> {
        let d = self.vec3(path, v)?;
        for (i, c) in v.iter().enumerate() {
            if *c < 0.0 {
                return Err(
                    self.invalid(format!("{path}[{i}]"), format!("{} is negative", show(*c)))
                );
            }
        }
        Ok(d)
    }

    fn unit(&self, path: &str, v: V3) -> Result<DVec3, SceneError> {
        let d = self.vec3(path, v)?;
        d.try_normalize()
            .ok_or_else(|| self.invalid(path, "a direction must not be the zero vector"))
    }

    fn need<T>(&self, path: &str, v: Option<T>, what: &str) -> Result<T, SceneError> {
        v.ok_or_else(|| self.invalid(path, format!("missing `{what}`")))
    }

    fn reject(
        &self,
        path: &str,
        present: &[(bool, &str)],
        context: &str,
    ) -> Result<(), SceneError> {
        match present.iter().find(|(p, _)| *p) {
            Some((_, key)) => Err(self.invalid(
                format!("{path}.{key}"),
                format!("does not apply to {context}"),
            )),
            None => Ok(()),
        }
    }

    fn count(
        &self,
        path: &str,
        v: Option<i64>,
        default: i64,
        lo: i64,
        hi: i64,
    ) -> Result<u32, SceneError> {
        let n = v.unwrap_or(default);
        if (lo..=hi).contains(&n) {
            Ok(n as u32)
        } else {
            Err(self.invalid(path, format!("{n} is out of range ({lo}..={hi})")))
        }
    }

    fn positive(
        &self,
        path: &str,
        v: Option<f64>,
        default: Option<f64>,
    ) -> Result<f64, SceneError> {
        let key = path.rsplit('.').next().unwrap_or(path);
        let v = match v.or(default) {
            Some(v) => v,
            None => return Err(self.invalid(path, format!("missing `{key}`"))),
        };
        let v = self.finite(path, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(path, format!("{} must be positive", show(v))))
        }
    }

    fn scene(&self, raw: RawScene, limits: &Limits) -> Result<Scene3D, SceneError> {
        let [width, height] = target_size(self.file, raw.width, raw.height, limits)?;
        let background = self.background(raw.background)?;
        let camera = self.camera(&raw.camera)?;
        let viewport = self.viewport(raw.viewport, width, height)?;
        let ambient = match raw.ambient {
            Some(a) => self.non_negative3("ambient", a)?,
            None => DVec3::splat(0.1),
        };
        if raw.lights.len() > MAX_LIGHTS {
            return Err(self.invalid(
                "lights",
                format!(
                    "at most {MAX_LIGHTS} lights, got {} (every shaded point loops over all of them)",
                    raw.lights.len()
                ),
            ));
        }
        let mut lights = Vec::new();
        for (i, l) in raw.lights.into_iter().enumerate() {
            lights.push(self.light(&format!("lights[{i}]"), l)?);
        }
        let mut materials = Vec::new();
        let mut names: BTreeMap<String, u32> = BTreeMap::new();
        for (name, m) in raw.materials {
            let path = format!("materials.{name}");
            names.insert(name, materials.len() as u32);
            materials.push(self.material(&path, &m)?);
        }
        let mut objects = Vec::new();
        let mut triangles = 0usize;
        for (i, o) in raw.objects.into_iter().enumerate() {
            let path = format!("objects[{i}]");
            let object = self.object(&path, o, &names, &mut materials, (&camera, &viewport))?;
            triangles += object.mesh.triangles.len();
            if triangles > MAX_TRIANGLES {
                return Err(self.invalid(
                    format!("{path}.mesh"),
                    format!("the scene has more than {MAX_TRIANGLES} triangles"),
                ));
            }
            objects.push(object);
        }
        let shading = raw.shading.unwrap_or(ShadingModel::Phong);
        let textured = objects.iter().any(|o: &Object| {
            o.materials
                .iter()
                .chain(std::iter::once(&o.material))
                .any(|&m| materials[m as usize].texture.is_some())
        });
        if textured && shading != ShadingModel::Phong && raw.wireframe.is_none() {
            return Err(self.invalid(
                "shading",
                "textured materials need shading = \"phong\" (flat and Gouraud light the vertices, not the texels)",
            ));
        }
        if let Some(i) = lights.iter().position(|l: &Light| l.shadow.is_some()) {
            if shading != ShadingModel::Phong || raw.wireframe.is_some() {
                return Err(self.invalid(
                    format!("lights[{i}].shadows"),
                    "shadows need shading = \"phong\" and no wireframe (flat and Gouraud light per vertex)",
                ));
            }
        }
        let animation = match raw.animation {
            Some(a) => Some(self.animation(&a.orbit)?),
            None => None,
        };
        Ok(Scene3D {
            width,
            height,
            background,
            camera,
            viewport,
            shading,
            specular: raw.specular.unwrap_or(SpecularForm::Blinn),
            culling: raw.culling.unwrap_or(Culling::Camera),
            wireframe: raw.wireframe,
            ambient,
            lights,
            materials,
            objects,
            transparency_layers: self.count(
                "transparency_layers",
                raw.transparency_layers,
                i64::from(crate::shade::transparency::DEFAULT_LAYERS),
                1,
                i64::from(crate::shade::transparency::MAX_LAYERS),
            )?,
            textures: self.textures.take().0,
            animation,
            ray_depth: self.count(
                "rays.depth",
                raw.rays.and_then(|r| r.depth),
                i64::from(crate::ray::trace::DEFAULT_DEPTH),
                0,
                i64::from(crate::ray::trace::MAX_DEPTH),
            )?,
        })
    }

    fn animation(&self, o: &RawOrbit) -> Result<Animation, SceneError> {
        let center = self.vec3("animation.orbit.center", o.center)?;
        let axis = self.unit("animation.orbit.axis", o.axis.unwrap_or([0.0, 1.0, 0.0]))?;
        let degrees_per_frame =
            self.finite("animation.orbit.degrees_per_frame", o.degrees_per_frame)?;
        Ok(Animation {
            center,
            axis,
            degrees_per_frame,
        })
    }

    /// A light's shadow keys: all but `shadows` need `shadows = true`.
    fn shadow(&self, path: &str, l: &RawLight) -> Result<Option<Shadow>, SceneError> {
        if l.shadows != Some(true) {
            self.reject(
                path,
                &[
                    (l.shadow_map.is_some(), "shadow_map"),
                    (l.shadow_bias.is_some(), "shadow_bias"),
                    (l.shadow_slope_bias.is_some(), "shadow_slope_bias"),
                    (l.pcf.is_some(), "pcf"),
                ],
                "a light without `shadows = true`",
            )?;
            return Ok(None);
        }
        let map = self.count(
            &format!("{path}.shadow_map"),
            l.shadow_map,
            i64::from(Shadow::DEFAULT_MAP),
            16,
            4096,
        )?;
        let bias = |key: &str, v: Option<f64>, default: f64| -> Result<f64, SceneError> {
            let path = format!("{path}.{key}");
            let v = self.finite(&path, v.unwrap_or(default))?;
            if (0.0..=1e6).contains(&v) {
                Ok(v)
            } else {
                Err(self.invalid(
                    path,
                    format!("{} is outside [0, 1e6] (texel footprints)", show(v)),
                ))
            }
        };
        Ok(Some(Shadow {
            map,
            bias: bias("shadow_bias", l.shadow_bias, Shadow::DEFAULT_BIAS)?,
            slope_bias: bias(
                "shadow_slope_bias",
                l.shadow_slope_bias,
                Shadow::DEFAULT_SLOPE_BIAS,
            )?,
            pcf: self.count(&format!("{path}.pcf"), l.pcf, 1, 1, 8)?,
        }))
    }

    fn background(&self, raw: Option<Vec<i64>>) -> Result<[u8; 4], SceneError> {
        let Some(v) = raw else {
            return Ok([0, 0, 0, 255]);
        };
        if !(3..=4).contains(&v.len()) {
            return Err(self.invalid(
                "background",
                format!(
                    "expected 3 or 4 components (RGB or RGBA, 0..=255), found {}",
                    v.len()
                ),
            ));
        }
        let mut c = [0, 0, 0, 255];
        for (i, x) in v.iter().enumerate() {
            c[i] = u8::try_from(*x).map_err(|_| {
                self.invalid(
                    format!("background[{i}]"),
                    format!("{x} is outside 0..=255"),
                )
            })?;
        }
        Ok(c)
    }

    fn camera(&self, c: &RawCamera) -> Result<crate::geom::camera::Camera, SceneError> {
        let [umin, vmin, umax, vmax] = c.window;
        for (i, v) in c.window.iter().enumerate() {
            self.finite(&format!("camera.window[{i}]"), *v)?;
        }
        let window = Window {
            umin,
            vmin,
            umax,
            vmax,
        };
        let projection = match c.projection {
            RawProjection::Parallel => Projection::Parallel,
            RawProjection::Perspective => Projection::Perspective,
        };
        let p = "camera";
        let spec = match c.kind {
            CameraKind::LookAt => {
                self.reject(
                    p,
                    &[
                        (c.vrp.is_some(), "vrp"),
                        (c.vpn.is_some(), "vpn"),
                        (c.vup.is_some(), "vup"),
                        (c.prp.is_some(), "prp"),
                        (c.d.is_some(), "d"),
                        (c.f.is_some(), "f"),
                        (c.b.is_some(), "b"),
                    ],
                    "a look-at camera",
                )?;
                CameraSpec::LookAt(LookAt {
                    eye: self.vec3("camera.eye", self.need(p, c.eye, "eye")?)?,
                    center: self.vec3("camera.center", self.need(p, c.center, "center")?)?,
                    up: self.vec3("camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?,
                    window,
                    near: self.finite("camera.near", self.need(p, c.near, "near")?)?,
                    far: self.finite("camera.far", self.need(p, c.far, "far")?)?,
                    projection,
                })
            }
            CameraKind::Phigs => {
                self.reject(
                    p,
                    &[
                        (c.eye.is_some(), "eye"),
                        (c.center.is_some(), "center"),
                        (c.up.is_some(), "up"),
                        (c.near.is_some(), "near"),
                        (c.far.is_some(), "far"),
                    ],
                    "a PHIGS camera",
                )?;
                CameraSpec::Phigs(Phigs {
                    vrp: self.vec3("camera.vrp", self.need(p, c.vrp, "vrp")?)?,
                    vpn: self.vec3("camera.vpn", self.need(p, c.vpn, "vpn")?)?,
                    vup: self.vec3("camera.vup", c.vup.unwrap_or([0.0, 1.0, 0.0]))?,
                    prp: self.vec3("camera.prp", self.need(p, c.prp, "prp")?)?,
                    window,
                    view_plane: self.finite("camera.d", self.need(p, c.d, "d")?)?,
                    front: self.finite("camera.f", self.need(p, c.f, "f")?)?,
                    back: self.finite("camera.b", self.need(p, c.b, "b")?)?,
                    projection,
                })
            }
        };
        spec.build().map_err(|e| {
            let message = e.to_string();
            let message = message.trim_start_matches("camera: ").to_string();
            self.invalid(camera_field(&e, c.kind), message)
        })
    }

    fn viewport(
        &self,
        raw: Option<[f64; 4]>,
        width: u32,
        height: u32,
    ) -> Result<Viewport, SceneError> {
        let Some(v) = raw else {
            return Ok(Viewport {
                x: 0.0,
                y: 0.0,
                width: f64::from(width),
                height: f64::from(height),
            });
        };
        for (i, c) in v.iter().enumerate() {
            self.finite(&format!("viewport[{i}]"), *c)?;
        }
        let [x, y, w, h] = v;
        if !(w > 0.0 && h > 0.0) {
            return Err(self.invalid(
                "viewport",
                "width and height (the 3rd and 4th numbers) must be positive",
            ));
        }
        let m = f64::from(COORD_MARGIN);
        let inside = |lo: f64, len: f64, size: u32| lo >= -m && lo + len <= f64::from(size) + m;
        if !inside(x, w, width) || !inside(y, h, height) {
            return Err(self.invalid(
                "viewport",
                format!("must lie within {COORD_MARGIN} pixels of the {width}x{height} target"),
            ));
        }
        Ok(Viewport {
            x,
            y,
            width: w,
            height: h,
        })
    }

    fn light(&self, path: &str, l: RawLight) -> Result<Light, SceneError> {
        let shadow = self.shadow(path, &l)?;
        let intensity = self.non_negative3(&format!("{path}.intensity"), l.intensity)?;
        let attenuation = |c: &Self| -> Result<[f64; 3], SceneError> {
            match l.attenuation {
                Some(a) => {
                    let v = c.non_negative3(&format!("{path}.attenuation"), a)?;
                    Ok(v.to_array())
                }
                None => Ok([1.0, 0.0, 0.0]),
            }
        };
        let kind = match l.kind {
            LightType::Directional => {
                self.reject(
                    path,
                    &[
                        (l.position.is_some(), "position"),
                        (l.attenuation.is_some(), "attenuation"),
                        (l.exponent.is_some(), "exponent"),
                        (l.cutoff.is_some(), "cutoff"),
                    ],
                    "a directional light",
                )?;
                let d = self.need(path, l.direction, "direction")?;
                LightKind::Directional {
                    direction: self.unit(&format!("{path}.direction"), d)?,
                }
            }
            LightType::Point => {
                self.reject(
                    path,
                    &[
                        (l.direction.is_some(), "direction"),
                        (l.exponent.is_some(), "exponent"),
                        (l.cutoff.is_some(), "cutoff"),
                    ],
                    "a point light",
                )?;
                let p = self.need(path, l.position, "position")?;
                LightKind::Point {
                    position: self.vec3(&format!("{path}.position"), p)?,
                }
            }
            LightType::Spot => {
                let p = self.need(path, l.position, "position")?;
                let d = self.need(path, l.direction, "direction")?;
                let exponent =
                    self.finite(&format!("{path}.exponent"), l.exponent.unwrap_or(1.0))?;
                if exponent < 0.0 {
                    return Err(self.invalid(
                        format!("{path}.exponent"),
                        format!("{} is negative", show(exponent)),
                    ));
                }
                let cutoff = self.finite(
                    &format!("{path}.cutoff"),
                    self.need(path, l.cutoff, "cutoff")?,
                )?;
                if !(cutoff > 0.0 && cutoff <= 90.0) {
                    return Err(self.invalid(
                        format!("{path}.cutoff"),
                        format!("{} degrees is outside (0, 90]", show(cutoff)),
                    ));
                }
                LightKind::Spot {
                    position: self.vec3(&format!("{path}.position"), p)?,
                    direction: self.unit(&format!("{path}.direction"), d)?,
                    exponent,
                    cutoff_degrees: cutoff,
                }
            }
        };
        let attenuation = if matches!(kind, LightKind::Directional { .. }) {
            [1.0, 0.0, 0.0]
        } else {
            attenuation(self)?
        };
        Ok(Light {
            kind,
            intensity,
            attenuation,
            shadow,
        })
    }

    fn material(&self, path: &str, m: &RawMaterial) -> Result<Material, SceneError> {
        let get = |key: &str, v: Option<V3>, default: f64| match v {
            Some(v) => self.non_negative3(&format!("{path}.{key}"), v),
            None => Ok(DVec3::splat(default)),
        };
        let texture = match &m.texture {
            Some(file) => Some(self.texture(
                &format!("{path}.texture"),
                &self.dir.join(file),
                m.filter,
                m.mipmaps,
            )?),
            None => {
                for (key, set) in [
                    ("filter", m.filter.is_some()),
                    ("mipmaps", m.mipmaps.is_some()),
                ] {
                    if set {
                        return Err(self.invalid(
                            format!("{path}.{key}"),
                            "applies only to a material with a texture",
                        ));
                    }
                }
                None
            }
        };
        let refraction = self.refraction(path, m)?;
        // A refracting material blends on the rasterizers only where it
        // names a blend form (`transparency`); without one they refuse it.
        let transmission = match (refraction, m.transparency) {
            (Some(_), None) if m.ot.is_some() => {
                return Err(self.invalid(
                    format!("{path}.ot"),
                    "only the filtered form reads `ot` (set transparency = \"filtered\")",
                ))
            }
            (Some(_), None) => None,
            _ => self.transmission(path, m)?,
        };
        if refraction.is_some() && texture.is_some() {
            return Err(self.invalid(
                format!("{path}.texture"),
                "a refracting material (eta) cannot have a texture yet",
            ));
        }
        if transmission.is_some() && texture.is_some() {
            // The layer passes light transparent fragments without sampling.
            return Err(self.invalid(
                format!("{path}.texture"),
                "a transparent material (kt > 0) cannot have a texture yet",
            ));
        }
        Ok(Material {
            ka: get("ka", m.ka, 0.2)?,
            kd: get("kd", m.kd, 0.8)?,
            ks: get("ks", m.ks, 0.0)?,
            ns: self.ns(&format!("{path}.ns"), m.ns.unwrap_or(1.0))?,
            transmission,
            texture,
            kr: self.kr(path, m.kr)?,
            refraction,
        })
    }

    /// `kr`: in [0, 1], 0 (no mirror) by default.
    fn kr(&self, path: &str, kr: Option<f64>) -> Result<f64, SceneError> {
        let key = format!("{path}.kr");
        let kr = self.finite(&key, kr.unwrap_or(0.0))?;
        if (0.0..=1.0).contains(&kr) {
            Ok(kr)
        } else {
            Err(self.invalid(key, format!("{} is outside 0..=1", show(kr))))
        }
    }

    /// `eta`: positive and finite, and only with `kt` > 0 (what the
    /// refracted ray is weighted by).
    fn refraction(&self, path: &str, m: &RawMaterial) -> Result<Option<Refraction>, SceneError> {
        let Some(eta) = m.eta else {
            return Ok(None);
        };
        let key = format!("{path}.eta");
        let eta = self.positive(&key, Some(eta), None)?;
        let kt = match m.kt {
            Some(kt) => self.finite(&format!("{path}.kt"), kt)?,
            None => {
                return Err(self.invalid(key, "needs `kt` > 0, the weight of the refracted ray"))
            }
        };
        if !(kt > 0.0 && kt <= 1.0) {
            return Err(self.invalid(
                format!("{path}.kt"),
                format!("{} must be in (0, 1] with `eta`", show(kt)),
            ));
        }
        Ok(Some(Refraction { kt, eta }))
    }

    /// Reads (once per file) the texture at `file` for the field `path`;
    /// bilinear without mipmaps unless the material says otherwise.
    fn texture(
        &self,
        path: &str,
        file: &Path,
        filter: Option<Filter>,
        mipmaps: Option<bool>,
    ) -> Result<MaterialTexture, SceneError> {
        let mut table = self.textures.borrow_mut();
        let index = match table.1.get(file) {
            Some(&i) => i,
            None => {
                let t = Texture::load(file)
                    .map_err(|e| self.invalid(path, format!("{}: {e}", file.display())))?;
                let i = table.0.len() as u32;
                table.0.push(Arc::new(t));
                table.1.insert(file.to_path_buf(), i);
                i
            }
        };
        Ok(MaterialTexture {
            texture: index,
            filter: filter.unwrap_or(Filter::Bilinear),
            mipmaps: mipmaps.unwrap_or(false),
        })
    }

    /// `kt`, `ot` and `transparency`: Kt in [0, 1] (0 is opaque), Ot in
    /// [0, 1] per channel and only with the filtered form (which it tints).
    fn transmission(
        &self,
        path: &str,
        m: &RawMaterial,
    ) -> Result<Option<Transmission>, SceneError> {
        let Some(kt) = m.kt else {
            return match (m.transparency, m.ot) {
                (Some(_), _) => Err(self.invalid(
                    format!("{path}.transparency"),
                    "needs `kt`, the transmission coefficient",
                )),
                (None, Some(_)) => Err(self.invalid(
                    format!("{path}.ot"),
                    "needs `kt` and transparency = \"filtered\"",
                )),
                (None, None) => Ok(None),
            };
        };
        let kt = self.finite(&format!("{path}.kt"), kt)?;
        if !(0.0..=1.0).contains(&kt) {
            return Err(self.invalid(
                format!("{path}.kt"),
                format!("{} is outside 0..=1", show(kt)),
            ));
        }
        let form = m.transparency.unwrap_or(TransparencyForm::Interpolated);
        let ot = match m.ot {
            Some(_) if form != TransparencyForm::Filtered => {
                return Err(self.invalid(
                    format!("{path}.ot"),
                    "only the filtered form reads `ot` (set transparency = \"filtered\")",
                ))
            }
            Some(v) => {
                let ot = self.non_negative3(&format!("{path}.ot"), v)?;
                if let Some(i) = v.iter().position(|c| *c > 1.0) {
                    return Err(self.invalid(
                        format!("{path}.ot[{i}]"),
                        format!("{} is above 1", show(v[i])),
                    ));
                }
                ot
            }
            None => DVec3::ONE,
        };
        Ok((kt > 0.0).then_some(Transmission { form, kt, ot }))
    }

    fn ns(&self, path: &str, ns: f64) -> Result<f64, SceneError> {
        let ns = self.finite(path, ns)?;
        if (0.0..=MAX_NS).contains(&ns) {
            Ok(ns)
        } else {
            Err(self.invalid(
                path,
                format!("{} is outside 0..={}", show(ns), show(MAX_NS)),
            ))
        }
    }

    fn object(
        &self,
        path: &str,
        o: RawObject,
        names: &BTreeMap<String, u32>,
        materials: &mut Vec<Material>,
        view: (&crate::geom::camera::Camera, &Viewport),
    ) -> Result<Object, SceneError> {
        let mut list = Vec::new();
        for (i, t) in o.transforms.iter().enumerate() {
            list.push(self.transform(&format!("{path}.transforms[{i}]"), t)?);
        }
        let transform: DMat4 = compose(&list)
            .map_err(|e| self.invalid(format!("{path}.transforms"), e.to_string()))?;
        if !transform.is_finite() || transform.determinant() == 0.0 {
            return Err(self.invalid(
                format!("{path}.transforms"),
                "the composed transform is singular (a zero scale?)",
            ));
        }
        if o.patches.is_some() && (o.mesh.is_some() || o.shape.is_some()) {
            let other = if o.mesh.is_some() { "mesh" } else { "shape" };
            return Err(self.invalid(
                format!("{path}.patches"),
                format!("give `{other}` or `patches`, not both"),
            ));
        }
        let (mesh, obj_materials, exact) = match (&o.mesh, &o.shape, &o.patches) {
            (None, None, Some(p)) => {
                let mesh = super::patches::mesh(
                    self.file,
                    self.dir,
                    &format!("{path}.patches"),
                    p,
                    &transform,
                    view.0,
                    view.1,
                )?;
                (mesh, Vec::new(), None)
            }
            (Some(m), None, _) => {
                let (mesh, materials) = self.mesh(&format!("{path}.mesh"), m)?;
                (mesh, materials, None)
            }
            (None, Some(s), _) => {
                let (mesh, exact) = self.shape(&format!("{path}.shape"), s)?;
                (mesh, Vec::new(), Some(exact))
            }
            (Some(_), Some(_), _) => {
                return Err(self.invalid(
                    format!("{path}.shape"),
                    "give either `mesh` (triangles) or `shape` (an exact solid), not both",
                ))
            }
            (None, None, None) => {
                return Err(self.invalid(path, "missing `mesh`, `shape` or `patches`"))
            }
        };
        let named = match &o.material {
            Some(name) => Some(*names.get(name).ok_or_else(|| {
                self.invalid(
                    format!("{path}.material"),
                    format!("no material named `{name}` in [materials]"),
                )
            })?),
            None => None,
        };
        // Faces without a material (and objects naming none) get a default.
        let default = |materials: &mut Vec<Material>| {
            materials.push(Material {
                ka: DVec3::splat(0.2),
                kd: DVec3::splat(0.8),
                ks: DVec3::ZERO,
                ns: 1.0,
                transmission: None,
                texture: None,
                kr: 0.0,
                refraction: None,
            });
            materials.len() as u32 - 1
        };
        let mut map = Vec::new();
        let material = match named {
            Some(m) => m,
            None => {
                for m in &obj_materials {
                    let mp = format!("{path}.mesh (material `{}`)", m.name);
                    let ns = self.ns(&format!("{mp}.Ns"), m.ns.unwrap_or(1.0))?;
                    let chk = |key: &str, v: Option<DVec3>, d: f64| -> Result<DVec3, SceneError> {
                        let v = v.unwrap_or(DVec3::splat(d));
                        self.non_negative3(&format!("{mp}.{key}"), v.to_array())
                    };
                    let texture = match &m.texture {
                        Some(file) => Some(self.texture(
                            &format!("{mp}.map_Kd"),
                            Path::new(file),
                            None,
                            None,
                        )?),
                        None => None,
                    };
                    let material = Material {
                        ka: chk("Ka", m.ka, 0.2)?,
                        kd: chk("Kd", m.kd, 0.8)?,
                        ks: chk("Ks", m.ks, 0.0)?,
                        ns,
                        transmission: None,
                        texture,
                        kr: 0.0,
                        refraction: None,
                    };
                    materials.push(material);
                    map.push(materials.len() as u32 - 1);
                }
                default(materials)
            }
        };
        Ok(Object {
            name: o.name.unwrap_or_else(|| path.to_string()),
            mesh,
            transform,
            materials: map,
            material,
            exact,
        })
    }

    fn transform(&self, path: &str, t: &RawTransform) -> Result<Transform, SceneError> {
        let ops = [
            (t.translate.is_some(), "translate"),
            (t.scale.is_some(), "scale"),
            (t.rotate_x.is_some(), "rotate_x"),
            (t.rotate_y.is_some(), "rotate_y"),
            (t.rotate_z.is_some(), "rotate_z"),
            (t.rotate.is_some(), "rotate"),
            (t.reflect.is_some(), "reflect"),
        ];
        let present: Vec<&str> = ops.iter().filter(|(p, _)| *p).map(|(_, n)| *n).collect();
        if present.len() != 1 {
            return Err(self.invalid(
                path,
                "give exactly one of translate, scale, rotate_x, rotate_y, rotate_z, rotate, reflect",
            ));
        }
        let op = present[0];
        let v = |key: &str, x: V3| self.vec3(&format!("{path}.{key}"), x);
        let through = |c: &Self| -> Result<DVec3, SceneError> {
            match t.through {
                Some(p) => c.vec3(&format!("{path}.through"), p),
                None => Ok(DVec3::ZERO),
            }
        };
        let only = |allowed: &[&str]| {
            for (set, key) in [
                (t.about.is_some(), "about"),
                (t.axis.is_some(), "axis"),
                (t.through.is_some(), "through"),
            ] {
                if set && !allowed.contains(&key) {
                    return Err(
                        self.invalid(format!("{path}.{key}"), format!("does not apply to `{op}`"))
                    );
                }
            }
            Ok(())
        };
        let deg = |key: &str, x: f64| self.finite(&format!("{path}.{key}"), x);
        Ok(match op {
            "translate" => {
                only(&[])?;
                Transform::Translate(v("translate", t.translate.unwrap_or_default())?)
            }
            "scale" => {
                only(&["about"])?;
                Transform::Scale {
                    factors: v("scale", t.scale.unwrap_or_default())?,
                    about: v("about", t.about.unwrap_or_default())?,
                }
            }
            "rotate_x" => {
                only(&[])?;
                Transform::RotateX(deg("rotate_x", t.rotate_x.unwrap_or_default())?)
            }
            "rotate_y" => {
                only(&[])?;
                Transform::RotateY(deg("rotate_y", t.rotate_y.unwrap_or_default())?)
            }
            "rotate_z" => {
                only(&[])?;
                Transform::RotateZ(deg("rotate_z", t.rotate_z.unwrap_or_default())?)
            }
            "rotate" => {
                only(&["axis", "through"])?;
                let axis = self.need(path, t.axis, "axis")?;
                let axis = v("axis", axis)?;
                if axis.length() == 0.0 {
                    return Err(self.invalid(
                        format!("{path}.axis"),
                        "the axis must not be the zero vector",
                    ));
                }
                Transform::Rotate {
                    axis,
                    through: through(self)?,
                    degrees: deg("rotate", t.rotate.unwrap_or_default())?,
                }
            }
            _ => {
                only(&["through"])?;
                let normal = v("reflect", t.reflect.unwrap_or_default())?;
                if normal.length() == 0.0 {
                    return Err(self.invalid(
                        format!("{path}.reflect"),
                        "the plane normal must not be the zero vector",
                    ));
                }
                Transform::Reflect {
                    normal,
                    through: through(self)?,
                }
            }
        })
    }

    fn mesh(&self, path: &str, m: &RawMesh) -> Result<(Mesh, Vec<MeshMaterial>), SceneError> {
        use MeshType::*;
        let kind = m.kind;
        let name = format!("a {} mesh", format!("{kind:?}").to_lowercase());
        let keys: [(bool, &str, &[MeshType]); 15] = [
            (m.radius.is_some(), "radius", &[Sphere, Tube, Helix]),
            (
                m.segments.is_some(),
                "segments",
                &[Sphere, Torus, Revolution],
            ),
            (m.rings.is_some(), "rings", &[Sphere]),
            (m.sides.is_some(), "sides", &[Torus, Tube, Helix]),
            (m.size.is_some(), "size", &[Box]),
            (m.major.is_some(), "major", &[Torus]),
            (m.minor.is_some(), "minor", &[Torus]),
            (m.path.is_some(), "path", &[Tube, Obj, Gltf]),
            (m.closed.is_some(), "closed", &[Tube]),
            (m.profile.is_some(), "profile", &[Revolution]),
            (m.helix_radius.is_some(), "helix_radius", &[Helix]),
            (m.pitch.is_some(), "pitch", &[Helix]),
            (m.turns.is_some(), "turns", &[Helix]),
            (m.steps.is_some(), "steps", &[Helix]),
            (m.crease.is_some(), "crease", &[Obj, Gltf]),
        ];
        for (set, key, kinds) in keys {
            if set && !kinds.contains(&kind) {
                return Err(
                    self.invalid(format!("{path}.{key}"), format!("does not apply to {name}"))
                );
            }
        }
        let p = |key: &str| format!("{path}.{key}");
        // Refuse absurd resolutions before generating anything.
        let n = |v: Option<i64>, d: i64| v.unwrap_or(d).clamp(0, 1 << 20) as f64;
        let estimate = match kind {
            Sphere => 2.0 * n(m.segments, 32) * n(m.rings, 16),
            Torus => 2.0 * n(m.segments, 48) * n(m.sides, 16),
            Helix => {
                let turns = m.turns.unwrap_or(3.0).abs().min(1e9);
                2.0 * n(m.steps, 32) * turns * n(m.sides, 12)
            }
            Revolution => 2.0 * n(m.segments, 32) * m.profile.as_ref().map_or(0, Vec::len) as f64,
            _ => 0.0,
        };
        if estimate > MAX_TRIANGLES as f64 {
            return Err(self.invalid(
                path,
                format!(
                    "this resolution makes about {estimate:.0} triangles (at most {MAX_TRIANGLES})"
                ),
            ));
        }
        let err = |e: mesh::MeshError| self.invalid(path, e.to_string());
        let generated = |r: Result<Mesh, mesh::MeshError>| r.map(|m| (m, Vec::new())).map_err(err);
        match kind {
            Sphere => generated(mesh::sphere(
                self.positive(&p("radius"), m.radius, Some(1.0))?,
                self.count(&p("segments"), m.segments, 32, 3, 4096)?,
                self.count(&p("rings"), m.rings, 16, 2, 4096)?,
            )),
            Box => {
                let size = self.vec3(&p("size"), m.size.unwrap_or([1.0; 3]))?;
                if size.min_element() <= 0.0 {
                    return Err(self.invalid(p("size"), "every side must be positive"));
                }
                generated(mesh::cuboid(size))
            }
            Torus => generated(mesh::torus(
                self.positive(&p("major"), m.major, Some(1.0))?,
                self.positive(&p("minor"), m.minor, Some(0.25))?,
                self.count(&p("segments"), m.segments, 48, 3, 4096)?,
                self.count(&p("sides"), m.sides, 16, 3, 4096)?,
            )),
            Tube => {
                let raw: Vec<V3> = match &m.path {
                    Some(v) => v.clone().try_into().map_err(|_| {
                        self.invalid(p("path"), "expected a list of [x, y, z] points")
                    })?,
                    None => return Err(self.invalid(path, "missing `path`")),
                };
                let mut pts = Vec::new();
                for (i, q) in raw.iter().enumerate() {
                    pts.push(self.vec3(&format!("{path}.path[{i}]"), *q)?);
                }
                generated(mesh::sweep(
                    &pts,
                    m.closed.unwrap_or(false),
                    self.positive(&p("radius"), m.radius, Some(0.1))?,
                    self.count(&p("sides"), m.sides, 12, 3, 4096)?,
                ))
            }
            Helix => generated(mesh::helix(
                self.positive(&p("helix_radius"), m.helix_radius, Some(1.0))?,
                self.positive(&p("pitch"), m.pitch, Some(0.5))?,
                self.positive(&p("turns"), m.turns, Some(3.0))?,
                self.count(&p("steps"), m.steps, 32, 3, 4096)?,
                self.positive(&p("radius"), m.radius, Some(0.1))?,
                self.count(&p("sides"), m.sides, 12, 3, 4096)?,
            )),
            Revolution => {
                let raw = self.need(path, m.profile.clone(), "profile")?;
                let mut pts = Vec::new();
                for (i, q) in raw.iter().enumerate() {
                    for (k, c) in q.iter().enumerate() {
                        self.finite(&format!("{path}.profile[{i}][{k}]"), *c)?;
                    }
                    pts.push(DVec2::from_array(*q));
                }
                generated(mesh::revolution(
                    &pts,
                    self.count(&p("segments"), m.segments, 32, 3, 4096)?,
                ))
            }
            Obj | Gltf => {
                let rel = match &m.path {
                    Some(toml::Value::String(s)) => PathBuf::from(s),
                    Some(_) => return Err(self.invalid(p("path"), "expected a file name")),
                    None => return Err(self.invalid(path, "missing `path`")),
                };
                let full = if rel.is_absolute() {
                    rel
                } else {
                    self.dir.join(rel)
                };
                let crease =
                    self.finite(&p("crease"), m.crease.unwrap_or(DEFAULT_CREASE_DEGREES))?;
                if !(0.0..=180.0).contains(&crease) {
                    return Err(self.invalid(
                        p("crease"),
                        format!("{} degrees is outside 0..=180", show(crease)),
                    ));
                }
                if kind == Obj {
                    obj::load_obj(&full, crease).map_err(err)
                } else {
                    gltf::load_gltf(&full, crease).map_err(err)
                }
            }
        }
    }
}

/// The key a camera error is about, for the message's path.
fn camera_field(e: &GeomError, kind: CameraKind) -> &'static str {
    let look_at = kind == CameraKind::LookAt;
    match e {
        GeomError::VupParallelToVpn if look_at => "camera.up",
        GeomError::VupParallelToVpn => "camera.vup",
        GeomError::EyeAtCenter => "camera.center",
        GeomError::NearNotPositive(_) => "camera.near",
        GeomError::NotIncreasing { lower, .. } => match *lower {
            "umin" | "vmin" => "camera.window",
            "near" => "camera.far",
            _ => "camera.b",
        },
        GeomError::ViewPlaneNotInFrontOfPrp { .. } | GeomError::DopParallelToViewPlane => {
            "camera.prp"
        }
        GeomError::FrontPlaneBehindCop { .. } => "camera.f",
        GeomError::ZeroVector { quantity, .. } if quantity.contains("window") => "camera.window",
        _ => "camera",
    }
}

/// The scene a bare `trazo render` draws (generated meshes only, so it
/// needs no files).
pub const DEFAULT_SCENE: &str = include_str!("../../assets/default.toml");

/// The built-in default 3D scene, checked against `limits`.
pub fn default_scene(limits: &Limits) -> Result<Scene3D, SceneError> {
    parse(DEFAULT_SCENE, "default.toml", Path::new("assets"), limits)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: Limits = Limits {
        max_dimension: 4096,
    };

    #[test]
    fn the_default_scene_loads() {
        let s = default_scene(&LIMITS).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((s.width, s.height), (320, 240));
        assert_eq!(s.objects.len(), 4);
        assert_eq!(s.lights.len(), 3);
    }

    /// Random mutations of the default scene never panic, and every error
    /// is one line naming the file.
    #[test]
    fn no_panics_on_garbage() {
        for text in super::super::source::garbled(DEFAULT_SCENE, 11, 1500) {
            if let Err(e) = parse(&text, "fuzz.toml", Path::new("."), &LIMITS) {
                let m = e.to_string();
                assert!(!m.contains('\n') && m.starts_with("fuzz.toml: "), "{m}");
            }
        }
    }

    #[test]
    fn crease_is_checked_and_only_for_mesh_files() {
        let camera = "[camera]\ntype = \"look-at\"\nprojection = \"perspective\"\neye = [0.0, 0.0, 5.0]\n\
                      center = [0.0, 0.0, 0.0]\nwindow = [-1.0, -1.0, 1.0, 1.0]\nnear = 2.0\nfar = 10.0\n";
        let error = |mesh: &str| {
            let text = format!("width = 8\nheight = 8\n{camera}[[objects]]\nmesh = {mesh}\n");
            match parse(&text, "t.toml", Path::new("assets"), &LIMITS) {
                Ok(_) => panic!("{mesh}: expected an error"),
                Err(e) => e.to_string(),
            }
        };
        assert_eq!(
            error(r#"{ type = "obj", path = "house.obj", crease = 200.0 }"#),
            "t.toml: objects[0].mesh.crease: 200 degrees is outside 0..=180"
        );
        assert_eq!(
            error(r#"{ type = "gltf", path = "cubes.gltf", crease = -1.0 }"#),
            "t.toml: objects[0].mesh.crease: -1 degrees is outside 0..=180"
        );
        assert_eq!(
            error(r#"{ type = "sphere", crease = 30.0 }"#),
            "t.toml: objects[0].mesh.crease: does not apply to a sphere mesh"
        );
        let text = format!(
            "width = 8\nheight = 8\n{camera}[[objects]]\nmesh = {{ type = \"obj\", path = \"house.obj\", crease = 180 }}\n"
        );
        let s = parse(&text, "t.toml", Path::new("assets"), &LIMITS).unwrap();
        // Every edge of the house is below 180°: one normal per position.
        let house = &s.objects[0].mesh;
        assert_eq!(house.normals.len(), 10);
    }
}
