//! The node hierarchy of the default scene: world transforms (parent x local), instances,
//! cameras and KHR_lights_punctual lights.

use glam::{Mat4, Quat, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::animation::NodeSample;
use super::error::{object_name, Fault, GltfErrorKind, Result};
use crate::scene::{Camera, NamedCamera, Projection, PunctualKind, PunctualLight};

/// What the hierarchy places, before meshes are loaded: (glTF mesh, world transform, node)
/// in depth-first order, and cameras and lights in node order.
#[derive(Default)]
pub(crate) struct Placed {
    pub instances: Vec<(usize, Mat4, usize)>,
    pub cameras: Vec<NamedCamera>,
    pub lights: Vec<PunctualLight>,
}

/// A node's local transform: its matrix, or T x R x S, each of them as the animations set it
/// at the time (`pose`; a node with a matrix cannot be animated, as the spec says).
pub(crate) fn local_transform(
    node: &json::Node,
    object: &str,
    pose: Option<&NodeSample>,
) -> Result<Mat4> {
    let animated =
        pose.is_some_and(|p| p.translation.is_some() || p.rotation.is_some() || p.scale.is_some());
    let m = if let Some(m) = node.matrix {
        if animated {
            log::warn!(
                "{object}: has a matrix, so its animation is ignored (glTF animates TRS only)"
            );
        }
        Mat4::from_cols_array(&m)
    } else {
        let t = pose
            .and_then(|p| p.translation)
            .unwrap_or(Vec3::from(node.translation.unwrap_or([0.0; 3])));
        let s = pose
            .and_then(|p| p.scale)
            .unwrap_or(Vec3::from(node.scale.unwrap_or([1.0; 3])));
        let r = pose.and_then(|p| p.rotation).unwrap_or(Quat::from_array(
            node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |q| q.0),
        ));
        let r = if r.length_squared() > 0.0 && r.is_finite() {
            r.normalize()
        } else {
            log::warn!("{object}: rotation {r} is not a rotation; identity used");
            Quat::IDENTITY
        };
        Mat4::from_scale_rotation_translation(s, r, t)
    };
    if !m.is_finite() {
        return Err(Fault::new(
            GltfErrorKind::Invalid,
            object,
            "transform is not finite",
        ));
    }
    Ok(m)
}

/// The root nodes that render: the `scene` property's, else scene 0's, else every node that is
/// no node's child.
fn roots(root: &json::Root) -> Vec<usize> {
    let scene = root.scene.map(|s| s.value()).or(if root.scenes.is_empty() {
        None
    } else {
        Some(0)
    });
    match scene.and_then(|s| root.scenes.get(s)) {
        Some(s) => s.nodes.iter().map(|n| n.value()).collect(),
        None => {
            let mut is_child = vec![false; root.nodes.len()];
            for n in &root.nodes {
                for c in n.children.iter().flatten() {
                    if let Some(f) = is_child.get_mut(c.value()) {
                        *f = true;
                    }
                }
            }
            (0..root.nodes.len()).filter(|&n| !is_child[n]).collect()
        }
    }
}

/// The world transform of every node (identity for a node no scene reaches: a joint may lie
/// outside the scene), at the pose.
pub(crate) fn world_transforms(root: &json::Root, pose: &[NodeSample]) -> Result<Vec<Mat4>> {
    let mut parent = vec![None; root.nodes.len()];
    for (p, n) in root.nodes.iter().enumerate() {
        for c in n.children.iter().flatten() {
            if let Some(slot) = parent.get_mut(c.value()) {
                *slot = Some(p);
            }
        }
    }
    // Down from every node that is no node's child: parents before children, each node once
    // (walk() reports a cycle among the nodes a scene reaches).
    let mut world = vec![Mat4::IDENTITY; root.nodes.len()];
    let mut seen = vec![false; root.nodes.len()];
    let mut stack: Vec<(usize, Mat4)> = (0..root.nodes.len())
        .filter(|&k| parent[k].is_none())
        .map(|k| (k, Mat4::IDENTITY))
        .collect();
    while let Some((k, above)) = stack.pop() {
        if std::mem::replace(&mut seen[k], true) {
            continue;
        }
        let node = &root.nodes[k];
        let object = object_name("node", k, node.name.as_deref());
        world[k] = above * local_transform(node, &object, pose.get(k))?;
        for c in node.children.iter().flatten() {
            if c.value() < root.nodes.len() {
                stack.push((c.value(), world[k]));
            }
        }
    }
    Ok(world)
}

