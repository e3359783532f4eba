//! A primitive posed on the CPU at load, as the glTF spec orders it (3.7.2.2, 3.7.3): morph
//! targets first (each target's POSITION, NORMAL and TANGENT deltas times its weight), then
//! skinning (each vertex by the weighted sum of its joints' matrices, joint world transform x
//! inverse bind matrix, which gives world space: a skinned mesh's own node transform is
//! ignored, as the spec says). A deformed mesh is its instance's own copy.

use glam::{Mat3, Mat4, Vec3, Vec4};
use gltf::json;
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

use super::accessors::AccessorReader;
use super::error::{Fault, GltfErrorKind, Result};

/// How one instance of a mesh is posed.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Deform {
    /// Morph target weights (missing ones are 0).
    pub weights: Vec<f32>,
    /// The skin's joint matrices, indexed by JOINTS_0; None: not skinned.
    pub joints: Option<Vec<Mat4>>,
}

/// The vertex attributes a deformation moves.
pub(crate) struct Attributes<'a> {
    pub positions: &'a mut [Vec3],
    pub normals: &'a mut [Vec3],
    pub tangents: &'a mut [Vec4],
}

pub(crate) fn apply(
    reader: &AccessorReader,
    prim: &json::mesh::Primitive,
    deform: &Deform,
    mut v: Attributes,
) -> Result<()> {
    let n = v.positions.len();
    let fail = |m: String| Fault::new(GltfErrorKind::Accessor, reader.object.clone(), m);
    let deltas =
        |a: Option<json::Index<json::Accessor>>, what: &str| -> Result<Option<Vec<Vec3>>> {
            let Some(a) = a else { return Ok(None) };
            let d: Vec<Vec3> = reader
                .floats::<3>(a.value(), what)?
                .into_iter()
                .map(Vec3::from)
                .collect();
            if d.len() != n {
                return Err(fail(format!(
                    "accessor {} ({what}) has {} elements, POSITION has {n}",
                    a.value(),
                    d.len()
                )));
            }
            Ok(Some(d))
        };
    for (k, target) in prim.targets.iter().flatten().enumerate() {
        let w = deform.weights.get(k).copied().unwrap_or(0.0);
        if w == 0.0 {
            continue;
        }
        let what = |s: &str| format!("morph target {k} {s}");
        if let Some(d) = deltas(target.positions, &what("POSITION"))? {
            v.positions
                .iter_mut()
                .zip(&d)
                .for_each(|(p, d)| *p += w * *d);
        }
        if !v.normals.is_empty() {
            if let Some(d) = deltas(target.normals, &what("NORMAL"))? {
                v.normals.iter_mut().zip(&d).for_each(|(x, d)| *x += w * *d);
            }
        }
        if !v.tangents.is_empty() {
            if let Some(d) = deltas(target.tangents, &what("TANGENT"))? {
                for (t, d) in v.tangents.iter_mut().zip(&d) {
                    *t = (t.truncate() + w * *d).extend(t.w);
                }
            }
        }
    }
    if let Some(joints) = &deform.joints {
        skin(reader, prim, joints, &mut v, &fail)?;
    }
    for x in v.normals.iter_mut() {
        *x = x.normalize_or(Vec3::Z);
    }
    for t in v.tangents.iter_mut() {
        *t = t.truncate().normalize_or(Vec3::X).extend(t.w);
    }
    Ok(())
}

fn skin(
    reader: &AccessorReader,
    prim: &json::mesh::Primitive,
    joints: &[Mat4],
    v: &mut Attributes,
    fail: &dyn Fn(String) -> Fault,
) -> Result<()> {
    let attribute = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
    let (Some(j), Some(w)) = (
        attribute(Semantic::Joints(0)),
        attribute(Semantic::Weights(0)),
    ) else {
        return Err(fail("is skinned but has no JOINTS_0 and WEIGHTS_0".into()));
    };
    if attribute(Semantic::Joints(1)).is_some() {
        log::warn!(
            "{}: JOINTS_1 and WEIGHTS_1 are ignored (four influences a vertex)",
            reader.object
        );
    }
    let ids = reader.floats::<4>(j, "JOINTS_0")?;
    let weights = reader.floats::<4>(w, "WEIGHTS_0")?;
    let n = v.positions.len();
    if ids.len() != n || weights.len() != n {
        return Err(fail(format!(
            "JOINTS_0 has {} and WEIGHTS_0 {} elements, POSITION has {n}",
            ids.len(),
            weights.len()
        )));
    }
    for (i, (ids, w)) in ids.iter().zip(&weights).enumerate() {
        let mut m = Mat4::ZERO;
        for c in 0..4 {
            if w[c] == 0.0 {
                continue;
            }
            let joint = ids[c] as usize;
            let Some(jm) = joints.get(joint) else {
                return Err(fail(format!(
                    "vertex {i}: joint {joint} is not one of the skin's {}",
                    joints.len()
                )));
            };
            m += *jm * w[c];
        }
        if w.iter().all(|&x| x == 0.0) {
            continue; // no joint moves it (the spec asks weights to sum to 1): as modelled
        }
        v.positions[i] = m.transform_point3(v.positions[i]);
        let linear = Mat3::from_mat4(m);
        if let Some(n) = v.normals.get_mut(i) {
            // Normals by the inverse transpose (a degenerate matrix keeps the normal).
            let inverse_transpose = if linear.determinant().abs() > 1e-20 {
                linear.inverse().transpose()
            } else {
                Mat3::IDENTITY
            };
            *n = inverse_transpose * *n;
        }
        if let Some(t) = v.tangents.get_mut(i) {
            *t = (linear * t.truncate()).extend(t.w);
        }
    }
    Ok(())
}
