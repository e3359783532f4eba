//! A best-fit free-list allocator over one block of `capacity` bytes, for long-lived
//! sub-allocations (static uniform buffers). Freed ranges merge with free neighbours, so the
//! free list never holds two adjacent ranges.

use super::align_up;
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FreeListError {
    #[error("free of offset {0}, which is not the start of a live allocation")]
    NotAllocated(u64),
}

#[derive(Debug, Clone)]
pub struct FreeList {
    capacity: u64,
    /// offset -> size of every free range.
    free: BTreeMap<u64, u64>,
    /// offset -> size of every live allocation.
    used: HashMap<u64, u64>,
}

impl FreeList {
    pub fn new(capacity: u64) -> FreeList {
        let mut free = BTreeMap::new();
        if capacity > 0 {
            free.insert(0, capacity);
        }
        FreeList {
            capacity,
            free,
            used: HashMap::new(),
        }
    }

    pub fn capacity(&self) -> u64 {
        self.capacity
    }

    /// The smallest free range that holds `size` bytes at an `alignment` boundary (best fit
    /// keeps large ranges whole for large requests). Padding before the aligned start and the
    /// rest after it stay free.
    pub fn allocate(&mut self, size: u64, alignment: u64) -> Option<Range<u64>> {
        let size = size.max(1);
        let (start, len, at) = self
            .free
            .iter()
            .filter_map(|(&start, &len)| {
                let at = align_up(start, alignment);
                (at + size <= start + len).then_some((start, len, at))
            })
            .min_by_key(|&(start, len, _)| (len, start))?;
        self.free.remove(&start);
        if at > start {
            self.free.insert(start, at - start);
        }
        if at + size < start + len {
            self.free.insert(at + size, start + len - (at + size));
        }
        self.used.insert(at, size);
        Some(at..at + size)
    }

    pub fn free(&mut self, offset: u64) -> Result<u64, FreeListError> {
        let size = self
            .used
            .remove(&offset)
            .ok_or(FreeListError::NotAllocated(offset))?;
        let (mut start, mut end) = (offset, offset + size);
        if let Some((&prev, &len)) = self.free.range(..start).next_back() {
            if prev + len == start {
                self.free.remove(&prev);
                start = prev;
            }
        }
        if let Some(&len) = self.free.get(&end) {
            self.free.remove(&end);
            end += len;
        }
        self.free.insert(start, end - start);
        Ok(size)
    }

    pub fn used_bytes(&self) -> u64 {
        self.used.values().sum()
    }

    pub fn free_bytes(&self) -> u64 {
        self.free.values().sum()
    }

    pub fn largest_free(&self) -> u64 {
        self.free.values().copied().max().unwrap_or(0)
    }

    /// Free ranges in address order (for tests and debugging).
    pub fn free_ranges(&self) -> Vec<Range<u64>> {
        self.free.iter().map(|(&s, &l)| s..s + l).collect()
    }

    pub fn live(&self) -> usize {
        self.used.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_fit_split_and_coalesce() {
        let mut f = FreeList::new(1024);
        let a = f.allocate(100, 64).unwrap();
        let b = f.allocate(100, 64).unwrap();
        let c = f.allocate(100, 64).unwrap();
        assert_eq!((a.start, b.start, c.start), (0, 128, 256));
        assert_eq!(f.free(128), Ok(100));
        // The 28-byte padding after a and b's 100 bytes merged into one hole [100, 256).
        assert_eq!(f.free_ranges(), vec![100..256, 356..1024]);
        // Best fit takes the hole, not the big tail.
        assert_eq!(f.allocate(120, 64).unwrap(), 128..248);
        f.free(0).unwrap();
        f.free(128).unwrap();
        f.free(256).unwrap();
        assert_eq!(f.free_ranges(), vec![0..1024]);
        assert_eq!(f.free(0), Err(FreeListError::NotAllocated(0)));
        assert_eq!(f.allocate(2048, 1), None);
    }
}
