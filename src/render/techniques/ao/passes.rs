//! The AO passes of one frame, each declared once on the frame graph: its pipeline, its
//! bindings by reflected name with their resources (accesses follow from reflection), and its
//! dispatch or draw. Long-lived images come from the frame runtime by name: the geometry and
//! the temporal history are history pairs (this frame writes `current`, reads `previous`), the
//! still-camera accumulation and the blue noise are persistent images; the rest is transient.

use super::{
    Ao, AoFilter, AoOutput, AtrousParams, DrawConstants, ResolveParams, ACCUMULATION_FORMAT,
    ALBEDO_FORMAT, DEPTH_FORMAT, FILTERED_FORMAT, GEOMETRY_FORMAT, HISTORY_FORMAT, NORMAL_FORMAT,
    OUTPUT_FORMAT, RAW_FORMAT, VELOCITY_FORMAT,
};
use crate::gpu::memory::upload_image;
use crate::gpu::GpuResult;
use crate::graph::{ImageDesc, ImageId, ResourceState};
use crate::render::runtime::Frame;
use crate::render::techniques::ao::blue_noise;
use ash::vk;

/// The ids of what one AO frame made.
#[derive(Clone, Copy, Debug)]
pub struct AoOutputs {
    /// The resolved image at G-buffer resolution: r = AO (or the debug view's value), a = the
    /// samples behind it, negative on background pixels.
    pub image: ImageId,
}

