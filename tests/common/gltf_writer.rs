//! A small glTF writer for tests: build a file object by object (every accessor, view and node
//! is plain JSON the test can still break on purpose), then write it as a `.gltf` with an
//! embedded data-URI buffer, a `.gltf` with an external `.bin`, or a `.glb`. `export_scene`
//! writes a `vkrt::scene::Scene` of untextured materials, for round trips through the importer.
//!
//! Include it with `#[path = "common/gltf_writer.rs"] mod gltf_writer;`.
#![allow(dead_code)]

use std::path::Path;

use base64::Engine as _;
use glam::{Mat4, Vec2, Vec3, Vec4};
use serde_json::{json, Value};
use vkrt::scene::{AlphaMode, Projection, Scene};

pub const BYTE: u32 = 5120;
pub const UNSIGNED_BYTE: u32 = 5121;
pub const SHORT: u32 = 5122;
pub const UNSIGNED_SHORT: u32 = 5123;
pub const UNSIGNED_INT: u32 = 5125;
pub const FLOAT: u32 = 5126;

pub const TRIANGLES: u32 = 4;
pub const TRIANGLE_STRIP: u32 = 5;
pub const TRIANGLE_FAN: u32 = 6;
pub const LINES: u32 = 1;

pub struct GltfWriter {
    /// The document without `buffers` (added when written); edit it freely.
    pub root: Value,
    /// The one buffer's bytes.
    pub bin: Vec<u8>,
}

impl Default for GltfWriter {
    fn default() -> Self {
        Self::new()
    }
}

fn bytes_of<T: bytemuck::Pod>(data: &[T]) -> Vec<u8> {
    bytemuck::cast_slice(data).to_vec()
}

impl GltfWriter {
    pub fn new() -> Self {
        GltfWriter {
            root: json!({ "asset": { "version": "2.0", "generator": "vkrt tests" } }),
            bin: Vec::new(),
        }
    }

    /// Appends `value` to the top-level array `key` and returns its index.
    pub fn add(&mut self, key: &str, value: Value) -> usize {
        let arr = self.root[key].as_array_mut();
        match arr {
            Some(a) => {
                a.push(value);
                a.len() - 1
            }
            None => {
                self.root[key] = json!([value]);
                0
            }
        }
    }

    pub fn use_extension(&mut self, name: &str, required: bool) {
        self.add("extensionsUsed", json!(name));
        if required {
            self.add("extensionsRequired", json!(name));
        }
    }

