//! The CPU allocator cores under many random operation sequences (a small deterministic PRNG):
//! no two live allocations ever overlap, memory comes back only after its frames complete,
//! versions dedupe uploads, free lists coalesce, descriptor groups survive compaction.

use std::collections::HashMap;
use vkrt::gpu::alloc::*;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
}

fn overlap(a: (u64, u64), b: (u64, u64)) -> bool {
    a.0 < b.0 + b.1 && b.0 < a.0 + a.1
}

#[test]
fn ring_random_frames_never_overlap_live_memory() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let (mut grew, mut wrapped) = (0, 0);
    for _ in 0..300 {
        let alignment = 1 << rng.below(9);
        let mut ring = Ring::new(256 + rng.below(4096), alignment);
        let in_flight = 1 + rng.below(3);
        let mut live: Vec<(u64, RingAlloc)> = Vec::new();
        let mut freed: Vec<BlockId> = Vec::new();
        let mut completed: Option<u64> = None;
        for frame in 0..60u64 {
            // The GPU runs `in_flight` frames behind, sometimes a little later.
            if frame >= in_flight && !rng.chance(20) {
                let c = frame - in_flight;
                if completed.is_none_or(|d| c > d) {
                    completed = Some(c);
                    live.retain(|(f, _)| *f > c);
                    for b in ring.retire(c) {
                        assert!(
                            live.iter().all(|(_, a)| a.block != b),
                            "{b:?} freed while in use"
                        );
                        freed.push(b);
                    }
                }
            }
            let blocks_before = ring.blocks().len();
            for _ in 0..rng.below(12) {
                let max = if rng.chance(5) { 5000 } else { 400 };
                let size = 1 + rng.below(max);
                let a = ring.allocate(size, frame);
                assert!(
                    a.size >= size
                        && a.offset.is_multiple_of(alignment)
                        && a.size.is_multiple_of(alignment)
                );
                assert!(!freed.contains(&a.block), "allocation in a freed block");
                let (_, block_size) = ring
                    .blocks()
                    .into_iter()
                    .find(|(b, _)| *b == a.block)
                    .expect("the block exists");
                assert!(a.offset + a.size <= block_size);
                for (_, other) in &live {
                    if other.block == a.block {
                        assert!(
                            !overlap((a.offset, a.size), (other.offset, other.size)),
                            "{a:?} over {other:?}"
                        );
                    }
                }
                if live
                    .iter()
                    .any(|(_, o)| o.block == a.block && o.offset > a.offset)
                {
                    wrapped += 1;
                }
                live.push((frame, a));
            }
            if ring.blocks().len() > blocks_before {
                grew += 1;
            }
            assert_eq!(ring.in_use(), live.iter().map(|(_, a)| a.size).sum::<u64>());
        }
    }
    assert!(grew > 50 && wrapped > 50, "grew {grew}, wrapped {wrapped}");
}

#[test]
fn uniform_versions_upload_once_per_frame() {
    let mut rng = Rng(0xfeed_beef_0000_0003);
    let mut ring = UniformRing::new(1024, 64);
    let mut values: Vec<Versioned<u32>> = (0..8).map(|i| Versioned::new(i, 0)).collect();
    let mut total_uploads = 0;
    for frame in 0..200u64 {
        ring.begin_frame(frame, frame.checked_sub(2));
        for v in &mut values {
            if rng.chance(30) {
                v.set(rng.below(3) as u32);
            }
        }
        let mut seen: HashMap<UniformKey, RingAlloc> = HashMap::new();
        for _ in 0..40 {
            let v = &values[rng.below(8) as usize];
            let slot = ring.slot(v.key(), 48);
            match seen.get(&v.key()) {
                Some(&a) => assert!(!slot.upload && slot.alloc == a, "same value, same bytes"),
                None => {
                    assert!(slot.upload, "first use in a frame uploads");
                    seen.insert(v.key(), slot.alloc);
                    total_uploads += 1;
                }
            }
        }
        // Distinct values of this frame have distinct bytes.
        let allocs: Vec<RingAlloc> = seen.values().copied().collect();
        for (i, a) in allocs.iter().enumerate() {
            for b in &allocs[i + 1..] {
                assert!(a.block != b.block || !overlap((a.offset, a.size), (b.offset, b.size)));
            }
        }
    }
    let (uploads, hits) = ring.stats();
    assert_eq!(uploads, total_uploads);
    assert_eq!(uploads + hits, 200 * 40);
    assert!(hits > uploads);
}

