//! `vkrt merge PART.exr... -o OUT.exr`: the parts of one render, each a range of its sample
//! sequence (`render --samples A..B`, possibly cut short), combined by their sample counts
//! (`RenderState::merge`) into the image of all their samples, AOV layers included. Parts of
//! different renders, or holding the same sample twice, are refused naming the field or the
//! files; a gap in the samples is a warning (the image is then of fewer samples, and unbiased).

use super::args::MergeArgs;
use super::usage;
use std::collections::BTreeSet;
use std::ops::Range;
use vkrt::output::aov::Aov;
use vkrt::output::saved::part::{read_part, Part};
use vkrt::output::saved::record::{ranges_text, union, RenderRecord};
use vkrt::output::saved::state::RenderState;
use vkrt::output::{self, ExrLayer, ImageMeta, OutputFormat};

pub fn run(args: MergeArgs) -> anyhow::Result<()> {
    let mut outputs = Vec::new();
    for path in &args.outputs {
        let format = OutputFormat::from_path(path).map_err(|e| usage(e.to_string()))?;
        if outputs.iter().any(|(_, f)| *f == format) {
            return Err(usage(format!(
                "{}: a second output of the same format",
                path.display()
            )));
        }
        outputs.push((path.clone(), format));
    }
    if args.denoise {
        vkrt::denoise::available().map_err(|e| usage(format!("--denoise: {e}")))?;
    }
    let mut parts: Vec<Part> = Vec::with_capacity(args.parts.len());
    for path in &args.parts {
        if parts.iter().any(|p| p.path == *path) {
            return Err(usage(format!("{}: given twice", path.display())));
        }
        let part = read_part(path).map_err(|e| match e.is_content() {
            true => usage(e.to_string()),
            false => e.into(),
        })?;
        parts.push(part);
    }
    let first = &parts[0];
    for p in &parts[1..] {
        if let Some(m) = first.record.identity.mismatch(&p.record.identity) {
            return Err(usage(format!(
                "{}: {} is {}, but in {} it is {}: parts of different renders cannot be merged",
                p.path.display(),
                m.field,
                m.theirs,
                first.path.display(),
                m.ours
            )));
        }
    }
    // Which part each done range belongs to, for naming an overlap.
    let owners: Vec<(usize, Range<u32>)> = (parts.iter().enumerate())
        .flat_map(|(i, p)| p.record.done.iter().map(move |r| (i, r.clone())))
        .collect();
    let ranges: Vec<Range<u32>> = owners.iter().map(|(_, r)| r.clone()).collect();
    let done = union(&ranges).map_err(|(a, b)| {
        let (pa, ra) = &owners[a];
        let (pb, rb) = &owners[b];
        usage(format!(
            "{} holds samples {}..{} and {} holds {}..{}: they overlap, so some samples would count twice",
            parts[*pa].path.display(),
            ra.start,
            ra.end,
            parts[*pb].path.display(),
            rb.start,
            rb.end
        ))
    })?;
    let asked = (parts
        .iter()
        .map(|p| p.record.asked.start)
        .min()
        .unwrap_or(0))
        ..(parts.iter().map(|p| p.record.asked.end).max().unwrap_or(0));
    let missing = gaps(&asked, &done);
    if !missing.is_empty() {
        log::warn!(
            "the parts hold samples {} of {}..{}: {} missing (the merge is the image of the samples there are)",
            ranges_text(&done),
            asked.start,
            asked.end,
            ranges_text(&missing)
        );
    }
    if args.denoise && first.state.aovs.is_none() {
        return Err(usage(format!(
            "--denoise: {} has no AOV state (render the parts with --aov or --denoise)",
            first.path.display()
        )));
    }
    let states: Vec<&RenderState> = parts.iter().map(|p| &p.state).collect();
    // Adaptive parts weigh by the samples each was given, not by the counts their pixels took.
    let weights: Option<Vec<f64>> = (first.record.identity.adaptive != "off").then(|| {
        (parts.iter())
            .map(|p| p.record.samples_done().max(1) as f64)
            .collect()
    });
    let merged = RenderState::merge(&states, weights.as_deref())
        .map_err(|e| usage(format!("the parts: {e}")))?;
    let backends: BTreeSet<&str> = parts.iter().map(|p| p.record.backend.as_str()).collect();
    let record = RenderRecord {
        identity: first.record.identity.clone(),
        samples_per_dispatch: first.record.samples_per_dispatch,
        backend: backends.into_iter().collect::<Vec<_>>().join(" + "),
        asked,
        done,
    };
    let (w, h) = (merged.width, merged.height);
    // The AOV layers every part has.
    let aovs: Vec<Aov> = (first.aovs.iter().copied())
        .filter(|a| parts.iter().all(|p| p.aovs.contains(a)))
        .collect();
    let images = merged.aov_images();
    let mut layers: Vec<ExrLayer> = match &images {
        Some(images) => aovs.iter().map(|&a| images.layer(a)).collect(),
        None => Vec::new(),
    };
    let mut rgba = merged.beauty();
    let mut denoiser = String::new();
    if let (true, Some(images)) = (args.denoise, &images) {
        let clean = vkrt::denoise::denoise(w, h, &rgba, images)?;
        layers.push(vkrt::denoise::noisy_layer(&rgba));
        rgba = clean;
        denoiser = vkrt::denoise::DENOISER.into();
    }
    layers.push(merged.layer());
    let meta = ImageMeta {
        sampler: record.identity.sampler.clone(),
        spp: record.samples_done(),
        seed: record.identity.seed,
        scene: first.scene.clone(),
        max_depth: record.identity.max_depth,
        denoiser,
        attributes: record.attributes(),
    };
    for (path, format) in &outputs {
        match format {
            OutputFormat::Exr => output::write_exr_layers(path, w, h, &rgba, &layers, &meta)?,
            OutputFormat::Png => {
                output::write_png_rgba8(path, w, h, &output::tonemap_to_rgba8(&rgba))?
            }
        }
    }
    println!(
        "vkrt: merged {} parts: {} spp (samples {}) of '{}' at {w}x{h}; wrote {}",
        parts.len(),
        record.samples_done(),
        ranges_text(&record.done),
        first.scene,
        vkrt::output::paths_text(&outputs)
    );
    Ok(())
}

/// The parts of `asked` that `done` (sorted, disjoint) leaves out.
fn gaps(asked: &Range<u32>, done: &[Range<u32>]) -> Vec<Range<u32>> {
    let mut out = Vec::new();
    let mut at = asked.start;
    for r in done {
        if r.start > at {
            out.push(at..r.start);
        }
        at = at.max(r.end);
    }
    if at < asked.end {
        out.push(at..asked.end);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::gaps;

    #[test]
    fn gaps_are_what_the_parts_leave_out() {
        assert_eq!(gaps(&(0..32), std::slice::from_ref(&(0..32))), vec![]);
        assert_eq!(gaps(&(0..32), &[0..8, 16..24]), vec![8..16, 24..32]);
        assert_eq!(
            gaps(&(4..32), std::slice::from_ref(&(8..32))),
            vec![4..8; 1]
        );
    }
}
