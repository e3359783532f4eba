//! vkrt's binding convention (shaders_glsl/lib/bindings.glsl), checked at build time so that a
//! violation is a compile error naming the shader rather than a validation-layer error at run time.

use crate::{set, Layout, ReflectError};

/// The push-constant size every Vulkan implementation guarantees (`maxPushConstantsSize`).
pub const MAX_PUSH_CONSTANTS_SIZE: u32 = 128;

/// `file` names the module or pipeline in error messages.
pub fn check_conventions(layout: &Layout, file: &str) -> Result<(), ReflectError> {
    for b in layout.bindings.iter() {
        if b.set >= set::COUNT {
            return Err(ReflectError::SetOutOfRange {
                file: file.to_owned(),
                set: b.set,
                binding: b.binding,
                name: b.name.to_string(),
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
        let last = layout
            .bindings
            .iter()
            .filter(|b| b.set == runtime.set)
            .map(|b| b.binding)
            .max()
            .unwrap_or(runtime.binding);
        if last != runtime.binding {
            return Err(ReflectError::RuntimeArrayNotLast {
                file: file.to_owned(),
                set: runtime.set,
                binding: runtime.binding,
                name: runtime.name.to_string(),
                last,
            });
        }
    }
    Ok(())
}
