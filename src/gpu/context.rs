//! Instance, device choice, capabilities, the queue, debug names.

use super::error::{GpuError, GpuResult, VkContext};
use super::validation::{debug_callback, ValidationLog};
use ash::{ext, khr, vk};
use std::ffi::{c_char, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How a device can trace rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayTracingPath {
    /// `VK_KHR_ray_query` from compute shaders.
    RayQuery,
    /// `VK_KHR_ray_tracing_pipeline`: raygen, miss and hit shaders.
    Pipeline,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Capabilities {
    pub acceleration_structure: bool,
    pub ray_query: bool,
    pub ray_tracing_pipeline: bool,
}

impl Capabilities {
    pub fn supports(&self, path: RayTracingPath) -> bool {
        self.acceleration_structure
            && match path {
                RayTracingPath::RayQuery => self.ray_query,
                RayTracingPath::Pipeline => self.ray_tracing_pipeline,
            }
    }

    pub fn describe(&self) -> &'static str {
        match (
            self.acceleration_structure && self.ray_query,
            self.acceleration_structure && self.ray_tracing_pipeline,
        ) {
            (true, true) => "ray query + ray-tracing pipeline",
            (true, false) => "ray query",
            (false, true) => "ray-tracing pipeline",
            (false, false) => "no ray tracing",
        }
    }
}

/// What vkrt learnt about one physical device.
#[derive(Clone, Debug)]
pub struct DeviceReport {
    pub index: usize,
    pub name: String,
    pub device_type: String,
    pub api_version: String,
    pub driver: String,
    pub caps: Capabilities,
    /// Extensions and features the ray-query path needs that this device lacks.
    pub missing: Vec<String>,
    /// Why the device was not usable for the requested path (empty if usable).
    pub missing_for_request: Vec<String>,
}

/// Lists every device and what it lacks: the message a user sees when nothing can trace rays.
pub fn describe_unsuitable(
    reports: &[DeviceReport],
    wanted: impl Into<Option<RayTracingPath>>,
) -> String {
    let what = match wanted.into() {
        Some(RayTracingPath::RayQuery) => {
            "ray queries (VK_KHR_acceleration_structure + VK_KHR_ray_query)"
        }
        Some(RayTracingPath::Pipeline) => {
            "a ray-tracing pipeline (VK_KHR_acceleration_structure + VK_KHR_ray_tracing_pipeline)"
        }
        None => {
            "hardware ray tracing (VK_KHR_acceleration_structure + VK_KHR_ray_query or VK_KHR_ray_tracing_pipeline)"
        }
    };
    let mut s = format!("no Vulkan device supports {what}.\n");
    if reports.is_empty() {
        s.push_str("The Vulkan loader found no devices at all (is a driver such as mesa-vulkan-drivers installed?).");
        return s;
    }
    s.push_str("Devices seen:\n");
    for r in reports {
        s.push_str(&format!(
            "  [{}] {} ({}, Vulkan {}, {}): {}",
            r.index,
            r.name,
            r.device_type,
            r.api_version,
            r.driver,
            r.caps.describe()
        ));
        if !r.missing_for_request.is_empty() {
            s.push_str(&format!("; missing {}", r.missing_for_request.join(", ")));
        }
        s.push('\n');
    }
    s.push_str(
        "Lavapipe (Mesa >= 24.1, Debian bookworm-backports) provides ray tracing on any CPU.",
    );
    s
}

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
    pub(crate) layouts: super::pipeline::LayoutCache,
    /// The heaps, the limit and whether VK_EXT_memory_budget reports the budgets.
    pub memory: MemoryInfo,
}

