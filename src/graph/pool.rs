//! Transients pooled across frames: the executor gives each frame's physical resources (and
//! memory groups) back at the end of the frame and takes them again the next frame by key, so
//! a graph that does not change creates nothing after its first frame. What is not taken for
//! `keep_frames` frames is evicted for the executor to destroy (after the GPU is done with it).
//! Generic over the handle type, so it is tested without Vulkan.

use super::resource::TransientDesc;
use super::schedule::Usage;
use super::transient::{MemoryGroup, Physical};
use std::collections::HashMap;
use std::hash::Hash;

/// What makes two physical images or buffers interchangeable.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PhysicalKey {
    pub desc: TransientDesc,
    pub usage: Usage,
}

impl PhysicalKey {
    pub fn of(p: &Physical) -> PhysicalKey {
        PhysicalKey {
            desc: p.desc,
            usage: p.usage.clone(),
        }
    }
}

/// What makes two memory allocations interchangeable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MemoryKey {
    pub size: u64,
    pub alignment: u64,
    pub memory_type_bits: u32,
}

impl MemoryKey {
    pub fn of(g: &MemoryGroup) -> MemoryKey {
        MemoryKey {
            size: g.size,
            alignment: g.alignment,
            memory_type_bits: g.memory_type_bits,
        }
    }
}

#[derive(Debug)]
pub struct TransientPool<K, T> {
    free: HashMap<K, Vec<(u64, T)>>,
}

impl<K, T> Default for TransientPool<K, T> {
    fn default() -> Self {
        TransientPool {
            free: HashMap::new(),
        }
    }
}

impl<K: Hash + Eq + Clone, T> TransientPool<K, T> {
    /// A pooled item for `key`, the most recently returned first.
    pub fn take(&mut self, key: &K) -> Option<T> {
        let list = self.free.get_mut(key)?;
        let item = list.pop().map(|(_, t)| t);
        if list.is_empty() {
            self.free.remove(key);
        }
        item
    }

    /// Returns `item`, last used by `frame`.
    pub fn give(&mut self, key: K, item: T, frame: u64) {
        self.free.entry(key).or_default().push((frame, item));
    }

    /// Items unused since before `frame - keep_frames`.
    pub fn evict(&mut self, frame: u64, keep_frames: u64) -> Vec<T> {
        let mut out = Vec::new();
        self.free.retain(|_, list| {
            let (old, keep): (Vec<_>, Vec<_>) = std::mem::take(list)
                .into_iter()
                .partition(|(f, _)| f + keep_frames < frame);
            out.extend(old.into_iter().map(|(_, t)| t));
            *list = keep;
            !list.is_empty()
        });
        out
    }

    pub fn len(&self) -> usize {
        self.free.values().map(Vec::len).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.free.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_key_comes_back_and_stale_items_are_evicted() {
        let mut pool: TransientPool<&str, u32> = TransientPool::default();
        pool.give("a", 1, 0);
        pool.give("b", 2, 0);
        assert_eq!(pool.take(&"a"), Some(1));
        assert_eq!(pool.take(&"a"), None);
        pool.give("a", 1, 5);
        assert_eq!(pool.evict(3, 2), vec![2]);
        assert!(pool.evict(7, 2).is_empty());
        assert_eq!(pool.evict(8, 2), vec![1]);
        assert!(pool.is_empty());
    }
}
