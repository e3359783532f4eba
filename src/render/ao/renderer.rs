//! The headless AO front end: a frame runtime of its own composed with the AO technique, for
//! `vkrt render --mode ao`, `bench` and the tests. The last frame of each `render` call reads
//! the resolved image (and its display encoding) back; the viewer composes the technique with
//! its own runtime instead.

use super::{Ao, AoOutput, AoSettings};
use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::{Context, GpuResult};
use crate::graph::PassTimes;
use crate::render::runtime::FrameRuntime;
use crate::render::scene_gpu::SceneGpu;
use crate::scene::Camera;
use std::sync::Arc;

/// Keys of the host buffers the readback pass fills.
const IMAGE: &str = "ao readback";
const DISPLAY: &str = "ao display readback";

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

pub struct AoRenderer {
    runtime: FrameRuntime,
    technique: Ao,
}

impl AoRenderer {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: AoSettings,
    ) -> GpuResult<AoRenderer> {
        let technique = Ao::new(ctx, scene.clone(), camera, settings)?;
        let runtime = FrameRuntime::new(ctx, scene, DEFAULT_FRAMES_IN_FLIGHT, "ao")?;
        Ok(AoRenderer { runtime, technique })
    }

    /// Renders `frames` frames, reading the last one back; `progress` is told each frame.
    pub fn render(&mut self, frames: u32, mut progress: impl FnMut(u32)) -> GpuResult<()> {
        for k in 0..frames {
            let mut frame = self.runtime.begin()?;
            let declared = self.technique.add_passes(&mut frame).and_then(|out| {
                if k + 1 == frames {
                    frame
                        .read_back("ao readback", &[(IMAGE, out.image), (DISPLAY, out.display)])?;
                }
                Ok(())
            });
            frame.submit()?;
            declared?;
            progress(k + 1);
        }
        self.runtime.wait_all()
    }

    pub fn settings(&self) -> &AoSettings {
        self.technique.settings()
    }

    pub fn frames_done(&self) -> u32 {
        self.technique.frames_done()
    }

    pub fn set_camera(&mut self, camera: &Camera) -> GpuResult<()> {
        self.technique.set_camera(camera)
    }

    pub fn set_settings(&mut self, settings: AoSettings) -> GpuResult<()> {
        self.technique.set_settings(settings)
    }

    pub fn set_output(&mut self, output: AoOutput) {
        self.technique.set_output(output)
    }

    pub fn reset(&mut self) {
        self.technique.reset()
    }

    pub fn graph_dot(&self) -> Option<String> {
        self.runtime.graph_dot()
    }

    pub fn pass_times(&mut self) -> Option<&PassTimes> {
        self.runtime.pass_times()
    }

    fn read_resolved(&mut self) -> GpuResult<Vec<f32>> {
        let s = self.technique.settings();
        let n = (s.width * s.height * 4) as usize;
        self.runtime.read_latest(IMAGE, n)
    }

    /// The last frame read back: AO, support and background per pixel.
    pub fn read_ao(&mut self) -> GpuResult<AoImage> {
        let rgba = self.read_resolved()?;
        let s = self.technique.settings();
        Ok(AoImage {
            width: s.width,
            height: s.height,
            ao: rgba.chunks_exact(4).map(|p| p[0]).collect(),
            support: rgba.chunks_exact(4).map(|p| p[3].max(0.0)).collect(),
            background: rgba.chunks_exact(4).map(|p| p[3] < 0.0).collect(),
        })
    }

    /// The last frame read back as linear RGBA, alpha 1 (the debug views use all channels).
    pub fn read_rgba(&mut self) -> GpuResult<Vec<f32>> {
        let mut rgba = self.read_resolved()?;
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 1.0;
        }
        Ok(rgba)
    }

    /// The last frame's display encoding, made on the GPU: 8-bit sRGB RGBA, alpha 255.
    pub fn read_display(&mut self) -> GpuResult<Vec<u8>> {
        let s = self.technique.settings();
        let n = (s.width * s.height * 4) as usize;
        self.runtime.read_latest(DISPLAY, n)
    }

    /// The AO as grey linear RGBA.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        let image = self.read_ao()?;
        Ok(image.ao.iter().flat_map(|&a| [a, a, a, 1.0]).collect())
    }
}
