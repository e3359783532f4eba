//! glTF import (CPU only): the real sample models, hierarchies, cameras and lights, accessor
//! layouts, materials, every malformed-file error with its exact message, and a round trip of
//! the built-in Cornell box through `gltf_writer::export_scene`.

use crate::gltf_writer;

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};
use std::path::{Path, PathBuf};

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use gltf_writer::*;
use serde_json::json;
use vkrt::scene::gltf::{load, CameraChoice, GltfErrorKind, LoadOptions};
use vkrt::scene::{AlphaMode, Camera, Filter, Projection, PunctualKind, Sampler, Scene, Wrap};

use crate::make_beacon;

/// The repository's own models (tests/data/models/, each with its licence), so any clone runs
/// these tests. Beacon (CC0, made here) has DamagedHelmet's features: one mesh without tangents,
/// five textures (JPEG and PNG) with normal, occlusion and emissive maps, and a glow.
const BEACON: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/models/Beacon/Beacon.gltf"
);
const BEACON_GLB: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/models/Beacon/Beacon.glb"
);
const SUZANNE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/models/Suzanne/Suzanne.gltf"
);

/// A fresh, empty folder for one test's files.
/// Per process, so two runs at once do not write over each other's files.
fn tmp(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("gltf_import-{}", std::process::id()))
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn load_ok(path: &Path) -> Scene {
    load(path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(path: &Path) -> String {
    match load(path, &LoadOptions::default()) {
        Ok(_) => panic!("{} loaded, an error was expected", path.display()),
        Err(e) => e.to_string(),
    }
}

fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
    (a - b).abs().max_element() <= eps
}

fn mat_close(a: &Mat4, b: &Mat4, eps: f32) -> bool {
    a.to_cols_array()
        .iter()
        .zip(b.to_cols_array())
        .all(|(x, y)| (x - y).abs() <= eps)
}

const TRI: [Vec3; 3] = [
    Vec3::new(0.0, 0.0, 0.0),
    Vec3::new(1.0, 0.0, 0.0),
    Vec3::new(0.0, 1.0, 0.0),
];

/// One triangle mesh placed by one node.
fn one_triangle() -> GltfWriter {
    let mut w = GltfWriter::new();
    let m = w.simple_mesh(&TRI, None, None);
    let n = w.node(json!({ "mesh": m }));
    w.scene(&[n]);
    w
}

// ---------------------------------------------------------------------------------------------
// The real models

#[test]
fn beacon_gltf() {
    let s = load_ok(Path::new(BEACON));
    assert_eq!(s.name, "Beacon");
    assert_eq!(s.meshes.len(), 1);
    assert_eq!(s.meshes[0].primitives.len(), 1);
    assert_eq!(s.instances.len(), 1);
    // A 48 x 32 UV sphere: 2 x 48 x 32 triangles less the 2 x 48 that collapse at the poles.
    assert_eq!(s.triangle_count(), 2_976);
    let p = &s.meshes[0].primitives[0];
    // 49 x 33 vertices in the file (the seam and the poles already split); MikkTSpace may split
    // a few more where corners disagree.
    assert!(p.positions.len() >= 1_617, "{}", p.positions.len());
    println!("vertices after tangent generation: {}", p.positions.len());
    assert!(p.positions.len() < 1_617 + 50, "{}", p.positions.len());
    assert_eq!(p.normals.len(), p.positions.len());
    assert_eq!(p.uv0.len(), p.positions.len());
    assert_eq!(p.tangents.len(), p.positions.len(), "tangents generated");
    assert!(p.tangents.iter().all(|t| t.is_finite() && t.w.abs() == 1.0));
    assert!(p.uv1.is_empty());
    assert_eq!(s.materials.len(), 1, "no default material needed");
    assert_eq!(
        (s.textures.len(), s.images.len(), s.samplers.len()),
        (5, 5, 1)
    );
    // Each image keeps its own size (JPEG and PNG alike), decoded to RGBA8.
    for (img, size) in
        s.images
            .iter()
            .zip([(256, 128), (128, 128), (128, 128), (128, 128), (128, 128)])
    {
        assert_eq!((img.width, img.height), size, "{}", img.name);
        assert_eq!(img.pixels.len(), (size.0 * size.1 * 4) as usize);
    }
    let m = &s.materials[0];
    assert_eq!(m.name, "Beacon");
    assert_eq!(m.emission, Vec3::ONE);
    assert_eq!(m.emissive_texture.map(|r| r.texture), Some(2));
    // Texture 3 is the occlusion map: loaded, and ignored (a path tracer computes occlusion).
    assert_eq!(m.normal_texture.map(|r| r.texture), Some(4));
    assert_eq!(m.base_color_texture.map(|r| r.texture), Some(0));
    assert_eq!(m.metallic_roughness_texture.map(|r| r.texture), Some(1));
    assert_eq!(
        (m.metallic, m.roughness, m.base_color),
        (1.0, 1.0, Vec4::ONE)
    );
    // The emissive texture lights only the lamp windows: black on most of the sphere.
    let lit = s.images[2]
        .pixels
        .chunks_exact(4)
        .filter(|t| t[..3] != [0, 0, 0])
        .count() as f64
        / (128.0 * 128.0);
    assert!((0.01..0.2).contains(&lit), "{lit}");
    // The node turns the sphere 0.35 rad about X.
    let r = Mat4::from_quat(Quat::from_rotation_x(0.35));
    assert!(mat_close(&s.instances[0].transform, &r, 1e-6));
    // No camera in the file: framed.
    assert!(s.cameras.is_empty());
    let (lo, hi) = s.bounds().unwrap();
    assert_eq!(s.camera, Camera::frame_bounds(lo, hi, 1.0));
}

#[test]
fn beacon_glb_equals_gltf() {
    let a = load_ok(Path::new(BEACON));
    let b = load_ok(Path::new(BEACON_GLB));
    assert_eq!(b.triangle_count(), 2_976);
    let (pa, pb) = (&a.meshes[0].primitives[0], &b.meshes[0].primitives[0]);
    assert_eq!(pa.positions, pb.positions);
    assert_eq!(pa.indices, pb.indices);
    assert_eq!(pa.tangents, pb.tangents);
    assert_eq!(a.materials, b.materials);
    assert_eq!(a.textures.len(), b.textures.len());
    assert_eq!(a.images.len(), 5);
    for (x, y) in a.images.iter().zip(&b.images) {
        assert_eq!((x.width, x.height), (y.width, y.height));
        assert!(x.pixels == y.pixels, "image {} differs", x.name);
    }
}

/// Rewrites tests/data/models/Beacon/ from its generator (run by hand, then commit the files).
#[test]
#[ignore]
fn regenerate_beacon() {
    make_beacon::write(Path::new(BEACON).parent().unwrap());
}

/// The committed Beacon is what make_beacon.rs writes: same document, same geometry (to float
/// rounding of sin and cos), same lossless PNGs, and JPEGs within an encoder's difference.
#[test]
fn beacon_files_are_what_the_generator_writes() {
    let dir = tmp("beacon_generator");
    make_beacon::write(&dir);
    for name in ["Beacon.gltf", "Beacon.glb"] {
        let (fresh, committed) = (
            load_ok(&dir.join(name)),
            load_ok(&Path::new(BEACON).with_file_name(name)),
        );
        let (f, c) = (
            &fresh.meshes[0].primitives[0],
            &committed.meshes[0].primitives[0],
        );
        assert_eq!(f.indices, c.indices, "{name}: regenerate_beacon and commit");
        assert!(
            f.positions
                .iter()
                .zip(&c.positions)
                .all(|(x, y)| close(*x, *y, 1e-6))
                && f.positions.len() == c.positions.len(),
            "{name}: geometry differs: run regenerate_beacon and commit"
        );
        assert_eq!(fresh.materials, committed.materials, "{name}");
        for (x, y) in fresh.images.iter().zip(&committed.images) {
            assert_eq!(
                (x.width, x.height),
                (y.width, y.height),
                "{name} {}",
                x.name
            );
            let worst = x
                .pixels
                .iter()
                .zip(&y.pixels)
                .map(|(a, b)| a.abs_diff(*b))
                .max()
                .unwrap();
            let allowed = if x.name.ends_with(".png") { 0 } else { 8 };
            assert!(
                worst <= allowed,
                "{name} {}: texels differ by {worst}",
                x.name
            );
        }
    }
}

#[test]
fn suzanne() {
    let s = load_ok(Path::new(SUZANNE));
    assert_eq!(s.meshes.len(), 1);
    assert_eq!(s.triangle_count(), 3_936);
    let p = &s.meshes[0].primitives[0];
    assert_eq!(p.positions.len(), 11_808);
    assert_eq!(p.tangents.len(), 11_808, "the file's tangents");
    assert_eq!((p.normals.len(), p.uv0.len()), (11_808, 11_808));
    assert_eq!(
        (s.textures.len(), s.images.len(), s.materials.len()),
        (2, 2, 1)
    );
    let m = &s.materials[0];
    assert_eq!(m.name, "Suzanne");
    assert!(m.normal_texture.is_none() && m.emissive_texture.is_none());
    assert_eq!(m.base_color_texture.map(|r| r.texture), Some(0));
    assert_eq!(m.metallic_roughness_texture.map(|r| r.texture), Some(1));
}

/// Suzanne ships tangents; drop them, give it a normal texture, and generate them. Their xyz
/// must follow Suzanne's (dP/du). Their sign must follow the spec's normal-map convention (+Y is
/// up in the image, i.e. towards -v, with bitangent = cross(N, T) * w, as the Khronos sample
/// viewer and Blender's exporter have it), checked against each triangle's own UV orientation.
/// Suzanne's exporter (VKTS) wrote the other handedness (bitangent towards +v): its w is +1
/// where its UV layout is mirrored, so our w is everywhere the opposite of the file's.
#[test]
fn generated_tangents_follow_uv_orientation_on_suzanne() {
    let authored = load_ok(Path::new(SUZANNE));
    let dir = tmp("suzanne_tangents");
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(SUZANNE).unwrap()).unwrap();
    let assets = Path::new(SUZANNE).parent().unwrap();
    doc["buffers"][0]["uri"] = json!(assets.join("Suzanne.bin").to_str().unwrap());
    for img in doc["images"].as_array_mut().unwrap() {
        let uri = img["uri"].as_str().unwrap().to_string();
        img["uri"] = json!(assets.join(uri).to_str().unwrap());
    }
    doc["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("TANGENT");
    doc["materials"][0]["normalTexture"] = json!({ "index": 0 });
    let path = dir.join("suzanne_no_tangents.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let outside = LoadOptions {
        allow_outside_paths: true,
        ..LoadOptions::default()
    };
    let generated = load(&path, &outside).unwrap_or_else(|e| panic!("{e}"));
    let (a, g) = (
        &authored.meshes[0].primitives[0],
        &generated.meshes[0].primitives[0],
    );
    assert_eq!(a.indices.len(), g.indices.len());
    let (mut same_direction, mut opposite_sign, mut oriented, mut faces) = (0, 0, 0, 0);
    for (k, (&ia, &ig)) in a.indices.iter().zip(&g.indices).enumerate() {
        let (ta, tg) = (a.tangents[ia as usize], g.tangents[ig as usize]);
        same_direction += usize::from(ta.truncate().dot(tg.truncate()) > 0.95);
        opposite_sign += usize::from(ta.w == -tg.w);
        if k % 3 == 0 {
            // This triangle's dP/du and dP/dv, and the handedness the spec asks for.
            let t = k / 3;
            let [p0, p1, p2] = g.triangle(t);
            let [u0, u1, u2] = g.triangle_uv(t, 0);
            let (e1, e2, d1, d2) = (p1 - p0, p2 - p0, u1 - u0, u2 - u0);
            let det = d1.x * d2.y - d2.x * d1.y;
            if det.abs() < 1e-12 {
                continue;
            }
            let dpdu = (e1 * d2.y - e2 * d1.y) / det;
            let dpdv = (e2 * d1.x - e1 * d2.x) / det;
            let n = e1.cross(e2);
            let h = if n.cross(dpdu).dot(-dpdv) > 0.0 {
                1.0
            } else {
                -1.0
            };
            faces += 1;
            oriented += usize::from((0..3).all(|c| g.tangents[g.indices[k + c] as usize].w == h));
        }
    }
    let corners = a.indices.len();
    println!(
        "tangent xyz agree at {same_direction} of {corners} corners (Suzanne's are per face); \
         {oriented} of {faces} triangles have the spec's handedness"
    );
    assert!(
        same_direction as f64 > 0.75 * corners as f64,
        "{same_direction}"
    );
    assert_eq!(opposite_sign, corners);
    assert_eq!(oriented, faces);
}

// ---------------------------------------------------------------------------------------------
// Hierarchy, instancing, scenes

#[test]
fn child_world_is_parent_times_child() {
    let dir = tmp("hierarchy");
    let mut w = GltfWriter::new();
    let m = w.simple_mesh(&TRI, None, None);
    let child =
        w.node(json!({ "mesh": m, "scale": [2.0, 1.0, 1.0], "translation": [0.0, 1.0, 0.0] }));
    let q = Quat::from_rotation_z(FRAC_PI_2);
    let parent = w.node(json!({
        "children": [child],
        "translation": [1.0, 2.0, 3.0],
        "rotation": q.to_array(),
    }));
    w.scene(&[parent]);
    let path = dir.join("h.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    assert_eq!(s.instances.len(), 1);
    let parent_m = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0)) * Mat4::from_quat(q);
    let child_m = Mat4::from_translation(Vec3::Y) * Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0));
    let t = s.instances[0].transform;
    assert!(mat_close(&t, &(parent_m * child_m), 1e-6), "{t}");
    // Vertex (1,0,0): scaled to (2,0,0), moved to (2,1,0), turned to (-1,2,0), moved to (0,4,3).
    let v = t.transform_point3(TRI[1]);
    assert!(close(v, Vec3::new(0.0, 4.0, 3.0), 1e-5), "{v}");
    // The other order would put it at (2,4,3).
    let wrong = (child_m * parent_m).transform_point3(TRI[1]);
    assert!(close(wrong, Vec3::new(2.0, 4.0, 3.0), 1e-5));
}

