//! What every generated scene shares: the binary buffer's layout (buffer views and accessors
//! laid out before a byte is written, so the JSON can precede the data), the GLB container
//! written as a stream, and the camera and light that frame a scene.
//!
//! Data flow: a generator sizes its arrays, asks [`Layout`] for a view and an accessor per array,
//! builds the JSON around them, then [`write_glb`] writes the header, the JSON chunk and, through
//! the generator's closure, the binary chunk straight to the file. [`Counted`] checks that the
//! closure wrote exactly the bytes the layout promised.

use anyhow::{bail, Context, Result};
use serde_json::{json, Value};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use crate::vec3::{cross, normalize, sub, V3};

/// glTF component types (the spec's `componentType` values).
pub const FLOAT: u32 = 5126;
pub const UNSIGNED_INT: u32 = 5125;
/// bufferView targets.
pub const ARRAY_BUFFER: u32 = 34962;
pub const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// The buffer views and accessors of one buffer, in the order their bytes are written.
#[derive(Debug, Default)]
pub struct Layout {
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
    /// Bytes laid out so far: the buffer's `byteLength` once every view is in.
    pub len: u64,
}

impl Layout {
    /// A view of `byte_length` bytes after the previous one. Every array here has 4-byte elements,
    /// so views stay 4-byte aligned without padding.
    pub fn view(&mut self, byte_length: u64, target: u32) -> usize {
        assert_eq!(byte_length % 4, 0, "views hold 4-byte elements");
        self.views.push(json!({
            "buffer": 0,
            "byteOffset": self.len,
            "byteLength": byte_length,
            "target": target,
        }));
        self.len += byte_length;
        self.views.len() - 1
    }

