//! The per-frame dynamic descriptor ring: one slot of descriptor pools per frame in flight.
//! A frame allocates from its slot's pools, adding a pool when they run out; when the frame
//! number comes round to the slot again, the frame that used it last must have completed, and
//! the slot's pools are reset whole (vkResetDescriptorPool), keeping the pools for reuse.

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RingSlotError {
    #[error(
        "frame {frame} needs slot {slot}, still used by frame {user} (completed: {completed:?})"
    )]
    InFlight {
        frame: u64,
        slot: usize,
        user: u64,
        completed: Option<u64>,
    },
}

/// Where a set was allocated: pool `pool` of slot `slot`. `new_pool` asks the wrapper to
/// create that pool first, with room for `capacity` descriptors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RingSlot {
    pub slot: usize,
    pub pool: usize,
    pub new_pool: bool,
    pub capacity: u32,
}

#[derive(Debug, Clone, Default)]
struct Slot {
    user: Option<u64>,
    /// Descriptors used in each pool this frame.
    used: Vec<u32>,
    /// What each pool holds: the ring's pool size, or more for a set bigger than that (a
    /// Vulkan pool cannot grow, so a later big set must not land in a small pool).
    capacity: Vec<u32>,
    current: usize,
}

#[derive(Debug, Clone)]
pub struct DescriptorRing {
    pool_size: u32,
    slots: Vec<Slot>,
    active: usize,
}

impl DescriptorRing {
    pub fn new(frames_in_flight: usize, pool_size: u32) -> DescriptorRing {
        DescriptorRing {
            pool_size,
            slots: vec![Slot::default(); frames_in_flight.max(1)],
            active: 0,
        }
    }

    /// Starts `frame`; `completed` is the newest completed frame. Returns the slot whose pools
    /// the wrapper resets now.
    pub fn begin_frame(
        &mut self,
        frame: u64,
        completed: Option<u64>,
    ) -> Result<usize, RingSlotError> {
        let slot = (frame % self.slots.len() as u64) as usize;
        let s = &mut self.slots[slot];
        if let Some(user) = s.user {
            if completed.is_none_or(|c| c < user) {
                return Err(RingSlotError::InFlight {
                    frame,
                    slot,
                    user,
                    completed,
                });
            }
        }
        s.user = Some(frame);
        s.used.iter_mut().for_each(|u| *u = 0);
        s.current = 0;
        self.active = slot;
        Ok(slot)
    }

    /// A set of `count` descriptors for the current frame.
    pub fn allocate(&mut self, count: u32) -> RingSlot {
        let slot = self.active;
        let s = &mut self.slots[slot];
        while s.current < s.used.len() && s.used[s.current] + count > s.capacity[s.current] {
            s.current += 1;
        }
        let new_pool = s.current == s.used.len();
        if new_pool {
            s.used.push(0);
            s.capacity.push(self.pool_size.max(count));
        }
        s.used[s.current] += count;
        debug_assert!(s.used[s.current] <= s.capacity[s.current]);
        RingSlot {
            slot,
            pool: s.current,
            new_pool,
            capacity: s.capacity[s.current],
        }
    }

    pub fn pools(&self, slot: usize) -> usize {
        self.slots[slot].used.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_recycle_only_after_their_frame_completed() {
        let mut r = DescriptorRing::new(2, 10);
        assert_eq!(r.begin_frame(0, None), Ok(0));
        assert!(r.allocate(6).new_pool);
        assert_eq!(r.allocate(4).pool, 0);
        let third = r.allocate(1);
        assert_eq!((third.pool, third.new_pool), (1, true));
        assert_eq!(r.begin_frame(1, None), Ok(1));
        assert!(matches!(
            r.begin_frame(2, None),
            Err(RingSlotError::InFlight { user: 0, .. })
        ));
        assert_eq!(r.begin_frame(2, Some(0)), Ok(0));
        // The slot's two pools are reset and reused.
        let a = r.allocate(10);
        assert_eq!((a.pool, a.new_pool), (0, false));
        assert_eq!(r.pools(0), 2);
    }

    #[test]
    fn a_big_set_never_lands_in_a_small_pool() {
        let mut r = DescriptorRing::new(1, 10);
        r.begin_frame(0, None).unwrap();
        r.allocate(1);
        r.begin_frame(1, Some(0)).unwrap();
        // The existing pool is empty again but holds only 10.
        let big = r.allocate(25);
        assert_eq!((big.pool, big.new_pool, big.capacity), (1, true, 25));
        r.begin_frame(2, Some(1)).unwrap();
        let again = r.allocate(25);
        assert_eq!((again.pool, again.new_pool), (1, false));
    }
}
