//! spirq types -> `Block`/`Member` with GLSL-like type names, and the std140/std430 check.

use std::borrow::Cow;

use spirq::ty::{MatrixAxisOrder, ScalarType, StructType, Type};

use crate::{Block, Member, Packing, ReflectError};

/// `fallback` names the block when the module carries no debug names. `what` says where the block
/// is bound ("set 0, binding 1 (`camera`)" or "push constants"), for layout errors.
pub(crate) fn block(
    st: &StructType,
    fallback: &str,
    packing: Packing,
    what: &str,
    file: &str,
) -> Result<Block, ReflectError> {
    let name = st.name().unwrap_or(fallback).to_owned();
    let ctx = Ctx {
        file,
        what,
        block: &name,
        packing,
    };
    let members = members(st, &ctx, "", 0)?;
    check_struct(st, &ctx, "", &members)?;
    Ok(Block {
        size: byte_range(&members),
        name: Cow::Owned(name),
        packing,
        members: Cow::Owned(members),
    })
}

struct Ctx<'a> {
    file: &'a str,
    what: &'a str,
    block: &'a str,
    packing: Packing,
}

impl Ctx<'_> {
    fn missing(&self, member: &str) -> ReflectError {
        ReflectError::MissingLayout {
            file: self.file.to_owned(),
            block: self.block.to_owned(),
            member: member.to_owned(),
        }
    }

    fn bad(&self, member: &str, reason: String) -> ReflectError {
        ReflectError::BlockLayout {
            file: self.file.to_owned(),
            what: self.what.to_owned(),
            block: self.block.to_owned(),
            member: member.to_owned(),
            packing: self.packing.name(),
            reason,
        }
    }
}

/// Nested structs can nest without bound in a malformed module; glslang never goes near this.
const MAX_DEPTH: usize = 16;

fn members(
    st: &StructType,
    ctx: &Ctx,
    prefix: &str,
    depth: usize,
) -> Result<Vec<Member>, ReflectError> {
    let mut out = Vec::with_capacity(st.members.len());
    for (i, m) in st.members.iter().enumerate() {
        let name = m.name.clone().unwrap_or_else(|| format!("member{i}"));
        let path = format!("{prefix}{name}");
        let offset = m.offset.ok_or_else(|| ctx.missing(&path))?;
        let size = m.ty.nbyte().ok_or_else(|| ctx.missing(&path))?;
        let element = innermost(&m.ty);
        let (matrix_stride, row_major) = match element {
            Type::Matrix(mat) => (
                mat.stride.ok_or_else(|| ctx.missing(&path))?,
                mat.axis_order == Some(MatrixAxisOrder::RowMajor),
            ),
            _ => (0, false),
        };
        let array_stride = match &m.ty {
            Type::Array(a) => a.stride.ok_or_else(|| ctx.missing(&path))?,
            _ => 0,
        };
        let nested = match element {
            Type::Struct(inner) if depth < MAX_DEPTH => {
                members(inner, ctx, &format!("{path}."), depth + 1)?
            }
            Type::Struct(_) => {
                return Err(ctx.bad(&path, format!("structs nest deeper than {MAX_DEPTH}")))
            }
            _ => Vec::new(),
        };
        out.push(Member {
            name: Cow::Owned(name),
            offset: to_u32(offset, ctx.file)?,
            size: to_u32(size, ctx.file)?,
            ty: Cow::Owned(type_name(&m.ty)),
            array_stride: to_u32(array_stride, ctx.file)?,
            matrix_stride: to_u32(matrix_stride, ctx.file)?,
            row_major,
            members: Cow::Owned(nested),
        });
    }
    Ok(out)
}

/// The element type of a (possibly nested) array, or the type itself.
fn innermost(ty: &Type) -> &Type {
    let mut t = ty;
    while let Type::Array(a) = t {
        t = &a.element_ty;
    }
    t
}

/// The bytes the members really cover, not the type's padded size: that is what a push-constant
/// range and a buffer's minimum size must be.
pub(crate) fn byte_range(members: &[Member]) -> u32 {
    members
        .iter()
        .map(|m| m.offset.saturating_add(m.size))
        .max()
        .unwrap_or(0)
}

