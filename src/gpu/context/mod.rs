//! The Vulkan context: instance, chosen device, its queue, allocator and debug names, which every
//! other part of gpu/ holds an `Arc` to. The steps that make it live in submodules: the instance
//! and debug messenger (`instance`), the choice of physical device and what it can do
//! (`physical`), the logical device and its queue (`device`), and debug names (`debug_names`).

mod debug_names;
mod device;
mod instance;
mod physical;

pub use instance::validation_layer_available;
pub use physical::{describe_unsuitable, list_devices, Capabilities, DeviceReport, RayTracingPath};

use crate::gpu::validation::ValidationLog;
use ash::{ext, khr, vk};
use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Enable the Khronos validation layer (when installed) and the debug messenger.
    pub validation: bool,
    /// Use this physical device (index as `vkrt info` prints it) instead of choosing one.
    pub device_index: Option<usize>,
    /// The ray-tracing path the caller needs; `None` accepts any device with acceleration structures.
    pub require: Option<RayTracingPath>,
    /// Instance extensions a front end needs beyond vkrt's own (the viewer's surface extensions).
    pub instance_extensions: Vec<&'static CStr>,
    /// Enable VK_KHR_swapchain (the viewer presents).
    pub swapchain: bool,
    /// The most device memory vkrt may allocate from each device-local heap (`--memory-limit`):
    /// beyond it an allocation fails as if the device were full.
    pub memory_limit: Option<u64>,
}

impl ContextOptions {
    /// Options from the environment: `VKRT_VALIDATION=1` turns validation on.
    pub fn from_env() -> Self {
        Self {
            validation: env_flag("VKRT_VALIDATION"),
            ..Default::default()
        }
    }
}

pub fn env_flag(name: &str) -> bool {
    std::env::var(name)
        .map(|v| !v.is_empty() && v != "0" && v != "false")
        .unwrap_or(false)
}

/// Device-level properties the rest of gpu/ needs.
#[derive(Clone, Debug)]
pub struct DeviceLimits {
    pub min_scratch_alignment: u64,
    pub max_push_constants: u32,
    pub timestamp_period_ns: f32,
    pub shader_group_handle_size: u32,
    pub shader_group_base_alignment: u32,
    pub shader_group_handle_alignment: u32,
    pub max_ray_recursion_depth: u32,
    /// Offsets of dynamic uniform-buffer bindings are multiples of this (a power of two).
    pub min_uniform_buffer_offset_alignment: u64,
    /// The widest and tallest 2-D image the device can create (textures, environment maps).
    pub max_image_dimension_2d: u32,
}

pub struct Context {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical: vk::PhysicalDevice,
    pub device: ash::Device,
    /// vkQueueSubmit needs the queue externally synchronised.
    pub queue: Mutex<vk::Queue>,
    pub queue_family: u32,
    pub caps: Capabilities,
    pub limits: DeviceLimits,
    pub report: DeviceReport,
    pub accel: khr::acceleration_structure::Device,
    pub rt_pipeline: Option<khr::ray_tracing_pipeline::Device>,
    /// Shared with egui-ash-renderer, whose buffers and font atlas come from the same pool.
    allocator: ManuallyDrop<Arc<vk_mem::Allocator>>,
    debug_device: Option<ext::debug_utils::Device>,
    messenger: Option<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    validation_log: Box<ValidationLog>,
    validation_enabled: bool,
    pub(crate) layouts: crate::gpu::pipeline::LayoutCache,
    /// The heaps, the limit and whether VK_EXT_memory_budget reports the budgets.
    pub memory: MemoryInfo,
}

impl Context {
    pub fn allocator(&self) -> &vk_mem::Allocator {
        &self.allocator
    }

    /// The allocator for a library that keeps its own handle (egui-ash-renderer). Every clone
    /// must be dropped before the context.
    pub fn shared_allocator(&self) -> Arc<vk_mem::Allocator> {
        Arc::clone(&self.allocator)
    }

    /// Whether the Khronos validation layer is active on this context.
    pub fn validation_enabled(&self) -> bool {
        self.validation_enabled
    }

    /// Validation and performance warnings/errors reported so far.
    pub fn validation_messages(&self) -> Vec<String> {
        self.validation_log.messages()
    }

    pub fn wait_idle(&self) {
        // SAFETY: valid device.
        if let Err(e) = unsafe { self.device.device_wait_idle() } {
            log::error!("vkDeviceWaitIdle: {e}");
        }
    }

    /// Bytes of device memory vkrt holds (VMA's blocks, over every heap).
    pub fn allocated_bytes(&self) -> u64 {
        (self
            .allocator()
            .get_heap_budgets()
            .unwrap_or_default()
            .iter())
        .map(|b| b.statistics.blockBytes)
        .sum()
    }

    /// The device's memory in words, for an out-of-memory message: in use and budget per
    /// device-local heap (VK_EXT_memory_budget's numbers where the device has it, else VMA's
    /// estimate), and the limit vkrt was given.
    pub fn memory_report(&self) -> String {
        use crate::gpu::error::size_text;
        let budgets = self.allocator().get_heap_budgets().unwrap_or_default();
        let mut heaps = Vec::new();
        for (i, &(size, local)) in self.memory.heaps.iter().enumerate() {
            if !local {
                continue;
            }
            let (used, budget) = budgets
                .get(i)
                .map_or((0, 0), |b| (b.statistics.blockBytes, b.budget));
            heaps.push(format!(
                "device-local heap {i} of {}: vkrt holds {}, budget {}{}",
                size_text(size),
                size_text(used),
                size_text(budget),
                match self.memory.budget_extension {
                    true => " (VK_EXT_memory_budget)",
                    false => " (estimated: no VK_EXT_memory_budget)",
                }
            ));
        }
        let limit = self.memory.limit.map_or(String::new(), |l| {
            format!("; --memory-limit {} per heap", size_text(l))
        });
        format!("{}{limit}", heaps.join("; "))
    }
}

/// What vkrt knows of the device's memory, for out-of-memory messages.
#[derive(Clone, Debug)]
pub struct MemoryInfo {
    /// (size in bytes, device-local) per heap.
    pub heaps: Vec<(u64, bool)>,
    pub limit: Option<u64>,
    /// VK_EXT_memory_budget is enabled: budgets are the driver's, not VMA's estimate.
    pub budget_extension: bool,
}

impl Drop for Context {
    fn drop(&mut self) {
        self.wait_idle();
        if Arc::strong_count(&self.allocator) > 1 {
            log::error!("a shared allocator handle outlives the Vulkan context");
        }
        // SAFETY: every resource made from this context holds an Arc to it, so none is alive now.
        unsafe {
            self.layouts.destroy(&self.device);
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some((loader, m)) = &self.messenger {
                loader.destroy_debug_utils_messenger(*m, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
