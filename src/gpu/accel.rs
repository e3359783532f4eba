//! Bottom- and top-level acceleration structures: building, and compaction of BLASes.

use super::commands::{memory_barrier, Access, Recorder};
use super::context::Context;
use super::error::{GpuResult, VkContext};
use super::memory::{upload_buffer, Buffer, Location};
use ash::vk;
use std::sync::Arc;

pub struct AccelerationStructure {
    ctx: Arc<Context>,
    pub raw: vk::AccelerationStructureKHR,
    pub address: vk::DeviceAddress,
    storage: Buffer,
}

impl Drop for AccelerationStructure {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses it; the buffer is dropped after.
        unsafe {
            self.ctx
                .accel
                .destroy_acceleration_structure(self.raw, None)
        };
    }
}

/// One geometry's triangles, already on the GPU: positions are the first 3 floats of each vertex.
#[derive(Clone, Copy, Debug)]
pub struct TriangleGeometry {
    pub vertex_address: vk::DeviceAddress,
    pub vertex_stride: u64,
    pub vertex_count: u32,
    pub index_address: vk::DeviceAddress,
    pub triangle_count: u32,
    /// False when some rays may pass through (alpha-masked): traversal then reports candidates to
    /// the shader (ray-query candidate loop or any-hit shader) instead of committing at once.
    pub opaque: bool,
}

/// A TLAS instance: `transform` is the top 3 rows of world-from-object, row-major.
#[derive(Clone, Copy, Debug)]
pub struct Instance {
    pub transform: [f32; 12],
    /// Read by shaders as the instance custom index (24 bits).
    pub custom_index: u32,
    pub mask: u8,
    pub blas_address: vk::DeviceAddress,
}

/// `VkAccelerationStructureInstanceKHR` as plain bytes.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct RawInstance {
    transform: [f32; 12],
    custom_index_and_mask: u32,
    sbt_offset_and_flags: u32,
    blas: u64,
}

fn create_structure(
    ctx: &Arc<Context>,
    ty: vk::AccelerationStructureTypeKHR,
    size: u64,
    name: &str,
) -> GpuResult<AccelerationStructure> {
    let buffer = Buffer::new(
        ctx,
        size,
        vk::BufferUsageFlags::ACCELERATION_STRUCTURE_STORAGE_KHR
            | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
        Location::Gpu,
        &format!("{name} storage"),
    )?;
    let info = vk::AccelerationStructureCreateInfoKHR::default()
        .buffer(buffer.raw)
        .size(size)
        .ty(ty);
    // SAFETY: the buffer is large enough and has AS storage usage.
    let raw = unsafe { ctx.accel.create_acceleration_structure(&info, None) }
        .vk("vkCreateAccelerationStructureKHR")?;
    // SAFETY: raw was just created.
    let address = unsafe {
        ctx.accel.get_acceleration_structure_device_address(
            &vk::AccelerationStructureDeviceAddressInfoKHR::default().acceleration_structure(raw),
        )
    };
    ctx.set_name(raw, name);
    Ok(AccelerationStructure {
        ctx: ctx.clone(),
        raw,
        address,
        storage: buffer,
    })
}

fn align_up(x: u64, a: u64) -> u64 {
    x.div_ceil(a) * a
}

fn triangles(g: &TriangleGeometry) -> vk::AccelerationStructureGeometryKHR<'static> {
    let tri = vk::AccelerationStructureGeometryTrianglesDataKHR::default()
        .vertex_format(vk::Format::R32G32B32_SFLOAT)
        .vertex_data(vk::DeviceOrHostAddressConstKHR {
            device_address: g.vertex_address,
        })
        .vertex_stride(g.vertex_stride)
        .max_vertex(g.vertex_count.saturating_sub(1))
        .index_type(vk::IndexType::UINT32)
        .index_data(vk::DeviceOrHostAddressConstKHR {
            device_address: g.index_address,
        });
    vk::AccelerationStructureGeometryKHR::default()
        .geometry_type(vk::GeometryTypeKHR::TRIANGLES)
        .geometry(vk::AccelerationStructureGeometryDataKHR { triangles: tri })
        .flags(if g.opaque {
            vk::GeometryFlagsKHR::OPAQUE
        } else {
            // Any-hit must run once per candidate: stochastic alpha must not be tested twice.
            vk::GeometryFlagsKHR::NO_DUPLICATE_ANY_HIT_INVOCATION
        })
}

