//! Accessors, by the spec's rules: buffer views with byteOffset/byteStride, integer components
//! (normalized or not, KHR_mesh_quantization), sparse substitution. Every read is checked
//! against the view and the buffer first, so malformed files give errors, never panics.

use glam::Vec4;
use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;

use super::error::{Fault, GltfErrorKind, Result};

/// Accessors without a buffer view are zeros (plus sparse values): their count is not bounded by
/// any data, so it is bounded here instead of allocating whatever the file asks for.
const MAX_UNBACKED_ELEMENTS: u64 = 1 << 24;

/// One accessor's elements, tightly packed, sparse values already substituted.
struct Packed {
    component: ComponentType,
    components: usize,
    normalized: bool,
    bytes: Vec<u8>,
}

impl Packed {
    fn count(&self) -> usize {
        self.bytes.len() / (self.component.size() * self.components).max(1)
    }
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

/// Reads accessors for one object ("mesh 3 primitive 0"), naming it in every error.
pub(crate) struct AccessorReader<'a> {
    pub root: &'a json::Root,
    pub buffers: &'a [Vec<u8>],
    pub object: String,
}

impl AccessorReader<'_> {
    fn fail(&self, message: String) -> Fault {
        Fault::new(GltfErrorKind::Accessor, self.object.clone(), message)
    }

    /// The bytes of buffer view `v`, checked against its buffer.
    fn view(&self, v: usize, who: &str) -> Result<(&[u8], Option<usize>)> {
        let view = self
            .root
            .buffer_views
            .get(v)
            .ok_or_else(|| self.fail(format!("{who}: buffer view {v} does not exist")))?;
        let b = view.buffer.value();
        let buffer = self
            .buffers
            .get(b)
            .ok_or_else(|| self.fail(format!("{who}: buffer {b} does not exist")))?;
        let start = view.byte_offset.map_or(0, |o| o.0);
        let end = start.saturating_add(view.byte_length.0);
        if end > buffer.len() as u64 {
            return Err(self.fail(format!(
                "{who} reads past the end of buffer {b}: buffer view {v} spans bytes {start}..{end}, the buffer has {}",
                buffer.len()
            )));
        }
        // In range: end <= buffer.len(), so both fit in usize.
        let bytes = buffer
            .get(start as usize..end as usize)
            .ok_or_else(|| self.fail(format!("{who}: buffer view {v} is out of range")))?;
        Ok((bytes, view.byte_stride.map(|s| s.0)))
    }

    /// `count` elements of `elem` bytes from view `v` at `offset`, `stride` apart, packed.
    fn gather(
        &self,
        who: &str,
        v: usize,
        offset: u64,
        count: u64,
        elem: usize,
        stride: Option<usize>,
    ) -> Result<Vec<u8>> {
        let (bytes, view_stride) = self.view(v, who)?;
        let stride = stride.or(view_stride).unwrap_or(elem);
        if stride < elem {
            return Err(self.fail(format!(
                "{who}: byteStride {stride} of buffer view {v} is smaller than an element ({elem} bytes)"
            )));
        }
        let end = if count == 0 {
            offset
        } else {
            (count - 1)
                .checked_mul(stride as u64)
                .and_then(|x| x.checked_add(offset))
                .and_then(|x| x.checked_add(elem as u64))
                .unwrap_or(u64::MAX)
        };
        if end > bytes.len() as u64 {
            return Err(self.fail(format!(
                "{who} reads past the end of buffer view {v}: it needs bytes {offset}..{end}, the view has {}",
                bytes.len()
            )));
        }
        let (offset, count) = (offset as usize, count as usize);
        let mut out = Vec::with_capacity(count * elem);
        if stride == elem {
            out.extend_from_slice(&bytes[offset..offset + count * elem]);
        } else {
            for i in 0..count {
                let s = offset + i * stride;
                out.extend_from_slice(&bytes[s..s + elem]);
            }
        }
        Ok(out)
    }

    fn packed(&self, a: usize, semantic: &str) -> Result<Packed> {
        self.packed_of(a, semantic, false)
    }

    /// `matrices`: MAT4 accessors are read too (skins' inverseBindMatrices), float only, whose
    /// columns are 16 bytes with no padding.
    fn packed_of(&self, a: usize, semantic: &str, matrices: bool) -> Result<Packed> {
        let who = format!("accessor {a} ({semantic})");
        let acc = self
            .root
            .accessors
            .get(a)
            .ok_or_else(|| self.fail(format!("{who} does not exist")))?;
        let (Checked::Valid(component), Checked::Valid(ty)) = (&acc.component_type, &acc.type_)
        else {
            return Err(self.fail(format!("{who} has an invalid componentType or type")));
        };
        let component = component.0;
        let float_mat4 = *ty == Type::Mat4 && component == ComponentType::F32;
        if matrices && !float_mat4 {
            return Err(self.fail(format!(
                "{who} is a {} of {}; matrices are MAT4 of floats",
                type_name(*ty),
                component_name(component)
            )));
        }
        if !matrices && matches!(ty, Type::Mat2 | Type::Mat3 | Type::Mat4) {
            return Err(self.fail(format!(
                "{who} is a {}; vertex attributes and indices are scalars or vectors",
                type_name(*ty)
            )));
        }
        let components = ty.multiplicity();
        let elem = component.size() * components;
        let count = acc.count.0;
        let mut bytes = match acc.buffer_view {
            Some(v) => self.gather(
                &who,
                v.value(),
                acc.byte_offset.map_or(0, |o| o.0),
                count,
                elem,
                None,
            )?,
            None => {
                if count > MAX_UNBACKED_ELEMENTS {
                    return Err(self.fail(format!(
                        "{who} has no buffer view and a count of {count} (at most {MAX_UNBACKED_ELEMENTS})"
                    )));
                }
                vec![0; count as usize * elem]
            }
        };
        if let Some(sparse) = &acc.sparse {
            let n = sparse.count.0;
            let Checked::Valid(index_type) = &sparse.indices.component_type else {
                return Err(self.fail(format!("{who}: sparse indices have an invalid type")));
            };
            let index_type = index_type.0;
            let isize = index_type.size();
            let sparse_who = format!("{who} sparse indices");
            let indices = self.gather(
                &sparse_who,
                sparse.indices.buffer_view.value(),
                sparse.indices.byte_offset.0,
                n,
                isize,
                Some(isize),
            )?;
            let values_who = format!("{who} sparse values");
            let values = self.gather(
                &values_who,
                sparse.values.buffer_view.value(),
                sparse.values.byte_offset.0,
                n,
                elem,
                Some(elem),
            )?;
            for (k, value) in values.chunks_exact(elem).enumerate() {
                let i = read_index(index_type, &indices[k * isize..(k + 1) * isize]) as u64;
                if i >= count {
                    return Err(self.fail(format!(
                        "{who}: sparse index {i} out of range (count {count})"
                    )));
                }
                let s = i as usize * elem;
                bytes[s..s + elem].copy_from_slice(value);
            }
        }
        Ok(Packed {
            component,
            components,
            normalized: acc.normalized,
            bytes,
        })
    }

    /// An attribute of `N` floats an element. Integer components are allowed (the core spec's
    /// normalized colours and UVs, and KHR_mesh_quantization), decoded by the spec's rules.
    pub fn floats<const N: usize>(&self, a: usize, semantic: &str) -> Result<Vec<[f32; N]>> {
        let p = self.packed(a, semantic)?;
        if p.components != N {
            return Err(self.fail(format!(
                "accessor {a} ({semantic}) has {} components an element, {N} expected",
                p.components
            )));
        }
        if p.normalized && matches!(p.component, ComponentType::F32 | ComponentType::U32) {
            return Err(self.fail(format!(
                "accessor {a} ({semantic}) is normalized {}; only 8- and 16-bit integers can be",
                component_name(p.component)
            )));
        }
        let size = p.component.size();
        let mut out = Vec::with_capacity(p.count());
        for e in p.bytes.chunks_exact(size * N) {
            let mut v = [0.0f32; N];
            for (c, x) in v.iter_mut().enumerate() {
                *x = read_float(p.component, p.normalized, &e[c * size..(c + 1) * size]);
            }
            out.push(v);
        }
        Ok(out)
    }

    /// A MAT4 accessor of floats, column-major as glTF stores it.
    pub fn mat4s(&self, a: usize, semantic: &str) -> Result<Vec<[f32; 16]>> {
        let p = self.packed_of(a, semantic, true)?;
        Ok(p.bytes
            .chunks_exact(64)
            .map(|m| {
                std::array::from_fn(|i| {
                    f32::from_le_bytes(m[4 * i..4 * i + 4].try_into().expect("4 bytes"))
                })
            })
            .collect())
    }

    /// COLOR_n: RGB or RGBA of floats or of normalized unsigned bytes or shorts (the spec's
    /// three encodings), as RGBA with alpha 1 for RGB.
    pub fn colors(&self, a: usize, semantic: &str) -> Result<Vec<Vec4>> {
        let p = self.packed(a, semantic)?;
        let encoding_ok = match p.component {
            ComponentType::F32 => true,
            ComponentType::U8 | ComponentType::U16 => p.normalized,
            _ => false,
        };
        if !encoding_ok {
            return Err(self.fail(format!(
                "accessor {a} ({semantic}) is {}{}; a colour is float or normalized unsigned byte or short",
                if p.normalized { "normalized " } else { "" },
                component_name(p.component)
            )));
        }
        Ok(match p.components {
            3 => self
                .floats::<3>(a, semantic)?
                .into_iter()
                .map(|c| Vec4::new(c[0], c[1], c[2], 1.0))
                .collect(),
            4 => self
                .floats::<4>(a, semantic)?
                .into_iter()
                .map(Vec4::from)
                .collect(),
            n => {
                return Err(self.fail(format!(
                    "accessor {a} ({semantic}) has {n} components an element; a colour has 3 or 4"
                )))
            }
        })
    }

    /// Vertex indices: unsigned byte, short or int scalars.
    pub fn indices(&self, a: usize) -> Result<Vec<u32>> {
        let p = self.packed(a, "indices")?;
        if p.components != 1
            || !matches!(
                p.component,
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            )
        {
            return Err(self.fail(format!(
                "accessor {a} (indices) is {} x{}; indices are UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT scalars",
                component_name(p.component),
                p.components
            )));
        }
        let size = p.component.size();
        Ok(p.bytes
            .chunks_exact(size)
            .map(|b| read_index(p.component, b))
            .collect())
    }
}

