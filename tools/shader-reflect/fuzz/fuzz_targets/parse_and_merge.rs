//! Bytes -> one to three SPIR-V modules -> reflect, merge, check, and every output format.
//! Any panic or abort is a bug: malformed input must come back as a `ReflectError`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&count, rest)) = data.split_first() else {
        return;
    };
    let modules = split(rest, usize::from(count % 3) + 1);
    let inputs: Vec<(&str, &[u8])> = modules.iter().map(|m| ("fuzz.spv", *m)).collect();
    if let Ok(layout) = shader_reflect::reflect_pipeline(&inputs) {
        let _ = shader_reflect::check_conventions(&layout, "fuzz");
        let _ = shader_reflect::to_json(&layout);
        let _ = shader_reflect::to_text(&layout, "fuzz");
        let _ = shader_reflect::to_rust(&layout);
        let blocks: Vec<_> = layout.blocks.iter().map(|b| &b.block).collect();
        let _ = shader_reflect::rust_blocks(&blocks);
    }
});

/// `n` pieces of whole words (the last takes the rest), so each piece can be a valid module.
fn split(data: &[u8], n: usize) -> Vec<&[u8]> {
    let piece = (data.len() / n) & !3;
    let mut out = Vec::with_capacity(n);
    let mut rest = data;
    for _ in 1..n {
        let (a, b) = rest.split_at(piece.min(rest.len()));
        out.push(a);
        rest = b;
    }
    out.push(rest);
    out
}
