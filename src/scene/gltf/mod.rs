//! glTF 2.0 import (`.gltf` with external or data-URI resources, and `.glb`) into a [`Scene`].
//!
//! External URIs resolve under the file's folder and may not leave it (see `uris.rs`) unless
//! [`LoadOptions::allow_outside_paths`].
//!
//! Supported: the default scene's node hierarchy (matrix or T x R x S), meshes shared by every
//! node that places them, triangle lists, strips and fans, indexed or not, with POSITION, NORMAL,
//! TANGENT, TEXCOORD_0/1, COLOR_0 through any accessor layout (byteStride, normalized and quantized
//! components, sparse), KHR_mesh_quantization, EXT_/KHR_meshopt_compression (`meshopt.rs`) and
//! KHR_draco_mesh_compression (`draco.rs`);
//! animations sampled at `LoadOptions::time` into node TRS, morph weights and skins
//! (`animation.rs`, `posed.rs`); metallic-roughness materials with
//! KHR_materials_emissive_strength, KHR_materials_specular, KHR_materials_ior,
//! KHR_materials_transmission, KHR_materials_volume, KHR_materials_clearcoat,
//! KHR_materials_sheen, KHR_materials_anisotropy, KHR_materials_iridescence,
//! KHR_materials_diffuse_transmission, KHR_materials_dispersion, KHR_materials_variants
//! (`LoadOptions::variant`) and KHR_texture_transform; PNG and JPEG images, and KTX2 through
//! KHR_texture_basisu (`basisu.rs`); samplers; perspective and orthographic cameras;
//! KHR_lights_punctual. Missing normals give flat shading; missing tangents under a normal
//! texture are generated with MikkTSpace.
//!
//! Not supported: COLOR_1 and beyond, occlusion textures (a path tracer computes occlusion),
//! texture sets beyond TEXCOORD_1, WebP, and other material extensions.

mod accessors;
mod animation;
mod basisu;
mod buffers;
mod deform;
mod draco;
mod error;
mod images;
mod materials;
mod meshes;
mod meshopt;
mod nodes;
mod posed;
mod translucency;
mod uris;
mod variants;

use std::collections::BTreeMap;
use std::path::Path;

use gltf::json;
use gltf::json::validation::Validate;

use error::{Fault, Result};
pub use error::{GltfError, GltfErrorKind};

use super::{Camera, Environment, Instance, Scene};

/// Extensions this importer implements: a file that requires any other is refused.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_specular",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_anisotropy",
    "KHR_materials_iridescence",
    "KHR_materials_diffuse_transmission",
    "KHR_materials_dispersion",
    "KHR_materials_variants",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "KHR_mesh_quantization",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
    "KHR_draco_mesh_compression",
];

/// Which of the file's cameras renders (`--camera NAME|INDEX`); indices and names are those of
/// `Scene::cameras`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CameraChoice {
    Index(usize),
    Name(String),
}

#[derive(Clone, Debug)]
pub struct LoadOptions {
    pub camera: Option<CameraChoice>,
    /// Image width / height, for framing a scene that has no camera.
    pub aspect: f32,
    /// KHR_materials_variants: the variant whose materials the primitives take (`--variant`);
    /// `None` keeps every primitive's default material.
    pub variant: Option<String>,
    /// Read buffer and image URIs that leave the glTF file's folder: absolute paths, `file:`
    /// URIs, `..` that climbs out of it and symbolic links that point out of it. Off, such a
    /// URI is an error naming it, so an untrusted scene cannot render any file the process can
    /// read into its image.
    pub allow_outside_paths: bool,
    /// `--time`: the animations sampled at this many seconds (node TRS, morph weights, and the
    /// skins they move); `None` is the rest pose (the nodes' own TRS and default weights).
    pub time: Option<f32>,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            camera: None,
            aspect: 1.0,
            variant: None,
            allow_outside_paths: false,
            time: None,
        }
    }
}

/// Loads a `.gltf` or `.glb` file (told apart by content, not by name).
pub fn load(path: &Path, options: &LoadOptions) -> std::result::Result<Scene, GltfError> {
    let file = path.display().to_string();
    load_inner(path, options).map_err(|f| f.in_file(&file))
}

