//! Uniform and push-constant blocks -> `#[repr(C)]` Rust structs (bytemuck `Pod`) whose fields sit
//! at the reflected offsets, each with const assertions of its size and every offset, so that a
//! shader edit that moves a member fails the build of the host code instead of the picture.
//!
//! Layout is made explicit rather than left to `repr(C)`: every gap the std140/std430 rules leave
//! becomes a `_padN: [u8; k]` field, array elements that stride further than their size (std140
//! `float x[4]`) become `…Element { value, _pad }` wrappers, and matrices are arrays of their
//! stored (padded) columns.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::types::{parse_type_name, BaseType};
use crate::{Block, Member, ReflectError};

/// Rust source defining one struct per distinct block and nested struct. Blocks of one name must
/// have one layout (vkrt's FrameConstants is the same in every shader that includes it).
pub fn rust_blocks(blocks: &[&Block]) -> Result<String, ReflectError> {
    let mut gen = Gen::default();
    for block in blocks {
        gen.record_strides(&block.members);
    }
    for block in blocks {
        gen.structure(&block.name, &block.members, None, &block.name)?;
    }
    let mut out = String::new();
    for def in gen.defs.values() {
        out.push_str(&def.text);
    }
    Ok(out)
}

#[derive(Default)]
struct Gen {
    /// Rust type name -> its definition; BTreeMap so the output order is stable.
    defs: BTreeMap<String, Def>,
    /// Struct name -> the stride of arrays of it: the struct is padded to that size everywhere,
    /// so that one Rust type serves its plain and its array uses.
    strides: BTreeMap<String, u32>,
}

struct Def {
    /// What the definition was made from, to tell a second identical use from a conflict.
    members: Vec<Member>,
    size: u32,
    text: String,
}

/// A Rust type for a member, with its size and alignment.
struct RustType {
    text: String,
    size: u32,
    align: u32,
}

impl Gen {
    fn record_strides(&mut self, members: &[Member]) {
        for m in members {
            let (base, dims) = parse_type_name(&m.ty);
            if let BaseType::Struct(name) = base {
                let known: Vec<u32> = dims.iter().flatten().copied().collect();
                // The innermost stride: the outer one divided by the inner lengths.
                let inner: u32 = known.iter().skip(1).product();
                if !dims.is_empty() && inner > 0 && dims.iter().all(Option::is_some) {
                    let stride = m.array_stride / inner;
                    let seen = self.strides.entry(type_ident(name)).or_insert(stride);
                    *seen = (*seen).max(stride);
                }
                self.record_strides(&m.members);
            }
        }
    }

