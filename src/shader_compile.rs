//! GLSL -> SPIR-V with shaderc, shared by `build.rs` and the runtime compiler.
//!
//! Both compile through this one function, so a shader built ahead of time
//! and a variant compiled at run time see the same includes, the same
//! generated constants header and the same options.

/// Name of the generated header holding the constants of `src/constants.rs`.
pub const CONSTANTS_HEADER: &str = "trazo_constants.glsl";

/// Shader stage from a file name's extension.
pub fn shader_kind(name: &str) -> Option<shaderc::ShaderKind> {
    match name.rsplit('.').next()? {
        "comp" => Some(shaderc::ShaderKind::Compute),
        "vert" => Some(shaderc::ShaderKind::Vertex),
        "frag" => Some(shaderc::ShaderKind::Fragment),
        _ => None,
    }
}

/// Compiles `source` (named `name`, e.g. `raster_lines.comp`) for Vulkan 1.3.
/// `include` resolves `#include "x.glsl"` to its text; `defines` become
/// `#define NAME VALUE` lines. Errors are shaderc's messages, one string.
pub fn compile_glsl(
    compiler: &shaderc::Compiler,
    name: &str,
    source: &str,
    include: &dyn Fn(&str) -> Option<String>,
    defines: &[(&str, Option<&str>)],
) -> Result<Vec<u32>, String> {
    let kind = shader_kind(name).ok_or_else(|| format!("{name}: unknown shader stage"))?;
    let mut options = shaderc::CompileOptions::new().map_err(|e| e.to_string())?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_target_spirv(shaderc::SpirvVersion::V1_6);
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    for (key, value) in defines {
        options.add_macro_definition(key, *value);
    }
    options.set_include_callback(|requested, _kind, _from, _depth| {
        include(requested)
            .map(|content| shaderc::ResolvedInclude {
                resolved_name: requested.to_string(),
                content,
            })
            .ok_or_else(|| format!("cannot find include \"{requested}\""))
    });
    let artifact = compiler
        .compile_into_spirv(source, kind, name, "main", Some(&options))
        .map_err(|e| e.to_string())?;
    Ok(artifact.as_binary().to_vec())
}