fn parse(bytes: &[u8]) -> Result<(json::Root, Option<Vec<u8>>)> {
    let parse_fail = |m: String| Fault::new(GltfErrorKind::Parse, "", m);
    let (text, bin, chunk) = if bytes.starts_with(b"glTF") {
        let (json, bin) =
            split_glb(bytes).map_err(|e| parse_fail(format!("not a valid GLB file: {e}")))?;
        (
            std::borrow::Cow::Borrowed(json),
            bin.map(<[u8]>::to_vec),
            " in the GLB JSON chunk",
        )
    } else {
        // Borrowed: a .gltf with embedded data URIs can be hundreds of megabytes.
        (std::borrow::Cow::Borrowed(bytes), None, "")
    };
    let value: json::Value = json::deserialize::from_slice(&text)
        .map_err(|e| parse_fail(format!("invalid JSON{chunk}: {e}")))?;
    // Before the schema: a file of another major version may differ anywhere, and its version is
    // what the message must name, not whichever field the 2.0 schema trips on first.
    check_version(&value)?;
    let root = json::deserialize::from_value(value)
        .map_err(|e| parse_fail(format!("invalid glTF JSON{chunk}: {e}")))?;
    Ok((root, bin))
}

/// A GLB file's JSON chunk and binary chunk (glTF 2.0, section 4.4), every length checked
/// against the file. Our own: gltf 1.4's `Glb::from_slice` subtracts the 12-byte header from
/// the header's length unchecked (a panic in debug builds on a length under 12).
fn split_glb(bytes: &[u8]) -> std::result::Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(format!(
            "{} bytes is shorter than the 12-byte header",
            bytes.len()
        ));
    };
    if version != 2 {
        return Err(format!(
            "GLB container version {version} (vkrt reads version 2)"
        ));
    }
    let length = length as usize;
    if length < 12 {
        return Err(format!(
            "the header's length {length} is shorter than the header"
        ));
    }
    if length > bytes.len() {
        return Err(format!(
            "the header's length is {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    let body = &bytes[..length];
    let chunk = |at: usize, what: &str| -> std::result::Result<(&[u8], [u8; 4]), String> {
        let header = body
            .get(at..at.saturating_add(8))
            .ok_or_else(|| format!("the {what} chunk's header is past the end of the file"))?;
        let len = u32::from_le_bytes([header[0], header[1], header[2], header[3]]) as usize;
        let ty = [header[4], header[5], header[6], header[7]];
        let data = body
            .get(at + 8..(at + 8).saturating_add(len))
            .ok_or_else(|| {
                format!(
                    "the {what} chunk's length {len} reaches past the end of the file ({} bytes)",
                    body.len()
                )
            })?;
        Ok((data, ty))
    };
    let (json, ty) = chunk(12, "JSON")?;
    if &ty != b"JSON" {
        return Err(format!(
            "the first chunk is of type {:?}, not JSON",
            String::from_utf8_lossy(&ty)
        ));
    }
    // Right after the JSON chunk (whose length the spec pads to 4 bytes), as gltf 1.4 reads it.
    let next = 20 + json.len();
    if next + 8 > body.len() {
        return Ok((json, None));
    }
    let (bin, ty) = chunk(next, "second")?;
    // The spec: readers ignore chunks of unknown types (a binary chunk is always the second).
    Ok((json, (&ty == b"BIN\0").then_some(bin)))
}

/// `asset.version` must have major version 2 and `asset.minVersion`, when present, must not be
/// above 2.0 (glTF 2.0, section 3.2: a loader refuses a file whose minimum version it lacks).
fn check_version(value: &json::Value) -> Result<()> {
    let fault = |m: String| Fault::new(GltfErrorKind::Version, "asset", m);
    let version = value
        .get("asset")
        .and_then(|a| a.get("version"))
        .ok_or_else(|| fault("no asset.version (a glTF 2.0 file must declare \"2.0\")".into()))?;
    let version = version
        .as_str()
        .ok_or_else(|| fault(format!("asset.version is {version}, not a string")))?;
    match parse_version(version) {
        Some((2, _)) => {}
        Some(_) => {
            return Err(fault(format!(
                "glTF version {version} is not supported (vkrt reads glTF 2.x)"
            )))
        }
        None => {
            return Err(fault(format!(
                "asset.version \"{version}\" is not a version (<major>.<minor>)"
            )))
        }
    }
    if let Some(min) = value.get("asset").and_then(|a| a.get("minVersion")) {
        let text = min.as_str().unwrap_or_default();
        match parse_version(text) {
            Some((major, minor)) if (major, minor) <= (2, 0) => {}
            Some(_) => {
                return Err(fault(format!(
                    "asset.minVersion {text} is above 2.0, the glTF version vkrt reads"
                )))
            }
            None => {
                return Err(fault(format!(
                    "asset.minVersion {min} is not a version (<major>.<minor>)"
                )))
            }
        }
    }
    Ok(())
}

/// glTF's version pattern, `^[0-9]+\.[0-9]+$`.
fn parse_version(text: &str) -> Option<(u32, u32)> {
    let (major, minor) = text.split_once('.')?;
    let number = |s: &str| {
        (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse().ok())
            .flatten()
    };
    Some((number(major)?, number(minor)?))
}

fn check_extensions(root: &json::Root) -> Result<()> {
    for ext in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(Fault::new(
                GltfErrorKind::Extension,
                "extensionsRequired",
                format!(
                    "extension {ext} is required but not supported (vkrt supports {})",
                    SUPPORTED_EXTENSIONS.join(", ")
                ),
            ));
        }
    }
    for ext in &root.extensions_used {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            log::warn!("extension {ext} is used by the file but not supported; it is ignored");
        }
    }
    Ok(())
}