    /// Defines struct `name` from `members`; `size` forces its size (an array stride), else it is
    /// the members' extent rounded up to the struct's alignment. Returns the struct's size.
    fn structure(
        &mut self,
        name: &str,
        members: &[Member],
        size: Option<u32>,
        block: &str,
    ) -> Result<RustType, ReflectError> {
        let rust_name = type_ident(name);
        let size = size.or_else(|| self.strides.get(&rust_name).copied());
        let err = |member: &str, reason: String| ReflectError::Codegen {
            block: block.to_owned(),
            member: member.to_owned(),
            reason,
        };
        if let Some(def) = self.defs.get(&rust_name) {
            if def.members != members || size.is_some_and(|s| s != def.size) {
                return Err(err(
                    "",
                    format!(
                        "struct `{name}` has two different layouts (std140 and std430, or \
                         different members); give one a different name"
                    ),
                ));
            }
            return Ok(RustType {
                text: rust_name,
                size: def.size,
                align: max_align(&def.members),
            });
        }
        let mut sorted: Vec<&Member> = members.iter().collect();
        sorted.sort_by_key(|m| m.offset);
        let mut fields = Vec::new(); // (name, type, offset, is padding)
        let mut at = 0u32;
        let mut align = 1u32;
        for m in &sorted {
            let (_, dims) = parse_type_name(&m.ty);
            if dims.contains(&None) {
                // A runtime array has no size on the host; it is the buffer's tail.
                continue;
            }
            if m.offset < at {
                return Err(err(
                    &m.name,
                    format!("at offset {} overlaps the member before it", m.offset),
                ));
            }
            if m.offset > at {
                fields.push((
                    format!("_pad{at}"),
                    format!("[u8; {}]", m.offset - at),
                    at,
                    true,
                ));
            }
            let ty = self.member_type(name, m, block)?;
            // A plain struct member is reflected without its trailing padding.
            let plain_struct =
                dims.is_empty() && matches!(parse_type_name(&m.ty).0, BaseType::Struct(_));
            if ty.size != m.size && !(plain_struct && ty.size > m.size) {
                return Err(err(
                    &m.name,
                    format!("is {} bytes but its Rust type would be {}", m.size, ty.size),
                ));
            }
            align = align.max(ty.align);
            fields.push((field_ident(&m.name), ty.text, m.offset, false));
            at = m.offset + ty.size;
        }
        let end = at.next_multiple_of(align);
        let size = match size {
            Some(s) if s < end => {
                return Err(err(
                    "",
                    format!("struct `{name}` is {end} bytes but strides by {s}"),
                ))
            }
            Some(s) => s,
            None => end,
        };
        if size > at {
            fields.push((
                format!("_pad{at}"),
                format!("[u8; {}]", size - at),
                at,
                true,
            ));
        }

        let mut text = String::new();
        let _ = writeln!(
            text,
            "/// `{name}` as the shaders lay it out ({size} bytes). Generated by shader-reflect."
        );
        let _ = writeln!(text, "#[repr(C)]");
        let _ = writeln!(
            text,
            "#[derive(Clone, Copy, Debug, PartialEq, ::bytemuck::Pod, ::bytemuck::Zeroable)]"
        );
        let _ = writeln!(text, "pub struct {rust_name} {{");
        for (field, ty, _, _) in &fields {
            let _ = writeln!(text, "    pub {field}: {ty},");
        }
        let _ = writeln!(text, "}}");
        let _ = writeln!(text, "impl ::core::default::Default for {rust_name} {{");
        let _ = writeln!(
            text,
            "    fn default() -> Self {{\n        ::bytemuck::Zeroable::zeroed()\n    }}\n}}"
        );
        let _ = writeln!(text, "const _: () = {{");
        let _ = writeln!(
            text,
            "    assert!(::core::mem::size_of::<{rust_name}>() == {size});"
        );
        for (field, _, offset, pad) in &fields {
            if !*pad {
                let _ = writeln!(
                    text,
                    "    assert!(::core::mem::offset_of!({rust_name}, {field}) == {offset});"
                );
            }
        }
        let _ = writeln!(text, "}};\n");
        self.defs.insert(
            rust_name.clone(),
            Def {
                members: members.to_vec(),
                size,
                text,
            },
        );
        Ok(RustType {
            text: rust_name,
            size,
            align,
        })
    }

    fn member_type(
        &mut self,
        parent: &str,
        m: &Member,
        block: &str,
    ) -> Result<RustType, ReflectError> {
        let err = |reason: String| ReflectError::Codegen {
            block: block.to_owned(),
            member: m.name.to_string(),
            reason,
        };
        let (base, dims) = parse_type_name(&m.ty);
        let dims: Vec<u32> = dims.into_iter().flatten().collect();
        // Strides of each array dimension, outermost first: the inner ones follow from the outer
        // (std rules stride an array of arrays by the inner array's size).
        let mut strides = Vec::with_capacity(dims.len());
        let mut stride = m.array_stride;
        for (i, &n) in dims.iter().enumerate() {
            strides.push(stride);
            if let Some(&inner) = dims.get(i + 1) {
                if n == 0 || inner == 0 || !stride.is_multiple_of(inner) {
                    return Err(err(format!("cannot split array stride {stride}")));
                }
                stride /= inner;
            }
        }
        let element_stride = strides.last().copied();

        let element = match base {
            BaseType::Vector(scalar, n) => {
                let (t, size) =
                    rust_scalar(scalar).ok_or_else(|| err(format!("scalar {scalar}")))?;
                if n == 1 {
                    RustType {
                        text: t.to_owned(),
                        size,
                        align: size,
                    }
                } else {
                    RustType {
                        text: format!("[{t}; {n}]"),
                        size: size * n,
                        align: size,
                    }
                }
            }
            BaseType::Matrix(scalar, columns, rows) => {
                let (t, size) =
                    rust_scalar(scalar).ok_or_else(|| err(format!("scalar {scalar}")))?;
                let (count, components) = if m.row_major {
                    (rows, columns)
                } else {
                    (columns, rows)
                };
                let stride = m.matrix_stride;
                if !stride.is_multiple_of(size) || stride / size < components {
                    return Err(err(format!("matrix stride {stride}")));
                }
                RustType {
                    text: format!("[[{t}; {}]; {count}]", stride / size),
                    size: stride * count,
                    align: size,
                }
            }
            BaseType::Struct(name) => self.structure(name, &m.members, element_stride, block)?,
            BaseType::Other(_) if m.size == 8 && dims.is_empty() => RustType {
                // A buffer reference: the device address.
                text: "u64".to_owned(),
                size: 8,
                align: 8,
            },
            BaseType::Other(other) => return Err(err(format!("type `{other}`"))),
        };

        // Wrap from the innermost dimension out.
        let mut ty = element;
        for (depth, (&n, &stride)) in dims.iter().zip(&strides).enumerate().rev() {
            if stride > ty.size {
                let wrapper = format!(
                    "{}{}Element{}",
                    type_ident(parent),
                    camel(&m.name),
                    if depth > 0 {
                        depth.to_string()
                    } else {
                        String::new()
                    }
                );
                ty = self.wrapper(&wrapper, ty, stride);
            } else if stride < ty.size {
                return Err(err(format!(
                    "array stride {stride} is smaller than its element ({} bytes)",
                    ty.size
                )));
            }
            ty = RustType {
                text: format!("[{}; {n}]", ty.text),
                size: stride * n,
                align: ty.align,
            };
        }
        Ok(ty)
    }

