//! Two renders compared: a statistical verdict on whether they estimate the same image, with
//! the numbers beside it. `vkrt compare`, `vkrt test` and the suite's own reference comparisons
//! all use this module.
//!
//! ```text
//! Estimate::read (EXR: mean, variance layer, samples) x2 -> verdict::verdict (block tests,
//! Sidak, power) + metrics (relMSE, FLIP, luminance) -> Comparison -> report (text, JSON),
//! heatmap (PNG)
//! ```

pub mod heatmap;
pub mod image;
pub mod metrics;
pub mod power;
pub mod report;
pub mod stats;
pub mod verdict;

#[cfg(test)]
mod tests;

pub use image::{Estimate, ImageError};
pub use verdict::{BlockTest, Noise, Options, Region, Verdict};

/// A verdict and the numbers a reader weighs it with.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub test: Estimate,
    pub reference: Estimate,
    pub verdict: Verdict,
    /// Per-pixel relMSE, less the reference's own noise where it is known.
    pub relmse: f64,
    /// The MSE over the reference's squared mean.
    pub relmse_global: f64,
    /// Mean LDR-FLIP of the test against the reference.
    pub flip: f64,
    /// The test's mean luminance over the reference's.
    pub luminance_ratio: f64,
}

/// Compares `test` with `reference`: an error (naming the file) for images of different sizes
/// or without the noise the verdict needs.
pub fn compare(
    test: Estimate,
    reference: Estimate,
    options: &Options,
) -> Result<Comparison, ImageError> {
    let verdict = verdict::verdict(&test, &reference, options)?;
    let relmse = metrics::relmse(&test.mean, &reference.mean, reference.variance.as_deref());
    let relmse_global = metrics::relmse_global(&test.mean, &reference.mean);
    let flip = metrics::flip(&reference.rgba(), &test.rgba(), test.width, test.height);
    let luminance_ratio = metrics::luminance_ratio(&test.mean, &reference.mean);
    Ok(Comparison {
        test,
        reference,
        verdict,
        relmse,
        relmse_global,
        flip,
        luminance_ratio,
    })
}
