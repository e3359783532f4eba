//! GLSL -> SPIR-V with shaderc, the way vkrt's build.rs compiles shaders_glsl/ (Vulkan 1.2,
//! SPIR-V 1.5, debug names kept so the layout carries the GLSL names).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use shaderc::{CompileOptions, Compiler, EnvVersion, ShaderKind, SpirvVersion, TargetEnv};

pub fn stage_of(ext: &str) -> Option<ShaderKind> {
    Some(match ext {
        "comp" => ShaderKind::Compute,
        "vert" => ShaderKind::Vertex,
        "frag" => ShaderKind::Fragment,
        "rgen" => ShaderKind::RayGeneration,
        "rchit" => ShaderKind::ClosestHit,
        "rahit" => ShaderKind::AnyHit,
        "rmiss" => ShaderKind::Miss,
        "rint" => ShaderKind::Intersection,
        "rcall" => ShaderKind::Callable,
        _ => return None,
    })
}

/// The module's bytes, as a .spv file would hold them.
pub fn compile(path: &Path, include_dirs: &[PathBuf]) -> Result<Vec<u8>> {
    let name = path.display().to_string();
    let kind = path
        .extension()
        .and_then(|e| e.to_str())
        .and_then(stage_of)
        .ok_or_else(|| anyhow!("{name}: not a GLSL stage extension"))?;
    let source = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
    let compiler = Compiler::new().context("shaderc: cannot create a compiler")?;
    let mut options = CompileOptions::new().context("shaderc: cannot create options")?;
    options.set_target_env(TargetEnv::Vulkan, EnvVersion::Vulkan1_2 as u32);
    options.set_target_spirv(SpirvVersion::V1_5);
    options.set_generate_debug_info();
    let own_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut dirs: Vec<PathBuf> = include_dirs.to_vec();
    // vkrt keeps its includes in shaders_glsl/lib beside the stage folders; any `lib` folder in
    // or above the shader's own folder is searched last, so vkrt's shaders need no -I.
    let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    dirs.extend(
        absolute
            .ancestors()
            .skip(1)
            .map(|a| a.join("lib"))
            .filter(|d| d.is_dir()),
    );
    options.set_include_callback(move |requested, _ty, from, _depth| {
        let from_dir = Path::new(from)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| own_dir.clone());
        for dir in std::iter::once(&from_dir).chain(&dirs) {
            let p = dir.join(requested);
            if let Ok(content) = std::fs::read_to_string(&p) {
                return Ok(shaderc::ResolvedInclude {
                    resolved_name: p.to_string_lossy().into_owned(),
                    content,
                });
            }
        }
        Err(format!(
            "cannot find include \"{requested}\" next to {from}, in the -I directories or in a lib/ folder above the shader"
        ))
    });
    let artifact = compiler
        .compile_into_spirv(&source, kind, &name, "main", Some(&options))
        .map_err(|e| anyhow!("{}", e.to_string().trim_end()))?;
    Ok(artifact.as_binary_u8().to_vec())
}
