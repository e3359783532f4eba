//! CPU cores of the GPU sub-allocators: plain bookkeeping over offsets and frame numbers, with
//! no Vulkan handle in sight, so every one is tested without a device. The Vulkan wrappers
//! (uniform buffers on vk-mem, descriptor pools) are thin layers that map block ids to buffers
//! and sets and record what these cores decide.
//!
//! Frames are numbered by the caller (monotonic u64); "frame F completed" means its fence
//! signalled, and frames complete in order.

pub mod deferred;
pub mod descriptor_ring;
pub mod descriptor_stack;
pub mod free_list;
pub mod ring;
pub mod static_pool;
pub mod versions;

pub use deferred::Deferred;
pub use descriptor_ring::{DescriptorRing, RingSlot, RingSlotError};
pub use descriptor_stack::{Compaction, Generation, GroupError, GroupId, GroupMove, GroupStack};
pub use free_list::{FreeList, FreeListError};
pub use ring::{BlockId, Ring, RingAlloc};
pub use static_pool::{StaticAlloc, StaticPool, Upload, UploadBatch};
pub use versions::{UniformKey, UniformRing, UniformSlot, Versioned};

/// `value` rounded up to `alignment` (a power of two).
pub(crate) fn align_up(value: u64, alignment: u64) -> u64 {
    debug_assert!(alignment.is_power_of_two());
    (value + alignment - 1) & !(alignment - 1)
}
