//! Mutation fuzzing of everything a scene file reaches: glTF JSON, GLB containers, binary
//! buffers, PNG/JPEG textures and EXR/HDR environment maps, through import
//! (`vkrt::scene::load::load`) and, when import succeeds, upload (`SceneGpu::upload`).
//!
//! Seeds are the real models in `tests/data/models/` (Beacon as .gltf and .glb, with JPEG and PNG
//! textures; Suzanne), the test scenes in `tests/data/` (their .gltf, .bin and .exr files), two
//! compressed Khronos variants from `tests/data/khronos/` (meshopt, KTX2, Draco) and a small
//! generated HDR.
//! A case mutates one of a seed's files (the JSON by its structure: deleted, duplicated and
//! retyped members, out-of-range indices, huge counts, negative and overflowing numbers, deep
//! nesting; buffers by bit flips, truncation and extension; images by their headers' fields,
//! their chunk lengths and their compressed data) and must end in `Ok` or a clean `Err` whose
//! message names the file. A panic, an abort, a case over the time limit, a validation message,
//! or memory far beyond the input's size is a finding.
//!
//! The ignored test `gltf_fuzz` is a supervisor: it runs the cases in a child process (this test
//! binary again, running `fuzz_worker`), which writes each case's files to `<dir>/current/`
//! before running it and reports it on stdout. A case that kills the child (abort, stack
//! overflow, an allocation the counting allocator below refuses) or stops reporting for
//! `VKRT_FUZZ_CASE_SECONDS` is saved by the supervisor to `<dir>/findings/`, which restarts the
//! child at the next case; findings the child survives (panics, unclean errors, validation
//! messages, memory) it saves itself. Every case is a pure function of (seed, case number), so
//!
//! `VKRT_FUZZ_SEED=S VKRT_FUZZ_CASE=N cargo test --test gltf_fuzz -- --ignored --nocapture gltf_fuzz`
//!
//! reruns case N of seed S alone. A long run:
//!
//! `VKRT_FUZZ_SECONDS=3600 VKRT_FUZZ_SEED=1 cargo test --test gltf_fuzz -- --ignored --nocapture gltf_fuzz`
//!
//! (`VKRT_FUZZ_SECONDS` defaults to 3600; the seed, when not given, comes from the clock and is
//! printed; `VKRT_FUZZ_DIR` moves the work directory from `$CARGO_TARGET_TMPDIR/gltf-fuzz-<pid>`,
//! per supervisor process so that two runs at once keep their own findings; it is printed.)
//! Findings, once fixed and minimised, go to `tests/data/fuzz/`, which the normal test
//! `fuzz_regressions` runs on every `cargo test`.

mod common;
#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use vkrt::scene::load::{load, SceneOptions};

// Memory accounting (tests/support/counting_alloc.rs): every Rust allocation is counted, and
// above a cap refused, so an allocation from a forged header is a recorded abort instead of the
// machine's memory.
#[global_allocator]
static ALLOCATOR: counting_alloc::Counting = counting_alloc::Counting;

/// Peak and largest allocation from now on.
fn reset_memory_counters() {
    counting_alloc::reset();
    // The kernel's peak resident set (VmHWM) too: it sees the Vulkan driver's allocations.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn status_kib(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    line[field.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()
}

// ---------------------------------------------------------------------------------------------
// Random numbers: xorshift64*, one stream per case from (seed, case).

struct Rng(u64);

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Rng {
    fn for_case(seed: u64, case: u64) -> Rng {
        Rng(splitmix(seed ^ splitmix(case)) | 1)
    }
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
    fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

// ---------------------------------------------------------------------------------------------
// Seeds.

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Gltf,
    Glb,
    Env,
}

#[derive(Clone, Debug)]
struct Seed {
    /// The file that is opened (scene or environment map).
    main: PathBuf,
    /// Every file the case directory gets (the main file first), by name.
    files: Vec<PathBuf>,
    kind: Kind,
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A .gltf with the buffers and images its URIs name (relative files only).
fn gltf_seed(path: PathBuf) -> Seed {
    let text = std::fs::read_to_string(&path).expect("seed glTF");
    let json: serde_json::Value = serde_json::from_str(&text).expect("seed JSON");
    let dir = path.parent().expect("seed dir").to_path_buf();
    let mut files = vec![path.clone()];
    for key in ["buffers", "images"] {
        for item in json[key].as_array().into_iter().flatten() {
            if let Some(uri) = item["uri"].as_str() {
                if !uri.starts_with("data:") {
                    let f = dir.join(uri);
                    if f.exists() && !files.contains(&f) {
                        files.push(f);
                    }
                }
            }
        }
    }
    Seed {
        main: path,
        files,
        kind: Kind::Gltf,
    }
}

/// A small Radiance HDR (the format has no seed in the repository), RLE-encoded as the image
/// crate writes it.
fn write_hdr_seed(path: &Path) {
    let (w, h) = (64usize, 32usize);
    let pixels: Vec<image::Rgb<f32>> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            image::Rgb([x / 8.0, y / 4.0, 0.25 + ((x + y) as usize % 3) as f32])
        })
        .collect();
    let file = std::fs::File::create(path).expect("hdr seed");
    image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file))
        .encode(&pixels, w, h)
        .expect("write hdr seed");
}

fn seeds(work: &Path) -> Vec<Seed> {
    let data = repo().join("tests/data");
    let models = data.join("models");
    let mut out = vec![
        gltf_seed(models.join("Beacon/Beacon.gltf")),
        gltf_seed(models.join("Suzanne/Suzanne.gltf")),
        gltf_seed(data.join("anisotropy/anisotropy.gltf")),
        gltf_seed(data.join("glass/glass.gltf")),
        // Compressed geometry and textures: meshopt views with filters, KTX2, Draco (a skin;
        // morph targets beside the stream).
        gltf_seed(data.join("khronos/RiggedFigure/glTF-Meshopt/RiggedFigure.gltf")),
        gltf_seed(data.join("khronos/CesiumMan/glTF/CesiumMan-KTX2-ETC1S.gltf")),
        gltf_seed(data.join("khronos/RiggedFigure/glTF-Draco/RiggedFigure.gltf")),
        gltf_seed(data.join("khronos/MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf")),
    ];
    let glb = models.join("Beacon/Beacon.glb");
    out.push(Seed {
        main: glb.clone(),
        files: vec![glb],
        kind: Kind::Glb,
    });
    let hdr = work.join("seed-sky.hdr");
    write_hdr_seed(&hdr);
    let mut envs = vec![
        data.join("furnace_32x32_8spp_seed7.exr"),
        data.join("cornell_32x32_8spp_seed7.exr"),
        data.join("glass/mitsuba_half_a.exr"),
        hdr,
    ];
    envs.retain(|p| p.exists());
    for e in envs {
        out.push(Seed {
            main: e.clone(),
            files: vec![e],
            kind: Kind::Env,
        });
    }
    out
}

// ---------------------------------------------------------------------------------------------
// JSON mutation, on a tree that keeps duplicate keys and numbers as written.

#[derive(Clone, Debug)]
enum J {
    Null,
    Bool(bool),
    Num(String),
    Str(String),
    Arr(Vec<J>),
    Obj(Vec<(String, J)>),
    /// Text written as it is (deep nesting, kept flat here so this code does not recurse).
    Raw(String),
}

