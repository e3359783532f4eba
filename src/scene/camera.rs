//! Cameras: glTF perspective and orthographic projections, and framing a scene that has none.

use glam::{Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians. glTF's aspectRatio is kept for information only: the
    /// image's aspect comes from its width and height.
    Perspective {
        yfov: f32,
        aspect_ratio: Option<f32>,
    },
    /// Half the view's height in metres (glTF ymag); the half width follows from the image aspect.
    Orthographic { ymag: f32 },
}

/// Looks down its local -Z with +Y up.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// World from camera (no scale: glTF says camera nodes should not be scaled, and we remove it).
    pub transform: Mat4,
    pub projection: Projection,
}

/// A camera as the file names it, for `--camera NAME|INDEX`.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedCamera {
    pub name: String,
    pub camera: Camera,
}

impl Camera {
    /// A perspective camera at `eye` looking at `target`, +Y up.
    pub fn look_at(eye: Vec3, target: Vec3, yfov: f32) -> Self {
        let up = if (target - eye).normalize().abs().dot(Vec3::Y) > 0.999 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        Self {
            transform: Mat4::look_at_rh(eye, target, up).inverse(),
            projection: Projection::Perspective {
                yfov,
                aspect_ratio: None,
            },
        }
    }

    /// A perspective camera that sees the whole box `lo..hi` at the given image aspect, looking
    /// from the front (+Z, glTF's "forward" for models), a little above and to the right.
    pub fn frame_bounds(lo: Vec3, hi: Vec3, aspect: f32) -> Self {
        let yfov = 45f32.to_radians();
        let centre = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-3);
        // The bounding sphere fits the narrower of the two fields of view.
        let half = (0.5 * yfov).tan();
        let half_min = half.min(half * aspect.max(1e-3)).atan();
        let distance = radius / half_min.sin();
        let dir = Vec3::new(0.25, 0.15, 1.0).normalize();
        Self::look_at(centre + dir * distance, centre, yfov)
    }

    /// The vertical field of view of a perspective camera (0 for orthographic).
    pub fn yfov(&self) -> f32 {
        match self.projection {
            Projection::Perspective { yfov, .. } => yfov,
            Projection::Orthographic { .. } => 0.0,
        }
    }

    pub fn position(&self) -> Vec3 {
        self.transform.w_axis.truncate()
    }

    /// The camera's viewing direction in world space (its -Z).
    pub fn forward(&self) -> Vec3 {
        -self.transform.z_axis.truncate().normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framing_sees_every_corner() {
        let (lo, hi) = (Vec3::new(-1.0, 0.0, -3.0), Vec3::new(2.0, 5.0, 1.0));
        for aspect in [0.5, 1.0, 2.0] {
            let cam = Camera::frame_bounds(lo, hi, aspect);
            let Projection::Perspective { yfov, .. } = cam.projection else {
                panic!("perspective expected");
            };
            let view = cam.transform.inverse();
            let t = (0.5 * yfov).tan();
            for i in 0..8 {
                let c = Vec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                );
                let v = view.transform_point3(c);
                assert!(v.z < 0.0, "corner {c} behind the camera");
                assert!(
                    (v.y / -v.z).abs() <= t * 1.0001,
                    "corner {c} outside vertically"
                );
                assert!(
                    (v.x / -v.z).abs() <= t * aspect * 1.0001,
                    "corner {c} outside horizontally"
                );
            }
        }
    }
}
