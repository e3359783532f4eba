//! Time: `update` eases the current pose after the goal, flies the goal while keys are held, and
//! decides when a move is finished or large enough to report. Kept apart from input because this
//! is where frame-rate independence and the settling thresholds live.

use std::f32::consts::TAU;

use glam::Vec3;

use super::{CameraControl, Pose, SETTLE};

impl CameraControl {
    /// Advances the easing (and flying) by `dt` seconds.
    pub fn update(&mut self, dt: f32) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let keep = if self.tuning.tau > 0.0 {
            (-dt / self.tuning.tau).exp()
        } else {
            0.0
        };
        let velocity = if self.fly {
            self.velocity()
        } else {
            Vec3::ZERO
        };
        let (c, g) = (&mut self.current, &mut self.goal);
        // While flying the goal moves at a constant velocity through the step; this is the exact
        // solution of d(current)/dt = (goal - current) / tau for such a goal, so that the
        // result does not depend on the step.
        let lag = velocity * self.tuning.tau;
        let gap = g.pivot - c.pivot;
        g.pivot += velocity * dt;
        c.pivot = g.pivot - (lag + (gap - lag) * keep);
        c.yaw = g.yaw + (c.yaw - g.yaw) * keep;
        c.pitch = g.pitch + (c.pitch - g.pitch) * keep;
        c.roll = g.roll + (c.roll - g.roll) * keep;
        // In log space: wheel steps are multiplicative, and each should ease alike.
        c.distance = g.distance * (c.distance / g.distance).powf(keep);
        // Whole turns change nothing on screen but cost yaw precision.
        let turns = (self.goal.yaw / TAU).round();
        if turns != 0.0 {
            self.shift_yaw(turns);
        }
        if velocity == Vec3::ZERO && self.close(&self.current, &self.goal) {
            if self.resetting {
                self.shift_yaw(((self.goal.yaw - self.initial.yaw) / TAU).round());
                self.goal = self.initial;
                self.resetting = false;
            }
            self.current = self.goal;
        }
        if !self.close(&self.current, &self.reported) {
            self.reported = self.current;
            self.moved = true;
        }
    }

    fn shift_yaw(&mut self, turns: f32) {
        for pose in [&mut self.current, &mut self.goal, &mut self.reported] {
            pose.yaw -= turns * TAU;
        }
    }

    fn velocity(&self) -> Vec3 {
        let rotation = self.goal.rotation();
        let m = self.movement;
        let direction = rotation * Vec3::X * m.x + Vec3::Y * m.y + rotation * Vec3::NEG_Z * m.z;
        let fast = if self.fast {
            self.tuning.fast_factor
        } else {
            1.0
        };
        direction * (self.tuning.fly_speed * self.radius * fast)
    }

    /// Too near to see: see `SETTLE`. The ulp term is there because far from the origin f32
    /// positions cannot get any nearer.
    pub(super) fn close(&self, a: &Pose, b: &Pose) -> bool {
        let metres =
            SETTLE * self.radius.min(b.distance) + 4.0 * f32::EPSILON * b.pivot.abs().max_element();
        a.pivot.distance(b.pivot) <= metres
            && (a.yaw - b.yaw).abs() <= SETTLE
            && (a.pitch - b.pitch).abs() <= SETTLE
            && (a.roll - b.roll).abs() <= SETTLE
            && (a.distance / b.distance).ln().abs() <= SETTLE
    }
}