    /// An accessor over a whole view; `min`/`max` only where the spec asks (POSITION).
    pub fn accessor(
        &mut self,
        view: usize,
        component_type: u32,
        count: u64,
        kind: &str,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> usize {
        let mut a = json!({
            "bufferView": view,
            "componentType": component_type,
            "count": count,
            "type": kind,
        });
        if let Some((min, max)) = bounds {
            a["min"] = json!(min.map(f32_json));
            a["max"] = json!(max.map(f32_json));
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// A view holding `count` elements of `components` f32s (or u32s) each, and its accessor.
    pub fn array(
        &mut self,
        count: u64,
        kind: &str,
        component_type: u32,
        target: u32,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> usize {
        let components = match kind {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => panic!("unsupported accessor type {kind}"),
        };
        let view = self.view(count * components * 4, target);
        self.accessor(view, component_type, count, kind, bounds)
    }
}

/// An f32 as JSON with its shortest decimal form (serde_json widens f32 to f64 and would print
/// 0.1f32 as 0.10000000149011612).
pub fn f32_json(x: f32) -> Value {
    let shortest: f64 = format!("{x}").parse().expect("an f32 prints as a number");
    json!(shortest)
}

/// `x` rounded to `digits` decimals, for node transforms that need no more.
pub fn round(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

/// A writer that counts the bytes through it.
pub struct Counted<W> {
    pub inner: W,
    pub written: u64,
}

impl<W: Write> Write for Counted<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.written += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// Little-endian writes of the element types the scenes use.
pub trait WriteLe: Write {
    fn f32s(&mut self, v: &[f32]) -> io::Result<()> {
        for x in v {
            self.write_all(&x.to_le_bytes())?;
        }
        Ok(())
    }
    fn u32s(&mut self, v: &[u32]) -> io::Result<()> {
        for x in v {
            self.write_all(&x.to_le_bytes())?;
        }
        Ok(())
    }
}
impl<W: Write + ?Sized> WriteLe for W {}

const GLB_MAGIC: u32 = 0x4654_6C67; // "glTF"
const CHUNK_JSON: u32 = 0x4E4F_534A; // "JSON"
const CHUNK_BIN: u32 = 0x004E_4942; // "BIN\0"

/// Writes `doc` and a binary chunk of `bin_len` bytes, produced by `write_bin` straight into the
/// file, as one GLB. Fails if `write_bin` writes another number of bytes or the file would pass
/// GLB's 4 GiB limit. Returns the file's size.
pub fn write_glb(
    path: &Path,
    doc: &Value,
    bin_len: u64,
    write_bin: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<u64> {
    let mut json = serde_json::to_vec(doc)?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let bin_padded = bin_len.next_multiple_of(4);
    let total = 12 + 8 + json.len() as u64 + 8 + bin_padded;
    if total > u32::MAX as u64 {
        bail!("{total} bytes: more than a GLB can hold (4 GiB); ask for fewer");
    }
    let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut out = BufWriter::with_capacity(1 << 20, file);
    for word in [GLB_MAGIC, 2, total as u32, json.len() as u32, CHUNK_JSON] {
        out.write_all(&word.to_le_bytes())?;
    }
    out.write_all(&json)?;
    for word in [bin_padded as u32, CHUNK_BIN] {
        out.write_all(&word.to_le_bytes())?;
    }
    let mut counted = Counted {
        inner: &mut out,
        written: 0,
    };
    write_bin(&mut counted).with_context(|| format!("writing {}", path.display()))?;
    if counted.written != bin_len {
        bail!(
            "internal error: the binary chunk has {} bytes, the layout {bin_len}",
            counted.written
        );
    }
    out.write_all(&vec![0u8; (bin_padded - bin_len) as usize])?;
    out.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(total)
}

/// The GLB's JSON document and the byte range of its binary chunk, checked for consistency
/// (for tests and for reading back what was written).
#[cfg(test)]
pub fn read_glb(bytes: &[u8]) -> Result<(Value, std::ops::Range<usize>)> {
    let word = |at: usize| -> Result<u32> {
        let b = bytes.get(at..at + 4).context("GLB truncated")?;
        Ok(u32::from_le_bytes(b.try_into().unwrap()))
    };
    if word(0)? != GLB_MAGIC || word(4)? != 2 {
        bail!("not a GLB version 2");
    }
    if word(8)? as usize != bytes.len() {
        bail!("header length {} != file length {}", word(8)?, bytes.len());
    }
    let json_len = word(12)? as usize;
    if word(16)? != CHUNK_JSON || !json_len.is_multiple_of(4) {
        bail!("bad JSON chunk");
    }
    let doc = serde_json::from_slice(&bytes[20..20 + json_len])?;
    let bin_at = 20 + json_len;
    let bin_len = word(bin_at)? as usize;
    if word(bin_at + 4)? != CHUNK_BIN || !bin_len.is_multiple_of(4) {
        bail!("bad BIN chunk");
    }
    if bin_at + 8 + bin_len != bytes.len() {
        bail!("BIN chunk length {bin_len} does not end the file");
    }
    Ok((doc, bin_at + 8..bin_at + 8 + bin_len))
}

/// The column-major node matrix of an object at `eye` whose local -Z looks at `target`, +Y up
/// (a glTF camera's or directional light's orientation).
pub fn look_at(eye: V3, target: V3) -> [f64; 16] {
    let back = normalize(sub(eye, target));
    let right = normalize(cross([0.0, 1.0, 0.0], back));
    let up = cross(back, right);
    [
        right[0], right[1], right[2], 0.0, //
        up[0], up[1], up[2], 0.0, //
        back[0], back[1], back[2], 0.0, //
        eye[0], eye[1], eye[2], 1.0,
    ]
}

/// Vertical field of view of the generated cameras, radians.
pub const YFOV: f64 = 0.7;

/// The camera and light of every generated scene: a perspective camera above the scene at an
/// angle, far enough to see a sphere of `radius` about `center` whole, and a directional light
/// (KHR_lights_punctual, so vkrt adds no default environment) from another side. Adds the
/// cameras, the light extension and two nodes to `doc` and returns the nodes' indices.
pub fn add_camera_and_light(doc: &mut Value, center: V3, radius: f64) -> [usize; 2] {
    let distance = radius / (YFOV / 2.0).sin() * 1.02;
    let (elevation, azimuth) = (40f64.to_radians(), 25f64.to_radians());
    let eye = [
        center[0] + distance * elevation.cos() * azimuth.sin(),
        center[1] + distance * elevation.sin(),
        center[2] + distance * elevation.cos() * azimuth.cos(),
    ];
    let (sun_elevation, sun_azimuth) = (55f64.to_radians(), -60f64.to_radians());
    let sun = [
        center[0] + sun_elevation.cos() * sun_azimuth.sin(),
        center[1] + sun_elevation.sin(),
        center[2] + sun_elevation.cos() * sun_azimuth.cos(),
    ];
    let nodes = doc["nodes"].as_array_mut().expect("nodes first");
    nodes.push(json!({"name": "camera", "camera": 0, "matrix": look_at(eye, center)}));
    nodes.push(json!({
        "name": "sun",
        "matrix": look_at(sun, center),
        "extensions": {"KHR_lights_punctual": {"light": 0}},
    }));
    let n = nodes.len();
    doc["cameras"] = json!([{
        "name": "camera",
        "type": "perspective",
        "perspective": {"yfov": YFOV, "znear": round(distance * 1e-3, 6)},
    }]);
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{
        "name": "sun",
        "type": "directional",
        "color": [1.0, 0.98, 0.95],
        "intensity": 3.0,
    }]}});
    [n - 2, n - 1]
}

/// The skeleton of a document: asset, one scene listing `scene_nodes` (filled in later), and
/// empty nodes.
pub fn document(generator: &str) -> Value {
    json!({
        "asset": {"version": "2.0", "generator": format!("vkrt scene-gen {generator}")},
        "scene": 0,
        "scenes": [{"nodes": []}],
        "nodes": [],
    })
}

/// Lists every node of `doc` as a root of its scene (the generated scenes are flat).
pub fn all_nodes_in_scene(doc: &mut Value) {
    let n = doc["nodes"].as_array().map_or(0, |a| a.len());
    doc["scenes"][0]["nodes"] = json!((0..n).collect::<Vec<_>>());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_points_minus_z_at_the_target() {
        let m = look_at([3.0, 4.0, 5.0], [1.0, 1.0, 1.0]);
        let forward = [-m[8], -m[9], -m[10]];
        let want = normalize([-2.0, -3.0, -4.0]);
        for i in 0..3 {
            assert!((forward[i] - want[i]).abs() < 1e-12);
        }
        // Right-handed and orthonormal: right x up = back.
        let c = cross([m[0], m[1], m[2]], [m[4], m[5], m[6]]);
        for i in 0..3 {
            assert!((c[i] - m[8 + i]).abs() < 1e-12);
        }
        assert!(m[1].abs() < 1e-12, "no roll: right stays horizontal");
    }

    #[test]
    fn f32_json_is_shortest() {
        assert_eq!(serde_json::to_string(&f32_json(0.1)).unwrap(), "0.1");
        assert_eq!(serde_json::to_string(&f32_json(-2.5)).unwrap(), "-2.5");
    }
}
