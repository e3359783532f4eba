//! A pipeline's layout from the layouts of its stages.

use std::borrow::Cow;
use std::collections::BTreeMap;

use crate::types::byte_range;
use crate::{
    stage, Binding, Block, BoundBlock, Declared, Layout, Member, PushConstants, PushRange,
    ReflectError, SpecConstant,
};

/// The first compute stage's file, workgroup size and spec ids.
type Workgroup<'a> = (&'a str, [u32; 3], [Option<u32>; 3]);

/// Unions the stages' layouts. `modules` pairs each layout with the file it came from, for errors.
pub fn merge(modules: &[(&str, &Layout)]) -> Result<Layout, ReflectError> {
    let mut stages = 0;
    let mut bindings = BindingUnion::default();
    let mut push: Option<(u32, BlockUnion)> = None;
    let mut ranges: Vec<PushRange> = Vec::new();
    let mut blocks: BTreeMap<(u32, u32), (BoundBlock, BlockUnion)> = BTreeMap::new();
    let mut specs: BTreeMap<u32, (SpecConstant, &str)> = BTreeMap::new();
    let mut declared: BTreeMap<(u32, u32), Declared> = BTreeMap::new();
    let mut workgroup: Option<Workgroup> = None;

    for &(file, layout) in modules {
        stages |= layout.stages;
        for b in layout.bindings.iter() {
            bindings.add(file, b)?;
        }
        if let Some(pc) = &layout.push_constants {
            match &mut push {
                Some((push_stages, union)) => {
                    *push_stages |= pc.stages;
                    union.add("push constants", file, &pc.block)?;
                }
                None => push = Some((pc.stages, BlockUnion::new(file, &pc.block))),
            }
        }
        for r in layout.push_constant_ranges.iter() {
            add_range(&mut ranges, *r);
        }
        for bb in layout.blocks.iter() {
            match blocks.get_mut(&(bb.set, bb.binding)) {
                Some((_, union)) => {
                    let what = format!("block at set {}, binding {}", bb.set, bb.binding);
                    union.add(&what, file, &bb.block)?;
                }
                None => {
                    let union = BlockUnion::new(file, &bb.block);
                    blocks.insert((bb.set, bb.binding), (bb.clone(), union));
                }
            }
        }
        for s in layout.spec_constants.iter() {
            add_spec(&mut specs, file, s)?;
        }
        for d in layout.declared.iter() {
            declared
                .entry((d.set, d.binding))
                .or_insert_with(|| d.clone());
        }
        if layout.workgroup_size != [0; 3] {
            match workgroup {
                Some((first_file, first_size, _)) if first_size != layout.workgroup_size => {
                    return Err(ReflectError::WorkgroupConflict {
                        first_file: first_file.to_owned(),
                        first_size,
                        second_file: file.to_owned(),
                        second_size: layout.workgroup_size,
                    })
                }
                Some(_) => {}
                None => workgroup = Some((file, layout.workgroup_size, layout.workgroup_spec_ids)),
            }
        }
    }

    let push_constants = push.map(|(stages, union)| {
        let block = union.finish();
        PushConstants {
            stages,
            size: block.size,
            block,
        }
    });
    ranges.sort_by_key(|r| stage_order(r.stages));
    let blocks = blocks
        .into_values()
        .map(|(bound, union)| BoundBlock {
            block: union.finish(),
            ..bound
        })
        .collect::<Vec<_>>();
    Ok(Layout {
        stages,
        bindings: Cow::Owned(bindings.finish()),
        push_constants,
        push_constant_ranges: Cow::Owned(ranges),
        blocks: Cow::Owned(blocks),
        spec_constants: Cow::Owned(specs.into_values().map(|(s, _)| s).collect()),
        workgroup_size: workgroup.map_or([0; 3], |(_, size, _)| size),
        workgroup_spec_ids: workgroup.map_or([None; 3], |(_, _, ids)| ids),
        declared: Cow::Owned(declared.into_values().collect()),
    })
}

/// Two modules of one stage (two miss shaders, say) share that stage's range: their union.
fn add_range(ranges: &mut Vec<PushRange>, r: PushRange) {
    match ranges.iter_mut().find(|seen| seen.stages == r.stages) {
        Some(seen) => {
            let end = (seen.offset + seen.size).max(r.offset + r.size);
            seen.offset = seen.offset.min(r.offset);
            seen.size = end - seen.offset;
        }
        None => ranges.push(r),
    }
}

fn stage_order(bits: u32) -> usize {
    stage::NAMES
        .iter()
        .position(|(bit, _)| bits & bit != 0)
        .unwrap_or(usize::MAX)
}

