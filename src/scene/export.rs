//! A scene written out for another renderer (the Mitsuba 3 comparison, scripts/mitsuba/): one
//! Wavefront OBJ per placed primitive, in world space, and `scene.json` with the camera, the
//! environment and each shape's material. Only what another renderer can reproduce exactly is
//! written: Lambertian and emitting materials without textures, a uniform environment, a
//! perspective camera. Anything else is an error naming the scene and the object, so a
//! comparison never runs on a scene the two renderers would see differently.

use super::{Environment, Projection, Scene};
use glam::Vec3;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("scene '{scene}': {what} cannot be exported exactly: {why}")]
    Unsupported {
        scene: String,
        what: String,
        why: String,
    },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn json_vec(v: Vec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

fn json_string(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The OBJ text and the JSON description of `scene` for an image of `width` x `height`, as
/// (file name, contents) pairs: `scene.json` last.
pub fn export(
    scene: &Scene,
    width: u32,
    height: u32,
) -> Result<Vec<(String, String)>, ExportError> {
    let unsupported = |what: String, why: &str| ExportError::Unsupported {
        scene: scene.name.clone(),
        what,
        why: why.into(),
    };
    let Projection::Perspective { yfov, .. } = scene.camera.projection else {
        return Err(unsupported("the camera".into(), "it is orthographic"));
    };
    let environment = match &scene.environment {
        Environment::None => None,
        Environment::Uniform(c) => Some(*c),
        Environment::Map(m) => {
            return Err(unsupported(
                format!("environment map '{}'", m.name),
                "only a uniform environment is",
            ))
        }
    };
    if !scene.lights.is_empty() {
        return Err(unsupported(
            "its punctual lights".into(),
            "only emitting triangles are",
        ));
    }
    for (i, m) in scene.materials.iter().enumerate() {
        let what = || format!("material {i} ('{}')", m.name);
        if m.texture_refs().next().is_some() {
            return Err(unsupported(what(), "it is textured"));
        }
        if m.metallic != 0.0 || m.specular != 0.0 {
            return Err(unsupported(
                what(),
                "it has a specular lobe (only Lambertian is exported)",
            ));
        }
        if m.is_cutout() {
            return Err(unsupported(what(), "it is alpha-masked"));
        }
        if m.transmission != 0.0 {
            return Err(unsupported(
                what(),
                "it transmits (tests/data/glass/ has the glass comparison)",
            ));
        }
        if m.clearcoat.is_some_and(|c| c.factor > 0.0) {
            return Err(unsupported(what(), "it has a clearcoat"));
        }
        if m.sheen.is_some_and(|s| s.color != Vec3::ZERO) {
            return Err(unsupported(what(), "it has a sheen"));
        }
        if m.anisotropy.is_some_and(|a| a.strength > 0.0) {
            return Err(unsupported(what(), "it is anisotropic"));
        }
        if m.iridescence.is_some_and(|i| i.factor > 0.0) {
            return Err(unsupported(what(), "it is iridescent"));
        }
        if m.diffuse_transmission.is_some_and(|d| d.factor > 0.0) {
            return Err(unsupported(what(), "it transmits diffusely"));
        }
    }
    let mut files = Vec::new();
    let mut shapes = Vec::new();
    for (i, inst) in scene.instances.iter().enumerate() {
        let mesh = &scene.meshes[inst.mesh as usize];
        for (j, prim) in mesh.primitives.iter().enumerate() {
            let name = format!("shape_{i}_{j}.obj");
            let mut obj = format!(
                "# vkrt: scene '{}', instance {i}, primitive {j}\n",
                scene.name
            );
            for &p in &prim.positions {
                let w = inst.transform.transform_point3(p);
                let _ = writeln!(obj, "v {:?} {:?} {:?}", w.x, w.y, w.z);
            }
            // A mirroring transform reverses the winding; keep the object-space front face.
            let mirrored = inst.transform.determinant() < 0.0;
            for t in prim.indices.chunks_exact(3) {
                let (a, b, c) = (t[0] + 1, t[1] + 1, t[2] + 1);
                let _ = match mirrored {
                    false => writeln!(obj, "f {a} {b} {c}"),
                    true => writeln!(obj, "f {a} {c} {b}"),
                };
            }
            files.push((name.clone(), obj));
            let m = &scene.materials[prim.material as usize];
            shapes.push(format!(
                "    {{\"file\": {}, \"material\": {}, \"base_color\": {}, \"emission\": {}}}",
                json_string(&name),
                json_string(&m.name),
                json_vec(m.base_color.truncate()),
                json_vec(m.emission)
            ));
        }
    }
    let t = scene.camera.transform;
    let origin = t.transform_point3(Vec3::ZERO);
    let json = format!(
        "{{\n  \"scene\": {},\n  \"width\": {width},\n  \"height\": {height},\n  \"camera\": {{\"origin\": {}, \"target\": {}, \"up\": {}, \"yfov_degrees\": {:?}}},\n  \"environment\": {},\n  \"shapes\": [\n{}\n  ]\n}}\n",
        json_string(&scene.name),
        json_vec(origin),
        json_vec(origin + t.transform_vector3(-Vec3::Z)),
        json_vec(t.transform_vector3(Vec3::Y)),
        yfov.to_degrees(),
        environment.map_or("null".into(), json_vec),
        shapes.join(",\n")
    );
    files.push(("scene.json".into(), json));
    Ok(files)
}

/// `export` into the folder `dir` (made if missing).
pub fn write(scene: &Scene, width: u32, height: u32, dir: &Path) -> Result<(), ExportError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| ExportError::Io { path, source }
    };
    let files = export(scene, width, height)?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(io(&path))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{builtin, Anisotropy, Clearcoat, Sheen};

    #[test]
    fn the_cornell_box_is_written_as_world_space_triangles_and_its_materials() {
        let scene = builtin::cornell_box();
        let files = export(&scene, 64, 48).unwrap();
        let (name, json) = files.last().unwrap();
        assert_eq!(name, "scene.json");
        assert!(
            json.contains("\"width\": 64") && json.contains("\"height\": 48"),
            "{json}"
        );
        assert!(json.contains("\"emission\": [17.0, 12.0, 4.0]"), "{json}");
        assert!(json.contains("\"environment\": null"), "{json}");
        let triangles: usize = files[..files.len() - 1]
            .iter()
            .map(|(_, obj)| obj.lines().filter(|l| l.starts_with("f ")).count())
            .sum();
        assert_eq!(triangles, scene.triangle_count());
    }

    #[test]
    fn what_cannot_be_reproduced_is_refused_by_name() {
        let mut scene = builtin::cornell_box();
        scene.materials[1].specular = 1.0;
        let e = export(&scene, 8, 8).unwrap_err().to_string();
        assert!(
            e.contains("material 1 ('red')") && e.contains("specular"),
            "{e}"
        );
        let mut scene = builtin::cornell_box();
        scene.materials[1].transmission = 1.0;
        let e = export(&scene, 8, 8).unwrap_err().to_string();
        assert!(
            e.contains("material 1 ('red')") && e.contains("transmits"),
            "{e}"
        );
    }

    #[test]
    fn coats_sheens_and_anisotropy_are_refused_by_name_and_their_zero_layers_exported() {
        type Change = fn(&mut crate::scene::Material);
        let refused: [(Change, &str); 3] = [
            (
                |m| {
                    m.clearcoat = Some(Clearcoat {
                        factor: 0.5,
                        ..Clearcoat::default()
                    })
                },
                "it has a clearcoat",
            ),
            (
                |m| {
                    m.sheen = Some(Sheen {
                        color: Vec3::new(0.0, 0.25, 0.0),
                        ..Sheen::default()
                    })
                },
                "it has a sheen",
            ),
            (
                |m| {
                    m.anisotropy = Some(Anisotropy {
                        strength: 0.5,
                        ..Anisotropy::default()
                    })
                },
                "it is anisotropic",
            ),
        ];
        for (change, why) in refused {
            let mut scene = builtin::cornell_box();
            change(&mut scene.materials[1]);
            let e = export(&scene, 8, 8).unwrap_err().to_string();
            assert!(e.contains("material 1 ('red')") && e.contains(why), "{e}");
        }
        // Layers that change nothing (no coat, a black sheen, no anisotropy) are exported.
        let mut scene = builtin::cornell_box();
        let m = &mut scene.materials[1];
        m.clearcoat = Some(Clearcoat::default());
        m.sheen = Some(Sheen {
            roughness: 0.5,
            ..Sheen::default()
        });
        m.anisotropy = Some(Anisotropy {
            rotation: 1.0,
            ..Anisotropy::default()
        });
        export(&scene, 8, 8).unwrap_or_else(|e| panic!("{e}"));
    }
}
