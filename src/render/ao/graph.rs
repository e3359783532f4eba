//! The AO graph: the passes one frame declares, and how each is recorded.
//!
//! ```text
//! declare(readback)  settings, output view, persistent images' states
//!                      -> Graph (imports, transients, passes with their accesses)
//!                      +  Ids (each resource's id), one Job per pass in pass order,
//!                         and which imported image is which persistent image (Slot)
//! (the executor compiles the Graph into a Plan, in mod.rs)
//! record(plan)       the real images and buffers imported under those Ids;
//!                    per pass, its Job: bind by reflected name, push constants, dispatch/draw
//! ```
//!
//! A pass's resources appear twice, as accesses in `declare` and as bindings in `record`, and
//! the two must agree: recording a binding of a resource the pass did not declare is an error.

use super::state::Slot;
use super::{
    AoFilter, AoOutput, AoRenderer, AtrousParams, DrawConstants, ResolveParams, ALBEDO_FORMAT,
    DEPTH_FORMAT, FILTERED_FORMAT, NORMAL_FORMAT, RAW_FORMAT, VELOCITY_FORMAT,
};
use crate::gpu::frames::FrameStart;
use crate::gpu::GpuResult;
use crate::graph::{
    AccelId, Access, Bind, BufferId, FinalState, Graph, ImageDesc, ImageId, ImportedBuffer,
    Imports, PassContext, PassKind, Plan, ResourceState, Sync,
};
use ash::vk;

#[derive(Clone, Copy)]
pub(super) struct Ids {
    pub(super) tlas: AccelId,
    pub(super) scene: BufferId,
    pub(super) vertices: BufferId,
    pub(super) indices: BufferId,
    pub(super) blue_noise: ImageId,
    pub(super) depth: ImageId,
    pub(super) normal: ImageId,
    pub(super) velocity: ImageId,
    pub(super) albedo: ImageId,
    pub(super) geometry: ImageId,
    pub(super) prev_geometry: ImageId,
    pub(super) raw: ImageId,
    pub(super) history: ImageId,
    pub(super) prev_history: ImageId,
    pub(super) accumulation: ImageId,
    pub(super) output: ImageId,
    pub(super) readback: BufferId,
}

#[derive(Clone, Copy)]
pub(super) enum Job {
    Clear,
    GBuffer,
    Prepare,
    Trace,
    Accumulate,
    Temporal,
    Spatial(ImageId),
    Atrous {
        source: ImageId,
        target: ImageId,
        step: i32,
    },
    /// The image the resolve pass reads, and where its sample count is.
    Resolve {
        result: ImageId,
        support_channel: u32,
        support_scale: f32,
        view: u32,
    },
    Readback,
}

