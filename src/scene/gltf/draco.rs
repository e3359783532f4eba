//! KHR_draco_mesh_compression: a primitive whose indices and attributes are one Draco stream,
//! decoded once at load (crate `draco-core`) into a buffer of its own, so that the primitive's
//! accessors then read it as they read any view.
//!
//! The extension names a buffer view holding the stream and maps attribute semantics to the
//! stream's attribute unique ids. Its primitive's accessors describe the decoded data (count,
//! type, component type) and have no view of their own, or one into an uncompressed fallback;
//! the extension says a loader that decodes must ignore that view. After [`decompress`] every
//! such accessor points at its decoded elements, tightly packed, and the primitive is a
//! triangle list: Draco stores triangles, whatever the mode said.
//!
//! Decoded data must match its accessor exactly (element count, component type and count), and
//! an accessor can be filled by one stream only: a mismatch is the file's error, named, rather
//! than data reinterpreted. Morph targets are not part of the stream and are read as usual;
//! they line up only if the encoder kept the vertex order, which the file cannot tell us.

use std::collections::HashMap;

use draco_core::{DecodeLimits, DecoderBuffer, Mesh, MeshDecoder, PointIndex};
use gltf::json;
use gltf::json::accessor::{ComponentType, GenericComponentType};
use gltf::json::mesh::Mode;
use gltf::json::validation::{Checked, USize64};
use gltf::json::Value;

use super::error::{Fault, GltfErrorKind, Result};

pub(crate) const NAME: &str = "KHR_draco_mesh_compression";

/// One primitive's extension: the stream's view, and (semantic name, unique id) pairs.
struct Compressed {
    view: usize,
    attributes: Vec<(String, u32)>,
}

fn parse(ext: &Value) -> std::result::Result<Compressed, String> {
    let view = ext
        .get("bufferView")
        .and_then(Value::as_u64)
        .ok_or("has no bufferView (a non-negative integer)")?;
    let map = ext
        .get("attributes")
        .and_then(Value::as_object)
        .ok_or("has no attributes object")?;
    let mut attributes = Vec::with_capacity(map.len());
    for (semantic, id) in map {
        let id = id
            .as_u64()
            .and_then(|i| u32::try_from(i).ok())
            .ok_or_else(|| format!("attribute {semantic}'s id {id} is not an unsigned integer"))?;
        attributes.push((semantic.clone(), id));
    }
    Ok(Compressed {
        view: usize::try_from(view).map_err(|_| format!("bufferView {view} is too large"))?,
        attributes,
    })
}

/// The bytes of buffer view `v`, checked against its buffer.
fn view_bytes<'a>(
    root: &json::Root,
    buffers: &'a [Vec<u8>],
    v: usize,
) -> std::result::Result<&'a [u8], String> {
    let view = root
        .buffer_views
        .get(v)
        .ok_or_else(|| format!("bufferView {v} does not exist"))?;
    let b = view.buffer.value();
    let data = buffers
        .get(b)
        .ok_or_else(|| format!("bufferView {v} reads buffer {b}, which does not exist"))?;
    let start = view.byte_offset.map_or(0, |o| o.0);
    let end = start.saturating_add(view.byte_length.0);
    usize::try_from(start)
        .ok()
        .zip(usize::try_from(end).ok())
        .and_then(|(s, e)| data.get(s..e))
        .ok_or_else(|| {
            format!(
                "bufferView {v} reads bytes {start}..{end} of buffer {b}, which has {}",
                data.len()
            )
        })
}

fn decode(stream: &[u8], max_bytes: u64) -> std::result::Result<Mesh, String> {
    // The crate refuses reservations the stream cannot back on its own; the ceiling on what an
    // honest stream may decode to is ours: what is left of the file's budget.
    let limits = DecodeLimits::default().with_max_decoded_bytes(max_bytes);
    let mut buffer = DecoderBuffer::new(stream).with_limits(limits);
    let mut mesh = Mesh::new();
    MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| format!("the Draco stream does not decode: {e}"))?;
    Ok(mesh)
}

fn component_type(acc: &json::Accessor) -> Option<ComponentType> {
    match acc.component_type {
        Checked::Valid(GenericComponentType(c)) => Some(c),
        Checked::Invalid => None,
    }
}

fn draco_type(c: ComponentType) -> draco_core::DataType {
    use draco_core::DataType as D;
    match c {
        ComponentType::I8 => D::Int8,
        ComponentType::U8 => D::Uint8,
        ComponentType::I16 => D::Int16,
        ComponentType::U16 => D::Uint16,
        ComponentType::U32 => D::Uint32,
        ComponentType::F32 => D::Float32,
    }
}

