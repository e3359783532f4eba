//! A pipeline's layout from the layouts of its stages.

use std::borrow::Cow;
use std::collections::BTreeMap;

use crate::types::byte_range;
use crate::{Binding, Block, BoundBlock, Layout, Member, PushConstants, ReflectError};

/// Unions the stages' layouts. `modules` pairs each layout with the file it came from, for errors.
pub fn merge(modules: &[(&str, &Layout)]) -> Result<Layout, ReflectError> {
    let mut stages = 0;
    let mut bindings = BindingUnion::default();
    let mut push: Option<(u32, BlockUnion)> = None;
    let mut uniforms: BTreeMap<(u32, u32), BlockUnion> = BTreeMap::new();
    let mut workgroup: Option<(&str, [u32; 3])> = None;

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
        for ub in layout.uniform_blocks.iter() {
            match uniforms.get_mut(&(ub.set, ub.binding)) {
                Some(union) => {
                    let what = format!("uniform block at set {}, binding {}", ub.set, ub.binding);
                    union.add(&what, file, &ub.block)?;
                }
                None => {
                    uniforms.insert((ub.set, ub.binding), BlockUnion::new(file, &ub.block));
                }
            }
        }
        if layout.workgroup_size != [0; 3] {
            match workgroup {
                Some((first_file, first_size)) if first_size != layout.workgroup_size => {
                    return Err(ReflectError::WorkgroupConflict {
                        first_file: first_file.to_owned(),
                        first_size,
                        second_file: file.to_owned(),
                        second_size: layout.workgroup_size,
                    })
                }
                Some(_) => {}
                None => workgroup = Some((file, layout.workgroup_size)),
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
    let uniform_blocks = uniforms
        .into_iter()
        .map(|((set, binding), union)| BoundBlock {
            set,
            binding,
            block: union.finish(),
        })
        .collect::<Vec<_>>();
    Ok(Layout {
        stages,
        bindings: Cow::Owned(bindings.finish()),
        push_constants,
        uniform_blocks: Cow::Owned(uniform_blocks),
        workgroup_size: workgroup.map_or([0; 3], |(_, size)| size),
    })
}

/// Bindings keyed by (set, binding), remembering which file first declared each for errors.
/// Also used within one module, where two variables may alias one binding.
#[derive(Default)]
pub(crate) struct BindingUnion<'a> {
    entries: BTreeMap<(u32, u32), (Binding, &'a str)>,
}

impl<'a> BindingUnion<'a> {
    /// The same binding under another name is fine (each file names it its own way); another
    /// descriptor kind or count is not, as one VkDescriptorSetLayout must serve every stage.
    pub fn add(&mut self, file: &'a str, b: &Binding) -> Result<(), ReflectError> {
        let Some((first, first_file)) = self.entries.get_mut(&(b.set, b.binding)) else {
            self.entries.insert((b.set, b.binding), (b.clone(), file));
            return Ok(());
        };
        if first.kind != b.kind || first.count != b.count {
            return Err(ReflectError::BindingConflict {
                set: b.set,
                binding: b.binding,
                first_file: first_file.to_string(),
                first_name: first.name.to_string(),
                first_desc: describe(first),
                second_file: file.to_owned(),
                second_name: b.name.to_string(),
                second_desc: describe(b),
            });
        }
        first.stages |= b.stages;
        Ok(())
    }

    /// Sorted by (set, binding), as `Layout::bindings` promises.
    pub fn finish(self) -> Vec<Binding> {
        self.entries.into_values().map(|(b, _)| b).collect()
    }
}

fn describe(b: &Binding) -> String {
    match b.count {
        0 => format!("runtime-sized array of {:?}", b.kind),
        1 => format!("{:?}", b.kind),
        n => format!("array of {n} {:?}", b.kind),
    }
}

/// A block seen by several stages. Members are unioned by name because stages may declare different
/// subsets of a shared block (a prefix, say), and the host-side struct must cover them all.
struct BlockUnion<'a> {
    name: Cow<'static, str>,
    size: u32,
    members: Vec<(Member, &'a str)>,
}

impl<'a> BlockUnion<'a> {
    fn new(file: &'a str, block: &Block) -> Self {
        BlockUnion {
            name: block.name.clone(),
            size: block.size,
            members: block.members.iter().map(|m| (m.clone(), file)).collect(),
        }
    }

    fn add(&mut self, what: &str, file: &'a str, block: &Block) -> Result<(), ReflectError> {
        self.size = self.size.max(block.size);
        for m in block.members.iter() {
            match self.members.iter().find(|(seen, _)| seen.name == m.name) {
                Some((seen, seen_file)) if seen.offset != m.offset || seen.ty != m.ty => {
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
                None => self.members.push((m.clone(), file)),
            }
        }
        Ok(())
    }

    fn finish(self) -> Block {
        let mut members: Vec<Member> = self.members.into_iter().map(|(m, _)| m).collect();
        members.sort_by_key(|m| m.offset);
        Block {
            name: self.name,
            size: self.size.max(byte_range(&members)),
            members: Cow::Owned(members),
        }
    }
}