impl J {
    fn from_value(v: &serde_json::Value) -> J {
        use serde_json::Value as V;
        match v {
            V::Null => J::Null,
            V::Bool(b) => J::Bool(*b),
            V::Number(n) => J::Num(n.to_string()),
            V::String(s) => J::Str(s.clone()),
            V::Array(a) => J::Arr(a.iter().map(J::from_value).collect()),
            V::Object(o) => J::Obj(
                o.iter()
                    .map(|(k, v)| (k.clone(), J::from_value(v)))
                    .collect(),
            ),
        }
    }

    fn write(&self, out: &mut String) {
        match self {
            J::Null => out.push_str("null"),
            J::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
            J::Num(n) | J::Raw(n) => out.push_str(n),
            J::Str(s) => out.push_str(&serde_json::to_string(s).unwrap_or_default()),
            J::Arr(a) => {
                out.push('[');
                for (i, v) in a.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    v.write(out);
                }
                out.push(']');
            }
            J::Obj(o) => {
                out.push('{');
                for (i, (k, v)) in o.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push_str(&serde_json::to_string(k).unwrap_or_default());
                    out.push(':');
                    v.write(out);
                }
                out.push('}');
            }
        }
    }

    fn children_mut(&mut self) -> Vec<&mut J> {
        match self {
            J::Arr(a) => a.iter_mut().collect(),
            J::Obj(o) => o.iter_mut().map(|(_, v)| v).collect(),
            _ => Vec::new(),
        }
    }

    fn len(&self) -> usize {
        match self {
            J::Arr(a) => a.len(),
            J::Obj(o) => o.len(),
            _ => 0,
        }
    }
}

