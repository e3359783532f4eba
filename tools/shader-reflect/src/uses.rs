//! Which global variables an entry point statically uses.
//!
//! spirq's own answer (`ref_all_rscs(false)`) only counts `OpLoad`/`OpStore`/atomics through
//! `OpAccessChain`, so it misses a storage image used only by `imageAtomicAdd`
//! (`OpImageTexelPointer`), a buffer used only by `.length()` (`OpArrayLength`), and a texture
//! passed to a helper function (`OpFunctionCall` with a pointer argument). Leaving any of those
//! out of a descriptor set layout is a validation error, so this follows every instruction that
//! takes a pointer, through the call graph from the entry point.

use std::collections::{HashMap, HashSet};

use crate::words::Scan;

mod op {
    pub const FUNCTION: u32 = 54;
    pub const FUNCTION_CALL: u32 = 57;
    pub const IMAGE_TEXEL_POINTER: u32 = 60;
    pub const LOAD: u32 = 61;
    pub const STORE: u32 = 62;
    pub const COPY_MEMORY: u32 = 63;
    pub const COPY_MEMORY_SIZED: u32 = 64;
    pub const ACCESS_CHAIN: u32 = 65;
    pub const IN_BOUNDS_ACCESS_CHAIN: u32 = 66;
    pub const PTR_ACCESS_CHAIN: u32 = 67;
    pub const ARRAY_LENGTH: u32 = 68;
    pub const COPY_OBJECT: u32 = 83;
    pub const ATOMIC_STORE: u32 = 228;
    pub const ATOMIC_FLAG_CLEAR: u32 = 319;
}

/// Opcodes whose pointer operand is word 3, after result type and result id.
fn pointer_at_word_3(opcode: u32) -> bool {
    matches!(
        opcode,
        op::LOAD | op::ARRAY_LENGTH | 227
            ..=242   // OpAtomicLoad .. OpAtomicXor, except OpAtomicStore (228) handled apart
            | 318         // OpAtomicFlagTestAndSet
            | 5614 | 5615 // OpAtomicFMinEXT, OpAtomicFMaxEXT
            | 6035 // OpAtomicFAddEXT
    ) && opcode != op::ATOMIC_STORE
}

#[derive(Default)]
struct Function {
    /// Pointer ids used, before resolving access chains.
    pointers: Vec<u32>,
    callees: Vec<u32>,
}

/// Ids of the global variables the function `entry` (transitively) uses.
pub(crate) fn used_globals(spirv: &[u32], scan: &Scan, entry: u32) -> HashSet<u32> {
    let mut functions: HashMap<u32, Function> = HashMap::new();
    // Derived pointer -> the pointer it was derived from; ids are unique module-wide.
    let mut derived: HashMap<u32, u32> = HashMap::new();
    let mut current: Option<u32> = None;

    let mut at = scan.functions_start;
    while let Some(&head) = spirv.get(at) {
        let count = ((head >> 16) as usize).max(1);
        let Some(words) = spirv.get(at..at + count) else {
            break;
        };
        at += count;
        let opcode = head & 0xffff;
        if opcode == op::FUNCTION {
            current = words.get(2).copied();
            continue;
        }
        let Some(func) = current.map(|id| functions.entry(id).or_default()) else {
            continue;
        };
        match opcode {
            op::ACCESS_CHAIN
            | op::IN_BOUNDS_ACCESS_CHAIN
            | op::PTR_ACCESS_CHAIN
            | op::IMAGE_TEXEL_POINTER
            | op::COPY_OBJECT => {
                if let [_, _, result, base, ..] = words {
                    derived.insert(*result, *base);
                }
            }
            op::STORE | op::ATOMIC_STORE | op::ATOMIC_FLAG_CLEAR => {
                func.pointers.extend(words.get(1));
            }
            op::COPY_MEMORY | op::COPY_MEMORY_SIZED => {
                func.pointers.extend(words.get(1..3).unwrap_or_default());
            }
            op::FUNCTION_CALL => {
                if let [_, _, _, callee, args @ ..] = words {
                    func.callees.push(*callee);
                    // A pointer argument counts as a use even if the callee ignores it: cheaper
                    // than tracking parameters, and a resource passed around is meant to be used.
                    func.pointers.extend(args);
                }
            }
            _ if pointer_at_word_3(opcode) => func.pointers.extend(words.get(3)),
            _ => {}
        }
    }

    let mut used = HashSet::new();
    let mut visited = HashSet::new();
    let mut stack = vec![entry];
    while let Some(id) = stack.pop() {
        if !visited.insert(id) {
            continue;
        }
        let Some(func) = functions.get(&id) else {
            continue;
        };
        stack.extend(&func.callees);
        for &pointer in &func.pointers {
            let mut base = pointer;
            // Bounded, in case malformed SPIR-V derives a pointer from itself.
            for _ in 0..derived.len() {
                match derived.get(&base) {
                    Some(&b) => base = b,
                    None => break,
                }
            }
            if scan.storage_class.contains_key(&base) {
                used.insert(base);
            }
        }
    }
    used
}