#[test]
fn matrix_and_trs_nodes_agree() {
    let dir = tmp("matrix_trs");
    let mut w = GltfWriter::new();
    let m = w.simple_mesh(&TRI, None, None);
    let s45 = FRAC_PI_4.sin();
    let trs = w.node(json!({
        "mesh": m,
        "translation": [1.0, 2.0, 3.0],
        "rotation": [0.0, s45, 0.0, s45],
        "scale": [2.0, 3.0, 4.0],
    }));
    // The same by hand, column-major: 90 degrees about Y takes x to -z and z to x.
    let mat = w.node(json!({
        "mesh": m,
        "matrix": [0.0, 0.0, -2.0, 0.0, 0.0, 3.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 1.0],
    }));
    w.scene(&[trs, mat]);
    let path = dir.join("m.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    assert_eq!(s.instances.len(), 2);
    assert!(mat_close(
        &s.instances[0].transform,
        &s.instances[1].transform,
        1e-6
    ));
    let v = s.instances[1]
        .transform
        .transform_point3(Vec3::new(1.0, 1.0, 1.0));
    assert!(close(v, Vec3::new(5.0, 5.0, 1.0), 1e-6), "{v}");
}

#[test]
fn two_nodes_one_mesh_is_one_mesh_two_instances() {
    let dir = tmp("instancing");
    let mut w = GltfWriter::new();
    let m = w.simple_mesh(&TRI, Some(&[0, 1, 2]), None);
    let _unused = w.simple_mesh(&TRI, None, None);
    let a = w.node(json!({ "mesh": m }));
    let b = w.node(json!({ "mesh": m, "translation": [5.0, 0.0, 0.0] }));
    let _outside = w.node(json!({ "mesh": 1 }));
    w.scene(&[a, b]);
    let path = dir.join("i.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    assert_eq!(s.meshes.len(), 1, "only the placed mesh, once");
    assert_eq!(s.instances.len(), 2);
    assert!(s.instances.iter().all(|i| i.mesh == 0));
    assert_eq!(s.triangle_count(), 2);
    assert_eq!(
        s.instances[1].transform.w_axis.truncate(),
        Vec3::new(5.0, 0.0, 0.0)
    );
}

#[test]
fn default_scene_choice() {
    let dir = tmp("scenes");
    let mut w = GltfWriter::new();
    let m = w.simple_mesh(&TRI, None, None);
    let a = w.node(json!({ "mesh": m }));
    let b = w.node(json!({ "mesh": m, "translation": [0.0, 0.0, 7.0] }));
    w.add("scenes", json!({ "nodes": [a] }));
    w.add("scenes", json!({ "nodes": [b] }));
    w.root["scene"] = json!(1);
    let path = dir.join("s.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    assert_eq!(s.instances.len(), 1);
    assert_eq!(
        s.instances[0].transform.w_axis.z, 7.0,
        "the `scene` property wins"
    );

    w.root.as_object_mut().unwrap().remove("scene");
    w.write_embedded(&path);
    assert_eq!(
        load_ok(&path).instances[0].transform.w_axis.z,
        0.0,
        "else scene 0"
    );

    w.root.as_object_mut().unwrap().remove("scenes");
    w.write_embedded(&path);
    assert_eq!(load_ok(&path).instances.len(), 2, "else every root node");
}

// ---------------------------------------------------------------------------------------------
// Cameras and lights

fn camera_file(dir: &Path) -> PathBuf {
    let mut w = one_triangle();
    let persp = w.add(
        "cameras",
        json!({ "name": "front", "type": "perspective",
                "perspective": { "yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1 } }),
    );
    let ortho = w.add(
        "cameras",
        json!({ "type": "orthographic",
                "orthographic": { "xmag": 3.0, "ymag": 2.0, "znear": 0.1, "zfar": 100.0 } }),
    );
    let q = Quat::from_rotation_y(0.5);
    // Scaled camera node: the scale must go, rotation and translation stay.
    let a = w.node(json!({ "camera": persp, "translation": [0.0, 1.0, 5.0],
                           "rotation": q.to_array(), "scale": [3.0, 3.0, 3.0] }));
    let inner = w.node(json!({ "camera": ortho, "translation": [0.0, 0.0, 2.0] }));
    let b = w.node(json!({ "name": "rig", "children": [inner], "translation": [10.0, 0.0, 0.0] }));
    let roots = w.root["scenes"][0]["nodes"].as_array().unwrap().clone();
    let mut roots: Vec<usize> = roots.iter().map(|v| v.as_u64().unwrap() as usize).collect();
    roots.extend([a, b]);
    w.root["scenes"][0]["nodes"] = json!(roots);
    let path = dir.join("cameras.gltf");
    w.write_embedded(&path);
    path
}

#[test]
fn cameras_perspective_orthographic_and_choice() {
    let dir = tmp("cameras");
    let path = camera_file(&dir);
    let s = load_ok(&path);
    assert_eq!(s.cameras.len(), 2);
    assert_eq!(s.cameras[0].name, "front");
    assert_eq!(s.cameras[1].name, "camera 1", "no camera or node name");
    let expected =
        Mat4::from_rotation_translation(Quat::from_rotation_y(0.5), Vec3::new(0.0, 1.0, 5.0));
    assert!(mat_close(&s.cameras[0].camera.transform, &expected, 1e-5));
    assert_eq!(
        s.cameras[0].camera.projection,
        Projection::Perspective {
            yfov: 0.8,
            aspect_ratio: Some(1.5)
        }
    );
    assert_eq!(
        s.cameras[1].camera.projection,
        Projection::Orthographic { ymag: 2.0 }
    );
    assert_eq!(s.cameras[1].camera.position(), Vec3::new(10.0, 0.0, 2.0));
    assert_eq!(s.camera, s.cameras[0].camera, "the first camera by default");

    let with = |camera| {
        load(
            &path,
            &LoadOptions {
                camera: Some(camera),
                aspect: 1.0,
                ..LoadOptions::default()
            },
        )
    };
    assert_eq!(
        with(CameraChoice::Index(1)).unwrap().camera,
        s.cameras[1].camera
    );
    assert_eq!(
        with(CameraChoice::Name("front".into())).unwrap().camera,
        s.cameras[0].camera
    );
    assert_eq!(
        with(CameraChoice::Name("camera 1".into())).unwrap().camera,
        s.cameras[1].camera
    );
    let e = with(CameraChoice::Name("top".into())).unwrap_err();
    assert_eq!(e.kind, GltfErrorKind::Camera);
    assert_eq!(
        e.to_string(),
        format!(
            "{}: camera 'top': does not exist; the file's cameras are 0 'front', 1 'camera 1'",
            path.display()
        )
    );
    assert_eq!(
        with(CameraChoice::Index(2)).unwrap_err().to_string(),
        format!(
            "{}: camera 2: does not exist; the file's cameras are 0 'front', 1 'camera 1'",
            path.display()
        )
    );
}

#[test]
fn no_camera_frames_the_bounds() {
    let dir = tmp("framing");
    let w = one_triangle();
    let path = dir.join("f.gltf");
    w.write_embedded(&path);
    let s = load(
        &path,
        &LoadOptions {
            camera: None,
            aspect: 2.0,
            ..LoadOptions::default()
        },
    )
    .unwrap();
    assert!(s.cameras.is_empty());
    assert_eq!(
        s.camera,
        Camera::frame_bounds(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), 2.0)
    );
    let e = load(
        &path,
        &LoadOptions {
            camera: Some(CameraChoice::Index(0)),
            aspect: 2.0,
            ..LoadOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: camera 0: does not exist; the file has no cameras",
            path.display()
        )
    );
}

#[test]
fn punctual_lights_in_world_space() {
    let dir = tmp("lights");
    let mut w = one_triangle();
    w.use_extension("KHR_lights_punctual", false);
    w.root["extensions"] = json!({ "KHR_lights_punctual": { "lights": [
        { "type": "point", "color": [1.0, 0.5, 0.25], "intensity": 4.0, "name": "bulb" },
        { "type": "spot", "intensity": 2.0, "range": 9.0, "spot": { "innerConeAngle": 0.1, "outerConeAngle": 0.6 } },
        { "type": "directional", "intensity": 3.0 },
    ] } });
    let point = w.node(json!({ "translation": [1.0, 2.0, 3.0], "extensions": { "KHR_lights_punctual": { "light": 0 } } }));
    // The spot hangs under a parent turned -90 degrees about X: its -Z points down.
    let spot = w.node(json!({ "name": "lamp", "translation": [0.0, 0.0, 2.0], "extensions": { "KHR_lights_punctual": { "light": 1 } } }));
    let q = Quat::from_rotation_x(-FRAC_PI_2);
    let parent =
        w.node(json!({ "children": [spot], "rotation": q.to_array(), "scale": [5.0, 5.0, 5.0] }));
    let sun = w.node(json!({ "rotation": Quat::from_rotation_y(FRAC_PI_2).to_array(), "extensions": { "KHR_lights_punctual": { "light": 2 } } }));
    let mut roots = vec![0usize];
    roots.extend([point, parent, sun]);
    w.root["scenes"][0]["nodes"] = json!(roots);
    let path = dir.join("l.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    assert_eq!(s.lights.len(), 3);
    let l = &s.lights[0];
    assert_eq!((l.name.as_str(), l.kind), ("bulb", PunctualKind::Point));
    assert_eq!(l.intensity, Vec3::new(4.0, 2.0, 1.0));
    assert_eq!(l.position, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(l.range, None);
    let l = &s.lights[1];
    assert_eq!(l.name, "lamp");
    assert_eq!(
        l.kind,
        PunctualKind::Spot {
            inner_cone: 0.1,
            outer_cone: 0.6
        }
    );
    assert_eq!(l.range, Some(9.0));
    assert_eq!(l.intensity, Vec3::splat(2.0));
    assert!(
        close(l.position, Vec3::new(0.0, 10.0, 0.0), 1e-5),
        "{}",
        l.position
    );
    assert!(close(l.direction, -Vec3::Y, 1e-6), "{}", l.direction);
    let l = &s.lights[2];
    assert_eq!(l.kind, PunctualKind::Directional);
    assert!(close(l.direction, -Vec3::X, 1e-6), "{}", l.direction);
}

// ---------------------------------------------------------------------------------------------
// Accessors

#[test]
fn quantized_and_normalized_attributes() {
    let dir = tmp("quantized");
    let mut w = GltfWriter::new();
    w.use_extension("KHR_mesh_quantization", true);
    // i16 normalized positions, padded to 8-byte strides as the spec's alignment asks.
    let pos: [i16; 12] = [0, 0, 0, 0, 32767, 0, -32767, 0, 0, 16384, 0, 0];
    let v = w.view(bytemuck::cast_slice(&pos), Some(8));
    let p = w.accessor(Some(v), 0, SHORT, "VEC3", 3, true);
    w.root["accessors"][p]["min"] = json!([0.0, 0.0, -1.0]);
    w.root["accessors"][p]["max"] = json!([1.0, 0.5, 0.0]);
    let uv: [u16; 6] = [0, 65535, 65535, 0, 32768, 13107];
    let t = w.data(&uv, UNSIGNED_SHORT, "VEC2", 3, true);
    let nrm: [i8; 12] = [127, 0, 0, 0, 0, -128, 0, 0, 0, 0, 127, 0];
    let nv = w.view(bytemuck::cast_slice(&nrm), Some(4));
    let n = w.accessor(Some(nv), 0, BYTE, "VEC3", 3, true);
    let m = w.mesh(vec![
        json!({ "attributes": { "POSITION": p, "TEXCOORD_0": t, "NORMAL": n } }),
    ]);
    // u8 positions, not normalized.
    let pos8: [u8; 12] = [1, 2, 3, 0, 4, 5, 6, 0, 7, 8, 9, 0];
    let v8 = w.view(&pos8, Some(4));
    let p8 = w.accessor(Some(v8), 0, UNSIGNED_BYTE, "VEC3", 3, false);
    w.root["accessors"][p8]["min"] = json!([1.0, 2.0, 3.0]);
    w.root["accessors"][p8]["max"] = json!([7.0, 8.0, 9.0]);
    let m8 = w.mesh(vec![json!({ "attributes": { "POSITION": p8 } })]);
    let a = w.node(json!({ "mesh": m }));
    let b = w.node(json!({ "mesh": m8 }));
    w.scene(&[a, b]);
    let path = dir.join("q.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    let prim = &s.meshes[0].primitives[0];
    assert_eq!(
        prim.positions,
        [
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(0.0, 16384.0 / 32767.0, 0.0)
        ]
    );
    assert_eq!(
        prim.uv0,
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(32768.0 / 65535.0, 0.2)
        ]
    );
    assert_eq!(prim.normals, [Vec3::X, -Vec3::Y, Vec3::Z]);
    assert_eq!(
        s.meshes[1].primitives[0].positions,
        [
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(4.0, 5.0, 6.0),
            Vec3::new(7.0, 8.0, 9.0)
        ]
    );
}

#[test]
fn index_types_and_non_indexed_primitives_agree() {
    let dir = tmp("indices");
    let quad = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
    let idx = [0u32, 1, 2, 0, 2, 3];
    let mut w = GltfWriter::new();
    let p = w.positions(&quad);
    let i8 = w.indices_u8(&idx.map(|i| i as u8));
    let i16 = w.indices_u16(&idx.map(|i| i as u16));
    let i32 = w.indices_u32(&idx);
    let unrolled: Vec<Vec3> = idx.iter().map(|&i| quad[i as usize]).collect();
    let pu = w.positions(&unrolled);
    let prims = vec![
        json!({ "attributes": { "POSITION": p }, "indices": i8 }),
        json!({ "attributes": { "POSITION": p }, "indices": i16 }),
        json!({ "attributes": { "POSITION": p }, "indices": i32 }),
        json!({ "attributes": { "POSITION": pu } }),
        json!({ "attributes": { "POSITION": p }, "mode": TRIANGLE_FAN }),
        json!({ "attributes": { "POSITION": p }, "indices": w.indices_u8(&[1, 2, 0, 3]), "mode": TRIANGLE_STRIP }),
        json!({ "attributes": { "POSITION": p }, "mode": LINES }),
    ];
    let m = w.mesh(prims);
    let n = w.node(json!({ "mesh": m }));
    w.scene(&[n]);
    let path = dir.join("i.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    let prims = &s.meshes[0].primitives;
    assert_eq!(prims.len(), 6, "the LINES primitive is skipped");
    let triangles = |k: usize| -> Vec<[Vec3; 3]> {
        (0..prims[k].triangle_count())
            .map(|t| prims[k].triangle(t))
            .collect()
    };
    for k in 1..4 {
        assert_eq!(triangles(k), triangles(0), "primitive {k}");
    }
    assert_eq!(prims[3].indices, [0, 1, 2, 3, 4, 5]);
    // Fan 0-1-2-3: (1,2,0), (2,3,0): the quad, same orientation.
    assert_eq!(prims[4].indices, [1, 2, 0, 2, 3, 0]);
    // Strip 1-2-0-3: (1,2,0), (2,3,0) after the odd triangle's swap.
    assert_eq!(prims[5].indices, [1, 2, 0, 2, 3, 0]);
    for (k, prim) in prims.iter().enumerate().skip(4) {
        for t in 0..2 {
            let [a, b, c] = prim.triangle(t);
            assert!(
                (b - a).cross(c - a).z > 0.0,
                "primitive {k} triangle {t} faces +Z"
            );
        }
    }
}

#[test]
fn sparse_and_interleaved_accessors() {
    let dir = tmp("sparse");
    let mut w = GltfWriter::new();
    // Interleaved position + normal, stride 24.
    let data: [f32; 18] = [
        0.0, 0.0, 0.0, 0.0, 0.0, 1.0, //
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, //
        0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let v = w.view(bytemuck::cast_slice(&data), Some(24));
    let p = w.accessor(Some(v), 0, FLOAT, "VEC3", 3, false);
    let n = w.accessor(Some(v), 12, FLOAT, "VEC3", 3, false);
    w.root["accessors"][p]["min"] = json!([0.0, 0.0, 0.0]);
    w.root["accessors"][p]["max"] = json!([1.0, 1.0, 0.0]);
    // Sparse over zeros (no buffer view): vertices 1 and 2 replaced.
    let si = w.view(bytemuck::cast_slice(&[1u16, 2u16]), None);
    let sv = w.view(
        bytemuck::cast_slice(&[2.0f32, 0.0, 0.0, 0.0, 3.0, 0.0]),
        None,
    );
    let sp = w.accessor(None, 0, FLOAT, "VEC3", 3, false);
    w.root["accessors"][sp]["sparse"] = json!({
        "count": 2,
        "indices": { "bufferView": si, "componentType": UNSIGNED_SHORT },
        "values": { "bufferView": sv },
    });
    w.root["accessors"][sp]["min"] = json!([0.0, 0.0, 0.0]);
    w.root["accessors"][sp]["max"] = json!([2.0, 3.0, 0.0]);
    // Sparse over the interleaved positions: vertex 0 moved.
    let si2 = w.view(&[0u8], None);
    let sv2 = w.view(bytemuck::cast_slice(&[-1.0f32, -1.0, 0.0]), None);
    let sp2 = w.accessor(Some(v), 0, FLOAT, "VEC3", 3, false);
    w.root["accessors"][sp2]["sparse"] = json!({
        "count": 1,
        "indices": { "bufferView": si2, "componentType": UNSIGNED_BYTE },
        "values": { "bufferView": sv2 },
    });
    w.root["accessors"][sp2]["min"] = json!([-1.0, -1.0, 0.0]);
    w.root["accessors"][sp2]["max"] = json!([1.0, 1.0, 0.0]);
    let m = w.mesh(vec![
        json!({ "attributes": { "POSITION": p, "NORMAL": n } }),
        json!({ "attributes": { "POSITION": sp } }),
        json!({ "attributes": { "POSITION": sp2 } }),
    ]);
    let node = w.node(json!({ "mesh": m }));
    w.scene(&[node]);
    let path = dir.join("s.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    let prims = &s.meshes[0].primitives;
    assert_eq!(prims[0].positions, TRI);
    assert_eq!(prims[0].normals, [Vec3::Z; 3]);
    assert_eq!(
        prims[1].positions,
        [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 0.0)
        ]
    );
    assert_eq!(
        prims[2].positions,
        [Vec3::new(-1.0, -1.0, 0.0), TRI[1], TRI[2]]
    );
}

#[test]
fn external_bin_with_a_percent_encoded_name_and_a_glb() {
    let dir = tmp("external");
    let w = one_triangle();
    let path = dir.join("t.gltf");
    w.write_with_bin(&path, "my data.bin", "my%20data.bin");
    assert_eq!(load_ok(&path).meshes[0].primitives[0].positions, TRI);
    let glb = dir.join("t.glb");
    w.write_glb(&glb);
    let s = load_ok(&glb);
    assert_eq!(s.name, "t");
    assert_eq!(s.meshes[0].primitives[0].positions, TRI);
}

// ---------------------------------------------------------------------------------------------
// Materials, textures, images

fn png(w: u32, h: u32, rgba: [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_pixel(w, h, image::Rgba(rgba));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

#[test]
fn materials_textures_and_samplers() {
    use base64::Engine as _;
    let dir = tmp("materials");
    let mut w = GltfWriter::new();
    for e in [
        "KHR_materials_specular",
        "KHR_materials_emissive_strength",
        "KHR_materials_ior",
        "KHR_texture_transform",
    ] {
        w.use_extension(e, false);
    }
    let data_uri = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png(2, 1, [10, 20, 30, 40]))
    );
    w.add("images", json!({ "uri": data_uri, "name": "embedded" }));
    std::fs::write(dir.join("red pixel.png"), png(1, 1, [255, 0, 0, 255])).unwrap();
    w.add("images", json!({ "uri": "red%20pixel.png" }));
    w.add(
        "samplers",
        json!({ "magFilter": 9728, "minFilter": 9985, "wrapS": 33071, "wrapT": 33648 }),
    );
    w.add("samplers", json!({ "magFilter": 9729, "minFilter": 9728 }));
    w.add("textures", json!({ "source": 0, "sampler": 0 }));
    w.add("textures", json!({ "source": 1 }));
    w.add("textures", json!({ "source": 1 }));
    w.add("textures", json!({ "source": 0, "sampler": 1 }));
    let transform =
        json!({ "offset": [0.5, 0.25], "rotation": 0.3, "scale": [2.0, 3.0], "texCoord": 1 });
    w.add("materials", json!({
        "name": "full",
        "pbrMetallicRoughness": {
            "baseColorFactor": [0.5, 0.6, 0.7, 0.8],
            "baseColorTexture": { "index": 0, "extensions": { "KHR_texture_transform": transform } },
            "metallicFactor": 0.25, "roughnessFactor": 0.75,
            "metallicRoughnessTexture": { "index": 1, "texCoord": 1 },
        },
        "normalTexture": { "index": 2, "scale": 0.5, "extensions": { "KHR_texture_transform": { "rotation": 1.0 } } },
        "occlusionTexture": { "index": 2 },
        "emissiveFactor": [1.0, 0.5, 0.0],
        "emissiveTexture": { "index": 3 },
        "alphaMode": "MASK",
        "doubleSided": true,
        "extensions": {
            "KHR_materials_emissive_strength": { "emissiveStrength": 4.0 },
            "KHR_materials_specular": {
                "specularFactor": 0.3, "specularTexture": { "index": 1 },
                "specularColorFactor": [0.9, 0.8, 0.7], "specularColorTexture": { "index": 0 },
            },
            "KHR_materials_ior": { "ior": 1.33 },
        },
    }));
    w.add("materials", json!({ "alphaMode": "BLEND" }));
    w.add(
        "materials",
        json!({ "alphaMode": "MASK", "alphaCutoff": 0.25 }),
    );
    let p = w.positions(&TRI);
    let uv = w.vec2(&[Vec2::ZERO, Vec2::X, Vec2::Y]);
    let nrm = w.vec3(&[Vec3::Z; 3]);
    let attrs = json!({ "POSITION": p, "NORMAL": nrm, "TEXCOORD_0": uv, "TEXCOORD_1": uv });
    let m = w.mesh(vec![
        json!({ "attributes": attrs, "material": 0 }),
        json!({ "attributes": attrs, "material": 1 }),
        json!({ "attributes": attrs, "material": 2 }),
        json!({ "attributes": attrs }),
        json!({ "attributes": { "POSITION": p } }),
    ]);
    let n = w.node(json!({ "mesh": m }));
    w.scene(&[n]);
    let path = dir.join("m.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);

    assert_eq!(s.images.len(), 2);
    assert_eq!((s.images[0].width, s.images[0].height), (2, 1));
    assert_eq!(s.images[0].pixels, [10, 20, 30, 40, 10, 20, 30, 40]);
    assert_eq!(s.images[0].name, "embedded");
    assert_eq!(s.images[1].pixels, [255, 0, 0, 255]);
    assert_eq!(
        s.samplers.len(),
        3,
        "two of the file's and one default for both sampler-less textures"
    );
    assert_eq!(
        s.samplers[0],
        Sampler {
            mag_filter: Filter::Nearest,
            min_filter: Filter::Linear,
            mipmap_filter: Some(Filter::Nearest),
            wrap_s: Wrap::ClampToEdge,
            wrap_t: Wrap::MirroredRepeat
        }
    );
    assert_eq!(
        s.samplers[1],
        Sampler {
            mag_filter: Filter::Linear,
            min_filter: Filter::Nearest,
            mipmap_filter: None,
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat
        }
    );
    assert_eq!(s.samplers[2], Sampler::gltf_default());
    assert_eq!(
        s.textures
            .iter()
            .map(|t| (t.image, t.sampler))
            .collect::<Vec<_>>(),
        [(0, 0), (1, 2), (1, 2), (0, 1)]
    );

    assert_eq!(
        s.materials.len(),
        4,
        "three of the file's and the default once"
    );
    let m = &s.materials[0];
    assert_eq!(m.name, "full");
    assert_eq!(m.base_color, Vec4::new(0.5, 0.6, 0.7, 0.8));
    let bc = m.base_color_texture.unwrap();
    assert_eq!(
        (bc.texture, bc.tex_coord),
        (0, 1),
        "KHR_texture_transform's texCoord overrides"
    );
    assert_eq!(
        (
            bc.transform.offset,
            bc.transform.rotation,
            bc.transform.scale
        ),
        (Vec2::new(0.5, 0.25), 0.3, Vec2::new(2.0, 3.0))
    );
    assert_eq!((m.metallic, m.roughness), (0.25, 0.75));
    let mr = m.metallic_roughness_texture.unwrap();
    assert_eq!(
        (mr.texture, mr.tex_coord, mr.transform.rotation),
        (1, 1, 0.0)
    );
    let nt = m.normal_texture.unwrap();
    assert_eq!(
        (nt.texture, nt.transform.rotation, m.normal_scale),
        (2, 1.0, 0.5)
    );
    assert_eq!(m.emission, Vec3::new(4.0, 2.0, 0.0));
    assert_eq!(m.emissive_texture.unwrap().texture, 3);
    assert_eq!(
        (m.specular, m.specular_color),
        (0.3, Vec3::new(0.9, 0.8, 0.7))
    );
    assert_eq!(m.specular_texture.unwrap().texture, 1);
    assert_eq!(m.specular_color_texture.unwrap().texture, 0);
    assert_eq!(m.ior, 1.33);
    assert_eq!(m.alpha_mode, AlphaMode::Mask { cutoff: 0.5 });
    assert_eq!(s.materials[1].alpha_mode, AlphaMode::Blend);
    assert_eq!(s.materials[2].alpha_mode, AlphaMode::Mask { cutoff: 0.25 });
    let d = &s.materials[3];
    assert_eq!(
        *d,
        vkrt::scene::Material {
            name: d.name.clone(),
            ..Default::default()
        }
    );

    let prims = &s.meshes[0].primitives;
    assert_eq!(
        prims.iter().map(|p| p.material).collect::<Vec<_>>(),
        [0, 1, 2, 3, 3]
    );
    // Normals and UVs given, no tangents, a normal texture: generated.
    assert_eq!(prims[0].tangents.len(), 3);
    assert!(prims[1].tangents.is_empty());
    // No normals, no normal texture: flat shading from the geometric normal.
    assert!(prims[4].normals.is_empty() && prims[4].tangents.is_empty());
}

#[test]
fn missing_normals_under_a_normal_texture_are_flat_and_get_tangents() {
    let dir = tmp("flat_tangents");
    let mut w = GltfWriter::new();
    std::fs::write(dir.join("n.png"), png(1, 1, [128, 128, 255, 255])).unwrap();
    w.add("images", json!({ "uri": "n.png" }));
    w.add("textures", json!({ "source": 0 }));
    w.add("materials", json!({ "normalTexture": { "index": 0 } }));
    let (p, uv, i) = w.uv_quad();
    let m = w.mesh(vec![
        json!({ "attributes": { "POSITION": p, "TEXCOORD_0": uv }, "indices": i, "material": 0 }),
    ]);
    let n = w.node(json!({ "mesh": m }));
    w.scene(&[n]);
    let path = dir.join("f.gltf");
    w.write_embedded(&path);
    let s = load_ok(&path);
    let p = &s.meshes[0].primitives[0];
    assert_eq!(p.positions.len(), 6, "unwelded: one vertex per corner");
    assert_eq!(p.normals, [Vec3::Z; 6]);
    assert_eq!(p.tangents.len(), 6);
    for t in &p.tangents {
        assert!(close(t.truncate(), Vec3::X, 1e-5) && t.w == 1.0, "{t}");
    }
    assert_eq!(s.triangle_count(), 2);
}

#[test]
fn glb_with_an_image_in_a_buffer_view() {
    let dir = tmp("glb_image");
    let mut w = one_triangle();
    let v = w.view(&png(3, 2, [1, 2, 3, 255]), None);
    w.add(
        "images",
        json!({ "bufferView": v, "mimeType": "image/png" }),
    );
    w.add("textures", json!({ "source": 0 }));
    let path = dir.join("g.glb");
    w.write_glb(&path);
    let s = load_ok(&path);
    assert_eq!((s.images[0].width, s.images[0].height), (3, 2));
    assert_eq!(&s.images[0].pixels[..4], &[1, 2, 3, 255]);
}

// ---------------------------------------------------------------------------------------------
// Malformed files: exact messages, no panics

#[test]
fn missing_buffer_file() {
    let dir = tmp("missing_buffer");
    let path = dir.join("t.gltf");
    one_triangle().write_with_bin(&path, "gone.bin", "gone.bin");
    std::fs::remove_file(dir.join("gone.bin")).unwrap();
    assert_eq!(
        load_err(&path),
        format!(
            "{}: buffer 0: cannot read 'gone.bin' ({}): No such file or directory (os error 2)",
            path.display(),
            dir.join("gone.bin").display()
        )
    );
}

#[test]
fn truncated_buffer() {
    let dir = tmp("truncated_buffer");
    let path = dir.join("t.gltf");
    one_triangle().write_with_bin(&path, "t.bin", "t.bin");
    std::fs::write(dir.join("t.bin"), [0u8; 20]).unwrap();
    assert_eq!(
        load_err(&path),
        format!(
            "{}: buffer 0: truncated: 't.bin' holds 20 bytes, byteLength is 36",
            path.display()
        )
    );
    // The same in a GLB whose binary chunk is shorter than the buffer says.
    let w = one_triangle();
    let mut doc = w.with_buffer(None);
    doc["buffers"][0]["byteLength"] = json!(400);
    let path = dir.join("t.glb");
    std::fs::write(&path, glb(&doc, &w.bin)).unwrap();
    assert_eq!(
        load_err(&path),
        format!(
            "{}: buffer 0: truncated: the GLB binary chunk holds 36 bytes, byteLength is 400",
            path.display()
        )
    );
}

#[test]
fn accessor_past_the_end_of_its_view_and_view_past_its_buffer() {
    let dir = tmp("accessor_range");
    let path = dir.join("t.gltf");
    let mut w = one_triangle();
    w.root["accessors"][0]["count"] = json!(4);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: mesh 0 primitive 0: accessor 0 (POSITION) reads past the end of buffer view 0: it needs bytes 0..48, the view has 36",
            path.display()
        )
    );
    let mut w = one_triangle();
    w.root["accessors"][0]["byteOffset"] = json!(4);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: mesh 0 primitive 0: accessor 0 (POSITION) reads past the end of buffer view 0: it needs bytes 4..40, the view has 36",
            path.display()
        )
    );
    let mut w = one_triangle();
    w.root["bufferViews"][0]["byteLength"] = json!(100);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: mesh 0 primitive 0: accessor 0 (POSITION) reads past the end of buffer 0: buffer view 0 spans bytes 0..100, the buffer has 36",
            path.display()
        )
    );
}

// ---------------------------------------------------------------------------------------------
// URIs stay inside the model's folder

/// A model in `root/model/` whose buffer and texture are files in `root/`, beside its folder:
/// every way of naming them from the model leaves the folder, and is refused naming the URI
/// unless `allow_outside_paths`. The same files inside the folder load.
#[test]
fn uris_that_leave_the_models_folder_are_refused_unless_allowed() {
    let root = tmp("outside_paths");
    let model = root.join("model");
    std::fs::create_dir_all(model.join("sub")).unwrap();
    let w = one_triangle();
    std::fs::write(root.join("secret.bin"), &w.bin).unwrap();
    std::fs::write(root.join("secret.png"), png(1, 1, [9, 8, 7, 255])).unwrap();
    std::os::unix::fs::symlink(root.join("secret.bin"), model.join("link.bin")).unwrap();
    let secret = root.join("secret.bin").to_str().unwrap().to_string();
    let allowed = LoadOptions {
        allow_outside_paths: true,
        ..LoadOptions::default()
    };
    for (uri, why) in [
        (secret.clone(), "is an absolute path"),
        (format!("file://{secret}"), "is a file: URI"),
        ("../secret.bin".to_string(), "climbs out with '..'"),
        ("sub/../../secret.bin".to_string(), "climbs out with '..'"),
        ("%2E%2E/secret.bin".to_string(), "climbs out with '..'"),
        ("link.bin".to_string(), "resolves through a symbolic link"),
    ] {
        let path = model.join("t.gltf");
        let doc = w.with_buffer(Some(uri.clone()));
        std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
        let e = load_err(&path);
        assert!(
            e.starts_with(&format!("{}: buffer 0: URI '{uri}' {why}", path.display()))
                && e.contains("--allow-outside-paths"),
            "{uri}: {e}"
        );
        let scene = load(&path, &allowed).unwrap_or_else(|e| panic!("{uri}: {e}"));
        assert_eq!(scene.meshes[0].primitives[0].positions, TRI, "{uri}");
    }
    // An image is held to the same rule as a buffer.
    let path = model.join("textured.gltf");
    textured_triangle(json!({ "uri": "../secret.png", "name": "albedo" })).write_embedded(&path);
    let e = load_err(&path);
    assert!(
        e.starts_with(&format!(
            "{}: image 0 ('albedo'): URI '../secret.png' climbs out",
            path.display()
        )),
        "{e}"
    );
    let scene = load(&path, &allowed).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.images[0].width, 1);
    // Inside the folder, through '..' that stays in it, loads without leave.
    std::fs::write(model.join("inside.bin"), &w.bin).unwrap();
    let path = model.join("inside.gltf");
    let doc = w.with_buffer(Some("sub/../inside.bin".into()));
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    assert_eq!(load_ok(&path).meshes[0].primitives[0].positions, TRI);
}

fn textured_triangle(image: serde_json::Value) -> GltfWriter {
    let mut w = one_triangle();
    w.add("images", image);
    w.add("textures", json!({ "source": 0 }));
    w.add(
        "materials",
        json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }),
    );
    w.root["meshes"][0]["primitives"][0]["material"] = json!(0);
    w
}

#[test]
fn image_file_missing() {
    let dir = tmp("image_missing");
    let path = dir.join("t.gltf");
    textured_triangle(json!({ "uri": "albedo.png", "name": "albedo" })).write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: image 0 ('albedo'): cannot read 'albedo.png' ({}): No such file or directory (os error 2)",
            path.display(),
            dir.join("albedo.png").display()
        )
    );
}