/// Every node's path (child positions from the root) with the key it sits under.
fn json_paths(j: &J) -> Vec<(Vec<usize>, String)> {
    fn walk(j: &J, path: &mut Vec<usize>, key: &str, out: &mut Vec<(Vec<usize>, String)>) {
        out.push((path.clone(), key.to_string()));
        match j {
            J::Arr(a) => {
                for (i, v) in a.iter().enumerate() {
                    path.push(i);
                    walk(v, path, key, out);
                    path.pop();
                }
            }
            J::Obj(o) => {
                for (i, (k, v)) in o.iter().enumerate() {
                    path.push(i);
                    walk(v, path, k, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(j, &mut Vec::new(), "", &mut out);
    out
}

fn at_mut<'a>(j: &'a mut J, path: &[usize]) -> Option<&'a mut J> {
    let mut node = j;
    for &i in path {
        node = node.children_mut().into_iter().nth(i)?;
    }
    Some(node)
}

const INDEX_KEYS: &[&str] = &[
    "buffer",
    "bufferView",
    "source",
    "sampler",
    "index",
    "mesh",
    "camera",
    "material",
    "indices",
    "POSITION",
    "NORMAL",
    "TANGENT",
    "TEXCOORD_0",
    "TEXCOORD_1",
    "COLOR_0",
    "children",
    "nodes",
    "scene",
    "light",
    "skin",
    "texCoord",
];
const COUNT_KEYS: &[&str] = &[
    "count",
    "byteLength",
    "byteOffset",
    "byteStride",
    "componentType",
    "mode",
    "magFilter",
    "minFilter",
    "wrapS",
    "wrapT",
];
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "4",
    "255",
    "256",
    "65535",
    "65536",
    "2147483647",
    "2147483648",
    "-2147483648",
    "4294967295",
    "4294967296",
    "9007199254740993",
    "18446744073709551615",
    "18446744073709551616",
    "1e308",
    "-1e308",
    "1e-320",
    "0.5",
    "-0.5",
    "1e999",
    "-1e999",
    "NaN",
    "Infinity",
    "-Infinity",
    "5120",
    "5121",
    "5122",
    "5123",
    "5125",
    "5126",
    "5124",
];
const STRINGS: &[&str] = &[
    "",
    "SCALAR",
    "VEC3",
    "MAT4",
    "MASK",
    "BLEND",
    "image/png",
    "image/jpeg",
    "image/webp",
    "data:",
    "data:application/octet-stream;base64,",
    "data:application/octet-stream;base64,AAAA====",
    "data:image/png;base64,iVBORw0KGgo=",
    "data:,%00%ff",
    "http://example.com/a.bin",
    "../../../../../../etc/passwd",
    "/dev/zero",
    "/proc/self/mem",
    ".",
    "%",
    "%zz",
    "nonexistent.bin",
    "\u{0}",
    "é",
    "2.0",
    "3.0",
    "1.99999999999999999999",
    "KHR_draco_mesh_compression",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_meshopt_compression",
    "image/ktx2",
    "ATTRIBUTES",
    "TRIANGLES",
    "INDICES",
    "OCTAHEDRAL",
    "QUATERNION",
    "EXPONENTIAL",
    "COLOR",
];

fn random_value(rng: &mut Rng) -> J {
    match rng.below(6) {
        0 => J::Null,
        1 => J::Bool(rng.chance(2)),
        2 => J::Num(rng.pick(NUMBERS).to_string()),
        3 => J::Str(rng.pick(STRINGS).to_string()),
        4 => J::Arr(
            (0..rng.below(5))
                .map(|_| J::Num(rng.below(4).to_string()))
                .collect(),
        ),
        _ => J::Obj(vec![("index".into(), J::Num(rng.below(4).to_string()))]),
    }
}

fn mutate_json(rng: &mut Rng, root: &mut J, log: &mut Vec<String>) {
    let paths = json_paths(root);
    let (path, key) = rng.pick(&paths).clone();
    let pick_other = |rng: &mut Rng| rng.pick(&paths).0.clone();
    let op = rng.below(16);
    // Operations on the node's parent: delete, duplicate, swap.
    if matches!(op, 0..=2) && !path.is_empty() {
        let (parent_path, last) = path.split_at(path.len() - 1);
        let i = last[0];
        let Some(parent) = at_mut(root, parent_path) else {
            return;
        };
        match (op, parent) {
            (0, J::Arr(a)) => {
                a.remove(i);
                log.push(format!("json: delete element {i} of {key}"));
            }
            (0, J::Obj(o)) => {
                let (k, _) = o.remove(i);
                log.push(format!("json: delete member {k}"));
            }
            (1, J::Arr(a)) => {
                let v = a[i].clone();
                a.insert(i, v);
                log.push(format!("json: duplicate element {i} of {key}"));
            }
            (1, J::Obj(o)) => {
                let (k, mut v) = o[i].clone();
                if rng.chance(2) {
                    v = random_value(rng);
                }
                o.insert(i + 1, (k.clone(), v));
                log.push(format!("json: duplicate key {k}"));
            }
            (_, J::Arr(a)) if a.len() > 1 => {
                let j = rng.below(a.len());
                a.swap(i, j);
                log.push(format!("json: swap elements {i} and {j} of {key}"));
            }
            _ => {}
        }
        return;
    }
    let source = {
        let other = pick_other(rng);
        at_mut(root, &other).cloned()
    };
    let Some(node) = at_mut(root, &path) else {
        return;
    };
    match op {
        3 | 4 => {
            let before = format!("{node:?}");
            *node = match node {
                J::Num(_) => J::Str(rng.pick(STRINGS).to_string()),
                J::Str(_) => J::Num(rng.pick(NUMBERS).to_string()),
                J::Arr(_) => match rng.below(3) {
                    0 => J::Obj(Vec::new()),
                    1 => J::Num("0".into()),
                    _ => J::Null,
                },
                J::Obj(_) => match rng.below(3) {
                    0 => J::Arr(Vec::new()),
                    1 => J::Str("x".into()),
                    _ => J::Bool(true),
                },
                _ => random_value(rng),
            };
            log.push(format!(
                "json: retype {key} ({}) to {node:?}",
                before.chars().take(40).collect::<String>()
            ));
        }
        5 | 6 => {
            let v = rng.pick(NUMBERS).to_string();
            log.push(format!("json: {key} = {v}"));
            *node = J::Num(v);
        }
        7 if INDEX_KEYS.contains(&key.as_str()) || COUNT_KEYS.contains(&key.as_str()) => {
            if let J::Num(n) = node {
                let old: i64 = n.parse().unwrap_or(0);
                let v = match rng.below(6) {
                    0 => old + 1,
                    1 => old - 1,
                    2 => old + 1 + rng.below(8) as i64,
                    3 => -old - 1,
                    4 => old.wrapping_mul(1 << (1 + rng.below(30))),
                    _ => 1 << rng.below(63),
                };
                log.push(format!("json: {key} {old} -> {v}"));
                *n = v.to_string();
            }
        }
        8 => {
            let depth = *rng.pick(&[32usize, 127, 128, 129, 1000, 100_000]);
            let mut inner = String::new();
            node.write(&mut inner);
            let (open, close) = if rng.chance(2) {
                ("[", "]")
            } else {
                ("{\"a\":", "}")
            };
            *node = J::Raw(format!(
                "{}{inner}{}",
                open.repeat(depth),
                close.repeat(depth)
            ));
            log.push(format!("json: {key} nested {depth} deep"));
        }
        9 => {
            if let Some(s) = source {
                log.push(format!("json: {key} replaced by another subtree"));
                *node = s;
            }
        }
        10 => {
            let v = match rng.below(4) {
                0 => rng.pick(STRINGS).to_string(),
                1 => "a".repeat(1 << rng.below(20)),
                2 => format!("{}%", rng.pick(STRINGS)),
                _ => {
                    let mut s: Vec<char> = match node {
                        J::Str(s) => s.chars().collect(),
                        _ => Vec::new(),
                    };
                    if !s.is_empty() {
                        let i = rng.below(s.len());
                        s[i] = char::from(rng.below(128) as u8);
                    }
                    s.into_iter().collect()
                }
            };
            log.push(format!("json: {key} = string of {} bytes", v.len()));
            *node = J::Str(v);
        }
        11 => {
            if let J::Obj(o) = node {
                let (k, v) = match rng.below(5) {
                    0 => (
                        "extensionsRequired",
                        J::Arr(vec![J::Str(rng.pick(STRINGS).to_string())]),
                    ),
                    1 => (
                        "extensions",
                        J::Obj(vec![(
                            rng.pick(&[
                                "KHR_materials_clearcoat",
                                "KHR_materials_sheen",
                                "KHR_materials_anisotropy",
                                "KHR_texture_transform",
                                "KHR_lights_punctual",
                                "KHR_materials_volume",
                            ])
                            .to_string(),
                            random_value(rng),
                        )]),
                    ),
                    2 => ("children", J::Arr(vec![J::Num(rng.below(4).to_string())])),
                    3 => ("sparse", J::Obj(vec![("count".into(), J::Num("1".into()))])),
                    _ => (*rng.pick(INDEX_KEYS), J::Num(rng.below(8).to_string())),
                };
                log.push(format!("json: add member {k}"));
                o.push((k.to_string(), v));
            }
        }
        12 => {
            // A long array (children of many nodes, many accessors).
            if let J::Arr(a) = node {
                if let Some(first) = a.first().cloned() {
                    let n = *rng.pick(&[100usize, 10_000, 200_000]);
                    a.extend(std::iter::repeat_n(first, n));
                    log.push(format!("json: {key} extended by {n} copies"));
                }
            }
        }
        _ => {
            *node = random_value(rng);
            log.push(format!("json: {key} = {node:?}"));
        }
    }
}

fn mutate_gltf_text(rng: &mut Rng, bytes: &[u8], log: &mut Vec<String>) -> Vec<u8> {
    if rng.chance(12) {
        // Now and then the text itself.
        let mut b = bytes.to_vec();
        mutate_bytes(rng, &mut b, log);
        return b;
    }
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(bytes) else {
        let mut b = bytes.to_vec();
        mutate_bytes(rng, &mut b, log);
        return b;
    };
    let mut j = J::from_value(&value);
    for _ in 0..1 + rng.below(4) {
        mutate_json(rng, &mut j, log);
    }
    let _ = j.len();
    let mut out = String::new();
    j.write(&mut out);
    out.into_bytes()
}

// ---------------------------------------------------------------------------------------------
// Byte-level mutations.

const U32S: &[u32] = &[
    0,
    1,
    2,
    0xff,
    0x100,
    0xffff,
    0x1_0000,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0xfffe,
    0x7fc0_0000, // NaN
    0x7f80_0000, // +inf
    0xff80_0000, // -inf
    0x7f7f_ffff, // f32::MAX
    0x0000_0001, // a denormal
    0x4b00_0000, // 2^23
];

fn mutate_bytes(rng: &mut Rng, b: &mut Vec<u8>, log: &mut Vec<String>) {
    for _ in 0..1 + rng.below(4) {
        if b.is_empty() {
            b.push(rng.next() as u8);
        }
        let at = rng.below(b.len());
        match rng.below(10) {
            0 | 1 => {
                b[at] ^= 1 << rng.below(8);
                log.push(format!("bytes: flip a bit at {at}"));
            }
            2 => {
                b[at] = *rng.pick(&[0u8, 0xff, 0x7f, 0x80, 1]);
                log.push(format!("bytes: byte {at} = {}", b[at]));
            }
            3 => {
                let at = at & !3;
                if at + 4 <= b.len() {
                    let v = *rng.pick(U32S);
                    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
                    log.push(format!("bytes: u32 at {at} = {v:#x}"));
                }
            }
            4 => {
                let len = match rng.below(3) {
                    0 => rng.below(b.len() + 1),
                    1 => b.len() / 2,
                    _ => b.len().saturating_sub(1 + rng.below(16)),
                };
                b.truncate(len);
                log.push(format!("bytes: truncate to {len}"));
                return;
            }
            5 => {
                let bits = rng.below(17);
                let n = 1 + rng.below(1 << bits);
                let zero = rng.chance(2);
                b.extend((0..n).map(|_| if zero { 0 } else { rng.next() as u8 }));
                log.push(format!("bytes: extend by {n}"));
            }
            6 => {
                let len = rng.below(256).min(b.len() - at);
                let chunk = b[at..at + len].to_vec();
                let to = rng.below(b.len());
                b.splice(to..to, chunk);
                log.push(format!("bytes: copy {len} bytes from {at} to {to}"));
            }
            7 => {
                let len = rng.below(64).min(b.len() - at);
                b.drain(at..at + len);
                log.push(format!("bytes: delete {len} at {at}"));
            }
            8 => {
                let n = 1 + rng.below(16);
                let ins: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                b.splice(at..at, ins);
                log.push(format!("bytes: insert {n} at {at}"));
            }
            _ => {
                let n = (1 + rng.below(32)).min(b.len() - at);
                for x in &mut b[at..at + n] {
                    *x = rng.next() as u8;
                }
                log.push(format!("bytes: randomise {n} at {at}"));
            }
        }
    }
}

const DIMENSIONS: &[u32] = &[
    0,
    1,
    2,
    7,
    16_383,
    16_384,
    16_385,
    32_768,
    65_535,
    65_536,
    1_000_000,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
];

/// PNG chunks as (offset of the length field, data length, type).
fn png_chunks(b: &[u8]) -> Vec<(usize, usize, [u8; 4])> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 12 <= b.len() {
        let len = u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize;
        let ty = [b[at + 4], b[at + 5], b[at + 6], b[at + 7]];
        out.push((at, len, ty));
        match at.checked_add(12 + len) {
            Some(next) if next <= b.len() => at = next,
            _ => break,
        }
    }
    out
}

fn fix_png_crc(b: &mut [u8], at: usize, len: usize) {
    if at + 12 + len <= b.len() {
        let crc = crc32fast::hash(&b[at + 4..at + 8 + len]);
        b[at + 8 + len..at + 12 + len].copy_from_slice(&crc.to_be_bytes());
    }
}

fn mutate_png(rng: &mut Rng, b: &mut Vec<u8>, log: &mut Vec<String>) {
    let chunks = png_chunks(b);
    let Some(&(ihdr, _, _)) = chunks.iter().find(|c| &c.2 == b"IHDR") else {
        return mutate_bytes(rng, b, log);
    };
    match rng.below(7) {
        0 | 1 => {
            let field = ihdr + 8 + 4 * rng.below(2);
            let v = if rng.chance(3) {
                let old = u32::from_be_bytes([b[field], b[field + 1], b[field + 2], b[field + 3]]);
                old.saturating_mul(1 << rng.below(12))
            } else {
                *rng.pick(DIMENSIONS)
            };
            b[field..field + 4].copy_from_slice(&v.to_be_bytes());
            log.push(format!(
                "png: IHDR {} = {v}",
                if field == ihdr + 8 { "width" } else { "height" }
            ));
            if !rng.chance(8) {
                fix_png_crc(b, ihdr, 13);
            }
        }
        2 => {
            let field = ihdr + 16 + rng.below(5);
            let v = *rng.pick(&[0u8, 1, 2, 3, 4, 6, 8, 16, 7, 255]);
            b[field] = v;
            log.push(format!("png: IHDR byte {} = {v}", field - ihdr - 8));
            fix_png_crc(b, ihdr, 13);
        }
        3 => {
            let &(at, _, ty) = rng.pick(&chunks);
            let v = *rng.pick(U32S);
            b[at..at + 4].copy_from_slice(&v.to_be_bytes());
            log.push(format!(
                "png: {} length = {v:#x}",
                String::from_utf8_lossy(&ty)
            ));
        }
        4 => {
            // Corrupt compressed data but keep the CRC right, so the inflater sees it.
            let idats: Vec<_> = chunks
                .iter()
                .filter(|c| &c.2 == b"IDAT" && c.1 > 0)
                .collect();
            if let Some(&&(at, len, _)) = idats.get(rng.below(idats.len().max(1))) {
                for _ in 0..1 + rng.below(8) {
                    let i = at + 8 + rng.below(len);
                    if i < b.len() {
                        b[i] ^= 1 << rng.below(8);
                    }
                }
                fix_png_crc(b, at, len);
                log.push(format!("png: IDAT at {at} corrupted, CRC fixed"));
            }
        }
        5 => {
            let &(at, len, ty) = rng.pick(&chunks);
            let end = (at + 12 + len).min(b.len());
            if rng.chance(2) {
                b.drain(at..end);
                log.push(format!(
                    "png: {} chunk removed",
                    String::from_utf8_lossy(&ty)
                ));
            } else {
                let copy = b[at..end].to_vec();
                b.splice(at..at, copy);
                log.push(format!(
                    "png: {} chunk duplicated",
                    String::from_utf8_lossy(&ty)
                ));
            }
        }
        _ => mutate_bytes(rng, b, log),
    }
}

/// JPEG segments as (offset of the marker, marker byte, segment length field).
fn jpeg_segments(b: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut at = 2;
    while at + 4 <= b.len() && b[at] == 0xff {
        let marker = b[at + 1];
        let len = u16::from_be_bytes([b[at + 2], b[at + 3]]) as usize;
        out.push((at, marker, len));
        if marker == 0xda {
            break;
        }
        at += 2 + len;
    }
    out
}

fn mutate_jpeg(rng: &mut Rng, b: &mut Vec<u8>, log: &mut Vec<String>) {
    let segments = jpeg_segments(b);
    let sof = segments
        .iter()
        .find(|s| matches!(s.1, 0xc0..=0xc3 | 0xc5..=0xc7 | 0xc9..=0xcb | 0xcd..=0xcf));
    let sos = segments.iter().find(|s| s.1 == 0xda);
    match (rng.below(7), sof) {
        (0 | 1, Some(&(at, _, _))) if at + 9 <= b.len() => {
            // SOF: precision, height, width, component count.
            let field = at + 5 + 2 * rng.below(2);
            let v = *rng.pick(&[0u16, 1, 8, 16_384, 16_385, 32_768, 65_535, 65_500]);
            b[field..field + 2].copy_from_slice(&v.to_be_bytes());
            log.push(format!(
                "jpeg: SOF {} = {v}",
                if field == at + 5 { "height" } else { "width" }
            ));
        }
        (2, Some(&(at, _, len))) if at + 2 + len <= b.len() && len > 8 => {
            let i = at + 4 + rng.below(len - 2);
            b[i] = *rng.pick(&[0u8, 1, 3, 4, 12, 16, 0x11, 0x22, 0x44, 0xff]);
            log.push(format!("jpeg: SOF byte {} = {}", i - at, b[i]));
        }
        (3, _) if !segments.is_empty() => {
            let &(at, marker, _) = rng.pick(&segments);
            let v = *rng.pick(&[0u16, 1, 2, 3, 0xffff, 0x8000]);
            b[at + 2..at + 4].copy_from_slice(&v.to_be_bytes());
            log.push(format!("jpeg: segment {marker:#x} length = {v}"));
        }
        (4, _) => {
            if let Some(&(at, _, len)) = sos {
                let data = at + 2 + len;
                if data < b.len() {
                    for _ in 0..1 + rng.below(16) {
                        let i = data + rng.below(b.len() - data);
                        b[i] = rng.next() as u8;
                    }
                    log.push("jpeg: scan data randomised".into());
                }
            }
        }
        (5, _) => {
            if let Some(&(at, _, len)) = sos {
                let data = at + 2 + len;
                let cut = data + rng.below(b.len().saturating_sub(data).max(1));
                b.truncate(cut.min(b.len()));
                log.push(format!("jpeg: truncated in the scan at {cut}"));
            }
        }
        _ => mutate_bytes(rng, b, log),
    }
}

fn mutate_hdr(rng: &mut Rng, b: &mut Vec<u8>, log: &mut Vec<String>) {
    // The resolution line follows the blank line that ends the header.
    let Some(blank) = b.windows(2).position(|w| w == b"\n\n") else {
        return mutate_bytes(rng, b, log);
    };
    let start = blank + 2;
    let Some(end) = b[start..]
        .iter()
        .position(|&c| c == b'\n')
        .map(|e| start + e)
    else {
        return mutate_bytes(rng, b, log);
    };
    match rng.below(5) {
        0 | 1 => {
            let line = String::from_utf8_lossy(&b[start..end]).into_owned();
            let mut parts: Vec<String> = line.split(' ').map(String::from).collect();
            if parts.len() == 4 {
                let i = if rng.chance(2) { 1 } else { 3 };
                parts[i] = rng
                    .pick(&[
                        "0",
                        "1",
                        "16385",
                        "65536",
                        "1000000",
                        "4294967295",
                        "99999999999999999999",
                        "-5",
                        "x",
                    ])
                    .to_string();
                if rng.chance(4) {
                    parts[0] = rng.pick(&["+Y", "-X", "+X", "-Z"]).to_string();
                }
                let new = parts.join(" ");
                log.push(format!("hdr: resolution line '{line}' -> '{new}'"));
                b.splice(start..end, new.into_bytes());
            }
        }
        2 => {
            let line = rng.pick(&[
                "FORMAT=32-bit_rle_xyze",
                "FORMAT=garbage",
                "EXPOSURE=0",
                "EXPOSURE=-1e400",
                "",
            ]);
            b.splice(blank..blank, format!("\n{line}").into_bytes());
            log.push(format!("hdr: header line '{line}' added"));
        }
        3 => {
            let cut = end + 1 + rng.below(b.len().saturating_sub(end + 1).max(1));
            b.truncate(cut.min(b.len()));
            log.push(format!("hdr: truncated at {cut}"));
        }
        _ => mutate_bytes(rng, b, log),
    }
}

/// EXR header attributes as (name, type, offset of the size field, size).
fn exr_attributes(b: &[u8]) -> Vec<(String, String, usize, usize)> {
    let mut out = Vec::new();
    let mut at = 8;
    let cstr = |at: usize| -> Option<(String, usize)> {
        let end = at + b.get(at..)?.iter().position(|&c| c == 0)?;
        Some((String::from_utf8_lossy(&b[at..end]).into_owned(), end + 1))
    };
    while at < b.len() && b[at] != 0 {
        let Some((name, next)) = cstr(at) else { break };
        let Some((ty, next)) = cstr(next) else { break };
        if next + 4 > b.len() {
            break;
        }
        let size = u32::from_le_bytes([b[next], b[next + 1], b[next + 2], b[next + 3]]) as usize;
        out.push((name, ty, next, size));
        at = next + 4 + size;
    }
    out
}

fn mutate_exr(rng: &mut Rng, b: &mut Vec<u8>, log: &mut Vec<String>) {
    let attributes = exr_attributes(b);
    let header_end = attributes.last().map_or(8, |a| a.2 + 4 + a.3 + 1);
    let find = |name: &str| attributes.iter().find(|a| a.0 == name).cloned();
    match rng.below(8) {
        0..=2 => {
            if let Some((name, _, at, 16)) = find(if rng.chance(4) {
                "displayWindow"
            } else {
                "dataWindow"
            }) {
                let field = at + 4 + 4 * rng.below(4);
                let v: i32 = *rng.pick(&[
                    0,
                    -1,
                    1,
                    16_383,
                    16_384,
                    999_999,
                    1_000_000,
                    i32::MAX,
                    i32::MIN,
                    i32::MAX - 1,
                    -1_000_000,
                ]);
                if field + 4 <= b.len() {
                    b[field..field + 4].copy_from_slice(&v.to_le_bytes());
                    log.push(format!("exr: {name}[{}] = {v}", (field - at - 4) / 4));
                }
            }
        }
        3 => {
            if let Some((_, _, at, _)) = find("compression") {
                if at + 4 < b.len() {
                    b[at + 4] = *rng.pick(&[0u8, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 255]);
                    log.push(format!("exr: compression = {}", b[at + 4]));
                }
            }
        }
        4 => {
            // A channel's pixel type or sampling, or an attribute's size.
            if let Some((_, _, at, size)) = find("channels") {
                if size > 4 {
                    let i = at + 4 + rng.below(size);
                    b[i] = *rng.pick(&[0u8, 1, 2, 3, 0xff, 0x7f]);
                    log.push(format!("exr: channels byte {} = {}", i - at - 4, b[i]));
                }
            } else if !attributes.is_empty() {
                let (name, _, at, _) = rng.pick(&attributes).clone();
                let v = *rng.pick(U32S);
                b[at..at + 4].copy_from_slice(&v.to_le_bytes());
                log.push(format!("exr: {name} size = {v:#x}"));
            }
        }
        5 => {
            if !attributes.is_empty() {
                let (name, _, at, _) = rng.pick(&attributes).clone();
                let v = *rng.pick(U32S);
                b[at..at + 4].copy_from_slice(&v.to_le_bytes());
                log.push(format!("exr: {name} size = {v:#x}"));
            }
        }
        6 => {
            // The offset table and the chunks after it.
            if header_end + 8 <= b.len() {
                let entries = (b.len() - header_end) / 8;
                let at = header_end + 8 * rng.below(entries.clamp(1, 64));
                if at + 8 <= b.len() {
                    let v: u64 = *rng.pick(&[
                        0,
                        1,
                        u64::MAX,
                        b.len() as u64,
                        (b.len() as u64).saturating_sub(4),
                        1 << 40,
                    ]);
                    b[at..at + 8].copy_from_slice(&v.to_le_bytes());
                    log.push(format!("exr: offset table entry at {at} = {v:#x}"));
                }
            }
        }
        _ => mutate_bytes(rng, b, log),
    }
}

fn mutate_image(rng: &mut Rng, b: &mut Vec<u8>, log: &mut Vec<String>) {
    if b.starts_with(b"\x89PNG") {
        mutate_png(rng, b, log)
    } else if b.starts_with(&[0xff, 0xd8]) {
        mutate_jpeg(rng, b, log)
    } else if b.starts_with(b"#?") {
        mutate_hdr(rng, b, log)
    } else if b.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        mutate_exr(rng, b, log)
    } else {
        mutate_bytes(rng, b, log)
    }
}

