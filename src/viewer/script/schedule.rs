//! Handing a parsed script's events out as frames go by. Separate from parsing: here seconds
//! become frames, which depends on the frame time of the run, not on the text.

use super::event::Event;

/// Hands out a script's events as frames go by, each exactly once.
#[derive(Clone, Debug)]
pub struct Scheduler {
    events: Vec<Event>,
    /// The frame of each event, in file order.
    frames: Vec<u64>,
    /// Event indices by (frame, file order): mixed time kinds can put a later line on an earlier
    /// frame, and this keeps `due` from rescanning the whole script every frame.
    order: Vec<usize>,
    /// How many of `order` have been handed out.
    next: usize,
}

impl Scheduler {
    /// `frame_dt` has been checked by `Script::scheduler`.
    pub(super) fn new(events: &[Event], frame_dt: f64) -> Scheduler {
        let frames: Vec<u64> = events.iter().map(|e| e.time.frame(frame_dt)).collect();
        let mut order: Vec<usize> = (0..frames.len()).collect();
        order.sort_by_key(|&i| (frames[i], i));
        Scheduler {
            events: events.to_vec(),
            frames,
            order,
            next: 0,
        }
    }

    /// Every event not handed out yet that happens before `frame` is rendered, in file order.
    /// Skipped frames lose nothing: their events come with the next call.
    pub fn due(&mut self, frame: u64) -> Vec<Event> {
        let start = self.next;
        while self.next < self.order.len() && self.frames[self.order[self.next]] <= frame {
            self.next += 1;
        }
        let mut due = self.order[start..self.next].to_vec();
        due.sort_unstable();
        due.into_iter().map(|i| self.events[i].clone()).collect()
    }

    /// Whether every event has been handed out.
    pub fn finished(&self) -> bool {
        self.next == self.order.len()
    }

    /// The frame of the latest event, `None` for an empty script. Its event happens before that
    /// frame is rendered, so seeing its effect takes `last_frame + 1` frames.
    pub fn last_frame(&self) -> Option<u64> {
        // `order` is sorted by frame: the viewer asks every frame, and a soak's script is long.
        self.order.last().map(|&i| self.frames[i])
    }
}
