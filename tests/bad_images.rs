//! Broken images: corrupt, truncated and absurdly sized PNG, JPEG, HDR and EXR files, as
//! textures of a glTF (external file, data URI, GLB buffer view) and as environment maps
//! (`--env FILE`). Each must fail with an error naming the file (and for a texture the glTF
//! image) and what is wrong, and the size a header claims must be checked before anything is
//! allocated for it: every case runs under a counting allocator that records the largest
//! single allocation and the peak of live bytes, and the kernel's peak resident set (VmHWM,
//! reset per case) is read too. A file of a few hundred bytes that claims 10^12 pixels may not
//! cost more than a few megabytes; a reader that allocated the claimed size first would show
//! here as a multi-gigabyte allocation, or abort the process (over 1 GiB is refused).
//!
//! The `vkrt render --env` cases run the binary and check its exit code (1, a broken file) and
//! message, and its peak resident set from wait4's rusage.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;
#[path = "support/strict.rs"]
mod strict;

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use glam::{Vec2, Vec3};
use gltf_writer::GltfWriter;
use serde_json::json;
use vkrt::scene::load::{load, SceneOptions};

#[global_allocator]
static ALLOCATOR: counting_alloc::Counting = counting_alloc::Counting;

/// Single allocations above this are refused (the process aborts, naming the size): no case
/// here needs a hundredth of it.
const REFUSE_ABOVE: usize = 1 << 30;

/// The tests of this file one at a time, so that each case's memory is its own.
static SERIAL: Mutex<()> = Mutex::new(());

fn vm_kib(field: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with(field))?.to_string();
            line[field.len()..]
                .trim()
                .trim_end_matches("kB")
                .trim()
                .parse()
                .ok()
        })
        .unwrap_or(0)
}

/// What one case cost: bytes of the largest allocation, of the live peak above the start, and
/// of the resident-set peak above the start.
struct Cost {
    largest: u64,
    peak: u64,
    resident: u64,
}

fn measured<T>(f: impl FnOnce() -> T) -> (T, Cost) {
    counting_alloc::set_caps(
        REFUSE_ABOVE,
        0,
        b"bad_images: an allocation of more than 1 GiB refused (a header's claimed size allocated before it was checked?)\n",
    );
    let base = counting_alloc::live();
    counting_alloc::reset();
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let rss = vm_kib("VmRSS:");
    let out = f();
    let peak = counting_alloc::peak();
    let cost = Cost {
        largest: counting_alloc::largest() as u64,
        peak: (peak - base.min(peak)) as u64,
        resident: vm_kib("VmHWM:").saturating_sub(rss) * 1024,
    };
    (out, cost)
}

/// The most a rejected file may cost: generous for a few-kilobyte input (decoding a 64x64 seed
/// image and parsing its glTF take well under a megabyte), and a thousandth of what any of the
/// absurd claims would need.
const MAX_COST: u64 = 32 << 20;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vkrt-bad-images-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

// ---------------------------------------------------------------------------------------------
// Valid images to break.

fn pixels(w: u32, h: u32) -> Vec<u8> {
    (0..w * h)
        .flat_map(|i| [(i % 251) as u8, (i * 7 % 256) as u8, 128, 255])
        .collect()
}

fn png(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbaImage::from_raw(w, h, pixels(w, h)).expect("image");
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .expect("png");
    out.into_inner()
}

fn jpeg(w: u32, h: u32) -> Vec<u8> {
    let rgb: Vec<u8> = pixels(w, h)
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let img = image::RgbImage::from_raw(w, h, rgb).expect("image");
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Jpeg)
        .expect("jpeg");
    out.into_inner()
}

fn hdr(w: usize, h: usize) -> Vec<u8> {
    let px: Vec<image::Rgb<f32>> = (0..w * h)
        .map(|i| image::Rgb([(i % w) as f32 / w as f32, 0.5, 2.0]))
        .collect();
    let mut out = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut out)
        .encode(&px, w, h)
        .expect("hdr");
    out
}

