//! The logical device: its one queue, the features and extensions vkrt enables, the limits the
//! rest of gpu/ reads, and the memory allocator. `Context::new` runs the whole sequence and
//! undoes what it made when a later step fails.

use super::instance::{create_instance, create_messenger, load_entry};
use super::physical::{choose, describe_unsuitable, enumerate, Capabilities};
use super::{Context, ContextOptions, DeviceLimits, MemoryInfo};
use crate::gpu::error::{GpuError, GpuResult, VkContext};
use crate::gpu::validation::ValidationLog;
use ash::{ext, khr, vk};
use std::ffi::c_char;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

impl Context {
    pub fn new(options: &ContextOptions) -> GpuResult<Arc<Context>> {
        let entry = load_entry()?;
        let want = options.require;
        let (instance, debug_utils, validation_enabled, instance_api) =
            match create_instance(&entry, options.validation, &options.instance_extensions) {
                Err(GpuError::NoDriver) => {
                    return Err(GpuError::NoSuitableDevice(describe_unsuitable(&[], want)))
                }
                other => other?,
            };
        let validation_log = Box::<ValidationLog>::default();
        let messenger = if validation_enabled && debug_utils {
            match create_messenger(&entry, &instance, &validation_log) {
                Ok(m) => Some(m),
                Err(e) => {
                    // SAFETY: nothing else was created from the instance.
                    unsafe { instance.destroy_instance(None) };
                    return Err(e);
                }
            }
        } else {
            None
        };
        let destroy_instance =
            |messenger: &Option<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>| {
                // SAFETY: called only on failure paths, before any device exists.
                unsafe {
                    if let Some((l, m)) = messenger {
                        l.destroy_debug_utils_messenger(*m, None);
                    }
                    instance.destroy_instance(None);
                }
            };

        let probes = match enumerate(&instance, options.require) {
            Ok(p) => p,
            Err(e) => {
                destroy_instance(&messenger);
                return Err(e);
            }
        };
        let chosen = choose(&probes, options.device_index, want);
        let (physical, probe) = match chosen {
            Ok((pd, p)) => (*pd, p),
            Err(e) => {
                destroy_instance(&messenger);
                return Err(e);
            }
        };
        let report = probe.report.clone();
        let caps = report.caps;
        // A device is used at most at the version the instance asked for.
        let device_api = probe.api.min(instance_api);

        // SAFETY: plain query.
        let memory_budget = unsafe { instance.enumerate_device_extension_properties(physical) }
            .map(|exts| {
                exts.iter()
                    .any(|e| e.extension_name_as_c_str() == Ok(ext::memory_budget::NAME))
            })
            .unwrap_or(false);
        let created = create_device(
            &instance,
            physical,
            caps,
            device_api,
            options.swapchain,
            memory_budget,
        );
        let (device, queue_family) = match created {
            Ok(d) => d,
            Err(e) => {
                destroy_instance(&messenger);
                return Err(e);
            }
        };
        // SAFETY: the family was requested with one queue.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };

        let mut as_props = vk::PhysicalDeviceAccelerationStructurePropertiesKHR::default();
        let mut rt_props = vk::PhysicalDeviceRayTracingPipelinePropertiesKHR::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut as_props);
        if caps.ray_tracing_pipeline {
            props2 = props2.push_next(&mut rt_props);
        }
        // SAFETY: chained structs belong to enabled extensions.
        unsafe { instance.get_physical_device_properties2(physical, &mut props2) };
        let base_limits = props2.properties.limits;
        let limits = DeviceLimits {
            min_scratch_alignment: as_props
                .min_acceleration_structure_scratch_offset_alignment
                .max(1) as u64,
            max_push_constants: base_limits.max_push_constants_size,
            timestamp_period_ns: base_limits.timestamp_period,
            shader_group_handle_size: rt_props.shader_group_handle_size,
            shader_group_base_alignment: rt_props.shader_group_base_alignment,
            shader_group_handle_alignment: rt_props.shader_group_handle_alignment,
            max_ray_recursion_depth: rt_props.max_ray_recursion_depth,
            min_uniform_buffer_offset_alignment: base_limits
                .min_uniform_buffer_offset_alignment
                .max(1)
                .next_power_of_two(),
            max_image_dimension_2d: base_limits.max_image_dimension2_d,
        };

        // SAFETY: plain query.
        let mem_props = unsafe { instance.get_physical_device_memory_properties(physical) };
        let heaps: Vec<(u64, bool)> = mem_props.memory_heaps
            [..mem_props.memory_heap_count as usize]
            .iter()
            .map(|h| (h.size, h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL)))
            .collect();
        // VMA's per-heap limit; VK_WHOLE_SIZE is none.
        let heap_limits: Vec<u64> = (heaps.iter())
            .map(|&(size, local)| match (local, options.memory_limit) {
                (true, Some(limit)) => limit.min(size),
                _ => vk::WHOLE_SIZE,
            })
            .collect();
        let mut alloc_info = vk_mem::AllocatorCreateInfo::new(&instance, &device, physical);
        alloc_info.flags = vk_mem::AllocatorCreateFlags::BUFFER_DEVICE_ADDRESS;
        if memory_budget {
            alloc_info.flags |= vk_mem::AllocatorCreateFlags::EXT_MEMORY_BUDGET;
        }
        if options.memory_limit.is_some() {
            alloc_info.heap_size_limits = &heap_limits;
        }
        alloc_info.vulkan_api_version = device_api.min(vk::API_VERSION_1_3);
        // SAFETY: instance, device and physical device are valid and outlive the allocator.
        let allocator = match unsafe { vk_mem::Allocator::new(alloc_info) } {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { device.destroy_device(None) };
                destroy_instance(&messenger);
                return Err(GpuError::Vulkan {
                    what: "vmaCreateAllocator",
                    result: e,
                });
            }
        };

        let accel = khr::acceleration_structure::Device::new(&instance, &device);
        let rt_pipeline = caps
            .ray_tracing_pipeline
            .then(|| khr::ray_tracing_pipeline::Device::new(&instance, &device));
        let debug_device = debug_utils.then(|| ext::debug_utils::Device::new(&instance, &device));
        log::info!(
            "using [{}] {} ({}, {}): {}",
            report.index,
            report.name,
            report.device_type,
            report.driver,
            caps.describe()
        );

        let ctx = Context {
            entry,
            instance,
            physical,
            device,
            queue: Mutex::new(queue),
            queue_family,
            caps,
            limits,
            report,
            accel,
            rt_pipeline,
            allocator: ManuallyDrop::new(Arc::new(allocator)),
            debug_device,
            messenger,
            validation_log,
            validation_enabled,
            layouts: Default::default(),
            memory: MemoryInfo {
                heaps,
                limit: options.memory_limit,
                budget_extension: memory_budget,
            },
        };
        ctx.set_name(queue, "main queue");
        Ok(Arc::new(ctx))
    }
}