/// The scratch memory one batch of BLAS builds may use by default. Building every BLAS of a large
/// scene at once would hold all their scratch and all their uncompacted structures together.
pub const DEFAULT_BLAS_SCRATCH_BUDGET: u64 = 256 << 20;

/// When a built BLAS is copied into a structure of its compacted size.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compaction {
    /// Where that saves a tenth or more: the copy holds both at once, and some drivers
    /// (lavapipe) report no saving at all.
    #[default]
    WhereItSaves,
    /// Always (tests exercise the copy on drivers that never shrink).
    Always,
}

/// Splits BLASes (their scratch sizes, in build order) into consecutive batches whose aligned
/// scratch adds up to at most `budget`; a BLAS needing more than the budget is built alone.
pub fn scratch_batches(scratch: &[u64], align: u64, budget: u64) -> Vec<std::ops::Range<usize>> {
    let mut batches = Vec::new();
    let (mut start, mut total) = (0, 0u64);
    for (i, &s) in scratch.iter().enumerate() {
        let need = align_up(s, align.max(1));
        if i > start && total + need > budget {
            batches.push(start..i);
            (start, total) = (i, 0);
        }
        total += need;
    }
    if start < scratch.len() {
        batches.push(start..scratch.len());
    }
    batches
}

/// Builds one BLAS per entry of `geometries` (each a list of geometries, whose order is the
/// geometry index shaders see), in batches whose scratch stays within `scratch_budget`. Each
/// batch is built in one submission and compacted in a second, and its uncompacted structures
/// are freed before the next batch: the peak is the compacted BLASes so far plus one batch. A
/// BLAS that compaction would not shrink by a tenth is kept as built, without the copy.
pub fn build_blases(
    ctx: &Arc<Context>,
    geometries: &[Vec<TriangleGeometry>],
    names: &[String],
    scratch_budget: u64,
    compaction: Compaction,
) -> GpuResult<Vec<AccelerationStructure>> {
    if geometries.is_empty() {
        return Ok(Vec::new());
    }
    let flags = vk::BuildAccelerationStructureFlagsKHR::PREFER_FAST_TRACE
        | vk::BuildAccelerationStructureFlagsKHR::ALLOW_COMPACTION;
    let geoms: Vec<Vec<vk::AccelerationStructureGeometryKHR>> = geometries
        .iter()
        .map(|list| list.iter().map(triangles).collect())
        .collect();
    let scratch_align = ctx.limits.min_scratch_alignment;
    let sizes: Vec<vk::AccelerationStructureBuildSizesInfoKHR> = geometries
        .iter()
        .zip(&geoms)
        .map(|(g, geoms)| {
            let info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
                .ty(vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL)
                .flags(flags)
                .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
                .geometries(geoms);
            let mut sizes = vk::AccelerationStructureBuildSizesInfoKHR::default();
            // SAFETY: valid build info.
            unsafe {
                ctx.accel.get_acceleration_structure_build_sizes(
                    vk::AccelerationStructureBuildTypeKHR::DEVICE,
                    &info,
                    &g.iter().map(|g| g.triangle_count).collect::<Vec<_>>(),
                    &mut sizes,
                )
            };
            sizes
        })
        .collect();
    let scratch_sizes: Vec<u64> = sizes.iter().map(|s| s.build_scratch_size).collect();
    let batches = scratch_batches(&scratch_sizes, scratch_align, scratch_budget);
    // One scratch buffer, as large as the largest batch needs, serves every batch in turn.
    let scratch_total = batches
        .iter()
        .map(|b| {
            scratch_sizes[b.clone()]
                .iter()
                .map(|&s| align_up(s, scratch_align))
                .sum::<u64>()
        })
        .max()
        .unwrap_or(0);
    let scratch = Buffer::with_alignment(
        ctx,
        scratch_total,
        vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
        Location::Gpu,
        scratch_align,
        "blas scratch",
    )?;
    let name = |i: usize| names.get(i).cloned().unwrap_or_else(|| format!("blas {i}"));
    let mut compact = Vec::with_capacity(geometries.len());
    let (mut before, mut after) = (0u64, 0u64);
    for batch in &batches {
        let built = build_batch(
            ctx,
            batch.clone(),
            &geoms,
            geometries,
            &sizes,
            &scratch,
            flags,
            &name,
        )?;
        before += built.iter().map(|(s, _)| s.storage.size).sum::<u64>();
        let compacted = compact_batch(ctx, batch.clone(), built, compaction, &name)?;
        after += compacted.iter().map(|s| s.storage.size).sum::<u64>();
        compact.extend(compacted);
    }
    log::info!(
        "{} BLAS in {} batches: {} KiB, compacted to {} KiB, scratch {} KiB",
        compact.len(),
        batches.len(),
        before / 1024,
        after / 1024,
        scratch_total / 1024
    );
    Ok(compact)
}