fn exr(dir: &Path, w: u32, h: u32) -> Vec<u8> {
    let path = dir.join("seed.exr");
    let rgba: Vec<f32> = (0..w * h)
        .flat_map(|i| [i as f32 / 100.0, 0.5, 1.0, 1.0])
        .collect();
    let meta = vkrt::output::ImageMeta {
        scene: "bad_images".into(),
        ..Default::default()
    };
    vkrt::output::write_exr(&path, w, h, &rgba, &meta).expect("write exr");
    std::fs::read(&path).expect("read exr")
}

/// The PNG with its IHDR claiming `w` x `h` (the CRC recomputed, so only the size is wrong).
fn png_claiming(mut b: Vec<u8>, w: u32, h: u32) -> Vec<u8> {
    assert_eq!(&b[12..16], b"IHDR");
    b[16..20].copy_from_slice(&w.to_be_bytes());
    b[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = crc32fast::hash(&b[12..29]);
    b[29..33].copy_from_slice(&crc.to_be_bytes());
    b
}

/// The JPEG with its SOF claiming `w` x `h`.
fn jpeg_claiming(mut b: Vec<u8>, w: u16, h: u16) -> Vec<u8> {
    let mut at = 2;
    while b[at] == 0xff {
        let len = u16::from_be_bytes([b[at + 2], b[at + 3]]) as usize;
        if matches!(b[at + 1], 0xc0..=0xc2) {
            b[at + 5..at + 7].copy_from_slice(&h.to_be_bytes());
            b[at + 7..at + 9].copy_from_slice(&w.to_be_bytes());
            return b;
        }
        at += 2 + len;
    }
    panic!("no SOF in the JPEG");
}

fn hdr_claiming(b: Vec<u8>, line: &str) -> Vec<u8> {
    let blank = b
        .windows(2)
        .position(|w| w == b"\n\n")
        .expect("HDR header end")
        + 2;
    let end = blank
        + b[blank..]
            .iter()
            .position(|&c| c == b'\n')
            .expect("resolution line");
    let mut out = b[..blank].to_vec();
    out.extend_from_slice(line.as_bytes());
    out.extend_from_slice(&b[end..]);
    out
}

/// The EXR with its dataWindow (and displayWindow) claiming `w` x `h`.
fn exr_claiming(mut b: Vec<u8>, w: i32, h: i32) -> Vec<u8> {
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = b
            .windows(name.len())
            .position(|x| x == name)
            .expect("window attribute")
            + name.len()
            + 4;
        b[at..at + 16].copy_from_slice(
            &[0i32, 0, w - 1, h - 1]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect::<Vec<u8>>(),
        );
    }
    b
}

/// The EXR's header (through the null byte that ends it) claiming 16384 x 16384, then a full
/// offset table and no pixels: a file the exr crate itself reads into its pixel loop, so only
/// vkrt's size check stands between it and a 3 GiB allocation.
fn exr_offsets_only(b: &[u8]) -> Vec<u8> {
    let mut at = 8;
    let mut compression = 0u8;
    let cstr = |at: usize| at + b[at..].iter().position(|&c| c == 0).expect("string") + 1;
    while b[at] != 0 {
        let name_end = cstr(at);
        let type_end = cstr(name_end);
        let size = u32::from_le_bytes([
            b[type_end],
            b[type_end + 1],
            b[type_end + 2],
            b[type_end + 3],
        ]) as usize;
        if &b[at..name_end] == b"compression\0" {
            compression = b[type_end + 4];
        }
        at = type_end + 4 + size;
    }
    let header = exr_claiming(b[..at + 1].to_vec(), 16384, 16384);
    let lines = match compression {
        0..=2 => 1,
        3 | 5 => 16,
        4 | 6..=8 => 32,
        _ => 256,
    };
    let chunks = 16384usize.div_ceil(lines);
    let mut header = header;
    // The chunkCount attribute, if written, must agree (the exr crate checks it).
    let key = b"chunkCount\0int\0";
    if let Some(at) = header.windows(key.len()).position(|w| w == key) {
        let v = at + key.len() + 4;
        header[v..v + 4].copy_from_slice(&(chunks as i32).to_le_bytes());
    }
    let mut out = header.clone();
    let past_the_end = (header.len() + 8 * chunks) as u64;
    for _ in 0..chunks {
        out.extend_from_slice(&past_the_end.to_le_bytes());
    }
    out
}