impl Context {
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
        use super::error::size_text;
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

struct Probe {
    report: DeviceReport,
    score: u32,
    api: u32,
}

fn load_entry() -> GpuResult<ash::Entry> {
    // SAFETY: loads the system's Vulkan loader; nothing else touches it concurrently at this point.
    unsafe { ash::Entry::load() }.map_err(|e| GpuError::Loading(e.to_string()))
}

fn has_layer(entry: &ash::Entry, name: &CStr) -> bool {
    // SAFETY: plain enumeration.
    unsafe { entry.enumerate_instance_layer_properties() }
        .map(|layers| {
            layers
                .iter()
                .any(|l| l.layer_name_as_c_str().ok() == Some(name))
        })
        .unwrap_or(false)
}

fn has_instance_extension(entry: &ash::Entry, name: &CStr) -> bool {
    // SAFETY: plain enumeration.
    unsafe { entry.enumerate_instance_extension_properties(None) }
        .map(|exts| {
            exts.iter()
                .any(|e| e.extension_name_as_c_str().ok() == Some(name))
        })
        .unwrap_or(false)
}

/// Whether the Khronos validation layer is installed.
pub fn validation_layer_available() -> bool {
    load_entry()
        .map(|e| has_layer(&e, VALIDATION_LAYER))
        .unwrap_or(false)
}

fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

fn probe_device(
    instance: &ash::Instance,
    index: usize,
    pd: vk::PhysicalDevice,
    want: Option<RayTracingPath>,
) -> Probe {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: pd came from this instance.
    unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
    let props = props2.properties;
    let name = props
        .device_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default();
    let driver_name = format!(
        "{} {}",
        driver
            .driver_name_as_c_str()
            .map(|c| c.to_string_lossy().into_owned())
            .unwrap_or_default(),
        driver
            .driver_info_as_c_str()
            .map(|c| c.to_string_lossy().into_owned())
            .unwrap_or_default()
    )
    .trim()
    .to_string();
    // SAFETY: as above.
    let exts = unsafe { instance.enumerate_device_extension_properties(pd) }.unwrap_or_default();
    let has = |n: &CStr| {
        exts.iter()
            .any(|e| e.extension_name_as_c_str().ok() == Some(n))
    };

    let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut fas = vk::PhysicalDeviceAccelerationStructureFeaturesKHR::default();
    let mut frq = vk::PhysicalDeviceRayQueryFeaturesKHR::default();
    let mut frt = vk::PhysicalDeviceRayTracingPipelineFeaturesKHR::default();
    let api_ok = props.api_version >= vk::API_VERSION_1_2;
    if api_ok {
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12);
        if has(khr::acceleration_structure::NAME) {
            f2 = f2.push_next(&mut fas);
        }
        if has(khr::ray_query::NAME) {
            f2 = f2.push_next(&mut frq);
        }
        if has(khr::ray_tracing_pipeline::NAME) {
            f2 = f2.push_next(&mut frt);
        }
        // SAFETY: every struct chained is known to the device (its extension is present).
        unsafe { instance.get_physical_device_features2(pd, &mut f2) };
    }

    let mut missing = Vec::new();
    if !api_ok {
        missing.push(format!(
            "Vulkan 1.2 (device has {})",
            version_string(props.api_version)
        ));
    }
    for ext in [
        khr::acceleration_structure::NAME,
        khr::deferred_host_operations::NAME,
    ] {
        if !has(ext) {
            missing.push(ext.to_string_lossy().into_owned());
        }
    }
    if api_ok && f12.buffer_device_address == vk::FALSE {
        missing.push("bufferDeviceAddress".into());
    }
    if has(khr::acceleration_structure::NAME) && fas.acceleration_structure == vk::FALSE {
        missing.push("accelerationStructure feature".into());
    }
    let base = missing.is_empty();
    let ray_query = base && has(khr::ray_query::NAME) && frq.ray_query == vk::TRUE;
    let pipeline =
        base && has(khr::ray_tracing_pipeline::NAME) && frt.ray_tracing_pipeline == vk::TRUE;
    let caps = Capabilities {
        acceleration_structure: base,
        ray_query,
        ray_tracing_pipeline: pipeline,
    };

