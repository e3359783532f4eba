use super::access::{Access, PassKind, ResourceType};

/// Why a graph does not compile. Every message names the passes and resources involved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    #[error("the render graph has a cycle: {path}")]
    Cycle {
        /// The passes on the cycle, in dependency order.
        passes: Vec<String>,
        path: String,
    },
    #[error(
        "passes '{first}' and '{second}' both write '{resource}' without reading it: which value \
         later passes see is ambiguous (make one of them read it, or use two resources)"
    )]
    WriteWriteAmbiguity {
        resource: String,
        first: String,
        second: String,
    },
    #[error("pass '{pass}' reads transient '{resource}', which no pass writes before")]
    ReadBeforeWrite { pass: String, resource: String },
    #[error("pass '{pass}' uses '{resource}' as {access:?}, which does not apply to {ty:?}")]
    WrongResourceType {
        pass: String,
        resource: String,
        access: Access,
        ty: ResourceType,
    },
    #[error("pass '{pass}' is a {} pass and cannot make the access {access:?}", kind.name())]
    AccessNotAllowed {
        pass: String,
        kind: PassKind,
        access: Access,
    },
    #[error("pass '{pass}' uses '{resource}' as both {first:?} and {second:?}, which need different layouts")]
    ConflictingUses {
        pass: String,
        resource: String,
        first: Access,
        second: Access,
    },
    #[error("pass '{pass}' writes '{resource}', the previous frame's history, which is read-only")]
    HistoryWrite { pass: String, resource: String },
    #[error("pass '{pass}' reads transient '{resource}' on the host; only imported buffers outlive the frame")]
    HostReadTransient { pass: String, resource: String },
    #[error(
        "the memory requirement of '{resource}' has alignment {alignment}, not a power of two"
    )]
    BadAlignment { resource: String, alignment: u64 },
}
