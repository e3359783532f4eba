//! Every error names the file (or files) it is about: build.rs prints these verbatim, and with
//! dozens of shaders a message without the file is useless.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum ReflectError {
    #[error("{file}: not a SPIR-V module: {reason}")]
    Malformed { file: String, reason: String },

    #[error(
        "{file}: SPIR-V version {major}.{minor} (word {raw:#010x}) is not supported; \
         this tool reads 1.0 to 1.6"
    )]
    UnsupportedVersion {
        file: String,
        major: u32,
        minor: u32,
        raw: u32,
    },

    #[error("{file}: spirq failed to reflect the module: {message}")]
    Spirq { file: String, message: String },

    #[error("{file}: expected exactly one entry point, found {count}")]
    EntryPointCount { file: String, count: usize },

    #[error("{file}: execution model {model} is not a stage vkrt builds pipelines for")]
    UnsupportedStage { file: String, model: String },

    #[error("{file}: member `{member}` of block `{block}` has no explicit offset or size")]
    MissingLayout {
        file: String,
        block: String,
        member: String,
    },

    #[error("{file}: {what}: member `{member}` of block `{block}` {reason} ({packing} rules)")]
    BlockLayout {
        file: String,
        /// "set S, binding B (`name`)" or "push constants".
        what: String,
        block: String,
        /// Dotted path for nested members: `lights.position`.
        member: String,
        packing: &'static str,
        reason: String,
    },

    #[error(
        "set {set}, binding {binding} is `{first_name}` ({first_desc}) in {first_file} ({first_stage}) \
         but `{second_name}` ({second_desc}) in {second_file} ({second_stage})"
    )]
    BindingConflict {
        set: u32,
        binding: u32,
        first_file: String,
        first_stage: String,
        second_stage: String,
        first_name: String,
        first_desc: String,
        second_file: String,
        second_name: String,
        second_desc: String,
    },

    #[error(
        "{what}: member `{member}` is at offset {first_offset} as {first_ty} in {first_file} \
         but at offset {second_offset} as {second_ty} in {second_file}"
    )]
    MemberConflict {
        /// "push constants" or "uniform block at set S, binding B".
        what: String,
        member: String,
        first_file: String,
        first_offset: u32,
        first_ty: String,
        second_file: String,
        second_offset: u32,
        second_ty: String,
    },

    #[error(
        "{what}: `{first_member}` (bytes {first_offset}..+{first_size}) in {first_file} overlaps \
         `{second_member}` (bytes {second_offset}..+{second_size}) in {second_file}"
    )]
    MemberOverlap {
        what: String,
        first_file: String,
        first_member: String,
        first_offset: u32,
        first_size: u32,
        second_file: String,
        second_member: String,
        second_offset: u32,
        second_size: u32,
    },

    #[error(
        "specialization constant {id} is `{first_name}` ({first_desc}) in {first_file} \
         but `{second_name}` ({second_desc}) in {second_file}"
    )]
    SpecConflict {
        id: u32,
        first_file: String,
        first_name: String,
        first_desc: String,
        second_file: String,
        second_name: String,
        second_desc: String,
    },

    #[error(
        "workgroup size is {first_size:?} in {first_file} but {second_size:?} in {second_file}"
    )]
    WorkgroupConflict {
        first_file: String,
        first_size: [u32; 3],
        second_file: String,
        second_size: [u32; 3],
    },

    #[error("block `{block}`: member `{member}` {reason}: no Rust struct can mirror it")]
    Codegen {
        block: String,
        member: String,
        reason: String,
    },

    #[error(
        "{file}: `{name}` is bound at set {set}, binding {binding}, but the binding convention only \
         has sets 0 (per frame), 1 (per view) and 2 (per pass)"
    )]
    SetOutOfRange {
        file: String,
        set: u32,
        binding: u32,
        name: String,
    },

    #[error(
        "{file}: `{name}` is declared at set {set}, binding {binding}, but binding {missing} of \
         set {set} is not declared: the convention numbers each set's bindings 0, 1, 2, ... \
         without gaps"
    )]
    BindingGap {
        file: String,
        set: u32,
        binding: u32,
        name: String,
        missing: u32,
    },

    #[error(
        "{file}: the push-constant block is {size} bytes, over the {limit} bytes every Vulkan \
         device guarantees"
    )]
    PushConstantsTooLarge { file: String, size: u32, limit: u32 },

    #[error(
        "{file}: runtime-sized array `{name}` at set {set}, binding {binding} must be the last \
         binding of its set (binding {last} is higher) for a variable descriptor count"
    )]
    RuntimeArrayNotLast {
        file: String,
        set: u32,
        binding: u32,
        name: String,
        last: u32,
    },
}