// ---------------------------------------------------------------------------------------------
// The cases.

/// A textured quad whose one image is `uri` (a file next to the glTF, or a data URI).
fn quad_with_image(image: serde_json::Value) -> GltfWriter {
    let mut g = GltfWriter::new();
    let img = g.add("images", image);
    let tex = g.add("textures", json!({ "source": img }));
    let mat = g.add(
        "materials",
        json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": tex } } }),
    );
    let p = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let uv = [
        Vec2::new(0.0, 1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(1.0, 0.0),
        Vec2::ZERO,
    ];
    let mesh = g.quad_mesh(p, Vec3::Z, uv, None, mat);
    let node = g.node(json!({ "mesh": mesh }));
    g.scene(&[node]);
    g
}

/// `VKRT_BAD_IMAGES_ONLY=NAME` runs the case of that name alone, for debugging one case. The
/// others are reported skips, so where nothing may be skipped (CI=true or VKRT_REQUIRE_GPU=1)
/// the variable fails the run instead of passing cases untried.
fn selected(what: &str) -> bool {
    match std::env::var("VKRT_BAD_IMAGES_ONLY") {
        Ok(only) if only != what => {
            strict::skip_or_fail(
                what,
                &format!("VKRT_BAD_IMAGES_ONLY={only} selects another case"),
            );
            false
        }
        _ => true,
    }
}

/// Loads `options`, which must fail, and checks its message and cost.
fn expect_refused(what: &str, options: &SceneOptions, must_contain: &[&str]) -> String {
    if !selected(what) {
        return String::new();
    }
    let (result, cost) = measured(|| load(options).map(|_| ()));
    // Memory first: a reader that allocates a claimed size fails here whatever it says after.
    assert!(
        cost.largest <= MAX_COST && cost.peak <= MAX_COST && cost.resident <= MAX_COST,
        "{what}: a broken file cost {} KiB in one allocation, {} KiB at the peak, {} KiB resident (at most {} KiB)",
        cost.largest >> 10,
        cost.peak >> 10,
        cost.resident >> 10,
        MAX_COST >> 10
    );
    let message = match result {
        Ok(()) => panic!("{what}: loaded, but must fail"),
        Err(e) => {
            assert!(
                !e.is_usage(),
                "{what}: a broken file is not a usage error: {e}"
            );
            e.to_string()
        }
    };
    println!(
        "{what}: {message}  [largest allocation {} KiB, peak {} KiB, resident +{} KiB]",
        cost.largest >> 10,
        cost.peak >> 10,
        cost.resident >> 10
    );
    for s in must_contain {
        assert!(
            message.contains(s),
            "{what}: the message lacks '{s}': {message}"
        );
    }
    message
}

const LIMIT: &str = "more than the 16384x16384 limit";
const CANNOT_HOLD: &str = "cannot hold";

/// Each broken texture as an external file of a .gltf: the error names the glTF file, the
/// image (index and name) and the image file, and says what is wrong.
#[test]
fn broken_textures_are_errors_naming_the_image() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("textures");
    let good_png = png(64, 48);
    let good_jpeg = jpeg(64, 48);
    let cases: Vec<(&str, &str, Vec<u8>, Vec<&str>)> = vec![
        (
            "png_truncated",
            "png",
            good_png[..good_png.len() / 2].to_vec(),
            vec!["PNG"],
        ),
        (
            "png_header_only",
            "png",
            good_png[..33].to_vec(),
            vec!["PNG"],
        ),
        (
            "png_no_idat",
            "png",
            {
                let mut b = good_png[..33].to_vec();
                b.extend_from_slice(&good_png[good_png.len() - 12..]);
                b
            },
            vec!["PNG"],
        ),
        (
            "png_corrupt_zlib",
            "png",
            {
                let mut b = good_png.clone();
                let idat = b.windows(4).position(|w| w == b"IDAT").expect("IDAT");
                b[idat + 4] = 0xff; // the zlib header's CMF byte
                b[idat + 5] = 0xff;
                b
            },
            vec!["PNG"],
        ),
        (
            "png_1e6",
            "png",
            png_claiming(good_png.clone(), 1_000_000, 1_000_000),
            vec!["PNG header claims 1000000x1000000 pixels", LIMIT],
        ),
        (
            "png_4g",
            "png",
            png_claiming(good_png.clone(), u32::MAX, u32::MAX),
            vec!["PNG", "4294967295"],
        ),
        (
            "png_16384_tiny",
            "png",
            png_claiming(good_png.clone(), 16384, 16384),
            vec!["PNG header claims 16384x16384 pixels", CANNOT_HOLD],
        ),
        (
            "png_zero",
            "png",
            png_claiming(good_png.clone(), 0, 48),
            vec!["PNG"],
        ),
        (
            "jpeg_truncated_header",
            "jpg",
            good_jpeg[..good_jpeg.len().min(100)].to_vec(),
            vec!["JPEG"],
        ),
        (
            "jpeg_65500",
            "jpg",
            jpeg_claiming(good_jpeg.clone(), 65500, 65500),
            vec!["JPEG header claims 65500x65500 pixels", LIMIT],
        ),
        (
            "jpeg_16384_tiny",
            "jpg",
            jpeg_claiming(good_jpeg.clone(), 16384, 16384),
            vec!["JPEG header claims 16384x16384 pixels", CANNOT_HOLD],
        ),
        (
            "jpeg_empty",
            "jpg",
            Vec::new(),
            vec!["cannot decode: The image format could not be determined"],
        ),
        (
            "not_an_image",
            "png",
            b"this is not an image at all".to_vec(),
            vec!["cannot decode: The image format could not be determined"],
        ),
        (
            "hdr_as_texture",
            "hdr",
            hdr(8, 8),
            vec!["Radiance HDR", "glTF textures are PNG, JPEG or KTX2"],
        ),
        (
            "exr_as_texture",
            "exr",
            exr(&dir, 8, 8),
            vec!["OpenEXR", "glTF textures are PNG, JPEG or KTX2"],
        ),
    ];
    for (name, ext, bytes, must) in cases {
        let file = format!("{name}.{ext}");
        std::fs::write(dir.join(&file), &bytes).expect("write image");
        let g = quad_with_image(json!({ "uri": file, "name": name }));
        let gltf = dir.join(format!("{name}.gltf"));
        g.write_embedded(&gltf);
        let gltf_str = gltf.to_string_lossy().into_owned();
        let image = format!("image 0 ('{name}')");
        let mut want = vec![gltf_str.as_str(), image.as_str(), file.as_str()];
        want.extend(must);
        expect_refused(name, &SceneOptions::new(Some(&gltf_str), 1.0), &want);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The absurd sizes as a data URI and as a GLB buffer view (the image has no file of its own:
/// the message names the glTF file, the image and where its bytes are).
#[test]
fn absurd_embedded_textures_are_errors_naming_the_image() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("embedded");
    let huge_png = png_claiming(png(64, 48), 1_000_000, 1_000_000);
    use base64::Engine as _;
    let uri = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&huge_png)
    );
    let g = quad_with_image(json!({ "uri": uri, "name": "huge" }));
    let gltf = dir.join("data_uri.gltf");
    g.write_embedded(&gltf);
    let gltf_str = gltf.to_string_lossy().into_owned();
    expect_refused(
        "data URI",
        &SceneOptions::new(Some(&gltf_str), 1.0),
        &[
            &gltf_str,
            "image 0 ('huge')",
            "data URI (image/png;base64)",
            "1000000x1000000",
            LIMIT,
        ],
    );

    let huge_jpeg = jpeg_claiming(jpeg(64, 48), 60_000, 60_000);
    let mut g = quad_with_image(json!({ "name": "huge" }));
    let view = g.view(&huge_jpeg, None);
    g.root["images"][0] = json!({ "bufferView": view, "mimeType": "image/jpeg", "name": "huge" });
    let glb = dir.join("buffer_view.glb");
    g.write_glb(&glb);
    let glb_str = glb.to_string_lossy().into_owned();
    expect_refused(
        "GLB buffer view",
        &SceneOptions::new(Some(&glb_str), 1.0),
        &[
            &glb_str,
            "image 0 ('huge')",
            &format!("buffer view {view}"),
            "60000x60000",
            LIMIT,
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Images each small enough to pass, together more than half the machine's memory (the
/// importer's budget for one file's decoded images): refused from their headers, before any is
/// decoded. Each is a 1-bit 16384 x 16384 PNG header with as many bytes of (garbage) IDAT as
/// such an image needs at deflate's best, and a byte of its own so none is a duplicate.
#[test]
fn images_beyond_the_memory_budget_are_refused_before_decoding() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !selected("memory_budget") {
        return;
    }
    let dir = temp_dir("budget");
    let mem_total = vm_meminfo_total();
    // 1 GiB of RGBA8 each; the budget is half of MemTotal.
    let count = (mem_total / 2 / (1 << 30) + 2) as usize;
    let mut ihdr_png = png(8, 8)[..33].to_vec();
    ihdr_png[24] = 1; // bit depth 1
    ihdr_png[25] = 0; // greyscale
    let ihdr_png = png_claiming(ihdr_png, 16384, 16384);
    let idat_len = (16384 * (1 + 16384 / 8)) / 1032 + 16;
    let mut g = GltfWriter::new();
    for i in 0..count {
        let mut b = ihdr_png.clone();
        let mut idat = vec![0u8; idat_len];
        idat[..8].copy_from_slice(&(i as u64).to_le_bytes());
        b.extend_from_slice(&(idat_len as u32).to_be_bytes());
        b.extend_from_slice(b"IDAT");
        b.extend_from_slice(&idat);
        b.extend_from_slice(&crc32fast::hash(&[&b"IDAT"[..], &idat].concat()).to_be_bytes());
        b.extend_from_slice(&[0, 0, 0, 0, b'I', b'E', b'N', b'D', 0xae, 0x42, 0x60, 0x82]);
        let file = format!("big{i}.png");
        std::fs::write(dir.join(&file), &b).expect("write image");
        let img = g.add("images", json!({ "uri": file }));
        g.add("textures", json!({ "source": img }));
    }
    let quad = quad_with_image(json!({ "uri": "big0.png" }));
    let mesh = quad.root["meshes"][0].clone();
    g.root["meshes"] = json!([mesh]);
    g.root["accessors"] = quad.root["accessors"].clone();
    g.root["bufferViews"] = quad.root["bufferViews"].clone();
    g.root["materials"] =
        json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
    g.bin = quad.bin.clone();
    let node = g.node(json!({ "mesh": 0 }));
    g.scene(&[node]);
    let gltf = dir.join("budget.gltf");
    g.write_embedded(&gltf);
    let gltf_str = gltf.to_string_lossy().into_owned();
    expect_refused(
        "memory_budget",
        &SceneOptions::new(Some(&gltf_str), 1.0),
        &[
            &gltf_str,
            "more than half this machine's memory",
            "GiB of RGBA8",
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn vm_meminfo_total() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("MemTotal:"))?.to_string();
            line["MemTotal:".len()..]
                .trim()
                .trim_end_matches("kB")
                .trim()
                .parse::<u64>()
                .ok()
        })
        .map_or(32 << 30, |kib| kib * 1024)
}

/// Broken environment maps through `--env` (the library's SceneOptions): the error names the
/// map and says what is wrong.
#[test]
fn broken_environment_maps_are_errors_naming_the_file() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("env");
    let good_hdr = hdr(64, 32);
    let good_exr = exr(&dir, 64, 32);
    let cases: Vec<(&str, &str, Vec<u8>, Vec<&str>)> = vec![
        (
            "hdr_truncated",
            "hdr",
            good_hdr[..good_hdr.len() / 2].to_vec(),
            vec!["Radiance HDR"],
        ),
        (
            "hdr_header_only",
            "hdr",
            {
                let end = good_hdr
                    .windows(2)
                    .position(|w| w == b"\n\n")
                    .expect("header")
                    + 2;
                good_hdr[..end].to_vec()
            },
            vec!["Radiance HDR"],
        ),
        (
            "hdr_no_signature",
            "hdr",
            good_hdr[2..].to_vec(),
            vec!["not a Radiance HDR file"],
        ),
        (
            "hdr_is_png",
            "hdr",
            png(8, 8),
            vec!["not a Radiance HDR file"],
        ),
        (
            "hdr_1e6",
            "hdr",
            hdr_claiming(good_hdr.clone(), "-Y 1000000 +X 1000000"),
            vec!["Radiance HDR header claims 1000000x1000000 pixels", LIMIT],
        ),
        (
            "hdr_16384_tiny",
            "hdr",
            hdr_claiming(good_hdr.clone(), "-Y 16384 +X 16384"),
            vec!["Radiance HDR header claims 16384x16384 pixels", CANNOT_HOLD],
        ),
        (
            "hdr_overflow",
            "hdr",
            hdr_claiming(good_hdr.clone(), "-Y 99999999999999999999 +X 64"),
            vec!["Radiance HDR"],
        ),
        (
            "exr_truncated",
            "exr",
            good_exr[..good_exr.len() * 2 / 3].to_vec(),
            vec!["OpenEXR"],
        ),
        (
            "exr_header_cut",
            "exr",
            good_exr[..40].to_vec(),
            vec!["OpenEXR"],
        ),
        (
            "exr_no_signature",
            "exr",
            good_exr[4..].to_vec(),
            vec!["not an OpenEXR file"],
        ),
        (
            "exr_1e6",
            "exr",
            exr_claiming(good_exr.clone(), 1_000_000, 1_000_000),
            vec!["OpenEXR header claims 1000000x1000000 pixels", LIMIT],
        ),
        (
            "exr_i32_max",
            "exr",
            exr_claiming(good_exr.clone(), i32::MAX, i32::MAX),
            vec!["OpenEXR"],
        ),
        (
            "exr_16384_tiny",
            "exr",
            exr_claiming(good_exr.clone(), 16384, 16384),
            vec!["OpenEXR header claims 16384x16384 pixels", CANNOT_HOLD],
        ),
        (
            "exr_16384_offsets_only",
            "exr",
            exr_offsets_only(&good_exr),
            vec!["OpenEXR header claims 16384x16384 pixels", CANNOT_HOLD],
        ),
        ("exr_empty", "exr", Vec::new(), vec!["not an OpenEXR file"]),
    ];
    for (name, ext, bytes, must) in cases {
        let file = dir.join(format!("{name}.{ext}"));
        std::fs::write(&file, &bytes).expect("write map");
        let file_str = file.to_string_lossy().into_owned();
        let options = SceneOptions {
            env: Some(&file_str),
            ..SceneOptions::new(None, 1.0)
        };
        let mut want = vec![file_str.as_str()];
        want.extend(must);
        expect_refused(name, &options, &want);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `vkrt` and returns its exit code, stderr and peak resident set (bytes), the last from
/// wait4's rusage of that child alone.
fn vkrt_with_max_rss(args: &[&str]) -> (Option<i32>, String, u64) {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_vkrt"));
    cmd.args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    if vkrt::gpu::context::validation_layer_available() {
        cmd.env("VKRT_VALIDATION", "1");
    }
    // Reaped by wait4 below, for its rusage (Child::wait would not give it).
    #[allow(clippy::zombie_processes)]
    let mut child = cmd.spawn().expect("run vkrt");
    let mut stderr = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut s);
        s
    });
    let mut status = 0i32;
    // SAFETY: rusage is plain data, filled by the kernel; the pid is our own unwaited child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32, "wait4");
    let stderr = reader.join().expect("stderr reader");
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    (code, stderr, usage.ru_maxrss as u64 * 1024)
}

