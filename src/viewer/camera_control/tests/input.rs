//! Each input, one at a time: orbit, look, pan, dolly, fly and frame move the camera as a user
//! expects, in perspective and orthographic views.

use std::f32::consts::TAU;

use super::*;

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
