//! Debug names and labels (VK_EXT_debug_utils), so that a RenderDoc capture and the validation
//! layer's messages read like the code. Every call is a no-op when the extension is absent.

use super::Context;
use ash::vk;
use std::ffi::CString;

impl Context {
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
}
