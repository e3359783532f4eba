//! What `vkrt test` writes into its report folder: per case a reference | test | heatmap strip
//! (PNG), the test render (EXR), a Markdown summary, and JUnit XML for CI systems (GitHub
//! Actions, GitLab and Jenkins read it).

use std::path::Path;
use vkrt::compare::heatmap::{heatmap, HeatmapKind};
use vkrt::compare::{report, Comparison};
use vkrt::output::{tonemap_to_rgba8, write_png_rgba8};

/// One case's outcome.
pub struct Outcome {
    pub name: String,
    pub seconds: f64,
    pub result: Result<Comparison, String>,
}

impl Outcome {
    pub fn passed(&self) -> bool {
        matches!(&self.result, Ok(c) if c.verdict.same())
    }

    /// One line: the verdict, or the error.
    pub fn headline(&self) -> String {
        match &self.result {
            Ok(c) => report::text(c)
                .lines()
                .next()
                .unwrap_or_default()
                .to_string(),
            Err(e) => format!("ERROR: {e}"),
        }
    }
}

/// The reference, the test and the z heatmap side by side, with a 2-pixel gap.
pub fn write_strip(path: &Path, c: &Comparison) -> Result<(), String> {
    let (w, h) = (c.test.width as usize, c.test.height as usize);
    let gap = 2;
    let panels = [
        tonemap_to_rgba8(&c.reference.rgba()),
        tonemap_to_rgba8(&c.test.rgba()),
        heatmap(c, HeatmapKind::Z),
    ];
    let width = 3 * w + 2 * gap;
    let mut out = vec![255u8; 4 * width * h];
    for (k, panel) in panels.iter().enumerate() {
        for y in 0..h {
            let from = &panel[4 * y * w..4 * (y + 1) * w];
            let at = 4 * (y * width + k * (w + gap));
            out[at..at + 4 * w].copy_from_slice(from);
        }
    }
    write_png_rgba8(path, width as u32, h as u32, &out).map_err(|e| e.to_string())
}

fn percent(b: Option<f64>) -> String {
    b.map_or("none".into(), |b| format!("{:.2}%", 100.0 * b))
}

/// The Markdown summary: a table of the cases, then each case's report.
pub fn summary(manifest: &Path, outcomes: &[Outcome]) -> String {
    let failed = outcomes.iter().filter(|o| !o.passed()).count();
    let mut md = vec![
        format!("# vkrt test: {}", manifest.display()),
        String::new(),
        format!(
            "{} of {} cases passed.",
            outcomes.len() - failed,
            outcomes.len()
        ),
        String::new(),
        "| case | verdict | tests rejecting | detectable bias | relMSE | FLIP | luminance | seconds |"
            .into(),
        "|---|---|---|---|---|---|---|---|".into(),
    ];
    for o in outcomes {
        md.push(match &o.result {
            Ok(c) => format!(
                "| {} | {} | {} of {} | {} | {:.3e} | {:.4} | {:.4} | {:.1} |",
                o.name,
                if c.verdict.same() {
                    "same"
                } else {
                    "**different**"
                },
                c.verdict.rejected().count(),
                c.verdict.tests.len(),
                percent(c.verdict.detectable_bias()),
                c.relmse,
                c.flip,
                c.luminance_ratio,
                o.seconds
            ),
            Err(e) => format!(
                "| {} | **error** | {e} | | | | | {:.1} |",
                o.name, o.seconds
            ),
        });
    }
    for o in outcomes {
        md.push(String::new());
        md.push(format!("## {}", o.name));
        md.push(String::new());
        match &o.result {
            Ok(c) => {
                md.push(format!("![reference, test, z]({}.png)", o.name));
                md.push(String::new());
                md.push("```text".into());
                md.push(report::text(c));
                md.push("```".into());
            }
            Err(e) => md.push(format!("Error: {e}")),
        }
    }
    md.join("\n") + "\n"
}

fn xml(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '&' => "&amp;".into(),
            '<' => "&lt;".into(),
            '>' => "&gt;".into(),
            '"' => "&quot;".into(),
            '\'' => "&apos;".into(),
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\t' | '\r') => String::new(),
            c => c.to_string(),
        })
        .collect()
}

/// JUnit XML: one testsuite of the manifest's cases; a differing case is a failure, one that
/// could not be rendered or compared an error.
pub fn junit(manifest: &Path, outcomes: &[Outcome]) -> String {
    let stem = manifest
        .file_stem()
        .map_or("manifest".into(), |s| s.to_string_lossy().into_owned());
    let failures = (outcomes.iter())
        .filter(|o| matches!(&o.result, Ok(c) if !c.verdict.same()))
        .count();
    let errors = outcomes.iter().filter(|o| o.result.is_err()).count();
    let time: f64 = outcomes.iter().map(|o| o.seconds).sum();
    let mut x = vec![
        r#"<?xml version="1.0" encoding="UTF-8"?>"#.to_string(),
        format!(
            r#"<testsuites name="vkrt test" tests="{}" failures="{failures}" errors="{errors}" time="{time:.3}">"#,
            outcomes.len()
        ),
        format!(
            r#"  <testsuite name="{}" tests="{}" failures="{failures}" errors="{errors}" time="{time:.3}">"#,
            xml(&stem),
            outcomes.len()
        ),
    ];
    for o in outcomes {
        x.push(format!(
            r#"    <testcase classname="vkrt.{}" name="{}" time="{:.3}">"#,
            xml(&stem),
            xml(&o.name),
            o.seconds
        ));
        match &o.result {
            Ok(c) if c.verdict.same() => {
                x.push(format!(
                    "      <system-out>{}</system-out>",
                    xml(&report::text(c))
                ));
            }
            Ok(c) => x.push(format!(
                r#"      <failure message="{}" type="different">{}</failure>"#,
                xml(&o.headline()),
                xml(&report::text(c))
            )),
            Err(e) => x.push(format!(
                r#"      <error message="{}" type="error">{}</error>"#,
                xml(e),
                xml(e)
            )),
        }
        x.push("    </testcase>".into());
    }
    x.push("  </testsuite>".into());
    x.push("</testsuites>".into());
    x.join("\n") + "\n"
}
