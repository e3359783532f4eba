//! Uploads a `Scene`: geometry, instance and material tables, emissive triangles with their alias
//! table, one BLAS per mesh and the TLAS.

use super::gpu_types::{FrameConstants, GpuInstance, GpuLight, GpuMaterial, GpuVertex};
use crate::gpu::accel::{self, AccelerationStructure, TriangleGeometry};
use crate::gpu::memory::{upload_buffer, Buffer, Location};
use crate::gpu::{Context, GpuError, GpuResult};
use crate::scene::lights::LightSet;
use crate::scene::Scene;
use ash::vk;
use std::sync::Arc;

pub struct SceneGpu {
    pub vertices: Buffer,
    pub indices: Buffer,
    pub instances: Buffer,
    pub materials: Buffer,
    pub lights: Buffer,
    pub frame: Buffer,
    pub tlas: AccelerationStructure,
    _blases: Vec<AccelerationStructure>,
    pub triangle_count: usize,
    pub light_count: usize,
    pub light_power: f32,
}

/// Top three rows of a column-major matrix, row-major: the layout of `VkTransformMatrixKHR`.
fn transform_3x4(m: &glam::Mat4) -> [f32; 12] {
    let r = m.transpose().to_cols_array();
    let mut out = [0.0; 12];
    out.copy_from_slice(&r[..12]);
    out
}

fn light_table(set: &LightSet) -> Vec<GpuLight> {
    let Some(table) = &set.table else {
        // Storage buffers may not be empty; the shader reads none of it when light_count is 0.
        return vec![GpuLight::default()];
    };
    set.triangles
        .iter()
        .enumerate()
        .map(|(i, t)| GpuLight {
            p0_area: [t.p0.x, t.p0.y, t.p0.z, t.area],
            p1_pmf: [t.p1.x, t.p1.y, t.p1.z, table.pmf[i]],
            p2_alias_prob: [t.p2.x, t.p2.y, t.p2.z, table.prob[i]],
            emission_alias: [
                t.emission.x,
                t.emission.y,
                t.emission.z,
                f32::from_bits(table.alias[i]),
            ],
        })
        .collect()
}

impl SceneGpu {
    pub fn upload(ctx: &Arc<Context>, scene: &Scene) -> GpuResult<SceneGpu> {
        scene
            .validate()
            .map_err(|e| GpuError::Invalid(format!("scene '{}': {e}", scene.name)))?;
        let mut scene = scene.clone();
        scene.sort_triangles_morton();
        // Lights index triangles in their final (sorted) order: primitive ids must match.
        let light_set = LightSet::collect(&scene);

        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        // Per mesh, per primitive: (first index, vertex offset).
        let mut prim_ranges: Vec<Vec<(u32, u32)>> = Vec::with_capacity(scene.meshes.len());
        for mesh in &scene.meshes {
            let mut ranges = Vec::with_capacity(mesh.primitives.len());
            for prim in &mesh.primitives {
                let vertex_offset = vertices.len() as u32;
                let first_index = indices.len() as u32;
                for (i, p) in prim.positions.iter().enumerate() {
                    let n = prim.normals.get(i).copied().unwrap_or(glam::Vec3::ZERO);
                    vertices.push(GpuVertex {
                        position_u: [p.x, p.y, p.z, 0.0],
                        normal_v: [n.x, n.y, n.z, 0.0],
                    });
                }
                indices.extend_from_slice(&prim.indices);
                ranges.push((first_index, vertex_offset));
            }
            prim_ranges.push(ranges);
        }
        let geometry_usage = vk::BufferUsageFlags::STORAGE_BUFFER
            | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
            | vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR;
        let vertex_buffer = upload_buffer(ctx, &vertices, geometry_usage, "scene vertices")?;
        let index_buffer = upload_buffer(ctx, &indices, geometry_usage, "scene indices")?;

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
                        opaque: !scene.materials[prim.material as usize].is_cutout(),
                    })
                    .collect()
            })
            .collect();
        let names: Vec<String> = scene
            .meshes
            .iter()
            .map(|m| format!("blas '{}'", m.name))
            .collect();
        let blases = accel::build_blases(ctx, &geometries, &names)?;

        let mut tlas_instances = Vec::with_capacity(scene.instances.len());
        let mut instance_data = Vec::new();
        for inst in &scene.instances {
            let mesh = &scene.meshes[inst.mesh as usize];
            let custom_index = instance_data.len() as u32;
            for (prim, &(first_index, vertex_offset)) in
                mesh.primitives.iter().zip(&prim_ranges[inst.mesh as usize])
            {
                let row = instance_data.len();
                instance_data.push(GpuInstance {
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
        let tlas = accel::build_tlas(ctx, &tlas_instances, "scene tlas")?;

        let materials: Vec<GpuMaterial> = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                base_color: m.base_color.to_array(),
                emission: [m.emission.x, m.emission.y, m.emission.z, 0.0],
            })
            .collect();
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let instances = upload_buffer(ctx, &instance_data, storage, "scene instances")?;
        let materials = upload_buffer(ctx, &materials, storage, "scene materials")?;
        let light_rows = light_table(&light_set);
        let lights = upload_buffer(ctx, &light_rows, storage, "scene lights")?;
        let light_count = if light_set.table.is_some() {
            light_set.triangles.len()
        } else {
            0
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
                instance_count: instance_data.len() as u32,
                ..Default::default()
            }],
        )?;
        log::info!(
            "scene '{}': {} triangles, {} instances, {} emissive triangles",
            scene.name,
            scene.triangle_count(),
            instance_data.len(),
            light_count
        );
        Ok(SceneGpu {
            vertices: vertex_buffer,
            indices: index_buffer,
            instances,
            materials,
            lights,
            frame,
            tlas,
            _blases: blases,
            triangle_count: scene.triangle_count(),
            light_count,
            light_power: light_set.total_power,
        })
    }
}
