//! Static descriptor groups: runs of consecutive elements in one big descriptor array (the
//! bindless textures, the scene buffers), pushed as a stack at scene load.
//!
//! Removing a group leaves a hole, even at the top: frames in flight may still read its
//! descriptors, and writing descriptors a pending command buffer uses is invalid. Pushes go
//! above everything ever pushed into the current copy, so holes stay until a compaction closes
//! them. A compaction never rewrites the array frames in flight are reading: it makes a
//! new copy (a new generation) with the groups packed down, and the wrapper copies each moved
//! group's descriptors into it (vkUpdateDescriptorSets with copies). The old copy is released
//! when the last frame that bound it completes.

use std::collections::BTreeMap;
use std::ops::Range;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GroupId(pub u32);

/// One copy of the array; each compaction makes the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Generation(pub u64);

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GroupError {
    #[error(
        "a group of {needed} descriptors does not fit: top at {top} of {capacity} \
         ({holes} in holes; compact first)"
    )]
    Full {
        needed: u32,
        top: u32,
        capacity: u32,
        holes: u32,
    },
    #[error("descriptor group {0:?} does not exist (removed already?)")]
    Unknown(GroupId),
}

/// A group moved by a compaction: copy `len` descriptors from `from` in the old generation to
/// `to` in the new one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GroupMove {
    pub group: GroupId,
    pub from: u32,
    pub to: u32,
    pub len: u32,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Compaction {
    pub old: Generation,
    pub new: Generation,
    /// Every live group, moved or not: the new copy starts empty, so all of them are copied.
    pub moves: Vec<GroupMove>,
}

#[derive(Debug, Clone)]
pub struct GroupStack {
    capacity: u32,
    /// start -> (group, len), address order.
    groups: BTreeMap<u32, (GroupId, u32)>,
    /// One past the highest element pushed into the current copy, removed groups included.
    top: u32,
    next_id: u32,
    generation: u64,
    /// Older generations with the last frame that bound them (None: never bound).
    old: Vec<(Generation, Option<u64>)>,
    /// The last frame that bound the current generation.
    bound: Option<u64>,
}

impl GroupStack {
    pub fn new(capacity: u32) -> GroupStack {
        GroupStack {
            capacity,
            groups: BTreeMap::new(),
            top: 0,
            next_id: 0,
            generation: 0,
            old: Vec::new(),
            bound: None,
        }
    }

    /// Where the next push goes: one past everything pushed into the current copy.
    pub fn top(&self) -> u32 {
        self.top
    }

    pub fn holes(&self) -> u32 {
        self.top() - self.groups.values().map(|&(_, len)| len).sum::<u32>()
    }

    pub fn generation(&self) -> Generation {
        Generation(self.generation)
    }

    pub fn push(&mut self, len: u32) -> Result<GroupId, GroupError> {
        let top = self.top();
        if top as u64 + len as u64 > self.capacity as u64 {
            return Err(GroupError::Full {
                needed: len,
                top,
                capacity: self.capacity,
                holes: self.holes(),
            });
        }
        let id = GroupId(self.next_id);
        self.next_id += 1;
        self.groups.insert(top, (id, len));
        self.top = top + len;
        Ok(id)
    }

    pub fn remove(&mut self, id: GroupId) -> Result<(), GroupError> {
        let start = self.find(id).ok_or(GroupError::Unknown(id))?.start;
        self.groups.remove(&start);
        Ok(())
    }

    /// The elements of `id` in the current generation.
    pub fn range(&self, id: GroupId) -> Option<Range<u32>> {
        self.find(id)
    }

    fn find(&self, id: GroupId) -> Option<Range<u32>> {
        self.groups
            .iter()
            .find(|(_, &(g, _))| g == id)
            .map(|(&s, &(_, len))| s..s + len)
    }

    /// Frame `frame` binds the current generation.
    pub fn bind(&mut self, frame: u64) -> Generation {
        self.bound = Some(frame);
        self.generation()
    }

    /// Packs the live groups down (keeping their order) into a new generation.
    pub fn compact(&mut self) -> Compaction {
        let old = self.generation();
        self.old.push((old, self.bound));
        self.generation += 1;
        self.bound = None;
        let mut moves = Vec::with_capacity(self.groups.len());
        let mut packed = BTreeMap::new();
        let mut at = 0;
        for (&start, &(group, len)) in &self.groups {
            moves.push(GroupMove {
                group,
                from: start,
                to: at,
                len,
            });
            packed.insert(at, (group, len));
            at += len;
        }
        self.groups = packed;
        self.top = at;
        Compaction {
            old,
            new: self.generation(),
            moves,
        }
    }

    /// Frames up to `completed` are done: returns the old generations nothing uses any more.
    pub fn retire(&mut self, completed: u64) -> Vec<Generation> {
        let mut freed = Vec::new();
        self.old.retain(|&(g, last)| {
            let done = last.is_none_or(|f| f <= completed);
            if done {
                freed.push(g);
            }
            !done
        });
        freed
    }

    /// Generations still alive, the current one included.
    pub fn live_generations(&self) -> Vec<Generation> {
        let mut v: Vec<Generation> = self.old.iter().map(|&(g, _)| g).collect();
        v.push(self.generation());
        v
    }

    pub fn groups(&self) -> impl Iterator<Item = (GroupId, Range<u32>)> + '_ {
        self.groups.iter().map(|(&s, &(g, len))| (g, s..s + len))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holes_stay_until_compaction() {
        let mut s = GroupStack::new(100);
        let a = s.push(10).unwrap();
        let b = s.push(20).unwrap();
        let c = s.push(30).unwrap();
        s.remove(b).unwrap();
        assert_eq!((s.top(), s.holes()), (60, 20));
        // Even the top group leaves a hole: frames in flight may still read it.
        let d = s.push(5).unwrap();
        s.remove(d).unwrap();
        assert_eq!((s.top(), s.holes()), (65, 25));
        assert_eq!(s.range(c), Some(30..60));
        assert!(matches!(
            s.push(50),
            Err(GroupError::Full { holes: 25, .. })
        ));
        s.bind(7);
        let comp = s.compact();
        assert_eq!(comp.old, Generation(0));
        assert_eq!(
            comp.moves,
            vec![
                GroupMove {
                    group: a,
                    from: 0,
                    to: 0,
                    len: 10
                },
                GroupMove {
                    group: c,
                    from: 30,
                    to: 10,
                    len: 30
                },
            ]
        );
        assert_eq!((s.top(), s.holes()), (40, 0));
        s.push(50).unwrap();
        // Frame 7 still reads generation 0.
        assert_eq!(s.retire(6), vec![]);
        assert_eq!(s.retire(7), vec![Generation(0)]);
        assert_eq!(s.remove(b), Err(GroupError::Unknown(b)));
    }
}