/// What a stream fills: the indices accessor, or an attribute's (its Draco id).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Source {
    Indices,
    Attribute(u32),
}

/// The accessors a primitive's stream fills, from the JSON alone (before anything is decoded).
fn targets(
    prim: &json::mesh::Primitive,
    c: &Compressed,
) -> std::result::Result<Vec<(usize, Source, String)>, String> {
    let indices = prim
        .indices
        .ok_or("the primitive has no indices accessor for the stream's triangles")?;
    let mut out = vec![(indices.value(), Source::Indices, "indices".to_string())];
    for (semantic, id) in &c.attributes {
        let i = (prim.attributes.iter())
            .find(|(s, _)| matches!(s, Checked::Valid(s) if s.to_string() == *semantic))
            .map(|(_, a)| a.value())
            .ok_or_else(|| {
                format!("{semantic} is compressed, but the primitive has no {semantic} attribute")
            })?;
        out.push((i, Source::Attribute(*id), semantic.clone()));
    }
    Ok(out)
}

/// One accessor's share of the decoded buffer: its element size and count, checked against
/// the decoded mesh.
fn element_size(
    root: &json::Root,
    mesh: &Mesh,
    (i, source, name): &(usize, Source, String),
) -> std::result::Result<(usize, usize), String> {
    let acc = (root.accessors.get(*i)).ok_or_else(|| format!("accessor {i} does not exist"))?;
    if acc.sparse.is_some() {
        return Err(format!(
            "accessor {i} is sparse, but its data is Draco-compressed"
        ));
    }
    let c = component_type(acc)
        .ok_or_else(|| format!("{name}: the accessor's component type is invalid"))?;
    let (decoded, what, size) = match *source {
        Source::Indices => {
            if !matches!(
                c,
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            ) {
                return Err(format!(
                    "indices of component type {c:?} are not an unsigned type"
                ));
            }
            (mesh.num_faces().saturating_mul(3), "indices", c.size())
        }
        Source::Attribute(id) => {
            let att = (mesh.attribute_by_unique_id(id))
                .ok_or_else(|| format!("{name}: the Draco stream has no attribute with id {id}"))?;
            let components = match acc.type_ {
                Checked::Valid(t) => t.multiplicity(),
                Checked::Invalid => return Err(format!("{name}: the accessor's type is invalid")),
            };
            if att.data_type() != draco_type(c) || usize::from(att.num_components()) != components {
                return Err(format!(
                    "{name}: Draco attribute {id} decodes to {} x {:?}, the accessor is {components} x {c:?}",
                    att.num_components(),
                    att.data_type()
                ));
            }
            (mesh.num_points(), "points", components * c.size())
        }
    };
    if acc.count.0 != decoded as u64 {
        return Err(format!(
            "accessor {i} has count {}, but the Draco stream decodes {decoded} {what}",
            acc.count.0
        ));
    }
    Ok((size, decoded))
}

/// Appends the decoded triangles as `size`-byte indices, little-endian.
fn write_indices(mesh: &Mesh, size: usize, out: &mut Vec<u8>) -> std::result::Result<(), String> {
    let max = (1u64 << (8 * size)) - 1;
    for &PointIndex(p) in mesh.faces().as_flattened() {
        if u64::from(p) > max {
            return Err(format!(
                "index {p} does not fit the accessor's {size} bytes"
            ));
        }
        out.extend_from_slice(&p.to_le_bytes()[..size]);
    }
    Ok(())
}

/// Appends attribute `id`'s value for every point, each `element` bytes.
fn write_attribute(
    mesh: &Mesh,
    id: u32,
    element: usize,
    out: &mut Vec<u8>,
) -> std::result::Result<(), String> {
    let Some(att) = mesh.attribute_by_unique_id(id) else {
        return Err(format!("the Draco stream has no attribute with id {id}"));
    };
    let stride = usize::try_from(att.byte_stride()).unwrap_or(0);
    let data = att.buffer().data();
    for p in 0..mesh.num_points() {
        let value = att.mapped_index(PointIndex(p as u32)).0 as usize;
        let bytes = (value.checked_mul(stride)).and_then(|s| data.get(s..s.checked_add(element)?));
        out.extend_from_slice(
            bytes.ok_or_else(|| format!("Draco attribute {id} has no value for point {p}"))?,
        );
    }
    Ok(())
}

