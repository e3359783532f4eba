//! Uploads a `Scene`: geometry, the per-(instance, primitive) geometry table, materials with their
//! bindless textures, every light with its alias table, the environment, one BLAS per mesh and the
//! TLAS.

use crate::gpu::accel::{self, AccelerationStructure, TriangleGeometry};
use crate::gpu::memory::{
    upload_buffer, upload_buffer_streamed, upload_image, Buffer, Image, Location,
};
use crate::gpu::sampler::{Sampler, SamplerDesc};
use crate::gpu::{Context, GpuError, GpuResult};
use crate::render::gpu_types::{
    FrameConstants, GpuEnvTexel, GpuGeometry, GpuLight, GpuLightNode, GpuMaterial, GpuVertex,
};
pub mod features;
pub mod instance_order;
pub mod layout;
mod materials;
mod set0;
pub mod textures;

use crate::scene::lights::{LightKind, LightSet};
use crate::scene::triangle_order::TriangleOrder;
use crate::scene::{Environment, PunctualKind, Scene};
use ash::vk;
pub use features::SceneFeatures;
pub use instance_order::{tlas_order, tlas_order_spread, InstanceOrder};
use materials::gpu_material;
pub use set0::{SceneSet, SceneSetParts};
use std::sync::Arc;
use textures::TextureSet;

/// How [`SceneGpu::upload_with`] builds the scene's acceleration structures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UploadOptions {
    pub instance_order: InstanceOrder,
    /// The order the BLAS builds get each primitive's triangles in (lavapipe's BVH follows it).
    pub triangle_order: TriangleOrder,
    /// The scratch memory one batch of BLAS builds may use (a larger BLAS is built alone).
    pub blas_scratch_budget: u64,
    pub blas_compaction: accel::Compaction,
}

impl Default for UploadOptions {
    fn default() -> Self {
        UploadOptions {
            instance_order: InstanceOrder::Morton,
            triangle_order: TriangleOrder::default(),
            blas_scratch_budget: accel::DEFAULT_BLAS_SCRATCH_BUDGET,
            blas_compaction: accel::Compaction::default(),
        }
    }
}

pub struct SceneGpu {
    /// Set 0, written once here and bound by every runtime of the scene; first, so it goes
    /// before the buffers it names.
    pub set0: SceneSet,
    pub vertices: Buffer,
    pub indices: Buffer,
    pub geometries: Buffer,
    pub materials: Buffer,
    pub lights: Buffer,
    pub light_nodes: Buffer,
    pub frame: Buffer,
    pub environment_map: Image,
    pub environment_sampler: Sampler,
    pub environment_distribution: Buffer,
    pub textures: TextureSet,
    pub tlas: AccelerationStructure,
    _blases: Vec<AccelerationStructure>,
    pub triangle_count: usize,
    /// One indexed draw per (instance, primitive), for rasterization.
    pub draws: Vec<Draw>,
    pub light_count: usize,
    pub light_power: f32,
    /// Bytes of the light table and of the light BVH's nodes on the GPU.
    pub light_bytes: (usize, usize),
    /// What the integrator's pipelines are specialized to.
    pub features: SceneFeatures,
    /// How long the upload's steps took.
    pub timings: UploadTimings,
}

/// Wall time of `SceneGpu::upload`'s steps (each waits for its own GPU work).
#[derive(Clone, Copy, Debug, Default)]
pub struct UploadTimings {
    pub total: std::time::Duration,
    /// The bottom-level acceleration structures, one per mesh.
    pub blas: std::time::Duration,
    pub tlas: std::time::Duration,
    pub textures: std::time::Duration,
    /// The light set on the CPU: emissive triangles, the alias table and the light BVH.
    pub lights: std::time::Duration,
}

/// A rasterized draw of one primitive of one instance: 32-bit indices local to the primitive.
#[derive(Clone, Copy, Debug)]
pub struct Draw {
    pub world_from_object: glam::Mat4,
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: u32,
    pub material: u32,
}

/// Top three rows of a column-major matrix, row-major: the layout of `VkTransformMatrixKHR`.
fn transform_3x4(m: &glam::Mat4) -> [f32; 12] {
    let r = m.transpose().to_cols_array();
    let mut out = [0.0; 12];
    out.copy_from_slice(&r[..12]);
    out
}