/// GLB: the JSON chunk by structure (rewriting the chunk and total lengths), the binary chunk as
/// bytes, or the container's own fields.
fn mutate_glb(rng: &mut Rng, b: &[u8], log: &mut Vec<String>) -> Vec<u8> {
    let u32_at = |at: usize| u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize;
    if b.len() < 20 {
        let mut out = b.to_vec();
        mutate_bytes(rng, &mut out, log);
        return out;
    }
    let json_len = u32_at(12);
    let json_end = 20 + json_len;
    if json_end > b.len() {
        let mut out = b.to_vec();
        mutate_bytes(rng, &mut out, log);
        return out;
    }
    let json = &b[20..json_end];
    let rest = &b[json_end..];
    match rng.below(4) {
        0 | 1 => {
            let mut text = mutate_gltf_text(rng, json, log);
            while !text.len().is_multiple_of(4) {
                text.push(b' ');
            }
            let mut out = Vec::with_capacity(b.len() + text.len());
            out.extend_from_slice(&b[..8]);
            out.extend_from_slice(&((20 + text.len() + rest.len()) as u32).to_le_bytes());
            out.extend_from_slice(&(text.len() as u32).to_le_bytes());
            out.extend_from_slice(b"JSON");
            out.extend_from_slice(&text);
            out.extend_from_slice(rest);
            out
        }
        2 => {
            // Bytes of the binary chunk (the mesh data and the embedded JPEGs).
            let mut out = b.to_vec();
            if rest.len() > 8 {
                let at = json_end + 8 + rng.below(rest.len() - 8);
                for _ in 0..1 + rng.below(8) {
                    let i = at + rng.below(4096).min(out.len() - at - 1);
                    out[i] ^= 1 << rng.below(8);
                }
                log.push(format!("glb: binary chunk bits flipped near {at}"));
            }
            out
        }
        _ => {
            let mut out = b.to_vec();
            let field = *rng.pick(&[4usize, 8, 12, 16, json_end, json_end + 4]);
            if field + 4 <= out.len() {
                let v = *rng.pick(U32S);
                out[field..field + 4].copy_from_slice(&v.to_le_bytes());
                log.push(format!("glb: u32 at {field} = {v:#x}"));
            } else {
                mutate_bytes(rng, &mut out, log);
            }
            out
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Cases.

struct Case {
    seed_index: usize,
    main: PathBuf,
    kind: Kind,
    mutated: String,
    log: Vec<String>,
    input_bytes: u64,
}

/// Writes case `n` into `dir` (emptied first): the seed's files, one of them mutated (the
/// others as symbolic links to the originals).
fn make_case(seeds: &[Seed], seed: u64, n: u64, dir: &Path) -> std::io::Result<Case> {
    let mut rng = Rng::for_case(seed, n);
    // Scenes three times in four (they reach the most code), environment maps the rest.
    let scenes: Vec<usize> = (0..seeds.len())
        .filter(|&i| seeds[i].kind != Kind::Env)
        .collect();
    let maps: Vec<usize> = (0..seeds.len())
        .filter(|&i| seeds[i].kind == Kind::Env)
        .collect();
    let seed_index = if maps.is_empty() || (!scenes.is_empty() && rng.below(4) != 0) {
        *rng.pick(&scenes)
    } else {
        *rng.pick(&maps)
    };
    let s = &seeds[seed_index];
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir)?;
    let target = match s.kind {
        // The JSON most often, then images, then buffers.
        Kind::Gltf => {
            let r = rng.below(10);
            let images: Vec<usize> = (1..s.files.len())
                .filter(|&i| !s.files[i].to_string_lossy().ends_with(".bin"))
                .collect();
            let bins: Vec<usize> = (1..s.files.len())
                .filter(|&i| s.files[i].to_string_lossy().ends_with(".bin"))
                .collect();
            if r < 5 || (images.is_empty() && bins.is_empty()) {
                0
            } else if r < 8 && !images.is_empty() {
                *rng.pick(&images)
            } else if !bins.is_empty() {
                *rng.pick(&bins)
            } else {
                0
            }
        }
        _ => 0,
    };
    let mut log = Vec::new();
    let mut input_bytes = 0u64;
    for (i, f) in s.files.iter().enumerate() {
        let name = f.file_name().expect("file name");
        let out = dir.join(name);
        if i == target {
            let original = std::fs::read(f)?;
            let bytes = match (s.kind, i) {
                (Kind::Gltf, 0) => mutate_gltf_text(&mut rng, &original, &mut log),
                (Kind::Glb, _) => mutate_glb(&mut rng, &original, &mut log),
                _ => {
                    let mut b = original.clone();
                    if f.to_string_lossy().ends_with(".bin") {
                        mutate_bytes(&mut rng, &mut b, &mut log);
                    } else {
                        mutate_image(&mut rng, &mut b, &mut log);
                    }
                    b
                }
            };
            input_bytes += bytes.len() as u64;
            std::fs::write(&out, &bytes)?;
        } else {
            input_bytes += std::fs::metadata(f).map_or(0, |m| m.len());
            std::os::unix::fs::symlink(f, &out)?;
        }
    }
    let main = dir.join(s.main.file_name().expect("main name"));
    let mutated = s.files[target]
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let case = Case {
        seed_index,
        main,
        kind: s.kind,
        mutated,
        log,
        input_bytes,
    };
    let describe = format!(
        "seed {seed} case {n}\nseed file {}\nmutated {}\n{}\n",
        s.main.display(),
        case.mutated,
        case.log.join("\n")
    );
    std::fs::write(dir.join("CASE.txt"), describe)?;
    Ok(case)
}

/// How a case ended when it did not crash or hang.
enum Outcome {
    Imported,
    Uploaded,
    /// A clean error (its message).
    Refused(String),
    Finding(String),
}

/// Memory a case may use beyond the process's baseline. Decoded images are legitimately much
/// larger than their files: the importer lets a file claim as many pixels as its format could
/// encode in its bytes (deflate's 1032:1 at most), and a texture costs several copies (decoded,
/// RGBA, mips, the upload's), so the allowance is a fixed 1.5 GiB plus 1100 bytes a byte of
/// input. It catches what matters: a small file claiming a huge image.
fn memory_allowance(input_bytes: u64) -> u64 {
    (1536 << 20) + 1100 * input_bytes
}

/// Imports (and uploads) one case; the scene, or the environment map over the Cornell box.
fn run_one(gpu: Option<&common::GpuTest>, main: &Path, kind: Kind, input_bytes: u64) -> Outcome {
    let main_str = main.to_string_lossy().into_owned();
    let options = match kind {
        Kind::Env => SceneOptions {
            env: Some(&main_str),
            ..SceneOptions::new(None, 1.0)
        },
        _ => SceneOptions::new(Some(&main_str), 1.0),
    };
    let file_name = main
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let validation_before = gpu.map_or(0, |g| g.ctx.validation_messages().len());
    let base_live = counting_alloc::live() as u64;
    let base_rss = status_kib("VmRSS:").unwrap_or(0) * 1024;
    reset_memory_counters();
    let mut outcome = match load(&options) {
        Err(e) => {
            let message = e.to_string();
            if !message.contains(&file_name) {
                Outcome::Finding(format!(
                    "unclean error (does not name {file_name}): {message}"
                ))
            } else if e.is_usage() {
                Outcome::Finding(format!(
                    "a broken file reported as a usage error: {message}"
                ))
            } else {
                Outcome::Refused(message)
            }
        }
        Ok(loaded) => match gpu {
            None => Outcome::Imported,
            Some(g) => match vkrt::render::SceneGpu::upload(&g.ctx, &loaded.scene) {
                Ok(_) => Outcome::Uploaded,
                Err(e) => {
                    let message = e.to_string();
                    let scene = &loaded.scene.name;
                    let named = message.contains(&file_name)
                        || (!scene.is_empty() && message.contains(scene.as_str()))
                        || (kind == Kind::Env && message.contains("environment"));
                    if named {
                        Outcome::Refused(format!("upload: {message}"))
                    } else {
                        Outcome::Finding(format!("upload error naming no file: {message}"))
                    }
                }
            },
        },
    };
    let peak = (counting_alloc::peak() as u64).saturating_sub(base_live);
    let largest = counting_alloc::largest() as u64;
    let rss = (status_kib("VmHWM:").unwrap_or(0) * 1024).saturating_sub(base_rss);
    let allowance = memory_allowance(input_bytes);
    if !matches!(outcome, Outcome::Finding(_)) && (peak > allowance || rss > allowance) {
        outcome = Outcome::Finding(format!(
            "memory: {} MiB peak allocated, {} MiB largest allocation, {} MiB peak resident growth, for {} KiB of input (allowance {} MiB)",
            peak >> 20,
            largest >> 20,
            rss >> 20,
            input_bytes >> 10,
            allowance >> 20
        ));
    }
    if let Some(g) = gpu {
        let messages = g.ctx.validation_messages();
        if messages.len() > validation_before && !matches!(outcome, Outcome::Finding(_)) {
            outcome = Outcome::Finding(format!(
                "validation: {}",
                messages[validation_before..].join(" | ")
            ));
        }
    }
    outcome
}

fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "a panic".into())
}

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|s| s.trim().parse().ok())
}