pub(crate) fn walk(root: &json::Root, pose: &[NodeSample]) -> Result<Placed> {
    let mut placed = Placed::default();
    let mut cameras: Vec<(usize, NamedCamera)> = Vec::new();
    let mut lights: Vec<(usize, PunctualLight)> = Vec::new();
    let mut visited = vec![false; root.nodes.len()];
    let mut stack: Vec<(usize, Mat4)> = roots(root)
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY))
        .collect();
    while let Some((n, parent)) = stack.pop() {
        let Some(node) = root.nodes.get(n) else {
            return Err(Fault::new(
                GltfErrorKind::Invalid,
                format!("node {n}"),
                "does not exist",
            ));
        };
        let object = object_name("node", n, node.name.as_deref());
        if std::mem::replace(&mut visited[n], true) {
            return Err(Fault::new(
                GltfErrorKind::Invalid,
                object,
                "is reached twice from the scene's roots (nodes must form a tree with no cycles)",
            ));
        }
        let world = parent * local_transform(node, &object, pose.get(n))?;
        if let Some(mesh) = node.mesh {
            placed.instances.push((mesh.value(), world, n));
        }
        if let Some(c) = node.camera {
            let named = camera(root, c.value(), node, world, &object)?;
            cameras.push((n, named));
        }
        if let Some(l) = node
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
        {
            lights.push((n, light(root, l.light.value(), node, world, &object)?));
        }
        for c in node.children.iter().flatten().rev() {
            stack.push((c.value(), world));
        }
    }
    cameras.sort_by_key(|(n, _)| *n);
    lights.sort_by_key(|(n, _)| *n);
    // Unnamed cameras are "camera N" by their place in the final list.
    placed.cameras = cameras
        .into_iter()
        .enumerate()
        .map(|(i, (_, mut c))| {
            if c.name.is_empty() {
                c.name = format!("camera {i}");
            }
            c
        })
        .collect();
    placed.lights = lights.into_iter().map(|(_, l)| l).collect();
    Ok(placed)
}

fn camera(
    root: &json::Root,
    c: usize,
    node: &json::Node,
    world: Mat4,
    object: &str,
) -> Result<NamedCamera> {
    let fail = |m: String| Fault::new(GltfErrorKind::Invalid, object, m);
    let cam = root
        .cameras
        .get(c)
        .ok_or_else(|| fail(format!("camera {c} does not exist")))?;
    let projection = match (&cam.type_, &cam.perspective, &cam.orthographic) {
        (Checked::Valid(json::camera::Type::Perspective), Some(p), _) => Projection::Perspective {
            yfov: p.yfov,
            aspect_ratio: p.aspect_ratio,
        },
        (Checked::Valid(json::camera::Type::Orthographic), _, Some(o)) => {
            Projection::Orthographic { ymag: o.ymag }
        }
        _ => {
            return Err(fail(format!(
                "camera {c}: its type has no matching perspective/orthographic object"
            )))
        }
    };
    // glTF: camera nodes should not be scaled; the scale is removed, rotation and position kept.
    let (_, rotation, translation) = world.to_scale_rotation_translation();
    let transform = Mat4::from_rotation_translation(rotation.normalize(), translation);
    if !transform.is_finite() {
        return Err(fail(format!(
            "camera {c}: the node's world transform is degenerate (a zero scale?)"
        )));
    }
    let name = cam
        .name
        .clone()
        .filter(|n| !n.is_empty())
        .or_else(|| node.name.clone().filter(|n| !n.is_empty()))
        .unwrap_or_default();
    Ok(NamedCamera {
        name,
        camera: Camera {
            transform,
            projection,
        },
    })
}

fn light(
    root: &json::Root,
    l: usize,
    node: &json::Node,
    world: Mat4,
    object: &str,
) -> Result<PunctualLight> {
    let fail = |m: String| Fault::new(GltfErrorKind::Invalid, object, m);
    let light = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .and_then(|k| k.lights.get(l))
        .ok_or_else(|| fail(format!("KHR_lights_punctual light {l} does not exist")))?;
    use json::extensions::scene::khr_lights_punctual::Type;
    let kind = match light.type_ {
        Checked::Valid(Type::Point) => PunctualKind::Point,
        Checked::Valid(Type::Directional) => PunctualKind::Directional,
        Checked::Valid(Type::Spot) => {
            let (inner_cone, outer_cone) = light
                .spot
                .as_ref()
                .map_or((0.0, std::f32::consts::FRAC_PI_4), |s| {
                    (s.inner_cone_angle, s.outer_cone_angle)
                });
            PunctualKind::Spot {
                inner_cone,
                outer_cone,
            }
        }
        Checked::Invalid => return Err(fail(format!("light {l} has an invalid type"))),
    };
    let direction = world.transform_vector3(-Vec3::Z).normalize_or(-Vec3::Z);
    Ok(PunctualLight {
        name: light
            .name
            .clone()
            .or_else(|| node.name.clone())
            .unwrap_or_else(|| format!("light {l}")),
        kind,
        intensity: Vec3::from(light.color) * light.intensity,
        position: world.transform_point3(Vec3::ZERO),
        direction,
        range: light.range,
    })
}
