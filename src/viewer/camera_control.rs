//! Orbit, pan, dolly and fly control of the viewer's camera, free of any windowing crate: the
//! window passes pixel deltas, wheel steps and held keys; `update(dt)` eases the camera towards
//! where the input has put its goal; `to_camera` gives the renderer a `scene::Camera`.
//!
//! The pose is yaw about world +Y, then pitch, then roll (kept from a glTF camera, never changed
//! by input), a distance, and a pivot that is the target while orbiting and the eye while flying.
//! Damping each of those numbers separately, towards a goal, keeps an orbit on its sphere while
//! it eases and makes the result independent of how the time is cut into frames.

use std::f32::consts::{FRAC_PI_2, PI, TAU};

use glam::{EulerRot, Mat4, Quat, Vec3};

use crate::scene::camera::{Camera, Projection};

/// Input stops one degree short of straight up or down: at the pole yaw would only spin the
/// image, and the next drag could carry the camera over the top, upside down.
const PITCH_LIMIT: f32 = FRAC_PI_2 - PI / 180.0;
/// The closest the wheel gets to the target, in scene radii: dollying is multiplicative, so
/// this bound only keeps the steps from becoming uselessly small.
const MIN_DISTANCE: f32 = 1e-2;
/// The farthest the wheel goes, in scene radii, so that it cannot overflow.
const MAX_DISTANCE: f32 = 1e4;
/// Motion below this is not worth restarting the path tracer's accumulation: radians, and
/// fractions of the nearer of the scene radius and the distance (either way about an eightieth
/// of a pixel of a 45 degree, 1000 pixel view).
const SETTLE: f32 = 1e-5;
/// The viewport assumed until `set_viewport`.
const DEFAULT_VIEWPORT: (u32, u32) = (1280, 720);

/// How input maps to motion. Angles are per viewport height so the feel does not depend on the
/// window's size; speeds are per scene radius so it does not depend on the scene's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {
    /// Orbit radians for a drag across the viewport's height.
    pub orbit_speed: f32,
    /// Fly-look radians for a drag across the viewport's height.
    pub look_speed: f32,
    /// Distance factor per wheel step towards the target.
    pub dolly_factor: f32,
    /// Fly speed in scene radii per second.
    pub fly_speed: f32,
    /// Fly speed factor while shift is held.
    pub fast_factor: f32,
    /// Time constant of the easing, seconds: about 95% of a move is done after 3 tau.
    pub tau: f32,
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            orbit_speed: PI,
            look_speed: FRAC_PI_2,
            dolly_factor: 0.9,
            fly_speed: 1.0,
            fast_factor: 4.0,
            tau: 0.05,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Pose {
    pivot: Vec3,
    yaw: f32,
    pitch: f32,
    roll: f32,
    distance: f32,
}

impl Pose {
    fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw)
            * Quat::from_rotation_x(self.pitch)
            * Quat::from_rotation_z(self.roll)
    }

    /// (eye, target): the pivot is the target when orbiting and the eye when flying.
    fn eye_target(&self, fly: bool) -> (Vec3, Vec3) {
        let offset = self.rotation() * Vec3::NEG_Z * self.distance;
        if fly {
            (self.pivot, self.pivot + offset)
        } else {
            (self.pivot - offset, self.pivot)
        }
    }
}

/// The viewer's camera: call the input methods as events arrive, `set_movement` and `update`
/// once a frame, then `to_camera` and `take_moved`.
#[derive(Clone, Debug)]
pub struct CameraControl {
    pub tuning: Tuning,
    projection: Projection,
    centre: Vec3,
    radius: f32,
    viewport: (f32, f32),
    initial: Pose,
    current: Pose,
    goal: Pose,
    /// The pose of the last reported move. Measuring from here rather than from the previous
    /// frame stops many small settling steps from adding up to a visible move never reported.
    reported: Pose,
    fly: bool,
    movement: Vec3,
    fast: bool,
    /// The goal is the initial pose: on settling, snap to it bit for bit.
    resetting: bool,
    moved: bool,
}

