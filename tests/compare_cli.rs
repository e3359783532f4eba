//! `vkrt compare` as a user runs it, on EXRs of known noise written here (no GPU): its exit
//! codes (0 same, 1 different, 2 for what cannot be compared), its text and JSON, the heatmap,
//! and an error naming the file for each malformed input. The statistics themselves are
//! src/compare/tests.rs (synthetic) and tests/render_compare.rs (renders).

use crate::common::cli::{stderr, stdout, temp_dir, vkrt};
use std::path::{Path, PathBuf};
use vkrt::compare::stats::Normals;
use vkrt::output::{write_exr, write_exr_layers, ExrLayer, ImageMeta};

const W: u32 = 48;
const H: u32 = 32;
const SPP: u32 = 16;

fn meta() -> ImageMeta {
    ImageMeta {
        sampler: "independent".into(),
        spp: SPP,
        seed: 1,
        scene: "synthetic".into(),
        max_depth: 4,
        ..Default::default()
    }
}

/// A render of a gradient times `gain`, as `vkrt render --aov variance` writes one: RGB the
/// means of SPP samples, the variance layer, `state.N`.
fn render(path: &Path, seed: u64, gain: f32, variance: bool) {
    let mut rng = Normals::new(seed);
    let n = (W * H) as usize;
    let (mut rgba, mut var) = (Vec::with_capacity(4 * n), [vec![], vec![], vec![]]);
    for i in 0..n {
        let x = (i as u32 % W) as f32 / W as f32;
        for (c, v) in var.iter_mut().enumerate() {
            let (m, sd) = (0.2 + x * (c + 1) as f32 / 3.0, 0.5);
            rgba.push(gain * m + sd * rng.next() as f32 / (SPP as f32).sqrt());
            v.push(sd * sd / SPP as f32);
        }
        rgba.push(1.0);
    }
    let [r, g, b] = var;
    let mut layers = vec![ExrLayer {
        name: "state".into(),
        channels: vec![("N".into(), vec![SPP as f32; n])],
        about: "samples".into(),
    }];
    if variance {
        layers.push(ExrLayer {
            name: "variance".into(),
            channels: vec![("R".into(), r), ("G".into(), g), ("B".into(), b)],
            about: "variance of the mean".into(),
        });
    }
    write_exr_layers(path, W, H, &rgba, &layers, &meta()).expect("write");
}

fn files(test: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = temp_dir(test);
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    render(&a, 1, 1.0, true);
    render(&b, 2, 1.0, true);
    (dir, a, b)
}

fn run(args: &[&Path]) -> std::process::Output {
    let mut all = vec!["compare"];
    let text: Vec<String> = args.iter().map(|p| p.display().to_string()).collect();
    all.extend(text.iter().map(String::as_str));
    vkrt(&all)
}

#[test]
fn the_same_image_exits_0_and_a_biased_one_1() {
    let (dir, a, b) = files("verdict");
    let o = run(&[&a, &b]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let text = stdout(&o);
    assert!(text.starts_with("SAME: 0 of "), "{text}");
    for part in [
        "power      a uniform bias of",
        "relMSE",
        "FLIP",
        "luminance",
        "worst",
    ] {
        assert!(text.contains(part), "{part:?} missing: {text}");
    }
    let biased = dir.join("biased.exr");
    render(&biased, 3, 1.1, true);
    let o = run(&[&biased, &b]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("DIFFERENT"), "{}", stdout(&o));
    assert!(stdout(&o).contains("rejects"), "{}", stdout(&o));
    assert!(stderr(&o).contains("the images differ"), "{}", stderr(&o));
}

#[test]
fn json_and_the_heatmap() {
    let (dir, a, b) = files("json");
    let heat = dir.join("z.png");
    let o = vkrt(&[
        "compare",
        &a.display().to_string(),
        &b.display().to_string(),
        "--json",
        "--heatmap",
        &heat.display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["same"], true);
    assert_eq!(v["alpha"], 0.01);
    assert_eq!(v["tests"], 3 * (6 * 4 + 1));
    assert_eq!(v["test"]["noise"], "variance layer");
    let bias = v["detectable_bias"].as_f64().expect("a detectable bias");
    assert!(bias > 0.0 && bias < 0.2, "{bias}");
    let png = image::open(&heat).expect("heatmap").to_rgba8();
    assert_eq!(png.dimensions(), (W, H));
    let flip = dir.join("flip.png");
    let o = vkrt(&[
        "compare",
        &a.display().to_string(),
        &b.display().to_string(),
        "--heatmap",
        &flip.display().to_string(),
        "--heatmap-kind",
        "flip",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let flip = image::open(&flip).expect("flip map").to_rgba8();
    assert_eq!(flip.dimensions(), (W, H));
}

/// Each input that cannot be compared: exit 2, a message naming the file and what is wrong, and
/// no report.
#[test]
fn what_cannot_be_compared_exits_2_naming_the_file() {
    let (dir, a, b) = files("errors");
    let expect = |o: std::process::Output, parts: &[&str]| {
        assert_eq!(o.status.code(), Some(2), "{}{}", stdout(&o), stderr(&o));
        assert!(stdout(&o).is_empty(), "{}", stdout(&o));
        for p in parts {
            assert!(stderr(&o).contains(p), "{p:?} not in {}", stderr(&o));
        }
    };
    // Sizes.
    let small = dir.join("small.exr");
    write_exr(&small, 4, 4, &[0.5; 64], &meta()).expect("write");
    expect(
        run(&[&a, &small]),
        &["a.exr: is 48x32, but", "small.exr is 4x4"],
    );
    // Truncated.
    let cut = dir.join("cut.exr");
    let bytes = std::fs::read(&a).expect("read");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    expect(run(&[&cut, &b]), &["cut.exr"]);
    // Missing, and not an EXR at all.
    expect(run(&[&a, &dir.join("none.exr")]), &["none.exr"]);
    let text = dir.join("text.exr");
    std::fs::write(&text, "not an image").expect("write");
    expect(run(&[&text, &b]), &["text.exr"]);
    // Neither image has noise: nothing to test against.
    let bare_a = dir.join("bare_a.exr");
    let bare_b = dir.join("bare_b.exr");
    render(&bare_a, 5, 1.0, false);
    write_exr(&bare_b, W, H, &vec![0.5; (4 * W * H) as usize], &meta()).expect("write");
    // A test without variance against a reference without variance.
    expect(
        run(&[&bare_a, &bare_b]),
        &["bare_a.exr: has no variance layer (render it with --aov variance)"],
    );
    // Flags.
    let o = vkrt(&[
        "compare",
        &a.display().to_string(),
        &b.display().to_string(),
        "--alpha",
        "0",
    ]);
    expect(o, &["--alpha 0"]);
    let o = vkrt(&[
        "compare",
        &a.display().to_string(),
        &b.display().to_string(),
        "--block",
        "0",
    ]);
    expect(o, &["--block 0"]);
    let o = vkrt(&[
        "compare",
        &a.display().to_string(),
        &b.display().to_string(),
        "--reference-spp",
        "64",
    ]);
    expect(
        o,
        &["b.exr: has a variance layer of its own; --reference-spp"],
    );
}