#[test]
fn free_list_random_allocate_free() {
    let mut rng = Rng(0xabad_1dea_0000_0004);
    for _ in 0..200 {
        let capacity = 1024 + rng.below(1 << 16);
        let mut f = FreeList::new(capacity);
        let mut live: Vec<(u64, u64)> = Vec::new();
        for _ in 0..300 {
            if !live.is_empty() && rng.chance(45) {
                let i = rng.below(live.len() as u64) as usize;
                let (off, size) = live.swap_remove(i);
                assert_eq!(f.free(off), Ok(size));
                assert!(f.free(off).is_err(), "double free refused");
            } else {
                let size = 1 + rng.below(capacity / 8);
                let align = 1 << rng.below(9);
                match f.allocate(size, align) {
                    Some(r) => {
                        assert_eq!(r.start % align, 0);
                        assert!(r.end <= capacity && r.end - r.start == size);
                        for &(o, s) in &live {
                            assert!(!overlap((r.start, size), (o, s)));
                        }
                        live.push((r.start, size));
                    }
                    // Refused only when no free range could hold it at any alignment offset.
                    None => assert!(f.largest_free() < size + align - 1),
                }
            }
            // Coalescing: free ranges never touch; free + used is the whole block.
            let free = f.free_ranges();
            for w in free.windows(2) {
                assert!(w[0].end < w[1].start, "{free:?}");
            }
            assert_eq!(f.free_bytes() + f.used_bytes(), capacity);
            assert_eq!(f.live(), live.len());
        }
        for (o, _) in live.drain(..) {
            f.free(o).unwrap();
        }
        assert_eq!(f.free_ranges(), vec![0..capacity]);
    }
}

#[test]
fn static_pool_random_frees_wait_for_their_frames() {
    let mut rng = Rng(0x5151_5151_0000_0005);
    for _ in 0..100 {
        let mut pool = StaticPool::new(4096, 256);
        // Live and pending-free allocations: neither may be handed out again.
        let mut held: Vec<(StaticAlloc, Option<u64>)> = Vec::new();
        let mut blocks: HashMap<BlockId, u64> = HashMap::new();
        for frame in 0..100u64 {
            let completed = frame.checked_sub(2);
            if let Some(c) = completed {
                pool.retire(c);
                held.retain(|(_, until)| until.is_none_or(|u| u > c));
            }
            for _ in 0..rng.below(4) {
                let (a, new) = pool.allocate(1 + rng.below(1500));
                if let Some((id, size)) = new {
                    assert!(blocks.insert(id, size).is_none());
                }
                assert!(a.offset + a.size <= blocks[&a.block]);
                for (o, _) in &held {
                    assert!(o.block != a.block || !overlap((a.offset, a.size), (o.offset, o.size)));
                }
                held.push((a, None));
            }
            for _ in 0..rng.below(3) {
                let live: Vec<usize> = (0..held.len()).filter(|&i| held[i].1.is_none()).collect();
                if live.is_empty() {
                    break;
                }
                let i = live[rng.below(live.len() as u64) as usize];
                // This frame may still read it.
                pool.free_after(held[i].0, frame);
                held[i].1 = Some(frame);
            }
        }
    }
}

/// The groups a frame bound, with their element ranges.
type Layout = Vec<(GroupId, std::ops::Range<u32>)>;