    /// Appends bytes to the buffer (4-byte aligned) as a new buffer view.
    pub fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut v = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(s) = stride {
            v["byteStride"] = json!(s);
        }
        self.add("bufferViews", v)
    }

    pub fn accessor(
        &mut self,
        view: Option<usize>,
        byte_offset: usize,
        component: u32,
        ty: &str,
        count: usize,
        normalized: bool,
    ) -> usize {
        let mut a = json!({ "componentType": component, "type": ty, "count": count });
        if let Some(v) = view {
            a["bufferView"] = json!(v);
            a["byteOffset"] = json!(byte_offset);
        }
        if normalized {
            a["normalized"] = json!(true);
        }
        self.add("accessors", a)
    }

    /// A tightly packed accessor of `data` in its own view.
    pub fn data<T: bytemuck::Pod>(
        &mut self,
        data: &[T],
        component: u32,
        ty: &str,
        count: usize,
        normalized: bool,
    ) -> usize {
        let v = self.view(&bytes_of(data), None);
        self.accessor(Some(v), 0, component, ty, count, normalized)
    }

    /// Float VEC3 positions with the min/max the spec requires.
    pub fn positions(&mut self, p: &[Vec3]) -> usize {
        let a = self.data(p, FLOAT, "VEC3", p.len(), false);
        let lo = p.iter().fold(Vec3::splat(f32::INFINITY), |a, &b| a.min(b));
        let hi = p
            .iter()
            .fold(Vec3::splat(f32::NEG_INFINITY), |a, &b| a.max(b));
        self.root["accessors"][a]["min"] = json!(lo.to_array());
        self.root["accessors"][a]["max"] = json!(hi.to_array());
        a
    }

    pub fn vec2(&mut self, v: &[Vec2]) -> usize {
        self.data(v, FLOAT, "VEC2", v.len(), false)
    }
    pub fn vec3(&mut self, v: &[Vec3]) -> usize {
        self.data(v, FLOAT, "VEC3", v.len(), false)
    }
    pub fn vec4(&mut self, v: &[Vec4]) -> usize {
        self.data(v, FLOAT, "VEC4", v.len(), false)
    }
    pub fn indices_u8(&mut self, i: &[u8]) -> usize {
        self.data(i, UNSIGNED_BYTE, "SCALAR", i.len(), false)
    }
    pub fn indices_u16(&mut self, i: &[u16]) -> usize {
        self.data(i, UNSIGNED_SHORT, "SCALAR", i.len(), false)
    }
    pub fn indices_u32(&mut self, i: &[u32]) -> usize {
        self.data(i, UNSIGNED_INT, "SCALAR", i.len(), false)
    }

    /// The unit quad in z = 0 with its image's top row at y = 1: (POSITION, TEXCOORD_0,
    /// indices) accessors.
    pub fn uv_quad(&mut self) -> (usize, usize, usize) {
        let p = self.positions(&[Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]);
        let uv = self.vec2(&[
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::ZERO,
        ]);
        (p, uv, self.indices_u16(&[0, 1, 2, 0, 2, 3]))
    }

    pub fn mesh(&mut self, primitives: Vec<Value>) -> usize {
        self.add("meshes", json!({ "primitives": primitives }))
    }

    /// A one-primitive mesh of float positions and u32 indices (or none).
    pub fn simple_mesh(
        &mut self,
        p: &[Vec3],
        indices: Option<&[u32]>,
        material: Option<usize>,
    ) -> usize {
        let pos = self.positions(p);
        let mut prim = json!({ "attributes": { "POSITION": pos } });
        if let Some(i) = indices {
            prim["indices"] = json!(self.indices_u32(i));
        }
        if let Some(m) = material {
            prim["material"] = json!(m);
        }
        self.mesh(vec![prim])
    }

    pub fn node(&mut self, node: Value) -> usize {
        self.add("nodes", node)
    }

    /// Scene 0 with these root nodes, and `scene: 0`.
    pub fn scene(&mut self, roots: &[usize]) {
        self.add("scenes", json!({ "nodes": roots }));
        self.root["scene"] = json!(0);
    }

    /// The document with its one buffer (`uri` None: the GLB binary chunk).
    pub fn with_buffer(&self, uri: Option<String>) -> Value {
        let mut root = self.root.clone();
        if !self.bin.is_empty() {
            let mut b = json!({ "byteLength": self.bin.len() });
            if let Some(u) = uri {
                b["uri"] = json!(u);
            }
            root["buffers"] = json!([b]);
        }
        root
    }

    /// The document with the buffer embedded as a base64 data URI.
    pub fn embedded(&self) -> Value {
        self.with_buffer(Some(format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bin)
        )))
    }

    pub fn write_embedded(&self, path: &Path) {
        std::fs::write(path, serde_json::to_vec_pretty(&self.embedded()).unwrap()).unwrap();
    }

    /// A `.gltf` next to its buffer file `bin_name`; `uri` is what the document says (e.g. the
    /// percent-encoded name).
    pub fn write_with_bin(&self, path: &Path, bin_name: &str, uri: &str) {
        let root = self.with_buffer(Some(uri.to_string()));
        std::fs::write(path, serde_json::to_vec_pretty(&root).unwrap()).unwrap();
        std::fs::write(path.with_file_name(bin_name), &self.bin).unwrap();
    }

    pub fn glb_bytes(&self) -> Vec<u8> {
        glb(&self.with_buffer(None), &self.bin)
    }

    pub fn write_glb(&self, path: &Path) {
        std::fs::write(path, self.glb_bytes()).unwrap();
    }
}

/// A GLB container of `json` and, unless empty, the binary chunk `bin` (both padded to 4 bytes).
pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(json).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// A node's matrix as glTF writes it (column-major).
pub fn matrix(m: &Mat4) -> Value {
    json!(m.to_cols_array())
}