/// `vkrt render --env` with absurd maps: exit 1 (a broken file), the message naming the map and
/// the limit, and the process never larger than a render of the Cornell box would make it.
#[test]
fn render_with_an_absurd_environment_map_exits_1() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("cli");
    let out = dir.join("out.exr");
    let maps = [
        (
            "huge.exr",
            exr_claiming(exr(&dir, 64, 32), 1_000_000, 1_000_000),
            "OpenEXR header claims 1000000x1000000 pixels",
        ),
        (
            "huge.hdr",
            hdr_claiming(hdr(64, 32), "-Y 1000000 +X 1000000"),
            "Radiance HDR header claims 1000000x1000000 pixels",
        ),
        (
            "tiny16k.hdr",
            hdr_claiming(hdr(64, 32), "-Y 16384 +X 16384"),
            CANNOT_HOLD,
        ),
    ];
    for (name, bytes, want) in maps {
        let map = dir.join(name);
        std::fs::write(&map, bytes).expect("write map");
        let map_str = map.to_string_lossy().into_owned();
        let (code, stderr, rss) = vkrt_with_max_rss(&[
            "render",
            "--env",
            &map_str,
            "--width",
            "8",
            "--height",
            "8",
            "--spp",
            "1",
            "-o",
            &out.to_string_lossy(),
        ]);
        println!(
            "vkrt render --env {name}: exit {code:?}, peak resident {} MiB: {}",
            rss >> 20,
            stderr.trim()
        );
        assert_eq!(code, Some(1), "{name}: {stderr}");
        assert!(
            stderr.contains(&map_str) && stderr.contains(want),
            "{name}: {stderr}"
        );
        // The binary's own peak is far below this (86 MiB here, on lavapipe); a map allocated
        // at its claimed size would be gigabytes, or an abort.
        assert!(
            rss < 1 << 30,
            "{name}: vkrt's peak resident set was {} MiB",
            rss >> 20
        );
        assert!(!out.exists(), "{name}: no image may be written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// An error and its sources, as the CLI prints them.
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text += &format!(": {s}");
        source = s.source();
    }
    text
}

