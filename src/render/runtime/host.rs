//! Host read-backs as typed handles. A `HostKey<T>` names a host-visible buffer of `T`s that
//! lives across frames (one per frame slot); declaring a copy into it in a frame gives a
//! `Readback<T>` for that frame, which the runtime reads after the frame's fence
//! (`FrameRuntime::read`) or without waiting once the frame is known complete (`try_read`).
//! Whoever declares the copy holds the handle, so no two files share a bare string, and the
//! element type read is the type written.

use crate::gpu::memory::Buffer;
use std::marker::PhantomData;

/// The name of a host buffer of `T`s, one per frame slot. Declare it once, as a constant.
pub struct HostKey<T> {
    pub(super) name: &'static str,
    _t: PhantomData<fn() -> T>,
}

impl<T> HostKey<T> {
    pub const fn new(name: &'static str) -> HostKey<T> {
        HostKey {
            name,
            _t: PhantomData,
        }
    }

    pub fn name(&self) -> &'static str {
        self.name
    }
}

impl<T> Clone for HostKey<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for HostKey<T> {}

/// What one frame copies into a host buffer: `count` `T`s, readable after that frame.
pub struct Readback<T> {
    pub(super) key: &'static str,
    pub(super) frame: u64,
    pub(super) count: usize,
    _t: PhantomData<fn() -> T>,
}

impl<T> Readback<T> {
    pub(super) fn new(key: &'static str, frame: u64, count: usize) -> Readback<T> {
        Readback {
            key,
            frame,
            count,
            _t: PhantomData,
        }
    }

    /// The frame that writes it.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// Elements of `T` it holds.
    pub fn count(&self) -> usize {
        self.count
    }
}

impl<T> Clone for Readback<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Readback<T> {}

impl<T> std::fmt::Debug for Readback<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Readback({} of frame {})", self.key, self.frame)
    }
}

/// A host-visible buffer per frame slot, under one key.
pub(super) struct HostBuffers {
    pub(super) size: u64,
    pub(super) per_slot: Vec<Buffer>,
    /// The frame that last wrote each slot's buffer.
    pub(super) written: Vec<Option<u64>>,
}