/// One constant id is one value in VkSpecializationInfo, so every stage must agree on its type
/// and default; names may differ, as with bindings.
fn add_spec<'a>(
    specs: &mut BTreeMap<u32, (SpecConstant, &'a str)>,
    file: &'a str,
    s: &SpecConstant,
) -> Result<(), ReflectError> {
    let Some((first, first_file)) = specs.get(&s.id) else {
        specs.insert(s.id, (s.clone(), file));
        return Ok(());
    };
    if first.ty != s.ty || first.default != s.default {
        return Err(ReflectError::SpecConflict {
            id: s.id,
            first_file: first_file.to_string(),
            first_name: first.name.to_string(),
            first_desc: describe_spec(first),
            second_file: file.to_owned(),
            second_name: s.name.to_string(),
            second_desc: describe_spec(s),
        });
    }
    Ok(())
}

fn describe_spec(s: &SpecConstant) -> String {
    format!("{} = {}", s.ty, crate::spec_value_text(&s.default))
}

/// Bindings keyed by (set, binding), remembering which file (and stage) first declared each for
/// errors. Also used within one module, where two variables may alias one binding.
#[derive(Default)]
pub(crate) struct BindingUnion<'a> {
    entries: BTreeMap<(u32, u32), (Binding, &'a str, u32)>,
}

impl<'a> BindingUnion<'a> {
    /// The same binding under another name is fine (each file names it its own way); another
    /// descriptor kind, count or image format is not, as one VkDescriptorSetLayout must serve
    /// every stage.
    pub fn add(&mut self, file: &'a str, b: &Binding) -> Result<(), ReflectError> {
        let Some((first, first_file, first_stages)) = self.entries.get_mut(&(b.set, b.binding))
        else {
            self.entries
                .insert((b.set, b.binding), (b.clone(), file, b.stages));
            return Ok(());
        };
        if first.kind != b.kind || first.count != b.count || first.format != b.format {
            return Err(ReflectError::BindingConflict {
                set: b.set,
                binding: b.binding,
                first_file: first_file.to_string(),
                first_stage: stage::names(*first_stages).join("+"),
                first_name: first.name.to_string(),
                first_desc: describe(first),
                second_file: file.to_owned(),
                second_stage: stage::names(b.stages).join("+"),
                second_name: b.name.to_string(),
                second_desc: describe(b),
            });
        }
        first.stages |= b.stages;
        first.access = first.access.union(b.access);
        Ok(())
    }

    /// Sorted by (set, binding), as `Layout::bindings` promises.
    pub fn finish(self) -> Vec<Binding> {
        self.entries.into_values().map(|(b, _, _)| b).collect()
    }
}

fn describe(b: &Binding) -> String {
    let kind = b.kind.name();
    let kind = if b.format.is_empty() {
        kind.to_owned()
    } else {
        format!("{kind} {}", b.format)
    };
    match b.count {
        0 => format!("runtime-sized array of {kind}"),
        1 => kind,
        n => format!("array of {n} {kind}"),
    }
}

/// A block seen by several stages. Members are unioned by name because stages may declare different
/// subsets of a shared block (a prefix, say), and the host-side struct must cover them all.
struct BlockUnion<'a> {
    name: Cow<'static, str>,
    packing: crate::Packing,
    members: Vec<(Member, &'a str)>,
}

impl<'a> BlockUnion<'a> {
    fn new(file: &'a str, block: &Block) -> Self {
        BlockUnion {
            name: block.name.clone(),
            packing: block.packing,
            members: block.members.iter().map(|m| (m.clone(), file)).collect(),
        }
    }

    fn add(&mut self, what: &str, file: &'a str, block: &Block) -> Result<(), ReflectError> {
        for m in block.members.iter() {
            match self.members.iter().find(|(seen, _)| seen.name == m.name) {
                Some((seen, seen_file)) if seen != m => {
                    return Err(ReflectError::MemberConflict {
                        what: what.to_owned(),
                        member: m.name.to_string(),
                        first_file: seen_file.to_string(),
                        first_offset: seen.offset,
                        first_ty: seen.ty.to_string(),
                        second_file: file.to_owned(),
                        second_offset: m.offset,
                        second_ty: m.ty.to_string(),
                    })
                }
                Some(_) => {}
                None => {
                    let overlaps = |seen: &Member| {
                        m.offset < seen.offset.saturating_add(seen.size.max(1))
                            && seen.offset < m.offset.saturating_add(m.size.max(1))
                    };
                    if let Some((seen, seen_file)) = self.members.iter().find(|(s, _)| overlaps(s))
                    {
                        return Err(ReflectError::MemberOverlap {
                            what: what.to_owned(),
                            first_file: seen_file.to_string(),
                            first_member: seen.name.to_string(),
                            first_offset: seen.offset,
                            first_size: seen.size,
                            second_file: file.to_owned(),
                            second_member: m.name.to_string(),
                            second_offset: m.offset,
                            second_size: m.size,
                        });
                    }
                    self.members.push((m.clone(), file))
                }
            }
        }
        Ok(())
    }

    fn finish(self) -> Block {
        let mut members: Vec<Member> = self.members.into_iter().map(|(m, _)| m).collect();
        members.sort_by_key(|m| m.offset);
        Block {
            name: self.name,
            size: byte_range(&members),
            packing: self.packing,
            members: Cow::Owned(members),
        }
    }
}