fn to_u32(n: usize, file: &str) -> Result<u32, ReflectError> {
    u32::try_from(n).map_err(|_| ReflectError::Malformed {
        file: file.to_owned(),
        reason: format!("block offset or size {n} does not fit in 32 bits"),
    })
}

// ---- std140 / std430 (Vulkan spec, "Offset and Stride Assignment") ----

/// Checks `st`'s members (reflected as `reflected`, same order) against the packing rules:
/// every offset a multiple of the member's base alignment, no member inside the previous one or
/// in the padding the rules put after a struct, array or matrix, and array and matrix strides
/// exactly what the rules give (glslang never writes another; a hand-made module might).
fn check_struct(
    st: &StructType,
    ctx: &Ctx,
    prefix: &str,
    reflected: &[Member],
) -> Result<(), ReflectError> {
    let mut end = 0u64;
    let mut previous: Option<String> = None;
    for (m, r) in st.members.iter().zip(reflected) {
        let path = format!("{prefix}{}", r.name);
        let align = alignment(&m.ty, ctx.packing);
        let offset = u64::from(r.offset);
        if offset % align != 0 {
            return Err(ctx.bad(
                &path,
                format!("is at offset {offset}, not a multiple of its alignment {align}"),
            ));
        }
        if offset < end {
            let previous = previous.unwrap_or_default();
            return Err(ctx.bad(
                &path,
                format!("is at offset {offset}, inside `{previous}`, which ends at {end}"),
            ));
        }
        check_strides(&m.ty, ctx, &path)?;
        if let Type::Struct(inner) = innermost(&m.ty) {
            check_struct(inner, ctx, &format!("{path}."), &r.members)?;
        }
        end = offset + u64::from(r.size);
        // A struct, array or matrix owns the padding up to its alignment.
        if matches!(m.ty, Type::Struct(_) | Type::Array(_) | Type::Matrix(_)) {
            end = end.next_multiple_of(align);
        }
        previous = Some(path);
    }
    Ok(())
}

