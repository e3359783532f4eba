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
