//! The one place chains are written: which techniques a frame runs, in what order, feeding
//! which outputs to which inputs, and the display pass every chain ends with.
//!
//! ```text
//! path_traced       pathtrace (trace k, accumulate k)            -> display (tonemap)
//! path_traced_svgf  pathtrace (one dispatch, AOVs) -> svgf       -> display (tonemap)
//! ao                ao (gbuffer, prepare, trace, filters, resolve) -> display (sRGB only)
//! path_traced_noise pathtrace (with AOVs)                         -> noise view (false colour)
//! raw_rays          trace, record -> replay (the traversal ceiling: counters only, no picture)
//! ```
//!
//! Sessions and the viewer call these between `FrameRuntime::begin` and `Frame::submit`; what
//! they read back of the outputs, and when, is theirs to say. A picture nothing reads is culled
//! with its pass, so a headless frame that reads only counters runs no display pass.

use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::ImageId;
use crate::render::gpu_types::PathTraceParams;
use crate::render::runtime::Frame;
use crate::render::techniques::ao::Ao;
use crate::render::techniques::display::{Curve, Display, Keep};
use crate::render::techniques::noise_view::NoiseView;
use crate::render::techniques::pathtrace::raw_rays::{RawRays, RawRaysOutputs};
use crate::render::techniques::pathtrace::{PathTrace, PathTraceOutputs};
use crate::render::techniques::svgf::{Svgf, SvgfInput};
use std::sync::Arc;

/// The runtime's keys of the pictures a chain keeps across frames.
const PATH_TRACED_PICTURE: &str = "path traced picture";
const SVGF_PICTURE: &str = "svgf picture";

/// What one frame of a chain made.
#[derive(Clone, Copy, Debug)]
pub struct Composed {
    /// The picture: 8-bit sRGB, opaque, at the chain's size.
    pub picture: ImageId,
    /// The linear image it shows (the path tracer's accumulation, SVGF's input's running mean,
    /// or AO's resolved image): what a screenshot saves as EXR.
    pub linear: ImageId,
    /// The path tracer's outputs, when the chain traced paths.
    pub path: Option<PathTraceOutputs>,
    /// SVGF's output (linear), when it filtered this frame.
    pub filtered: Option<ImageId>,
}

/// The chains, with the display pass they share.
pub struct Compose {
    display: Display,
    noise_view: NoiseView,
    /// The accumulation version (`PathTrace::version`) the kept path-traced picture shows.
    path_traced_shows: Option<u64>,
}

impl Compose {
    pub fn new(ctx: &Arc<Context>) -> GpuResult<Compose> {
        Ok(Compose {
            display: Display::new(ctx)?,
            noise_view: NoiseView::new(ctx)?,
            path_traced_shows: None,
        })
    }

