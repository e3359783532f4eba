//! The headless SVGF session, for the tests and `vkrt bench --denoise`: a frame runtime of its
//! own running the viewer's real-time chain (render/compose.rs: the path tracer with AOVs, one
//! sample a pixel a frame, then SVGF). Each frame reads back the denoised image, its picture and
//! the path tracer's accumulation since the camera last moved.

use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::render::compose::Compose;
use crate::render::runtime::{FrameRuntime, HostKey, Readback};
use crate::render::scene_gpu::SceneGpu;
use crate::render::techniques::pathtrace::{PathTrace, TraceConfig};
use crate::render::techniques::svgf::{Svgf, SvgfOutput, SvgfSettings, TemporalShader};
use crate::scene::Camera;
use crate::session::RenderSettings;
use std::sync::Arc;

const IMAGE: HostKey<f32> = HostKey::new("svgf image");
const NOISY: HostKey<f32> = HostKey::new("svgf noisy");
const PICTURE: HostKey<u8> = HostKey::new("svgf picture");

/// What the last frame read back: the filtered image, the accumulation, the picture.
type Read = (Readback<f32>, Readback<f32>, Readback<u8>);

pub struct SvgfSession {
    runtime: FrameRuntime,
    compose: Compose,
    pt: PathTrace,
    svgf: Svgf,
    pt_settings: RenderSettings,
    /// Samples per pixel since the path tracer's last restart.
    samples: u32,
    /// Camera moves so far: each restart takes a new seed, so a moving camera does not draw the
    /// same random numbers in every pixel each frame.
    restarts: u32,
    last: Option<Read>,
}

impl SvgfSession {
    /// `pt` gives the backend (resolved here), depth, clamp, seed and sampler; its size is
    /// `settings`'s.
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: SvgfSettings,
        pt: &RenderSettings,
        temporal: Option<TemporalShader>,
    ) -> GpuResult<SvgfSession> {
        let backend = pt.backend.resolve(ctx)?;
        let (w, h) = (settings.width, settings.height);
        let features = scene.features;
        let config = TraceConfig {
            backend,
            features,
            aov: true,
            adaptive: None,
            raygen: pt.raygen_override(),
            adaptive_fold: None,
        };
        let trace = PathTrace::new(ctx, &config, camera, w, h)?;
        let svgf = Svgf::new(ctx, camera, settings, temporal)?;
        let runtime = FrameRuntime::new(ctx, scene, DEFAULT_FRAMES_IN_FLIGHT, "svgf")?;
        Ok(SvgfSession {
            runtime,
            compose: Compose::new(ctx)?,
            pt: trace,
            svgf,
            pt_settings: pt.clone(),
            samples: 0,
            restarts: 0,
            last: None,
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
        let params = RenderSettings {
            seed: self
                .pt_settings
                .seed
                .wrapping_add(self.restarts.wrapping_mul(0x9e37_79b9)),
            ..self.pt_settings.clone()
        }
        .params(self.samples, 1);
        let mut frame = self.runtime.begin()?;
        let declared = self
            .compose
            .path_traced_svgf(&mut frame, &mut self.pt, &mut self.svgf, Some(params))
            .and_then(|out| {
                let filtered = out
                    .filtered
                    .ok_or_else(|| GpuError::Invalid("SVGF filtered nothing".into()))?;
                frame.read_back_all("readback", |r| {
                    Ok((
                        r.add(IMAGE, filtered)?,
                        r.add(NOISY, out.linear)?,
                        r.add(PICTURE, out.picture)?,
                    ))
                })
            });
        frame.submit()?;
        self.last = Some(declared?);
        self.samples += 1;
        self.runtime.wait_all()
    }

    fn last(&self) -> GpuResult<Read> {
        self.last
            .ok_or_else(|| GpuError::Invalid("no SVGF frame has been rendered".into()))
    }

    /// The last frame's SVGF output, linear RGBA (alpha 1), rows top to bottom.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        let (image, _, _) = self.last()?;
        self.runtime.read(&image)
    }

    /// The last frame's picture: 8-bit sRGB RGBA.
    pub fn read_display(&mut self) -> GpuResult<Vec<u8>> {
        let (_, _, picture) = self.last()?;
        self.runtime.read(&picture)
    }

    /// The path tracer's running mean since the camera last moved (alpha: its samples).
    pub fn read_noisy(&mut self) -> GpuResult<Vec<f32>> {
        let (_, noisy, _) = self.last()?;
        self.runtime.read(&noisy)
    }
}
