//! The camera as the shaders see it: `CameraConstants`, shared by every technique that looks
//! through a scene camera (the path tracer, AO, SVGF, the ray-ceiling bench).

use super::gpu_types::CameraConstants;
use crate::scene::{Camera, Projection};

/// Camera constants for an image of `width` x `height`; the image's aspect wins over glTF's
/// aspectRatio. Ray-cone terms: a perspective pixel subtends 2 tan(yfov/2) / height radians; an
/// orthographic one is 2 ymag / height metres wide and does not spread.
pub fn camera_constants(camera: &Camera, width: u32, height: u32) -> CameraConstants {
    let aspect = width as f32 / height as f32;
    let (projection, half, spread, pixel_width) = match camera.projection {
        Projection::Perspective { yfov, .. } => {
            let t = (yfov * 0.5).tan();
            (0, t, 2.0 * t / height as f32, 0.0)
        }
        Projection::Orthographic { ymag } => (1, ymag, 0.0, 2.0 * ymag / height as f32),
    };
    CameraConstants {
        world_from_camera: camera.transform.to_cols_array_2d(),
        tan_half_fov_y: half,
        aspect,
        width,
        height,
        projection,
        pixel_spread: spread,
        pixel_width,
        camera_pad: 0,
    }
}
