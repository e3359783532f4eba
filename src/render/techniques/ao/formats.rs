//! Formats of the AO images.

use crate::gpu::{Context, GpuError, GpuResult};
use ash::vk;

pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
pub const NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const VELOCITY_FORMAT: vk::Format = vk::Format::R16G16_SNORM;
/// Base colour (linear), for the viewer's debug view.
pub const ALBEDO_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
/// AO-resolution geometry: normal (xyz) and view depth (w; 0: nothing drawn), one fetch a tap.
pub const GEOMETRY_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// This frame's traced AO.
pub const RAW_FORMAT: vk::Format = vk::Format::R16_SFLOAT;
/// Temporal history: mean in R, count / 255 in G. Sixteen bits keep the capped running mean's
/// dead zone (an update below half a step is lost) under 255 / 2^17 = 0.002; half floats would
/// lose updates anywhere within 0.06 of 0 or 1.
pub const HISTORY_FORMAT: vk::Format = vk::Format::R16G16_UNORM;
/// Spatial and A-Trous results: AO and the samples behind it.
pub const FILTERED_FORMAT: vk::Format = vk::Format::R16G16_SFLOAT;
/// Filters off: float32 running mean (r = g = b) and sample count (a).
pub const ACCUMULATION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// The AO image at G-buffer resolution: r = g = b = AO, a = samples behind it.
pub const OUTPUT_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// Every format an AO pass writes as a storage image.
pub const STORAGE_FORMATS: [vk::Format; 5] = [
    GEOMETRY_FORMAT,
    RAW_FORMAT,
    HISTORY_FORMAT,
    FILTERED_FORMAT,
    ACCUMULATION_FORMAT,
];

pub fn check_formats(ctx: &Context) -> GpuResult<()> {
    let missing: Vec<String> = STORAGE_FORMATS
        .iter()
        .filter(|&&f| !ctx.supports_storage_format(f))
        .map(|f| format!("{f:?}"))
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(GpuError::Unsupported(format!(
            "{}: the AO passes write storage images in {} which it does not support",
            ctx.report.name,
            missing.join(", ")
        )))
    }
}
