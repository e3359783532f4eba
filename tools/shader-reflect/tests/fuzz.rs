//! A mutation fuzzer that runs on stable Rust (cargo-fuzz, in fuzz/, needs nightly). Seeds are
//! the fixture shaders compiled to SPIR-V; each iteration mutates one to three of them (bit and
//! byte flips, interesting words, instruction-length fields, truncation, splices, inserted and
//! deleted words) and runs the whole parse-and-merge path plus every output. A panic is a
//! failure; an abort (stack overflow, allocation failure) kills the run, so the input being run
//! is kept in $CARGO_TARGET_TMPDIR/fuzz-current.spv for the post-mortem.
//!
//! `FUZZ_SECS=600 cargo test -p shader-reflect --test fuzz -- --ignored --nocapture`

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// xorshift64*: deterministic per seed, so a failure can be replayed with FUZZ_SEED.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const INTERESTING: [u32; 12] = [
    0,
    1,
    2,
    3,
    4,
    0xff,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0x0723_0203,
    0x0001_0000,
];

fn mutate(rng: &mut Rng, seeds: &[Vec<u32>], words: &mut Vec<u32>) {
    for _ in 0..1 + rng.below(4) {
        if words.is_empty() {
            words.push(rng.next() as u32);
        }
        let at = rng.below(words.len());
        match rng.below(10) {
            0 => words[at] ^= 1 << rng.below(32),
            1 => {
                let shift = 8 * rng.below(4);
                words[at] = (words[at] & !(0xff << shift)) | ((rng.next() as u32 & 0xff) << shift)
            }
            2 => words[at] = INTERESTING[rng.below(INTERESTING.len())],
            // The word count of an instruction (high half) or its opcode (low half).
            3 => words[at] = (words[at] & 0xffff) | ((rng.below(40) as u32) << 16),
            4 => words[at] = (words[at] & 0xffff_0000) | rng.below(400) as u32,
            5 => words.truncate(at),
            6 => {
                let other = &seeds[rng.below(seeds.len())];
                let from = rng.below(other.len());
                let len = rng.below(64).min(other.len() - from);
                words.splice(at..at, other[from..from + len].iter().copied());
            }
            7 => {
                let len = rng.below(8).min(words.len() - at);
                words.drain(at..at + len);
            }
            8 => words.insert(at, rng.next() as u32),
            _ => words[at] = words[at].wrapping_add(rng.below(9) as u32).wrapping_sub(4),
        }
    }
}

fn seeds() -> Vec<Vec<u32>> {
    let reflect = [
        "descriptors.comp",
        "input_attachment.frag",
        "rt.rgen",
        "rt.rmiss",
        "rt.rchit",
        "rt.rahit",
    ];
    let fixtures = [
        "trace.comp",
        "textured.frag",
        "spec_size.comp",
        "indirect_use.comp",
        "hit.rchit",
    ];
    reflect
        .iter()
        .map(|f| common::compile_reflect_fixture(f))
        .chain(fixtures.iter().map(|f| common::compile(f)))
        .collect()
}

fn run_all(modules: &[Vec<u8>]) {
    let inputs: Vec<(&str, &[u8])> = modules.iter().map(|m| ("fuzz.spv", m.as_slice())).collect();
    if let Ok(layout) = shader_reflect::reflect_pipeline(&inputs) {
        let _ = shader_reflect::check_conventions(&layout, "fuzz");
        let _ = shader_reflect::to_json(&layout);
        let _ = shader_reflect::to_text(&layout, "fuzz");
        let _ = shader_reflect::to_rust(&layout);
        let blocks: Vec<_> = layout.blocks.iter().map(|b| &b.block).collect();
        let _ = shader_reflect::rust_blocks(&blocks);
    }
}

/// `$CARGO_TARGET_TMPDIR/NAME.I.spv` for each module I, to replay with the CLI.
fn save(name: &str, modules: &[Vec<u8>]) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    for (i, m) in modules.iter().enumerate() {
        let _ = std::fs::write(dir.join(format!("{name}.{i}.spv")), m);
    }
}

fn bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

#[test]
#[ignore = "runs for FUZZ_SECS seconds (default 10); see the file header"]
fn fuzz_parse_and_merge() {
    let secs: u64 = std::env::var("FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let seed: u64 = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed);
    let seeds = seeds();
    let current = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-current");
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = Rng(seed | 1);
    let (start, limit) = (Instant::now(), Duration::from_secs(secs));
    let (mut iterations, mut ok, mut panics, mut slow) = (0u64, 0u64, Vec::new(), Vec::new());
    while start.elapsed() < limit {
        let n = 1 + rng.below(3);
        let mut modules = Vec::with_capacity(n);
        for _ in 0..n {
            let mut words = seeds[rng.below(seeds.len())].clone();
            mutate(&mut rng, &seeds, &mut words);
            let mut b = bytes(&words);
            // Now and then a length that is not whole words.
            if rng.below(50) == 0 {
                b.truncate(rng.below(b.len() + 1));
            }
            modules.push(b);
        }
        for (i, m) in modules.iter().enumerate() {
            let _ = std::fs::write(current.with_extension(format!("{i}.spv")), m);
        }
        iterations += 1;
        let began = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| run_all(&modules)));
        if began.elapsed() > Duration::from_secs(1) {
            let name = format!("fuzz-slow-{}", slow.len());
            save(&name, &modules);
            slow.push(format!("{name}: {:.1} s", began.elapsed().as_secs_f64()));
        }
        match result {
            Ok(()) => ok += 1,
            Err(e) => {
                let message = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                let name = format!("fuzz-panic-{}", panics.len());
                save(&name, &modules);
                panics.push(format!("{message} ({name})"));
            }
        }
    }
    let _ = std::panic::take_hook();
    println!(
        "fuzz: {iterations} iterations in {:.0} s (seed {seed}), {ok} without panic, {} panics, \
         {} over 1 s",
        start.elapsed().as_secs_f64(),
        panics.len(),
        slow.len()
    );
    for s in &slow {
        println!("slow: {s}");
    }
    panics.sort();
    panics.dedup_by(|a, b| a.split(" (").next() == b.split(" (").next());
    assert!(panics.is_empty(), "distinct panics:\n{}", panics.join("\n"));
    assert!(slow.is_empty(), "inputs over 1 s: {slow:?}");
}
