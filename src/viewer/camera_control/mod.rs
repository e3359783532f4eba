//! Orbit, pan, dolly and fly control of the viewer's camera, free of any windowing crate: the
//! window passes pixel deltas, wheel steps and held keys; `update(dt)` eases the camera towards
//! where the input has put its goal; `to_camera` gives the renderer a `scene::Camera`.
//!
//! The pose is yaw about world +Y, then pitch, then roll (kept from a glTF camera, never changed
//! by input), a distance, and a pivot that is the target while orbiting and the eye while flying.
//! Damping each of those numbers separately, towards a goal, keeps an orbit on its sphere while
//! it eases and makes the result independent of how the time is cut into frames.
//!
//! This file holds the pose, the camera's state and what it renders; `input` turns input into a
//! goal, and `easing` moves the camera towards that goal as time passes.

mod easing;
mod input;
#[cfg(test)]
mod tests;

use std::f32::consts::{FRAC_PI_2, PI};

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
}
