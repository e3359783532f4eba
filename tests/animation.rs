//! glTF animation at a time (`--time`, src/scene/gltf/animation.rs, deform.rs, posed.rs), on
//! files written here whose poses have closed forms: node TRS by STEP, LINEAR (slerp) and
//! CUBICSPLINE (the spec's Hermite form, evaluated here independently), clamped outside the
//! keys; morph targets by the mesh's, the node's and the animation's weights; a two-joint skin
//! whose posed vertices are worked out by hand; and the errors a broken animation gives.

use crate::gltf_writer::{GltfWriter, FLOAT, UNSIGNED_BYTE};
use glam::{Mat4, Quat, Vec3};
use serde_json::json;
use std::path::{Path, PathBuf};
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::Scene;

fn tmp(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("animation-{}", std::process::id()))
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test folder");
    dir
}

fn at(path: &Path, time: Option<f32>) -> Result<Scene, String> {
    load(
        path,
        &LoadOptions {
            time,
            ..LoadOptions::default()
        },
    )
    .map_err(|e| e.to_string())
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() <= 1e-5
}

const TRI: [Vec3; 3] = [
    Vec3::new(0.0, 0.0, 0.0),
    Vec3::new(1.0, 0.0, 0.0),
    Vec3::new(0.0, 1.0, 0.0),
];

/// One animation channel on `node`: `path` keyed at `times` with `values` (flattened).
fn channel(
    w: &mut GltfWriter,
    node: usize,
    path: &str,
    interpolation: &str,
    times: &[f32],
    values: &[f32],
    ty: &str,
) {
    let input = w.data(times, FLOAT, "SCALAR", times.len(), false);
    let width = match ty {
        "VEC3" => 3,
        "VEC4" => 4,
        _ => 1,
    };
    let output = w.data(values, FLOAT, ty, values.len() / width, false);
    w.add(
        "animations",
        json!({
            "name": format!("{path} {interpolation}"),
            "samplers": [{ "input": input, "output": output, "interpolation": interpolation }],
            "channels": [{ "sampler": 0, "target": { "node": node, "path": path } }],
        }),
    );
}

/// A triangle on a node animated by `animate`; returns the file.
fn animated_triangle(dir: &Path, name: &str, animate: impl Fn(&mut GltfWriter, usize)) -> PathBuf {
    let mut w = GltfWriter::new();
    let mesh = w.simple_mesh(&TRI, None, None);
    let node = w.node(json!({ "mesh": mesh, "translation": [0.0, 5.0, 0.0] }));
    w.scene(&[node]);
    animate(&mut w, node);
    let path = dir.join(format!("{name}.gltf"));
    w.write_embedded(&path);
    path
}

fn translation(scene: &Scene) -> Vec3 {
    scene.instances[0].transform.w_axis.truncate()
}

#[test]
fn node_transforms_follow_step_linear_and_cubic_samplers() {
    let dir = tmp("trs");
    let linear = animated_triangle(&dir, "linear", |w, n| {
        channel(
            w,
            n,
            "translation",
            "LINEAR",
            &[1.0, 3.0],
            &[0.0, 0.0, 0.0, 4.0, 0.0, 0.0],
            "VEC3",
        )
    });
    // Rest pose: the node's own translation; the keys do not apply without --time.
    assert!(close(
        translation(&at(&linear, None).unwrap()),
        Vec3::new(0.0, 5.0, 0.0)
    ));
    for (t, x) in [
        (0.0, 0.0),
        (1.0, 0.0),
        (1.5, 1.0),
        (2.5, 3.0),
        (3.0, 4.0),
        (9.0, 4.0),
    ] {
        let got = translation(&at(&linear, Some(t)).unwrap());
        assert!(close(got, Vec3::new(x, 0.0, 0.0)), "LINEAR at {t}: {got}");
    }
    let step = animated_triangle(&dir, "step", |w, n| {
        channel(
            w,
            n,
            "translation",
            "STEP",
            &[0.0, 1.0, 2.0],
            &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 3.0, 0.0, 0.0],
            "VEC3",
        )
    });
    for (t, x) in [(0.5, 1.0), (1.0, 2.0), (1.99, 2.0), (2.0, 3.0)] {
        let got = translation(&at(&step, Some(t)).unwrap());
        assert!(close(got, Vec3::new(x, 0.0, 0.0)), "STEP at {t}: {got}");
    }
    // Slerp from the identity to 90 degrees about +Y: 22.5 degrees a quarter of the way
    // (normalized lerp would give 21.6).
    let q = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let rotation = animated_triangle(&dir, "rotation", |w, n| {
        channel(
            w,
            n,
            "rotation",
            "LINEAR",
            &[0.0, 2.0],
            &[0.0, 0.0, 0.0, 1.0, q.x, q.y, q.z, q.w],
            "VEC4",
        )
    });
    let got = at(&rotation, Some(0.5)).unwrap().instances[0].transform;
    let want = Mat4::from_rotation_translation(
        Quat::from_rotation_y(std::f32::consts::FRAC_PI_8),
        Vec3::new(0.0, 5.0, 0.0),
    );
    assert!(got.abs_diff_eq(want, 1e-5), "slerp: {got} against {want}");
    // CUBICSPLINE: (in-tangent, value, out-tangent) per key; the Hermite form with the
    // tangents scaled by the interval (2 s), at u = 0.25.
    let (p0, m0, p1, m1) = (1.0f32, 3.0f32, 2.0f32, -1.0f32);
    let cubic = animated_triangle(&dir, "cubic", |w, n| {
        let key = |a: f32, v: f32, b: f32| [a, 0.0, 0.0, v, 0.0, 0.0, b, 0.0, 0.0];
        let values = [key(7.0, p0, m0), key(m1, p1, 9.0)].concat();
        channel(
            w,
            n,
            "translation",
            "CUBICSPLINE",
            &[2.0, 4.0],
            &values,
            "VEC3",
        )
    });
    let u = 0.25f32;
    let want = (2.0 * u.powi(3) - 3.0 * u * u + 1.0) * p0
        + (u.powi(3) - 2.0 * u * u + u) * 2.0 * m0
        + (-2.0 * u.powi(3) + 3.0 * u * u) * p1
        + (u.powi(3) - u * u) * 2.0 * m1;
    let got = translation(&at(&cubic, Some(2.5)).unwrap());
    assert!(
        close(got, Vec3::new(want, 0.0, 0.0)),
        "CUBICSPLINE: {got} against {want}"
    );
}

