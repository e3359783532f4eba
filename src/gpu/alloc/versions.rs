//! Upload-once for uniform values: each logical uniform buffer carries a version that changes
//! only when its value does, and within one frame the ring hands out the same bytes for the same
//! (buffer, version), so a value bound by many passes is written once.

use super::ring::{BlockId, Ring, RingAlloc};
use std::collections::HashMap;

/// A logical uniform buffer and the version of its value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct UniformKey {
    pub id: u64,
    pub version: u64,
}

/// A value with a version counter that moves only on a real change.
#[derive(Clone, Debug)]
pub struct Versioned<T> {
    id: u64,
    version: u64,
    value: T,
}

impl<T: PartialEq> Versioned<T> {
    pub fn new(id: u64, value: T) -> Versioned<T> {
        Versioned {
            id,
            version: 0,
            value,
        }
    }

    /// A value with an id no other `unique` value has, so that techniques sharing one uniform
    /// ring can never serve each other's data (ids from `new` are below 2^32).
    pub fn unique(value: T) -> Versioned<T> {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1 << 32);
        Versioned::new(
            NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            value,
        )
    }

    /// Stores `value`; returns whether it differed (and so bumped the version).
    pub fn set(&mut self, value: T) -> bool {
        if self.value == value {
            return false;
        }
        self.value = value;
        self.version += 1;
        true
    }

    pub fn get(&self) -> &T {
        &self.value
    }

    pub fn key(&self) -> UniformKey {
        UniformKey {
            id: self.id,
            version: self.version,
        }
    }
}

/// A ring plus the per-frame (buffer, version) -> bytes cache. Entries live for one frame
/// only: the next frame may run while this one is in flight, and this frame's bytes are
/// reclaimed when it completes, not when the next one does.
#[derive(Debug)]
pub struct UniformRing {
    ring: Ring,
    frame: u64,
    cache: HashMap<UniformKey, RingAlloc>,
    uploads: u64,
    hits: u64,
}

/// Where a uniform value lives this frame, and whether the caller must write it there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UniformSlot {
    pub alloc: RingAlloc,
    pub upload: bool,
}

impl UniformRing {
    pub fn new(block_size: u64, alignment: u64) -> UniformRing {
        UniformRing {
            ring: Ring::new(block_size, alignment),
            frame: 0,
            cache: HashMap::new(),
            uploads: 0,
            hits: 0,
        }
    }

    /// Starts `frame` after frames up to `completed` finished; returns blocks to free.
    pub fn begin_frame(&mut self, frame: u64, completed: Option<u64>) -> Vec<BlockId> {
        self.frame = frame;
        self.cache.clear();
        completed.map_or_else(Vec::new, |c| self.ring.retire(c))
    }

    /// The bytes for `key` this frame: allocated (upload = true) the first time, shared after.
    pub fn slot(&mut self, key: UniformKey, size: u64) -> UniformSlot {
        if let Some(&alloc) = self.cache.get(&key) {
            self.hits += 1;
            return UniformSlot {
                alloc,
                upload: false,
            };
        }
        let alloc = self.ring.allocate(size, self.frame);
        self.cache.insert(key, alloc);
        self.uploads += 1;
        UniformSlot {
            alloc,
            upload: true,
        }
    }

    pub fn ring(&self) -> &Ring {
        &self.ring
    }

    /// (uploads, cache hits) so far.
    pub fn stats(&self) -> (u64, u64) {
        (self.uploads, self.hits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_move_only_on_change() {
        let mut v = Versioned::new(7, [1.0f32; 4]);
        assert!(!v.set([1.0; 4]));
        assert_eq!(v.key().version, 0);
        assert!(v.set([2.0; 4]));
        assert_eq!(v.key(), UniformKey { id: 7, version: 1 });
    }
}