/// The scene as glTF: one glTF mesh per mesh, one node per instance (matrix), materials as
/// metallic-roughness with KHR_materials_specular (so `Material::diffuse` is specularFactor 0,
/// metallic 0, roughness 1) and emission as emissiveFactor scaled to at most 1
/// times KHR_materials_emissive_strength, and the scene's camera as a camera node. Textured
/// materials, punctual lights and environments are not written (panics on a textured material).
pub fn export_scene(scene: &Scene) -> GltfWriter {
    let mut w = GltfWriter::new();
    w.use_extension("KHR_materials_specular", false);
    w.use_extension("KHR_materials_emissive_strength", false);
    w.use_extension("KHR_materials_ior", false);
    for m in &scene.materials {
        assert!(
            m.texture_refs().next().is_none(),
            "export_scene writes untextured materials only ('{}' has textures)",
            m.name
        );
        let mut mat = json!({
            "name": m.name,
            "pbrMetallicRoughness": {
                "baseColorFactor": m.base_color.to_array(),
                "metallicFactor": m.metallic,
                "roughnessFactor": m.roughness,
            },
            "extensions": {
                "KHR_materials_specular": {
                    "specularFactor": m.specular,
                    "specularColorFactor": m.specular_color.to_array(),
                },
                "KHR_materials_ior": { "ior": m.ior },
            },
        });
        let peak = m.emission.max_element();
        if peak > 1.0 {
            mat["emissiveFactor"] = json!((m.emission / peak).to_array());
            mat["extensions"]["KHR_materials_emissive_strength"] =
                json!({ "emissiveStrength": peak });
        } else if peak > 0.0 {
            mat["emissiveFactor"] = json!(m.emission.to_array());
        }
        match m.alpha_mode {
            AlphaMode::Opaque => {}
            AlphaMode::Mask { cutoff } => {
                mat["alphaMode"] = json!("MASK");
                mat["alphaCutoff"] = json!(cutoff);
            }
            AlphaMode::Blend => mat["alphaMode"] = json!("BLEND"),
        }
        w.add("materials", mat);
    }
    for mesh in &scene.meshes {
        let mut prims = Vec::new();
        for p in &mesh.primitives {
            let mut attributes = json!({ "POSITION": w.positions(&p.positions) });
            if !p.normals.is_empty() {
                attributes["NORMAL"] = json!(w.vec3(&p.normals));
            }
            if !p.tangents.is_empty() {
                attributes["TANGENT"] = json!(w.vec4(&p.tangents));
            }
            if !p.uv0.is_empty() {
                attributes["TEXCOORD_0"] = json!(w.vec2(&p.uv0));
            }
            if !p.uv1.is_empty() {
                attributes["TEXCOORD_1"] = json!(w.vec2(&p.uv1));
            }
            let indices = w.indices_u32(&p.indices);
            prims.push(
                json!({ "attributes": attributes, "indices": indices, "material": p.material }),
            );
        }
        let m = w.mesh(prims);
        w.root["meshes"][m]["name"] = json!(mesh.name);
    }
    let mut roots = Vec::new();
    for inst in &scene.instances {
        roots.push(w.node(json!({ "mesh": inst.mesh, "matrix": matrix(&inst.transform) })));
    }
    let camera = match scene.camera.projection {
        Projection::Perspective { yfov, aspect_ratio } => {
            let mut p = json!({ "yfov": yfov, "znear": 0.001 });
            if let Some(a) = aspect_ratio {
                p["aspectRatio"] = json!(a);
            }
            json!({ "type": "perspective", "perspective": p })
        }
        Projection::Orthographic { ymag } => json!({
            "type": "orthographic",
            "orthographic": { "xmag": ymag, "ymag": ymag, "znear": 0.001, "zfar": 1000.0 }
        }),
    };
    let c = w.add("cameras", camera);
    w.root["cameras"][c]["name"] = json!(format!("{} camera", scene.name));
    roots.push(w.node(json!({ "camera": c, "matrix": matrix(&scene.camera.transform) })));
    w.scene(&roots);
    w
}

