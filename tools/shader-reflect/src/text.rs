//! `Layout` -> a plain-text table for people: what to bind where, and what the blocks hold.

use std::fmt::Write;

use crate::{stage, Access, Block, Layout, Member, SpecValue};

/// `title` heads the output (the file or pipeline name).
pub fn to_text(layout: &Layout, title: &str) -> String {
    let mut out = String::new();
    let mut head = format!("{title}: {}", stage::names(layout.stages).join(", "));
    if layout.workgroup_size != [0; 3] {
        let dims: Vec<String> = layout
            .workgroup_size
            .iter()
            .zip(layout.workgroup_spec_ids)
            .map(|(n, id)| match id {
                Some(id) => format!("{n} (spec {id})"),
                None => n.to_string(),
            })
            .collect();
        let _ = write!(head, ", workgroup {}", dims.join(" x "));
    }
    let _ = writeln!(out, "{head}\n");

    if layout.bindings.is_empty() {
        let _ = writeln!(out, "no descriptor bindings");
    } else {
        let mut rows = vec![row(&[
            "set", "binding", "type", "count", "stages", "access", "format", "name",
        ])];
        for b in layout.bindings.iter() {
            let block = layout.block(b.set, b.binding);
            let name = match block {
                Some(bl) if bl.name == b.name => format!("{} ({})", b.name, size_text(bl)),
                Some(bl) => format!("{} ({}, {})", b.name, bl.name, size_text(bl)),
                None => b.name.to_string(),
            };
            rows.push(vec![
                b.set.to_string(),
                b.binding.to_string(),
                b.kind.name().to_owned(),
                match b.count {
                    0 => "bindless".to_owned(),
                    n => n.to_string(),
                },
                stage::names(b.stages).join(","),
                match b.access {
                    Access::None => String::new(),
                    a => a.name().to_owned(),
                },
                b.format.to_string(),
                name,
            ]);
        }
        table(&mut out, &rows, "");
    }

    if let Some(pc) = &layout.push_constants {
        let ranges: Vec<String> = layout
            .push_constant_ranges
            .iter()
            .map(|r| {
                format!(
                    "{} {}..{}",
                    stage::names(r.stages).join(","),
                    r.offset,
                    r.offset + r.size
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "\npush constants {} ({} bytes, std430; ranges: {})",
            pc.block.name,
            pc.size,
            ranges.join("; ")
        );
        members_table(&mut out, &pc.block);
    }
    for bb in layout.blocks.iter() {
        let b = &bb.block;
        let _ = writeln!(
            out,
            "\nblock {} `{}` at set {}, binding {} ({}, {}, {})",
            b.name,
            bb.variable,
            bb.set,
            bb.binding,
            bb.kind.name(),
            b.packing.name(),
            size_text(b)
        );
        members_table(&mut out, b);
    }
    if !layout.spec_constants.is_empty() {
        let _ = writeln!(out, "\nspecialization constants");
        let mut rows = vec![row(&["id", "type", "default", "name"])];
        for s in layout.spec_constants.iter() {
            rows.push(vec![
                s.id.to_string(),
                s.ty.to_string(),
                spec_value_text(&s.default),
                s.name.to_string(),
            ]);
        }
        table(&mut out, &rows, "  ");
    }
    out
}

/// "48 bytes", or "16 + 32n bytes" for a block ending in a runtime array of 32-byte elements.
fn size_text(b: &Block) -> String {
    let runtime = b
        .members
        .iter()
        .find(|m| m.size == 0 && m.ty.ends_with("[]"))
        .map(|m| m.array_stride);
    match (b.size, runtime) {
        (_, None) => format!("{} bytes", b.size),
        (0, Some(stride)) => format!("{stride}n bytes"),
        (size, Some(stride)) => format!("{size} + {stride}n bytes"),
    }
}

/// A specialization constant's default as GLSL would write it.
pub fn spec_value_text(v: &SpecValue) -> String {
    match v {
        SpecValue::Bool(b) => b.to_string(),
        SpecValue::Int(i) => i.to_string(),
        SpecValue::Uint(u) => u.to_string(),
        SpecValue::Float(f) => format!("{f:?}"),
    }
}

fn members_table(out: &mut String, block: &Block) {
    let mut rows = vec![row(&["offset", "size", "stride", "type", "name"])];
    member_rows(&mut rows, &block.members, 0, "");
    table(out, &rows, "  ");
}

/// Nested struct members follow their parent, indented, with offsets from the block's start
/// (the first element's, for arrays of structs).
fn member_rows(rows: &mut Vec<Vec<String>>, members: &[Member], base: u32, indent: &str) {
    for m in members {
        let stride = match (m.array_stride, m.matrix_stride) {
            (0, 0) => String::new(),
            (0, s) => format!(
                "{s} (column{})",
                if m.row_major { ", row-major" } else { "" }
            ),
            (a, _) => a.to_string(),
        };
        let size = match m.size {
            0 => "runtime".to_owned(),
            n => n.to_string(),
        };
        rows.push(vec![
            (base + m.offset).to_string(),
            size,
            stride,
            m.ty.to_string(),
            format!("{indent}{}", m.name),
        ]);
        member_rows(rows, &m.members, base + m.offset, &format!("{indent}  "));
    }
}

fn row(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|c| c.to_string()).collect()
}

/// Left-aligned columns, two spaces apart, no trailing blanks.
fn table(out: &mut String, rows: &[Vec<String>], indent: &str) {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..columns)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in rows {
        let mut line = indent.to_owned();
        for (c, cell) in r.iter().enumerate() {
            let _ = write!(line, "{cell:width$}  ", width = widths[c]);
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
}