#[test]
fn image_bytes_that_are_not_an_image() {
    let dir = tmp("image_garbage");
    let path = dir.join("t.gltf");
    std::fs::write(dir.join("albedo.png"), b"this is not a PNG").unwrap();
    textured_triangle(json!({ "uri": "albedo.png" })).write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: image 0: 'albedo.png': cannot decode: The image format could not be determined",
            path.display()
        )
    );
    // A PNG signature with nothing after it: the PNG decoder's own complaint.
    std::fs::write(dir.join("albedo.png"), b"\x89PNG\r\n\x1a\n").unwrap();
    let e = load_err(&path);
    assert!(
        e.starts_with(&format!(
            "{}: image 0: 'albedo.png': cannot decode: ",
            path.display()
        )),
        "{e}"
    );
}

#[test]
fn index_out_of_range() {
    let dir = tmp("index_range");
    let path = dir.join("t.gltf");
    let mut w = GltfWriter::new();
    let m = w.simple_mesh(&TRI, Some(&[0, 1, 2, 2, 1, 3]), None);
    let n = w.node(json!({ "mesh": m }));
    w.scene(&[n]);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: mesh 0 primitive 0: index 3 out of range (3 vertices)",
            path.display()
        )
    );
}

#[test]
fn nan_position() {
    let dir = tmp("nan_position");
    let path = dir.join("t.gltf");
    let mut w = GltfWriter::new();
    let m = w.simple_mesh(&[TRI[0], Vec3::new(f32::NAN, 0.0, 0.0), TRI[2]], None, None);
    w.root["meshes"][m]["name"] = json!("bad");
    let n = w.node(json!({ "mesh": m }));
    w.scene(&[n]);
    w.write_embedded(&path);
    let e = load(&path, &LoadOptions::default()).unwrap_err();
    assert_eq!(e.kind, GltfErrorKind::Position);
    assert_eq!(
        e.to_string(),
        format!(
            "{}: mesh 0 ('bad') primitive 0: position 1 is not finite: [NaN, 0, 0]",
            path.display()
        )
    );
}

