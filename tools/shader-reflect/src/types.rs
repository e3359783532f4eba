//! spirq types -> `Block`/`Member` with GLSL-like type names.

use std::borrow::Cow;

use spirq::ty::{ScalarType, StructType, Type};

use crate::{Block, Member, ReflectError};

/// `fallback` names the block when the module carries no debug names.
pub(crate) fn block(st: &StructType, fallback: &str, file: &str) -> Result<Block, ReflectError> {
    let name = st.name().unwrap_or(fallback).to_owned();
    let mut members = Vec::with_capacity(st.members.len());
    for (i, m) in st.members.iter().enumerate() {
        let member_name = m.name.clone().unwrap_or_else(|| format!("member{i}"));
        let missing = || ReflectError::MissingLayout {
            file: file.to_owned(),
            block: name.clone(),
            member: member_name.clone(),
        };
        let offset = m.offset.ok_or_else(missing)?;
        let size = m.ty.nbyte().ok_or_else(missing)?;
        members.push(Member {
            name: Cow::Owned(member_name.clone()),
            offset: to_u32(offset, file)?,
            size: to_u32(size, file)?,
            ty: Cow::Owned(type_name(&m.ty)),
        });
    }
    members.sort_by_key(|m| m.offset);
    Ok(Block {
        name: Cow::Owned(name),
        size: byte_range(&members),
        members: Cow::Owned(members),
    })
}

/// The bytes the members really cover, not the type's padded size: that is what a push-constant
/// range and a buffer's minimum size must be.
pub(crate) fn byte_range(members: &[Member]) -> u32 {
    members.iter().map(|m| m.offset + m.size).max().unwrap_or(0)
}

fn to_u32(n: usize, file: &str) -> Result<u32, ReflectError> {
    u32::try_from(n).map_err(|_| ReflectError::Malformed {
        file: file.to_owned(),
        reason: format!("block offset or size {n} does not fit in 32 bits"),
    })
}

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

fn scalar_name(s: &ScalarType) -> &'static str {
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
