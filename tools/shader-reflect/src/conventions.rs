//! vkrt's binding convention (shaders_glsl/lib/bindings.glsl), checked at build time so that a
//! violation is a compile error naming the shader rather than a validation-layer error at run time.
//!
//! - Only sets 0 (per frame), 1 (per view) and 2 (per pass) exist.
//! - Within a set, the bindings the shaders declare are numbered 0, 1, 2, ... without gaps: a gap
//!   is a binding removed in one file and not in another, or a typo, and it wastes a slot in every
//!   set layout.
//! - A runtime-sized (bindless) array is the last binding of its set (VARIABLE_DESCRIPTOR_COUNT
//!   allows nothing after it).
//! - Push constants fit the 128 bytes every device guarantees.
//!
//! Block layouts (std140/std430) are checked by reflection itself, since a block that breaks its
//! packing rules is invalid for Vulkan, convention or not (see types.rs).

use std::collections::BTreeMap;

use crate::{set, Layout, ReflectError};

/// The push-constant size every Vulkan implementation guarantees (`maxPushConstantsSize`).
pub const MAX_PUSH_CONSTANTS_SIZE: u32 = 128;

/// `file` names the module or pipeline in error messages about the pipeline as a whole; errors
/// about one declaration name the file that declared it.
pub fn check_conventions(layout: &Layout, file: &str) -> Result<(), ReflectError> {
    let declared_in = |set: u32, binding: u32| {
        layout
            .declared
            .iter()
            .find(|d| d.set == set && d.binding == binding)
            .map_or(file, |d| &d.file)
            .to_owned()
    };
    let sets = layout
        .declared
        .iter()
        .map(|d| (d.set, d.binding, &*d.name))
        .chain(layout.bindings.iter().map(|b| (b.set, b.binding, &*b.name)));
    let mut by_set: BTreeMap<u32, BTreeMap<u32, &str>> = BTreeMap::new();
    for (set, binding, name) in sets {
        if set >= set::COUNT {
            return Err(ReflectError::SetOutOfRange {
                file: declared_in(set, binding),
                set,
                binding,
                name: name.to_owned(),
            });
        }
        by_set
            .entry(set)
            .or_default()
            .entry(binding)
            .or_insert(name);
    }
    for (&set, bindings) in &by_set {
        // Bindings are sorted: the first one above its index follows a gap.
        let gap = bindings
            .iter()
            .enumerate()
            .find(|&(i, (&binding, _))| binding != i as u32);
        if let Some((missing, (&binding, name))) = gap {
            return Err(ReflectError::BindingGap {
                file: declared_in(set, binding),
                set,
                binding,
                name: name.to_string(),
                missing: missing as u32,
            });
        }
    }
    if let Some(pc) = &layout.push_constants {
        if pc.size > MAX_PUSH_CONSTANTS_SIZE {
            return Err(ReflectError::PushConstantsTooLarge {
                file: file.to_owned(),
                size: pc.size,
                limit: MAX_PUSH_CONSTANTS_SIZE,
            });
        }
    }
    // VARIABLE_DESCRIPTOR_COUNT applies only to the highest binding of a set layout.
    for runtime in layout.bindings.iter().filter(|b| b.count == 0) {
        let last = by_set
            .get(&runtime.set)
            .and_then(|b| b.keys().next_back().copied())
            .unwrap_or(runtime.binding);
        if last != runtime.binding {
            return Err(ReflectError::RuntimeArrayNotLast {
                file: declared_in(runtime.set, runtime.binding),
                set: runtime.set,
                binding: runtime.binding,
                name: runtime.name.to_string(),
                last,
            });
        }
    }
    Ok(())
}
