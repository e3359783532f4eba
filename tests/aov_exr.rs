//! `vkrt render --aov`: the AOVs as layers of one EXR, read back with the `exr` crate and with
//! OpenImageIO's oiiotool (an independent reader: layer names, sizes and per-channel means must
//! agree), and bad uses of the flag refused with exit 2 before anything is rendered.

use crate::common;
use crate::common::strict;

use common::cli::{temp_dir, vkrt};
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// oiiotool's mean over the finite values of one channel of `file`, and its count of infinities.
fn oiio_stats(file: &Path, channel: &str) -> (f64, usize) {
    let out = Command::new("oiiotool")
        .arg(file)
        .args(["--ch", channel, "--printstats"])
        .output()
        .expect("run oiiotool");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "oiiotool --ch {channel}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let field = |name: &str| -> f64 {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no {name} in oiiotool's output:\n{text}"));
        line.trim_start()[name.len()..]
            .split_whitespace()
            .next()
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("cannot read {line:?}"))
    };
    (field("Stats Avg:"), field("Stats InfCount:") as usize)
}

#[test]
fn aov_layers_read_back_with_the_exr_crate_and_oiiotool() {
    const TEST: &str = "aov_layers_read_back_with_the_exr_crate_and_oiiotool";
    let Some(_gpu) = common::gpu(TEST) else {
        return;
    };
    let dir = temp_dir("layers");
    let exr = dir.join("cornell.exr");
    let out = vkrt(&[
        "render",
        "--width",
        "24",
        "--height",
        "16",
        "--spp",
        "4",
        "--aov",
        "albedo,normal,depth,position,variance,albedo",
        "-o",
        exr.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "vkrt render --aov failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = vkrt::output::read_exr_channels(&exr).expect("read the EXR");
    assert_eq!((file.width, file.height), (24, 16));
    let names: BTreeSet<&str> = file.channels.keys().map(String::as_str).collect();
    // The state that resumes and merges the render: samples per pixel and the AOVs' running state.
    let state: Vec<String> = std::iter::once("state.N".to_string())
        .chain(
            ["albedoDepth", "normalHits", "position", "moments"]
                .iter()
                .flat_map(|l| ["R", "G", "B", "A"].map(|c| format!("state.{l}.{c}"))),
        )
        .collect();
    let mut want: BTreeSet<&str> = [
        "R",
        "G",
        "B",
        "A",
        "Z",
        "albedo.R",
        "albedo.G",
        "albedo.B",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "position.X",
        "position.Y",
        "position.Z",
        "variance.R",
        "variance.G",
        "variance.B",
    ]
    .into();
    want.extend(state.iter().map(String::as_str));
    assert_eq!(names, want, "the EXR's channels");
    for (name, values) in &file.channels {
        assert_eq!(values.len(), 24 * 16, "channel {name}");
    }
    for key in ["albedo", "normal", "Z", "position", "variance"] {
        assert!(
            file.attributes.contains_key(&format!("vkrt.layer.{key}")),
            "no vkrt.layer.{key} attribute: {:?}",
            file.attributes.keys()
        );
    }
    // At this aspect the camera sees past the box's sides: depth is infinite there, and only there.
    let z = &file.channels["Z"];
    let missed = |i: usize| {
        ["normal.X", "normal.Y", "normal.Z"]
            .iter()
            .all(|c| file.channels[*c][i] == 0.0)
    };
    assert!(
        z.iter().any(|d| d.is_finite()) && z.iter().any(|d| d.is_infinite()),
        "depth"
    );
    for (i, d) in z.iter().enumerate() {
        assert_eq!(
            d.is_infinite(),
            missed(i),
            "pixel {i}: depth {d} where the normal says otherwise"
        );
    }
    assert!(
        file.channels["albedo.G"].iter().any(|a| *a > 0.1),
        "albedo is all dark"
    );

    if !strict::have("oiiotool") {
        strict::skip_or_fail(TEST, "OpenImageIO's oiiotool is not installed");
        return;
    }
    let info = Command::new("oiiotool")
        .args(["--info", "-v"])
        .arg(&exr)
        .output()
        .expect("run oiiotool");
    let info = String::from_utf8_lossy(&info.stdout);
    let words = info.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        words.contains(&format!("24 x 16, {} channel", want.len())),
        "oiiotool's size and channel count: {info}"
    );
    for name in &want {
        assert!(
            info.contains(name),
            "oiiotool does not list channel {name}:\n{info}"
        );
        let values = &file.channels[*name];
        let finite: Vec<f64> = values
            .iter()
            .filter(|v| v.is_finite())
            .map(|v| *v as f64)
            .collect();
        let ours = finite.iter().sum::<f64>() / finite.len() as f64;
        let (theirs, infinities) = oiio_stats(&exr, name);
        assert!(
            (ours - theirs).abs() <= 1e-5 * ours.abs().max(1.0),
            "channel {name}: mean {ours} read by the exr crate, {theirs} by oiiotool"
        );
        assert_eq!(
            infinities,
            values.len() - finite.len(),
            "channel {name}: infinities"
        );
    }
}

#[test]
fn aov_misuse_exits_2_before_rendering() {
    let dir = temp_dir("misuse");
    let png = dir.join("only.png");
    let exr = dir.join("x.exr");
    for (args, says) in [
        (
            vec!["--aov", "albedo", "-o", png.to_str().unwrap()],
            "-o FILE.exr",
        ),
        (
            vec![
                "--aov",
                "albedo",
                "--mode",
                "ao",
                "-o",
                exr.to_str().unwrap(),
            ],
            "--mode ao",
        ),
        (
            vec!["--aov", "albedo,shininess", "-o", exr.to_str().unwrap()],
            "shininess",
        ),
    ] {
        let mut all = vec!["render", "--width", "8", "--height", "8", "--spp", "1"];
        all.extend(args.iter().copied());
        let out = vkrt(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(says),
            "{args:?}: the message does not say {says:?}: {err}"
        );
        assert!(!png.exists() && !exr.exists(), "{args:?} wrote a file");
    }
}