fn read_index(c: ComponentType, b: &[u8]) -> u32 {
    match c {
        ComponentType::U8 | ComponentType::I8 => u32::from(b[0]),
        ComponentType::U16 | ComponentType::I16 => u32::from(u16::from_le_bytes([b[0], b[1]])),
        ComponentType::U32 | ComponentType::F32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

/// The spec's decoding (3.11): normalized signed values are max(c / MAX, -1).
fn read_float(c: ComponentType, normalized: bool, b: &[u8]) -> f32 {
    match (c, normalized) {
        (ComponentType::F32, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        (ComponentType::I8, false) => f32::from(b[0] as i8),
        (ComponentType::I8, true) => (f32::from(b[0] as i8) / 127.0).max(-1.0),
        (ComponentType::U8, false) => f32::from(b[0]),
        (ComponentType::U8, true) => f32::from(b[0]) / 255.0,
        (ComponentType::I16, false) => f32::from(i16::from_le_bytes([b[0], b[1]])),
        (ComponentType::I16, true) => {
            (f32::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0)
        }
        (ComponentType::U16, false) => f32::from(u16::from_le_bytes([b[0], b[1]])),
        (ComponentType::U16, true) => f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
        (ComponentType::U32, _) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_decoding_follows_the_spec() {
        assert_eq!(read_float(ComponentType::I8, true, &[0x81]), -1.0);
        assert_eq!(read_float(ComponentType::I8, true, &[0x80]), -1.0);
        assert_eq!(read_float(ComponentType::I8, true, &[127]), 1.0);
        assert_eq!(read_float(ComponentType::U8, true, &[255]), 1.0);
        assert_eq!(
            read_float(ComponentType::I16, true, &0x8000u16.to_le_bytes()),
            -1.0
        );
        assert_eq!(
            read_float(ComponentType::U16, true, &65535u16.to_le_bytes()),
            1.0
        );
        assert_eq!(
            read_float(ComponentType::I16, false, &(-3i16).to_le_bytes()),
            -3.0
        );
        assert_eq!(read_float(ComponentType::U8, false, &[7]), 7.0);
    }
}
