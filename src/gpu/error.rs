use ash::vk;

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("cannot load the Vulkan library: {0}")]
    Loading(String),
    #[error("{what}: {result}")]
    Vulkan {
        what: &'static str,
        result: vk::Result,
    },
    #[error("{0}")]
    NoSuitableDevice(String),
    #[error("the Vulkan loader found no driver")]
    NoDriver,
    #[error("{0}")]
    Unsupported(String),
    #[error("{0}")]
    Invalid(String),
    /// An allocation the device (or `--memory-limit`) could not satisfy.
    #[error("out of device memory allocating {what}, {}: {report}", size_text(*.bytes))]
    OutOfDeviceMemory {
        what: String,
        bytes: u64,
        /// `Context::memory_report` at the time.
        report: String,
    },
}

/// A size in MiB, or GiB from 1 GiB on.
pub fn size_text(bytes: u64) -> String {
    match bytes < 1 << 30 {
        true => format!("{:.1} MiB", bytes as f64 / (1u64 << 20) as f64),
        false => format!("{:.2} GiB", bytes as f64 / (1u64 << 30) as f64),
    }
}

pub type GpuResult<T> = Result<T, GpuError>;

/// Attaches what was being done to a Vulkan error code.
pub trait VkContext<T> {
    fn vk(self, what: &'static str) -> GpuResult<T>;
}

impl<T> VkContext<T> for Result<T, vk::Result> {
    fn vk(self, what: &'static str) -> GpuResult<T> {
        self.map_err(|result| GpuError::Vulkan { what, result })
    }
}
