//! One error type for everything Vulkan-side.
//!
//! Every fallible Vulkan call maps its `vk::Result` through `VkContext`, which
//! names the call, so an `Err` says what failed, not only how.

use ash::vk;

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("cannot load the Vulkan loader (is libvulkan1 installed?): {0}")]
    Loader(#[from] ash::LoadingError),
    #[error("{call} failed: {result}")]
    Vulkan {
        call: &'static str,
        result: vk::Result,
    },
    #[error("no Vulkan 1.3 device {0}")]
    NoDevice(String),
    /// Validation was asked for and the layer is not installed.
    #[error("the Vulkan validation layer (VK_LAYER_KHRONOS_validation) was asked for but is not installed (apt-get install vulkan-validationlayers)")]
    NoValidationLayer,
    /// An environment variable trazo reads holds a value it does not take.
    #[error("{0}")]
    Environment(String),
    #[error("device {device} lacks {what}")]
    MissingFeature { device: String, what: String },
    #[error("allocating {name}: {source}")]
    Allocation {
        name: String,
        source: gpu_allocator::AllocationError,
    },
    #[error("shader {name}: {message}")]
    Shader { name: String, message: String },
    #[error("{0}")]
    Limit(String),
    /// No strategy of that name is registered.
    #[error("no raster strategy called '{name}' (registered: {known})")]
    UnknownStrategy { name: String, known: String },
    /// The strategy does not draw a primitive the scene has.
    #[error("the {strategy} strategy {reason}")]
    Unsupported {
        strategy: &'static str,
        reason: String,
    },
    /// A compute raster pass finished fewer work items than it was given:
    /// some invocation's loops were cut short (on lavapipe, by its
    /// per-invocation loop limit), so the image would be incomplete.
    #[error(
        "the compute {pass} pass completed {finished} of {expected} work items: loops were cut short (lavapipe's per-invocation loop limit of 65535 iterations), so the image would be incomplete"
    )]
    Incomplete {
        pass: &'static str,
        finished: u64,
        expected: u64,
    },
}

pub type GpuResult<T> = Result<T, GpuError>;

/// Attaches the name of the Vulkan call to its error code.
pub(crate) trait VkContext<T> {
    fn vk(self, call: &'static str) -> GpuResult<T>;
}

impl<T> VkContext<T> for Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> GpuResult<T> {
        self.map_err(|result| GpuError::Vulkan { call, result })
    }
}