    /// The path tracer's frame: `dispatches` traced and folded into the accumulation, then its
    /// picture. With `keep` the picture is kept across frames and remade only when the
    /// accumulation changed (the viewer's converged picture costs nothing to show); otherwise it
    /// is a transient that aliases the sample images.
    pub fn path_traced<'a>(
        &'a mut self,
        frame: &mut Frame<'_, 'a>,
        pt: &'a mut PathTrace,
        dispatches: &[PathTraceParams],
        keep: bool,
    ) -> GpuResult<Composed> {
        let out = pt.add_passes(frame, dispatches)?;
        let keep = self.keep_path_traced(keep, out.version);
        let display: &'a Display = &self.display;
        let picture = display.add_pass(frame, "display", out.accumulation, Curve::Tonemap, keep)?;
        Ok(Composed {
            picture,
            linear: out.accumulation,
            path: Some(out),
            filtered: None,
        })
    }

    /// The viewer's real-time path-traced view: one dispatch of paths with their first-hit
    /// AOVs, filtered by SVGF, then its picture (kept). A frame with no dispatch (the sample
    /// target is reached) shows SVGF's last picture, or the path tracer's accumulation when
    /// SVGF has filtered nothing since its reset (it would converge to that).
    pub fn path_traced_svgf<'a>(
        &'a mut self,
        frame: &mut Frame<'_, 'a>,
        pt: &'a mut PathTrace,
        svgf: &'a mut Svgf,
        dispatch: Option<PathTraceParams>,
    ) -> GpuResult<Composed> {
        let out = pt.add_passes(frame, dispatch.as_slice())?;
        let input = match &out.last_dispatch {
            None => None,
            Some(d) => Some(
                SvgfInput::from_dispatch(d)
                    .ok_or_else(|| GpuError::Invalid("SVGF needs the path tracer's AOVs".into()))?,
            ),
        };
        let svgf_picture = |fresh| Keep::As {
            key: SVGF_PICTURE,
            fresh,
        };
        let mut filtered = None;
        let picture = match input {
            Some(input) => {
                let image = svgf.add_passes(frame, input)?.image;
                filtered = Some(image);
                let display: &'a Display = &self.display;
                display.add_pass(
                    frame,
                    "svgf display",
                    image,
                    Curve::Tonemap,
                    svgf_picture(true),
                )?
            }
            // The last filtered picture stays (the pass does not run: the input only sizes it).
            None if svgf.frames_done() > 0 => {
                let display: &'a Display = &self.display;
                let (image, keep) = (out.accumulation, svgf_picture(false));
                display.add_pass(frame, "svgf display", image, Curve::Tonemap, keep)?
            }
            None => {
                let keep = self.keep_path_traced(true, out.version);
                let display: &'a Display = &self.display;
                display.add_pass(frame, "display", out.accumulation, Curve::Tonemap, keep)?
            }
        };
        Ok(Composed {
            picture,
            linear: out.accumulation,
            path: Some(out),
            filtered,
        })
    }

    /// One AO frame, then its picture (AO and the G-buffer views lie in [0, 1]: no tone map).
    pub fn ao<'a>(&'a mut self, frame: &mut Frame<'_, 'a>, ao: &'a mut Ao) -> GpuResult<Composed> {
        let out = ao.add_passes(frame)?;
        let display: &'a Display = &self.display;
        let picture = display.add_pass(frame, "ao display", out.image, Curve::Srgb, Keep::No)?;
        Ok(Composed {
            picture,
            linear: out.image,
            path: None,
            filtered: None,
        })
    }

    /// The path tracer's frame shown as its noise: each pixel's relative standard error in false
    /// colour (the path tracer must trace AOVs: the view reads their sum of squared deviations).
    pub fn path_traced_noise<'a>(
        &'a mut self,
        frame: &mut Frame<'_, 'a>,
        pt: &'a mut PathTrace,
        dispatches: &[PathTraceParams],
    ) -> GpuResult<Composed> {
        let (w, h) = pt.size();
        let out = pt.add_passes(frame, dispatches)?;
        let [.., moments] = out.aovs.ok_or_else(|| {
            GpuError::Invalid("the noise view needs the path tracer's AOVs".into())
        })?;
        let view: &'a NoiseView = &self.noise_view;
        let picture = view.add_pass(frame, out.accumulation, moments, w, h)?;
        Ok(Composed {
            picture,
            linear: out.accumulation,
            path: Some(out),
            filtered: None,
        })
    }

    /// The traversal ceiling's frame: the path tracer's sample, then the same rays logged and
    /// replayed bare; only their counters leave the GPU.
    pub fn raw_rays<'a>(
        &'a self,
        frame: &mut Frame<'_, 'a>,
        rays: &'a RawRays,
        params: &PathTraceParams,
    ) -> GpuResult<RawRaysOutputs> {
        rays.add_passes(frame, params)
    }

    /// How the path tracer's picture is kept: remade when the accumulation it shows changed.
    fn keep_path_traced(&mut self, keep: bool, version: u64) -> Keep {
        if !keep {
            return Keep::No;
        }
        let fresh = self.path_traced_shows != Some(version);
        self.path_traced_shows = Some(version);
        Keep::As {
            key: PATH_TRACED_PICTURE,
            fresh,
        }
    }
}
