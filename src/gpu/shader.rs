//! SPIR-V: the shaders compiled by build.rs, and variants compiled at run time.

use std::collections::HashMap;

use ash::vk;

use super::context::Gpu;
use super::error::{GpuError, GpuResult, VkContext};
use crate::shader_compile::{compile_glsl, CONSTANTS_HEADER};

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// The ahead-of-time SPIR-V of `name` (e.g. `resolve.comp`).
pub fn spirv(name: &str) -> GpuResult<Vec<u32>> {
    let (_, bytes) = embedded::SPIRV
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| GpuError::Shader {
            name: name.into(),
            message: "not among the shaders built by build.rs".into(),
        })?;
    Ok(bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

/// The embedded GLSL of a shader or include.
pub fn source(name: &str) -> Option<&'static str> {
    embedded::SOURCES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
}

fn include(name: &str) -> Option<String> {
    if name == CONSTANTS_HEADER {
        return Some(crate::constants::glsl_header());
    }
    source(name).map(str::to_string)
}

/// A shader name plus its sorted `#define`s: one variant.
type VariantKey = (String, Vec<(String, Option<String>)>);

/// Compiles shader variants from the embedded sources, caching each
/// (shader, defines) pair so a variant is compiled once per process.
pub struct ShaderCompiler {
    compiler: shaderc::Compiler,
    cache: HashMap<VariantKey, Vec<u32>>,
}

impl ShaderCompiler {
    pub fn new() -> GpuResult<ShaderCompiler> {
        let compiler = shaderc::Compiler::new().map_err(|e| GpuError::Shader {
            name: "shaderc".into(),
            message: e.to_string(),
        })?;
        Ok(ShaderCompiler {
            compiler,
            cache: HashMap::new(),
        })
    }

    /// SPIR-V for `name` with `defines` (order does not matter).
    pub fn compile(&mut self, name: &str, defines: &[(&str, Option<&str>)]) -> GpuResult<&[u32]> {
        let mut key_defines: Vec<(String, Option<String>)> = defines
            .iter()
            .map(|(k, v)| (k.to_string(), v.map(str::to_string)))
            .collect();
        key_defines.sort();
        let key = (name.to_string(), key_defines);
        if !self.cache.contains_key(&key) {
            let text = source(name).ok_or_else(|| GpuError::Shader {
                name: name.into(),
                message: "no such embedded shader".into(),
            })?;
            let words =
                compile_glsl(&self.compiler, name, text, &include, defines).map_err(|message| {
                    GpuError::Shader {
                        name: name.into(),
                        message,
                    }
                })?;
            self.cache.insert(key.clone(), words);
        }
        Ok(&self.cache[&key])
    }

    /// Number of distinct variants compiled so far.
    pub fn cached_variants(&self) -> usize {
        self.cache.len()
    }
}

pub fn create_module(gpu: &Gpu, words: &[u32]) -> GpuResult<vk::ShaderModule> {
    let info = vk::ShaderModuleCreateInfo::default().code(words);
    // SAFETY: `words` is SPIR-V produced by shaderc.
    unsafe { gpu.device.create_shader_module(&info, None) }.vk("vkCreateShaderModule")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_compile_once_and_differ() {
        let mut c = ShaderCompiler::new().unwrap();
        let plain = c.compile("resolve.comp", &[]).unwrap().to_vec();
        assert_eq!(plain[0], 0x0723_0203, "SPIR-V magic");
        let again = c.compile("resolve.comp", &[]).unwrap().to_vec();
        assert_eq!(plain, again);
        assert_eq!(c.cached_variants(), 1);
        // another define set gives another, cached, variant; one that
        // removes every lighting effect must change the code
        let all = c.compile("shade_mesh.comp", &[]).unwrap().to_vec();
        let ambient = c
            .compile("shade_mesh.comp", &[("TRAZO_VARIANT", Some("1"))])
            .unwrap()
            .to_vec();
        assert_eq!(c.cached_variants(), 3);
        assert_eq!(ambient[0], 0x0723_0203);
        assert_ne!(all, ambient, "the variants compile to the same SPIR-V");
        assert!(ambient.len() < all.len(), "ambient only is the smaller");
        // define order does not matter for the cache
        c.compile("raster_lines.comp", &[("A", Some("1")), ("B", None)])
            .unwrap();
        c.compile("raster_lines.comp", &[("B", None), ("A", Some("1"))])
            .unwrap();
        assert_eq!(c.cached_variants(), 4);
    }

    #[test]
    fn compile_errors_name_the_shader() {
        let mut c = ShaderCompiler::new().unwrap();
        match c.compile("no_such.comp", &[]) {
            Err(GpuError::Shader { name, .. }) => assert_eq!(name, "no_such.comp"),
            other => panic!("{:?}", other.map(|w| w.len())),
        }
    }

    #[test]
    fn embedded_spirv_matches_runtime_compile() {
        let mut c = ShaderCompiler::new().unwrap();
        for name in [
            "raster_lines.comp",
            "raster_polygons.comp",
            "resolve.comp",
            "raster2d.vert",
            "raster2d.frag",
        ] {
            assert_eq!(
                spirv(name).unwrap(),
                c.compile(name, &[]).unwrap(),
                "{name}"
            );
        }
    }
}
