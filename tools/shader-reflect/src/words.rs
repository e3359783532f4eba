//! A minimal scan of the raw SPIR-V words, for the facts spirq 1.3 does not expose: variable ids
//! with their storage class and decorations (for `uses`), and the `WorkgroupSize` built-in with
//! the default values of its specialization constants.

use std::collections::HashMap;

use crate::ReflectError;

const MAGIC: u32 = 0x0723_0203;
const HEADER_WORDS: usize = 5;

mod op {
    pub const NAME: u32 = 5;
    pub const TYPE_BOOL: u32 = 20;
    pub const TYPE_INT: u32 = 21;
    pub const TYPE_FLOAT: u32 = 22;
    pub const ENTRY_POINT: u32 = 15;
    pub const EXECUTION_MODE: u32 = 16;
    pub const CONSTANT: u32 = 43;
    pub const CONSTANT_COMPOSITE: u32 = 44;
    pub const SPEC_CONSTANT_TRUE: u32 = 48;
    pub const SPEC_CONSTANT_FALSE: u32 = 49;
    pub const SPEC_CONSTANT: u32 = 50;
    pub const SPEC_CONSTANT_COMPOSITE: u32 = 51;
    pub const FUNCTION: u32 = 54;
    pub const VARIABLE: u32 = 59;
    pub const DECORATE: u32 = 71;
    pub const ACCESS_CHAIN: u32 = 65;
    pub const EXECUTION_MODE_ID: u32 = 331;
}

mod decoration {
    pub const SPEC_ID: u32 = 1;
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

/// The SPIR-V versions this tool reads: 1.0 to 1.6, the ones spirq and Vulkan 1.3 know.
const MIN_VERSION: u32 = 0x0001_0000;
const MAX_VERSION: u32 = 0x0001_0600;

/// A scalar type, as far as specialization constants need one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ScalarDecl {
    Bool,
    Int { width: u32, signed: bool },
    Float { width: u32 },
}

/// An `OpSpecConstant*` of a scalar type.
pub(crate) struct SpecDecl {
    pub ty: u32,
    /// The default's literal words (low word first); empty for booleans.
    pub words: Vec<u32>,
    /// For `OpSpecConstantTrue`/`False`.
    pub bool_default: Option<bool>,
}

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
    /// `OpName` of any id.
    pub names: HashMap<u32, String>,
    pub scalar_types: HashMap<u32, ScalarDecl>,
    /// Scalar specialization constants by result id.
    pub spec_constants: HashMap<u32, SpecDecl>,
    /// `SpecId` decoration by result id.
    pub spec_ids: HashMap<u32, u32>,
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
            return Err(malformed(format!(
                "magic number is {:#010x}, not {MAGIC:#010x}",
                spirv[0]
            )));
        }
        let version = spirv[1];
        if !(MIN_VERSION..=MAX_VERSION).contains(&version) || version & 0xff00_00ff != 0 {
            return Err(ReflectError::UnsupportedVersion {
                file: file.to_owned(),
                major: (version >> 16) & 0xff,
                minor: (version >> 8) & 0xff,
                raw: version,
            });
        }
        let mut scan = Scan::default();
        let mut at = HEADER_WORDS;
        let mut in_functions = false;
        // Every access chain's result -> base, to refuse cycles (see below).
        let mut chains: HashMap<u32, u32> = HashMap::new();
        while at < spirv.len() {
            let opcode = spirv[at] & 0xffff;
            let count = (spirv[at] >> 16) as usize;
            if count == 0 || at + count > spirv.len() {
                return Err(malformed(format!(
                    "instruction at word {at} has a bad length"
                )));
            }
            // spirq unwraps the opcode of every instruction it meets.
            if spirq::spirv::Op::from_u32(opcode).is_none() {
                return Err(malformed(format!(
                    "instruction at word {at} has unknown opcode {opcode}"
                )));
            }
            // Every declaration this scan wants precedes the first function body.
            if opcode == op::FUNCTION && !in_functions {
                in_functions = true;
                scan.functions_start = at;
            }
            let operands = &spirv[at + 1..at + count];
            if in_functions {
                if let (op::ACCESS_CHAIN, [_ty, result, base, ..]) = (opcode, operands) {
                    chains.insert(*result, *base);
                }
            } else {
                scan.record(opcode, operands);
            }
            at += count;
        }
        if !in_functions {
            scan.functions_start = at;
        }
        // An access chain is defined after its base, so a chain that leads back to itself is
        // invalid SPIR-V; spirq follows chains without a bound and would never return.
        for &start in chains.keys() {
            let mut id = start;
            for _ in 0..=chains.len() {
                match chains.get(&id) {
                    Some(&base) if base == start => {
                        return Err(malformed(format!(
                            "access chain %{start} is derived from itself"
                        )))
                    }
                    Some(&base) => id = base,
                    None => break,
                }
            }
        }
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
                    decoration::SPEC_ID => &mut self.spec_ids,
                    _ => return,
                };
                map.insert(*id, *value);
            }
            (op::NAME, [id, text @ ..]) => {
                self.names.insert(*id, literal_string(text));
            }
            (op::TYPE_BOOL, [id]) => {
                self.scalar_types.insert(*id, ScalarDecl::Bool);
            }
            (op::TYPE_INT, [id, width, signed, ..]) => {
                let signed = *signed != 0;
                let width = *width;
                self.scalar_types
                    .insert(*id, ScalarDecl::Int { width, signed });
            }
            (op::TYPE_FLOAT, [id, width, ..]) => {
                let width = *width;
                self.scalar_types.insert(*id, ScalarDecl::Float { width });
            }
            (op::CONSTANT, [_ty, id, value, ..]) => {
                self.scalars.insert(*id, *value);
            }
            (op::SPEC_CONSTANT, [ty, id, words @ ..]) => {
                self.scalars
                    .insert(*id, words.first().copied().unwrap_or(0));
                self.spec_constants.insert(
                    *id,
                    SpecDecl {
                        ty: *ty,
                        words: words.to_vec(),
                        bool_default: None,
                    },
                );
            }
            (op::SPEC_CONSTANT_TRUE | op::SPEC_CONSTANT_FALSE, [ty, id]) => {
                self.spec_constants.insert(
                    *id,
                    SpecDecl {
                        ty: *ty,
                        words: Vec::new(),
                        bool_default: Some(opcode == op::SPEC_CONSTANT_TRUE),
                    },
                );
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

/// A SPIR-V literal string: UTF-8 bytes, little-endian within each word, NUL-terminated.
fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .take_while(|&b| b != 0)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// SPIR-V words from a file's bytes. A module written on a big-endian machine has its magic
/// number byte-swapped; it is read by swapping every word back.
pub fn words_from_bytes(bytes: &[u8], file: &str) -> Result<Vec<u32>, ReflectError> {
    let malformed = |reason: String| ReflectError::Malformed {
        file: file.to_owned(),
        reason,
    };
    if bytes.is_empty() {
        return Err(malformed("the file is empty".to_owned()));
    }
    if !bytes.len().is_multiple_of(4) {
        return Err(malformed(format!(
            "{} bytes is not a whole number of 32-bit words",
            bytes.len()
        )));
    }
    let mut words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if words.first() == Some(&MAGIC.swap_bytes()) {
        for w in &mut words {
            *w = w.swap_bytes();
        }
    }
    Ok(words)
}
