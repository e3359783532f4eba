//! `vkrt test MANIFEST` as a user's CI runs it: `--update` writes references with their own
//! variance and samples, a run against them passes (exit 0) and writes its report (Markdown, PNG
//! strips, JUnit XML), a planted defect fails (exit 1, a JUnit failure), and a manifest that is
//! wrong fails before rendering (exit 2), naming the file and what is wrong, without writing a
//! reference.

use crate::common::cli::{stderr, stdout, temp_dir, vkrt};
use std::path::Path;

const CASES: &str = r#"
[defaults]
width = 32
height = 24
spp = 16
max_depth = 3

[[case]]
name = "cornell"
scene = "cornell"
reference = "refs/cornell.exr"

[[case]]
name = "furnace"
scene = "furnace"
reference = "refs/furnace.exr"
alpha = 0.001
"#;

fn test(manifest: &Path, extra: &[&str]) -> std::process::Output {
    let m = manifest.display().to_string();
    let mut args = vec!["test", m.as_str()];
    args.extend(extra);
    vkrt(&args)
}

#[test]
fn references_are_written_on_request_and_a_planted_defect_fails() {
    let Some(_gpu) =
        crate::common::gpu("references_are_written_on_request_and_a_planted_defect_fails")
    else {
        return;
    };
    let dir = temp_dir("manifest");
    let manifest = dir.join("cases.toml");
    std::fs::write(&manifest, CASES).expect("manifest");
    let o = test(&manifest, &["--update"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("[2/2] furnace: wrote"),
        "{}",
        stderr(&o)
    );
    let reference =
        vkrt::compare::Estimate::read(&dir.join("refs/cornell.exr")).expect("reference");
    assert!(
        reference.variance.is_some(),
        "the reference has its own variance"
    );
    assert_eq!(
        reference.samples.as_deref().map(|s| s[0]),
        Some(64.0),
        "4 x spp by default"
    );
    // Rendered from the case's seed, the test's samples would be the reference's first ones.
    let (_, _, _, attributes) = vkrt::output::read_exr(&dir.join("refs/cornell.exr")).expect("EXR");
    assert_ne!(
        attributes["vkrt.seed"], "1",
        "the reference shares the test's seed"
    );

    let report = dir.join("report");
    let o = test(&manifest, &["--report", &report.display().to_string()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stderr(&o).contains("[1/2] cornell: rendering 16 spp"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).contains("2 of 2 cases passed"), "{}", stdout(&o));
    let summary = std::fs::read_to_string(report.join("summary.md")).expect("summary");
    assert!(summary.contains("| cornell | same | 0 of "), "{summary}");
    let junit = std::fs::read_to_string(report.join("junit.xml")).expect("junit");
    assert!(
        junit.contains(r#"tests="2" failures="0" errors="0""#),
        "{junit}"
    );
    assert!(
        junit.contains(r#"<testcase classname="vkrt.cases" name="furnace""#),
        "{junit}"
    );
    let strip = image::open(report.join("cornell.png"))
        .expect("strip")
        .to_rgba8();
    assert_eq!(
        strip.dimensions(),
        (3 * 32 + 4, 24),
        "reference | test | heatmap"
    );

    // The planted defect: one bounce fewer than the references had.
    let planted = dir.join("planted.toml");
    std::fs::write(&planted, CASES.replace("max_depth = 3", "max_depth = 2")).expect("manifest");
    let o = test(
        &planted,
        &["--report", &dir.join("planted").display().to_string()],
    );
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stderr(&o).contains("cornell: DIFFERENT"), "{}", stderr(&o));
    let junit = std::fs::read_to_string(dir.join("planted/junit.xml")).expect("junit");
    assert!(junit.contains(r#"<failure message="DIFFERENT"#), "{junit}");
}

/// Each mistake in a manifest: exit 2 before any render, a message naming the manifest and the
/// case, and no reference written.
#[test]
fn a_wrong_manifest_exits_2_naming_what_is_wrong() {
    let dir = temp_dir("wrong");
    let cases = [
        (
            "[[case]]\nname = \"a\"\nscene = \"missing.gltf\"\nreference = \"a.exr\"\n",
            vec!["case \"a\": scene", "missing.gltf does not exist"],
        ),
        (
            "[[case]]\nname = \"a\"\nscene = \"cornell\"\nreference = \"refs/a.exr\"\n",
            vec!["case \"a\": reference", "refs/a.exr does not exist (make it with vkrt test --update)"],
        ),
        (
            "[[case]]\nname = \"a\"\nscene = \"cornell\"\nreference = \"a.exr\"\nspp = 16\nsamples = 3\n",
            vec!["case \"a\": unknown key \"samples\""],
        ),
        (
            "[[case]]\nname = \"a\"\nscene = \"cornell\"\nreference = \"a.exr\"\nspp = 1\n",
            vec!["case \"a\": spp must be an integer in 2..="],
        ),
        (
            "[[case]]\nname = \"a\"\nscene = \"cornell\"\nreference = \"a.exr\"\n[[case]]\nname = \"a\"\nscene = \"cornell\"\nreference = \"b.exr\"\n",
            vec!["case \"a\" is named twice"],
        ),
        ("[[case]\nname = 1\n", vec!["line 1"]),
        ("[defaults]\nwidth = 8\n", vec!["no [[case]] tables"]),
    ];
    for (i, (text, parts)) in cases.iter().enumerate() {
        let manifest = dir.join(format!("m{i}.toml"));
        std::fs::write(&manifest, text).expect("manifest");
        let o = test(&manifest, &[]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{text}: {}{}",
            stdout(&o),
            stderr(&o)
        );
        let e = stderr(&o);
        assert!(e.contains(&format!("m{i}.toml")), "{text}: {e}");
        for p in parts {
            assert!(e.contains(p), "{text}: {p:?} not in {e}");
        }
    }
    assert!(!dir.join("refs").exists(), "a test run wrote a reference");
    let o = vkrt(&["test", &dir.join("none.toml").display().to_string()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("none.toml"), "{}", stderr(&o));
}
