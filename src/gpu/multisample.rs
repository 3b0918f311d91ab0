//! The target's multisampled attachments: what an MSAA frame draws into
//! before the resolve.
//!
//! An MSAA frame renders colour and depth/stencil at `samples` per pixel,
//! and dynamic rendering resolves the colour into the target's
//! single-sample image as rendering ends (`RESOLVE_MODE_AVERAGE`), so the
//! readback is the one every frame has. Visible-triangle ids are not
//! written under MSAA: an id cannot be averaged, sample 0's (the
//! `SAMPLE_ZERO` resolve integer formats have) would not be the pixel
//! centre's that `compare` checks, and lavapipe offers no multisampled
//! integer attachments at all (`framebufferIntegerColorSampleCounts` = 1).
//! The images are made on first use and kept while the target's size stays.

use ash::vk;

use super::context::Gpu;
use super::error::{GpuError, GpuResult, VkContext};
use super::image::Image;
use super::target::{COLOR_FORMAT, DEPTH_FORMAT};

/// Bytes per sample of what an MSAA frame allocates: RGBA8 colour (4) and
/// D32S8 depth/stencil (8, as lavapipe stores it).
pub const BYTES_PER_SAMPLE: u64 = 4 + 8;

const COLOR_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::COLOR_ATTACHMENT;
const DEPTH_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;

/// The multisampled images of one target size and sample count.
pub struct Multisampled {
    pub samples: u32,
    pub color: Image,
    pub depth: Image,
}

impl Multisampled {
    /// Colour and depth/stencil at `samples` per pixel, after checking the
    /// device offers that count for both.
    pub fn new(gpu: &Gpu, extent: vk::Extent2D, samples: u32) -> GpuResult<Multisampled> {
        let flag = check(gpu, samples)?;
        let color = Image::multisampled(
            gpu,
            "target colour (multisampled)",
            extent,
            COLOR_FORMAT,
            COLOR_USAGE,
            vk::ImageAspectFlags::COLOR,
            flag,
        )?;
        let depth = match Image::multisampled(
            gpu,
            "target depth/stencil (multisampled)",
            extent,
            DEPTH_FORMAT,
            DEPTH_USAGE,
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL,
            flag,
        ) {
            Ok(d) => d,
            Err(e) => {
                color.destroy(gpu);
                return Err(e);
            }
        };
        Ok(Multisampled {
            samples,
            color,
            depth,
        })
    }

    /// Bytes of device memory bound to the images.
    pub fn bytes(&self) -> u64 {
        self.color.bytes() + self.depth.bytes()
    }

    pub fn destroy(self, gpu: &Gpu) {
        self.depth.destroy(gpu);
        self.color.destroy(gpu);
    }
}

/// The sample-count flag for `samples`, if the device offers it for every
/// attachment an MSAA frame uses: the framebuffer limits and each format's
/// own sample counts.
pub fn check(gpu: &Gpu, samples: u32) -> GpuResult<vk::SampleCountFlags> {
    let missing = |what: String| GpuError::MissingFeature {
        device: gpu.info.name.clone(),
        what,
    };
    if !(2..=64).contains(&samples) || !samples.is_power_of_two() {
        return Err(missing(format!(
            "{samples}x multisampling (sample counts are powers of two, 2 to 64)"
        )));
    }
    let flag = vk::SampleCountFlags::from_raw(samples);
    let limits = gpu.info.sample_counts;
    let needs = [
        (
            "colour",
            "framebufferColorSampleCounts",
            limits.color,
            COLOR_FORMAT,
            COLOR_USAGE,
        ),
        (
            "depth",
            "framebufferDepthSampleCounts",
            limits.depth,
            DEPTH_FORMAT,
            DEPTH_USAGE,
        ),
        (
            "stencil",
            "framebufferStencilSampleCounts",
            limits.stencil,
            DEPTH_FORMAT,
            DEPTH_USAGE,
        ),
    ];
    for (what, limit_name, limit, format, usage) in needs {
        if !limit.contains(flag) {
            return Err(missing(format!(
                "{samples}x multisampled {what} attachments ({limit_name} is {limit:?})"
            )));
        }
        // SAFETY: a physical device of this instance; plain query.
        let queried = unsafe {
            gpu.instance.get_physical_device_image_format_properties(
                gpu.physical,
                format,
                vk::ImageType::TYPE_2D,
                vk::ImageTiling::OPTIMAL,
                usage,
                vk::ImageCreateFlags::empty(),
            )
        };
        let offered = match queried {
            Ok(props) => props.sample_counts,
            Err(vk::Result::ERROR_FORMAT_NOT_SUPPORTED) => vk::SampleCountFlags::empty(),
            Err(e) => return Err(e).vk("vkGetPhysicalDeviceImageFormatProperties"),
        };
        if !offered.contains(flag) {
            return Err(missing(format!(
                "{samples}x multisampled {format:?} {what} images (the format offers {offered:?})"
            )));
        }
    }
    Ok(flag)
}