/// Decodes every compressed primitive and points its accessors at the decoded data, in a
/// buffer of their own (appended to `buffers`). `budget` caps the decoded bytes of the whole
/// file: a stream's counts are its claim, and Draco's entropy coding lets a tiny stream claim
/// a huge mesh, so what the accessors will take is summed from the counts and checked before
/// it is allocated. Returns the bytes decoded.
///
/// Primitives may share a stream and its accessors (glTF-Transform writes identical geometry
/// so): a primitive whose accessors the same view has already filled the same way is not
/// decoded again. Any other accessor claimed twice is an error.
pub(crate) fn decompress(
    root: &mut json::Root,
    buffers: &mut Vec<Vec<u8>>,
    budget: u64,
) -> Result<u64> {
    let mut total = 0u64;
    // Which view and source filled each accessor, and for which primitive.
    let mut filled: HashMap<usize, (usize, Source, usize, usize)> = HashMap::new();
    for m in 0..root.meshes.len() {
        for p in 0..root.meshes[m].primitives.len() {
            let prim = &root.meshes[m].primitives[p];
            let object = format!("meshes[{m}].primitives[{p}]");
            let fail = |m: String| {
                Fault::new(
                    GltfErrorKind::Accessor,
                    object.clone(),
                    format!("{NAME}: {m}"),
                )
            };
            let ext = prim.extensions.as_ref().and_then(|e| e.others.get(NAME));
            let Some(ext) = ext else { continue };
            let c = parse(ext).map_err(fail)?;
            match prim.mode {
                Checked::Valid(Mode::Triangles | Mode::TriangleStrip) => {}
                _ => return Err(fail("the mode is not TRIANGLES or TRIANGLE_STRIP".into())),
            }
            let targets = targets(prim, &c).map_err(fail)?;
            let same = |&(a, source, _): &(usize, Source, String)| {
                filled
                    .get(&a)
                    .is_some_and(|&(v, s, _, _)| v == c.view && s == source)
            };
            if targets.iter().all(same) {
                root.meshes[m].primitives[p].mode = Checked::Valid(Mode::Triangles);
                continue;
            }
            if let Some((a, (_, _, m0, p0))) =
                (targets.iter()).find_map(|t| filled.get(&t.0).map(|f| (t.0, *f)))
            {
                return Err(fail(format!(
                    "accessor {a} is also filled by meshes[{m0}].primitives[{p0}]'s stream"
                )));
            }
            let stream = view_bytes(root, buffers, c.view).map_err(fail)?;
            let mesh = decode(stream, budget.saturating_sub(total)).map_err(fail)?;
            let mut sizes = Vec::with_capacity(targets.len());
            let mut need = 0u64;
            for t in &targets {
                let (size, count) = element_size(root, &mesh, t).map_err(fail)?;
                // Each part starts 4-byte aligned, as the accessors' components require.
                need = need
                    .next_multiple_of(4)
                    .saturating_add((size as u64).saturating_mul(count as u64));
                sizes.push(size);
            }
            total = total.saturating_add(need);
            if total > budget {
                return Err(fail(format!(
                    "the file's compressed meshes decode to {total} bytes, more than half this machine's memory ({budget})"
                )));
            }
            let mut bytes = Vec::with_capacity(need as usize);
            let mut views = Vec::with_capacity(targets.len());
            for (&(a, source, ref name), &size) in targets.iter().zip(&sizes) {
                if filled.insert(a, (c.view, source, m, p)).is_some() {
                    return Err(fail(format!(
                        "accessor {a} is filled twice by this primitive's stream"
                    )));
                }
                bytes.resize(bytes.len().next_multiple_of(4), 0);
                let offset = bytes.len();
                match source {
                    Source::Indices => write_indices(&mesh, size, &mut bytes),
                    Source::Attribute(id) => write_attribute(&mesh, id, size, &mut bytes),
                }
                .map_err(|e| fail(format!("{name}: {e}")))?;
                views.push((a, offset, bytes.len() - offset));
            }
            let b = super::buffers::push_decoded(root, buffers, bytes);
            for (accessor, offset, length) in views {
                root.buffer_views.push(json::buffer::View {
                    buffer: json::Index::new(b),
                    byte_length: USize64(length as u64),
                    byte_offset: Some(USize64(offset as u64)),
                    byte_stride: None,
                    name: None,
                    target: None,
                    extensions: None,
                    extras: Default::default(),
                });
                let acc = &mut root.accessors[accessor];
                acc.buffer_view = Some(json::Index::new(root.buffer_views.len() as u32 - 1));
                acc.byte_offset = None;
            }
            root.meshes[m].primitives[p].mode = Checked::Valid(Mode::Triangles);
        }
    }
    Ok(total)
}