/// A light BVH trail as `LightData.tree`: low word, high word.
fn trail_words(trail: u64) -> [u32; 4] {
    [trail as u32, (trail >> 32) as u32, 0, 0]
}

fn light_table(set: &LightSet, scene: &Scene) -> Vec<GpuLight> {
    let Some(table) = &set.table else {
        // Storage buffers may not be empty; the shader reads none of it when light_count is 0.
        return vec![GpuLight::default()];
    };
    let alias = |i: usize| f32::from_bits(table.alias[i]);
    let mut rows = Vec::with_capacity(set.len());
    for (i, t) in set.triangles.iter().enumerate() {
        rows.push(GpuLight {
            p0_area: [t.p0.x, t.p0.y, t.p0.z, t.area],
            p1_pmf: [t.p1.x, t.p1.y, t.p1.z, table.pmf[i]],
            p2_alias_prob: [t.p2.x, t.p2.y, t.p2.z, table.prob[i]],
            emission_alias: [t.emission.x, t.emission.y, t.emission.z, alias(i)],
            info: [
                LightKind::Triangle as u32,
                t.geometry,
                t.primitive,
                u32::from(t.mirrored),
            ],
            tree: trail_words(set.bvh.trails[i]),
        });
    }
    for (k, l) in set.punctual.iter().enumerate() {
        let i = set.triangles.len() + k;
        let (kind, spot) = match l.kind {
            PunctualKind::Point => (LightKind::Point, [0.0; 3]),
            PunctualKind::Spot {
                inner_cone,
                outer_cone,
            } => {
                // glTF's reference: scale = 1 / max(0.001, cos inner - cos outer), offset = -cos outer x scale.
                let (ci, co) = (inner_cone.cos(), outer_cone.cos());
                let scale = 1.0 / (ci - co).max(0.001);
                (LightKind::Spot, [co, scale, -co * scale])
            }
            PunctualKind::Directional => (LightKind::Directional, [0.0; 3]),
        };
        let d = l.direction.normalize_or_zero();
        rows.push(GpuLight {
            p0_area: [l.position.x, l.position.y, l.position.z, 0.0],
            p1_pmf: [d.x, d.y, d.z, table.pmf[i]],
            p2_alias_prob: [spot[0], spot[1], spot[2], table.prob[i]],
            emission_alias: [l.intensity.x, l.intensity.y, l.intensity.z, alias(i)],
            info: [kind as u32, 0, 0, l.range.unwrap_or(0.0).to_bits()],
            tree: trail_words(set.bvh.trails.get(i).copied().unwrap_or(0)),
        });
    }
    if let Some(e) = set.environment {
        let i = e as usize;
        let l = scene.environment.mean_radiance();
        rows.push(GpuLight {
            p1_pmf: [0.0, 0.0, 0.0, table.pmf[i]],
            p2_alias_prob: [0.0, 0.0, 0.0, table.prob[i]],
            emission_alias: [l.x, l.y, l.z, alias(i)],
            info: [LightKind::Environment as u32, 0, 0, 0],
            ..GpuLight::default()
        });
    }
    rows
}

/// A vertex colour as GLSL's packUnorm2x16 of (r, g) and (b, a), to ride in the vertex's unused
/// uv1.zw: 16 bits a channel, as fine as glTF's finest integer colours, and the vertex stays
/// 64 bytes (the BLAS stride).
pub fn pack_color(c: glam::Vec4) -> [u32; 2] {
    let q = |x: f32| (x.clamp(0.0, 1.0) * 65535.0).round() as u32;
    [q(c.x) | (q(c.y) << 16), q(c.z) | (q(c.w) << 16)]
}