/// Builds the BLASes of `batch` in one submission; each comes with its compacted size.
#[allow(clippy::too_many_arguments)]
fn build_batch(
    ctx: &Arc<Context>,
    batch: std::ops::Range<usize>,
    geoms: &[Vec<vk::AccelerationStructureGeometryKHR>],
    geometries: &[Vec<TriangleGeometry>],
    sizes: &[vk::AccelerationStructureBuildSizesInfoKHR],
    scratch: &Buffer,
    flags: vk::BuildAccelerationStructureFlagsKHR,
    name: &dyn Fn(usize) -> String,
) -> GpuResult<Vec<(AccelerationStructure, u64)>> {
    let scratch_align = ctx.limits.min_scratch_alignment;
    let mut structures = Vec::with_capacity(batch.len());
    let mut scratch_offsets = Vec::with_capacity(batch.len());
    let mut offset = 0u64;
    for i in batch.clone() {
        structures.push(create_structure(
            ctx,
            vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL,
            sizes[i].acceleration_structure_size,
            &name(i),
        )?);
        scratch_offsets.push(offset);
        offset = align_up(offset + sizes[i].build_scratch_size, scratch_align);
    }
    let count = batch.len() as u32;
    let query_info = vk::QueryPoolCreateInfo::default()
        .query_type(vk::QueryType::ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR)
        .query_count(count);
    // SAFETY: valid device.
    let query_pool =
        unsafe { ctx.device.create_query_pool(&query_info, None) }.vk("vkCreateQueryPool")?;
    let result = (|| {
        let rec = Recorder::new(ctx, "blas build")?;
        let cmd = rec.begin()?;
        let infos: Vec<_> = batch
            .clone()
            .zip(&structures)
            .zip(&scratch_offsets)
            .map(|((i, s), &offset)| {
                vk::AccelerationStructureBuildGeometryInfoKHR::default()
                    .ty(vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL)
                    .flags(flags)
                    .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
                    .geometries(&geoms[i])
                    .dst_acceleration_structure(s.raw)
                    .scratch_data(vk::DeviceOrHostAddressKHR {
                        device_address: scratch.address + offset,
                    })
            })
            .collect();
        let ranges: Vec<Vec<vk::AccelerationStructureBuildRangeInfoKHR>> = geometries
            [batch.clone()]
        .iter()
        .map(|list| {
            list.iter()
                .map(|g| {
                    vk::AccelerationStructureBuildRangeInfoKHR::default()
                        .primitive_count(g.triangle_count)
                })
                .collect()
        })
        .collect();
        let range_refs: Vec<&[vk::AccelerationStructureBuildRangeInfoKHR]> =
            ranges.iter().map(|r| &r[..]).collect();
        // SAFETY: scratch regions do not overlap, so the builds need no barriers between them.
        unsafe {
            ctx.device.cmd_reset_query_pool(cmd, query_pool, 0, count);
            // Geometry came from transfers in earlier submissions, and the scratch buffer was
            // last used by the previous batch's builds.
            memory_barrier(
                ctx,
                cmd,
                Access::TRANSFER_WRITE.and(Access::AS_BUILD_WRITE),
                Access::AS_BUILD_INPUT.and(Access::AS_BUILD_WRITE),
            );
            ctx.accel
                .cmd_build_acceleration_structures(cmd, &infos, &range_refs);
            memory_barrier(ctx, cmd, Access::AS_BUILD_WRITE, Access::AS_BUILD_READ);
            let handles: Vec<_> = structures.iter().map(|s| s.raw).collect();
            ctx.accel.cmd_write_acceleration_structures_properties(
                cmd,
                &handles,
                vk::QueryType::ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR,
                query_pool,
                0,
            );
        }
        rec.submit_and_wait()?;
        let mut compacted = vec![0u64; batch.len()];
        // SAFETY: the queries were written by the submission that just finished.
        unsafe {
            ctx.device.get_query_pool_results(
                query_pool,
                0,
                &mut compacted,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .vk("vkGetQueryPoolResults")?;
        Ok(compacted)
    })();
    // SAFETY: no submission using the pool is in flight.
    unsafe { ctx.device.destroy_query_pool(query_pool, None) };
    Ok(structures.into_iter().zip(result?).collect())
}

/// Whether compacting a structure of `built` bytes to `compacted` saves a tenth or more.
fn worth_compacting(built: u64, compacted: u64) -> bool {
    compacted.saturating_mul(10) < built.saturating_mul(9)
}

/// Copies each built BLAS of a batch that `compaction` selects into a structure of its compacted
/// size, and keeps the others as built; the copied ones are freed on return.
fn compact_batch(
    ctx: &Arc<Context>,
    batch: std::ops::Range<usize>,
    built: Vec<(AccelerationStructure, u64)>,
    compaction: Compaction,
    name: &dyn Fn(usize) -> String,
) -> GpuResult<Vec<AccelerationStructure>> {
    let selected = |s: &AccelerationStructure, size: u64| {
        compaction == Compaction::Always || worth_compacting(s.storage.size, size)
    };
    let copies = built.iter().filter(|(s, size)| selected(s, *size)).count();
    if copies == 0 {
        return Ok(built.into_iter().map(|(s, _)| s).collect());
    }
    let rec = Recorder::new(ctx, "blas compaction")?;
    let mut out = Vec::with_capacity(built.len());
    let mut sources = Vec::with_capacity(copies);
    let cmd = rec.begin()?;
    // A fence makes the builds' writes available to the host only; the copies need a barrier.
    memory_barrier(ctx, cmd, Access::AS_BUILD_WRITE, Access::AS_BUILD_READ);
    for (i, (s, size)) in batch.zip(built) {
        if !selected(&s, size) {
            out.push(s);
            continue;
        }
        let c = create_structure(
            ctx,
            vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL,
            size.max(256),
            &name(i),
        )?;
        let copy = vk::CopyAccelerationStructureInfoKHR::default()
            .src(s.raw)
            .dst(c.raw)
            .mode(vk::CopyAccelerationStructureModeKHR::COMPACT);
        // SAFETY: both structures are valid; the source build finished.
        unsafe { ctx.accel.cmd_copy_acceleration_structure(cmd, &copy) };
        out.push(c);
        sources.push(s);
    }
    rec.submit_and_wait()?;
    drop(sources);
    Ok(out)
}

/// Builds the TLAS over `instances`.
pub fn build_tlas(
    ctx: &Arc<Context>,
    instances: &[Instance],
    name: &str,
) -> GpuResult<AccelerationStructure> {
    let raw: Vec<RawInstance> = instances
        .iter()
        .map(|i| RawInstance {
            transform: i.transform,
            custom_index_and_mask: (i.custom_index & 0x00FF_FFFF) | ((i.mask as u32) << 24),
            // Shading is two-sided (emission decides sidedness itself), so no facing cull.
            sbt_offset_and_flags: (vk::GeometryInstanceFlagsKHR::TRIANGLE_FACING_CULL_DISABLE
                .as_raw()
                & 0xFF)
                << 24,
            blas: i.blas_address,
        })
        .collect();
    let instance_buffer = upload_buffer(
        ctx,
        &raw,
        vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR
            | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
        &format!("{name} instances"),
    )?;
    let geometry = [vk::AccelerationStructureGeometryKHR::default()
        .geometry_type(vk::GeometryTypeKHR::INSTANCES)
        .geometry(vk::AccelerationStructureGeometryDataKHR {
            instances: vk::AccelerationStructureGeometryInstancesDataKHR::default()
                .array_of_pointers(false)
                .data(vk::DeviceOrHostAddressConstKHR {
                    device_address: instance_buffer.address,
                }),
        })];
    let flags = vk::BuildAccelerationStructureFlagsKHR::PREFER_FAST_TRACE;
    let count = instances.len() as u32;
    let info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
        .ty(vk::AccelerationStructureTypeKHR::TOP_LEVEL)
        .flags(flags)
        .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
        .geometries(&geometry);
    let mut sizes = vk::AccelerationStructureBuildSizesInfoKHR::default();
    // SAFETY: valid build info.
    unsafe {
        ctx.accel.get_acceleration_structure_build_sizes(
            vk::AccelerationStructureBuildTypeKHR::DEVICE,
            &info,
            &[count],
            &mut sizes,
        )
    };
    let tlas = create_structure(
        ctx,
        vk::AccelerationStructureTypeKHR::TOP_LEVEL,
        sizes.acceleration_structure_size,
        name,
    )?;
    let scratch = Buffer::with_alignment(
        ctx,
        sizes.build_scratch_size,
        vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
        Location::Gpu,
        ctx.limits.min_scratch_alignment,
        &format!("{name} scratch"),
    )?;
    let info = info
        .dst_acceleration_structure(tlas.raw)
        .scratch_data(vk::DeviceOrHostAddressKHR {
            device_address: scratch.address,
        });
    let range = [vk::AccelerationStructureBuildRangeInfoKHR::default().primitive_count(count)];
    let rec = Recorder::new(ctx, "tlas build")?;
    let cmd = rec.begin()?;
    // SAFETY: the instance buffer and BLASes were finished by earlier submissions; barriers below
    // make those writes visible to this build.
    unsafe {
        memory_barrier(
            ctx,
            cmd,
            Access::TRANSFER_WRITE.and(Access::AS_BUILD_WRITE),
            Access::AS_BUILD_READ.and(Access::AS_BUILD_INPUT),
        );
        ctx.accel.cmd_build_acceleration_structures(
            cmd,
            std::slice::from_ref(&info),
            &[&range[..]],
        );
    }
    rec.submit_and_wait()?;
    Ok(tlas)
}

#[cfg(test)]
mod tests {
    use super::{scratch_batches, worth_compacting};

    #[test]
    fn compaction_copies_only_what_it_shrinks_by_a_tenth() {
        assert!(worth_compacting(1000, 500));
        assert!(worth_compacting(1000, 899));
        assert!(!worth_compacting(1000, 900));
        assert!(!worth_compacting(1000, 1000));
        assert!(!worth_compacting(u64::MAX, u64::MAX));
    }

    #[test]
    fn batches_stay_within_the_budget_and_cover_every_blas_in_order() {
        let scratch = [100, 30, 70, 500, 1, 1, 99, 256];
        let b = scratch_batches(&scratch, 1, 200);
        assert_eq!(b, vec![0..3, 3..4, 4..7, 7..8]);
        // Aligned sizes count: 4 x 65 is 4 x 128 with 128-byte alignment.
        assert_eq!(scratch_batches(&[65; 4], 128, 256), vec![0..2, 2..4]);
        // A budget of 0 builds each alone, an unlimited one all together.
        assert_eq!(scratch_batches(&scratch, 1, 0).len(), scratch.len());
        assert_eq!(scratch_batches(&scratch, 1, u64::MAX), vec![0..8]);
        assert!(scratch_batches(&[], 1, 10).is_empty());
    }
}
