//! `Layout` -> Rust source that rebuilds it, for build.rs to emit as `static` data. Everything is
//! const-constructible (`Cow::Borrowed`, literals, `stage` constants) and fully qualified, so the
//! text can be pasted anywhere: `pub static X: ::shader_reflect::Layout = <text>;`.

use std::fmt::Write;

use crate::{stage, Binding, Block, BoundBlock, Layout, Member, PushConstants};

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
    out.open(&format!("uniform_blocks: {COW}(&["));
    for ub in layout.uniform_blocks.iter() {
        bound_block(&mut out, ub);
    }
    out.close("]),");
    let [x, y, z] = layout.workgroup_size;
    out.line(&format!("workgroup_size: [{x}, {y}, {z}],"));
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
    out.close("},");
}

fn push_constants(out: &mut Out, pc: &PushConstants) {
    out.open("push_constants: ::core::option::Option::Some(::shader_reflect::PushConstants {");
    out.line(&format!("stages: {},", stages(pc.stages)));
    out.line(&format!("size: {},", pc.size));
    block(out, "block: ", &pc.block);
    out.close("}),");
}

fn bound_block(out: &mut Out, ub: &BoundBlock) {
    out.open("::shader_reflect::BoundBlock {");
    out.line(&format!("set: {},", ub.set));
    out.line(&format!("binding: {},", ub.binding));
    block(out, "block: ", &ub.block);
    out.close("},");
}

fn block(out: &mut Out, field: &str, b: &Block) {
    out.open(&format!("{field}::shader_reflect::Block {{"));
    out.line(&format!("name: {COW}({:?}),", b.name));
    out.line(&format!("size: {},", b.size));
    out.open(&format!("members: {COW}(&["));
    for m in b.members.iter() {
        member(out, m);
    }
    out.close("]),");
    out.close("},");
}

fn member(out: &mut Out, m: &Member) {
    out.line(&format!(
        "::shader_reflect::Member {{ name: {COW}({:?}), offset: {}, size: {}, ty: {COW}({:?}) }},",
        m.name, m.offset, m.size, m.ty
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
    use std::borrow::Cow;

    use super::*;
    use crate::DescriptorKind;

    #[test]
    fn known_layout_gives_expected_text() {
        let layout = Layout {
            stages: stage::RAYGEN | stage::MISS,
            bindings: Cow::Owned(vec![Binding {
                set: 0,
                binding: 0,
                name: Cow::Owned("tl\"as".to_owned()),
                kind: DescriptorKind::AccelerationStructure,
                count: 1,
                stages: stage::RAYGEN,
            }]),
            push_constants: Some(PushConstants {
                stages: stage::RAYGEN | stage::MISS,
                size: 4,
                block: Block {
                    name: Cow::Borrowed("Push"),
                    size: 4,
                    members: Cow::Owned(vec![Member {
                        name: Cow::Borrowed("frame"),
                        offset: 0,
                        size: 4,
                        ty: Cow::Borrowed("uint"),
                    }]),
                },
            }),
            uniform_blocks: Cow::Borrowed(&[]),
            workgroup_size: [0, 0, 0],
        };
        let expected = r#"::shader_reflect::Layout {
    stages: ::shader_reflect::stage::RAYGEN | ::shader_reflect::stage::MISS,
    bindings: ::std::borrow::Cow::Borrowed(&[
        ::shader_reflect::Binding {
            set: 0,
            binding: 0,
            name: ::std::borrow::Cow::Borrowed("tl\"as"),
            kind: ::shader_reflect::DescriptorKind::AccelerationStructure,
            count: 1,
            stages: ::shader_reflect::stage::RAYGEN,
        },
    ]),
    push_constants: ::core::option::Option::Some(::shader_reflect::PushConstants {
        stages: ::shader_reflect::stage::RAYGEN | ::shader_reflect::stage::MISS,
        size: 4,
        block: ::shader_reflect::Block {
            name: ::std::borrow::Cow::Borrowed("Push"),
            size: 4,
            members: ::std::borrow::Cow::Borrowed(&[
                ::shader_reflect::Member { name: ::std::borrow::Cow::Borrowed("frame"), offset: 0, size: 4, ty: ::std::borrow::Cow::Borrowed("uint") },
            ]),
        },
    }),
    uniform_blocks: ::std::borrow::Cow::Borrowed(&[
    ]),
    workgroup_size: [0, 0, 0],
}
"#;
        assert_eq!(to_rust(&layout), expected);
    }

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