    let mut missing_for_request = missing.clone();
    match want {
        Some(RayTracingPath::RayQuery) if base && !ray_query => {
            missing_for_request.push("VK_KHR_ray_query".into())
        }
        Some(RayTracingPath::Pipeline) if base && !pipeline => {
            missing_for_request.push("VK_KHR_ray_tracing_pipeline".into())
        }
        None if base && !ray_query && !pipeline => {
            missing_for_request.push("VK_KHR_ray_query or VK_KHR_ray_tracing_pipeline".into())
        }
        _ => {}
    }
    let device_type = match props.device_type {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
        vk::PhysicalDeviceType::CPU => "CPU",
        _ => "other",
    };
    let type_score = match props.device_type {
        vk::PhysicalDeviceType::DISCRETE_GPU => 4,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 1,
        _ => 0,
    };
    let score = if missing_for_request.is_empty() {
        type_score * 4 + ray_query as u32 * 2 + pipeline as u32
    } else {
        0
    };
    Probe {
        report: DeviceReport {
            index,
            name,
            device_type: device_type.into(),
            api_version: version_string(props.api_version),
            driver: driver_name,
            caps,
            missing,
            missing_for_request,
        },
        score,
        api: props.api_version,
    }
}

/// Returns the instance, whether debug utils are on, whether the validation layer is on, and the
/// API version requested (which caps what any device may be used at).
fn create_instance(
    entry: &ash::Entry,
    validation: bool,
    extra: &[&'static CStr],
) -> GpuResult<(ash::Instance, bool, bool, u32)> {
    // SAFETY: plain query.
    let loader_version = unsafe { entry.try_enumerate_instance_version() }
        .ok()
        .flatten()
        .unwrap_or(vk::API_VERSION_1_0);
    if loader_version < vk::API_VERSION_1_2 {
        return Err(GpuError::Unsupported(format!(
            "the Vulkan loader supports only Vulkan {}; vkrt needs 1.2",
            version_string(loader_version)
        )));
    }
    let api = loader_version.min(vk::API_VERSION_1_3);
    let app = vk::ApplicationInfo::default()
        .application_name(c"vkrt")
        .application_version(vk::make_api_version(0, 0, 1, 0))
        .engine_name(c"vkrt")
        .api_version(api);
    let debug_utils = has_instance_extension(entry, ext::debug_utils::NAME);
    let use_layer = validation && has_layer(entry, VALIDATION_LAYER);
    if validation && !use_layer {
        log::warn!("validation requested but VK_LAYER_KHRONOS_validation is not installed");
    }
    let mut extensions: Vec<*const c_char> = Vec::new();
    if debug_utils {
        extensions.push(ext::debug_utils::NAME.as_ptr());
    }
    for name in extra {
        if !has_instance_extension(entry, name) {
            return Err(GpuError::Unsupported(format!(
                "the Vulkan loader has no instance extension {}",
                name.to_string_lossy()
            )));
        }
        extensions.push(name.as_ptr());
    }
    let layers: Vec<*const c_char> = if use_layer {
        vec![VALIDATION_LAYER.as_ptr()]
    } else {
        vec![]
    };
    // Synchronization validation catches missing barriers, which plain validation does not.
    let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features =
        vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled_features);
    let mut info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_extension_names(&extensions)
        .enabled_layer_names(&layers);
    if use_layer {
        info = info.push_next(&mut features);
    }
    // SAFETY: all pointers in `info` outlive the call.
    let instance = match unsafe { entry.create_instance(&info, None) } {
        Ok(i) => i,
        // The loader's answer when it finds no driver at all.
        Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => return Err(GpuError::NoDriver),
        Err(result) => {
            return Err(GpuError::Vulkan {
                what: "vkCreateInstance",
                result,
            })
        }
    };
    Ok((instance, debug_utils, use_layer, api))
}

fn enumerate(
    instance: &ash::Instance,
    want: Option<RayTracingPath>,
) -> GpuResult<Vec<(vk::PhysicalDevice, Probe)>> {
    // SAFETY: plain enumeration.
    let pds = unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    Ok(pds
        .into_iter()
        .enumerate()
        .map(|(i, pd)| (pd, probe_device(instance, i, pd, want)))
        .collect())
}

/// Every device the loader sees, for `vkrt info`.
pub fn list_devices() -> GpuResult<Vec<DeviceReport>> {
    let entry = load_entry()?;
    let (instance, _, _, _) = match create_instance(&entry, false, &[]) {
        Err(GpuError::NoDriver) => return Ok(Vec::new()),
        other => other?,
    };
    let result = enumerate(&instance, None).map(|v| v.into_iter().map(|(_, p)| p.report).collect());
    // SAFETY: nothing created from the instance survives.
    unsafe { instance.destroy_instance(None) };
    result
}

