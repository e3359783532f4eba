//! A ring sub-allocator for per-frame data (uniforms written by the CPU every frame).
//!
//! Allocations go one after another through the current block, tagged with the frame that
//! made them, and wrap to the start when the end is reached. Memory comes back when its frame
//! completes. When the next allocation would land on memory a frame in flight still uses, the
//! ring does not wait: it grows into a new block twice the size, and the old block is released
//! once the last frame that used it completes. So a frame never stalls on the GPU, and after a
//! few frames the ring settles at the size a frame actually needs.

use super::align_up;
use std::collections::VecDeque;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BlockId(pub u32);

/// `size` bytes at `offset` in block `block`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RingAlloc {
    pub block: BlockId,
    pub offset: u64,
    pub size: u64,
}

/// Contiguous bytes allocated by one frame.
#[derive(Clone, Copy, Debug)]
struct Segment {
    frame: u64,
    start: u64,
    end: u64,
}

#[derive(Debug)]
struct Block {
    id: BlockId,
    size: u64,
    head: u64,
    /// Oldest first; the front's start is the tail of the ring.
    live: VecDeque<Segment>,
}

impl Block {
    fn new(id: BlockId, size: u64) -> Block {
        Block {
            id,
            size,
            head: 0,
            live: VecDeque::new(),
        }
    }

    /// Where `size` bytes (a multiple of the alignment, so `head` stays aligned) fit, if they
    /// do without touching live memory.
    fn place(&self, size: u64) -> Option<u64> {
        let Some(tail) = self.live.front().map(|s| s.start) else {
            return (size <= self.size).then_some(0);
        };
        if self.head > tail {
            // Live memory is [tail, head): free space at the end, then at the start.
            if self.head + size <= self.size {
                Some(self.head)
            } else {
                (size <= tail).then_some(0)
            }
        } else {
            // Wrapped: live memory is [tail, end) and [0, head); free is [head, tail).
            (self.head + size <= tail).then_some(self.head)
        }
    }

    fn take(&mut self, offset: u64, size: u64, frame: u64) {
        match self.live.back_mut() {
            Some(last) if last.frame == frame && last.end == offset => last.end += size,
            _ => self.live.push_back(Segment {
                frame,
                start: offset,
                end: offset + size,
            }),
        }
        self.head = offset + size;
    }

    fn retire(&mut self, completed: u64) {
        while self.live.front().is_some_and(|s| s.frame <= completed) {
            self.live.pop_front();
        }
        if self.live.is_empty() {
            // Everything is free: start over at 0 so the next frame gets one contiguous run.
            self.head = 0;
        }
    }
}

#[derive(Debug)]
pub struct Ring {
    alignment: u64,
    current: Block,
    /// Outgrown blocks still used by frames in flight.
    old: Vec<Block>,
    next_id: u32,
    last_frame: u64,
}

impl Ring {
    /// `alignment` is minUniformBufferOffsetAlignment (a power of two).
    pub fn new(block_size: u64, alignment: u64) -> Ring {
        assert!(alignment.is_power_of_two(), "alignment {alignment}");
        Ring {
            alignment,
            current: Block::new(BlockId(0), align_up(block_size.max(1), alignment)),
            old: Vec::new(),
            next_id: 1,
            last_frame: 0,
        }
    }

    pub fn alignment(&self) -> u64 {
        self.alignment
    }

    /// The block allocations go to now, and its size (the wrapper creates a buffer for a block
    /// id it has not seen).
    pub fn current_block(&self) -> (BlockId, u64) {
        (self.current.id, self.current.size)
    }

    /// Every block that exists: the current one and those waiting for their frames.
    pub fn blocks(&self) -> Vec<(BlockId, u64)> {
        std::iter::once(&self.current)
            .chain(&self.old)
            .map(|b| (b.id, b.size))
            .collect()
    }

    pub fn allocate(&mut self, size: u64, frame: u64) -> RingAlloc {
        debug_assert!(frame >= self.last_frame, "frames go forward");
        self.last_frame = frame;
        let size = align_up(size.max(1), self.alignment);
        let offset = match self.current.place(size) {
            Some(o) => o,
            None => {
                let grown = align_up((self.current.size * 2).max(size), self.alignment);
                let id = BlockId(self.next_id);
                self.next_id += 1;
                let outgrown = std::mem::replace(&mut self.current, Block::new(id, grown));
                self.old.push(outgrown);
                0
            }
        };
        self.current.take(offset, size, frame);
        RingAlloc {
            block: self.current.id,
            offset,
            size,
        }
    }

    /// Frames up to `completed` are done. Returns the outgrown blocks nothing uses any more,
    /// for the wrapper to free.
    pub fn retire(&mut self, completed: u64) -> Vec<BlockId> {
        self.current.retire(completed);
        let mut freed = Vec::new();
        self.old.retain_mut(|b| {
            b.retire(completed);
            let done = b.live.is_empty();
            if done {
                freed.push(b.id);
            }
            !done
        });
        freed
    }

    /// Bytes still held by frames in flight, over all blocks.
    pub fn in_use(&self) -> u64 {
        std::iter::once(&self.current)
            .chain(&self.old)
            .flat_map(|b| b.live.iter())
            .map(|s| s.end - s.start)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_when_the_start_is_free() {
        let mut r = Ring::new(1024, 256);
        let a = r.allocate(300, 0);
        assert_eq!((a.offset, a.size), (0, 512));
        let b = r.allocate(256, 1);
        assert_eq!(b.offset, 512);
        r.retire(0);
        let c = r.allocate(256, 2);
        assert_eq!(c.offset, 768);
        // The end is reached; frame 0's bytes at the start are free again.
        let d = r.allocate(256, 2);
        assert_eq!((d.block, d.offset), (BlockId(0), 0));
    }

    #[test]
    fn grows_instead_of_overwriting_and_frees_the_old_block_later() {
        let mut r = Ring::new(1024, 256);
        r.allocate(512, 0);
        r.allocate(512, 1);
        // Frames 0 and 1 are in flight and hold the whole block.
        let g = r.allocate(256, 2);
        assert_eq!(g.block, BlockId(1));
        assert_eq!(r.current_block(), (BlockId(1), 2048));
        assert_eq!(r.retire(0), vec![]);
        assert_eq!(r.retire(1), vec![BlockId(0)]);
        assert_eq!(r.blocks(), vec![(BlockId(1), 2048)]);
    }

    #[test]
    fn an_allocation_larger_than_a_block_gets_a_block_of_its_own_size() {
        let mut r = Ring::new(256, 256);
        let a = r.allocate(5000, 0);
        assert_eq!(a.offset, 0);
        assert_eq!(r.current_block().1, 5120);
    }
}