impl Ao {
    /// Adds one AO frame's passes to `frame` and advances the per-frame schedules.
    pub fn add_passes<'a>(&'a mut self, frame: &mut Frame<'_, 'a>) -> GpuResult<AoOutputs> {
        let (aw, ah) = self.settings.ao_size();
        let storage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
        let ao_desc = |format| ImageDesc::new_2d(aw, ah, format);
        let geometry = frame.history("ao geometry", ao_desc(GEOMETRY_FORMAT), storage)?;
        let filter = self.settings.filter;
        let history = match filter {
            AoFilter::Off => None,
            _ => Some(frame.history("ao history", ao_desc(HISTORY_FORMAT), storage)?),
        };
        let valid = geometry.valid && history.is_none_or(|h| h.valid);
        let jitter = self.set_view(valid);
        let clear = self.begin_frame(jitter);
        let this: &'a Ao = self;
        let s = &this.settings;
        let (w, h) = (s.width, s.height);
        let p = &this.pipelines;
        let sampler = this.sampler.raw;
        let camera = frame.uniform(&this.camera)?;
        let view = frame.uniform(&this.view)?;
        // One scene set for the trace and the G-buffer: both have the scene's set-0 layout.
        let scene = frame.scene_set(&p.trace.layout)?;
        let full_desc = |format| ImageDesc::new_2d(w, h, format);
        let noise_size = blue_noise::SIZE as u32;
        let blue_noise = frame.persistent_image_init(
            "ao blue noise",
            ImageDesc::new_2d(noise_size, noise_size, vk::Format::R32G32B32A32_SFLOAT),
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            |ctx, image| {
                upload_image(
                    ctx,
                    image,
                    &[bytemuck::cast_slice(&blue_noise::texture_rgba32f())],
                    vk::PipelineStageFlags2::COMPUTE_SHADER,
                )?;
                Ok(ResourceState::uploaded(
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                ))
            },
        )?;
        let accumulation = match filter {
            AoFilter::Off => Some(frame.persistent_image(
                "ao accumulation",
                ao_desc(ACCUMULATION_FORMAT),
                storage | vk::ImageUsageFlags::TRANSFER_DST,
            )?),
            _ => None,
        };
        let scene_ids = frame.scene;
        let g = frame.graph();
        let r = g.graph();
        let depth = r.transient_image("depth", full_desc(DEPTH_FORMAT));
        let normal = r.transient_image("normal", full_desc(NORMAL_FORMAT));
        let velocity = r.transient_image("velocity", full_desc(VELOCITY_FORMAT));
        let albedo = r.transient_image("albedo", full_desc(ALBEDO_FORMAT));
        let raw = r.transient_image("ao raw", ao_desc(RAW_FORMAT));
        let output = r.transient_image("ao image", full_desc(OUTPUT_FORMAT));

        let draws = &this.scene.draws;
        g.raster("gbuffer", &p.gbuffer)
            .static_set(scene)
            .uniform("camera", camera)
            .uniform("ao_view", view)
            .vertex_input(scene_ids.vertices, scene_ids.indices)
            .depth(depth, Some(0.0))
            .color(normal, Some([0.0; 4]))
            .color(velocity, Some([0.0; 4]))
            .color(albedo, Some([0.0; 4]))
            .draw(
                vk::Extent2D {
                    width: w,
                    height: h,
                },
                move |pc, layout| {
                    for d in draws.iter() {
                        pc.push_constants_to(
                            layout,
                            &DrawConstants {
                                world_from_object: d.world_from_object.to_cols_array_2d(),
                                material: d.material,
                                ..bytemuck::Zeroable::zeroed()
                            },
                        );
                        pc.draw_indexed(d.index_count, d.first_index, d.vertex_offset as i32);
                    }
                    Ok(())
                },
            )?;
        g.compute("ao prepare", &p.prepare)
            .uniform("camera", camera)
            .uniform("ao_view", view)
            .sampled("depth", depth, sampler)
            .sampled("normals", normal, sampler)
            .image("ao_geometry", geometry.current)
            .dispatch_2d(aw, ah)?;
        let (tw, th) = if s.interleave {
            (aw.div_ceil(2), ah.div_ceil(2))
        } else {
            (aw, ah)
        };
        g.compute("ao trace", &p.trace)
            .static_set(scene)
            .uniform("camera", camera)
            .uniform("ao_view", view)
            .sampled("ao_geometry", geometry.current, sampler)
            .sampled("blue_noise", blue_noise, sampler)
            .image("raw", raw)
            .dispatch_2d(tw, th)?;

        let mut stage_spatial = None;
        // The filters' last image, and where its sample count is (channel, scale).
        let (result, temporal, support_channel, support_scale) = match (accumulation, history) {
            (Some(accumulation), _) => {
                if clear {
                    g.clear_image("clear ao accumulation", accumulation, [0.0; 4]);
                }
                g.compute("ao accumulate", &p.accumulate)
                    .uniform("camera", camera)
                    .uniform("ao_view", view)
                    .sampled("raw", raw, sampler)
                    .image("accumulation", accumulation)
                    .dispatch_2d(aw, ah)?;
                (accumulation, accumulation, 3, 1.0)
            }
            (None, Some(history)) => {
                g.compute("ao temporal", &p.temporal)
                    .uniform("camera", camera)
                    .uniform("ao_view", view)
                    .sampled("raw", raw, sampler)
                    .sampled("ao_geometry", geometry.current, sampler)
                    .sampled("prev_geometry", geometry.previous, sampler)
                    .sampled("prev_history", history.previous, sampler)
                    .sampled("velocity", velocity, sampler)
                    .image("history", history.current)
                    .dispatch_2d(aw, ah)?;
                if filter == AoFilter::Temporal {
                    (history.current, history.current, 1, 255.0)
                } else {
                    let spatial = g
                        .graph()
                        .transient_image("ao spatial", ao_desc(FILTERED_FORMAT));
                    g.compute("ao spatial", &p.spatial)
                        .uniform("camera", camera)
                        .uniform("ao_view", view)
                        .sampled("history", history.current, sampler)
                        .sampled("ao_geometry", geometry.current, sampler)
                        .image("spatial", spatial)
                        .dispatch_2d(aw, ah)?;
                    let mut source = spatial;
                    for i in 0..s.atrous_iterations {
                        let target = g
                            .graph()
                            .transient_image(&format!("ao a-trous {i}"), ao_desc(FILTERED_FORMAT));
                        g.compute(&format!("ao a-trous {i}"), &p.atrous)
                            .uniform("camera", camera)
                            .uniform("ao_view", view)
                            .sampled("source", source, sampler)
                            .sampled("history", history.current, sampler)
                            .sampled("ao_geometry", geometry.current, sampler)
                            .image("filtered", target)
                            .push(&AtrousParams { step: 1 << i })
                            .dispatch_2d(aw, ah)?;
                        source = target;
                    }
                    stage_spatial = Some(spatial);
                    (source, history.current, 1, 1.0)
                }
            }
            (None, None) => unreachable!("a filter other than off keeps a history"),
        };
        // The viewer's stage and G-buffer views: the image the stage wrote, shown as it is.
        let (result, view_index) = match this.output_view {
            AoOutput::Ao => (result, 0),
            AoOutput::Normal => (result, 1),
            AoOutput::Depth => (result, 2),
            AoOutput::Velocity => (result, 3),
            AoOutput::Albedo => (result, 5),
            AoOutput::Raw => (raw, 4),
            AoOutput::Temporal => (temporal, 4),
            AoOutput::Spatial => (stage_spatial.unwrap_or(temporal), 4),
        };
        g.compute("ao resolve", &p.resolve)
            .uniform("camera", camera)
            .uniform("ao_view", view)
            .sampled("result", result, sampler)
            .sampled("depth", depth, sampler)
            .sampled("normals", normal, sampler)
            .sampled("ao_geometry", geometry.current, sampler)
            .sampled("velocity", velocity, sampler)
            .sampled("albedo", albedo, sampler)
            .image("ao_image", output)
            .push(&ResolveParams {
                support_channel,
                support_scale,
                view: view_index,
            })
            .dispatch_2d(w, h)?;
        Ok(AoOutputs { image: output })
    }
}