impl Context {
    /// Whether shaders can write `format` as a storage image: the format's own support, and for
    /// formats outside Vulkan's required set the extended-formats feature (which the device
    /// enables wherever it is reported).
    pub fn supports_storage_format(&self, format: vk::Format) -> bool {
        // SAFETY: plain queries of the physical device this context was made from.
        let (features, props) = unsafe {
            (
                self.instance.get_physical_device_features(self.physical),
                self.instance
                    .get_physical_device_format_properties(self.physical, format),
            )
        };
        let required = matches!(
            format,
            vk::Format::R32_SFLOAT
                | vk::Format::R32G32_SFLOAT
                | vk::Format::R32G32B32A32_SFLOAT
                | vk::Format::R16G16B16A16_SFLOAT
                | vk::Format::R8G8B8A8_UNORM
        );
        props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::STORAGE_IMAGE)
            && (required || features.shader_storage_image_extended_formats == vk::TRUE)
    }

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
            let loader = ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                        | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(debug_callback))
                .user_data(&*validation_log as *const ValidationLog as *mut std::ffi::c_void);
            // SAFETY: the log is boxed, so its address is stable; it outlives the messenger.
            match unsafe { loader.create_debug_utils_messenger(&info, None) } {
                Ok(m) => Some((loader, m)),
                Err(e) => {
                    // SAFETY: nothing else was created from the instance.
                    unsafe { instance.destroy_instance(None) };
                    return Err(GpuError::Vulkan {
                        what: "vkCreateDebugUtilsMessengerEXT",
                        result: e,
                    });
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
        let chosen = match options.device_index {
            Some(i) => match probes.iter().find(|(_, p)| p.report.index == i) {
                None => Err(GpuError::NoSuitableDevice(format!(
                    "--device {i}: there are only {} Vulkan devices (see `vkrt info`)",
                    probes.len()
                ))),
                Some((_, p)) if p.score == 0 => Err(GpuError::NoSuitableDevice(format!(
                    "--device {i} ({}) cannot be used: missing {}",
                    p.report.name,
                    p.report.missing_for_request.join(", ")
                ))),
                Some(found) => Ok(found),
            },
            None => probes
                .iter()
                .filter(|(_, p)| p.score > 0)
                .max_by_key(|(_, p)| (p.score, std::cmp::Reverse(p.report.index)))
                .ok_or_else(|| {
                    let reports: Vec<_> = probes.iter().map(|(_, p)| p.report.clone()).collect();
                    GpuError::NoSuitableDevice(describe_unsuitable(&reports, want))
                }),
        };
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

    /// Gives a Vulkan object a debug name, so captures and validation messages read like the code.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        let Ok(name) = CString::new(name) else { return };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: the handle belongs to this device; naming failures are harmless.
        let _ = unsafe { debug.set_debug_utils_object_name(&info) };
    }

    /// Opens a debug-utils label region in `cmd` (a pass, so a capture reads like the graph).
    pub fn begin_label(&self, cmd: vk::CommandBuffer, name: &str) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        // Never skipped for a bad name: end_label must always have a region to close.
        let name = CString::new(name.replace('\0', " ")).unwrap_or_default();
        let label = vk::DebugUtilsLabelEXT::default().label_name(&name);
        // SAFETY: `cmd` is recording; the label is copied by the call.
        unsafe { debug.cmd_begin_debug_utils_label(cmd, &label) };
    }

    /// Closes the region `begin_label` opened (a no-op when debug utils are off, as it is).
    pub fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(debug) = &self.debug_device {
            // SAFETY: pairs with a begin_label on the same recording command buffer.
            unsafe { debug.cmd_end_debug_utils_label(cmd) };
        }
    }

    pub fn wait_idle(&self) {
        // SAFETY: valid device.
        if let Err(e) = unsafe { self.device.device_wait_idle() } {
            log::error!("vkDeviceWaitIdle: {e}");
        }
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
