//! Input: each event moves the goal pose (or, for fly keys, its velocity) at once; nothing here
//! moves the camera itself, which only `update` eases after the goal.

use std::f32::consts::TAU;

use glam::Vec3;

use super::{CameraControl, MAX_DISTANCE, MIN_DISTANCE, PITCH_LIMIT};

impl CameraControl {
    /// Left drag, in pixels with +y down: turns the camera around the target, as if dragging
    /// the scene (right turns it right, down shows its top).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.set_fly(false);
        self.turn(dx, dy, self.tuning.orbit_speed);
    }

    /// Right drag, in pixels with +y down: turns the camera about its own position, as in a
    /// first-person game.
    pub fn look(&mut self, dx: f32, dy: f32) {
        self.set_fly(true);
        self.turn(dx, dy, self.tuning.look_speed);
    }

    /// Middle drag or shift + left drag, in pixels with +y down: slides eye and target across
    /// the view so that what is under the cursor at the target's depth stays under it.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let metres_per_pixel = self.view_height(&self.goal) / self.viewport.1;
        let rotation = self.goal.rotation();
        self.goal.pivot += (rotation * Vec3::X * -dx + rotation * Vec3::Y * dy) * metres_per_pixel;
        self.resetting = false;
    }

    /// Wheel steps, positive towards the target; each step scales the distance by the same
    /// factor, so the target is approached but never reached.
    pub fn dolly(&mut self, steps: f32) {
        self.set_fly(false);
        let lo = MIN_DISTANCE * self.radius;
        let hi = (MAX_DISTANCE * self.radius).max(self.goal.distance);
        self.goal.distance =
            (self.goal.distance * self.tuning.dolly_factor.powf(steps)).clamp(lo, hi);
        self.resetting = false;
    }

    /// The fly keys held now, each component in -1..=1: x right (D - A), y world up (E - Q),
    /// z forward along the view (W - S). Call every frame; any movement switches to flying.
    pub fn set_movement(&mut self, movement: Vec3, fast: bool) {
        // Diagonals no faster than straight lines.
        self.movement = movement.clamp_length_max(1.0);
        self.fast = fast;
        if self.movement != Vec3::ZERO {
            self.set_fly(true);
            self.resetting = false;
        }
    }

    /// F: target the scene's centre, near enough that its bounding sphere just fits the view,
    /// looking the same way as now.
    pub fn frame(&mut self) {
        self.set_fly(false);
        self.goal.pivot = self.centre;
        self.goal.distance = self.fit_distance();
        self.resetting = false;
    }

    /// R: back to the camera this started from.
    pub fn reset(&mut self) {
        self.set_fly(false);
        self.goal = self.initial;
        // Turn back the short way rather than unwinding every turn made since.
        self.goal.yaw += TAU * ((self.current.yaw - self.initial.yaw) / TAU).round();
        self.resetting = true;
    }

    fn turn(&mut self, dx: f32, dy: f32, radians_per_height: f32) {
        let s = radians_per_height / self.viewport.1;
        self.goal.yaw -= dx * s;
        // A camera that starts beyond the limit (a glTF top view) is not yanked back to it.
        let limit = PITCH_LIMIT.max(self.goal.pitch.abs());
        self.goal.pitch = (self.goal.pitch - dy * s).clamp(-limit, limit);
        self.resetting = false;
    }

    /// Switches what the pivot means without moving anything, so that flying turns about the
    /// eye and orbiting afterwards turns about the point in front of it at the same distance.
    fn set_fly(&mut self, fly: bool) {
        let was = self.fly;
        if was == fly {
            return;
        }
        for pose in [&mut self.current, &mut self.goal, &mut self.reported] {
            let (eye, target) = pose.eye_target(was);
            pose.pivot = if fly { eye } else { target };
        }
        self.fly = fly;
    }
}