#[test]
fn unsupported_required_extension_fails_unknown_used_one_warns() {
    let dir = tmp("extensions");
    let path = dir.join("t.gltf");
    let mut w = one_triangle();
    w.use_extension("EXT_unknown_thing", false);
    w.write_embedded(&path);
    load_ok(&path);
    w.use_extension("EXT_texture_webp", true);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: extensionsRequired: extension EXT_texture_webp is required but not supported (vkrt supports KHR_lights_punctual, KHR_materials_specular, KHR_materials_emissive_strength, KHR_materials_ior, KHR_materials_transmission, KHR_materials_volume, KHR_materials_clearcoat, KHR_materials_sheen, KHR_materials_anisotropy, KHR_materials_iridescence, KHR_materials_diffuse_transmission, KHR_materials_dispersion, KHR_materials_variants, KHR_texture_transform, KHR_texture_basisu, KHR_mesh_quantization, EXT_meshopt_compression, KHR_meshopt_compression, KHR_draco_mesh_compression)",
            path.display()
        )
    );
}

#[test]
fn invalid_json_and_schema_errors() {
    let dir = tmp("invalid_json");
    let path = dir.join("t.gltf");
    std::fs::write(&path, b"{ \"asset\": { \"version\": \"2.0\" }, ").unwrap();
    assert_eq!(
        load_err(&path),
        format!(
            "{}: invalid JSON: EOF while parsing a value at line 1 column 33",
            path.display()
        )
    );
    let mut w = one_triangle();
    w.root["nodes"][0]["mesh"] = json!(5);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: nodes[0].mesh: Index out of bounds (the file breaks the glTF schema)",
            path.display()
        )
    );
    // A dangling POSITION accessor: gltf-json's own check would index past the accessors.
    let mut w = one_triangle();
    w.root["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7);
    w.write_embedded(&path);
    let err = load_err(&path);
    assert!(
        err.contains("meshes[0].primitives[0]") && err.contains("POSITION refers to accessor 7"),
        "{err}"
    );
    let missing = dir.join("nothing.gltf");
    assert_eq!(
        load_err(&missing),
        format!(
            "{}: cannot read: No such file or directory (os error 2)",
            missing.display()
        )
    );
}

