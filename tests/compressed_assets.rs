//! Compressed glTF assets against their uncompressed twins (tests/data/khronos, see its README):
//! EXT_/KHR_meshopt_compression and KHR_draco_mesh_compression give the twin's triangles, in
//! world space at rest and posed, within the quantization step; KHR_texture_basisu's KTX2
//! textures decode bit for bit as Binomial's own transcoder decodes them (basisu 2, through
//! PyPI's alktx2, hashes in tests/data/ktx2/basisu_decodes.json) and within the codec's error of
//! the twin's JPEG; and broken files give errors that name the object (Draco's: draco_meshes.rs).

use glam::{Vec2, Vec3};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::Scene;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(rel)
}

fn tmp(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("compressed-{}", std::process::id()))
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test folder");
    dir
}

fn scene(path: &Path, time: Option<f32>) -> Scene {
    load(
        path,
        &LoadOptions {
            time,
            ..LoadOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// One triangle's corners in world space: position, normal (unit, world), uv0.
type Corner = (Vec3, Vec3, Vec2);

fn world_triangles(s: &Scene) -> Vec<[Corner; 3]> {
    let mut out = Vec::new();
    for inst in &s.instances {
        let normal_m = inst.transform.inverse().transpose();
        for p in &s.meshes[inst.mesh as usize].primitives {
            let corner = |i: u32| {
                let i = i as usize;
                let pos = inst.transform.transform_point3(p.positions[i]);
                let n = p.normals.get(i).map_or(Vec3::ZERO, |n| {
                    normal_m.transform_vector3(*n).normalize_or_zero()
                });
                (pos, n, p.uv0.get(i).copied().unwrap_or(Vec2::ZERO))
            };
            for t in p.indices.chunks_exact(3) {
                out.push([corner(t[0]), corner(t[1]), corner(t[2])]);
            }
        }
    }
    out
}

/// How far apart two corners are, per quantity.
fn corner_error(a: &Corner, b: &Corner) -> (f32, f32, f32) {
    (
        (a.0 - b.0).abs().max_element(),
        (a.1 - b.1).abs().max_element(),
        (a.2 - b.2).abs().max_element(),
    )
}

/// Tolerances: position (world units), normal (components), uv.
#[derive(Clone, Copy, Debug)]
struct Tolerance {
    position: f32,
    normal: f32,
    uv: f32,
}

/// Matches every triangle of `a` to one of `b` whose corners agree within `tol` in some
/// rotation (winding kept): the twin's triangles, in any order and from any corner. Returns
/// the worst error seen among the matches, or a description of the first unmatched triangle.
fn same_triangles(
    a: &[[Corner; 3]],
    b: &[[Corner; 3]],
    tol: Tolerance,
) -> Result<(f32, f32, f32), String> {
    if a.len() != b.len() {
        return Err(format!(
            "{} triangles against the twin's {}",
            a.len(),
            b.len()
        ));
    }
    let centroid = |t: &[Corner; 3]| (t[0].0 + t[1].0 + t[2].0) / 3.0;
    let mut order: Vec<usize> = (0..b.len()).collect();
    order.sort_by(|&i, &j| centroid(&b[i]).x.total_cmp(&centroid(&b[j]).x));
    let xs: Vec<f32> = order.iter().map(|&i| centroid(&b[i]).x).collect();
    let mut used = vec![false; b.len()];
    let mut worst = (0f32, 0f32, 0f32);
    for (k, t) in a.iter().enumerate() {
        let c = centroid(t);
        let from = xs.partition_point(|&x| x < c.x - tol.position);
        let found = (from..xs.len())
            .take_while(|&o| xs[o] <= c.x + tol.position)
            .map(|o| order[o])
            .filter(|&j| !used[j])
            .find_map(|j| {
                (0..3).find_map(|r| {
                    let errs: Vec<_> = (0..3)
                        .map(|v| corner_error(&t[v], &b[j][(v + r) % 3]))
                        .collect();
                    let e = errs.iter().fold((0f32, 0f32, 0f32), |m, e| {
                        (m.0.max(e.0), m.1.max(e.1), m.2.max(e.2))
                    });
                    (e.0 <= tol.position && e.1 <= tol.normal && e.2 <= tol.uv).then_some((j, e))
                })
            });
        match found {
            Some((j, e)) => {
                used[j] = true;
                worst = (worst.0.max(e.0), worst.1.max(e.1), worst.2.max(e.2));
            }
            None => {
                // The nearest candidate by position, for the message.
                let nearest = (0..b.len())
                    .flat_map(|j| (0..3).map(move |r| (j, r)))
                    .map(|(j, r)| {
                        (0..3)
                            .map(|v| corner_error(&t[v], &b[j][(v + r) % 3]))
                            .fold((0f32, 0f32, 0f32), |m, e| {
                                (m.0.max(e.0), m.1.max(e.1), m.2.max(e.2))
                            })
                    })
                    .min_by(|x, y| x.0.total_cmp(&y.0));
                return Err(format!(
                    "triangle {k} (corners at {:?}, {:?}, {:?}) has no twin within {tol:?}; the nearest differs by {nearest:?}",
                    t[0].0, t[1].0, t[2].0
                ));
            }
        }
    }
    Ok(worst)
}

/// The largest extent of a scene's world-space triangles: quantization steps are fractions of it.
fn extent(t: &[[Corner; 3]]) -> f32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for c in t.iter().flatten() {
        lo = lo.min(c.0);
        hi = hi.max(c.0);
    }
    (hi - lo).max_element()
}

/// What a variant's animations lose to quantization, beyond its positions.
#[derive(Clone, Copy)]
enum Posed {
    /// Not quantized.
    Exact,
    /// Rotations in `bits`-bit components (gltfpack's quaternion filter): one rotation step,
    /// 2^(1-bits) radians (a bound on a component's rounding), at the model's extent.
    Rotations(u32),
    /// Morph weights as `bits`-bit normalized integers: half a step on each of `targets`
    /// targets, each moving points by at most the model's extent.
    Weights { bits: u32, targets: u32 },
}

/// `variant` of `model` against its plain glTF twin, at rest and at `times`. The tolerance is
/// the variant's quantization: two steps of `position_bits` over the model's extent (one for
/// the encoder's rounding, one for the skin's joints moving it), plus, posed, what `posed`
/// says. Normals get two of their 8-bit steps, uvs two of `uv_bits`'.
fn against_twin(
    model: &str,
    variant: &str,
    times: &[Option<f32>],
    (position_bits, uv_bits): (u32, u32),
    posed: Posed,
) {
    let twin = data(&format!("khronos/{model}/glTF/{model}.gltf"));
    let file = data(&format!("khronos/{model}/{variant}/{model}.gltf"));
    for &time in times {
        let a = world_triangles(&scene(&file, time));
        let b = world_triangles(&scene(&twin, time));
        let size = extent(&b);
        let step = size / ((1u32 << position_bits) - 1) as f32;
        let animation = match (time, posed) {
            (None, _) | (_, Posed::Exact) => 0.0,
            (Some(_), Posed::Rotations(bits)) => size * 2f32.powi(1 - bits as i32),
            (Some(_), Posed::Weights { bits, targets }) => {
                targets as f32 * size * 0.5 / ((1u32 << bits) - 1) as f32
            }
        };
        let tol = Tolerance {
            position: 2.0 * step + animation,
            normal: 2.0 / 127.0,
            uv: 2.0 / ((1u32 << uv_bits) - 1) as f32,
        };
        let worst = same_triangles(&a, &b, tol)
            .unwrap_or_else(|e| panic!("{model}/{variant} at {time:?}: {e}"));
        eprintln!("{model}/{variant} at {time:?}: {} triangles, worst error {worst:?} (tolerance {tol:?})", a.len());
    }
}

#[test]
fn meshopt_variants_have_their_twins_triangles() {
    // gltfpack -cc (tests/data/khronos/README.md): 14-bit positions, octahedral 8-bit normals,
    // 12-bit uvs; in the animations 12-bit quaternion-filtered rotations and 8-bit weights.
    against_twin("Box", "glTF-Meshopt", &[None], (14, 12), Posed::Exact);
    let times = [None, Some(0.4), Some(1.1)];
    let skin = Posed::Rotations(12);
    against_twin("RiggedFigure", "glTF-Meshopt", &times, (14, 12), skin);
    against_twin("RiggedFigure", "glTF-Meshopt-KHR", &times, (14, 12), skin);
    // -vpf: float positions through the exponential filter.
    against_twin(
        "RiggedFigure",
        "glTF-Meshopt-FloatPositions",
        &times,
        (14, 12),
        skin,
    );
    let morph = Posed::Weights {
        bits: 8,
        targets: 2,
    };
    against_twin(
        "AnimatedMorphCube",
        "glTF-Meshopt",
        &[None, Some(0.5), Some(1.5)],
        (14, 12),
        morph,
    );
}

#[test]
fn draco_variants_have_their_twins_triangles() {
    // Upstream's Draco files: 11-bit positions and 10-bit uvs (Box's are not quantized), 8-bit
    // octahedral normals; the animations are not compressed. MorphPrimitivesTest's morph
    // target (weight 0.5 at rest) is beside the stream: it lines up only if the decoded
    // points keep the encoder's order.
    let bits = (11, 10);
    against_twin("Box", "glTF-Draco", &[None], bits, Posed::Exact);
    let times = [None, Some(0.4), Some(1.1)];
    against_twin("RiggedFigure", "glTF-Draco", &times, bits, Posed::Exact);
    against_twin(
        "MorphPrimitivesTest",
        "glTF-Draco",
        &[None],
        bits,
        Posed::Exact,
    );
}

fn xxh3(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

fn basisu_hash(group: &str, file: &str) -> u64 {
    let refs: Value = serde_json::from_slice(
        &std::fs::read(data("ktx2/basisu_decodes.json")).expect("basisu_decodes.json"),
    )
    .expect("json");
    refs[group][file]["rgba_xxh3_64"]
        .as_u64()
        .unwrap_or_else(|| panic!("no reference for {file}"))
}

/// PSNR (dB) of `a` against `b` over RGB, both RGBA8 of one size.
fn psnr(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    let (mut se, mut n) = (0f64, 0f64);
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for c in 0..3 {
            se += (f64::from(pa[c]) - f64::from(pb[c])).powi(2);
            n += 1.0;
        }
    }
    10.0 * (255f64.powi(2) / (se / n)).log10()
}

#[test]
fn ktx2_textures_decode_as_basisu_does_and_near_their_jpeg_twin() {
    let man = |f: &str| data(&format!("khronos/CesiumMan/glTF/{f}"));
    let jpeg = scene(&man("CesiumMan.gltf"), None);
    let twin = &jpeg.images[0];
    // Codec error against the twin: ETC1S at quality 128 and UASTC (RDO 1.0), measured at
    // 33.6 and 44.9 dB; the floors are 3 dB under. A texture that lost a channel, came out
    // flipped or transcoded from the wrong slice is far below both.
    for (file, image, floor) in [
        (
            "CesiumMan-KTX2-ETC1S.gltf",
            "CesiumMan_img0_etc1s.ktx2",
            30.0,
        ),
        (
            "CesiumMan-KTX2-UASTC.gltf",
            "CesiumMan_img0_uastc.ktx2",
            41.0,
        ),
    ] {
        let s = scene(&man(file), None);
        let img = &s.images[0];
        assert_eq!((img.width, img.height), (twin.width, twin.height), "{file}");
        assert_eq!(
            xxh3(&img.pixels),
            basisu_hash("khronos", &format!("CesiumMan/glTF/{image}")),
            "{file}: the texels differ from basisu's own decode"
        );
        let db = psnr(&img.pixels, &twin.pixels);
        eprintln!("{file}: {db:.1} dB against the JPEG twin");
        assert!(
            db >= floor,
            "{file}: {db:.1} dB against the JPEG twin, under {floor}"
        );
    }
}

/// A one-quad scene whose base colour is `image` (copied beside it), through KHR_texture_basisu.
fn textured_quad(dir: &Path, image: &str, source: &Path) -> PathBuf {
    std::fs::copy(source, dir.join(image)).expect("copy image");
    let mut w = crate::gltf_writer::GltfWriter::new();
    let (p, uv, i) = w.uv_quad();
    let img = w.add("images", json!({"uri": image, "mimeType": "image/ktx2"}));
    let tex = w.add(
        "textures",
        json!({"extensions": {"KHR_texture_basisu": {"source": img}}}),
    );
    w.use_extension("KHR_texture_basisu", true);
    let mat = w.add(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": tex}}}),
    );
    let mesh = w.mesh(vec![
        json!({"attributes": {"POSITION": p, "TEXCOORD_0": uv}, "indices": i, "material": mat}),
    ]);
    let node = w.node(json!({ "mesh": mesh }));
    w.scene(&[node]);
    let path = dir.join("quad.gltf");
    std::fs::write(&path, serde_json::to_vec(&w.embedded()).expect("json")).expect("write");
    path
}

#[test]
fn ktx2_alpha_and_odd_sizes_decode_as_basisu_does() {
    let dir = tmp("alpha");
    let png = image::open(data("ktx2/ramp_alpha_70x50.png"))
        .expect("png")
        .into_rgba8();
    for (file, floor) in [
        ("ramp_alpha_70x50_etc1s.ktx2", 28.0),
        ("ramp_alpha_70x50_uastc.ktx2", 40.0),
        ("ramp_alpha_70x50_uastc-raw.ktx2", 40.0),
    ] {
        let s = scene(
            &textured_quad(&dir, file, &data(&format!("ktx2/{file}"))),
            None,
        );
        let img = &s.images[0];
        assert_eq!((img.width, img.height), (70, 50), "{file}");
        assert_eq!(
            xxh3(&img.pixels),
            basisu_hash("ktx2", file),
            "{file}: differs from basisu's decode"
        );
        // Alpha carries a hole of 0 and a ramp: a lost alpha slice reads 255 everywhere.
        let alpha_err = img
            .pixels
            .chunks_exact(4)
            .zip(png.as_raw().chunks_exact(4))
            .map(|(a, b)| (i32::from(a[3]) - i32::from(b[3])).abs())
            .max()
            .unwrap_or(0);
        assert!(alpha_err <= 40, "{file}: alpha off by up to {alpha_err}");
        let db = psnr(&img.pixels, png.as_raw());
        eprintln!("{file}: {db:.1} dB, alpha within {alpha_err}");
        assert!(db >= floor, "{file}: {db:.1} dB under {floor}");
    }
}

pub(crate) fn load_err(path: &Path) -> String {
    match load(path, &LoadOptions::default()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

/// A copy of `model/variant` in a folder of the test's, with `edit` applied to its JSON.
pub(crate) fn edited(
    test: &str,
    model: &str,
    variant: &str,
    edit: impl FnOnce(&mut Value),
) -> PathBuf {
    let dir = tmp(test);
    let src = data(&format!("khronos/{model}/{variant}"));
    for f in std::fs::read_dir(&src).expect("variant folder").flatten() {
        std::fs::copy(f.path(), dir.join(f.file_name())).expect("copy");
    }
    let path = dir.join(format!("{model}.gltf"));
    let mut g: Value = serde_json::from_slice(&std::fs::read(&path).expect("gltf")).expect("json");
    edit(&mut g);
    std::fs::write(&path, serde_json::to_vec(&g).expect("json")).expect("write");
    path
}

#[test]
fn broken_compressed_files_give_errors_naming_the_object() {
    // A meshopt stream cut short: the decoder's error, on its view.
    let p = edited("meshopt-short", "Box", "glTF-Meshopt", |g| {
        let ext = &mut g["bufferViews"][0]["extensions"]["EXT_meshopt_compression"];
        ext["byteLength"] = json!(ext["byteLength"].as_u64().unwrap() / 2);
    });
    let e = load_err(&p);
    assert!(
        e.contains("buffer view 0") && e.contains("does not decode"),
        "{e}"
    );
    // A count that does not fill the view.
    let p = edited("meshopt-count", "Box", "glTF-Meshopt", |g| {
        g["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["count"] = json!(5);
    });
    let e = load_err(&p);
    assert!(
        e.contains("buffer view 0") && e.contains("byteLength"),
        "{e}"
    );
    // An uncompressed view that reads the data-less fallback buffer.
    let p = edited("meshopt-fallback", "Box", "glTF-Meshopt", |g| {
        g["bufferViews"][0]["extensions"] = json!({});
    });
    let e = load_err(&p);
    assert!(e.contains("fallback buffer with no data"), "{e}");
    // A filter that does not apply to its stride.
    let p = edited("meshopt-filter", "Box", "glTF-Meshopt", |g| {
        // View 0 holds 4-byte normals; the quaternion filter needs 8.
        g["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["filter"] =
            json!("QUATERNION");
    });
    let e = load_err(&p);
    assert!(
        e.contains("buffer view 0") && e.contains("Quaternion"),
        "{e}"
    );
    // KTX2 files cut short, not Basis Universal, and with a forged size.
    let dir = tmp("ktx2-short");
    let bytes = std::fs::read(data("ktx2/ramp_alpha_70x50_etc1s.ktx2")).expect("ktx2");
    let short = dir.join("short.bin");
    std::fs::write(&short, &bytes[..bytes.len() / 2]).expect("write");
    let e = load_err(&textured_quad(&dir, "short.ktx2", &short));
    assert!(
        e.contains("image 0") && e.contains("short.ktx2") && e.contains("KTX2"),
        "{e}"
    );
    let with = |name: &str, edit: &dyn Fn(&mut Vec<u8>)| {
        let mut b = bytes.clone();
        edit(&mut b);
        let f = dir.join(format!("{name}.bin"));
        std::fs::write(&f, &b).expect("write");
        load_err(&textured_quad(&dir, &format!("{name}.ktx2"), &f))
    };
    // vkFormat R8G8B8A8_UNORM (37): not Basis Universal.
    let e = with("rgba8", &|b| {
        b[12..16].copy_from_slice(&37u32.to_le_bytes())
    });
    assert!(e.contains("rgba8.ktx2") && e.contains("KTX2"), "{e}");
    // A header claiming 4096x4096 over the 70x50 image's slices: the transcoder runs out of
    // data, an error naming the image.
    let e = with("forged", &|b| {
        b[20..24].copy_from_slice(&4096u32.to_le_bytes());
        b[24..28].copy_from_slice(&4096u32.to_le_bytes());
    });
    assert!(e.contains("forged.ktx2") && e.contains("KTX2"), "{e}");
}

/// Renders of each compressed variant agree with renders of its twin pixel by pixel within
/// noise (Welch's t-test over independent blocks, Sidak-corrected), from the twin's camera; and
/// at the same sample count the comparison rejects the twin with its texture turned upside
/// down, so it can see a texture's worth of difference.
#[test]
fn compressed_variants_render_like_their_twins() {
    use crate::common::{gpu, luminance_blocks, pixels_that_differ, settings};
    use vkrt::scene::Environment;
    let Some(gpu) = gpu("compressed_variants_render_like_their_twins") else {
        return;
    };
    const SIZE: u32 = 32;
    let (blocks, spp) = (8, 4);
    let lit = |path: PathBuf, time: Option<f32>| {
        let mut s = scene(&path, time);
        s.environment = Environment::Uniform(Vec3::ONE);
        s
    };
    let k = |rel: &str| data(&format!("khronos/{rel}"));
    let pairs = [
        ("Box/glTF-Meshopt/Box.gltf", "Box/glTF/Box.gltf", None),
        (
            "RiggedFigure/glTF-Meshopt/RiggedFigure.gltf",
            "RiggedFigure/glTF/RiggedFigure.gltf",
            Some(0.4),
        ),
        (
            "RiggedFigure/glTF-Draco/RiggedFigure.gltf",
            "RiggedFigure/glTF/RiggedFigure.gltf",
            Some(0.4),
        ),
        (
            "CesiumMan/glTF/CesiumMan-KTX2-ETC1S.gltf",
            "CesiumMan/glTF/CesiumMan.gltf",
            Some(0.5),
        ),
    ];
    let mut twin_blocks = None;
    for (variant, twin, time) in pairs {
        let b = lit(k(twin), time);
        let mut a = lit(k(variant), time);
        a.camera = b.camera.clone();
        let s = settings(SIZE, SIZE, 4, 3);
        let ra = luminance_blocks(&gpu.ctx, &a, s.clone(), blocks, spp);
        let rb = luminance_blocks(&gpu.ctx, &b, settings(SIZE, SIZE, 4, 4), blocks, spp);
        let (differ, pixels) = pixels_that_differ(&ra, &rb, 0.01);
        eprintln!("{variant}: {differ} of {pixels} pixels differ from {twin}");
        assert!(
            differ <= 2,
            "{variant}: {differ} of {pixels} pixels differ from its twin"
        );
        twin_blocks = Some((b, rb));
    }
    // The control: CesiumMan with its texture flipped vertically.
    let (mut flipped, rb) = twin_blocks.expect("pairs");
    let img = &mut flipped.images[0];
    let row = 4 * img.width as usize;
    let rows: Vec<Vec<u8>> = img
        .pixels
        .chunks_exact(row)
        .rev()
        .map(<[u8]>::to_vec)
        .collect();
    img.pixels = rows.concat();
    let rf = luminance_blocks(&gpu.ctx, &flipped, settings(SIZE, SIZE, 4, 3), blocks, spp);
    let (differ, pixels) = pixels_that_differ(&rf, &rb, 0.01);
    eprintln!("control (texture flipped): {differ} of {pixels} pixels differ");
    assert!(
        differ > 10,
        "a flipped texture went unseen: {differ} of {pixels} pixels differ"
    );
}
