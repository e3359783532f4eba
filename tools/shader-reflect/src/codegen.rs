//! `Layout` -> Rust source that rebuilds it, for build.rs to emit as `static` data. Everything is
//! const-constructible (`Cow::Borrowed`, literals, `stage` constants) and fully qualified, so the
//! text can be pasted anywhere: `pub static X: ::shader_reflect::Layout = <text>;`.

use std::fmt::Write;

use crate::{
    stage, Binding, Block, BoundBlock, Layout, Member, PushConstants, SpecConstant, SpecValue,
};

const COW: &str = "::std::borrow::Cow::Borrowed";

pub fn to_rust(layout: &Layout) -> String {
    let mut out = Out::default();
    out.open("::shader_reflect::Layout {");
    out.line(&format!("stages: {},", stages(layout.stages)));
    out.open(&format!("bindings: {COW}(&["));
    for b in layout.bindings.iter() {
        binding(&mut out, b);
    }
    out.close("]),");
    match &layout.push_constants {
        Some(pc) => push_constants(&mut out, pc),
        None => out.line("push_constants: ::core::option::Option::None,"),
    }
    out.open(&format!("push_constant_ranges: {COW}(&["));
    for r in layout.push_constant_ranges.iter() {
        out.line(&format!(
            "::shader_reflect::PushRange {{ stages: {}, offset: {}, size: {} }},",
            stages(r.stages),
            r.offset,
            r.size
        ));
    }
    out.close("]),");
    out.open(&format!("blocks: {COW}(&["));
    for bb in layout.blocks.iter() {
        bound_block(&mut out, bb);
    }
    out.close("]),");
    out.open(&format!("spec_constants: {COW}(&["));
    for s in layout.spec_constants.iter() {
        spec_constant(&mut out, s);
    }
    out.close("]),");
    let [x, y, z] = layout.workgroup_size;
    out.line(&format!("workgroup_size: [{x}, {y}, {z}],"));
    let ids = layout.workgroup_spec_ids.map(|id| match id {
        Some(id) => format!("::core::option::Option::Some({id})"),
        None => "::core::option::Option::None".to_owned(),
    });
    out.line(&format!("workgroup_spec_ids: [{}],", ids.join(", ")));
    out.open(&format!("declared: {COW}(&["));
    for d in layout.declared.iter() {
        out.line(&format!(
            "::shader_reflect::Declared {{ set: {}, binding: {}, name: {COW}({:?}), file: {COW}({:?}) }},",
            d.set, d.binding, d.name, d.file
        ));
    }
    out.close("]),");
    out.close("}");
    out.text
}

fn binding(out: &mut Out, b: &Binding) {
    out.open("::shader_reflect::Binding {");
    out.line(&format!("set: {},", b.set));
    out.line(&format!("binding: {},", b.binding));
    out.line(&format!("name: {COW}({:?}),", b.name));
    // The variants derive Debug, which prints exactly the variant name.
    out.line(&format!(
        "kind: ::shader_reflect::DescriptorKind::{:?},",
        b.kind
    ));
    out.line(&format!("count: {},", b.count));
    out.line(&format!("stages: {},", stages(b.stages)));
    out.line(&format!(
        "access: ::shader_reflect::Access::{:?},",
        b.access
    ));
    out.line(&format!("format: {COW}({:?}),", b.format));
    out.close("},");
}

fn push_constants(out: &mut Out, pc: &PushConstants) {
    out.open("push_constants: ::core::option::Option::Some(::shader_reflect::PushConstants {");
    out.line(&format!("stages: {},", stages(pc.stages)));
    out.line(&format!("size: {},", pc.size));
    block(out, "block: ", &pc.block);
    out.close("}),");
}

fn bound_block(out: &mut Out, bb: &BoundBlock) {
    out.open("::shader_reflect::BoundBlock {");
    out.line(&format!("set: {},", bb.set));
    out.line(&format!("binding: {},", bb.binding));
    out.line(&format!("variable: {COW}({:?}),", bb.variable));
    out.line(&format!(
        "kind: ::shader_reflect::DescriptorKind::{:?},",
        bb.kind
    ));
    block(out, "block: ", &bb.block);
    out.close("},");
}