impl AoRenderer {
    pub(super) fn declare(&self, readback: bool) -> (Graph, Ids, Vec<Job>, Vec<(ImageId, Slot)>) {
        let (w, h) = (self.settings.width, self.settings.height);
        let (aw, ah) = self.settings.ao_size();
        let filter = self.settings.filter;
        let cur = (self.frame % 2) as usize;
        let prev = 1 - cur;
        let mut g = Graph::new();
        let mut slots = Vec::new();
        let imported = |initial: &ResourceState| ImportedBuffer {
            size: 0,
            initial: initial.clone(),
            final_state: None,
        };
        let tlas = g.import_accel("tlas", imported(&self.tlas_state));
        let scene = g.import_buffer("scene buffers", imported(&self.scene_state));
        let vertices = g.import_buffer("scene vertices", imported(&self.scene_state));
        let indices = g.import_buffer("scene indices", imported(&self.scene_state));
        let mut persistent = |g: &mut Graph, name: &str, slot: Slot| {
            let id = g.import_image(name, self.persistent(slot).import());
            slots.push((id, slot));
            id
        };
        let blue_noise = persistent(&mut g, "ao blue noise", Slot::BlueNoise);
        let geometry = persistent(&mut g, "ao geometry", Slot::Geometry(cur));
        let prev_geometry = persistent(&mut g, "previous ao geometry", Slot::Geometry(prev));
        let history = persistent(&mut g, "ao history", Slot::History(cur));
        let prev_history = persistent(&mut g, "previous ao history", Slot::History(prev));
        let accumulation = persistent(&mut g, "ao accumulation", Slot::Accumulation);
        let output = persistent(&mut g, "ao image", Slot::Output);
        let depth = g.transient_image("depth", ImageDesc::new_2d(w, h, DEPTH_FORMAT));
        let normal = g.transient_image("normal", ImageDesc::new_2d(w, h, NORMAL_FORMAT));
        let velocity = g.transient_image("velocity", ImageDesc::new_2d(w, h, VELOCITY_FORMAT));
        let albedo = g.transient_image("albedo", ImageDesc::new_2d(w, h, ALBEDO_FORMAT));
        let raw = g.transient_image("ao raw", ImageDesc::new_2d(aw, ah, RAW_FORMAT));
        let readback_buffer = g.import_buffer(
            "ao readback",
            ImportedBuffer {
                size: w as u64 * h as u64 * 16,
                initial: ResourceState::idle(vk::ImageLayout::UNDEFINED),
                final_state: Some(FinalState {
                    layout: vk::ImageLayout::UNDEFINED,
                    sync: Sync::new(vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
                }),
            },
        );

        let mut jobs = Vec::new();
        g.pass("gbuffer", PassKind::Graphics)
            .buffer(vertices, Access::VertexInput)
            .buffer(indices, Access::VertexInput)
            .image(depth, Access::DepthAttachmentClear)
            .image(normal, Access::ColorAttachmentClear)
            .image(velocity, Access::ColorAttachmentClear)
            .image(albedo, Access::ColorAttachmentClear);
        jobs.push(Job::GBuffer);
        g.pass("ao prepare", PassKind::Compute)
            .buffer(scene, Access::UniformRead)
            .image(depth, Access::SampledRead)
            .image(normal, Access::SampledRead)
            .image(geometry, Access::StorageWrite);
        jobs.push(Job::Prepare);
        g.pass("ao trace", PassKind::Compute)
            .accel(tlas, Access::AccelerationStructureRead)
            .buffer(scene, Access::UniformRead)
            .image(geometry, Access::SampledRead)
            .image(blue_noise, Access::SampledRead)
            .image(raw, Access::StorageWrite);
        jobs.push(Job::Trace);

        let mut stage_spatial = None;
        // The filters' last image, and where its sample count is (channel, scale).
        let (result, support_channel, support_scale) = match filter {
            AoFilter::Off => {
                if self.clear_pending {
                    g.pass("clear ao accumulation", PassKind::Transfer)
                        .image(accumulation, Access::TransferDst);
                    jobs.push(Job::Clear);
                }
                g.pass("ao accumulate", PassKind::Compute)
                    .image(raw, Access::SampledRead)
                    .image(accumulation, Access::StorageReadWrite);
                jobs.push(Job::Accumulate);
                (accumulation, 3, 1.0)
            }
            AoFilter::Temporal | AoFilter::Full => {
                g.pass("ao temporal", PassKind::Compute)
                    .image(raw, Access::SampledRead)
                    .image(geometry, Access::SampledRead)
                    .image(prev_geometry, Access::SampledRead)
                    .image(prev_history, Access::SampledRead)
                    .image(velocity, Access::SampledRead)
                    .image(history, Access::StorageWrite);
                jobs.push(Job::Temporal);
                if filter == AoFilter::Temporal {
                    (history, 1, 255.0)
                } else {
                    let spatial =
                        g.transient_image("ao spatial", ImageDesc::new_2d(aw, ah, FILTERED_FORMAT));
                    g.pass("ao spatial", PassKind::Compute)
                        .image(history, Access::SampledRead)
                        .image(geometry, Access::SampledRead)
                        .image(spatial, Access::StorageWrite);
                    jobs.push(Job::Spatial(spatial));
                    let mut source = spatial;
                    for i in 0..self.settings.atrous_iterations {
                        let target = g.transient_image(
                            &format!("ao a-trous {i}"),
                            ImageDesc::new_2d(aw, ah, FILTERED_FORMAT),
                        );
                        g.pass(&format!("ao a-trous {i}"), PassKind::Compute)
                            .image(source, Access::SampledRead)
                            .image(history, Access::SampledRead)
                            .image(geometry, Access::SampledRead)
                            .image(target, Access::StorageWrite);
                        jobs.push(Job::Atrous {
                            source,
                            target,
                            step: 1 << i,
                        });
                        source = target;
                    }
                    stage_spatial = Some(spatial);
                    (source, 1, 1.0)
                }
            }
        };
        // The viewer's stage and G-buffer views: the image the stage wrote, shown as it is.
        let temporal = if filter == AoFilter::Off {
            accumulation
        } else {
            history
        };
        let (result, view) = match self.output_view {
            AoOutput::Ao => (result, 0),
            AoOutput::Normal => (result, 1),
            AoOutput::Depth => (result, 2),
            AoOutput::Velocity => (result, 3),
            AoOutput::Albedo => (result, 5),
            AoOutput::Raw => (raw, 4),
            AoOutput::Temporal => (temporal, 4),
            AoOutput::Spatial => (stage_spatial.unwrap_or(temporal), 4),
        };
        let resolve = Job::Resolve {
            result,
            support_channel,
            support_scale,
            view,
        };
        g.pass("ao resolve", PassKind::Compute)
            .image(result, Access::SampledRead)
            .image(depth, Access::SampledRead)
            .image(normal, Access::SampledRead)
            .image(geometry, Access::SampledRead)
            .image(velocity, Access::SampledRead)
            .image(albedo, Access::SampledRead)
            .image(output, Access::StorageWrite);
        jobs.push(resolve);
        if readback {
            g.pass("ao readback", PassKind::Transfer)
                .image(output, Access::TransferSrc)
                .buffer(readback_buffer, Access::TransferDst);
            jobs.push(Job::Readback);
        }
        let ids = Ids {
            tlas,
            scene,
            vertices,
            indices,
            blue_noise,
            depth,
            normal,
            velocity,
            albedo,
            geometry,
            prev_geometry,
            raw,
            history,
            prev_history,
            accumulation,
            output,
            readback: readback_buffer,
        };
        (g, ids, jobs, slots)
    }

    pub(super) fn record(
        &mut self,
        plan: &Plan,
        ids: Ids,
        jobs: &[Job],
        start: FrameStart,
    ) -> GpuResult<()> {
        let camera = self.uniforms.push(&self.camera)?;
        let view = self.uniforms.push(&self.view)?;
        let cur = (self.frame % 2) as usize;
        let mut imports = Imports::default();
        imports
            .accel(ids.tlas, &self.scene.tlas)
            .logical(ids.scene.0)
            .buffer(ids.vertices, &self.scene.vertices)
            .buffer(ids.indices, &self.scene.indices)
            .image(ids.blue_noise, &self.blue_noise.image)
            .image(ids.geometry, &self.sized.geometry[cur].image)
            .image(ids.prev_geometry, &self.sized.geometry[1 - cur].image)
            .image(ids.history, &self.sized.history[cur].image)
            .image(ids.prev_history, &self.sized.history[1 - cur].image)
            .image(ids.accumulation, &self.sized.accumulation.image)
            .image(ids.output, &self.sized.output.image)
            .buffer(ids.readback, &self.sized.readback);
        let scene_set = self.scene_set.bind(start.frame);
        let gbuffer_set = self.gbuffer_set.bind(start.frame);
        let (w, h) = (self.settings.width, self.settings.height);
        let (aw, ah) = self.settings.ao_size();
        let interleave = self.settings.interleave;
        let (p, scene, sampler) = (&self.pipelines, &self.scene, self.sampler.raw);
        let view_binds = [
            ("camera", Bind::Uniform(camera)),
            ("ao_view", Bind::Uniform(view)),
        ];
        let with_view = |rest: &[(&'static str, Bind)]| -> Vec<(&'static str, Bind)> {
            view_binds
                .iter()
                .cloned()
                .chain(rest.iter().cloned())
                .collect()
        };
        let sampled = |id| Bind::Sampled(id, sampler);
        self.executor.execute(
            plan,
            start.cmd,
            start.frame,
            &imports,
            &mut self.descriptors,
            &mut self.frames,
            |pass, pc: &mut PassContext<'_>| {
                match jobs[pass.0 as usize] {
                    Job::Clear => pc.clear_color(ids.accumulation, [0.0; 4])?,
                    Job::GBuffer => {
                        pc.begin_rendering(
                            &[
                                (ids.normal, [0.0; 4]),
                                (ids.velocity, [0.0; 4]),
                                (ids.albedo, [0.0; 4]),
                            ],
                            Some((ids.depth, 0.0)),
                            vk::Extent2D {
                                width: w,
                                height: h,
                            },
                        )?;
                        pc.bind_graphics(&p.gbuffer, &[gbuffer_set], &view_binds)?;
                        pc.bind_vertex_index(ids.vertices, ids.indices)?;
                        for d in &scene.draws {
                            pc.push_constants_to(
                                &p.gbuffer.layout,
                                &DrawConstants {
                                    world_from_object: d.world_from_object.to_cols_array_2d(),
                                    material: d.material,
                                    ..bytemuck::Zeroable::zeroed()
                                },
                            );
                            pc.draw_indexed(d.index_count, d.first_index, d.vertex_offset as i32);
                        }
                        pc.end_rendering();
                    }
                    Job::Prepare => {
                        pc.bind_compute(
                            &p.prepare,
                            &[],
                            &with_view(&[
                                ("depth", sampled(ids.depth)),
                                ("normals", sampled(ids.normal)),
                                ("ao_geometry", Bind::Image(ids.geometry)),
                            ]),
                        )?;
                        let (gx, gy) = p.prepare.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Trace => {
                        pc.bind_compute(
                            &p.trace,
                            &[scene_set],
                            &with_view(&[
                                ("ao_geometry", sampled(ids.geometry)),
                                ("blue_noise", sampled(ids.blue_noise)),
                                ("raw", Bind::Image(ids.raw)),
                            ]),
                        )?;
                        let (tw, th) = if interleave {
                            (aw.div_ceil(2), ah.div_ceil(2))
                        } else {
                            (aw, ah)
                        };
                        let (gx, gy) = p.trace.groups_for(tw, th);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Accumulate => {
                        pc.bind_compute(
                            &p.accumulate,
                            &[],
                            &with_view(&[
                                ("raw", sampled(ids.raw)),
                                ("accumulation", Bind::Image(ids.accumulation)),
                            ]),
                        )?;
                        let (gx, gy) = p.accumulate.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Temporal => {
                        pc.bind_compute(
                            &p.temporal,
                            &[],
                            &with_view(&[
                                ("raw", sampled(ids.raw)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("prev_geometry", sampled(ids.prev_geometry)),
                                ("prev_history", sampled(ids.prev_history)),
                                ("velocity", sampled(ids.velocity)),
                                ("history", Bind::Image(ids.history)),
                            ]),
                        )?;
                        let (gx, gy) = p.temporal.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Spatial(target) => {
                        pc.bind_compute(
                            &p.spatial,
                            &[],
                            &with_view(&[
                                ("history", sampled(ids.history)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("spatial", Bind::Image(target)),
                            ]),
                        )?;
                        let (gx, gy) = p.spatial.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Atrous {
                        source,
                        target,
                        step,
                    } => {
                        pc.bind_compute(
                            &p.atrous,
                            &[],
                            &with_view(&[
                                ("source", sampled(source)),
                                ("history", sampled(ids.history)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("filtered", Bind::Image(target)),
                            ]),
                        )?;
                        pc.push_constants(&p.atrous, &AtrousParams { step });
                        let (gx, gy) = p.atrous.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Resolve {
                        result,
                        support_channel,
                        support_scale,
                        view,
                    } => {
                        pc.bind_compute(
                            &p.resolve,
                            &[],
                            &with_view(&[
                                ("result", sampled(result)),
                                ("depth", sampled(ids.depth)),
                                ("normals", sampled(ids.normal)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("velocity", sampled(ids.velocity)),
                                ("albedo", sampled(ids.albedo)),
                                ("ao_image", Bind::Image(ids.output)),
                            ]),
                        )?;
                        pc.push_constants(
                            &p.resolve,
                            &ResolveParams {
                                support_channel,
                                support_scale,
                                view,
                            },
                        );
                        let (gx, gy) = p.resolve.groups_for(w, h);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Readback => pc.copy_image_to_buffer(ids.output, ids.readback)?,
                }
                Ok(())
            },
        )?;
        Ok(())
    }
}
