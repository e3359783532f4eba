//! What the CPU reads of a frame: the AO image as the readback pass left it in its buffer.
//!
//! ```text
//! graph.rs "ao readback" pass (last frame of a `render` call): output image -> readback buffer
//!   -> read_ao:    AO, sample support and background per pixel (AoImage)
//!   -> read_rgba:  the output's colour (the AO or a G-buffer view), alpha 1
//!   -> read_image: the AO as grey RGBA
//! ```
//!
//! Each waits for the frames in flight first, so it reads what the last submitted frame wrote.

use super::AoRenderer;
use crate::gpu::GpuResult;

/// The AO image as read back: per pixel (rows top to bottom) the AO, the number of samples
/// behind it (0 on a surface: no sample reached the pixel yet, a hole) and whether the pixel is
/// background (nothing drawn: AO 1, support 0).
#[derive(Clone, Debug)]
pub struct AoImage {
    pub width: u32,
    pub height: u32,
    pub ao: Vec<f32>,
    pub support: Vec<f32>,
    pub background: Vec<bool>,
}

impl AoRenderer {
    /// The AO image and its sample support, as of the last `render` call.
    pub fn read_ao(&mut self) -> GpuResult<AoImage> {
        self.frames.wait_all()?;
        let (w, h) = (self.settings.width, self.settings.height);
        let rgba: Vec<f32> = self.sized.readback.read(0, (w * h * 4) as usize)?;
        Ok(AoImage {
            width: w,
            height: h,
            ao: rgba.chunks_exact(4).map(|p| p[0]).collect(),
            support: rgba.chunks_exact(4).map(|p| p[3].max(0.0)).collect(),
            background: rgba.chunks_exact(4).map(|p| p[3] < 0.0).collect(),
        })
    }

    /// The output image's colour as linear RGB plus alpha 1 (the AO, or a G-buffer view), rows
    /// top to bottom, as of the last `render` call.
    pub fn read_rgba(&mut self) -> GpuResult<Vec<f32>> {
        self.frames.wait_all()?;
        let (w, h) = (self.settings.width, self.settings.height);
        let mut rgba: Vec<f32> = self.sized.readback.read(0, (w * h * 4) as usize)?;
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 1.0;
        }
        Ok(rgba)
    }

    /// The AO as linear RGBA (r = g = b = AO, alpha 1), rows top to bottom, as of the last
    /// `render` call.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        let image = self.read_ao()?;
        Ok(image.ao.iter().flat_map(|&a| [a, a, a, 1.0]).collect())
    }
}