/// The supervisor's (its children get it through VKRT_FUZZ_DIR).
fn work_dir() -> PathBuf {
    std::env::var_os("VKRT_FUZZ_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("gltf-fuzz-{}", std::process::id()))
        })
}

/// Copies a case directory (following links) to `findings/NAME`, with the reason.
fn save_finding(work: &Path, name: &str, reason: &str) {
    let from = work.join("current");
    let to = work.join("findings").join(name);
    let _ = std::fs::create_dir_all(&to);
    for entry in std::fs::read_dir(&from).into_iter().flatten().flatten() {
        let _ = std::fs::copy(entry.path(), to.join(entry.file_name()));
    }
    let _ = std::fs::write(to.join("FINDING.txt"), format!("{reason}\n"));
}

/// The child: runs cases from VKRT_FUZZ_FIRST_CASE until VKRT_FUZZ_DEADLINE (Unix seconds) or
/// VKRT_FUZZ_LAST_CASE, one line on stdout as each starts and ends.
#[test]
#[ignore = "the child process of gltf_fuzz; does nothing on its own"]
fn fuzz_worker() {
    if std::env::var_os("VKRT_FUZZ_WORKER").is_none() {
        return;
    }
    let seed = env_u64("VKRT_FUZZ_SEED").expect("VKRT_FUZZ_SEED");
    let first = env_u64("VKRT_FUZZ_FIRST_CASE").unwrap_or(0);
    let last = env_u64("VKRT_FUZZ_LAST_CASE").unwrap_or(u64::MAX);
    let deadline = env_u64("VKRT_FUZZ_DEADLINE").unwrap_or(u64::MAX);
    let cap_mb = env_u64("VKRT_FUZZ_ALLOC_CAP_MB").unwrap_or(6144);
    let work = work_dir();
    std::fs::create_dir_all(&work).expect("work dir");
    let seeds = seeds(&work);
    let gpu_owned = common::gpu("gltf_fuzz");
    let gpu = gpu_owned.as_ref();
    // Cases report their own panics; the default hook's backtraces would flood the log.
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(std::io::stderr(), "gltf_fuzz: panic: {info}");
    }));
    counting_alloc::set_caps(
        (cap_mb << 20) as usize,
        (cap_mb << 20) as usize,
        b"gltf_fuzz: allocation refused: over VKRT_FUZZ_ALLOC_CAP_MB\n",
    );
    let current = work.join("current");
    let mut out = std::io::stdout();
    for n in first..=last {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        if now >= deadline {
            break;
        }
        let case = match make_case(&seeds, seed, n, &current) {
            Ok(c) => c,
            Err(e) => panic!("cannot write case {n}: {e}"),
        };
        let _ = writeln!(out, "START {n} {}", case.seed_index);
        let _ = out.flush();
        let began = Instant::now();
        let (main, kind, bytes) = (case.main.clone(), case.kind, case.input_bytes);
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_one(gpu, &main, kind, bytes)
        }))
        .unwrap_or_else(|e| Outcome::Finding(format!("panic: {}", panic_message(&*e))));
        let ms = began.elapsed().as_millis();
        let line = match &outcome {
            Outcome::Imported => "imported".to_string(),
            Outcome::Uploaded => "uploaded".to_string(),
            Outcome::Refused(m) => format!("refused {}", m.replace('\n', " ")),
            Outcome::Finding(m) => {
                let reason = format!("{m}\n\n{}", case.log.join("\n"));
                save_finding(&work, &format!("case-{n}"), &reason);
                format!("finding {}", m.replace('\n', " "))
            }
        };
        let _ = writeln!(out, "END {n} {ms} {line}");
        let _ = out.flush();
    }
    counting_alloc::set_caps(0, 0, b"");
    // Validation messages were findings of their cases; GpuTest's drop would fail on them again.
    if let Some(g) = gpu {
        let _ = g.ctx.validation_messages();
    }
    std::mem::forget(gpu_owned);
}