fn block(out: &mut Out, field: &str, b: &Block) {
    out.open(&format!("{field}::shader_reflect::Block {{"));
    out.line(&format!("name: {COW}({:?}),", b.name));
    out.line(&format!("size: {},", b.size));
    out.line(&format!(
        "packing: ::shader_reflect::Packing::{:?},",
        b.packing
    ));
    members(out, &b.members);
    out.close("},");
}

fn members(out: &mut Out, members: &[Member]) {
    if members.is_empty() {
        out.line(&format!("members: {COW}(&[]),"));
        return;
    }
    out.open(&format!("members: {COW}(&["));
    for m in members {
        member(out, m);
    }
    out.close("]),");
}

fn member(out: &mut Out, m: &Member) {
    let head = format!(
        "::shader_reflect::Member {{ name: {COW}({:?}), offset: {}, size: {}, ty: {COW}({:?}), \
         array_stride: {}, matrix_stride: {}, row_major: {},",
        m.name, m.offset, m.size, m.ty, m.array_stride, m.matrix_stride, m.row_major
    );
    if m.members.is_empty() {
        out.line(&format!("{head} members: {COW}(&[]) }},"));
    } else {
        out.open(&head);
        members(out, &m.members);
        out.close("},");
    }
}

fn spec_constant(out: &mut Out, s: &SpecConstant) {
    let default = match s.default {
        SpecValue::Bool(b) => format!("Bool({b})"),
        SpecValue::Int(i) => format!("Int({i})"),
        SpecValue::Uint(u) => format!("Uint({u})"),
        // `{:?}` keeps a decimal point (1.0, not 1) and round-trips every f64.
        SpecValue::Float(f) => format!("Float({f:?})"),
    };
    out.line(&format!(
        "::shader_reflect::SpecConstant {{ id: {}, name: {COW}({:?}), ty: {COW}({:?}), default: ::shader_reflect::SpecValue::{default} }},",
        s.id, s.name, s.ty
    ));
}

/// `stage::RAYGEN | stage::MISS` rather than `2304`, so the generated file reads well.
fn stages(bits: u32) -> String {
    const NAMES: [(u32, &str); 9] = [
        (stage::VERTEX, "VERTEX"),
        (stage::FRAGMENT, "FRAGMENT"),
        (stage::COMPUTE, "COMPUTE"),
        (stage::RAYGEN, "RAYGEN"),
        (stage::ANY_HIT, "ANY_HIT"),
        (stage::CLOSEST_HIT, "CLOSEST_HIT"),
        (stage::MISS, "MISS"),
        (stage::INTERSECTION, "INTERSECTION"),
        (stage::CALLABLE, "CALLABLE"),
    ];
    let mut parts: Vec<String> = NAMES
        .iter()
        .filter(|(bit, _)| bits & bit != 0)
        .map(|(_, name)| format!("::shader_reflect::stage::{name}"))
        .collect();
    let unknown = NAMES.iter().fold(bits, |rest, (bit, _)| rest & !bit);
    if unknown != 0 || parts.is_empty() {
        parts.push(format!("{unknown:#x}"));
    }
    parts.join(" | ")
}

#[derive(Default)]
struct Out {
    text: String,
    depth: usize,
}

impl Out {
    fn line(&mut self, s: &str) {
        // Writing to a String cannot fail.
        let _ = writeln!(self.text, "{:width$}{s}", "", width = self.depth * 4);
    }
    fn open(&mut self, s: &str) {
        self.line(s);
        self.depth += 1;
    }
    fn close(&mut self, s: &str) {
        self.depth -= 1;
        self.line(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stage_bits_are_named() {
        assert_eq!(stages(0), "0x0");
        assert_eq!(stages(stage::COMPUTE), "::shader_reflect::stage::COMPUTE");
        assert_eq!(
            stages(stage::VERTEX | 0x40),
            "::shader_reflect::stage::VERTEX | 0x40"
        );
    }
}
