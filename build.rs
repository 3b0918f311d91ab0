//! Compiles every shader in shaders/ to SPIR-V ahead of time and embeds the
//! GLSL sources too, so the runtime variant compiler needs no files on disk.

#[path = "src/constants.rs"]
#[allow(dead_code)]
mod constants;
#[path = "src/shader_compile.rs"]
#[allow(dead_code)]
mod shader_compile;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let shader_dir = root.join("shaders");
    let include_dir = shader_dir.join("include");
    println!("cargo:rerun-if-changed=src/constants.rs");
    println!("cargo:rerun-if-changed=src/shader_compile.rs");
    println!("cargo:rerun-if-changed={}", shader_dir.display());
    println!("cargo:rerun-if-changed={}", include_dir.display());

    let header = constants::glsl_header();
    let includes = sorted_files(&include_dir);
    let include = |name: &str| -> Option<String> {
        if name == shader_compile::CONSTANTS_HEADER {
            return Some(header.clone());
        }
        std::fs::read_to_string(include_dir.join(name)).ok()
    };

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut table = String::from("/// Shaders compiled by build.rs: (file name, SPIR-V bytes).\n");
    table.push_str("pub static SPIRV: &[(&str, &[u8])] = &[\n");
    let mut sources = String::from("/// Shader and include sources: (file name, GLSL).\n");
    sources.push_str("pub static SOURCES: &[(&str, &str)] = &[\n");
    for path in sorted_files(&shader_dir) {
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        if shader_compile::shader_kind(&name).is_none() {
            continue;
        }
        println!("cargo:rerun-if-changed={}", path.display());
        let source = std::fs::read_to_string(&path).unwrap();
        let words = shader_compile::compile_glsl(&compiler, &name, &source, &include, &[])
            .unwrap_or_else(|e| panic!("shader compile failed:\n{e}"));
        let spv = out.join(format!("{name}.spv"));
        std::fs::write(&spv, bytemuck_words(&words)).unwrap();
        writeln!(
            table,
            "    ({name:?}, include_bytes!({:?})),",
            spv.display().to_string()
        )
        .unwrap();
        writeln!(
            sources,
            "    ({name:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    for path in includes {
        println!("cargo:rerun-if-changed={}", path.display());
        let name = path.file_name().unwrap().to_str().unwrap();
        writeln!(
            sources,
            "    ({name:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    table.push_str("];\n");
    sources.push_str("];\n");
    std::fs::write(out.join("shaders.rs"), table + &sources).unwrap();
}

fn sorted_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

fn bytemuck_words(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}
