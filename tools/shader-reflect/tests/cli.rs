//! The shader-reflect binary: formats, exit codes (0 ok, 1 reflection/convention/input error,
//! 2 usage), and one-line errors without a panic for every kind of malformed input.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tool() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shader-reflect"))
}

fn run(args: &[&str]) -> Output {
    tool().args(args).output().expect("running shader-reflect")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A scratch file under the target dir's tmp folder, unique per test.
fn scratch(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn spv(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

fn fixture(name: &str) -> String {
    common::reflect_fixture_path(name).display().to_string()
}

/// Exit code 1 and exactly `expected` (one line) on stderr.
fn assert_error(out: &Output, expected: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err, format!("shader-reflect: error: {expected}\n"));
}

#[test]
fn glsl_input_text_output() {
    let out = run(&[&fixture("descriptors.comp")]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("compute, workgroup 8 x 4 (spec 1) x 1"),
        "{text}"
    );
    assert!(text.contains("combined_image_sampler  bindless"), "{text}");
}

#[test]
fn the_renderers_path_tracer_reflects_without_include_flags() {
    // shaders_glsl/lib is found as the lib/ folder above the shader.
    let path = common::reflect_fixture_path("../../pathtrace/trace.comp");
    let out = run(&[path.to_str().unwrap(), "--check-convention"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("acceleration_structure"));
}

#[test]
fn spv_input_json_to_a_file_equals_the_library() {
    let words = common::compile_reflect_fixture("input_attachment.frag");
    let input = scratch("input_attachment.spv", &spv(&words));
    let output = scratch("input_attachment.json", b"");
    let out = run(&[
        input.to_str().unwrap(),
        "--format",
        "json",
        "-o",
        output.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    let layout = shader_reflect::reflect_module(&words, "x").unwrap();
    assert_eq!(
        std::fs::read_to_string(output).unwrap(),
        shader_reflect::to_json(&layout)
    );
}

#[test]
fn pipeline_rust_output() {
    let files: Vec<String> = ["rt.rgen", "rt.rmiss", "rt.rchit", "rt.rahit"]
        .iter()
        .map(|f| fixture(f))
        .collect();
    let mut args: Vec<&str> = files.iter().map(String::as_str).collect();
    args.extend(["--format", "rust", "--check-convention"]);
    let out = run(&args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let rust = String::from_utf8(out.stdout).unwrap();
    assert!(rust.contains("pub static LAYOUT: ::shader_reflect::Layout = "));
    assert!(rust.contains("pub struct Camera {"));
    assert!(rust.contains("pub struct Push {"));
}

#[test]
fn convention_errors_exit_1_only_when_checked() {
    let gap = common::fixture_path("gap.comp");
    let gap = gap.to_str().unwrap();
    assert_eq!(run(&[gap]).status.code(), Some(0));
    assert_error(
        &run(&[gap, "--check-convention"]),
        &format!(
            "{gap}: `histogram` is declared at set 0, binding 2, but binding 1 of set 0 is not \
             declared: the convention numbers each set's bindings 0, 1, 2, ... without gaps"
        ),
    );
}

#[test]
fn merge_conflicts_exit_1() {
    let a = common::fixture_path("conflict_a.comp");
    let b = common::fixture_path("conflict_b.comp");
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    assert_error(
        &run(&[a, b]),
        &format!(
            "set 0, binding 3 is `settings` (uniform_buffer) in {a} (compute) but `histogram` \
             (storage_buffer) in {b} (compute)"
        ),
    );
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(run(&[]).status.code(), Some(2));
    assert_eq!(run(&["x.spv", "--format", "yaml"]).status.code(), Some(2));
    assert_eq!(run(&["--bogus", "x.spv"]).status.code(), Some(2));
    let out = run(&["shader.txt"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("stage extension"), "{}", stderr(&out));
    assert_eq!(run(&["--help"]).status.code(), Some(0));
}

#[test]
fn glsl_compile_errors_exit_1() {
    let bad = scratch("broken.comp", b"#version 460\nvoid main() { nope; }\n");
    let out = run(&[bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("broken.comp:2"), "{}", stderr(&out));
    assert_eq!(stderr(&out).lines().count(), 1);
}

#[test]
fn missing_file_exits_1() {
    let out = run(&["/nonexistent/shader.spv"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).starts_with("shader-reflect: error: reading /nonexistent/shader.spv"));
}

// ---- malformed input: one line, exit 1, no panic ----

fn valid() -> Vec<u32> {
    common::compile_reflect_fixture("descriptors.comp")
}

fn malformed(name: &str, bytes: &[u8], reason: &str) {
    let path = scratch(name, bytes);
    let p = path.to_str().unwrap();
    assert_error(&run(&[p]), &format!("{p}: {reason}"));
}

#[test]
fn empty_file() {
    malformed("empty.spv", b"", "not a SPIR-V module: the file is empty");
}

#[test]
fn truncated_mid_word() {
    let bytes = spv(&valid());
    malformed(
        "truncated_bytes.spv",
        &bytes[..bytes.len() - 3],
        &format!(
            "not a SPIR-V module: {} bytes is not a whole number of 32-bit words",
            bytes.len() - 3
        ),
    );
}

#[test]
fn truncated_mid_instruction() {
    let words = valid();
    // Cut inside the first instruction after the header (OpCapability, 2 words).
    malformed(
        "truncated_words.spv",
        &spv(&words[..6]),
        "not a SPIR-V module: instruction at word 5 has a bad length",
    );
}

#[test]
fn truncated_header() {
    malformed(
        "header.spv",
        &spv(&valid()[..3]),
        "not a SPIR-V module: 3 words is shorter than the header",
    );
}

#[test]
fn wrong_magic_number() {
    let mut words = valid();
    words[0] = 0xdead_beef;
    malformed(
        "magic.spv",
        &spv(&words),
        "not a SPIR-V module: magic number is 0xdeadbeef, not 0x07230203",
    );
}

#[test]
fn random_bytes() {
    let mut state = 0x1234_5678_9abc_def1u64;
    let bytes: Vec<u8> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as u8
        })
        .collect();
    let path = scratch("random.spv", &bytes);
    let out = run(&[path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        !err.contains("panicked") && err.lines().count() == 1,
        "{err}"
    );
    assert!(
        err.contains("not a SPIR-V module: magic number is"),
        "{err}"
    );
}

#[test]
fn random_words_after_a_valid_header() {
    let mut words = valid()[..5].to_vec();
    let mut state = 0xfeed_f00d_u32;
    words.extend((0..2000).map(|_| {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state
    }));
    let path = scratch("random_body.spv", &spv(&words));
    let out = run(&[path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        !err.contains("panicked") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn unsupported_versions() {
    let mut words = valid();
    words[1] = 0x0002_0000;
    malformed(
        "v2.spv",
        &spv(&words),
        "SPIR-V version 2.0 (word 0x00020000) is not supported; this tool reads 1.0 to 1.6",
    );
    words[1] = 0x0001_0700;
    malformed(
        "v1_7.spv",
        &spv(&words),
        "SPIR-V version 1.7 (word 0x00010700) is not supported; this tool reads 1.0 to 1.6",
    );
}

#[test]
fn big_endian_modules_are_read() {
    let words: Vec<u32> = valid().iter().map(|w| w.swap_bytes()).collect();
    let path = scratch("big_endian.spv", &spv(&words));
    let out = run(&[path.to_str().unwrap(), "--format", "json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn fuzzer_findings_stay_fixed() {
    // Found by tests/fuzz.rs: spirq panicked on an unknown opcode and never returned from an
    // access chain derived from itself.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let cases = [
        ("unknown_opcode.spv", "has unknown opcode"),
        ("access_chain_cycle.spv", "is derived from itself"),
    ];
    for (file, needle) in cases {
        let path = dir.join(file);
        let out = run(&[path.to_str().unwrap()]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{file}: {err}");
        assert!(
            err.contains(needle) && err.lines().count() == 1,
            "{file}: {err}"
        );
    }
}