#[test]
fn node_cycles_and_empty_scenes_are_errors() {
    let dir = tmp("cycles");
    let path = dir.join("t.gltf");
    let mut w = one_triangle();
    let b = w.node(json!({ "children": [0] }));
    w.root["nodes"][0]["children"] = json!([b]);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!(
            "{}: node 0: is reached twice from the scene's roots (nodes must form a tree with no cycles)",
            path.display()
        )
    );
    // Only lines: nothing to render.
    let mut w = one_triangle();
    w.root["meshes"][0]["primitives"][0]["mode"] = json!(LINES);
    w.write_embedded(&path);
    assert_eq!(
        load_err(&path),
        format!("{}: scene: the scene has no triangles", path.display())
    );
}

// ---------------------------------------------------------------------------------------------
// Round trip of the built-in Cornell box

#[test]
fn cornell_box_round_trips_through_gltf() {
    let dir = tmp("cornell");
    let original = vkrt::scene::builtin::cornell_box();
    let path = dir.join("cornell.gltf");
    export_scene(&original).write_embedded(&path);
    let s = load_ok(&path);
    assert_eq!(s.name, "cornell");
    assert_eq!(s.meshes.len(), original.meshes.len());
    assert_eq!(s.instances.len(), original.instances.len());
    for (i, (a, b)) in original.instances.iter().zip(&s.instances).enumerate() {
        assert_eq!(a.mesh, b.mesh, "instance {i}");
        assert_eq!(a.transform, b.transform, "instance {i}");
    }
    for (a, b) in original.meshes.iter().zip(&s.meshes) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.primitives.len(), b.primitives.len());
        for (pa, pb) in a.primitives.iter().zip(&b.primitives) {
            assert_eq!(pa.triangle_count(), pb.triangle_count());
            for t in 0..pa.triangle_count() {
                assert_eq!(
                    pa.triangle(t),
                    pb.triangle(t),
                    "mesh {} triangle {t}",
                    a.name
                );
            }
            assert_eq!(pa.material, pb.material);
            assert_eq!(pa.normals, pb.normals);
        }
    }
    assert_eq!(s.materials.len(), original.materials.len());
    let near = |x: f32, y: f32| (x - y).abs() <= 1e-6 * x.abs().max(1.0);
    for (a, b) in original.materials.iter().zip(&s.materials) {
        assert_eq!(a.name, b.name);
        for (x, y) in a.base_color.to_array().iter().zip(b.base_color.to_array()) {
            assert!(
                near(*x, y),
                "{}: base colour {} vs {}",
                a.name,
                a.base_color,
                b.base_color
            );
        }
        for (x, y) in a.emission.to_array().iter().zip(b.emission.to_array()) {
            assert!(
                near(*x, y),
                "{}: emission {} vs {}",
                a.name,
                a.emission,
                b.emission
            );
        }
        for (x, y) in a
            .specular_color
            .to_array()
            .iter()
            .zip(b.specular_color.to_array())
        {
            assert!(near(*x, y));
        }
        for (x, y) in [
            (a.metallic, b.metallic),
            (a.roughness, b.roughness),
            (a.specular, b.specular),
            (a.ior, b.ior),
            (a.normal_scale, b.normal_scale),
        ] {
            assert!(near(x, y), "{}: {x} vs {y}", a.name);
        }
        assert_eq!(a.alpha_mode, b.alpha_mode);
        assert!(b.texture_refs().next().is_none());
    }
    assert_eq!(s.cameras.len(), 1);
    assert!(
        mat_close(&s.camera.transform, &original.camera.transform, 1e-6),
        "{} vs {}",
        s.camera.transform,
        original.camera.transform
    );
    assert!((s.camera.yfov() - original.camera.yfov()).abs() <= 1e-7);
}

// ---------------------------------------------------------------------------------------------
// The glTF version

