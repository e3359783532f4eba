//! A comparison written out: lines for a person, JSON for a program.

use super::verdict::{samples_text, POWER};
use super::{BlockTest, Comparison, Estimate, Noise};
use serde_json::{json, Value};

const CHANNELS: [&str; 3] = ["R", "G", "B"];

/// The worst tests a report lists.
pub const WORST: usize = 5;

fn samples(e: &Estimate) -> String {
    match &e.samples {
        None => "samples not recorded".into(),
        Some(s) => format!("{} spp", samples_text(s)),
    }
}

fn side(e: &Estimate, noise: &Noise) -> String {
    format!(
        "{} ({}x{}, {}, {}; noise: {})",
        e.path.display(),
        e.width,
        e.height,
        e.layer,
        samples(e),
        noise.describe()
    )
}

/// The smallest uniform bias caught at `POWER`, in words.
pub fn power_text(bias: Option<f64>) -> String {
    match bias {
        Some(b) => format!(
            "a uniform bias of {:.3}% would be caught with {:.0}% probability",
            100.0 * b,
            100.0 * POWER
        ),
        None => "no uniform bias up to 1000x would be caught: the images are too noisy".into(),
    }
}

/// The report for a person: the verdict first, then what it rests on.
pub fn text(c: &Comparison) -> String {
    let v = &c.verdict;
    let rejected = v.rejected().count();
    let mut out = vec![
        format!(
            "{}: {rejected} of {} tests reject",
            if v.same() { "SAME" } else { "DIFFERENT" },
            v.tests.len()
        ),
        format!("  test       {}", side(&c.test, &v.test_noise)),
        format!("  reference  {}", side(&c.reference, &v.reference_noise)),
        format!(
            "  tests      blocks of {0}x{0} and the whole image, per channel, at a family-wise \
             alpha of {1} (each at p < {2:.2e})",
            v.options.block, v.options.alpha, v.level
        ),
        format!("  power      {}", power_text(v.detectable_bias())),
        format!(
            "  relMSE     {:.4e} per pixel{}, {:.4e} global",
            c.relmse,
            match c.reference.variance.is_some() {
                true => " (the reference's noise taken away)",
                false => "",
            },
            c.relmse_global
        ),
        format!("  FLIP       {:.4}", c.flip),
        format!(
            "  luminance  {:.5} (test over reference)",
            c.luminance_ratio
        ),
    ];
    if v.pixels_left_out > 0 {
        out.push(format!(
            "  left out   {} pixels of unknown variance (fewer than 2 samples)",
            v.pixels_left_out
        ));
    }
    out.push("  worst".into());
    for t in v.worst(WORST) {
        let mark = if t.p < v.level { "rejects" } else { "       " };
        out.push(format!("    {mark} {}", t.describe()));
    }
    out.join("\n")
}

fn test_json(t: &BlockTest, level: f64) -> Value {
    json!({
        "region": if t.whole { json!("whole") } else {
            json!({"x": t.region.x, "y": t.region.y, "w": t.region.w, "h": t.region.h})
        },
        "channel": CHANNELS[t.channel],
        "pixels": t.pixels,
        "mean_test": t.mean_test,
        "mean_reference": t.mean_reference,
        "relative": t.relative(),
        "z": finite(t.z),
        "dof": finite(t.dof),
        "p": t.p,
        "rejects": t.p < level,
    })
}

/// JSON has no infinity: written as a string.
fn finite(x: f64) -> Value {
    match x.is_finite() {
        true => json!(x),
        false => json!(x.to_string()),
    }
}

/// The report as JSON.
pub fn json(c: &Comparison) -> Value {
    let v = &c.verdict;
    let side = |e: &Estimate, noise: &Noise| {
        json!({
            "path": e.path.display().to_string(),
            "width": e.width,
            "height": e.height,
            "layer": e.layer,
            "noise": match noise {
                Noise::Layer => "variance layer",
                Noise::Scaled { .. } => "scaled from the other image",
                Noise::Exact => "exact",
            },
        })
    };
    json!({
        "same": v.same(),
        "test": side(&c.test, &v.test_noise),
        "reference": side(&c.reference, &v.reference_noise),
        "alpha": v.options.alpha,
        "block": v.options.block,
        "tests": v.tests.len(),
        "rejected": v.rejected().count(),
        "level": v.level,
        "power": POWER,
        "detectable_bias": v.detectable_bias(),
        "relmse": c.relmse,
        "relmse_global": c.relmse_global,
        "flip": c.flip,
        "luminance_ratio": c.luminance_ratio,
        "pixels_left_out": v.pixels_left_out,
        "worst": v.worst(WORST).iter().map(|t| test_json(t, v.level)).collect::<Vec<_>>(),
    })
}