    /// `struct Name { value: T, _pad: [u8; stride - size] }` for array elements with padding.
    fn wrapper(&mut self, name: &str, inner: RustType, stride: u32) -> RustType {
        let pad = stride - inner.size;
        let mut text = String::new();
        let _ = writeln!(
            text,
            "/// One array element padded to its {stride}-byte stride. Generated by shader-reflect."
        );
        let _ = writeln!(text, "#[repr(C)]");
        let _ = writeln!(
            text,
            "#[derive(Clone, Copy, Debug, PartialEq, ::bytemuck::Pod, ::bytemuck::Zeroable)]"
        );
        let _ = writeln!(
            text,
            "pub struct {name} {{\n    pub value: {},\n    pub _pad: [u8; {pad}],\n}}",
            inner.text
        );
        let _ = writeln!(text, "impl ::core::default::Default for {name} {{");
        let _ = writeln!(
            text,
            "    fn default() -> Self {{\n        ::bytemuck::Zeroable::zeroed()\n    }}\n}}"
        );
        let _ = writeln!(
            text,
            "const _: () = assert!(::core::mem::size_of::<{name}>() == {stride});\n"
        );
        self.defs.entry(name.to_owned()).or_insert(Def {
            members: Vec::new(),
            size: stride,
            text,
        });
        RustType {
            text: name.to_owned(),
            size: stride,
            align: inner.align,
        }
    }
}

fn max_align(members: &[Member]) -> u32 {
    members
        .iter()
        .map(|m| match parse_type_name(&m.ty).0 {
            BaseType::Vector(s, _) | BaseType::Matrix(s, _, _) => rust_scalar(s).map_or(1, |t| t.1),
            BaseType::Struct(_) => max_align(&m.members),
            BaseType::Other(_) => 8,
        })
        .max()
        .unwrap_or(1)
}

fn rust_scalar(glsl: &str) -> Option<(&'static str, u32)> {
    Some(match glsl {
        "float" => ("f32", 4),
        "double" => ("f64", 8),
        "int" => ("i32", 4),
        // Booleans in blocks are 32-bit; 0 is false.
        "uint" | "bool" => ("u32", 4),
        "float16_t" | "uint16_t" => ("u16", 2),
        "int16_t" => ("i16", 2),
        "int8_t" => ("i8", 1),
        "uint8_t" => ("u8", 1),
        "int64_t" => ("i64", 8),
        "uint64_t" => ("u64", 8),
        _ => return None,
    })
}

/// GLSL identifiers are Rust identifiers except for Rust's keywords.
fn field_ident(name: &str) -> String {
    const KEYWORDS: [&str; 38] = [
        "as", "async", "await", "box", "break", "const", "continue", "crate", "dyn", "else",
        "enum", "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod",
        "move", "mut", "pub", "ref", "return", "static", "struct", "trait", "true", "type",
        "unsafe", "use", "where", "while", "yield", "macro",
    ];
    match name {
        "self" | "Self" | "super" | "crate" => format!("{name}_"),
        _ if KEYWORDS.contains(&name) => format!("r#{name}"),
        _ => name.to_owned(),
    }
}

fn type_ident(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    match cleaned.chars().next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => cleaned,
        _ => format!("_{cleaned}"),
    }
}

fn camel(name: &str) -> String {
    name.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}
