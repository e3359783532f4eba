//! Which placed meshes are posed, and how: morph weights (the animation's at the time, else the
//! node's, else the mesh's, as the spec orders them) and skins (joint matrices from the joints'
//! world transforms at the time). A skinned instance's transform becomes the identity: its
//! vertices come out of skinning in world space.

use glam::Mat4;
use gltf::json;

use super::accessors::AccessorReader;
use super::animation::NodeSample;
use super::deform::Deform;
use super::error::{object_name, Fault, GltfErrorKind, Result};
use super::nodes::{self, Placed};

pub(crate) fn deforms(
    root: &json::Root,
    buffers: &[Vec<u8>],
    pose: &[NodeSample],
    placed: &mut Placed,
) -> Result<Vec<Option<Deform>>> {
    let skinned = placed
        .instances
        .iter()
        .any(|&(_, _, n)| root.nodes[n].skin.is_some());
    let worlds = if skinned {
        nodes::world_transforms(root, pose)?
    } else {
        Vec::new()
    };
    let mut out = Vec::with_capacity(placed.instances.len());
    for (m, transform, n) in placed.instances.iter_mut() {
        let node = &root.nodes[*n];
        let object = object_name("node", *n, node.name.as_deref());
        let Some(mesh) = root.meshes.get(*m) else {
            out.push(None); // load_mesh names the missing mesh
            continue;
        };
        let morphs = mesh
            .primitives
            .iter()
            .any(|p| p.targets.as_ref().is_some_and(|t| !t.is_empty()));
        let weights = pose
            .get(*n)
            .and_then(|s| s.weights.clone())
            .or_else(|| node.weights.clone())
            .or_else(|| mesh.weights.clone())
            .unwrap_or_default();
        let joints = match node.skin {
            Some(s) => Some(joint_matrices(root, buffers, s.value(), &worlds, &object)?),
            None => None,
        };
        let morphed = morphs && weights.iter().any(|&w| w != 0.0);
        if joints.is_some() {
            *transform = Mat4::IDENTITY;
        }
        out.push((morphed || joints.is_some()).then_some(Deform { weights, joints }));
    }
    Ok(out)
}

/// world(joint j) x inverseBindMatrix j for each of the skin's joints.
fn joint_matrices(
    root: &json::Root,
    buffers: &[Vec<u8>],
    s: usize,
    worlds: &[Mat4],
    object: &str,
) -> Result<Vec<Mat4>> {
    let fail = |m: String| Fault::new(GltfErrorKind::Invalid, object, m);
    let skin = root
        .skins
        .get(s)
        .ok_or_else(|| fail(format!("skin {s} does not exist")))?;
    let inverse_bind: Vec<Mat4> = match skin.inverse_bind_matrices {
        Some(a) => {
            let reader = AccessorReader {
                root,
                buffers,
                object: format!("skin {s}"),
            };
            let m: Vec<Mat4> = reader
                .mat4s(a.value(), "inverseBindMatrices")?
                .iter()
                .map(Mat4::from_cols_array)
                .collect();
            // The schema asks for at least one a joint; the joints' come first.
            if m.len() < skin.joints.len() {
                return Err(fail(format!(
                    "skin {s}: {} inverse bind matrices for {} joints",
                    m.len(),
                    skin.joints.len()
                )));
            }
            m
        }
        None => vec![Mat4::IDENTITY; skin.joints.len()],
    };
    skin.joints
        .iter()
        .zip(inverse_bind)
        .map(|(j, ibm)| {
            let world = worlds.get(j.value()).ok_or_else(|| {
                fail(format!("skin {s}: joint node {} does not exist", j.value()))
            })?;
            let m = *world * ibm;
            if m.is_finite() {
                Ok(m)
            } else {
                Err(fail(format!(
                    "skin {s}: joint {} has a matrix that is not finite",
                    j.value()
                )))
            }
        })
        .collect()
}