/// The environment map as an RGBA32F image and its per-texel alias table; a 1x1 stand-in when the
/// scene has none (the bindings must hold something).
fn upload_environment(ctx: &Arc<Context>, scene: &Scene) -> GpuResult<(Image, Buffer, u32, u32)> {
    let (w, h, texels, table) = match &scene.environment {
        Environment::Map(m) => {
            // Checked before the RGBA copy and the image are made: maps built in code skip the
            // loader's checks, and a device may allow less than the loader (`Scene::validate`
            // has checked the texel count).
            let max = ctx.limits.max_image_dimension_2d;
            if m.width > max || m.height > max {
                return Err(GpuError::Invalid(format!(
                    "scene '{}': environment map '{}' is {}x{}; this device's images are at most \
                     {max}x{max} (maxImageDimension2D)",
                    scene.name, m.name, m.width, m.height
                )));
            }
            let rgba: Vec<f32> = m.texels.iter().flat_map(|t| [t.x, t.y, t.z, 1.0]).collect();
            let table: Vec<GpuEnvTexel> = match m.distribution() {
                Some(t) => (0..t.len())
                    .map(|i| GpuEnvTexel {
                        prob: t.prob[i],
                        alias: t.alias[i],
                        pmf: t.pmf[i],
                        pad: 0.0,
                    })
                    .collect(),
                None => vec![GpuEnvTexel::default()],
            };
            (m.width, m.height, rgba, table)
        }
        _ => (1, 1, vec![0.0; 4], vec![GpuEnvTexel::default()]),
    };
    let image = Image::new_2d(
        ctx,
        w,
        h,
        vk::Format::R32G32B32A32_SFLOAT,
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        "environment map",
    )?;
    upload_image(
        ctx,
        &image,
        &[bytemuck::cast_slice(&texels)],
        vk::PipelineStageFlags2::ALL_COMMANDS,
    )?;
    let buffer = upload_buffer(
        ctx,
        &table,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        "environment distribution",
    )?;
    Ok((image, buffer, w, h))
}

impl SceneGpu {
    pub fn upload(ctx: &Arc<Context>, scene: &Scene) -> GpuResult<SceneGpu> {
        SceneGpu::upload_with(ctx, scene, &UploadOptions::default())
    }

