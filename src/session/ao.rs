//! The headless AO session: a frame runtime of its own running the AO chain (render/compose.rs),
//! for `vkrt render --mode ao`, `bench` and the tests. The last frame of each `render` call reads
//! the resolved image and its picture back.

use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::PassTimes;
use crate::render::compose::Compose;
use crate::render::runtime::{FrameRuntime, HostKey, Readback};
use crate::render::scene_gpu::SceneGpu;
use crate::render::techniques::ao::{Ao, AoOutput, AoSettings};
use crate::scene::Camera;
use std::sync::Arc;

const IMAGE: HostKey<f32> = HostKey::new("ao image");
const PICTURE: HostKey<u8> = HostKey::new("ao picture");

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

pub struct AoSession {
    runtime: FrameRuntime,
    compose: Compose,
    technique: Ao,
    /// What the last frame of the last `render` call read back.
    last: Option<(Readback<f32>, Readback<u8>)>,
}

impl AoSession {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: AoSettings,
    ) -> GpuResult<AoSession> {
        let technique = Ao::new(ctx, scene.clone(), camera, settings)?;
        let runtime = FrameRuntime::new(ctx, scene, DEFAULT_FRAMES_IN_FLIGHT, "ao")?;
        Ok(AoSession {
            runtime,
            compose: Compose::new(ctx)?,
            technique,
            last: None,
        })
    }

    /// Renders `frames` frames, reading the last one back; `progress` is told each frame.
    pub fn render(&mut self, frames: u32, mut progress: impl FnMut(u32)) -> GpuResult<()> {
        for k in 0..frames {
            let mut frame = self.runtime.begin()?;
            let declared = self
                .compose
                .ao(&mut frame, &mut self.technique)
                .and_then(|out| match k + 1 == frames {
                    false => Ok(None),
                    true => frame.read_back_all("readback", |r| {
                        Ok(Some((
                            r.add(IMAGE, out.linear)?,
                            r.add(PICTURE, out.picture)?,
                        )))
                    }),
                });
            frame.submit()?;
            if let Some(read) = declared? {
                self.last = Some(read);
            }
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

    fn last(&self) -> GpuResult<(Readback<f32>, Readback<u8>)> {
        self.last
            .ok_or_else(|| GpuError::Invalid("no AO frame has been rendered".into()))
    }

    fn read_resolved(&mut self) -> GpuResult<Vec<f32>> {
        let (image, _) = self.last()?;
        self.runtime.read(&image)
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
        let (_, picture) = self.last()?;
        self.runtime.read(&picture)
    }

    /// The AO as grey linear RGBA.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        let image = self.read_ao()?;
        Ok(image.ao.iter().flat_map(|&a| [a, a, a, 1.0]).collect())
    }
}
