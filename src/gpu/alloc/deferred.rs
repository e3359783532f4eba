//! Things to release once the GPU is done with them: each is tagged with the last frame that
//! may use it and handed back when that frame completes.

use std::collections::VecDeque;

#[derive(Debug)]
pub struct Deferred<T> {
    queue: VecDeque<(u64, T)>,
}

impl<T> Default for Deferred<T> {
    fn default() -> Self {
        Deferred {
            queue: VecDeque::new(),
        }
    }
}

impl<T> Deferred<T> {
    /// `item` may be used by frames up to and including `last_frame`.
    pub fn push(&mut self, last_frame: u64, item: T) {
        // Kept sorted by frame so draining stops at the first one still in flight; pushes come
        // in frame order almost always, so this is a push_back.
        let at = self.queue.partition_point(|(f, _)| *f <= last_frame);
        self.queue.insert(at, (last_frame, item));
    }

    /// Everything whose last frame is at most `completed`.
    pub fn drain(&mut self, completed: u64) -> Vec<T> {
        let n = self.queue.partition_point(|(f, _)| *f <= completed);
        self.queue.drain(..n).map(|(_, t)| t).collect()
    }

    pub fn len(&self) -> usize {
        self.queue.len()
    }

    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drains_in_frame_order() {
        let mut d = Deferred::default();
        d.push(3, "c");
        d.push(1, "a");
        d.push(2, "b");
        assert_eq!(d.drain(0), Vec::<&str>::new());
        assert_eq!(d.drain(2), vec!["a", "b"]);
        assert_eq!(d.len(), 1);
        assert_eq!(d.drain(10), vec!["c"]);
        assert!(d.is_empty());
    }
}
