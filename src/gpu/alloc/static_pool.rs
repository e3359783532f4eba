//! Static uniform buffers: long-lived values in device-local memory, sub-allocated from
//! free lists over blocks (a new block when none has room). A value freed while frames in
//! flight may still read it is released when they complete. Initial contents are not written
//! one by one: they are gathered during the frame into one staging buffer, and the wrapper
//! records one copy command per destination block and one barrier for all of them.

use super::align_up;
use super::deferred::Deferred;
use super::free_list::FreeList;
use super::ring::BlockId;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StaticAlloc {
    pub block: BlockId,
    pub offset: u64,
    pub size: u64,
}

#[derive(Debug)]
pub struct StaticPool {
    block_size: u64,
    alignment: u64,
    blocks: Vec<(BlockId, FreeList)>,
    next_id: u32,
    pending_free: Deferred<StaticAlloc>,
}

impl StaticPool {
    pub fn new(block_size: u64, alignment: u64) -> StaticPool {
        assert!(alignment.is_power_of_two());
        StaticPool {
            block_size,
            alignment,
            blocks: Vec::new(),
            next_id: 0,
            pending_free: Deferred::default(),
        }
    }

    /// Returns the allocation and, when a new block had to be made, its id and size.
    pub fn allocate(&mut self, size: u64) -> (StaticAlloc, Option<(BlockId, u64)>) {
        let size = align_up(size.max(1), self.alignment);
        for (id, list) in &mut self.blocks {
            if let Some(r) = list.allocate(size, self.alignment) {
                let alloc = StaticAlloc {
                    block: *id,
                    offset: r.start,
                    size,
                };
                return (alloc, None);
            }
        }
        let id = BlockId(self.next_id);
        self.next_id += 1;
        let mut list = FreeList::new(self.block_size.max(size));
        let r = list
            .allocate(size, self.alignment)
            .expect("a fresh block holds the allocation it was sized for");
        let block_size = list.capacity();
        self.blocks.push((id, list));
        let alloc = StaticAlloc {
            block: id,
            offset: r.start,
            size,
        };
        (alloc, Some((id, block_size)))
    }

    /// Frees `alloc` once frame `last_frame` (the last that may read it) completes.
    pub fn free_after(&mut self, alloc: StaticAlloc, last_frame: u64) {
        self.pending_free.push(last_frame, alloc);
    }

    /// Frames up to `completed` are done: releases what they held back.
    pub fn retire(&mut self, completed: u64) {
        for a in self.pending_free.drain(completed) {
            if let Some((_, list)) = self.blocks.iter_mut().find(|(id, _)| *id == a.block) {
                // Freeing twice is a bug in the caller; the free list refuses it.
                let freed = list.free(a.offset);
                debug_assert!(freed.is_ok(), "{a:?} freed twice");
            }
        }
    }

    pub fn blocks(&self) -> impl Iterator<Item = (BlockId, &FreeList)> {
        self.blocks.iter().map(|(id, l)| (*id, l))
    }

    pub fn pending_frees(&self) -> usize {
        self.pending_free.len()
    }
}

/// One region of the frame's staging buffer and where it goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Upload {
    pub block: BlockId,
    pub src_offset: u64,
    pub dst_offset: u64,
    pub size: u64,
}

/// The frame's gathered initial contents.
#[derive(Debug, Default)]
pub struct UploadBatch {
    data: Vec<u8>,
    uploads: Vec<Upload>,
}

impl UploadBatch {
    /// Queues `bytes` for `alloc`; staging offsets are 16-byte aligned (vkCmdCopyBuffer needs
    /// none, but it keeps every region at a natural alignment for vec4 data).
    pub fn push(&mut self, alloc: StaticAlloc, bytes: &[u8]) {
        assert!(
            bytes.len() as u64 <= alloc.size,
            "{} bytes into {alloc:?}",
            bytes.len()
        );
        let src = align_up(self.data.len() as u64, 16);
        self.data.resize(src as usize, 0);
        self.data.extend_from_slice(bytes);
        self.uploads.push(Upload {
            block: alloc.block,
            src_offset: src,
            dst_offset: alloc.offset,
            size: bytes.len() as u64,
        });
    }

    pub fn is_empty(&self) -> bool {
        self.uploads.is_empty()
    }

    /// The staging bytes and the copies grouped by destination block (one vkCmdCopyBuffer
    /// each), leaving the batch empty for the next frame.
    pub fn take(&mut self) -> (Vec<u8>, Vec<(BlockId, Vec<Upload>)>) {
        let mut uploads = std::mem::take(&mut self.uploads);
        uploads.sort_by_key(|u| (u.block, u.dst_offset));
        let mut grouped: Vec<(BlockId, Vec<Upload>)> = Vec::new();
        for u in uploads {
            match grouped.last_mut() {
                Some((b, list)) if *b == u.block => list.push(u),
                _ => grouped.push((u.block, vec![u])),
            }
        }
        (std::mem::take(&mut self.data), grouped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uploads_are_gathered_per_destination_block() {
        let mut pool = StaticPool::new(1024, 256);
        let (a, new_a) = pool.allocate(64);
        let (b, _) = pool.allocate(2000);
        let (c, new_c) = pool.allocate(64);
        assert_eq!(new_a, Some((BlockId(0), 1024)));
        assert_eq!(b.block, BlockId(1));
        assert_eq!((c.block, c.offset, new_c), (BlockId(0), 256, None));
        let mut batch = UploadBatch::default();
        batch.push(c, &[3; 8]);
        batch.push(b, &[2; 20]);
        batch.push(a, &[1; 4]);
        let (data, groups) = batch.take();
        assert_eq!(groups.len(), 2);
        assert_eq!(groups[0].0, BlockId(0));
        assert_eq!(
            groups[0].1.iter().map(|u| u.dst_offset).collect::<Vec<_>>(),
            [0, 256]
        );
        let ua = groups[0].1[0];
        assert_eq!(&data[ua.src_offset as usize..][..4], &[1; 4]);
        assert!(batch.is_empty());
    }

    #[test]
    fn frees_wait_for_the_frames_in_flight() {
        let mut pool = StaticPool::new(512, 256);
        let (a, _) = pool.allocate(256);
        let (_b, _) = pool.allocate(256);
        pool.free_after(a, 5);
        pool.retire(4);
        // Still held: a new allocation cannot take a's bytes and opens a block.
        let (c, new) = pool.allocate(256);
        assert_eq!((c.block, new.is_some()), (BlockId(1), true));
        pool.retire(5);
        let (d, _) = pool.allocate(256);
        assert_eq!((d.block, d.offset), (BlockId(0), 0));
    }
}