fn create_device(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    caps: Capabilities,
    api: u32,
    swapchain: bool,
    memory_budget: bool,
) -> GpuResult<(ash::Device, u32)> {
    // SAFETY: physical belongs to instance.
    let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
    let family = families
        .iter()
        .position(|f| {
            f.queue_flags
                .contains(vk::QueueFlags::COMPUTE | vk::QueueFlags::GRAPHICS)
        })
        .or_else(|| {
            families
                .iter()
                .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
        })
        .ok_or_else(|| GpuError::Unsupported("the device has no compute queue".into()))?
        as u32;
    let priorities = [1.0f32];
    let queue_info = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(family)
        .queue_priorities(&priorities)];

    let mut extensions: Vec<*const c_char> = vec![
        khr::acceleration_structure::NAME.as_ptr(),
        khr::deferred_host_operations::NAME.as_ptr(),
    ];
    if caps.ray_query {
        extensions.push(khr::ray_query::NAME.as_ptr());
    }
    if caps.ray_tracing_pipeline {
        extensions.push(khr::ray_tracing_pipeline::NAME.as_ptr());
    }
    if swapchain {
        // SAFETY: plain query.
        let available = unsafe { instance.enumerate_device_extension_properties(physical) }
            .vk("vkEnumerateDeviceExtensionProperties")?;
        let has = available
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(khr::swapchain::NAME));
        if !has {
            return Err(GpuError::Unsupported(
                "the device cannot present: no VK_KHR_swapchain".into(),
            ));
        }
        extensions.push(khr::swapchain::NAME.as_ptr());
    }
    if memory_budget {
        extensions.push(ext::memory_budget::NAME.as_ptr());
    }

    // Query what is supported and enable only the features vkrt uses.
    let mut s12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut s13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut s12);
    if api >= vk::API_VERSION_1_3 {
        f2 = f2.push_next(&mut s13);
    }
    // SAFETY: chained structs are core at the device's version.
    unsafe { instance.get_physical_device_features2(physical, &mut f2) };
    let s10 = f2.features;

    let f10 = vk::PhysicalDeviceFeatures::default()
        .shader_int64(s10.shader_int64 == vk::TRUE)
        .sampler_anisotropy(s10.sampler_anisotropy == vk::TRUE)
        // Storage images in R16F, RG16F and RG16_UNORM (the AO history and filters).
        .shader_storage_image_extended_formats(
            s10.shader_storage_image_extended_formats == vk::TRUE,
        );
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default()
        .buffer_device_address(true)
        .descriptor_indexing(s12.descriptor_indexing == vk::TRUE)
        .runtime_descriptor_array(s12.runtime_descriptor_array == vk::TRUE)
        .shader_sampled_image_array_non_uniform_indexing(
            s12.shader_sampled_image_array_non_uniform_indexing == vk::TRUE,
        )
        .descriptor_binding_partially_bound(s12.descriptor_binding_partially_bound == vk::TRUE)
        .descriptor_binding_variable_descriptor_count(
            s12.descriptor_binding_variable_descriptor_count == vk::TRUE,
        )
        .scalar_block_layout(s12.scalar_block_layout == vk::TRUE)
        .timeline_semaphore(s12.timeline_semaphore == vk::TRUE)
        .host_query_reset(s12.host_query_reset == vk::TRUE);
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
        .synchronization2(s13.synchronization2 == vk::TRUE)
        .dynamic_rendering(s13.dynamic_rendering == vk::TRUE)
        .maintenance4(s13.maintenance4 == vk::TRUE);
    let mut fas =
        vk::PhysicalDeviceAccelerationStructureFeaturesKHR::default().acceleration_structure(true);
    let mut frq = vk::PhysicalDeviceRayQueryFeaturesKHR::default().ray_query(true);
    let mut frt =
        vk::PhysicalDeviceRayTracingPipelineFeaturesKHR::default().ray_tracing_pipeline(true);

    let mut info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queue_info)
        .enabled_extension_names(&extensions)
        .enabled_features(&f10)
        .push_next(&mut f12)
        .push_next(&mut fas);
    if api >= vk::API_VERSION_1_3 {
        info = info.push_next(&mut f13);
    }
    if caps.ray_query {
        info = info.push_next(&mut frq);
    }
    if caps.ray_tracing_pipeline {
        info = info.push_next(&mut frt);
    }
    // SAFETY: every pointer in `info` outlives the call; enabled features were reported as supported.
    let device = unsafe { instance.create_device(physical, &info, None) }.vk("vkCreateDevice")?;
    Ok((device, family))
}