/// A finding's kind for counting distinct ones: its message without numbers and paths.
fn signature(message: &str) -> String {
    message
        .chars()
        .map(|c| if c.is_ascii_digit() { '#' } else { c })
        .take(90)
        .collect()
}

/// The supervisor (see the file header).
#[test]
#[ignore = "runs for VKRT_FUZZ_SECONDS (default 3600); see the file header"]
fn gltf_fuzz() {
    let seconds = env_u64("VKRT_FUZZ_SECONDS").unwrap_or(3600);
    let seed = env_u64("VKRT_FUZZ_SEED").unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_secs())
    });
    let single = env_u64("VKRT_FUZZ_CASE");
    let case_limit = Duration::from_secs(env_u64("VKRT_FUZZ_CASE_SECONDS").unwrap_or(120));
    let work = work_dir();
    let _ = std::fs::remove_dir_all(work.join("findings"));
    std::fs::create_dir_all(work.join("findings")).expect("findings dir");
    println!(
        "gltf_fuzz: seed {seed}, {seconds} s, work directory {} (rerun with VKRT_FUZZ_SEED={seed})",
        work.display()
    );
    let start = Instant::now();
    let deadline = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
        + seconds;
    let mut next = single.unwrap_or(0);
    let last = single.unwrap_or(u64::MAX);
    let mut counts = std::collections::BTreeMap::<&'static str, u64>::new();
    let mut findings: Vec<(u64, String)> = Vec::new();
    let mut slowest = (0u128, 0u64);
    let stderr_path = work.join("worker-stderr.log");
    let verbose = std::env::var_os("VKRT_FUZZ_VERBOSE").is_some();
    let mut reasons = std::collections::HashMap::<String, u64>::new();
    loop {
        let stderr = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&stderr_path)
            .expect("worker log");
        let mut child = std::process::Command::new(std::env::current_exe().expect("test binary"))
            .args([
                "fuzz_worker",
                "--exact",
                "--ignored",
                "--nocapture",
                "--test-threads=1",
            ])
            .env("VKRT_FUZZ_WORKER", "1")
            .env("VKRT_FUZZ_SEED", seed.to_string())
            .env("VKRT_FUZZ_FIRST_CASE", next.to_string())
            .env("VKRT_FUZZ_LAST_CASE", last.to_string())
            .env("VKRT_FUZZ_DEADLINE", deadline.to_string())
            .env("VKRT_FUZZ_DIR", &work)
            .stdout(std::process::Stdio::piped())
            .stderr(stderr)
            .spawn()
            .expect("start the fuzz worker");
        let stdout = child.stdout.take().expect("worker stdout");
        let (tx, rx) = std::sync::mpsc::channel::<String>();
        let reader = std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut running: Option<u64> = None;
        let mut ended_by_us = None;
        loop {
            match rx.recv_timeout(case_limit) {
                Ok(line) => {
                    let mut parts = line.splitn(4, ' ');
                    match (
                        parts.next(),
                        parts.next().and_then(|n| n.parse::<u64>().ok()),
                    ) {
                        (Some("START"), Some(n)) => running = Some(n),
                        (Some("END"), Some(n)) => {
                            running = None;
                            let ms: u128 = parts.next().and_then(|m| m.parse().ok()).unwrap_or(0);
                            if ms > slowest.0 {
                                slowest = (ms, n);
                            }
                            let rest = parts.next().unwrap_or("");
                            let kind = rest.split(' ').next().unwrap_or("");
                            let kind: &'static str = match kind {
                                "imported" => "imported",
                                "uploaded" => "uploaded",
                                "refused" => "refused",
                                _ => "finding",
                            };
                            *counts.entry(kind).or_default() += 1;
                            if verbose {
                                println!(
                                    "case {n} ({ms} ms): {}",
                                    rest.chars().take(300).collect::<String>()
                                );
                            }
                            if kind == "refused" {
                                // What refuses the cases: where the mutations stop.
                                let message = rest.trim_start_matches("refused ");
                                let after_file = message
                                    .strip_prefix(work.join("current").to_string_lossy().as_ref())
                                    .unwrap_or(message);
                                *reasons.entry(signature(after_file)).or_default() += 1;
                            }
                            if kind == "finding" {
                                findings.push((n, rest.to_string()));
                            }
                        }
                        _ => {}
                    }
                }
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                    if running.is_some() {
                        let _ = child.kill();
                        ended_by_us = Some("hang");
                        break;
                    }
                }
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
        let status = child.wait().expect("wait for the worker");
        let _ = reader.join();
        if let Some(n) = running {
            let tail = std::fs::read_to_string(&stderr_path).unwrap_or_default();
            let tail: Vec<&str> = tail.lines().rev().take(6).collect();
            let tail: Vec<&str> = tail.into_iter().rev().collect();
            let what = match ended_by_us {
                Some(h) => format!("{h}: no result after {} s", case_limit.as_secs()),
                None => format!("the worker died ({status}): {}", tail.join(" / ")),
            };
            save_finding(&work, &format!("case-{n}"), &what);
            *counts.entry("finding").or_default() += 1;
            findings.push((n, what));
            next = n + 1;
            if next > last {
                break;
            }
            continue;
        }
        if !status.success() {
            let what = format!(
                "the fuzz worker failed outside a case ({status}); see {}",
                stderr_path.display()
            );
            *counts.entry("finding").or_default() += 1;
            findings.push((next, what));
        }
        break;
    }
    let elapsed = start.elapsed().as_secs_f64();
    let cases: u64 = counts.values().sum();
    println!(
        "gltf_fuzz: seed {seed}: {cases} cases in {elapsed:.0} s ({:.2} cases/s): {:?}; slowest case {} ({} ms)",
        cases as f64 / elapsed.max(1e-9),
        counts,
        slowest.1,
        slowest.0
    );
    let mut reasons: Vec<(String, u64)> = reasons.into_iter().collect();
    reasons.sort_by_key(|r| std::cmp::Reverse(r.1));
    println!(
        "gltf_fuzz: {} kinds of refusal; the most common:",
        reasons.len()
    );
    for (r, n) in reasons.iter().take(25) {
        println!("  {n:6}  {r}");
    }
    let mut distinct: Vec<(String, u64, String)> = Vec::new();
    for (n, f) in &findings {
        let sig = signature(f);
        if !distinct.iter().any(|d| d.0 == sig) {
            distinct.push((sig, *n, f.clone()));
        }
    }
    for (_, n, f) in &distinct {
        println!("finding: case {n}: {f}");
    }
    assert!(
        findings.is_empty(),
        "{} findings ({} distinct), saved in {}",
        findings.len(),
        distinct.len(),
        work.join("findings").display()
    );
}

