//! `Layout` -> JSON, keys in the documented order (README.md, "JSON schema"), so the output of one
//! layout is byte-for-byte stable and diffs well. Written by hand: the format is small and this
//! keeps the build-time dependency of vkrt free of serde.

use std::fmt::Write;

use crate::{stage, Access, Block, Layout, Member, SpecValue};

/// The schema version in the output; bump it on any incompatible change.
pub const JSON_SCHEMA_VERSION: u32 = 1;

enum Json {
    Null,
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    Array(Vec<Json>),
    Object(Vec<(&'static str, Json)>),
}

pub fn to_json(layout: &Layout) -> String {
    let mut out = String::new();
    write(&mut out, &layout_json(layout), 0);
    out.push('\n');
    out
}

fn layout_json(layout: &Layout) -> Json {
    let workgroup = if layout.workgroup_size == [0; 3] {
        Json::Null
    } else {
        Json::Object(vec![
            (
                "size",
                Json::Array(layout.workgroup_size.iter().map(|&n| uint(n)).collect()),
            ),
            (
                "spec_ids",
                Json::Array(
                    layout
                        .workgroup_spec_ids
                        .iter()
                        .map(|id| id.map_or(Json::Null, uint))
                        .collect(),
                ),
            ),
        ])
    };
    Json::Object(vec![
        ("schema_version", uint(JSON_SCHEMA_VERSION)),
        ("stages", stages(layout.stages)),
        (
            "bindings",
            Json::Array(
                layout
                    .bindings
                    .iter()
                    .map(|b| {
                        Json::Object(vec![
                            ("set", uint(b.set)),
                            ("binding", uint(b.binding)),
                            ("name", text(&b.name)),
                            ("type", text(b.kind.name())),
                            ("count", uint(b.count)),
                            ("bindless", Json::Bool(b.count == 0)),
                            ("stages", stages(b.stages)),
                            (
                                "access",
                                match b.access {
                                    Access::None => Json::Null,
                                    a => text(a.name()),
                                },
                            ),
                            (
                                "format",
                                if b.format.is_empty() {
                                    Json::Null
                                } else {
                                    text(&b.format)
                                },
                            ),
                        ])
                    })
                    .collect(),
            ),
        ),
        (
            "push_constants",
            match &layout.push_constants {
                None => Json::Null,
                Some(pc) => Json::Object(vec![
                    ("name", text(&pc.block.name)),
                    ("size", uint(pc.size)),
                    ("stages", stages(pc.stages)),
                    (
                        "ranges",
                        Json::Array(
                            layout
                                .push_constant_ranges
                                .iter()
                                .map(|r| {
                                    Json::Object(vec![
                                        ("stages", stages(r.stages)),
                                        ("offset", uint(r.offset)),
                                        ("size", uint(r.size)),
                                    ])
                                })
                                .collect(),
                        ),
                    ),
                    ("packing", text(pc.block.packing.name())),
                    ("members", members(&pc.block.members)),
                ]),
            },
        ),
        (
            "blocks",
            Json::Array(
                layout
                    .blocks
                    .iter()
                    .map(|bb| {
                        let mut fields = vec![
                            ("set", uint(bb.set)),
                            ("binding", uint(bb.binding)),
                            ("variable", text(&bb.variable)),
                            ("type", text(bb.kind.name())),
                        ];
                        fields.extend(block_fields(&bb.block));
                        Json::Object(fields)
                    })
                    .collect(),
            ),
        ),
        (
            "spec_constants",
            Json::Array(
                layout
                    .spec_constants
                    .iter()
                    .map(|s| {
                        Json::Object(vec![
                            ("id", uint(s.id)),
                            ("name", text(&s.name)),
                            ("type", text(&s.ty)),
                            (
                                "default",
                                match s.default {
                                    SpecValue::Bool(b) => Json::Bool(b),
                                    SpecValue::Int(i) => Json::Int(i.into()),
                                    SpecValue::Uint(u) => Json::Int(u.into()),
                                    SpecValue::Float(f) => Json::Float(f),
                                },
                            ),
                        ])
                    })
                    .collect(),
            ),
        ),
        ("workgroup_size", workgroup),
    ])
}

fn block_fields(b: &Block) -> Vec<(&'static str, Json)> {
    vec![
        ("name", text(&b.name)),
        ("packing", text(b.packing.name())),
        ("size", uint(b.size)),
        ("members", members(&b.members)),
    ]
}

fn members(members: &[Member]) -> Json {
    Json::Array(
        members
            .iter()
            .map(|m| {
                let stride = |s: u32| if s == 0 { Json::Null } else { uint(s) };
                Json::Object(vec![
                    ("name", text(&m.name)),
                    ("offset", uint(m.offset)),
                    ("size", uint(m.size)),
                    ("type", text(&m.ty)),
                    ("array_stride", stride(m.array_stride)),
                    ("matrix_stride", stride(m.matrix_stride)),
                    ("row_major", Json::Bool(m.row_major)),
                    ("members", self::members(&m.members)),
                ])
            })
            .collect(),
    )
}

fn uint(n: u32) -> Json {
    Json::Int(n.into())
}

fn text(s: &str) -> Json {
    Json::Str(s.to_owned())
}

fn stages(bits: u32) -> Json {
    Json::Array(stage::names(bits).into_iter().map(text).collect())
}

/// Two-space indentation; arrays of numbers or nulls stay on one line.
fn write(out: &mut String, value: &Json, depth: usize) {
    let pad = |n: usize| "  ".repeat(n);
    match value {
        Json::Null => out.push_str("null"),
        Json::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        Json::Int(i) => {
            let _ = write!(out, "{i}");
        }
        Json::Float(f) if f.is_finite() => {
            // `{:?}` keeps a decimal point and round-trips; JSON has no 1e400 or NaN.
            let _ = write!(out, "{f:?}");
        }
        Json::Float(_) => out.push_str("null"),
        Json::Str(s) => escape(out, s),
        Json::Array(items) if items.is_empty() => out.push_str("[]"),
        Json::Array(items)
            if items
                .iter()
                .all(|i| matches!(i, Json::Int(_) | Json::Null | Json::Str(_))) =>
        {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write(out, item, depth);
            }
            out.push(']');
        }
        Json::Array(items) => {
            out.push_str("[\n");
            for (i, item) in items.iter().enumerate() {
                out.push_str(&pad(depth + 1));
                write(out, item, depth + 1);
                out.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(depth));
            out.push(']');
        }
        Json::Object(fields) => {
            out.push_str("{\n");
            for (i, (key, item)) in fields.iter().enumerate() {
                out.push_str(&pad(depth + 1));
                escape(out, key);
                out.push_str(": ");
                write(out, item, depth + 1);
                out.push_str(if i + 1 < fields.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(depth));
            out.push('}');
        }
    }
}

fn escape(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_are_escaped() {
        let mut out = String::new();
        escape(&mut out, "a\"b\\c\nd\u{1}");
        assert_eq!(out, r#""a\"b\\c\nd\u0001""#);
    }
}
