//! Compiles every shader under shaders_glsl/ to SPIR-V with glslang (shaderc), reflects each module
//! with tools/shader-reflect, and emits $OUT_DIR/shaders.rs: SPIR-V words plus reflected layouts,
//! one merged layout per multi-stage pipeline (the stages of one folder sharing a file stem:
//! `ao/gbuffer.vert` + `ao/gbuffer.frag`, `pathtrace/trace.rgen` + `.rmiss` + `.rchit`), and
//! $OUT_DIR/shader_blocks.rs: a `#[repr(C)]` struct for every uniform and push-constant block of
//! the renderer's shaders (not of shaders_glsl/tests/), with const checks of size and offsets.
//! shaders_glsl/tests/ is compiled only with the `test-support` feature, which every test build
//! has (Cargo.toml): `cargo build` holds none of these probes and planted-bug variants.
//! Any compile, reflection or convention error fails the build with the GLSL file and line.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const SHADER_DIR: &str = "shaders_glsl";
/// Included files only; never compiled on their own.
const LIB_DIR: &str = "lib";
/// Shaders only tests dispatch: compiled only with the `test-support` feature, and their blocks
/// get no host structs in `vkrt::shaders::blocks`.
const TESTS_DIR: &str = "tests/";

fn stage_of(path: &Path) -> Option<shaderc::ShaderKind> {
    use shaderc::ShaderKind::*;
    Some(match path.extension()?.to_str()? {
        "comp" => Compute,
        "vert" => Vertex,
        "frag" => Fragment,
        "rgen" => RayGeneration,
        "rchit" => ClosestHit,
        "rahit" => AnyHit,
        "rmiss" => Miss,
        "rint" => Intersection,
        "rcall" => Callable,
        _ => return None,
    })
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            collect(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// `pathtrace/trace.comp` -> `PATHTRACE_TRACE_COMP`.
fn const_name(rel: &str) -> String {
    rel.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// The shader that declares the scene's set 0 whole (see `against_scene`).
const SCENE_SET0: &str = "scene/set0.comp";

/// Set 0 is the scene's: declared whole by scene/set0.comp and imposed on every pipeline that
/// uses it (src/render/scene_layout.rs). A shader's set-0 bindings must match it (name, type,
/// count at each binding), and then count as declaring all of it, so the gap rule checks the
/// scene's numbering rather than the subset a shader happens to use.
fn against_scene(
    layout: &shader_reflect::Layout,
    scene: Option<&shader_reflect::Layout>,
    shown: &str,
) -> Result<shader_reflect::Layout, String> {
    // The reflection tool's own fixtures declare sets of their own.
    let fixture = shown.starts_with(&format!("{SHADER_DIR}/{TESTS_DIR}reflect/"));
    let own_set0 = !fixture && layout.bindings.iter().any(|b| b.set == 0);
    let (Some(scene), true) = (scene, own_set0) else {
        return Ok(layout.clone());
    };
    for b in layout.bindings.iter().filter(|b| b.set == 0) {
        match scene.binding(0, b.binding) {
            Some(s) if s.name == b.name && s.kind == b.kind && s.count == b.count => {}
            other => {
                return Err(format!(
                    "{shown}: set 0, binding {} is '{}' ({}), but the scene's set 0 \
                     ({SHADER_DIR}/{SCENE_SET0}, from lib/scene.glsl) has {} there",
                    b.binding,
                    b.name,
                    b.kind.name(),
                    other.map_or("nothing".to_string(), |s| format!(
                        "'{}' ({})",
                        s.name,
                        s.kind.name()
                    ))
                ))
            }
        }
    }
    let mut checked = layout.clone();
    let mut declared = checked.declared.to_vec();
    for d in scene.declared.iter().filter(|d| d.set == 0) {
        if !declared
            .iter()
            .any(|x| x.set == 0 && x.binding == d.binding)
        {
            declared.push(d.clone());
        }
    }
    checked.declared = declared.into();
    Ok(checked)
}

// Errors end a build script; their size on the return path does not matter.
#[allow(clippy::result_large_err)]
/// With the `denoise` feature, Open Image Denoise must be where OIDN_DIR says (the oidn crate links
/// it from there), and its lib/ goes on the rpath of every binary and test, so that it is found
/// at run time without LD_LIBRARY_PATH.
fn link_oidn() {
    println!("cargo:rerun-if-env-changed=OIDN_DIR");
    if std::env::var_os("CARGO_FEATURE_DENOISE").is_none() {
        return;
    }
    let dir = std::env::var("OIDN_DIR").unwrap_or_default();
    let lib = PathBuf::from(&dir).join("lib");
    if dir.is_empty() || !lib.join("libOpenImageDenoise.so").exists() {
        panic!(
            "Open Image Denoise is not in OIDN_DIR={dir:?} (no lib/libOpenImageDenoise.so): run \
             scripts/setup.sh or scripts/oidn.sh, point OIDN_DIR at an OIDN 2.x install, or build \
             with --no-default-features (then --denoise exits 2)"
        );
    }
    println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib.display());
}

fn main() {
    link_oidn();
    // Cargo sets CARGO_FEATURE_* and runs the script once per feature set, each with an OUT_DIR of
    // its own, so no rerun-if-env-changed is needed for it. No shader outside tests/ depends on it.
    let test_support = std::env::var_os("CARGO_FEATURE_TEST_SUPPORT").is_some();
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let shader_root = root.join(SHADER_DIR);
    let lib_root = shader_root.join(LIB_DIR);
    println!("cargo:rerun-if-changed={SHADER_DIR}");

    let mut files = Vec::new();
    collect(&shader_root, &mut files);
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
    }

    let mut errors = Vec::new();
    let mut out = String::from("// Generated by build.rs from shaders_glsl/. Do not edit.\n\n");
    let mut all = Vec::new();
    // (folder/stem) -> the non-compute stages found there, for merged pipeline layouts.
    let mut groups: std::collections::BTreeMap<String, Vec<(String, shader_reflect::Layout)>> =
        Default::default();
    let mut host_blocks: Vec<shader_reflect::Block> = Vec::new();
    // The scene's set 0 first: every other shader's set 0 is checked against it.
    let scene_file = shader_root.join(SCENE_SET0);
    files.sort_by_key(|f| *f != scene_file);
    let mut scene: Option<shader_reflect::Layout> = None;

    let jobs: Vec<(&PathBuf, String, shaderc::ShaderKind)> = files
        .iter()
        .filter(|path| !path.starts_with(&lib_root))
        .filter_map(|path| {
            let kind = stage_of(path)?;
            let rel = path
                .strip_prefix(&shader_root)
                .expect("under shaders_glsl")
                .to_string_lossy()
                .replace('\\', "/");
            if rel.starts_with(TESTS_DIR) && !test_support {
                return None;
            }
            Some((path, rel, kind))
        })
        .collect();
    let compiled = compile_all(&jobs, &shader_root, &lib_root);
    // The debug info carries each included file's source text (OpSource), and with it the text
    // of the planted defects' `#ifdef VKRT_PLANTED_*` blocks (dead code in a product shader, but
    // still the tests' code). A release build drops the text and keeps the names (reflection and
    // binding by name need them) and the line numbers (validation messages).
    let release = std::env::var("PROFILE").as_deref() == Ok("release");

    for ((_, rel, kind), result) in jobs.iter().zip(compiled) {
        let (rel, kind) = (rel.as_str(), *kind);
        let mut words = match result {
            Ok(words) => words,
            Err(e) => {
                errors.push(e);
                continue;
            }
        };
        if release {
            strip_source_text(&mut words);
        }
        let words = words.as_slice();
        // Errors and `Declared::file` name the shader as a user finds it in the repository.
        let shown = format!("{SHADER_DIR}/{rel}");
        let layout = match shader_reflect::reflect_module(words, &shown) {
            Ok(l) => l,
            Err(e) => {
                errors.push(e.to_string());
                continue;
            }
        };
        // A compute shader is a whole pipeline; the other stages are checked as the pipeline
        // their folder and stem make (a miss shader alone may declare only binding 1 of set 0).
        if rel == SCENE_SET0 {
            scene = Some(layout.clone());
        }
        if kind == shaderc::ShaderKind::Compute {
            if let Err(e) = against_scene(&layout, scene.as_ref(), &shown).and_then(|l| {
                shader_reflect::check_conventions(&l, &shown).map_err(|e| e.to_string())
            }) {
                errors.push(e);
                continue;
            }
        }
        let name = const_name(rel);
        if !rel.starts_with(TESTS_DIR) {
            host_blocks.extend(layout.uniform_blocks().map(|b| b.block.clone()));
            host_blocks.extend(layout.push_constants.as_ref().map(|p| p.block.clone()));
        }
        if kind != shaderc::ShaderKind::Compute {
            let stem = rel.rsplit_once('.').map_or(rel, |(s, _)| s).to_owned();
            groups
                .entry(stem)
                .or_default()
                .push((shown.clone(), layout.clone()));
        }
        let _ = writeln!(out, "/// `{SHADER_DIR}/{rel}`");
        let _ = writeln!(out, "pub static {name}: Shader = Shader {{");
        let _ = writeln!(out, "    path: {rel:?},");
        let _ = writeln!(out, "    spirv: &{words:?},");
        let _ = writeln!(out, "    layout: {},", shader_reflect::to_rust(&layout));
        let _ = writeln!(out, "}};\n");
        all.push(name);
    }

    for (stem, stages) in &groups {
        let modules: Vec<(&str, &shader_reflect::Layout)> =
            stages.iter().map(|(f, l)| (f.as_str(), l)).collect();
        let shown = format!("{SHADER_DIR}/{stem}.*");
        let merged = shader_reflect::merge(&modules)
            .map_err(|e| e.to_string())
            .and_then(|m| {
                against_scene(&m, scene.as_ref(), &shown).and_then(|checked| {
                    shader_reflect::check_conventions(&checked, &shown)
                        .map(|()| m)
                        .map_err(|e| e.to_string())
                })
            });
        if stages.len() < 2 {
            if let Err(e) = merged {
                errors.push(e.to_string());
            }
            continue;
        }
        match merged {
            Ok(m) => {
                let files: Vec<&str> = modules.iter().map(|m| m.0).collect();
                let _ = writeln!(out, "/// The pipeline of {}.", files.join(" + "));
                let _ = writeln!(
                    out,
                    "pub static {}_PIPELINE: shader_reflect::Layout = {};\n",
                    const_name(stem),
                    shader_reflect::to_rust(&m)
                );
            }
            Err(e) => errors.push(e),
        }
    }
    let block_refs: Vec<&shader_reflect::Block> = host_blocks.iter().collect();
    let blocks = match shader_reflect::rust_blocks(&block_refs) {
        Ok(b) => b,
        Err(e) => {
            errors.push(format!("{SHADER_DIR}: {e}"));
            String::new()
        }
    };

    if !errors.is_empty() {
        for e in &errors {
            eprintln!("{e}");
        }
        panic!("shader build failed:\n{}", errors.join("\n"));
    }
    let _ = writeln!(
        out,
        "/// Every compiled shader.\npub static ALL: &[&Shader] = &[{}];",
        all.iter()
            .map(|n| format!("&{n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let dest = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("shaders.rs");
    std::fs::write(&dest, out).expect("cannot write shaders.rs");
    let blocks_dest = dest.with_file_name("shader_blocks.rs");
    let header = "// Generated by build.rs (shader-reflect) from shaders_glsl/. Do not edit.\n\n";
    std::fs::write(blocks_dest, format!("{header}{blocks}"))
        .expect("cannot write shader_blocks.rs");
}

/// Drops the source text from every OpSource (keeping its language, version and file) and every
/// OpSourceContinued; nothing refers to either, and the code is unchanged.
fn strip_source_text(words: &mut Vec<u32>) {
    const OP_SOURCE_CONTINUED: u32 = 2;
    const OP_SOURCE: u32 = 3;
    let mut out = Vec::with_capacity(words.len());
    out.extend_from_slice(&words[..5.min(words.len())]);
    let mut i = 5;
    while i < words.len() {
        let count = ((words[i] >> 16) as usize).max(1);
        let op = words[i] & 0xffff;
        let end = (i + count).min(words.len());
        match op {
            OP_SOURCE_CONTINUED => {}
            OP_SOURCE if count > 4 => {
                out.push((4 << 16) | OP_SOURCE);
                out.extend_from_slice(&words[i + 1..i + 4]);
            }
            _ => out.extend_from_slice(&words[i..end]),
        }
        i = end;
    }
    *words = out;
}

/// One shader's SPIR-V words, or its error naming the file.
type Compiled = Result<Vec<u32>, String>;

/// Compiles every job to SPIR-V on all cores, in the jobs' order. glslang and spirv-opt take
/// nearly all of the build script's time, and the build waits on it: one shader at a time, it
/// was 46 s of a fresh build's critical path. Warnings are printed; errors name the file.
fn compile_all(
    jobs: &[(&PathBuf, String, shaderc::ShaderKind)],
    shader_root: &Path,
    lib_root: &Path,
) -> Vec<Compiled> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<Compiled>>> =
        jobs.iter().map(|_| Default::default()).collect();
    std::thread::scope(|scope| {
        for _ in 0..threads.min(jobs.len()) {
            scope.spawn(|| {
                let compiler = shaderc::Compiler::new().expect("shaderc: cannot create a compiler");
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((path, rel, kind)) = jobs.get(i) else {
                        break;
                    };
                    let r = compile_one(&compiler, path, rel, *kind, shader_root, lib_root);
                    *results[i].lock().expect("result") = Some(r);
                }
            });
        }
    });
    results
        .into_iter()
        .map(|r| r.into_inner().expect("result").expect("every job compiled"))
        .collect()
}

fn compile_one(
    compiler: &shaderc::Compiler,
    path: &Path,
    rel: &str,
    kind: shaderc::ShaderKind,
    shader_root: &Path,
    lib_root: &Path,
) -> Compiled {
    let source = std::fs::read_to_string(path).map_err(|e| format!("{SHADER_DIR}/{rel}: {e}"))?;
    let mut options = shaderc::CompileOptions::new().expect("shaderc options");
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_2 as u32,
    );
    options.set_target_spirv(shaderc::SpirvVersion::V1_5);
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    options.set_generate_debug_info();
    let including_dir = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| shader_root.to_path_buf());
    let lib = lib_root.to_path_buf();
    options.set_include_callback(move |name, _ty, from, _depth| {
        let from_dir = Path::new(from)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| including_dir.clone());
        for dir in [from_dir, including_dir.clone(), lib.clone()] {
            let p = dir.join(name);
            if let Ok(content) = std::fs::read_to_string(&p) {
                return Ok(shaderc::ResolvedInclude {
                    resolved_name: p.to_string_lossy().into_owned(),
                    content,
                });
            }
        }
        Err(format!(
            "cannot find include \"{name}\" (looked next to {from} and in {SHADER_DIR}/{LIB_DIR})"
        ))
    });
    let file_name = path.to_string_lossy().into_owned();
    let artifact = compiler
        .compile_into_spirv(&source, kind, &file_name, "main", Some(&options))
        .map_err(|e| {
            // glslang's own errors name the file and line; the optimizer's (a capability a
            // declaration needs, say) name nothing, so say which file.
            let message = e.to_string();
            match message.contains(&file_name) {
                true => message,
                false => format!("{SHADER_DIR}/{rel}: {message}"),
            }
        })?;
    if artifact.get_num_warnings() > 0 {
        println!(
            "cargo:warning={}",
            artifact.get_warning_messages().replace('\n', " | ")
        );
    }
    Ok(artifact.as_binary().to_vec())
}
