//! Shared by the integration tests: compiles the GLSL fixtures under tests/fixtures/ the way
//! build.rs compiles shaders_glsl/ (Vulkan 1.2 environment).
#![allow(dead_code)] // Each test binary uses a different subset.

use std::path::PathBuf;

use shaderc::{CompileOptions, Compiler, EnvVersion, ShaderKind, SpirvVersion, TargetEnv};

pub fn fixture_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name)
}

/// Compiles `tests/fixtures/<name>` to SPIR-V 1.5, the stage taken from the file extension.
pub fn compile(name: &str) -> Vec<u32> {
    compile_at(name, SpirvVersion::V1_5)
}

pub fn compile_at(name: &str, spirv: SpirvVersion) -> Vec<u32> {
    compile_path(&fixture_path(name), name, spirv)
}

pub fn compile_path(path: &std::path::Path, name: &str, spirv: SpirvVersion) -> Vec<u32> {
    let path = path.to_path_buf();
    let source = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let kind = match path.extension().and_then(|e| e.to_str()) {
        Some("comp") => ShaderKind::Compute,
        Some("vert") => ShaderKind::Vertex,
        Some("frag") => ShaderKind::Fragment,
        Some("rgen") => ShaderKind::RayGeneration,
        Some("rchit") => ShaderKind::ClosestHit,
        Some("rahit") => ShaderKind::AnyHit,
        Some("rmiss") => ShaderKind::Miss,
        Some("rint") => ShaderKind::Intersection,
        Some("rcall") => ShaderKind::Callable,
        _ => panic!("{name}: unknown shader stage extension"),
    };
    let compiler = Compiler::new().expect("shaderc compiler");
    let mut options = CompileOptions::new().expect("shaderc options");
    options.set_target_env(TargetEnv::Vulkan, EnvVersion::Vulkan1_2 as u32);
    options.set_target_spirv(spirv);
    options.set_generate_debug_info();
    let artifact = compiler
        .compile_into_spirv(&source, kind, name, "main", Some(&options))
        .unwrap_or_else(|e| panic!("compiling {name}: {e}"));
    artifact.as_binary().to_vec()
}

/// shaders_glsl/tests/reflect/, the convention-following fixtures build.rs also compiles.
pub fn reflect_fixture_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shaders_glsl/tests/reflect")
        .join(name)
}

pub fn compile_reflect_fixture(name: &str) -> Vec<u32> {
    compile_path(&reflect_fixture_path(name), name, SpirvVersion::V1_5)
}