fn check_strides(ty: &Type, ctx: &Ctx, path: &str) -> Result<(), ReflectError> {
    match ty {
        Type::Array(a) => {
            let expected = array_stride(&a.element_ty, ctx.packing);
            let actual = a.stride.map_or(0, |s| s as u64);
            if actual != expected {
                return Err(ctx.bad(
                    path,
                    format!("has array stride {actual}; the rules give {expected}"),
                ));
            }
            check_strides(&a.element_ty, ctx, path)
        }
        Type::Matrix(m) => {
            let expected = matrix_stride(m, ctx.packing);
            let actual = m.stride.map_or(0, |s| s as u64);
            if actual != expected {
                return Err(ctx.bad(
                    path,
                    format!("has matrix stride {actual}; the rules give {expected}"),
                ));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Base alignment, rounded up to 16 for arrays and structs under std140 ("extended alignment").
fn alignment(ty: &Type, packing: Packing) -> u64 {
    let extended = |a: u64| match packing {
        Packing::Std140 => a.next_multiple_of(16),
        Packing::Std430 => a,
    };
    match ty {
        Type::Scalar(s) => scalar_size(s),
        Type::Vector(v) => vector_alignment(scalar_size(&v.scalar_ty), v.nscalar),
        Type::Matrix(m) => {
            let (_, components) = stored_vectors(m);
            extended(vector_alignment(
                scalar_size(&m.vector_ty.scalar_ty),
                components,
            ))
        }
        Type::Array(a) => extended(alignment(&a.element_ty, packing)),
        Type::Struct(s) => extended(
            s.members
                .iter()
                .map(|m| alignment(&m.ty, packing))
                .max()
                .unwrap_or(1),
        ),
        // Buffer references are 64-bit addresses.
        Type::DevicePointer(_) | Type::DeviceAddress(_) => 8,
        _ => 1,
    }
}

fn vector_alignment(scalar: u64, components: u32) -> u64 {
    match components {
        2 => 2 * scalar,
        3 | 4 => 4 * scalar,
        _ => scalar,
    }
}

/// (how many vectors are stored, components per stored vector): columns unless row-major.
fn stored_vectors(m: &spirq::ty::MatrixType) -> (u32, u32) {
    if m.axis_order == Some(MatrixAxisOrder::RowMajor) {
        (m.vector_ty.nscalar, m.nvector)
    } else {
        (m.nvector, m.vector_ty.nscalar)
    }
}

fn matrix_stride(m: &spirq::ty::MatrixType, packing: Packing) -> u64 {
    let (_, components) = stored_vectors(m);
    let vector = vector_alignment(scalar_size(&m.vector_ty.scalar_ty), components);
    match packing {
        Packing::Std140 => vector.next_multiple_of(16),
        Packing::Std430 => vector,
    }
}

fn array_stride(element: &Type, packing: Packing) -> u64 {
    let align = match packing {
        // The element's own alignment, extended: an array of floats strides 16 under std140.
        Packing::Std140 => alignment(element, packing).next_multiple_of(16),
        Packing::Std430 => alignment(element, packing),
    };
    rule_size(element, packing).next_multiple_of(align.max(1))
}

/// The size the rules give a type (what an array of it strides by, before rounding).
fn rule_size(ty: &Type, packing: Packing) -> u64 {
    match ty {
        Type::Scalar(s) => scalar_size(s),
        Type::Vector(v) => scalar_size(&v.scalar_ty) * u64::from(v.nscalar),
        Type::Matrix(m) => matrix_stride(m, packing) * u64::from(stored_vectors(m).0),
        Type::Array(a) => array_stride(&a.element_ty, packing) * u64::from(a.nelement.unwrap_or(0)),
        Type::Struct(s) => {
            let end = s
                .members
                .iter()
                .map(|m| m.offset.map_or(0, |o| o as u64) + m.ty.nbyte().map_or(0, |n| n as u64))
                .max()
                .unwrap_or(0);
            end.next_multiple_of(alignment(ty, packing).max(1))
        }
        other => other.nbyte().map_or(0, |n| n as u64),
    }
}

fn scalar_size(s: &ScalarType) -> u64 {
    match s {
        ScalarType::Integer { bits, .. } | ScalarType::Float { bits } => u64::from(bits / 8).max(1),
        // Booleans cannot be in blocks; glslang stores them as uint.
        ScalarType::Boolean => 4,
        ScalarType::Void => 1,
    }
}

// ---- type names ----

pub(crate) fn type_name(ty: &Type) -> String {
    match ty {
        Type::Scalar(s) => scalar_name(s).to_owned(),
        Type::Vector(v) => format!("{}vec{}", vector_prefix(&v.scalar_ty), v.nscalar),
        Type::Matrix(m) => {
            let prefix = vector_prefix(&m.vector_ty.scalar_ty);
            let (columns, rows) = (m.nvector, m.vector_ty.nscalar);
            if columns == rows {
                format!("{prefix}mat{columns}")
            } else {
                format!("{prefix}mat{columns}x{rows}")
            }
        }
        Type::Array(_) => {
            // GLSL writes the outermost dimension first: float[2][3] is 2 arrays of 3.
            let mut dims = String::new();
            let mut element = ty;
            while let Type::Array(a) = element {
                match a.nelement {
                    Some(n) => dims.push_str(&format!("[{n}]")),
                    None => dims.push_str("[]"),
                }
                element = &a.element_ty;
            }
            format!("{}{dims}", type_name(element))
        }
        Type::Struct(s) => format!("struct {}", s.name().unwrap_or("<unnamed>")),
        // A GL_EXT_buffer_reference member: GLSL names it by the referenced block.
        Type::DevicePointer(p) => match &*p.pointee_ty {
            Type::Struct(s) => s.name().unwrap_or("<unnamed buffer_reference>").to_owned(),
            other => format!("{}*", type_name(other)),
        },
        Type::DeviceAddress(_) => "uint64_t".to_owned(),
        other => other.to_string(),
    }
}

pub(crate) fn scalar_name(s: &ScalarType) -> &'static str {
    match s {
        ScalarType::Void => "void",
        ScalarType::Boolean => "bool",
        ScalarType::Float { bits: 16 } => "float16_t",
        ScalarType::Float { bits: 64 } => "double",
        ScalarType::Float { .. } => "float",
        ScalarType::Integer { bits, is_signed } => match (bits, is_signed) {
            (8, true) => "int8_t",
            (8, false) => "uint8_t",
            (16, true) => "int16_t",
            (16, false) => "uint16_t",
            (64, true) => "int64_t",
            (64, false) => "uint64_t",
            (_, true) => "int",
            (_, false) => "uint",
        },
    }
}

fn vector_prefix(s: &ScalarType) -> &'static str {
    match s {
        ScalarType::Boolean => "b",
        ScalarType::Float { bits: 16 } => "f16",
        ScalarType::Float { bits: 64 } => "d",
        ScalarType::Float { .. } => "",
        ScalarType::Integer { bits, is_signed } => match (bits, is_signed) {
            (8, true) => "i8",
            (8, false) => "u8",
            (16, true) => "i16",
            (16, false) => "u16",
            (64, true) => "i64",
            (64, false) => "u64",
            (_, true) => "i",
            (_, false) => "u",
        },
        ScalarType::Void => "void",
    }
}

/// The parts of a `type_name` string, parsed back for code generation. The grammar is the one
/// `type_name` writes, so this is exact for every name reflection produces.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum BaseType<'a> {
    /// Scalar type name, component count (1 for scalars).
    Vector(&'a str, u32),
    /// Scalar type name, columns, rows.
    Matrix(&'a str, u32, u32),
    Struct(&'a str),
    /// Buffer references and anything else held as a 64-bit address or opaque bytes.
    Other(&'a str),
}

/// `"struct Light[4][2]"` -> (Struct("Light"), [Some(4), Some(2)]); `None` is a runtime dimension.
pub(crate) fn parse_type_name(ty: &str) -> (BaseType<'_>, Vec<Option<u32>>) {
    let (base, dims) = match ty.find('[') {
        Some(at) => ty.split_at(at),
        None => (ty, ""),
    };
    let dims = dims
        .split('[')
        .filter(|d| !d.is_empty())
        .map(|d| d.trim_end_matches(']').parse().ok())
        .collect();
    (parse_base(base), dims)
}

fn parse_base(base: &str) -> BaseType<'_> {
    if let Some(name) = base.strip_prefix("struct ") {
        return BaseType::Struct(name);
    }
    const PREFIXES: [(&str, &str); 12] = [
        ("", "float"),
        ("f16", "float16_t"),
        ("d", "double"),
        ("b", "bool"),
        ("i8", "int8_t"),
        ("u8", "uint8_t"),
        ("i16", "int16_t"),
        ("u16", "uint16_t"),
        ("i64", "int64_t"),
        ("u64", "uint64_t"),
        ("i", "int"),
        ("u", "uint"),
    ];
    for (prefix, scalar) in PREFIXES {
        let Some(rest) = base.strip_prefix(prefix) else {
            continue;
        };
        if let Some(n) = rest.strip_prefix("vec").and_then(|n| n.parse().ok()) {
            return BaseType::Vector(scalar, n);
        }
        if let Some(dims) = rest.strip_prefix("mat") {
            let parsed = match dims.split_once('x') {
                Some((c, r)) => c.parse().ok().zip(r.parse().ok()),
                None => dims.parse().ok().map(|n| (n, n)),
            };
            if let Some((columns, rows)) = parsed {
                return BaseType::Matrix(scalar, columns, rows);
            }
        }
    }
    match PREFIXES.iter().find(|(_, scalar)| *scalar == base) {
        Some((_, scalar)) => BaseType::Vector(scalar, 1),
        None => BaseType::Other(base),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_parse_back() {
        assert_eq!(
            parse_type_name("uint"),
            (BaseType::Vector("uint", 1), vec![])
        );
        assert_eq!(
            parse_type_name("ivec3"),
            (BaseType::Vector("int", 3), vec![])
        );
        assert_eq!(
            parse_type_name("dmat2x3[4]"),
            (BaseType::Matrix("double", 2, 3), vec![Some(4)])
        );
        assert_eq!(
            parse_type_name("struct Light[4][]"),
            (BaseType::Struct("Light"), vec![Some(4), None])
        );
        assert_eq!(
            parse_type_name("mat4"),
            (BaseType::Matrix("float", 4, 4), vec![])
        );
        assert_eq!(parse_type_name("Node"), (BaseType::Other("Node"), vec![]));
    }
}
