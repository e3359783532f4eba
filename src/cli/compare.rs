//! `vkrt compare TEST.exr REF.exr`: the verdict of `vkrt::compare` on two EXRs, as text or JSON,
//! with an optional heatmap. Exit 0 when they estimate the same image, 1 when they differ
//! ([`Different`]), 2 for anything that keeps them from being compared (usage errors, files that
//! cannot be read, images of different sizes).

use super::args::CompareArgs;
use super::usage;
use vkrt::compare::{compare, heatmap, report, Estimate, Options};

/// The images differ: exit 1, after the report.
#[derive(Debug)]
pub struct Different;

impl std::fmt::Display for Different {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the images differ")
    }
}
impl std::error::Error for Different {}

/// The options as given, or a usage error naming the flag.
pub fn options(alpha: f64, block: u32, reference_spp: Option<f64>) -> anyhow::Result<Options> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(usage(format!("--alpha {alpha}: not between 0 and 1")));
    }
    if block == 0 {
        return Err(usage("--block 0: a block is at least one pixel"));
    }
    if let Some(s) = reference_spp.filter(|s| !(s.is_finite() && *s >= 1.0)) {
        return Err(usage(format!(
            "--reference-spp {s}: not a sample count of at least 1"
        )));
    }
    Ok(Options {
        alpha,
        block,
        reference_spp,
    })
}

pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let options = options(args.alpha, args.block, args.reference_spp)?;
    let read = |p: &std::path::Path| Estimate::read(p).map_err(|e| usage(e.to_string()));
    let (test, reference) = (read(&args.test)?, read(&args.reference)?);
    let c = compare(test, reference, &options).map_err(|e| usage(e.to_string()))?;
    if let Some(path) = &args.heatmap {
        let rgba = heatmap::heatmap(&c, args.heatmap_kind);
        vkrt::output::write_png_rgba8(path, c.test.width, c.test.height, &rgba)
            .map_err(|e| usage(e.to_string()))?;
    }
    match args.json {
        true => println!("{:#}", report::json(&c)),
        false => println!("{}", report::text(&c)),
    }
    match c.verdict.same() {
        true => Ok(()),
        false => Err(Different.into()),
    }
}