// ---------------------------------------------------------------------------------------------
// Textures, lights and cameras for textured test scenes.

/// glTF sampler filters and wrap modes (the WebGL enums the spec uses).
pub const NEAREST: u32 = 9728;
pub const LINEAR: u32 = 9729;
pub const LINEAR_MIPMAP_LINEAR: u32 = 9987;
pub const CLAMP_TO_EDGE: u32 = 33071;
pub const MIRRORED_REPEAT: u32 = 33648;
pub const REPEAT: u32 = 10497;

/// A PNG of `width` x `height` RGBA8 `pixels` (rows top to bottom), as a base64 data URI.
pub fn png_data_uri(width: u32, height: u32, pixels: &[u8]) -> String {
    let img = image::RgbaImage::from_raw(width, height, pixels.to_vec())
        .expect("pixels hold width x height RGBA8 texels");
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .expect("PNG encoding");
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png.into_inner())
    )
}

impl GltfWriter {
    /// An image embedded as a PNG data URI; returns its index.
    pub fn png_image(&mut self, width: u32, height: u32, pixels: &[u8]) -> usize {
        let uri = png_data_uri(width, height, pixels);
        self.add("images", json!({ "uri": uri }))
    }

    pub fn sampler(&mut self, mag: u32, min: u32, wrap_s: u32, wrap_t: u32) -> usize {
        self.add(
            "samplers",
            json!({ "magFilter": mag, "minFilter": min, "wrapS": wrap_s, "wrapT": wrap_t }),
        )
    }

    pub fn texture(&mut self, image: usize, sampler: usize) -> usize {
        self.add("textures", json!({ "source": image, "sampler": sampler }))
    }

    /// A quad of corners `p[0..4]` (counter-clockwise seen from the front) with one normal, as
    /// two triangles, TEXCOORD_0 `uv0` and optionally TEXCOORD_1 `uv1` at the corners.
    pub fn quad_mesh(
        &mut self,
        p: [Vec3; 4],
        normal: Vec3,
        uv0: [Vec2; 4],
        uv1: Option<[Vec2; 4]>,
        material: usize,
    ) -> usize {
        let mut attributes = json!({
            "POSITION": self.positions(&p),
            "NORMAL": self.vec3(&[normal; 4]),
            "TEXCOORD_0": self.vec2(&uv0),
        });
        if let Some(uv1) = uv1 {
            attributes["TEXCOORD_1"] = json!(self.vec2(&uv1));
        }
        let indices = self.indices_u32(&[0, 1, 2, 0, 2, 3]);
        self.mesh(vec![
            json!({ "attributes": attributes, "indices": indices, "material": material }),
        ])
    }

    /// A KHR_lights_punctual directional light on a new node turned by `rotation` (it shines
    /// along the node's -Z); returns the node. Declares the extension.
    pub fn directional_light(
        &mut self,
        color: Vec3,
        intensity: f32,
        rotation: glam::Quat,
    ) -> usize {
        let lights = &mut self.root["extensions"]["KHR_lights_punctual"]["lights"];
        if !lights.is_array() {
            *lights = json!([]);
        }
        let list = lights.as_array_mut().expect("an array");
        list.push(
            json!({ "type": "directional", "color": color.to_array(), "intensity": intensity }),
        );
        let light = list.len() - 1;
        if light == 0 {
            self.use_extension("KHR_lights_punctual", false);
        }
        self.node(json!({
            "rotation": rotation.to_array(),
            "extensions": { "KHR_lights_punctual": { "light": light } },
        }))
    }

    /// An orthographic camera on a new node at `transform`; returns the node.
    pub fn orthographic_camera(&mut self, xmag: f32, ymag: f32, transform: &Mat4) -> usize {
        let c = self.add(
            "cameras",
            json!({
                "type": "orthographic",
                "orthographic": { "xmag": xmag, "ymag": ymag, "znear": 0.01, "zfar": 100.0 },
            }),
        );
        self.node(json!({ "camera": c, "matrix": matrix(transform) }))
    }
}
