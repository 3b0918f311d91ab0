//! Lighting: which effects a scene needs, and the data the shaders read.
//!
//! The lighting model itself is GLSL (`shaders/include/lighting.glsl`),
//! shared by both raster paths; here the host decides which parts of it a
//! scene calls for ([`Effects`]) so only those are compiled, and packs the
//! lights and materials ([`pack`]).

pub mod model;
pub mod pack;
pub mod texture;
pub mod transparency;

use crate::constants::{
    SHADING_FLAT, SHADING_GOURAUD, SHADING_PHONG, SPECULAR_BLINN, SPECULAR_PHONG,
};
use crate::scene::space::{LightKind, Scene3D, ShadingModel, SpecularForm, TransparencyForm};

/// The effects one shader variant holds. Two scenes with equal `Effects`
/// share every compiled shader and pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Effects {
    pub model: ShadingModel,
    pub specular_form: SpecularForm,
    pub directional: bool,
    pub point: bool,
    pub spot: bool,
    /// Some material in use has Ks > 0.
    pub specular: bool,
    /// Some point or spot light has a0 != 1 or a1, a2 != 0.
    pub attenuation: bool,
    /// Some material in use has a texture (Phong shading only: flat and
    /// Gouraud scenes cannot have one).
    pub textures: bool,
    /// Some light of that kind casts shadows (Phong shading only: see
    /// `shadow`); each compiles its shadow-map lookup.
    pub shadow_directional: bool,
    pub shadow_point: bool,
    pub shadow_spot: bool,
    /// false: the all-effects variant, which ignores the flags above.
    pub specialised: bool,
    /// Some material in use is transparent, interpolated / filtered: the
    /// layer passes run (see `transparency`). These pick passes, not
    /// shader code, so the all-effects variant keeps them as they are.
    pub interpolated: bool,
    pub filtered: bool,
    /// Some material in use has Kr > 0 / refracts (`eta`): ray casters
    /// cast reflected / refracted rays (passes, like the layer flags).
    pub reflection: bool,
    pub refraction: bool,
}

/// The materials some object can draw with (unused `[materials]` entries
/// do not ask for effects).
fn used_materials(scene: &Scene3D) -> impl Iterator<Item = u32> + '_ {
    scene.objects.iter().flat_map(|o| {
        o.materials
            .iter()
            .copied()
            .chain(std::iter::once(o.material))
    })
}

fn form_in_use(scene: &Scene3D, form: TransparencyForm) -> bool {
    used_materials(scene).any(|m| {
        scene.materials[m as usize]
            .transmission
            .is_some_and(|t| t.form == form)
    })
}

/// Whether some light of a kind `f` accepts casts shadows, in a scene whose
/// shading lights per pixel (flat and Gouraud light per vertex, where a
/// shadow map cannot be looked up per pixel; the loader refuses them).
fn shadows(scene: &Scene3D, f: fn(&LightKind) -> bool) -> bool {
    scene.shading == ShadingModel::Phong
        && scene.wireframe.is_none()
        && scene
            .lights
            .iter()
            .any(|l| l.shadow.is_some() && f(&l.kind))
}

impl Effects {
    /// Exactly what `scene` calls for.
    pub fn of(scene: &Scene3D) -> Effects {
        let has = |f: fn(&LightKind) -> bool| scene.lights.iter().any(|l| f(&l.kind));
        Effects {
            model: scene.shading,
            specular_form: scene.specular,
            directional: has(|k| matches!(k, LightKind::Directional { .. })),
            point: has(|k| matches!(k, LightKind::Point { .. })),
            spot: has(|k| matches!(k, LightKind::Spot { .. })),
            specular: used_materials(scene)
                .any(|m| scene.materials[m as usize].ks.max_element() > 0.0),
            attenuation: scene.lights.iter().any(|l| l.attenuates()),
            textures: scene.shading == ShadingModel::Phong
                && used_materials(scene).any(|m| scene.materials[m as usize].texture.is_some()),
            shadow_directional: shadows(scene, |k| matches!(k, LightKind::Directional { .. })),
            shadow_point: shadows(scene, |k| matches!(k, LightKind::Point { .. })),
            shadow_spot: shadows(scene, |k| matches!(k, LightKind::Spot { .. })),
            specialised: true,
            interpolated: form_in_use(scene, TransparencyForm::Interpolated),
            filtered: form_in_use(scene, TransparencyForm::Filtered),
            reflection: used_materials(scene).any(|m| scene.materials[m as usize].kr > 0.0),
            refraction: used_materials(scene)
                .any(|m| scene.materials[m as usize].refraction.is_some()),
        }
    }

    /// Whether the layer passes run.
    pub fn transparency(&self) -> bool {
        self.interpolated || self.filtered
    }

