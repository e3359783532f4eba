//! The file's animations sampled at one time (`--time SECONDS`), as the glTF spec defines their
//! samplers (3.11): STEP, LINEAR (rotations by slerp) and CUBICSPLINE (Hermite with the stored
//! tangents scaled by the key interval), clamped to each sampler's first and last key. Every
//! animation plays at once; where two channels drive the same property, the later one wins.

use glam::{Quat, Vec3};
use gltf::json;
use gltf::json::validation::Checked;

use super::accessors::AccessorReader;
use super::error::{object_name, Fault, GltfErrorKind, Result};

/// What the animations set on one node at the time; None keeps the node's own value.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct NodeSample {
    pub translation: Option<Vec3>,
    pub rotation: Option<Quat>,
    pub scale: Option<Vec3>,
    pub weights: Option<Vec<f32>>,
}

/// One sampler's keys: times and `width` floats a value (3 values a key for CUBICSPLINE:
/// in-tangent, value, out-tangent).
struct Keys {
    times: Vec<f32>,
    values: Vec<f32>,
    width: usize,
    interpolation: json::animation::Interpolation,
}

impl Keys {
    fn value(&self, k: usize, part: usize) -> &[f32] {
        let stride = match self.interpolation {
            json::animation::Interpolation::CubicSpline => 3,
            _ => 1,
        };
        let start = (k * stride + part) * self.width;
        &self.values[start..start + self.width]
    }

    /// The value at `t` (floats; a rotation is normalized by the caller).
    fn at(&self, t: f32, rotation: bool) -> Vec<f32> {
        use json::animation::Interpolation::*;
        let cubic = self.interpolation == CubicSpline;
        let vertex = if cubic { 1 } else { 0 };
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return self.value(0, vertex).to_vec();
        }
        if t >= self.times[n - 1] {
            return self.value(n - 1, vertex).to_vec();
        }
        // The key interval [t_i, t_i+1) holding t.
        let i = self.times.partition_point(|&k| k <= t) - 1;
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let dt = t1 - t0;
        let u = (t - t0) / dt;
        let (a, b) = (self.value(i, vertex), self.value(i + 1, vertex));
        match self.interpolation {
            Step => a.to_vec(),
            Linear if rotation => {
                let q = quat(a).slerp(quat(b), u);
                q.to_array().to_vec()
            }
            Linear => a.iter().zip(b).map(|(x, y)| x + (y - x) * u).collect(),
            CubicSpline => {
                let (out_tangent, in_tangent) = (self.value(i, 2), self.value(i + 1, 0));
                let (u2, u3) = (u * u, u * u * u);
                let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
                let h10 = u3 - 2.0 * u2 + u;
                let h01 = -2.0 * u3 + 3.0 * u2;
                let h11 = u3 - u2;
                (0..self.width)
                    .map(|c| {
                        h00 * a[c]
                            + h10 * dt * out_tangent[c]
                            + h01 * b[c]
                            + h11 * dt * in_tangent[c]
                    })
                    .collect()
            }
        }
    }
}

fn quat(v: &[f32]) -> Quat {
    Quat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
}

/// Every node's animated properties at `time` seconds (one entry a node).
pub(crate) fn sample(
    root: &json::Root,
    reader: &AccessorReader,
    time: f32,
) -> Result<Vec<NodeSample>> {
    let mut nodes = vec![NodeSample::default(); root.nodes.len()];
    for (a, anim) in root.animations.iter().enumerate() {
        let object = object_name("animation", a, anim.name.as_deref());
        let fail = |m: String| Fault::new(GltfErrorKind::Invalid, object.clone(), m);
        for (c, channel) in anim.channels.iter().enumerate() {
            let Checked::Valid(path) = channel.target.path else {
                log::warn!("{object}: channel {c} animates a property vkrt does not read; ignored");
                continue;
            };
            let node = channel.target.node.value();
            if node >= root.nodes.len() {
                return Err(fail(format!("channel {c}: node {node} does not exist")));
            }
            let s = channel.sampler.value();
            let sampler = anim
                .samplers
                .get(s)
                .ok_or_else(|| fail(format!("channel {c}: sampler {s} does not exist")))?;
            let keys = read_keys(root, reader, sampler, path, node, &fail).map_err(|f| {
                Fault::new(
                    f.kind,
                    object.clone(),
                    format!("channel {c}: {}", f.message),
                )
            })?;
            use json::animation::Property::*;
            let v = keys.at(time, path == Rotation);
            let out = &mut nodes[node];
            match path {
                Translation => out.translation = Some(Vec3::new(v[0], v[1], v[2])),
                Rotation => out.rotation = Some(quat(&v)),
                Scale => out.scale = Some(Vec3::new(v[0], v[1], v[2])),
                MorphTargetWeights => out.weights = Some(v),
            }
        }
    }
    Ok(nodes)
}

fn read_keys(
    root: &json::Root,
    reader: &AccessorReader,
    sampler: &json::animation::Sampler,
    path: json::animation::Property,
    node: usize,
    fail: &dyn Fn(String) -> Fault,
) -> Result<Keys> {
    use json::animation::{Interpolation, Property};
    let Checked::Valid(interpolation) = sampler.interpolation else {
        return Err(fail("an invalid interpolation".into()));
    };
    let times: Vec<f32> = reader
        .floats::<1>(sampler.input.value(), "animation input")?
        .into_iter()
        .map(|[t]| t)
        .collect();
    if times.is_empty() {
        return Err(fail("no keyframes".into()));
    }
    if times.iter().any(|t| !t.is_finite()) {
        return Err(fail("a key time is not finite".into()));
    }
    if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
        return Err(fail(format!(
            "key times are not increasing (key {k}: {} after {})",
            times[k],
            times[k - 1]
        )));
    }
    let output = sampler.output.value();
    let values: Vec<f32> = match path {
        Property::Translation | Property::Scale => {
            reader.floats::<3>(output, "animation output")?.concat()
        }
        Property::Rotation => reader.floats::<4>(output, "animation output")?.concat(),
        Property::MorphTargetWeights => reader.floats::<1>(output, "animation output")?.concat(),
    };
    let per_key = if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    // A weights channel carries one weight a morph target of the node's mesh.
    let targets = (root.nodes[node].mesh)
        .and_then(|m| root.meshes.get(m.value()))
        .and_then(|m| m.primitives.first())
        .and_then(|p| p.targets.as_ref())
        .map_or(0, Vec::len);
    let width = match path {
        Property::Translation | Property::Scale => 3,
        Property::Rotation => 4,
        Property::MorphTargetWeights => targets,
    };
    if width == 0 || values.len() != times.len() * per_key * width {
        let targets = match path {
            Property::MorphTargetWeights => format!(" ({targets} morph targets)"),
            _ => String::new(),
        };
        return Err(fail(format!(
            "{} output values for {} keys of {interpolation:?}{targets}",
            values.len(),
            times.len()
        )));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err(fail("an output value is not finite".into()));
    }
    Ok(Keys {
        times,
        values,
        width,
        interpolation,
    })
}
