//! The camera's unit tests, on an 800 x 600 viewport and a scene about two metres across; the
//! helpers here are shared by both halves.

mod input;
mod settling;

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