    /// `upload` with the TLAS's instances in the order given, and BLAS batches under the
    /// scratch budget given (tests and benchmarks compare).
    pub fn upload_with(
        ctx: &Arc<Context>,
        scene: &Scene,
        options: &UploadOptions,
    ) -> GpuResult<SceneGpu> {
        let order = options.instance_order;
        let started = std::time::Instant::now();
        let mut timings = UploadTimings::default();
        scene
            .validate()
            .map_err(|e| GpuError::Invalid(format!("scene '{}': {e}", scene.name)))?;
        // Front ends sort at load (`Scene::sort_triangles`); a scene not yet in the order this
        // upload builds with is sorted in a copy, so the caller's is left as it is.
        let scene: std::borrow::Cow<Scene> = if scene.triangles_in == Some(options.triangle_order) {
            std::borrow::Cow::Borrowed(scene)
        } else {
            let mut copy = scene.clone();
            copy.sort_triangles(options.triangle_order);
            std::borrow::Cow::Owned(copy)
        };
        let scene = &*scene;
        // Lights index triangles in their final (sorted) order: primitive ids must match.
        let t = std::time::Instant::now();
        let light_set = LightSet::collect(scene);
        timings.lights = t.elapsed();

        // Per mesh, per primitive: (first index, vertex offset).
        let mut prim_ranges: Vec<Vec<(u32, u32)>> = Vec::with_capacity(scene.meshes.len());
        let (mut vertex_count, mut index_count) = (0usize, 0usize);
        for mesh in &scene.meshes {
            let mut ranges = Vec::with_capacity(mesh.primitives.len());
            for prim in &mesh.primitives {
                ranges.push((index_count as u32, vertex_count as u32));
                vertex_count += prim.positions.len();
                index_count += prim.indices.len();
            }
            prim_ranges.push(ranges);
        }
        let geometry_usage = vk::BufferUsageFlags::STORAGE_BUFFER
            | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
            | vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR
            // Rasterized too (the AO G-buffer).
            | vk::BufferUsageFlags::VERTEX_BUFFER
            | vk::BufferUsageFlags::INDEX_BUFFER;
        // Straight into the staging buffers, a piece at a time: no host copy of the whole
        // vertex or index buffer (they are most of a large scene's upload peak).
        let primitives = || scene.meshes.iter().flat_map(|m| &m.primitives);
        let vertex_buffer = upload_buffer_streamed(
            ctx,
            vertex_count,
            geometry_usage,
            "scene vertices",
            |emit| {
                let mut piece: Vec<GpuVertex> = Vec::with_capacity(1 << 16);
                for prim in primitives() {
                    for (i, p) in prim.positions.iter().enumerate() {
                        let n = prim.normals.get(i).copied().unwrap_or_default();
                        let t = prim.tangents.get(i).copied().unwrap_or_default();
                        let uv = prim.uv0.get(i).copied().unwrap_or_default();
                        let uv1 = prim.uv1.get(i).copied().unwrap_or_default();
                        let [rg, ba] =
                            pack_color(prim.colors.get(i).copied().unwrap_or(glam::Vec4::ONE));
                        piece.push(GpuVertex {
                            position_u: [p.x, p.y, p.z, uv.x],
                            normal_v: [n.x, n.y, n.z, uv.y],
                            tangent: t.to_array(),
                            uv1: [uv1.x, uv1.y, f32::from_bits(rg), f32::from_bits(ba)],
                        });
                        if piece.len() == piece.capacity() {
                            emit(&piece)?;
                            piece.clear();
                        }
                    }
                }
                emit(&piece)
            },
        )?;
        let index_buffer =
            upload_buffer_streamed(ctx, index_count, geometry_usage, "scene indices", |emit| {
                primitives().try_for_each(|prim| emit(&prim.indices))
            })?;

        let stride = std::mem::size_of::<GpuVertex>() as u64;
        let geometries: Vec<Vec<TriangleGeometry>> = scene
            .meshes
            .iter()
            .zip(&prim_ranges)
            .map(|(mesh, ranges)| {
                mesh.primitives
                    .iter()
                    .zip(ranges)
                    .map(|(prim, &(first_index, vertex_offset))| TriangleGeometry {
                        vertex_address: vertex_buffer.address + vertex_offset as u64 * stride,
                        vertex_stride: stride,
                        vertex_count: prim.positions.len() as u32,
                        index_address: index_buffer.address + first_index as u64 * 4,
                        triangle_count: prim.triangle_count() as u32,
                        // Cutouts and transmissive surfaces yield candidates: alpha decides for
                        // every ray, transmission for AO's (ao/trace.comp).
                        opaque: {
                            let m = &scene.materials[prim.material as usize];
                            !(m.is_cutout() || m.is_transmissive())
                        },
                    })
                    .collect()
            })
            .collect();
        let names: Vec<String> = scene
            .meshes
            .iter()
            .map(|m| format!("blas '{}'", m.name))
            .collect();
        let t = std::time::Instant::now();
        let blases = accel::build_blases(
            ctx,
            &geometries,
            &names,
            options.blas_scratch_budget,
            options.blas_compaction,
        )?;
        timings.blas = t.elapsed();

        let mut tlas_instances: Vec<accel::Instance> = Vec::with_capacity(scene.instances.len());
        let mut geometry_rows = Vec::new();
        let mut draws = Vec::new();
        for inst in &scene.instances {
            let mesh = &scene.meshes[inst.mesh as usize];
            let custom_index = geometry_rows.len() as u32;
            if custom_index >= 1 << 24 {
                return Err(GpuError::Invalid(format!(
                    "scene '{}': more than 2^24 primitive instances",
                    scene.name
                )));
            }
            for (prim, &(first_index, vertex_offset)) in
                mesh.primitives.iter().zip(&prim_ranges[inst.mesh as usize])
            {
                let row = geometry_rows.len();
                draws.push(Draw {
                    world_from_object: inst.transform,
                    first_index,
                    index_count: prim.indices.len() as u32,
                    vertex_offset,
                    material: prim.material,
                });
                geometry_rows.push(GpuGeometry {
                    first_index,
                    vertex_offset,
                    material: prim.material,
                    light_offset: light_set.geometry_offset[row],
                });
            }
            tlas_instances.push(accel::Instance {
                transform: transform_3x4(&inst.transform),
                custom_index,
                mask: 0xFF,
                blas_address: blases[inst.mesh as usize].address,
            });
        }
        // Each instance keeps its custom index (its first geometry row): only the build's input
        // order changes, never what the shaders look up.
        let tlas_instances: Vec<accel::Instance> = tlas_order(scene, order)
            .into_iter()
            .map(|i| tlas_instances[i])
            .collect();
        let t = std::time::Instant::now();
        let tlas = accel::build_tlas(ctx, &tlas_instances, "scene tlas")?;
        timings.tlas = t.elapsed();

        let t = std::time::Instant::now();
        let textures = TextureSet::upload(ctx, scene)?;
        timings.textures = t.elapsed();
        let materials: Vec<GpuMaterial> = scene
            .materials
            .iter()
            .map(|m| gpu_material(m, &textures))
            .collect();
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let geometry_buffer = upload_buffer(ctx, &geometry_rows, storage, "scene geometries")?;
        let light_rows = light_table(&light_set, scene);
        let environment_map_used = matches!(scene.environment, Environment::Map(_));
        let features = SceneFeatures::of(&materials, &light_rows, environment_map_used);
        let materials = upload_buffer(ctx, &materials, storage, "scene materials")?;
        let lights = upload_buffer(ctx, &light_rows, storage, "scene lights")?;
        let node_rows: Vec<GpuLightNode> = light_set.bvh.nodes.iter().map(Into::into).collect();
        let light_nodes = upload_buffer(ctx, &node_rows, storage, "scene light nodes")?;
        let light_bytes = (
            std::mem::size_of_val(&light_rows[..]),
            std::mem::size_of_val(&node_rows[..]),
        );
        let light_count = if light_set.table.is_some() {
            light_set.len()
        } else {
            0
        };
        let (environment_map, environment_distribution, env_width, env_height) =
            upload_environment(ctx, scene)?;
        let environment_sampler = Sampler::new(
            ctx,
            &SamplerDesc {
                address_u: vk::SamplerAddressMode::REPEAT,
                ..SamplerDesc::NEAREST_CLAMP
            },
            "environment sampler",
        )?;
        let (env_kind, env_radiance, env_rotation) = match &scene.environment {
            Environment::None => (0, glam::Vec3::ZERO, 0.0),
            Environment::Uniform(l) => (1, *l, 0.0),
            Environment::Map(m) => (2, glam::Vec3::ONE, m.rotation),
        };

        let mut frame = Buffer::new(
            ctx,
            std::mem::size_of::<FrameConstants>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            Location::Upload,
            "frame constants",
        )?;
        frame.write(
            0,
            &[FrameConstants {
                light_count: light_count as u32,
                geometry_count: geometry_rows.len() as u32,
                env_kind,
                env_light: if light_count > 0 {
                    light_set.environment.unwrap_or(u32::MAX)
                } else {
                    u32::MAX
                },
                env_radiance_rotation: [
                    env_radiance.x,
                    env_radiance.y,
                    env_radiance.z,
                    env_rotation,
                ],
                env_width,
                env_height,
                light_infinite_first: light_set.infinite_first,
                light_tree_share: light_set.tree_share,
            }],
        )?;
        log::info!(
            "scene '{}': {} triangles, {} instances, {} materials, {} textures ({} MiB with mips), {} emissive triangles, {} punctual lights{}; the integrator's features: {features}",
            scene.name,
            scene.triangle_count(),
            scene.instances.len(),
            scene.materials.len(),
            textures.descriptors.len(),
            textures.bytes / (1024 * 1024),
            light_set.triangles.len(),
            light_set.punctual.len(),
            match &scene.environment {
                Environment::None => String::new(),
                Environment::Uniform(l) => format!(", uniform environment {l}"),
                Environment::Map(m) => format!(", environment map {}x{}", m.width, m.height),
            }
        );
        let set0 = SceneSet::new(
            ctx,
            &SceneSetParts {
                frame: &frame,
                tlas: &tlas,
                vertices: &vertex_buffer,
                indices: &index_buffer,
                geometries: &geometry_buffer,
                materials: &materials,
                lights: &lights,
                light_nodes: &light_nodes,
                environment_map: &environment_map,
                environment_sampler: &environment_sampler,
                environment_distribution: &environment_distribution,
                textures: &textures,
            },
        )?;
        timings.total = started.elapsed();
        Ok(SceneGpu {
            set0,
            vertices: vertex_buffer,
            indices: index_buffer,
            geometries: geometry_buffer,
            materials,
            lights,
            light_nodes,
            frame,
            environment_map,
            environment_sampler,
            environment_distribution,
            textures,
            tlas,
            _blases: blases,
            triangle_count: scene.triangle_count(),
            draws,
            light_count,
            light_power: light_set.total_power,
            light_bytes,
            features,
            timings,
        })
    }
}