/// gltf-json's schema check indexes POSITION's accessor before checking that it exists (a
/// panic on a dangling index), so primitives' accessor indices are checked first.
fn check_primitive_accessors(root: &json::Root) -> Result<()> {
    let count = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let attributes = primitive.attributes.iter().map(|(semantic, index)| {
                let name = match semantic {
                    json::validation::Checked::Valid(s) => s.to_string(),
                    json::validation::Checked::Invalid => "an invalid attribute".to_string(),
                };
                (name, index.value())
            });
            let indices = primitive
                .indices
                .iter()
                .map(|i| ("indices".to_string(), i.value()));
            for (name, index) in attributes.chain(indices) {
                if index >= count {
                    return Err(Fault::new(
                        GltfErrorKind::Invalid,
                        format!("meshes[{m}].primitives[{p}]"),
                        format!(
                            "{name} refers to accessor {index}, but the file has {count} accessors"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// When the schema is checked: once as read, with accessors' data still to be decoded
/// (KHR_draco_mesh_compression's accessors have no buffer view until `draco.rs` gives them
/// one), and again once it is, with every rule.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    Compressed,
    Decoded,
}

/// The schema's checks (dangling indices, invalid enums, strides), less two that are ours: the
/// required extensions (checked above against our list, not the gltf crate's) and POSITION's
/// min/max, which we never read.
fn validate_schema(root: &json::Root, stage: Stage) -> Result<()> {
    let mut first: Option<(String, String)> = None;
    root.validate(root, json::Path::new, &mut |path, error| {
        if first.is_some() {
            return;
        }
        let path = path().to_string();
        let undecoded = stage == Stage::Compressed
            && path.starts_with("accessors[")
            && path.ends_with("].bufferView")
            && matches!(error, json::validation::Error::Missing);
        if undecoded
            || path.starts_with("extensionsRequired")
            || path.ends_with("[\"POSITION\"].min")
            || path.ends_with("[\"POSITION\"].max")
        {
            return;
        }
        first = Some((path, error.to_string()));
    });
    match first {
        Some((path, error)) => Err(Fault::new(
            GltfErrorKind::Parse,
            path,
            format!("{error} (the file breaks the glTF schema)"),
        )),
        None => Ok(()),
    }
}

fn load_inner(path: &Path, options: &LoadOptions) -> Result<Scene> {
    let bytes = std::fs::read(path)
        .map_err(|e| Fault::new(GltfErrorKind::Io, "", format!("cannot read: {e}")))?;
    let (mut root, blob) = parse(&bytes)?;
    drop(bytes);
    check_extensions(&root)?;
    check_primitive_accessors(&root)?;
    validate_schema(&root, Stage::Compressed)?;
    // Before any buffer or image is read: a variant the file lacks fails at once.
    let variant_names = variants::names(&root)?;
    let variant = match &options.variant {
        Some(name) => Some((variants::choose(&variant_names, name)?, variant_names.len())),
        None => None,
    };
    let folder = uris::ModelFolder {
        dir: path.parent().unwrap_or(Path::new("")),
        allow_outside: options.allow_outside_paths,
    };

    let mut buffers = buffers::load_buffers(&root, folder, blob)?;
    // Half the machine's memory, as for images: what a file's compressed views may claim.
    let decoded_budget = crate::process_memory::machine_total().map_or(16 << 30, |t| t / 2);
    let meshopt_bytes = meshopt::decompress(&mut root, &mut buffers, decoded_budget)?;
    draco::decompress(
        &mut root,
        &mut buffers,
        decoded_budget.saturating_sub(meshopt_bytes),
    )?;
    validate_schema(&root, Stage::Decoded)?;
    let (samplers, mut textures) = materials::load_textures(&root)?;
    let mut used = vec![false; root.images.len()];
    for t in &textures {
        if let Some(u) = used.get_mut(t.image as usize) {
            *u = true;
        }
    }
    let (images, canonical) = images::load_images(&root, &buffers, folder, &used)?;
    // Textures of images with the same source or bytes share the one decoded copy.
    for t in &mut textures {
        if let Some(&c) = canonical.get(t.image as usize) {
            t.image = c;
        }
    }
    let mut materials = materials::load_materials(&root)?;

    let pose = match options.time {
        Some(t) if !t.is_finite() => {
            return Err(Fault::new(
                GltfErrorKind::Invalid,
                "animations",
                format!("time {t} is not a finite number of seconds"),
            ))
        }
        Some(t) => {
            let reader = accessors::AccessorReader {
                root: &root,
                buffers: &buffers,
                object: "animations".into(),
            };
            animation::sample(&root, &reader, t)?
        }
        None => Vec::new(),
    };
    let mut placed = nodes::walk(&root, &pose)?;
    let deforms = posed::deforms(&root, &buffers, &pose, &mut placed)?;
    // The meshes that the scene places undeformed, in the file's order, each once; then each
    // deformed instance's own copy.
    let mut mesh_map: BTreeMap<usize, Option<u32>> = (placed.instances.iter().zip(&deforms))
        .filter(|(_, d)| d.is_none())
        .map(|(&(m, _, _), _)| (m, None))
        .collect();
    let mut meshes = Vec::new();
    let mut ctx = meshes::MeshContext {
        root: &root,
        buffers: &buffers,
        materials: &mut materials,
        default_material: None,
        variant,
    };
    for (&m, slot) in mesh_map.iter_mut() {
        let mesh = meshes::load_mesh(&mut ctx, m, None)?;
        if mesh.primitives.is_empty() {
            let name = root.meshes.get(m).and_then(|x| x.name.as_deref());
            log::warn!(
                "{}: no triangles; its nodes are not placed",
                error::object_name("mesh", m, name)
            );
        } else {
            *slot = Some(meshes.len() as u32);
            meshes.push(mesh);
        }
    }
    let mut instances = Vec::new();
    for (&(m, transform, _), deform) in placed.instances.iter().zip(&deforms) {
        let mesh = match deform {
            None => mesh_map.get(&m).copied().flatten(),
            Some(d) => {
                let mesh = meshes::load_mesh(&mut ctx, m, Some(d))?;
                (!mesh.primitives.is_empty()).then(|| {
                    meshes.push(mesh);
                    meshes.len() as u32 - 1
                })
            }
        };
        if let Some(mesh) = mesh {
            instances.push(Instance { mesh, transform });
        }
    }

    let mut scene = Scene {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        meshes,
        materials,
        instances,
        images,
        samplers,
        textures,
        lights: placed.lights,
        cameras: placed.cameras,
        camera: Camera::look_at(glam::Vec3::Z, glam::Vec3::ZERO, 45f32.to_radians()),
        environment: Environment::None,
        extensions_used: root.extensions_used.clone(),
        variants: variant_names,
        animations: (root.animations.iter().enumerate())
            .map(|(i, a)| a.name.clone().unwrap_or_else(|| format!("animation {i}")))
            .collect(),
        triangles_in: None,
    };
    scene.camera = choose_camera(&scene, options)?;
    scene
        .validate()
        .map_err(|e| Fault::new(GltfErrorKind::Invalid, "scene", e))?;
    Ok(scene)
}

fn choose_camera(scene: &Scene, options: &LoadOptions) -> Result<Camera> {
    let listing = || {
        if scene.cameras.is_empty() {
            "the file has no cameras".to_string()
        } else {
            let names: Vec<String> = scene
                .cameras
                .iter()
                .enumerate()
                .map(|(i, c)| format!("{i} '{}'", c.name))
                .collect();
            format!("the file's cameras are {}", names.join(", "))
        }
    };
    let found = match &options.camera {
        Some(CameraChoice::Index(i)) => Some(scene.cameras.get(*i).ok_or_else(|| {
            Fault::new(
                GltfErrorKind::Camera,
                format!("camera {i}"),
                format!("does not exist; {}", listing()),
            )
        })?),
        Some(CameraChoice::Name(n)) => {
            Some(scene.cameras.iter().find(|c| &c.name == n).ok_or_else(|| {
                Fault::new(
                    GltfErrorKind::Camera,
                    format!("camera '{n}'"),
                    format!("does not exist; {}", listing()),
                )
            })?)
        }
        None => scene.cameras.first(),
    };
    if let Some(c) = found {
        return Ok(c.camera.clone());
    }
    let (lo, hi) = scene
        .bounds()
        .unwrap_or((glam::Vec3::splat(-1.0), glam::Vec3::ONE));
    log::info!(
        "{}: the scene has no camera; framed its bounds {lo} .. {hi}",
        scene.name
    );
    Ok(Camera::frame_bounds(lo, hi, options.aspect))
}

#[cfg(test)]
mod tests {
    use super::split_glb;

    fn glb(length: u32, chunks: &[(&[u8], &[u8; 4])]) -> Vec<u8> {
        let mut out = b"glTF".to_vec();
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&length.to_le_bytes());
        for (data, ty) in chunks {
            out.extend_from_slice(&(data.len() as u32).to_le_bytes());
            out.extend_from_slice(*ty);
            out.extend_from_slice(data);
        }
        out
    }

    #[test]
    fn glb_containers_are_split_with_every_length_checked() {
        let ok = glb(36, &[(b"{}  ", b"JSON"), (b"abcd", b"BIN\0")]);
        assert_eq!(split_glb(&ok), Ok((&b"{}  "[..], Some(&b"abcd"[..]))));
        let json_only = glb(24, &[(b"{}  ", b"JSON")]);
        assert_eq!(split_glb(&json_only), Ok((&b"{}  "[..], None)));
        // An unknown second chunk is ignored, as the spec says.
        let other = glb(36, &[(b"{}  ", b"JSON"), (b"abcd", b"XTRA")]);
        assert_eq!(split_glb(&other), Ok((&b"{}  "[..], None)));
        let err = |b: &[u8]| split_glb(b).unwrap_err();
        // The fuzzer's finding: a total length under the header's 12 bytes.
        assert!(err(&glb(2, &[])).contains("shorter than the header"));
        assert!(err(&glb(1000, &[(b"{}  ", b"JSON")])).contains("the file has 24"));
        assert!(err(&glb(24, &[(b"{}  ", b"BIN\0")])).contains("not JSON"));
        let mut long_chunk = glb(24, &[(b"{}  ", b"JSON")]);
        long_chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(err(&long_chunk).contains("reaches past the end"));
        assert!(err(b"glTF\x02\0").contains("shorter than the 12-byte header"));
        let mut v1 = ok.clone();
        v1[4] = 1;
        assert!(err(&v1).contains("version 1"));
    }
}
