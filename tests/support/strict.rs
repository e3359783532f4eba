//! The one rule for a test that needs something outside Rust (a tool such as `dot` or Xvfb, a
//! device feature such as timestamps, the validation layer): on a developer's machine a missing
//! piece is a reported skip; where the suite must really run, it is a failure, so a broken
//! install can never pass CI silently. `.ci/run` sets CI=true.
#![allow(dead_code)]

use std::process::Command;
use vkrt::gpu::context::env_flag;

/// True when nothing may be skipped: VKRT_REQUIRE_GPU=1 or CI=true.
pub fn must_run() -> bool {
    env_flag("VKRT_REQUIRE_GPU") || env_flag("CI")
}

/// Prints `SKIP test: why` and returns, or panics where the suite must run.
#[track_caller]
pub fn skip_or_fail(test: &str, why: &str) {
    let why = why.trim_end_matches('.');
    assert!(
        !must_run(),
        "{test}: {why}, and VKRT_REQUIRE_GPU=1 or CI=true forbids skipping (scripts/setup.sh installs the tools)"
    );
    println!("SKIP {test}: {why}");
}

/// Whether `tool` is on PATH.
pub fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success())
}