impl CameraControl {
    /// Starts from a scene's camera. `bounds` (as `Scene::bounds` gives them) set the speeds and
    /// what `frame` shows; the target is where the view axis passes closest to their centre.
    pub fn from_camera(camera: &Camera, bounds: Option<(Vec3, Vec3)>) -> Self {
        // The importer's fallback for an empty scene.
        let (lo, hi) = bounds.unwrap_or((Vec3::splat(-1.0), Vec3::ONE));
        let centre = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-3);
        let (_, rotation, eye) = camera.transform.to_scale_rotation_translation();
        let (yaw, pitch, roll) = rotation.normalize().to_euler(EulerRot::YXZ);
        let mut pose = Pose {
            pivot: eye,
            yaw,
            pitch,
            roll,
            distance: 1.0,
        };
        let forward = pose.rotation() * Vec3::NEG_Z;
        let along = (centre - eye).dot(forward);
        // Looking away from the scene, or standing at its centre: orbit a point in front, as
        // far away as the scene is.
        pose.distance = if along > MIN_DISTANCE * radius {
            along
        } else {
            (centre - eye).length().max(radius)
        };
        pose.pivot = eye + forward * pose.distance;
        Self {
            tuning: Tuning::default(),
            projection: camera.projection,
            centre,
            radius,
            viewport: (DEFAULT_VIEWPORT.0 as f32, DEFAULT_VIEWPORT.1 as f32),
            initial: pose,
            current: pose,
            goal: pose,
            reported: pose,
            fly: false,
            movement: Vec3::ZERO,
            fast: false,
            resetting: false,
            moved: false,
        }
    }

    /// The window's size in pixels: drags are measured against its height, and `frame` fits
    /// its aspect.
    pub fn set_viewport(&mut self, width: u32, height: u32) {
        self.viewport = (width.max(1) as f32, height.max(1) as f32);
    }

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

    /// The camera to render. The projection is the initial camera's; an orthographic one's
    /// ymag scales with the distance, so that the wheel zooms it.
    pub fn to_camera(&self) -> Camera {
        let (eye, _) = self.current.eye_target(self.fly);
        Camera {
            transform: Mat4::from_rotation_translation(self.current.rotation(), eye),
            projection: match self.projection {
                Projection::Orthographic { .. } => Projection::Orthographic {
                    ymag: self.ymag(&self.current),
                },
                perspective => perspective,
            },
        }
    }

    /// Whether the camera has moved visibly since the last call, i.e. whether to restart
    /// accumulation. Easing's last, invisible steps do not count.
    pub fn take_moved(&mut self) -> bool {
        std::mem::take(&mut self.moved)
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

    fn ymag(&self, pose: &Pose) -> f32 {
        match self.projection {
            // Exactly the initial ymag at the initial distance.
            Projection::Orthographic { ymag } => ymag * (pose.distance / self.initial.distance),
            Projection::Perspective { .. } => 0.0,
        }
    }

    /// The view's height in metres at the target's depth.
    fn view_height(&self, pose: &Pose) -> f32 {
        match self.projection {
            Projection::Perspective { yfov, .. } => 2.0 * pose.distance * (0.5 * yfov).tan(),
            Projection::Orthographic { .. } => 2.0 * self.ymag(pose),
        }
    }

    /// The distance at which the bounding sphere fits the narrower field of view.
    fn fit_distance(&self) -> f32 {
        let aspect = self.viewport.0 / self.viewport.1;
        let distance = match self.projection {
            // As `Camera::frame_bounds`, but with this camera's field of view.
            Projection::Perspective { yfov, .. } => {
                let half = (0.5 * yfov).tan();
                self.radius / half.min(half * aspect).atan().sin()
            }
            // ymag follows the distance: pick the distance whose ymag holds the sphere.
            Projection::Orthographic { ymag } => {
                self.initial.distance * (self.radius / aspect.min(1.0)) / ymag
            }
        };
        distance.max(MIN_DISTANCE * self.radius)
    }

    /// Too near to see: see `SETTLE`. The ulp term is there because far from the origin f32
    /// positions cannot get any nearer.
    fn close(&self, a: &Pose, b: &Pose) -> bool {
        let metres =
            SETTLE * self.radius.min(b.distance) + 4.0 * f32::EPSILON * b.pivot.abs().max_element();
        a.pivot.distance(b.pivot) <= metres
            && (a.yaw - b.yaw).abs() <= SETTLE
            && (a.pitch - b.pitch).abs() <= SETTLE
            && (a.roll - b.roll).abs() <= SETTLE
            && (a.distance / b.distance).ln().abs() <= SETTLE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Input = fn(&mut CameraControl);

    const W: u32 = 800;
    const H: u32 = 600;

    fn bounds() -> (Vec3, Vec3) {
        (Vec3::new(-1.0, -0.5, -1.0), Vec3::new(1.0, 1.5, 1.0))
    }

    fn control() -> CameraControl {
        let camera = Camera::look_at(Vec3::new(1.0, 2.0, 5.0), Vec3::new(0.0, 0.5, 0.0), 0.8);
        let mut c = CameraControl::from_camera(&camera, Some(bounds()));
        c.set_viewport(W, H);
        c
    }

    /// 40 tau: far past any visible easing.
    fn settle(c: &mut CameraControl) {
        for _ in 0..200 {
            c.update(0.01);
        }
    }

    fn eye(c: &CameraControl) -> Vec3 {
        c.to_camera().position()
    }

    fn target(c: &CameraControl) -> Vec3 {
        c.current.eye_target(c.fly).1
    }

    fn assert_near(a: Vec3, b: Vec3, tolerance: f32, what: &str) {
        assert!(
            a.distance(b) <= tolerance,
            "{what}: {a} vs {b} ({} > {tolerance})",
            a.distance(b)
        );
    }

    fn assert_cameras_near(a: &Camera, b: &Camera, tolerance: f32, what: &str) {
        let (a, b) = (a.transform.to_cols_array(), b.transform.to_cols_array());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= tolerance, "{what}: {a:?} vs {b:?}");
        }
    }

    #[test]
    fn orbit_keeps_the_distance_and_a_full_turn_returns() {
        let mut c = control();
        let (start, centre) = (eye(&c), target(&c));
        let d = start.distance(centre);
        let full_turn = TAU / c.tuning.orbit_speed * H as f32;
        for i in 0..20 {
            // A wobble up and down on the way; it sums to zero.
            let dy = if i % 2 == 0 { 40.0 } else { -40.0 };
            c.orbit(full_turn / 20.0, dy);
            for _ in 0..5 {
                c.update(0.01);
                assert!((eye(&c).distance(centre) / d - 1.0).abs() < 1e-5);
                assert_near(target(&c), centre, 1e-6, "target");
            }
        }
        settle(&mut c);
        assert_near(eye(&c), start, 1e-4 * d, "eye after a full turn");

        // Half a turn puts the eye on the far side, level with where it was.
        c.orbit(full_turn / 2.0, 0.0);
        settle(&mut c);
        let mirrored = 2.0 * centre - start;
        assert_near(
            eye(&c),
            Vec3::new(mirrored.x, start.y, mirrored.z),
            1e-4 * d,
            "eye after half a turn",
        );

        // Dragging right turns the scene right (the eye goes left); down shows its top.
        let mut c = control();
        let (start, camera) = (eye(&c), c.to_camera());
        c.orbit(20.0, 10.0);
        settle(&mut c);
        let step = eye(&c) - start;
        assert!(
            step.dot(camera.transform.x_axis.truncate()) < 0.0,
            "orbit x"
        );
        assert!(step.y > 0.0, "orbit y");
        // Looking right and down turns the view right and down.
        let mut c = control();
        c.look(20.0, 10.0);
        settle(&mut c);
        let turned = c.to_camera().forward() - camera.forward();
        assert!(
            turned.dot(camera.transform.x_axis.truncate()) > 0.0,
            "look x"
        );
        assert!(turned.y < 0.0, "look y");
    }

    #[test]
    fn pitch_stops_short_of_the_poles() {
        let drags: [fn(&mut CameraControl, f32); 2] =
            [|c, dy| c.orbit(0.0, dy), |c, dy| c.look(0.0, dy)];
        for drag in drags {
            let mut c = control();
            for (dy, sign) in [(1e6, -1.0), (-1e6, 1.0), (3e6, -1.0)] {
                // In one drag and in many.
                drag(&mut c, dy);
                c.update(0.01);
                for _ in 0..50 {
                    drag(&mut c, dy / 50.0);
                    c.update(0.01);
                }
                settle(&mut c);
                let camera = c.to_camera();
                let pitch = camera.forward().y.asin();
                assert!((pitch - sign * PITCH_LIMIT).abs() < 1e-4, "pitch {pitch}");
                // Not upside down.
                assert!(camera.transform.y_axis.y > 0.0);
            }
        }
    }

    #[test]
    fn pan_keeps_the_point_under_the_cursor() {
        let mut c = control();
        let before = c.to_camera();
        let centre = target(&c);
        let d = eye(&c).distance(centre);
        // Right 30 pixels and up 20.
        c.pan(30.0, -20.0);
        settle(&mut c);
        let after = c.to_camera();
        assert_near(after.forward(), before.forward(), 1e-6, "view direction");
        let pixels_per_metre = H as f32 / (2.0 * d * (0.5 * before.yfov()).tan());
        let v = after.transform.inverse().transform_point3(centre);
        assert!((v.x * pixels_per_metre - 30.0).abs() < 1e-3, "x {v}");
        assert!((v.y * pixels_per_metre - 20.0).abs() < 1e-3, "y {v}");
        assert!((v.z + d).abs() < 1e-5 * d, "z {v}");
        let moved = target(&c).distance(centre);
        assert!((moved * pixels_per_metre - 1300f32.sqrt()).abs() < 1e-3);
    }

    #[test]
    fn pan_is_the_same_while_flying() {
        let mut a = control();
        let mut b = control();
        b.look(0.0, 0.0);
        a.pan(-12.0, 7.0);
        b.pan(-12.0, 7.0);
        settle(&mut a);
        settle(&mut b);
        assert_cameras_near(&a.to_camera(), &b.to_camera(), 1e-5, "pan");
    }

    #[test]
    fn dolly_is_multiplicative_and_never_reaches_the_target() {
        let mut c = control();
        let centre = target(&c);
        let back = (eye(&c) - centre).normalize();
        let d0 = eye(&c).distance(centre);
        for (steps, total) in [(1.0, 1.0), (2.0, 3.0), (-3.0, 0.0), (-0.5, -0.5)] {
            c.dolly(steps);
            settle(&mut c);
            let expected = d0 * 0.9f32.powf(total);
            assert!((eye(&c).distance(centre) / expected - 1.0).abs() < 1e-5);
            assert_near(target(&c), centre, 1e-6, "target");
        }
        c.dolly(1e4);
        for _ in 0..100 {
            c.update(0.01);
            let offset = eye(&c) - centre;
            assert!(offset.dot(back) > 0.0, "passed the target");
            assert_near(offset.normalize(), back, 1e-4, "off the axis");
        }
        settle(&mut c);
        let d = eye(&c).distance(centre);
        assert!((d / (MIN_DISTANCE * c.radius) - 1.0).abs() < 1e-4, "{d}");
        // Back out: a step from the closest point is still a factor.
        c.dolly(-1.0);
        settle(&mut c);
        assert!((eye(&c).distance(centre) / (d / 0.9) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn fly_moves_at_speed_along_the_view_and_orbits_on_seamlessly() {
        for (fast, factor) in [(false, 1.0), (true, 4.0)] {
            let mut c = control();
            let start = c.to_camera();
            c.set_movement(Vec3::Z, fast);
            for _ in 0..100 {
                c.update(0.01);
            }
            c.set_movement(Vec3::ZERO, fast);
            settle(&mut c);
            let speed = c.tuning.fly_speed * c.radius * factor;
            let expected = start.position() + start.forward() * speed;
            assert_near(eye(&c), expected, 1e-4 * speed, "forward");
            assert_near(c.to_camera().forward(), start.forward(), 1e-6, "direction");

            // Up is world up, whatever the view; right is the camera's.
            c.set_movement(Vec3::new(1.0, 1.0, 0.0), false);
            for _ in 0..50 {
                c.update(0.01);
            }
            c.set_movement(Vec3::ZERO, false);
            settle(&mut c);
            let sideways = (start.transform.x_axis.truncate() + Vec3::Y).normalize();
            let speed = c.tuning.fly_speed * c.radius;
            assert_near(
                eye(&c),
                expected + sideways * speed * 0.5,
                1e-4 * speed,
                "right and up",
            );

            // Looking turns about the eye; orbiting then turns about the point in front.
            let here = eye(&c);
            c.look(80.0, 30.0);
            settle(&mut c);
            assert_near(eye(&c), here, 1e-5, "look moved the eye");
            let camera = c.to_camera();
            let distance = c.goal.distance;
            c.orbit(0.0, 0.0);
            assert_cameras_near(&c.to_camera(), &camera, 1e-5, "switching to orbit");
            assert_near(
                target(&c),
                here + camera.forward() * distance,
                1e-5,
                "orbit target",
            );
            c.update(0.01);
            assert_cameras_near(&c.to_camera(), &camera, 1e-5, "orbiting after flying");
        }
    }

    #[test]
    fn easing_does_not_depend_on_the_frame_rate() {
        let inputs: [(&str, Input); 6] = [
            ("orbit", |c| c.orbit(120.0, -45.0)),
            ("pan", |c| c.pan(-60.0, 25.0)),
            ("dolly", |c| c.dolly(-4.0)),
            ("frame", |c| {
                c.pan(200.0, 100.0);
                settle(c);
                c.frame()
            }),
            ("look", |c| c.look(70.0, 20.0)),
            ("fly", |c| {
                c.look(-50.0, 10.0);
                c.set_movement(Vec3::new(0.5, -1.0, 1.0), true)
            }),
        ];
        for (what, input) in inputs {
            let mut one = control();
            input(&mut one);
            let mut many = one.clone();
            let start = one.to_camera();
            one.update(0.1);
            for _ in 0..100 {
                many.update(0.001);
            }
            let (a, b) = (one.to_camera(), many.to_camera());
            // Still on the way, or the test proves nothing.
            let change = (a.transform - start.transform).abs().to_cols_array();
            assert!(change.iter().any(|&x| x > 1e-3), "{what}");
            assert!(!one.close(&one.current, &one.goal), "{what} settled");
            assert_cameras_near(&a, &b, 1e-4 * one.radius, what);
        }
    }

    #[test]
    fn frame_fits_the_bounding_sphere() {
        let centre = Vec3::new(3.0, -1.0, 2.0);
        let radius = 1.5;
        let half = Vec3::splat(radius / 3f32.sqrt());
        let yfov = 0.7;
        let camera = Camera::look_at(
            centre + Vec3::new(10.0, 4.0, -7.0),
            centre + Vec3::new(1.0, 0.0, 0.0),
            yfov,
        );
        for (w, h) in [(1600, 800), (600, 1200), (1000, 1000)] {
            let aspect = w as f32 / h as f32;
            let mut c = CameraControl::from_camera(&camera, Some((centre - half, centre + half)));
            c.set_viewport(w, h);
            c.orbit(100.0, 50.0);
            settle(&mut c);
            let direction = c.to_camera().forward();
            c.frame();
            settle(&mut c);
            let framed = c.to_camera();
            assert_near(framed.forward(), direction, 1e-6, "direction");
            let d = framed.position().distance(centre);
            // The view axis passes through the centre.
            assert_near(
                framed.position() + framed.forward() * d,
                centre,
                1e-5,
                "axis",
            );
            let vertical = 0.5 * yfov;
            let horizontal = ((0.5 * yfov).tan() * aspect).atan();
            let sphere = (radius / d).asin();
            assert!(
                (sphere - vertical.min(horizontal)).abs() < 1e-5,
                "{w}x{h}: sphere half-angle {sphere}, view {vertical} x {horizontal}"
            );
        }
    }

    #[test]
    fn reset_restores_the_initial_camera_exactly() {
        // Straight, and where resetting the short way shifts the goal by a turn, which f32 cannot
        // undo exactly.
        let yaw: f32 = 0.6;
        let shifted = Vec3::new(0.0, 0.5, 0.0) + 5.0 * Vec3::new(yaw.sin(), 0.0, yaw.cos());
        for (eye, turns, shift) in [
            (Vec3::new(1.0, 2.0, 5.0), 2.7, false),
            (shifted, 0.57, true),
        ] {
            let camera = Camera::look_at(eye, Vec3::new(0.0, 0.5, 0.0), 0.8);
            let mut c = CameraControl::from_camera(&camera, Some(bounds()));
            c.set_viewport(W, H);
            let initial = c.to_camera();
            let full_turn = TAU / c.tuning.orbit_speed * H as f32;
            c.orbit(turns * full_turn, 80.0);
            c.pan(30.0, 40.0);
            c.dolly(3.0);
            settle(&mut c);
            c.look(-40.0, 15.0);
            c.set_movement(Vec3::X, true);
            for _ in 0..30 {
                c.update(0.016);
            }
            c.set_movement(Vec3::ZERO, false);
            c.reset();
            // The short way round.
            assert!((c.current.yaw - c.goal.yaw).abs() <= PI);
            assert_eq!((c.goal.yaw - c.initial.yaw).abs() > PI, shift);
            settle(&mut c);
            assert_eq!(c.to_camera(), initial);
            assert_eq!(c.current, c.initial);
        }
    }

    #[test]
    fn from_camera_to_camera_round_trips() {
        let (lo, hi) = bounds();
        let rolled = {
            let mut camera = Camera::look_at(Vec3::new(-3.0, 1.0, 2.0), Vec3::ZERO, 0.5);
            camera.transform *= Mat4::from_rotation_z(0.4);
            camera
        };
        let cameras = [
            Camera::look_at(Vec3::new(1.0, 2.0, 5.0), Vec3::ZERO, 0.8),
            Camera::look_at(Vec3::new(-20.0, -3.0, -9.0), Vec3::new(0.5, 0.0, 0.2), 1.2),
            rolled,
            // Nearly and exactly straight down.
            Camera::look_at(Vec3::new(0.0, 6.0, 0.01), Vec3::ZERO, 0.8),
            Camera::look_at(Vec3::new(0.0, 6.0, 0.0), Vec3::ZERO, 0.8),
            // Looking away from the scene, and from inside it.
            Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::new(0.0, 0.0, 9.0), 0.8),
            Camera::look_at(Vec3::new(0.1, 0.5, 0.0), Vec3::new(1.0, 0.5, 0.0), 0.8),
            Camera {
                projection: Projection::Orthographic { ymag: 2.5 },
                ..Camera::look_at(Vec3::new(4.0, 4.0, 4.0), Vec3::ZERO, 0.0)
            },
            Camera::frame_bounds(lo, hi, 1.5),
        ];
        for camera in &cameras {
            for bounds in [Some((lo, hi)), None] {
                let c = CameraControl::from_camera(camera, bounds);
                let out = c.to_camera();
                assert_cameras_near(&out, camera, 1e-5, "round trip");
                assert_eq!(out.projection, camera.projection);
                let d = c.goal.distance;
                assert!(d >= MIN_DISTANCE * c.radius && d.is_finite(), "{d}");
            }
        }
    }

    #[test]
    fn orthographic_zoom_and_pan() {
        let camera = Camera {
            projection: Projection::Orthographic { ymag: 2.0 },
            ..Camera::look_at(Vec3::new(0.0, 0.5, 6.0), Vec3::new(0.0, 0.5, 0.0), 0.0)
        };
        let mut c = CameraControl::from_camera(&camera, Some(bounds()));
        c.set_viewport(W, H);
        c.dolly(2.0);
        settle(&mut c);
        let Projection::Orthographic { ymag } = c.to_camera().projection else {
            panic!("orthographic expected");
        };
        assert!((ymag / (2.0 * 0.81) - 1.0).abs() < 1e-5, "{ymag}");
        // One viewport height of drag pans by one view height.
        let before = target(&c);
        c.pan(0.0, H as f32);
        settle(&mut c);
        assert_near(target(&c) - before, Vec3::Y * 2.0 * ymag, 1e-4, "pan");
        c.frame();
        settle(&mut c);
        let Projection::Orthographic { ymag } = c.to_camera().projection else {
            panic!("orthographic expected");
        };
        assert!((ymag / c.radius - 1.0).abs() < 1e-5, "{ymag}");
    }

    #[test]
    fn take_moved_reports_visible_motion_only() {
        let mut c = control();
        assert!(!c.take_moved());
        for _ in 0..60 {
            c.update(1.0 / 60.0);
            assert!(!c.take_moved(), "a still camera moved");
        }
        let inputs: [Input; 4] = [
            |c| c.orbit(10.0, 0.0),
            |c| c.pan(0.0, 3.0),
            |c| c.dolly(1.0),
            |c| c.look(-2.0, 1.0),
        ];
        for input in inputs {
            input(&mut c);
            c.update(1.0 / 60.0);
            assert!(c.take_moved(), "input did not move");
            // Settles within two seconds, then stays still.
            for _ in 0..120 {
                c.update(1.0 / 60.0);
            }
            c.take_moved();
            for _ in 0..120 {
                c.update(1.0 / 60.0);
                assert!(!c.take_moved(), "settled camera moved");
            }
            assert_eq!(c.current, c.goal);
        }
        // Flying moves every frame while a key is held.
        c.set_movement(Vec3::Z, false);
        for _ in 0..10 {
            c.update(1.0 / 60.0);
            assert!(c.take_moved());
        }
        c.set_movement(Vec3::ZERO, false);
        for _ in 0..120 {
            c.update(1.0 / 60.0);
        }
        c.take_moved();
        c.update(1.0 / 60.0);
        assert!(!c.take_moved());
    }

    #[test]
    fn unreported_motion_stays_invisible_at_any_frame_rate() {
        // At 2 kHz each easing step is tiny, but what is on screen must never drift further than
        // the settling threshold from what accumulation last restarted with.
        let mut c = control();
        c.orbit(10.0, 0.0);
        c.dolly(0.5);
        let mut shown = c.to_camera();
        for _ in 0..4000 {
            c.update(0.0005);
            let now = c.to_camera();
            if c.take_moved() {
                shown = now.clone();
            }
            // Not angle_between: acos cannot resolve angles this small in f32.
            let turned = now.forward().cross(shown.forward()).length();
            let slid = now.position().distance(shown.position());
            assert!(turned < 2.0 * SETTLE, "turned {turned} unreported");
            assert!(
                slid < 2.0 * SETTLE * c.goal.distance,
                "slid {slid} unreported"
            );
        }
        assert_eq!(c.current, c.goal);
    }

    #[test]
    fn settles_far_from_the_origin() {
        let offset = Vec3::new(1e4, -2e4, 5e3);
        let camera = Camera::look_at(offset + Vec3::new(0.0, 1.0, 4.0), offset, 0.8);
        let (lo, hi) = bounds();
        let mut c = CameraControl::from_camera(&camera, Some((lo + offset, hi + offset)));
        c.orbit(25.0, 10.0);
        c.pan(5.0, 5.0);
        for _ in 0..180 {
            c.update(1.0 / 60.0);
        }
        c.take_moved();
        c.update(1.0 / 60.0);
        assert!(!c.take_moved());
    }
}