// ---------------------------------------------------------------------------------------------
// The regression inputs: every finding, fixed, runs on every `cargo test`.

/// Each `.gltf`, `.glb`, `.exr` and `.hdr` in tests/data/fuzz/ (the other files there are what
/// they refer to) imports, and uploads when it imports, or fails with an error naming it; no
/// panic, no validation message, and memory within the fuzzer's allowance.
#[test]
fn fuzz_regressions() {
    let dir = repo().join("tests/data/fuzz");
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/data/fuzz")
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("gltf" | "glb" | "exr" | "hdr")
            )
        })
        .collect();
    inputs.sort();
    assert!(
        !inputs.is_empty(),
        "no regression inputs in {}",
        dir.display()
    );
    let gpu = common::gpu("fuzz_regressions");
    let mut failures = Vec::new();
    for input in &inputs {
        let kind = match input.extension().and_then(|e| e.to_str()) {
            Some("exr" | "hdr") => Kind::Env,
            Some("glb") => Kind::Glb,
            _ => Kind::Gltf,
        };
        // The input and the files named after it (what it refers to).
        let stem = format!(
            "{}.",
            input
                .file_stem()
                .map(|s| s.to_string_lossy())
                .unwrap_or_default()
        );
        let bytes: u64 = std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&stem))
            .filter_map(|e| e.metadata().ok())
            .map(|m| m.len())
            .sum();
        let began = Instant::now();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_one(gpu.as_ref(), input, kind, bytes)
        }))
        .unwrap_or_else(|e| Outcome::Finding(format!("panic: {}", panic_message(&*e))));
        let name = input
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ms = began.elapsed().as_millis();
        match outcome {
            Outcome::Finding(f) => failures.push(format!("{name}: {f}")),
            Outcome::Refused(m) => println!("{name} ({ms} ms): refused: {m}"),
            Outcome::Imported => println!("{name} ({ms} ms): imported"),
            Outcome::Uploaded => println!("{name} ({ms} ms): imported and uploaded"),
        }
    }
    assert!(failures.is_empty(), "regressions:\n{}", failures.join("\n"));
}