#[test]
fn descriptor_groups_random_push_remove_compact() {
    let mut rng = Rng(0x6e6e_0000_0000_0006);
    let mut compactions = 0;
    for _ in 0..200 {
        let capacity = 64 + rng.below(512) as u32;
        let mut stack = GroupStack::new(capacity);
        // Per generation, what each element holds: (group, index within the group).
        let mut copies: HashMap<Generation, Vec<Option<(GroupId, u32)>>> = HashMap::new();
        copies.insert(stack.generation(), vec![None; capacity as usize]);
        // Which generation each frame bound, and the group contents it expects to read.
        let mut frames: Vec<(u64, Generation, Layout)> = Vec::new();
        let mut live: Vec<GroupId> = Vec::new();
        for frame in 0..80u64 {
            let completed = frame.checked_sub(2);
            for _ in 0..rng.below(4) {
                match rng.below(10) {
                    0..=4 => {
                        let len = 1 + rng.below(40) as u32;
                        match stack.push(len) {
                            Ok(id) => {
                                let r = stack.range(id).unwrap();
                                let copy = copies.get_mut(&stack.generation()).unwrap();
                                for (i, e) in r.clone().enumerate() {
                                    assert!(copy[e as usize].is_none(), "push over a used element");
                                    copy[e as usize] = Some((id, i as u32));
                                }
                                live.push(id);
                            }
                            Err(GroupError::Full { top, .. }) => {
                                assert!(top + len > capacity);
                                assert_eq!(top, stack.top());
                            }
                            Err(e) => panic!("{e}"),
                        }
                    }
                    5..=7 if !live.is_empty() => {
                        let id = live.swap_remove(rng.below(live.len() as u64) as usize);
                        stack.remove(id).unwrap();
                        assert!(stack.range(id).is_none());
                        // Its descriptors stay in the copy: frames in flight may still read
                        // them, and no push may land there (checked above) before compaction.
                    }
                    _ => {
                        let c = stack.compact();
                        compactions += 1;
                        assert_eq!(stack.holes(), 0);
                        let old = copies[&c.old].clone();
                        let mut new = vec![None; capacity as usize];
                        for m in &c.moves {
                            for i in 0..m.len {
                                new[(m.to + i) as usize] = old[(m.from + i) as usize];
                            }
                        }
                        copies.insert(c.new, new);
                    }
                }
            }
            // Invariants of the current layout.
            let groups: Vec<_> = stack.groups().collect();
            assert_eq!(groups.len(), live.len());
            let copy = &copies[&stack.generation()];
            for (id, r) in &groups {
                assert!(r.end <= capacity);
                for (i, e) in r.clone().enumerate() {
                    assert_eq!(
                        copy[e as usize],
                        Some((*id, i as u32)),
                        "group {id:?} content"
                    );
                }
            }
            let g = stack.bind(frame);
            frames.push((frame, g, groups));
            if let Some(c) = completed {
                for old in stack.retire(c) {
                    assert!(
                        frames.iter().all(|&(f, g, _)| g != old || f <= c),
                        "{old:?} freed while a frame in flight binds it"
                    );
                    copies.remove(&old);
                }
                frames.retain(|(f, _, _)| *f > c);
            }
            // Every frame in flight still finds its groups intact in the copy it bound.
            for (_, g, groups) in &frames {
                let copy = copies.get(g).expect("bound copy alive");
                for (id, r) in groups {
                    for (i, e) in r.clone().enumerate() {
                        assert_eq!(copy[e as usize], Some((*id, i as u32)));
                    }
                }
            }
            // And after a retire nothing is kept that no frame in flight binds.
            for g in stack
                .live_generations()
                .into_iter()
                .filter(|_| completed.is_some())
            {
                let current = g == stack.generation();
                assert!(
                    current || frames.iter().any(|(_, fg, _)| *fg == g),
                    "{g:?} kept"
                );
            }
        }
    }
    assert!(compactions > 1000);
}

#[test]
fn descriptor_ring_random_frames() {
    let mut rng = Rng(0x7777_0000_0000_0007);
    for _ in 0..100 {
        let n = 1 + rng.below(3) as usize;
        let mut ring = DescriptorRing::new(n, 64);
        let mut completed: Option<u64> = None;
        let mut frame = 0u64;
        let mut used: HashMap<(usize, usize), u32> = HashMap::new();
        while frame < 100 {
            if rng.chance(70) && frame > 0 {
                completed = Some(completed.map_or(0, |c| (c + 1).min(frame - 1)));
            }
            match ring.begin_frame(frame, completed) {
                Ok(slot) => {
                    assert!(frame < n as u64 || completed.is_some_and(|c| c + n as u64 >= frame));
                    used.retain(|(s, _), _| *s != slot);
                    for _ in 0..rng.below(10) {
                        let count = 1 + rng.below(40) as u32;
                        let a = ring.allocate(count);
                        assert_eq!(a.slot, slot);
                        let u = used.entry((a.slot, a.pool)).or_insert(0);
                        *u += count;
                        assert!(*u <= 64, "pool overfilled");
                    }
                    frame += 1;
                }
                Err(RingSlotError::InFlight { user, .. }) => {
                    assert!(completed.is_none_or(|c| c < user));
                }
            }
        }
    }
}
