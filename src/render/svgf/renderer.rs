//! The headless SVGF front end, for the tests and `vkrt bench --denoise`: a frame runtime of its
//! own with the path tracer (AOVs on, one sample a pixel a frame) and SVGF, as the viewer
//! composes them. Each frame reads back the denoised image and the path tracer's accumulation
//! since the camera last moved.

use super::{Svgf, SvgfInput, SvgfOutput, SvgfSettings, TemporalShader};
use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::render::pathtrace::PathTrace;
use crate::render::pathtracer::PathTracerSettings;
use crate::render::runtime::FrameRuntime;
use crate::render::scene_gpu::SceneGpu;
use crate::scene::Camera;
use std::sync::Arc;

const IMAGE: &str = "svgf readback";
const NOISY: &str = "svgf noisy readback";
const DISPLAY: &str = "svgf display readback";

pub struct SvgfRenderer {
    runtime: FrameRuntime,
    pt: PathTrace,
    svgf: Svgf,
    pt_settings: PathTracerSettings,
    /// Samples per pixel since the path tracer's last restart.
    samples: u32,
    /// Camera moves so far: each restart takes a new seed, so a moving camera does not draw the
    /// same random numbers in every pixel each frame.
    restarts: u32,
}

impl SvgfRenderer {
    /// `pt` gives the backend (resolved here), depth, clamp, seed and sampler; its size is
    /// `settings`'s.
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: SvgfSettings,
        pt: &PathTracerSettings,
        temporal: Option<TemporalShader>,
    ) -> GpuResult<SvgfRenderer> {
        let backend = pt.backend.resolve(ctx)?;
        let (w, h) = (settings.width, settings.height);
        let trace = PathTrace::new(ctx, backend, pt.raygen_override, true, camera, w, h)?;
        let svgf = Svgf::new(ctx, camera, settings, temporal)?;
        let runtime = FrameRuntime::new(ctx, scene, DEFAULT_FRAMES_IN_FLIGHT, "svgf")?;
        Ok(SvgfRenderer {
            runtime,
            pt: trace,
            svgf,
            pt_settings: pt.clone(),
            samples: 0,
            restarts: 0,
        })
    }

    /// Looks through `camera` from the next frame on: SVGF reprojects its history, the path
    /// tracer's accumulation restarts.
    pub fn set_camera(&mut self, camera: &Camera) {
        self.pt.set_camera(camera);
        self.svgf.set_camera(camera);
        self.samples = 0;
        self.restarts += 1;
    }

    pub fn set_output(&mut self, output: SvgfOutput) {
        self.svgf.set_output(output);
    }

    pub fn settings(&self) -> &SvgfSettings {
        self.svgf.settings()
    }

    /// Renders one frame (one sample a pixel) and reads it back.
    pub fn render_frame(&mut self) -> GpuResult<()> {
        let params = PathTracerSettings {
            seed: self
                .pt_settings
                .seed
                .wrapping_add(self.restarts.wrapping_mul(0x9e37_79b9)),
            ..self.pt_settings.clone()
        }
        .params(self.samples, 1);
        let mut frame = self.runtime.begin()?;
        let declared = self.pt.add_passes(&mut frame, &[params]).and_then(|out| {
            let input = out
                .last_dispatch
                .as_ref()
                .and_then(SvgfInput::from_dispatch)
                .ok_or_else(|| GpuError::Invalid("the path tracer traced no AOVs".into()))?;
            let svgf = self.svgf.add_passes(&mut frame, input)?;
            // The display too: a copy in the tonemap's level would see the image in its
            // storage layout.
            frame.read_back(
                "svgf readback",
                &[
                    (IMAGE, svgf.image),
                    (NOISY, out.accumulation),
                    (DISPLAY, svgf.display),
                ],
            )?;
            Ok(())
        });
        frame.submit()?;
        declared?;
        self.samples += 1;
        self.runtime.wait_all()
    }

    fn read(&mut self, key: &str) -> GpuResult<Vec<f32>> {
        let s = self.svgf.settings();
        let n = (s.width * s.height * 4) as usize;
        self.runtime.read_latest(key, n)
    }

    /// The last frame's SVGF output, linear RGBA (alpha 1), rows top to bottom.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        self.read(IMAGE)
    }

    /// The last frame's display encoding: 8-bit sRGB RGBA.
    pub fn read_display(&mut self) -> GpuResult<Vec<u8>> {
        let s = self.svgf.settings();
        let n = (s.width * s.height * 4) as usize;
        self.runtime.read_latest(DISPLAY, n)
    }

    /// The path tracer's running mean since the camera last moved (alpha: its samples).
    pub fn read_noisy(&mut self) -> GpuResult<Vec<f32>> {
        self.read(NOISY)
    }
}
