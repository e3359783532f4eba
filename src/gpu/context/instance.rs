//! The Vulkan loader, the instance (with the validation layer when asked for and installed) and
//! the debug messenger that collects validation messages. Everything here exists before a
//! physical device is chosen, and `vkrt info` uses it without creating a device.

use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::validation::{debug_callback, ValidationLog};
use ash::{ext, vk};
use std::ffi::{c_char, CStr};

use super::physical::version_string;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

pub(super) fn load_entry() -> GpuResult<ash::Entry> {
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

/// Returns the instance, whether debug utils are on, whether the validation layer is on, and the
/// API version requested (which caps what any device may be used at).
pub(super) fn create_instance(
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

/// The messenger that feeds warnings and errors to `log`, whose address must stay put (boxed) for
/// as long as the messenger lives.
pub(super) fn create_messenger(
    entry: &ash::Entry,
    instance: &ash::Instance,
    log: &ValidationLog,
) -> GpuResult<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)> {
    let loader = ext::debug_utils::Instance::new(entry, instance);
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
        .user_data(log as *const ValidationLog as *mut std::ffi::c_void);
    // SAFETY: the caller keeps the log boxed, so its address is stable; it outlives the messenger.
    match unsafe { loader.create_debug_utils_messenger(&info, None) } {
        Ok(m) => Ok((loader, m)),
        Err(e) => Err(GpuError::Vulkan {
            what: "vkCreateDebugUtilsMessengerEXT",
            result: e,
        }),
    }
}