#[test]
fn other_major_versions_and_higher_min_versions_are_refused() {
    let dir = tmp("version");
    let path = dir.join("t.gltf");
    let with_asset = |asset: serde_json::Value| {
        let mut w = one_triangle();
        w.root["asset"] = asset;
        w.write_embedded(&path);
    };
    let refused = |asset: serde_json::Value, message: &str| {
        with_asset(asset);
        let e = load(&path, &LoadOptions::default()).expect_err("loaded a file of another version");
        assert_eq!(e.kind, GltfErrorKind::Version, "{e}");
        assert_eq!(
            e.to_string(),
            format!("{}: asset: {message}", path.display())
        );
    };
    refused(
        json!({ "version": "3.0" }),
        "glTF version 3.0 is not supported (vkrt reads glTF 2.x)",
    );
    refused(
        json!({ "version": "1.0" }),
        "glTF version 1.0 is not supported (vkrt reads glTF 2.x)",
    );
    refused(
        json!({ "version": "2.0", "minVersion": "2.1" }),
        "asset.minVersion 2.1 is above 2.0, the glTF version vkrt reads",
    );
    refused(
        json!({ "version": "two" }),
        "asset.version \"two\" is not a version (<major>.<minor>)",
    );
    refused(
        json!({ "generator": "x" }),
        "no asset.version (a glTF 2.0 file must declare \"2.0\")",
    );
    refused(json!({ "version": 2 }), "asset.version is 2, not a string");
    // A later minor version is readable by a 2.0 loader (the spec's rule), as is minVersion 2.0.
    for ok in [
        json!({ "version": "2.0" }),
        json!({ "version": "2.1" }),
        json!({ "version": "2.0", "minVersion": "2.0" }),
    ] {
        with_asset(ok);
        load_ok(&path);
    }
    // A 3.0 file is refused for its version even where the 2.0 schema would trip first.
    let mut w = one_triangle();
    w.root["asset"] = json!({ "version": "3.0" });
    w.root["nodes"] = json!("not an array");
    w.write_embedded(&path);
    let e = load(&path, &LoadOptions::default()).expect_err("loaded");
    assert_eq!(e.kind, GltfErrorKind::Version, "{e}");
    // And in a GLB.
    let glb = dir.join("t.glb");
    let mut w = one_triangle();
    w.root["asset"] = json!({ "version": "3.0" });
    w.write_glb(&glb);
    let e = load(&glb, &LoadOptions::default()).expect_err("loaded");
    assert!(
        e.to_string().contains("t.glb") && e.to_string().contains("3.0"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// The default-environment rule

/// A file with one emissive triangle: emissiveFactor `factor`, optionally a strength, and
/// optionally an emissive texture whose every texel is `texel` (sRGB-encoded).
fn emitter_file(dir: &Path, factor: [f32; 3], strength: Option<f32>, texel: Option<u8>) -> PathBuf {
    use base64::Engine as _;
    let path = dir.join("emitter.gltf");
    let mut w = GltfWriter::new();
    let mut material = json!({ "emissiveFactor": factor });
    if let Some(s) = strength {
        w.use_extension("KHR_materials_emissive_strength", false);
        material["extensions"] =
            json!({ "KHR_materials_emissive_strength": { "emissiveStrength": s } });
    }
    let uv = texel.map(|t| {
        let img = w.add(
            "images",
            json!({ "uri": format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(png(2, 2, [t, t / 2, t / 4, 255]))) }),
        );
        let tex = w.add("textures", json!({ "source": img }));
        material["emissiveTexture"] = json!({ "index": tex });
        w.vec2(&[Vec2::ZERO, Vec2::X, Vec2::Y])
    });
    let m = w.add("materials", material);
    let mesh = w.simple_mesh(&TRI, None, Some(m));
    if let Some(uv) = uv {
        w.root["meshes"][mesh]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(uv);
    }
    let n = w.node(json!({ "mesh": mesh }));
    w.scene(&[n]);
    w.write_embedded(&path);
    path
}

#[test]
fn emitters_brighter_than_one_are_lights_and_glows_get_the_default_environment() {
    let dir = tmp("default_environment");
    let reason = |path: &Path| load_ok(path).default_environment_reason(true);
    // Blender's Emission shader of strength 5: factor 1 x strength 5 is a light.
    assert_eq!(
        reason(&emitter_file(&dir, [1.0, 1.0, 1.0], Some(5.0), None)),
        None
    );
    // Above 1 in one channel only is still a light.
    assert_eq!(
        reason(&emitter_file(&dir, [0.2, 0.3, 0.9], Some(1.2), None)),
        None
    );
    // At most 1 is a glow: the default environment, with its reason.
    let glow = reason(&emitter_file(&dir, [1.0, 0.5, 0.5], None, None));
    assert!(
        glow.is_some_and(|r| r.contains("emitter brighter than 1")),
        "{glow:?}"
    );
    assert!(reason(&emitter_file(&dir, [0.5, 0.5, 0.5], Some(2.0), None)).is_some());
    // Textured: factor x strength x the brightest decoded texel. 255 decodes to 1: a light.
    assert_eq!(
        reason(&emitter_file(&dir, [1.0; 3], Some(4.0), Some(255))),
        None
    );
    // 100/255 decodes to 0.127: 4 x 0.127 = 0.51 is a glow, though the factor is 4.
    let path = emitter_file(&dir, [1.0; 3], Some(4.0), Some(100));
    let scene = load_ok(&path);
    let peak = scene.peak_emission(&scene.materials[0]);
    let want = 4.0 * vkrt::scene::texture::srgb_to_linear(100.0 / 255.0);
    assert!((peak.x - want).abs() < 1e-6, "peak {peak} want {want}");
    assert!(scene.default_environment_reason(true).is_some());
    // A punctual light, or an environment already given, is never topped up.
    let mut scene = load_ok(&emitter_file(&dir, [0.5; 3], None, None));
    scene.environment = vkrt::scene::Environment::Uniform(Vec3::splat(0.3));
    assert_eq!(scene.default_environment_reason(true), None);
    // A built-in scene (not from a file) with a glow is lit by it alone.
    let scene = load_ok(&emitter_file(&dir, [0.5; 3], None, None));
    assert_eq!(scene.default_environment_reason(false), None);
    // Beacon's lamps (like DamagedHelmet's visor) are emissive at most 1: a glow, so it gets
    // the sky.
    let beacon = load_ok(Path::new(BEACON));
    assert!(beacon.materials.iter().any(|m| m.is_emissive()));
    let peak = beacon.peak_emission(&beacon.materials[0]);
    assert_eq!(
        peak.max_element(),
        1.0,
        "a glow as bright as a glow can be: {peak}"
    );
    assert!(beacon.default_environment_reason(true).is_some());
    // An emitter that no instance places lights nothing.
    let mut scene = load_ok(&emitter_file(&dir, [0.5; 3], None, None));
    scene.materials.push(vkrt::scene::Material {
        emission: Vec3::splat(9.0),
        ..Default::default()
    });
    assert!(scene.default_environment_reason(true).is_some());
}

// ---------------------------------------------------------------------------------------------
// KHR_materials_transmission and KHR_materials_volume

/// One triangle per material in `materials`, each its own mesh and node.
fn materials_file(path: &Path, materials: &[serde_json::Value]) {
    materials_file_requiring(path, materials, &[]);
}

/// `materials_file` whose extensionsUsed and extensionsRequired also list `required`.
fn materials_file_requiring(path: &Path, materials: &[serde_json::Value], required: &[&str]) {
    let mut w = GltfWriter::new();
    w.use_extension("KHR_materials_transmission", false);
    w.use_extension("KHR_materials_volume", false);
    w.use_extension("KHR_materials_ior", false);
    for ext in required {
        w.use_extension(ext, true);
    }
    w.add(
        "images",
        json!({ "uri": format!("data:image/png;base64,{}", {
        use base64::Engine as _;
        base64::engine::general_purpose::STANDARD.encode(png(1, 1, [255, 128, 0, 255]))
    }) }),
    );
    w.add("textures", json!({ "source": 0 }));
    let mut nodes = Vec::new();
    for (i, m) in materials.iter().enumerate() {
        let mat = w.add("materials", m.clone());
        let mesh = w.simple_mesh(&TRI, None, Some(mat));
        nodes.push(w.node(json!({ "mesh": mesh, "name": format!("n{i}") })));
    }
    w.scene(&nodes);
    w.write_embedded(path);
}

#[test]
fn transmission_and_volume_values_and_defaults() {
    let dir = tmp("transmission");
    let path = dir.join("t.gltf");
    materials_file(
        &path,
        &[
            json!({ "name": "plain" }),
            json!({ "name": "thin glass", "extensions": {
                "KHR_materials_transmission": { "transmissionFactor": 0.75, "transmissionTexture": { "index": 0, "texCoord": 1 } },
            } }),
            json!({ "name": "transmission defaults", "extensions": { "KHR_materials_transmission": {} } }),
            json!({ "name": "thick glass", "extensions": {
                "KHR_materials_transmission": { "transmissionFactor": 1.0 },
                "KHR_materials_ior": { "ior": 1.33 },
                "KHR_materials_volume": {
                    "thicknessFactor": 0.25, "thicknessTexture": { "index": 0 },
                    "attenuationColor": [0.5, 0.25, 1.0], "attenuationDistance": 2.0,
                },
            } }),
            json!({ "name": "volume defaults", "extensions": { "KHR_materials_volume": { "thicknessFactor": 1.0 } } }),
            json!({ "name": "zero thickness is thin-walled", "extensions": { "KHR_materials_volume": {
                "attenuationColor": [0.5, 0.5, 0.5], "attenuationDistance": 1.0,
            } } }),
        ],
    );
    let scene = load_ok(&path);
    let by_name = |n: &str| {
        scene
            .materials
            .iter()
            .find(|m| m.name == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let plain = by_name("plain");
    assert_eq!(
        (plain.transmission, plain.transmission_texture, plain.volume),
        (0.0, None, None)
    );
    let thin = by_name("thin glass");
    assert_eq!(thin.transmission, 0.75);
    let t = thin.transmission_texture.expect("transmissionTexture");
    assert_eq!((t.texture, t.tex_coord), (0, 1));
    assert_eq!(thin.volume, None);
    assert_eq!(by_name("transmission defaults").transmission, 0.0);
    let thick = by_name("thick glass");
    assert_eq!((thick.transmission, thick.ior), (1.0, 1.33));
    let v = thick.volume.expect("volume");
    assert_eq!(v.thickness, 0.25);
    assert_eq!(v.thickness_texture.map(|t| t.texture), Some(0));
    assert_eq!(v.attenuation_color, Vec3::new(0.5, 0.25, 1.0));
    assert_eq!(v.attenuation_distance, 2.0);
    // Beer-Lambert: colour^(d / distance), so sigma = -ln(colour) / distance.
    let sigma = v.sigma_a();
    assert!(
        close(
            sigma,
            Vec3::new(0.5f32.ln() / -2.0, 0.25f32.ln() / -2.0, 0.0),
            1e-6
        ),
        "{sigma}"
    );
    let d = by_name("volume defaults").volume.expect("volume");
    assert_eq!(
        (d.attenuation_color, d.attenuation_distance),
        (Vec3::ONE, f32::INFINITY)
    );
    assert_eq!(
        d.sigma_a(),
        Vec3::ZERO,
        "the default volume does not absorb"
    );
    assert_eq!(by_name("zero thickness is thin-walled").volume, None);
}

#[test]
fn bad_transmission_and_volume_values_are_errors() {
    let dir = tmp("bad_transmission");
    for (what, ext, message) in [
        (
            "factor",
            json!({ "KHR_materials_transmission": { "transmissionFactor": 1.5 } }),
            "KHR_materials_transmission: transmissionFactor 1.5 is outside [0, 1]",
        ),
        (
            "distance",
            json!({ "KHR_materials_volume": { "thicknessFactor": 1.0, "attenuationDistance": 0.0 } }),
            "KHR_materials_volume: attenuationDistance 0 is not positive",
        ),
        (
            "colour",
            json!({ "KHR_materials_volume": { "thicknessFactor": 1.0, "attenuationColor": [1.0, 2.0, 0.0] } }),
            "KHR_materials_volume: attenuationColor [1, 2, 0] is outside [0, 1]",
        ),
        (
            "thickness",
            json!({ "KHR_materials_volume": { "thicknessFactor": -1.0 } }),
            "KHR_materials_volume: thicknessFactor -1 is negative",
        ),
    ] {
        let path = dir.join(format!("{what}.gltf"));
        materials_file(&path, &[json!({ "name": "bad", "extensions": ext })]);
        let e = load_err(&path);
        assert!(
            e.contains(&path.display().to_string()) && e.contains("'bad'") && e.contains(message),
            "{what}: {e}"
        );
    }
}

#[test]
fn vertex_colours_in_every_encoding() {
    let dir = tmp("colours");
    let path = dir.join("c.gltf");
    // (componentType, type, normalized, bytes, expected RGBA of vertex 1)
    let f32s: Vec<f32> = vec![0.0, 0.25, 0.5, 0.5, 0.75, 1.0, 1.0, 1.0, 1.0];
    let u8s: Vec<u8> = vec![0, 0, 0, 0, 255, 128, 64, 32, 255, 255, 255, 255];
    let u16s: Vec<u16> = vec![0, 0, 0, 65535, 32768, 16384, 65535, 65535, 65535];
    let cases: Vec<(u32, &str, Vec<u8>, Vec4)> = vec![
        (
            5126,
            "VEC3",
            bytemuck::cast_slice(&f32s).to_vec(),
            Vec4::new(0.5, 0.75, 1.0, 1.0),
        ),
        (
            5121,
            "VEC4",
            u8s.clone(),
            Vec4::new(1.0, 128.0 / 255.0, 64.0 / 255.0, 32.0 / 255.0),
        ),
        (
            5123,
            "VEC3",
            bytemuck::cast_slice(&u16s).to_vec(),
            Vec4::new(1.0, 32768.0 / 65535.0, 16384.0 / 65535.0, 1.0),
        ),
    ];
    for (component, ty, bytes, want) in &cases {
        let mut w = GltfWriter::new();
        let pos = w.positions(&TRI);
        let color = w.data(bytes, *component, ty, 3, *component != 5126);
        let mesh = w.add(
            "meshes",
            json!({ "primitives": [{ "attributes": { "POSITION": pos, "COLOR_0": color } }] }),
        );
        let n = w.node(json!({ "mesh": mesh }));
        w.scene(&[n]);
        w.write_embedded(&path);
        let scene = load_ok(&path);
        let prim = &scene.meshes[0].primitives[0];
        assert_eq!(prim.colors.len(), 3, "{component} {ty}");
        let v1 = prim
            .positions
            .iter()
            .position(|p| *p == TRI[1])
            .expect("vertex 1");
        let got = prim.colors[v1];
        assert!(
            (got - *want).abs().max_element() < 1e-6,
            "{component} {ty}: {got} != {want}"
        );
    }
    // Integers that are not normalized are not colours.
    let mut w = GltfWriter::new();
    let pos = w.positions(&TRI);
    let color = w.data(&u8s, 5121, "VEC4", 3, false);
    let mesh = w.add(
        "meshes",
        json!({ "primitives": [{ "attributes": { "POSITION": pos, "COLOR_0": color } }] }),
    );
    let n = w.node(json!({ "mesh": mesh }));
    w.scene(&[n]);
    w.write_embedded(&path);
    let e = load_err(&path);
    assert!(
        e.contains("COLOR_0") && e.contains("a colour is float or normalized"),
        "{e}"
    );
}

#[test]
fn clearcoat_values_defaults_and_errors() {
    let dir = tmp("clearcoat");
    let path = dir.join("c.gltf");
    materials_file(
        &path,
        &[
            json!({ "name": "none" }),
            json!({ "name": "zero factor", "extensions": { "KHR_materials_clearcoat": { "clearcoatRoughnessFactor": 0.5 } } }),
            json!({ "name": "car paint", "extensions": { "KHR_materials_clearcoat": {
                "clearcoatFactor": 0.8, "clearcoatTexture": { "index": 0 },
                "clearcoatRoughnessFactor": 0.25, "clearcoatRoughnessTexture": { "index": 0, "texCoord": 1 },
                "clearcoatNormalTexture": { "index": 0, "scale": 0.5,
                    "extensions": { "KHR_texture_transform": { "scale": [2.0, 2.0] } } },
            } } }),
            json!({ "name": "defaults", "extensions": { "KHR_materials_clearcoat": { "clearcoatFactor": 1.0 } } }),
        ],
    );
    let scene = load_ok(&path);
    let by_name = |n: &str| {
        scene
            .materials
            .iter()
            .find(|m| m.name == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    assert_eq!(by_name("none").clearcoat, None);
    assert_eq!(
        by_name("zero factor").clearcoat,
        None,
        "clearcoatFactor 0 is no coat"
    );
    let c = by_name("car paint").clearcoat.expect("coat");
    assert_eq!((c.factor, c.roughness, c.normal_scale), (0.8, 0.25, 0.5));
    assert_eq!(c.texture.map(|t| t.texture), Some(0));
    assert_eq!(c.roughness_texture.map(|t| t.tex_coord), Some(1));
    assert_eq!(
        c.normal_texture.map(|t| t.transform.scale),
        Some(Vec2::new(2.0, 2.0))
    );
    let d = by_name("defaults").clearcoat.expect("coat");
    assert_eq!((d.factor, d.roughness, d.normal_scale), (1.0, 0.0, 1.0));
    assert_eq!(
        (d.texture, d.roughness_texture, d.normal_texture),
        (None, None, None)
    );

    for (what, ext, message) in [
        (
            "factor",
            json!({ "clearcoatFactor": 2.0 }),
            "clearcoatFactor 2.0 is not a number in [0, 1]",
        ),
        (
            "roughness",
            json!({ "clearcoatFactor": 1.0, "clearcoatRoughnessFactor": "rough" }),
            "clearcoatRoughnessFactor \"rough\" is not a number",
        ),
        (
            "texture",
            json!({ "clearcoatFactor": 1.0, "clearcoatTexture": { "index": 7 } }),
            "clearcoatTexture: texture 7 does not exist",
        ),
    ] {
        let path = dir.join(format!("{what}.gltf"));
        materials_file(
            &path,
            &[json!({ "name": "bad", "extensions": { "KHR_materials_clearcoat": ext } })],
        );
        let e = load_err(&path);
        assert!(e.contains("'bad'") && e.contains(message), "{what}: {e}");
    }
}

// ---------------------------------------------------------------------------------------------
// KHR_materials_sheen and KHR_materials_anisotropy

#[test]
fn sheen_and_anisotropy_values_and_defaults() {
    let dir = tmp("sheen_anisotropy");
    let path = dir.join("s.gltf");
    materials_file(
        &path,
        &[
            json!({ "name": "none" }),
            json!({ "name": "velvet", "extensions": { "KHR_materials_sheen": {
                "sheenColorFactor": [0.5, 0.25, 1.0],
                "sheenColorTexture": { "index": 0, "texCoord": 1 },
                "sheenRoughnessFactor": 0.75,
                "sheenRoughnessTexture": { "index": 0, "extensions": { "KHR_texture_transform": {
                    "offset": [0.5, 0.0], "rotation": 0.5, "scale": [2.0, 3.0], "texCoord": 1,
                } } },
            } } }),
            json!({ "name": "sheen defaults", "extensions": { "KHR_materials_sheen": {} } }),
            json!({ "name": "brushed", "extensions": { "KHR_materials_anisotropy": {
                "anisotropyStrength": 0.6,
                "anisotropyRotation": -7.5,
                "anisotropyTexture": { "index": 0, "texCoord": 1,
                    "extensions": { "KHR_texture_transform": { "scale": [4.0, 4.0] } } },
            } } }),
            json!({ "name": "anisotropy defaults", "extensions": { "KHR_materials_anisotropy": {} } }),
            json!({ "name": "everything", "extensions": {
                "KHR_materials_clearcoat": { "clearcoatFactor": 1.0 },
                "KHR_materials_sheen": { "sheenColorFactor": [1.0, 1.0, 1.0], "sheenRoughnessFactor": 1.0 },
                "KHR_materials_anisotropy": { "anisotropyStrength": 1.0, "anisotropyRotation": 1.5 },
            } }),
        ],
    );
    let scene = load_ok(&path);
    let by_name = |n: &str| {
        scene
            .materials
            .iter()
            .find(|m| m.name == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let none = by_name("none");
    assert_eq!((none.sheen, none.anisotropy), (None, None));

    let velvet = by_name("velvet");
    assert_eq!(velvet.anisotropy, None);
    let s = velvet.sheen.expect("sheen");
    assert_eq!((s.color, s.roughness), (Vec3::new(0.5, 0.25, 1.0), 0.75));
    let c = s.color_texture.expect("sheenColorTexture");
    assert_eq!((c.texture, c.tex_coord), (0, 1));
    assert_eq!(
        (c.transform.offset, c.transform.rotation, c.transform.scale),
        (Vec2::ZERO, 0.0, Vec2::ONE)
    );
    let r = s.roughness_texture.expect("sheenRoughnessTexture");
    assert_eq!(
        (r.texture, r.tex_coord),
        (0, 1),
        "KHR_texture_transform's texCoord overrides the textureInfo's"
    );
    assert_eq!(
        (r.transform.offset, r.transform.rotation, r.transform.scale),
        (Vec2::new(0.5, 0.0), 0.5, Vec2::new(2.0, 3.0))
    );
    assert!(
        velvet.texture_refs().count() >= 2,
        "the sheen's textures are the material's"
    );

    let d = by_name("sheen defaults");
    assert_eq!(
        d.sheen,
        Some(vkrt::scene::Sheen {
            color: Vec3::ZERO,
            color_texture: None,
            roughness: 0.0,
            roughness_texture: None,
        }),
        "an empty extension is a sheen with the spec's defaults"
    );
    assert_eq!(d.anisotropy, None);

    let brushed = by_name("brushed");
    assert_eq!(brushed.sheen, None);
    let a = brushed.anisotropy.expect("anisotropy");
    assert_eq!(
        (a.strength, a.rotation),
        (0.6, -7.5),
        "any real rotation is kept"
    );
    let t = a.texture.expect("anisotropyTexture");
    assert_eq!((t.texture, t.tex_coord), (0, 1));
    assert_eq!(t.transform.scale, Vec2::new(4.0, 4.0));

    let d = by_name("anisotropy defaults");
    assert_eq!(
        d.anisotropy,
        Some(vkrt::scene::Anisotropy {
            strength: 0.0,
            rotation: 0.0,
            texture: None,
        }),
        "an empty extension is anisotropy with the spec's defaults"
    );
    assert_eq!(d.sheen, None);

    let e = by_name("everything");
    assert_eq!(e.clearcoat.map(|c| c.factor), Some(1.0));
    assert_eq!(
        e.sheen.map(|s| (s.color, s.roughness)),
        Some((Vec3::ONE, 1.0))
    );
    assert_eq!(
        e.anisotropy.map(|a| (a.strength, a.rotation)),
        Some((1.0, 1.5))
    );
}

#[test]
fn bad_sheen_and_anisotropy_values_are_errors() {
    let dir = tmp("bad_sheen_anisotropy");
    for (what, ext, message) in [
        (
            "sheen colour above one",
            json!({ "KHR_materials_sheen": { "sheenColorFactor": [0.5, 1.5, 0.0] } }),
            "KHR_materials_sheen: sheenColorFactor [0.5,1.5,0.0] is not 3 numbers in [0, 1]",
        ),
        (
            "sheen colour negative",
            json!({ "KHR_materials_sheen": { "sheenColorFactor": [0.5, 0.5, -0.25] } }),
            "KHR_materials_sheen: sheenColorFactor [0.5,0.5,-0.25] is not 3 numbers in [0, 1]",
        ),
        (
            "sheen colour of two",
            json!({ "KHR_materials_sheen": { "sheenColorFactor": [0.5, 0.5] } }),
            "KHR_materials_sheen: sheenColorFactor [0.5,0.5] is not 3 numbers in [0, 1]",
        ),
        (
            "sheen colour of four",
            json!({ "KHR_materials_sheen": { "sheenColorFactor": [0.5, 0.5, 0.5, 1.0] } }),
            "KHR_materials_sheen: sheenColorFactor [0.5,0.5,0.5,1.0] is not 3 numbers in [0, 1]",
        ),
        (
            "sheen colour a string",
            json!({ "KHR_materials_sheen": { "sheenColorFactor": "red" } }),
            "KHR_materials_sheen: sheenColorFactor \"red\" is not 3 numbers in [0, 1]",
        ),
        (
            "sheen colour with a string",
            json!({ "KHR_materials_sheen": { "sheenColorFactor": [0.5, "half", 0.5] } }),
            "KHR_materials_sheen: sheenColorFactor [0.5,\"half\",0.5] is not 3 numbers in [0, 1]",
        ),
        (
            "sheen roughness above one",
            json!({ "KHR_materials_sheen": { "sheenRoughnessFactor": 1.5 } }),
            "KHR_materials_sheen: sheenRoughnessFactor 1.5 is not a number in [0, 1]",
        ),
        (
            "sheen roughness negative",
            json!({ "KHR_materials_sheen": { "sheenRoughnessFactor": -0.5 } }),
            "KHR_materials_sheen: sheenRoughnessFactor -0.5 is not a number in [0, 1]",
        ),
        (
            "sheen roughness a string",
            json!({ "KHR_materials_sheen": { "sheenRoughnessFactor": "rough" } }),
            "KHR_materials_sheen: sheenRoughnessFactor \"rough\" is not a number in [0, 1]",
        ),
        (
            "sheen colour texture",
            json!({ "KHR_materials_sheen": { "sheenColorTexture": { "index": 7 } } }),
            "sheenColorTexture: texture 7 does not exist",
        ),
        (
            "sheen roughness texture",
            json!({ "KHR_materials_sheen": { "sheenRoughnessTexture": { "index": 3 } } }),
            "sheenRoughnessTexture: texture 3 does not exist",
        ),
        (
            "sheen texture without an index",
            json!({ "KHR_materials_sheen": { "sheenColorTexture": { "texCoord": 0 } } }),
            "sheenColorTexture: no texture index",
        ),
        (
            "sheen texture index a string",
            json!({ "KHR_materials_sheen": { "sheenColorTexture": { "index": "0" } } }),
            "sheenColorTexture: no texture index",
        ),
        (
            "sheen texture texCoord a string",
            json!({ "KHR_materials_sheen": { "sheenRoughnessTexture": { "index": 0, "texCoord": "one" } } }),
            "sheenRoughnessTexture: texCoord \"one\" is not a texture set index",
        ),
        (
            "sheen not an object",
            json!({ "KHR_materials_sheen": 5 }),
            "KHR_materials_sheen: 5 is not an object",
        ),
        (
            "anisotropy strength above one",
            json!({ "KHR_materials_anisotropy": { "anisotropyStrength": 2.0 } }),
            "KHR_materials_anisotropy: anisotropyStrength 2.0 is not a number in [0, 1]",
        ),
        (
            "anisotropy strength negative",
            json!({ "KHR_materials_anisotropy": { "anisotropyStrength": -0.25 } }),
            "KHR_materials_anisotropy: anisotropyStrength -0.25 is not a number in [0, 1]",
        ),
        (
            "anisotropy strength a string",
            json!({ "KHR_materials_anisotropy": { "anisotropyStrength": "strong" } }),
            "KHR_materials_anisotropy: anisotropyStrength \"strong\" is not a number in [0, 1]",
        ),
        (
            // Finite in JSON (f64), infinite as the f32 the renderer reads.
            "anisotropy rotation overflowing",
            json!({ "KHR_materials_anisotropy": { "anisotropyRotation": 1e300 } }),
            "KHR_materials_anisotropy: anisotropyRotation 1e+300 is not a finite number (radians)",
        ),
        (
            "anisotropy rotation a string",
            json!({ "KHR_materials_anisotropy": { "anisotropyRotation": "quarter" } }),
            "KHR_materials_anisotropy: anisotropyRotation \"quarter\" is not a finite number (radians)",
        ),
        (
            "anisotropy rotation null",
            json!({ "KHR_materials_anisotropy": { "anisotropyRotation": null } }),
            "KHR_materials_anisotropy: anisotropyRotation null is not a finite number (radians)",
        ),
        (
            "anisotropy texture",
            json!({ "KHR_materials_anisotropy": { "anisotropyStrength": 1.0, "anisotropyTexture": { "index": 9 } } }),
            "anisotropyTexture: texture 9 does not exist",
        ),
        (
            "anisotropy texture not an object",
            json!({ "KHR_materials_anisotropy": { "anisotropyTexture": 0 } }),
            "anisotropyTexture: no texture index",
        ),
        (
            "anisotropy not an object",
            json!({ "KHR_materials_anisotropy": [0.5] }),
            "KHR_materials_anisotropy: [0.5] is not an object",
        ),
    ] {
        let path = dir.join(format!("{}.gltf", what.replace(' ', "_")));
        materials_file(&path, &[json!({ "name": "bad", "extensions": ext })]);
        let e = load_err(&path);
        assert!(
            e.starts_with(&format!("{}: material 0 ('bad'): ", path.display()))
                && e.ends_with(message),
            "{what}: {e}"
        );
    }
}

#[test]
fn files_requiring_sheen_and_anisotropy_load() {
    for ext in ["KHR_materials_sheen", "KHR_materials_anisotropy"] {
        assert!(
            vkrt::scene::gltf::SUPPORTED_EXTENSIONS.contains(&ext),
            "{ext}"
        );
    }
    let dir = tmp("sheen_anisotropy_required");
    let path = dir.join("r.gltf");
    materials_file_requiring(
        &path,
        &[json!({ "name": "brushed velvet", "extensions": {
            "KHR_materials_sheen": { "sheenColorFactor": [0.25, 0.25, 0.25] },
            "KHR_materials_anisotropy": { "anisotropyStrength": 0.5 },
        } })],
        &["KHR_materials_sheen", "KHR_materials_anisotropy"],
    );
    let scene = load_ok(&path);
    let m = &scene.materials[0];
    assert_eq!(m.sheen.map(|s| s.color), Some(Vec3::splat(0.25)));
    assert_eq!(m.anisotropy.map(|a| a.strength), Some(0.5));
    for ext in ["KHR_materials_sheen", "KHR_materials_anisotropy"] {
        assert!(
            scene.extensions_used.iter().any(|e| e == ext),
            "{ext}: {:?}",
            scene.extensions_used
        );
    }
}

#[test]
fn iridescence_values_defaults_errors_and_a_file_requiring_it() {
    let dir = tmp("iridescence");
    let path = dir.join("i.gltf");
    const EXT: &str = "KHR_materials_iridescence";
    materials_file_requiring(
        &path,
        &[
            json!({ "name": "none" }),
            json!({ "name": "soap", "extensions": { EXT: {
                "iridescenceFactor": 0.75,
                "iridescenceTexture": { "index": 0 },
                "iridescenceIor": 1.45,
                "iridescenceThicknessMinimum": 250.0,
                "iridescenceThicknessMaximum": 900.0,
                "iridescenceThicknessTexture": { "index": 0, "texCoord": 1 },
            } } }),
            json!({ "name": "defaults", "extensions": { EXT: {} } }),
        ],
        &[EXT],
    );
    let scene = load_ok(&path);
    assert!(scene.extensions_used.iter().any(|e| e == EXT));
    let by_name = |n: &str| scene.materials.iter().find(|m| m.name == n).expect(n);
    assert_eq!(by_name("none").iridescence, None);
    let i = by_name("soap").iridescence.expect("iridescence");
    assert_eq!(
        (i.factor, i.ior, i.thickness_min, i.thickness_max),
        (0.75, 1.45, 250.0, 900.0)
    );
    assert_eq!(i.texture.map(|t| t.texture), Some(0));
    assert_eq!(i.thickness_texture.map(|t| t.tex_coord), Some(1));
    let d = by_name("defaults")
        .iridescence
        .expect("present with defaults");
    assert_eq!(
        (d.factor, d.ior, d.thickness_min, d.thickness_max, d.texture),
        (0.0, 1.3, 100.0, 400.0, None)
    );
    for (bad, message) in [
        (
            json!({ "iridescenceFactor": 1.5 }),
            "iridescenceFactor 1.5 is not a number in [0, 1]",
        ),
        (
            json!({ "iridescenceIor": 0.5 }),
            "iridescenceIor 0.5 is not a number >= 1",
        ),
        (
            json!({ "iridescenceThicknessMaximum": -1.0 }),
            "iridescenceThicknessMaximum -1.0 is not a number of nm >= 0",
        ),
        (json!([1]), "[1] is not an object"),
    ] {
        let path = dir.join("bad.gltf");
        materials_file(&path, &[json!({ "name": "m", "extensions": { EXT: bad } })]);
        let e = load_err(&path);
        assert!(e.contains(&format!("{EXT}: {message}")), "{e}");
    }
}

#[test]
fn diffuse_transmission_and_dispersion_values_defaults_errors_and_files_requiring_them() {
    let dir = tmp("translucency");
    let path = dir.join("t.gltf");
    const DT: &str = "KHR_materials_diffuse_transmission";
    const DISPERSION: &str = "KHR_materials_dispersion";
    materials_file_requiring(
        &path,
        &[
            json!({ "name": "none" }),
            json!({ "name": "leaf", "extensions": { DT: {
                "diffuseTransmissionFactor": 0.25,
                "diffuseTransmissionTexture": { "index": 0 },
                "diffuseTransmissionColorFactor": [1.0, 0.9, 0.85],
                "diffuseTransmissionColorTexture": { "index": 0, "texCoord": 1 },
            } } }),
            json!({ "name": "defaults", "extensions": { DT: {}, DISPERSION: {} } }),
            json!({ "name": "flint", "extensions": { DISPERSION: { "dispersion": 2.04 } } }),
        ],
        &[DT, DISPERSION],
    );
    let scene = load_ok(&path);
    for ext in [DT, DISPERSION] {
        assert!(scene.extensions_used.iter().any(|e| e == ext), "{ext}");
    }
    let by_name = |n: &str| scene.materials.iter().find(|m| m.name == n).expect(n);
    assert_eq!(by_name("none").diffuse_transmission, None);
    assert_eq!(by_name("none").dispersion, 0.0);
    let d = by_name("leaf")
        .diffuse_transmission
        .expect("diffuse transmission");
    assert_eq!((d.factor, d.color), (0.25, Vec3::new(1.0, 0.9, 0.85)));
    assert_eq!(d.texture.map(|t| t.texture), Some(0));
    assert_eq!(d.color_texture.map(|t| t.tex_coord), Some(1));
    let defaults = by_name("defaults");
    let d = defaults
        .diffuse_transmission
        .expect("present with defaults");
    assert_eq!((d.factor, d.color, d.texture), (0.0, Vec3::ONE, None));
    assert_eq!(defaults.dispersion, 0.0);
    assert_eq!(by_name("flint").dispersion, 2.04);
    for (ext, bad, message) in [
        (
            DT,
            json!({ "diffuseTransmissionFactor": 1.5 }),
            "diffuseTransmissionFactor 1.5 is not a number in [0, 1]",
        ),
        (
            DT,
            json!({ "diffuseTransmissionColorFactor": [1.0, 2.0, 0.0] }),
            "diffuseTransmissionColorFactor [1.0,2.0,0.0] is not 3 numbers in [0, 1]",
        ),
        (
            DT,
            json!({ "diffuseTransmissionTexture": { "index": 7 } }),
            "material 0 ('m'): diffuseTransmissionTexture: texture 7 does not exist",
        ),
        (DT, json!("thin"), "\"thin\" is not an object"),
        (
            DISPERSION,
            json!({ "dispersion": -0.1 }),
            "dispersion -0.1 is not a number >= 0",
        ),
        (
            DISPERSION,
            json!({ "dispersion": "high" }),
            "dispersion \"high\" is not a number >= 0",
        ),
    ] {
        let path = dir.join("bad.gltf");
        materials_file(&path, &[json!({ "name": "m", "extensions": { ext: bad } })]);
        let e = load_err(&path);
        let named = message.starts_with("material") || e.contains(&format!("{ext}: {message}"));
        assert!(named && e.contains(message), "{e}");
    }
}

/// KHR_materials_variants: a primitive's mappings give the chosen variant its material; a
/// primitive without a mapping for it, and every primitive without `--variant`, keeps its own.
/// A variant the file lacks is an error listing the file's. Animations are listed by name.
#[test]
fn material_variants_choose_materials_and_animations_are_listed() {
    let dir = tmp("variants");
    let path = dir.join("v.gltf");
    let mut w = GltfWriter::new();
    let mapped = w.simple_mesh(&TRI, None, None);
    let plain = w.simple_mesh(&TRI, None, None);
    let (a, b) = (
        w.node(json!({ "mesh": mapped })),
        w.node(json!({ "mesh": plain })),
    );
    w.scene(&[a, b]);
    for name in ["default", "red", "green"] {
        w.add("materials", json!({ "name": name }));
    }
    w.root["meshes"][mapped]["primitives"][0]["material"] = json!(0);
    w.root["meshes"][mapped]["primitives"][0]["extensions"] = json!({
        "KHR_materials_variants": { "mappings": [
            { "material": 1, "variants": [0] },
            { "material": 2, "variants": [1, 2] },
        ] }
    });
    w.root["meshes"][plain]["primitives"][0]["material"] = json!(0);
    w.root["extensions"] = json!({ "KHR_materials_variants": { "variants": [
        { "name": "Red" }, { "name": "Green" }, { "name": "Also green" },
    ] } });
    w.root["animations"] = json!([{ "name": "spin", "channels": [], "samplers": [] }, { "channels": [], "samplers": [] }]);
    w.use_extension("KHR_materials_variants", true);
    w.write_embedded(&path);
    let with = |variant: Option<&str>| {
        load(
            &path,
            &LoadOptions {
                variant: variant.map(str::to_string),
                ..LoadOptions::default()
            },
        )
    };
    let materials = |s: &Scene| -> Vec<String> {
        s.meshes
            .iter()
            .map(|m| s.materials[m.primitives[0].material as usize].name.clone())
            .collect()
    };
    let scene = with(None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.variants, ["Red", "Green", "Also green"]);
    assert_eq!(scene.animations, ["spin", "animation 1"]);
    assert_eq!(materials(&scene), ["default", "default"]);
    for (variant, want) in [("Red", "red"), ("Green", "green"), ("Also green", "green")] {
        let s = with(Some(variant)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(materials(&s), [want, "default"], "{variant}");
    }
    let e = with(Some("Blue")).expect_err("no such variant");
    assert_eq!(e.kind, GltfErrorKind::Variant);
    assert!(
        e.to_string().contains(
            "no variant named 'Blue' (the file's variants are 'Red', 'Green', 'Also green')"
        ),
        "{e}"
    );
    // A mapping naming a variant the file lacks is an error once variants are chosen.
    w.root["meshes"][mapped]["primitives"][0]["extensions"]["KHR_materials_variants"]["mappings"]
        [0]["variants"] = json!([7]);
    w.write_embedded(&path);
    let e = with(Some("Red")).expect_err("bad mapping").to_string();
    assert!(
        e.contains("KHR_materials_variants: mapping 0: variant 7 does not exist"),
        "{e}"
    );
}