    /// Whether any light casts shadows in this variant.
    pub fn shadows(&self) -> bool {
        self.shadow_directional || self.shadow_point || self.shadow_spot
    }

    /// Every effect compiled in, for the same shading model and specular form.
    pub fn all(self) -> Effects {
        Effects {
            directional: true,
            point: true,
            spot: true,
            specular: true,
            attenuation: true,
            textures: true,
            shadow_directional: true,
            shadow_point: true,
            shadow_spot: true,
            specialised: false,
            ..self
        }
    }

    /// Whether this variant's shading passes sample textures, and so bind
    /// the texture buffers (`texture.glsl`): a Phong variant that has
    /// them, or the all-effects one.
    pub fn samples_textures(&self) -> bool {
        self.model == ShadingModel::Phong && (self.textures || !self.specialised)
    }

    /// The shaderc `#define`s of this variant.
    pub fn defines(&self) -> Vec<(&'static str, Option<String>)> {
        let model = match self.model {
            ShadingModel::Flat => SHADING_FLAT,
            ShadingModel::Gouraud => SHADING_GOURAUD,
            ShadingModel::Phong => SHADING_PHONG,
        };
        let form = match self.specular_form {
            SpecularForm::Blinn => SPECULAR_BLINN,
            SpecularForm::Phong => SPECULAR_PHONG,
        };
        let mut d = vec![
            ("SHADING_MODEL", Some(model.to_string())),
            ("SPECULAR_FORM", Some(form.to_string())),
        ];
        if self.specialised {
            d.push(("TRAZO_VARIANT", None));
            for (on, name) in [
                (self.directional, "EFFECT_DIRECTIONAL"),
                (self.point, "EFFECT_POINT"),
                (self.spot, "EFFECT_SPOT"),
                (self.specular, "EFFECT_SPECULAR"),
                (self.attenuation, "EFFECT_ATTENUATION"),
                (self.textures, "EFFECT_TEXTURES"),
                (self.shadow_directional, "EFFECT_SHADOW_DIRECTIONAL"),
                (self.shadow_point, "EFFECT_SHADOW_POINT"),
                (self.shadow_spot, "EFFECT_SHADOW_SPOT"),
            ] {
                d.push((name, Some(u8::from(on).to_string())));
            }
        }
        d
    }

    /// SPIR-V of shader `name` compiled for this variant (cached by the
    /// compiler, so each effect set is compiled once).
    pub fn spirv(
        &self,
        compiler: &mut crate::gpu::shader::ShaderCompiler,
        name: &str,
    ) -> crate::gpu::GpuResult<Vec<u32>> {
        self.spirv_with(compiler, name, &[])
    }

    /// [`Effects::spirv`] with `extra` defines besides the variant's.
    pub fn spirv_with(
        &self,
        compiler: &mut crate::gpu::shader::ShaderCompiler,
        name: &str,
        extra: &[(&str, Option<&str>)],
    ) -> crate::gpu::GpuResult<Vec<u32>> {
        let defines = self.defines();
        let mut defines: Vec<(&str, Option<&str>)> =
            defines.iter().map(|(k, v)| (*k, v.as_deref())).collect();
        defines.extend_from_slice(extra);
        Ok(compiler.compile(name, &defines)?.to_vec())
    }

    /// A one-line description, e.g. `phong/blinn: directional point specular`.
    pub fn describe(&self) -> String {
        let model = match self.model {
            ShadingModel::Flat => "flat",
            ShadingModel::Gouraud => "gouraud",
            ShadingModel::Phong => "phong",
        };
        let form = match self.specular_form {
            SpecularForm::Blinn => "blinn",
            SpecularForm::Phong => "phong",
        };
        let layers = match (self.interpolated, self.filtered) {
            (false, false) => "",
            (true, false) => " + interpolated transparency",
            (false, true) => " + filtered transparency",
            (true, true) => " + interpolated and filtered transparency",
        };
        let layers = format!(
            "{layers}{}{}",
            if self.reflection { " + reflection" } else { "" },
            if self.refraction { " + refraction" } else { "" }
        );
        if !self.specialised {
            return format!("{model}/{form}: all effects{layers}");
        }
        let names: Vec<&str> = [
            (self.directional, "directional"),
            (self.point, "point"),
            (self.spot, "spot"),
            (self.specular, "specular"),
            (self.attenuation, "attenuation"),
            (self.textures, "textures"),
            (self.shadow_directional, "shadows(directional)"),
            (self.shadow_point, "shadows(point)"),
            (self.shadow_spot, "shadows(spot)"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, n)| *n)
        .collect();
        if names.is_empty() {
            format!("{model}/{form}: ambient only{layers}")
        } else {
            format!("{model}/{form}: {}{layers}", names.join(" "))
        }
    }
}
