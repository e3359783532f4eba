//! A minimal scan of the raw SPIR-V words, for the facts spirq 1.3 does not expose: variable ids
//! with their storage class and decorations (for `uses`), and the `WorkgroupSize` built-in with
//! the default values of its specialization constants.

use std::collections::HashMap;

use crate::ReflectError;

const MAGIC: u32 = 0x0723_0203;
const HEADER_WORDS: usize = 5;

mod op {
    pub const ENTRY_POINT: u32 = 15;
    pub const EXECUTION_MODE: u32 = 16;
    pub const CONSTANT: u32 = 43;
    pub const CONSTANT_COMPOSITE: u32 = 44;
    pub const SPEC_CONSTANT: u32 = 50;
    pub const SPEC_CONSTANT_COMPOSITE: u32 = 51;
    pub const FUNCTION: u32 = 54;
    pub const VARIABLE: u32 = 59;
    pub const DECORATE: u32 = 71;
    pub const EXECUTION_MODE_ID: u32 = 331;
}

mod decoration {
    pub const BUILT_IN: u32 = 11;
    pub const BINDING: u32 = 33;
    pub const DESCRIPTOR_SET: u32 = 34;
}

pub(crate) mod storage_class {
    pub const UNIFORM_CONSTANT: u32 = 0;
    pub const UNIFORM: u32 = 2;
    pub const PUSH_CONSTANT: u32 = 9;
    pub const STORAGE_BUFFER: u32 = 12;
}

pub(crate) mod exec_mode {
    pub const LOCAL_SIZE: u32 = 17;
    pub const LOCAL_SIZE_ID: u32 = 38;
}

const BUILT_IN_WORKGROUP_SIZE: u32 = 25;

pub(crate) struct EntryPointDecl {
    pub func: u32,
}

pub(crate) struct ExecModeDecl {
    pub func: u32,
    pub mode: u32,
    /// Literals for `OpExecutionMode`, constant ids for `OpExecutionModeId`.
    pub operands: Vec<u32>,
}

#[derive(Default)]
pub(crate) struct Scan {
    pub entry_points: Vec<EntryPointDecl>,
    pub exec_modes: Vec<ExecModeDecl>,
    /// Storage class of every global `OpVariable`.
    pub storage_class: HashMap<u32, u32>,
    pub descriptor_set: HashMap<u32, u32>,
    pub binding: HashMap<u32, u32>,
    pub built_in: HashMap<u32, u32>,
    /// Low word of every scalar `OpConstant`/`OpSpecConstant` (a spec constant's is its default).
    pub scalars: HashMap<u32, u32>,
    pub composites: HashMap<u32, Vec<u32>>,
    /// Word index of the first function body.
    pub functions_start: usize,
}

impl Scan {
    pub fn new(spirv: &[u32], file: &str) -> Result<Scan, ReflectError> {
        let malformed = |reason: String| ReflectError::Malformed {
            file: file.to_owned(),
            reason,
        };
        if spirv.len() < HEADER_WORDS {
            return Err(malformed(format!(
                "{} words is shorter than the header",
                spirv.len()
            )));
        }
        if spirv[0] != MAGIC {
            return Err(malformed(format!("magic number is {:#010x}", spirv[0])));
        }
        let mut scan = Scan::default();
        let mut at = HEADER_WORDS;
        while at < spirv.len() {
            let opcode = spirv[at] & 0xffff;
            let count = (spirv[at] >> 16) as usize;
            if count == 0 || at + count > spirv.len() {
                return Err(malformed(format!(
                    "instruction at word {at} has a bad length"
                )));
            }
            // Every declaration this scan wants precedes the first function body.
            if opcode == op::FUNCTION {
                break;
            }
            scan.record(opcode, &spirv[at + 1..at + count]);
            at += count;
        }
        scan.functions_start = at;
        Ok(scan)
    }

    /// Instructions too short for their opcode are skipped: spirq reports those properly.
    fn record(&mut self, opcode: u32, operands: &[u32]) {
        match (opcode, operands) {
            // The interface list is no help in finding used resources: glslang lists every global
            // it emits there, including resources it declares but never uses.
            (op::ENTRY_POINT, [_model, func, ..]) => {
                self.entry_points.push(EntryPointDecl { func: *func });
            }
            (op::EXECUTION_MODE | op::EXECUTION_MODE_ID, [func, mode, rest @ ..]) => {
                self.exec_modes.push(ExecModeDecl {
                    func: *func,
                    mode: *mode,
                    operands: rest.to_vec(),
                });
            }
            (op::VARIABLE, [_ty, id, class, ..]) => {
                self.storage_class.insert(*id, *class);
            }
            (op::DECORATE, [id, deco, value, ..]) => {
                let map = match *deco {
                    decoration::DESCRIPTOR_SET => &mut self.descriptor_set,
                    decoration::BINDING => &mut self.binding,
                    decoration::BUILT_IN => &mut self.built_in,
                    _ => return,
                };
                map.insert(*id, *value);
            }
            (op::CONSTANT | op::SPEC_CONSTANT, [_ty, id, value, ..]) => {
                self.scalars.insert(*id, *value);
            }
            (op::CONSTANT_COMPOSITE | op::SPEC_CONSTANT_COMPOSITE, [_ty, id, parts @ ..]) => {
                self.composites.insert(*id, parts.to_vec());
            }
            _ => {}
        }
    }

    /// (set, binding) of a descriptor variable; missing decorations default to 0, as in spirq.
    pub fn descriptor_binding(&self, var: u32) -> Option<(u32, u32)> {
        use storage_class::*;
        match self.storage_class.get(&var)? {
            &(UNIFORM_CONSTANT | UNIFORM | STORAGE_BUFFER) => Some((
                self.descriptor_set.get(&var).copied().unwrap_or(0),
                self.binding.get(&var).copied().unwrap_or(0),
            )),
            _ => None,
        }
    }

    /// The id of the constant decorated `BuiltIn WorkgroupSize`, if any.
    pub fn workgroup_size_builtin(&self) -> Option<u32> {
        self.built_in
            .iter()
            .find(|(id, built_in)| {
                **built_in == BUILT_IN_WORKGROUP_SIZE && self.composites.contains_key(id)
            })
            .map(|(id, _)| *id)
    }
}