/// A triangle with one morph target that lifts every vertex by 1 in y.
fn morphed(
    dir: &Path,
    name: &str,
    mesh_weights: Option<f32>,
    node_weights: Option<f32>,
    animated: bool,
) -> PathBuf {
    let mut w = GltfWriter::new();
    let pos = w.positions(&TRI);
    let lift = w.vec3(&[Vec3::Y; 3]);
    let mut mesh = json!({ "primitives": [{ "attributes": { "POSITION": pos }, "targets": [{ "POSITION": lift }] }] });
    if let Some(m) = mesh_weights {
        mesh["weights"] = json!([m]);
    }
    let mesh = w.add("meshes", mesh);
    let mut node = json!({ "mesh": mesh });
    if let Some(n) = node_weights {
        node["weights"] = json!([n]);
    }
    let node = w.node(node);
    w.scene(&[node]);
    if animated {
        channel(
            &mut w,
            node,
            "weights",
            "LINEAR",
            &[0.0, 1.0],
            &[0.0, 1.0],
            "SCALAR",
        );
    }
    let path = dir.join(format!("{name}.gltf"));
    w.write_embedded(&path);
    path
}

fn lift(scene: &Scene) -> f32 {
    let p = &scene.meshes[scene.instances[0].mesh as usize].primitives[0].positions;
    p[1].y - TRI[1].y
}

#[test]
fn morph_weights_come_from_the_animation_the_node_or_the_mesh() {
    let dir = tmp("morph");
    assert_eq!(
        lift(&at(&morphed(&dir, "none", None, None, false), None).unwrap()),
        0.0
    );
    assert_eq!(
        lift(&at(&morphed(&dir, "mesh", Some(0.25), None, false), None).unwrap()),
        0.25
    );
    assert_eq!(
        lift(&at(&morphed(&dir, "node", Some(0.25), Some(0.75), false), None).unwrap()),
        0.75
    );
    // The animation's weights beat the node's, which beat the mesh's.
    let animated = morphed(&dir, "animated", Some(0.25), Some(0.75), true);
    assert_eq!(
        lift(&at(&animated, None).unwrap()),
        0.75,
        "the rest pose keeps the default weights"
    );
    assert!((lift(&at(&animated, Some(0.5)).unwrap()) - 0.5).abs() < 1e-6);
}

