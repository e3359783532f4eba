//! Round trip of `to_rust`: a checked-in generated file for trace.comp must compile as a `static`
//! item (proving the text is const-constructible Rust) and equal a fresh reflection.
//!
//! After changing the fixture or the generator, regenerate with
//! `UPDATE_GOLDEN=1 cargo test -p shader-reflect --test generated`: that run writes the file and
//! fails ("golden rewritten; rerun without UPDATE_GOLDEN"), like tests/golden.rs.

mod common;
#[path = "../../../tests/support/golden.rs"]
mod golden;

use shader_reflect::{reflect_module, to_rust, Layout};

const FIXTURE: &str = "trace.comp";
const GENERATED: &str = "tests/generated/trace_comp.rs";

pub static TRACE: ::shader_reflect::Layout = include!("generated/trace_comp.rs");

fn fresh() -> Layout {
    reflect_module(&common::compile(FIXTURE), FIXTURE).unwrap_or_else(|e| panic!("{e}"))
}

fn generated_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(GENERATED)
}

#[test]
fn included_static_equals_fresh_reflection() {
    assert_eq!(TRACE, fresh(), "stale {GENERATED}: see this file's header");
}

const UPDATE: &str = "UPDATE_GOLDEN";

#[test]
fn checked_in_text_is_current() {
    if golden::mode(UPDATE) == golden::Mode::Rewrite {
        let text = to_rust(&fresh());
        let changed = std::fs::read_to_string(generated_path()).ok().as_deref() != Some(&text);
        std::fs::write(generated_path(), text).expect("writing generated file");
        let note = if changed {
            "content changed, review the diff"
        } else {
            "content unchanged"
        };
        golden::rewritten(UPDATE, &generated_path(), note);
    }
    let checked_in = std::fs::read_to_string(generated_path()).expect("reading generated file");
    assert_eq!(
        checked_in,
        to_rust(&fresh()),
        "stale {GENERATED}: see this file's header"
    );
}
