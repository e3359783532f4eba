//! Over time: easing is the same at any frame rate, the camera settles exactly (on reset, far
//! from the origin), a scene camera round-trips, and only visible motion is reported.

use std::f32::consts::{PI, TAU};

use super::*;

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