/// Two joints: the root at the origin and its child one up, bent 90 degrees about +Z at t = 1.
/// One vertex follows each joint fully; the mesh's node is moved, which skinning ignores.
fn skinned(dir: &Path) -> PathBuf {
    let mut w = GltfWriter::new();
    let p = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(0.5, 1.0, 0.0),
    ];
    let pos = w.positions(&p);
    let joints: [[u8; 4]; 3] = [[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0]];
    let joints = w.data(&joints, UNSIGNED_BYTE, "VEC4", 3, false);
    let weights = w.vec4(&[
        glam::Vec4::X,
        glam::Vec4::X,
        glam::Vec4::new(0.5, 0.5, 0.0, 0.0),
    ]);
    let mesh = w.add("meshes", json!({ "primitives": [{ "attributes": { "POSITION": pos, "JOINTS_0": joints, "WEIGHTS_0": weights } }] }));
    let child = w.node(json!({ "name": "child", "translation": [0.0, 1.0, 0.0] }));
    let root_joint = w.node(json!({ "name": "root", "children": [child] }));
    let ibm: Vec<f32> = [
        Mat4::IDENTITY,
        Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)),
    ]
    .iter()
    .flat_map(|m| m.to_cols_array())
    .collect();
    let ibm = w.data(&ibm, FLOAT, "MAT4", 2, false);
    w.add(
        "skins",
        json!({ "joints": [root_joint, child], "inverseBindMatrices": ibm }),
    );
    let body = w.node(json!({ "mesh": mesh, "skin": 0, "translation": [5.0, 0.0, 0.0] }));
    w.scene(&[root_joint, body]);
    let q = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    channel(
        &mut w,
        child,
        "rotation",
        "LINEAR",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 1.0, q.x, q.y, q.z, q.w],
        "VEC4",
    );
    let path = dir.join("skinned.gltf");
    w.write_embedded(&path);
    path
}

#[test]
fn a_skin_poses_its_vertices_by_its_joints() {
    let dir = tmp("skin");
    let path = skinned(&dir);
    let posed = |t: Option<f32>| {
        let s = at(&path, t).unwrap();
        assert_eq!(s.instances.len(), 1);
        assert_eq!(
            s.instances[0].transform,
            Mat4::IDENTITY,
            "the mesh node's transform is ignored"
        );
        s.meshes[s.instances[0].mesh as usize].primitives[0]
            .positions
            .clone()
    };
    // At rest the joints are at their bind pose: the mesh as modelled.
    let rest = posed(None);
    for (got, want) in rest.iter().zip([
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(0.5, 1.0, 0.0),
    ]) {
        assert!(close(*got, want), "rest: {got} against {want}");
    }
    // Bent: the child's vertex (0, 2), one above the joint at (0, 1), turns to (-1, 1); the
    // half-and-half vertex (0.5, 1) averages the root's image of it, itself, and the child's,
    // (0, 1) + Rz90 (0.5, 0) = (0, 1.5).
    let bent = posed(Some(1.0));
    for (got, want) in bent.iter().zip([
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
        Vec3::new(0.25, 1.25, 0.0),
    ]) {
        assert!(close(*got, want), "bent: {got} against {want}");
    }
}

#[test]
fn broken_animations_are_errors_naming_the_animation() {
    let dir = tmp("errors");
    let backwards = animated_triangle(&dir, "backwards", |w, n| {
        channel(
            w,
            n,
            "translation",
            "LINEAR",
            &[2.0, 1.0],
            &[0.0; 6],
            "VEC3",
        )
    });
    let e = at(&backwards, Some(0.0)).unwrap_err();
    assert!(
        e.contains("animation 0 ('translation LINEAR'): channel 0: key times are not increasing"),
        "{e}"
    );
    // The rest pose does not read the animations.
    assert!(at(&backwards, None).is_ok());
    let short = animated_triangle(&dir, "short", |w, n| {
        channel(
            w,
            n,
            "translation",
            "CUBICSPLINE",
            &[0.0, 1.0],
            &[0.0; 6],
            "VEC3",
        )
    });
    let e = at(&short, Some(0.5)).unwrap_err();
    assert!(
        e.contains("channel 0: 6 output values for 2 keys of CubicSpline"),
        "{e}"
    );
    let missing = animated_triangle(&dir, "missing", |w, n| {
        channel(
            w,
            n,
            "translation",
            "LINEAR",
            &[0.0, 1.0],
            &[0.0; 6],
            "VEC3",
        );
        w.root["animations"][0]["channels"][0]["target"]["node"] = json!(9);
    });
    let e = at(&missing, Some(0.5)).unwrap_err();
    assert!(e.contains("node 9 does not exist"), "{e}");
    // A skin whose vertex names a joint the skin lacks.
    let path = skinned(&dir);
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    doc["skins"][0]["joints"] = json!([doc["skins"][0]["joints"][0]]);
    doc["skins"][0]
        .as_object_mut()
        .unwrap()
        .remove("inverseBindMatrices");
    std::fs::write(&path, doc.to_string()).unwrap();
    let e = at(&path, None).unwrap_err();
    assert!(
        e.contains("vertex 1: joint 1 is not one of the skin's 1"),
        "{e}"
    );
}
