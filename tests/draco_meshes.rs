//! KHR_draco_mesh_compression's errors: a Draco file that is wrong in any of the ways the
//! extension constrains (its stream, its attribute ids, its accessors' counts and types, its
//! mode, an accessor claimed by two streams) fails to load with a message naming the primitive
//! and what is wrong; primitives that share one stream and its accessors load; and an accessor
//! the streams leave without data is still the schema's error.
//! What decodes is checked against the uncompressed twins in compressed_assets.rs.

use serde_json::{json, Value};

use crate::compressed_assets::{edited, load_err};

/// Box/glTF-Draco with `edit` applied, and the load's error.
fn box_error(test: &str, edit: impl FnOnce(&mut Value)) -> String {
    load_err(&edited(test, "Box", "glTF-Draco", edit))
}

fn draco(g: &mut Value) -> &mut Value {
    &mut g["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]
}

fn expect(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "{e:?} does not say {p:?}");
    }
}

const PRIMITIVE: &str = "meshes[0].primitives[0]";

#[test]
fn a_broken_stream_is_named() {
    // Half the stream: the decoder's error.
    let e = box_error("draco-short", |g| {
        g["bufferViews"][0]["byteLength"] = json!(59);
    });
    expect(&e, &[PRIMITIVE, "does not decode"]);
    // A view that does not exist, and one past its buffer's end.
    let e = box_error("draco-view", |g| draco(g)["bufferView"] = json!(9));
    expect(&e, &[PRIMITIVE, "bufferView 9 does not exist"]);
    let e = box_error("draco-past-end", |g| {
        g["bufferViews"][0]["byteOffset"] = json!(8);
    });
    expect(&e, &[PRIMITIVE, "bytes 8..126"]);
    // Every byte flipped in turn: an error or a mesh, never a panic (the load returns).
    let path = edited("draco-flips", "Box", "glTF-Draco", |_| {});
    let bin = path.with_file_name("Box.bin");
    let bytes = std::fs::read(&bin).expect("Box0.bin");
    for i in 0..118 {
        let mut b = bytes.clone();
        b[i] ^= 0x5a;
        std::fs::write(&bin, &b).expect("write");
        let _ = vkrt::scene::gltf::load(&path, &Default::default());
    }
}

#[test]
fn attributes_must_match_their_accessors() {
    let e = box_error("draco-id", |g| draco(g)["attributes"]["NORMAL"] = json!(7));
    expect(&e, &[PRIMITIVE, "NORMAL", "no attribute with id 7"]);
    let e = box_error("draco-semantic", |g| {
        draco(g)["attributes"]["TEXCOORD_0"] = json!(0);
    });
    expect(
        &e,
        &[PRIMITIVE, "the primitive has no TEXCOORD_0 attribute"],
    );
    // POSITION is accessor 2 (24 points), the indices accessor 0 (36).
    let e = box_error("draco-count", |g| g["accessors"][2]["count"] = json!(23));
    expect(
        &e,
        &[PRIMITIVE, "accessor 2 has count 23", "decodes 24 points"],
    );
    let e = box_error("draco-indices-count", |g| {
        g["accessors"][0]["count"] = json!(33);
    });
    expect(
        &e,
        &[PRIMITIVE, "accessor 0 has count 33", "decodes 36 indices"],
    );
    let e = box_error("draco-type", |g| g["accessors"][2]["type"] = json!("VEC2"));
    expect(&e, &[PRIMITIVE, "POSITION", "3 x Float32", "2 x F32"]);
    let e = box_error("draco-component", |g| {
        g["accessors"][1]["componentType"] = json!(5122);
    });
    expect(&e, &[PRIMITIVE, "NORMAL", "3 x Float32", "I16"]);
    let e = box_error("draco-sparse", |g| {
        g["accessors"][1]["sparse"] = json!({"count": 1,
            "indices": {"bufferView": 0, "componentType": 5121},
            "values": {"bufferView": 0}});
    });
    expect(&e, &[PRIMITIVE, "accessor 1 is sparse"]);
}

#[test]
fn the_primitive_must_be_triangles_with_indices() {
    let e = box_error("draco-mode", |g| {
        g["meshes"][0]["primitives"][0]["mode"] = json!(0);
    });
    expect(&e, &[PRIMITIVE, "not TRIANGLES or TRIANGLE_STRIP"]);
    let e = box_error("draco-no-indices", |g| {
        g["meshes"][0]["primitives"][0]
            .as_object_mut()
            .expect("primitive")
            .remove("indices");
    });
    expect(&e, &[PRIMITIVE, "no indices accessor"]);
    let e = box_error("draco-bad-indices", |g| {
        g["accessors"][0]["componentType"] = json!(5126);
    });
    expect(&e, &[PRIMITIVE, "not an unsigned type"]);
    // Unsigned bytes would do for 24 points; a stream whose points outnumber them would not.
    let ok = edited("draco-u8", "Box", "glTF-Draco", |g| {
        g["accessors"][0]["componentType"] = json!(5121);
    });
    vkrt::scene::gltf::load(&ok, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    // RiggedFigure's stream has 370 points.
    let e = load_err(&edited(
        "draco-u8-short",
        "RiggedFigure",
        "glTF-Draco",
        |g| {
            let i = g["meshes"][0]["primitives"][0]["indices"]
                .as_u64()
                .expect("indices");
            g["accessors"][i as usize]["componentType"] = json!(5121);
        },
    ));
    expect(&e, &[PRIMITIVE, "does not fit the accessor's 1 bytes"]);
}

#[test]
fn an_accessor_is_filled_by_one_stream_and_none_is_left_empty() {
    // Primitives sharing one stream and its accessors (glTF-Transform writes identical geometry
    // so): decoded once, both placed.
    let shared = edited("draco-shared", "Box", "glTF-Draco", |g| {
        let p = g["meshes"][0]["primitives"][0].clone();
        g["meshes"][0]["primitives"]
            .as_array_mut()
            .expect("primitives")
            .push(p);
    });
    let s = vkrt::scene::gltf::load(&shared, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let triangles: Vec<usize> = s.meshes[0]
        .primitives
        .iter()
        .map(|p| p.indices.len() / 3)
        .collect();
    assert_eq!(triangles, [12, 12]);
    // Another stream (a second view of the same bytes) claiming the same accessors.
    let e = box_error("draco-claimed", |g| {
        let v = g["bufferViews"][0].clone();
        g["bufferViews"].as_array_mut().expect("views").push(v);
        let mut p = g["meshes"][0]["primitives"][0].clone();
        p["extensions"]["KHR_draco_mesh_compression"]["bufferView"] = json!(1);
        g["meshes"][0]["primitives"]
            .as_array_mut()
            .expect("primitives")
            .push(p);
    });
    expect(
        &e,
        &[
            "meshes[0].primitives[1]",
            "also filled by meshes[0].primitives[0]",
        ],
    );
    // Without the extension on the primitive nothing gives its accessors data: the schema's
    // error, as for any accessor without a view.
    let e = box_error("draco-missing", |g| {
        g["meshes"][0]["primitives"][0]
            .as_object_mut()
            .expect("primitive")
            .remove("extensions");
    });
    expect(&e, &["accessors[0].bufferView", "Missing data"]);
}
