//! Tests of what the generators write, read back from the files: the GLB's header and chunk
//! lengths, every accessor inside its view and every view inside the buffer, POSITION's min/max
//! equal to the data's, every index naming a vertex, and the counts the JSON promises.

use crate::{gltf, heightfield, instances, textures};
use serde_json::Value;
use std::path::PathBuf;

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scene-gen-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn u(v: &Value) -> usize {
    v.as_u64().expect("an unsigned integer") as usize
}

/// The bytes of accessor `a`, checked to lie inside its view and the view inside `bin`.
fn accessor_bytes<'a>(doc: &Value, bin: &'a [u8], a: usize) -> (&'a [u8], usize) {
    let acc = &doc["accessors"][a];
    let view = &doc["bufferViews"][u(&acc["bufferView"])];
    let (offset, len) = (u(&view["byteOffset"]), u(&view["byteLength"]));
    assert!(offset + len <= bin.len(), "view past the buffer");
    assert_eq!(offset % 4, 0, "view not aligned");
    let components = match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        t => panic!("type {t}"),
    };
    let count = u(&acc["count"]);
    assert_eq!(
        count * components * 4,
        len,
        "accessor {a} does not fill its view"
    );
    (&bin[offset..offset + len], count)
}

fn f32s(b: &[u8]) -> Vec<f32> {
    b.chunks(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn u32s(b: &[u8]) -> Vec<u32> {
    b.chunks(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// Checks every primitive of `doc` against `bin`; returns the triangles summed over meshes.
fn check_meshes(doc: &Value, bin: &[u8]) -> u64 {
    assert_eq!(u(&doc["buffers"][0]["byteLength"]), bin.len());
    let mut triangles = 0;
    for mesh in doc["meshes"].as_array().unwrap() {
        for prim in mesh["primitives"].as_array().unwrap() {
            let attrs = &prim["attributes"];
            let (pos, vertices) = accessor_bytes(doc, bin, u(&attrs["POSITION"]));
            let pos = f32s(pos);
            let acc = &doc["accessors"][u(&attrs["POSITION"])];
            for k in 0..3 {
                let lo = pos
                    .iter()
                    .skip(k)
                    .step_by(3)
                    .cloned()
                    .fold(f32::INFINITY, f32::min);
                let hi = pos
                    .iter()
                    .skip(k)
                    .step_by(3)
                    .cloned()
                    .fold(f32::NEG_INFINITY, f32::max);
                assert_eq!(acc["min"][k].as_f64().unwrap() as f32, lo, "POSITION min");
                assert_eq!(acc["max"][k].as_f64().unwrap() as f32, hi, "POSITION max");
            }
            let (nrm, n) = accessor_bytes(doc, bin, u(&attrs["NORMAL"]));
            assert_eq!(n, vertices);
            for v in f32s(nrm).chunks(3) {
                let l = v.iter().map(|x| x * x).sum::<f32>();
                assert!((l - 1.0).abs() < 1e-5, "normal of length^2 {l}");
            }
            if let Some(t) = attrs.get("TEXCOORD_0") {
                assert_eq!(accessor_bytes(doc, bin, u(t)).1, vertices);
            }
            let (idx, count) = accessor_bytes(doc, bin, u(&prim["indices"]));
            assert_eq!(doc["accessors"][u(&prim["indices"])]["componentType"], 5125);
            assert_eq!(count % 3, 0);
            assert!(u32s(idx).iter().all(|&i| (i as usize) < vertices));
            triangles += count as u64 / 3;
        }
    }
    triangles
}

/// The camera and the light that every scene has.
fn check_camera_and_light(doc: &Value) {
    assert_eq!(doc["extensionsUsed"][0], "KHR_lights_punctual");
    assert_eq!(
        doc["extensions"]["KHR_lights_punctual"]["lights"][0]["type"],
        "directional"
    );
    let nodes = doc["nodes"].as_array().unwrap();
    assert!(nodes.iter().any(|n| n["camera"] == 0));
    assert!(nodes
        .iter()
        .any(|n| n["extensions"]["KHR_lights_punctual"]["light"] == 0));
    assert_eq!(
        doc["scenes"][0]["nodes"].as_array().unwrap().len(),
        nodes.len()
    );
}

#[test]
fn heightfield_glb_is_consistent() {
    let dir = scratch("heightfield");
    let path = dir.join("hf.glb");
    let w = heightfield::write(&path, 20_000).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(w.bytes as usize, bytes.len());
    let (doc, bin) = gltf::read_glb(&bytes).unwrap();
    check_camera_and_light(&doc);
    let triangles = check_meshes(&doc, &bytes[bin]);
    assert_eq!(triangles, w.triangles);
    assert!((triangles as f64 - 20_000.0).abs() < 200.0, "{triangles}");
    let (nx, nz) = heightfield::grid(20_000);
    assert_eq!(w.vertices, (nx + 1) * (nz + 1));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn instances_glb_is_consistent() {
    let dir = scratch("instances");
    let path = dir.join("inst.glb");
    let w = instances::write(&path, 500, 6, 3).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let (doc, bin) = gltf::read_glb(&bytes).unwrap();
    check_camera_and_light(&doc);
    assert_eq!(check_meshes(&doc, &bytes[bin]), w.unique);
    assert_eq!(doc["meshes"].as_array().unwrap().len(), 6);
    let nodes = doc["nodes"].as_array().unwrap();
    let placed: Vec<_> = nodes.iter().filter(|n| n.get("mesh").is_some()).collect();
    assert_eq!(placed.len(), 500);
    // Every mesh is used, every instance is inside the cube, and the traced triangles add up.
    let tri = |m: usize| {
        let prim = &doc["meshes"][m]["primitives"][0];
        doc["accessors"][u(&prim["indices"])]["count"]
            .as_u64()
            .unwrap()
            / 3
    };
    let half = instances::half_extent(500);
    let mut used = [false; 6];
    let mut traced = 0;
    for n in &placed {
        used[u(&n["mesh"])] = true;
        traced += tri(u(&n["mesh"]));
        assert!(n["translation"]
            .as_array()
            .unwrap()
            .iter()
            .all(|t| t.as_f64().unwrap().abs() <= half));
    }
    assert!(used.iter().all(|&u| u));
    assert_eq!(traced, w.triangles);
    // The same seed gives the same file; another seed another.
    let again = dir.join("again.glb");
    instances::write(&again, 500, 6, 3).unwrap();
    assert_eq!(std::fs::read(&again).unwrap(), bytes);
    instances::write(&again, 500, 6, 4).unwrap();
    assert_ne!(std::fs::read(&again).unwrap(), bytes);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn textures_scene_is_consistent() {
    let dir = scratch("textures");
    let w = textures::write(&dir, 5, 32, 6).unwrap();
    assert_eq!(w.texels, 5 * 32 * 32);
    let doc: Value =
        serde_json::from_slice(&std::fs::read(dir.join("scene.gltf")).unwrap()).unwrap();
    check_camera_and_light(&doc);
    let bin = std::fs::read(dir.join(doc["buffers"][0]["uri"].as_str().unwrap())).unwrap();
    assert_eq!(check_meshes(&doc, &bin), 2 * 5);
    let images = doc["images"].as_array().unwrap();
    assert_eq!(images.len(), 5);
    let mut first = None;
    for (k, img) in images.iter().enumerate() {
        assert_eq!(
            doc["materials"][k]["pbrMetallicRoughness"]["baseColorTexture"]["index"],
            k
        );
        assert_eq!(u(&doc["textures"][k]["source"]), k);
        let png = image::open(dir.join(img["uri"].as_str().unwrap())).unwrap();
        assert_eq!((png.width(), png.height()), (32, 32));
        let png = png.to_rgb8().into_raw();
        match &first {
            None => first = Some(png),
            Some(f) => assert_ne!(f, &png, "texture {k} repeats texture 0"),
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}