/// The EXRs vkrt reads back (`vkrt merge` parts, `--resume` files, reference images) are
/// checked like environment maps: a forged header fails naming the file before the exr crate
/// allocates what it claims (4 x 10^12 pixels of f32 here, or 16384^2 with no pixel data).
#[test]
fn forged_render_exrs_are_refused_before_reading() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = temp_dir("read-back");
    let good = exr(&dir, 16, 8);
    let cases = [
        (
            "claims_1e6",
            exr_claiming(good.clone(), 1_000_000, 1_000_000),
        ),
        (
            "claims_i32_max",
            exr_claiming(good.clone(), i32::MAX, i32::MAX),
        ),
        ("offsets_only", exr_offsets_only(&good)),
        ("truncated", good[..good.len() / 2].to_vec()),
    ];
    for (name, bytes) in cases {
        let path = dir.join(format!("{name}.exr"));
        std::fs::write(&path, &bytes).expect("write case");
        type Reader<'a> = &'a dyn Fn() -> Result<(), String>;
        let readers: [(&str, Reader); 3] = [
            ("read_exr", &|| {
                vkrt::output::read_exr(&path)
                    .map(|_| ())
                    .map_err(|e| chain(&e))
            }),
            ("read_exr_channels", &|| {
                vkrt::output::read_exr_channels(&path)
                    .map(|_| ())
                    .map_err(|e| chain(&e))
            }),
            ("read_part", &|| {
                vkrt::output::saved::part::read_part(&path)
                    .map(|_| ())
                    .map_err(|e| chain(&e))
            }),
        ];
        for (reader, read) in readers {
            let (result, cost) = measured(read);
            assert!(
                cost.largest <= MAX_COST && cost.peak <= MAX_COST && cost.resident <= MAX_COST,
                "{name} through {reader}: {} KiB in one allocation, {} KiB at the peak, {} KiB \
                 resident",
                cost.largest >> 10,
                cost.peak >> 10,
                cost.resident >> 10
            );
            let message = result.expect_err(&format!("{name} through {reader} must fail"));
            assert!(
                message.contains(&format!("{name}.exr")),
                "{name} through {reader}: the error does not name the file: {message}"
            );
            println!("{name} through {reader}: {message}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
