//! Which physical device vkrt uses: what each device can do (the capability report `vkrt info`
//! prints, and the message a user sees when nothing can trace rays) and the choice among them.
//! Apart from device creation because it only reads: it probes, scores and explains.

use super::instance::{create_instance, load_entry};
use super::Context;
use crate::gpu::error::{GpuError, GpuResult, VkContext};
use ash::{khr, vk};
use std::ffi::CStr;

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

/// One device as `Context::new` weighs it: 0 is unusable for the request, higher is better.
pub(super) struct Probe {
    pub(super) report: DeviceReport,
    pub(super) score: u32,
    pub(super) api: u32,
}

pub(super) fn version_string(v: u32) -> String {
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

pub(super) fn enumerate(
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

/// The device `--device` names, or else the best-scoring usable one (the lowest index on a tie).
pub(super) fn choose(
    probes: &[(vk::PhysicalDevice, Probe)],
    device_index: Option<usize>,
    want: Option<RayTracingPath>,
) -> GpuResult<&(vk::PhysicalDevice, Probe)> {
    match device_index {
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
    }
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
}
