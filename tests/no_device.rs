//! With no ray-tracing device: `vkrt` names what it saw and what is missing; GPU tests skip
//! unless CI=true or VKRT_REQUIRE_GPU=1, either of which turns the skip into a failure.

use crate::common;

use std::process::Command;

/// Hides every Vulkan driver from the loader (both the current and the legacy variable).
fn without_drivers(cmd: &mut Command) -> &mut Command {
    cmd.env("VK_DRIVER_FILES", "/nonexistent/vkrt-no-driver.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/vkrt-no-driver.json")
        .env_remove("VK_ADD_DRIVER_FILES")
}

#[test]
fn render_without_a_device_explains_and_exits_3() {
    let exr = common::cli::temp_dir("no-device").join("out.exr");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vkrt"));
    without_drivers(&mut cmd)
        .args(["render", "--spp", "1", "-o"])
        .arg(&exr);
    let out = cmd.output().expect("run vkrt");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "stderr: {err}");
    assert!(
        err.contains("no Vulkan device supports hardware ray tracing"),
        "{err}"
    );
    assert!(!exr.exists());
    let _ = std::fs::remove_dir_all(exr.parent().expect("dir"));
}

/// The probe's name as the test harness knows it: its module path within the suite binary.
fn probe_name() -> String {
    let path = module_path!();
    let within = path.split_once("::").map_or("", |(_, rest)| rest);
    if within.is_empty() {
        "probe_child".into()
    } else {
        format!("{within}::probe_child")
    }
}

/// Runs only as the child of `gpu_tests_skip_or_fail_without_a_device`.
#[test]
fn probe_child() {
    if std::env::var_os("VKRT_PROBE_CHILD").is_none() {
        return;
    }
    if common::gpu("probe_child").is_some() {
        println!("PROBE: device found");
    }
}

/// The strictness switch: with neither variable a GPU test skips and says so; with either one
/// alone (CI=true is what GitHub Actions and most CI services set) it fails naming them.
#[test]
fn gpu_tests_skip_or_fail_without_a_device() {
    let run = |env: &[(&str, &str)]| {
        let mut cmd = Command::new(std::env::current_exe().expect("test binary"));
        without_drivers(&mut cmd)
            .args(["--exact", &probe_name(), "--nocapture", "--test-threads=1"])
            .env("VKRT_PROBE_CHILD", "1")
            .env_remove("VKRT_REQUIRE_GPU")
            .env_remove("CI");
        for (k, v) in env {
            cmd.env(k, v);
        }
        let out = cmd.output().expect("run the test binary");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        (out.status.success(), text)
    };
    let (passed, text) = run(&[]);
    assert!(
        passed,
        "without CI or VKRT_REQUIRE_GPU the test must skip, not fail: {text}"
    );
    assert!(
        text.contains("SKIP probe_child"),
        "no skip reported: {text}"
    );
    assert!(
        !text.contains("PROBE: device found"),
        "drivers were not hidden: {text}"
    );
    for strict in [[("VKRT_REQUIRE_GPU", "1")], [("CI", "true")]] {
        let (passed, text) = run(&strict);
        assert!(
            !passed,
            "with {strict:?} alone a missing device must fail: {text}"
        );
        assert!(
            text.contains("VKRT_REQUIRE_GPU=1 or CI=true"),
            "{strict:?}: the failure must name the switch: {text}"
        );
        assert!(!text.contains("SKIP probe_child"), "{strict:?}: {text}");
    }
}

#[test]
fn device_report_lists_devices_and_missing_extensions() {
    use vkrt::gpu::context::describe_unsuitable;
    use vkrt::gpu::{Capabilities, DeviceReport, RayTracingPath};
    let report = DeviceReport {
        index: 0,
        name: "Old GPU".into(),
        device_type: "discrete GPU".into(),
        api_version: "1.1.0".into(),
        driver: "test".into(),
        caps: Capabilities::default(),
        missing: vec![
            "Vulkan 1.2 (device has 1.1.0)".into(),
            "VK_KHR_acceleration_structure".into(),
        ],
        missing_for_request: vec![
            "Vulkan 1.2 (device has 1.1.0)".into(),
            "VK_KHR_acceleration_structure".into(),
        ],
    };
    let msg = describe_unsuitable(&[report], RayTracingPath::RayQuery);
    assert!(msg.contains("[0] Old GPU"), "{msg}");
    assert!(
        msg.contains("missing Vulkan 1.2 (device has 1.1.0), VK_KHR_acceleration_structure"),
        "{msg}"
    );
    assert!(describe_unsuitable(&[], RayTracingPath::RayQuery).contains("found no devices"));
}
