//! Instance, device, queue and allocator: the one object every other GPU
//! module borrows.
//!
//! Headless: no surface or swapchain extension is ever requested.
//!
//! The validation layer is opt-in ([`GpuOptions::validation`]): it slows
//! every call, so a user's render should not pay for it unless asked
//! (`--validate`, `TRAZO_VALIDATION=1`). The tests always ask. When on, its
//! messages are counted so tests and the CLI can fail on any of them,
//! including the leak report the layer writes when the device is destroyed.

use std::ffi::{c_void, CStr};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::error::{GpuError, GpuResult, VkContext};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// The environment variable that turns the validation layer on.
pub const VALIDATION_ENV: &str = "TRAZO_VALIDATION";

/// How to make a [`Gpu`]. The default: no validation, the preferred device.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GpuOptions {
    /// Enable `VK_LAYER_KHRONOS_validation` and count its messages; making
    /// the `Gpu` fails with [`GpuError::NoValidationLayer`] where the layer
    /// is not installed.
    pub validation: bool,
    /// A substring of the device name (case-insensitive); `None` prefers a
    /// discrete GPU, then any Vulkan 1.3 device.
    pub device: Option<String>,
}

impl GpuOptions {
    /// From `TRAZO_DEVICE` (the device filter) and `TRAZO_VALIDATION`
    /// (`1`, `true`, `on`, `yes` turn validation on; unset, empty, `0`,
    /// `false`, `off`, `no` leave it off; anything else is an error).
    pub fn from_env() -> GpuResult<GpuOptions> {
        let validation = std::env::var(VALIDATION_ENV).ok();
        Ok(GpuOptions {
            validation: validation_setting(validation.as_deref())?,
            device: std::env::var("TRAZO_DEVICE").ok(),
        })
    }
}

/// Reads a `TRAZO_VALIDATION` value (`None`: unset).
pub fn validation_setting(value: Option<&str>) -> GpuResult<bool> {
    let Some(v) = value else {
        return Ok(false);
    };
    match v.trim().to_ascii_lowercase().as_str() {
        "1" | "true" | "on" | "yes" => Ok(true),
        "" | "0" | "false" | "off" | "no" => Ok(false),
        _ => Err(GpuError::Environment(format!(
            "{VALIDATION_ENV}: expected 1 (on) or 0 (off), got {v:?}"
        ))),
    }
}

/// Whether `VK_LAYER_KHRONOS_validation` is installed (loads the Vulkan
/// loader to ask).
pub fn validation_layer_installed() -> GpuResult<bool> {
    // SAFETY: loading the system Vulkan loader; no other precondition.
    let entry = unsafe { ash::Entry::load()? };
    layer_available(&entry, VALIDATION_LAYER)
}

/// Validation messages seen so far (warnings and errors only).
#[derive(Debug, Default)]
pub struct MessageCounter {
    count: AtomicU32,
}

impl MessageCounter {
    pub fn count(&self) -> u32 {
        self.count.load(Ordering::SeqCst)
    }
}

/// What the rest of the crate needs to know about the chosen device.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver_name: String,
    pub driver_info: String,
    pub max_image_dimension_2d: u32,
    pub max_viewport_dimensions: [u32; 2],
    pub viewport_bounds_range: [f32; 2],
    pub sub_pixel_precision_bits: u32,
    pub line_sub_pixel_precision_bits: u32,
    pub max_storage_buffer_range: u32,
    pub max_compute_work_group_count: [u32; 3],
    pub timestamp_period_ns: f32,
    pub timestamp_valid_bits: u32,
    pub buffer_copy_row_pitch_alignment: u64,
    pub shader_buffer_int64_atomics: bool,
    pub shader_float64: bool,
    /// Storage writes and atomics in fragment shaders (enabled when
    /// present: the pipeline's transparency layers use them).
    pub fragment_stores_and_atomics: bool,
    /// Whether the validation layer is on for this device.
    pub validation: bool,
    /// Whether it is installed (on or not).
    pub validation_installed: bool,
    /// Sample counts a framebuffer attachment may have (MSAA).
    pub sample_counts: SampleCounts,
}

/// The framebuffer sample-count limits: which counts an attachment of each
/// kind may have.
#[derive(Clone, Copy, Debug)]
pub struct SampleCounts {
    pub color: vk::SampleCountFlags,
    /// Integer colour attachments (the id image).
    pub integer_color: vk::SampleCountFlags,
    pub depth: vk::SampleCountFlags,
    pub stencil: vk::SampleCountFlags,
}

/// The Vulkan instance, device and allocator.
pub struct Gpu {
    _entry: ash::Entry,
    pub instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    messages: Arc<MessageCounter>,
    pub physical: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub info: DeviceInfo,
    pub pipeline_cache: vk::PipelineCache,
    allocator: ManuallyDrop<Mutex<Allocator>>,
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data; `user` is the counter the
    // messenger was created with, which outlives the messenger.
    let (message, counter) = unsafe {
        let msg = (*data)
            .message_as_c_str()
            .map(|m| m.to_string_lossy().into_owned());
        (msg.unwrap_or_default(), &*(user as *const MessageCounter))
    };
    if severity.intersects(
        vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
            | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
    ) {
        counter.count.fetch_add(1, Ordering::SeqCst);
        // Always on stderr (not through the logger, which may be off): the
        // CLI fails on any message and must show why.
        eprintln!("vulkan validation: {message}");
    } else {
        log::debug!("vulkan: {message}");
    }
    vk::FALSE
}

impl Gpu {
    /// Creates the instance and device as the environment says
    /// ([`GpuOptions::from_env`]): `TRAZO_DEVICE` picks the device, and
    /// validation is off unless `TRAZO_VALIDATION=1`.
    pub fn new() -> GpuResult<Gpu> {
        Gpu::with_options(&GpuOptions::from_env()?)
    }

    /// As [`Gpu::new`], with the device name filter given directly
    /// (`None`: prefer a discrete GPU, then any); validation still as
    /// `TRAZO_VALIDATION` says.
    pub fn with_device(wanted: Option<&str>) -> GpuResult<Gpu> {
        Gpu::with_options(&GpuOptions {
            device: wanted.map(str::to_string),
            ..GpuOptions::from_env()?
        })
    }

    /// Creates the instance and device as `options` say, ignoring the
    /// environment.
    pub fn with_options(options: &GpuOptions) -> GpuResult<Gpu> {
        // SAFETY: loading the system Vulkan loader; no other precondition.
        let entry = unsafe { ash::Entry::load()? };
        let installed = layer_available(&entry, VALIDATION_LAYER)?;
        if options.validation && !installed {
            return Err(GpuError::NoValidationLayer);
        }
        let validation = options.validation;
        let wanted = options.device.as_deref();
        let messages = Arc::new(MessageCounter::default());
        let instance = create_instance(&entry, validation)?;
        let debug = if validation {
            match create_messenger(&entry, &instance, &messages) {
                Ok(d) => Some(d),
                Err(e) => {
                    destroy_instance(&instance);
                    return Err(e);
                }
            }
        } else {
            None
        };
        match DeviceParts::new(&instance, (validation, installed), wanted) {
            Ok(parts) => Ok(Gpu {
                _entry: entry,
                instance,
                debug,
                messages,
                physical: parts.physical,
                device: parts.device,
                queue: parts.queue,
                queue_family: parts.queue_family,
                info: parts.info,
                pipeline_cache: parts.pipeline_cache,
                allocator: ManuallyDrop::new(Mutex::new(parts.allocator)),
            }),
            Err(e) => {
                if let Some((loader, messenger)) = debug {
                    // SAFETY: created from this instance; nothing else uses it.
                    unsafe { loader.destroy_debug_utils_messenger(messenger, None) };
                }
                destroy_instance(&instance);
                Err(e)
            }
        }
    }

    /// Validation messages (warnings and errors) seen since creation.
    pub fn validation_messages(&self) -> u32 {
        self.messages.count()
    }

    /// The counter itself, readable after the `Gpu` is dropped (leak reports
    /// arrive during device destruction).
    pub fn message_counter(&self) -> Arc<MessageCounter> {
        self.messages.clone()
    }

    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Blocks until the device has finished all submitted work.
    pub fn wait_idle(&self) -> GpuResult<()> {
        // SAFETY: a valid device.
        unsafe { self.device.device_wait_idle() }.vk("vkDeviceWaitIdle")
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        // SAFETY: reverse order of creation; waiting idle first means nothing
        // the GPU may still use is destroyed. The allocator goes before the
        // device, as gpu-allocator requires.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device
                .destroy_pipeline_cache(self.pipeline_cache, None);
            ManuallyDrop::drop(&mut self.allocator);
        }
        destroy_device(&self.device);
        if let Some((loader, messenger)) = self.debug.take() {
            // SAFETY: created from this instance; the device is gone.
            unsafe { loader.destroy_debug_utils_messenger(messenger, None) };
        }
        destroy_instance(&self.instance);
    }
}

/// Everything created from the instance, built as one fallible step so a
/// failure half way destroys what was made.
struct DeviceParts {
    physical: vk::PhysicalDevice,
    queue_family: u32,
    info: DeviceInfo,
    device: ash::Device,
    queue: vk::Queue,
    allocator: Allocator,
    pipeline_cache: vk::PipelineCache,
}

impl DeviceParts {
    /// `validation`: (on, installed).
    fn new(
        instance: &ash::Instance,
        validation: (bool, bool),
        wanted: Option<&str>,
    ) -> GpuResult<DeviceParts> {
        let (physical, queue_family) = pick_device(instance, wanted)?;
        let info = device_info(instance, physical, validation);
        let device = create_device(instance, physical, queue_family, &info)?;
        // SAFETY: queue family and index 0 were requested at device creation.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                destroy_device(&device);
                return Err(GpuError::Allocation {
                    name: "allocator".into(),
                    source,
                });
            }
        };
        // SAFETY: a valid device; an empty cache.
        let cache =
            unsafe { device.create_pipeline_cache(&vk::PipelineCacheCreateInfo::default(), None) };
        match cache.vk("vkCreatePipelineCache") {
            Ok(pipeline_cache) => Ok(DeviceParts {
                physical,
                queue_family,
                info,
                device,
                queue,
                allocator,
                pipeline_cache,
            }),
            Err(e) => {
                drop(allocator);
                destroy_device(&device);
                Err(e)
            }
        }
    }
}

fn layer_available(entry: &ash::Entry, layer: &CStr) -> GpuResult<bool> {
    // SAFETY: plain enumeration.
    let layers = unsafe { entry.enumerate_instance_layer_properties() }
        .vk("vkEnumerateInstanceLayerProperties")?;
    Ok(layers.iter().any(|l| l.layer_name_as_c_str() == Ok(layer)))
}

fn create_instance(entry: &ash::Entry, validation: bool) -> GpuResult<ash::Instance> {
    let app = vk::ApplicationInfo::default()
        .application_name(c"trazo")
        .engine_name(c"trazo")
        .api_version(vk::API_VERSION_1_3);
    let layers = if validation {
        vec![VALIDATION_LAYER.as_ptr()]
    } else {
        vec![]
    };
    let extensions = if validation {
        vec![ash::ext::debug_utils::NAME.as_ptr()]
    } else {
        vec![]
    };
    let info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions);
    // SAFETY: all pointers in `info` outlive the call.
    unsafe { entry.create_instance(&info, None) }.vk("vkCreateInstance")
}

fn destroy_instance(instance: &ash::Instance) {
    // SAFETY: every child object has been destroyed by the caller.
    unsafe { instance.destroy_instance(None) };
}

fn destroy_device(device: &ash::Device) {
    // SAFETY: every child object has been destroyed by the caller.
    unsafe { device.destroy_device(None) };
}

fn create_messenger(
    entry: &ash::Entry,
    instance: &ash::Instance,
    counter: &Arc<MessageCounter>,
) -> GpuResult<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)> {
    let loader = ash::ext::debug_utils::Instance::new(entry, instance);
    let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
        .user_data(Arc::as_ptr(counter) as *mut c_void);
    // SAFETY: the counter is kept alive by `Gpu` (and its Arc clones) for
    // longer than the messenger.
    let messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
        .vk("vkCreateDebugUtilsMessengerEXT")?;
    Ok((loader, messenger))
}

fn device_name(instance: &ash::Instance, physical: vk::PhysicalDevice) -> String {
    // SAFETY: a physical device enumerated from this instance.
    let props = unsafe { instance.get_physical_device_properties(physical) };
    props
        .device_name_as_c_str()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Picks a Vulkan 1.3 device with one graphics+compute queue family.
fn pick_device(
    instance: &ash::Instance,
    wanted: Option<&str>,
) -> GpuResult<(vk::PhysicalDevice, u32)> {
    // SAFETY: plain enumeration.
    let devices =
        unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    let mut candidates = Vec::new();
    let mut names = Vec::new();
    for physical in devices {
        // SAFETY: enumerated from this instance.
        let props = unsafe { instance.get_physical_device_properties(physical) };
        let name = device_name(instance, physical);
        names.push(name.clone());
        if props.api_version < vk::API_VERSION_1_3 {
            continue;
        }
        if let Some(w) = wanted {
            if !name.to_lowercase().contains(&w.to_lowercase()) {
                continue;
            }
        }
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
        let needed = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let Some(family) = families.iter().position(|f| f.queue_flags.contains(needed)) else {
            continue;
        };
        let rank = match props.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        };
        candidates.push((rank, physical, family as u32));
    }
    candidates.sort_by_key(|c| c.0);
    candidates.first().map(|c| (c.1, c.2)).ok_or_else(|| {
        let filter = wanted
            .map(|w| format!("matching TRAZO_DEVICE={w:?} "))
            .unwrap_or_default();
        GpuError::NoDevice(format!(
            "{filter}with a graphics+compute queue (found: {})",
            names.join(", ")
        ))
    })
}

fn device_info(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    (validation, validation_installed): (bool, bool),
) -> DeviceInfo {
    // Vulkan 1.2's properties hold the driver's name and the integer
    // attachments' sample counts.
    let mut driver = vk::PhysicalDeviceVulkan12Properties::default();
    let mut line = vk::PhysicalDeviceLineRasterizationPropertiesEXT::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut driver)
        .push_next(&mut line);
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12);
    // SAFETY: valid structure chains on stack.
    unsafe {
        instance.get_physical_device_properties2(physical, &mut props2);
        instance.get_physical_device_features2(physical, &mut features2);
    }
    let p = props2.properties;
    let l = p.limits;
    let shader_float64 = features2.features.shader_float64 == vk::TRUE;
    let fragment_stores_and_atomics = features2.features.fragment_stores_and_atomics == vk::TRUE;
    // SAFETY: enumerated from this instance.
    let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
    let timestamp_valid_bits = families
        .iter()
        .find(|f| {
            f.queue_flags
                .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
        })
        .map(|f| f.timestamp_valid_bits)
        .unwrap_or(0);
    DeviceInfo {
        name: device_name(instance, physical),
        device_type: p.device_type,
        api_version: p.api_version,
        driver_name: driver
            .driver_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        driver_info: driver
            .driver_info_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        max_image_dimension_2d: l.max_image_dimension2_d,
        max_viewport_dimensions: l.max_viewport_dimensions,
        viewport_bounds_range: l.viewport_bounds_range,
        sub_pixel_precision_bits: l.sub_pixel_precision_bits,
        line_sub_pixel_precision_bits: line.line_sub_pixel_precision_bits,
        max_storage_buffer_range: l.max_storage_buffer_range,
        max_compute_work_group_count: l.max_compute_work_group_count,
        timestamp_period_ns: l.timestamp_period,
        timestamp_valid_bits,
        buffer_copy_row_pitch_alignment: l.optimal_buffer_copy_row_pitch_alignment.max(4),
        shader_buffer_int64_atomics: f12.shader_buffer_int64_atomics == vk::TRUE,
        shader_float64,
        fragment_stores_and_atomics,
        validation,
        validation_installed,
        sample_counts: SampleCounts {
            color: l.framebuffer_color_sample_counts,
            integer_color: driver.framebuffer_integer_color_sample_counts,
            depth: l.framebuffer_depth_sample_counts,
            stencil: l.framebuffer_stencil_sample_counts,
        },
    }
}

fn create_device(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    queue_family: u32,
    info: &DeviceInfo,
) -> GpuResult<ash::Device> {
    let missing = |what: &str| GpuError::MissingFeature {
        device: info.name.clone(),
        what: what.into(),
    };
    // What the device has.
    let mut has_line = vk::PhysicalDeviceLineRasterizationFeaturesEXT::default();
    let mut has13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut has12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut has = vk::PhysicalDeviceFeatures2::default()
        .push_next(&mut has_line)
        .push_next(&mut has13)
        .push_next(&mut has12);
    // SAFETY: valid structure chain on stack.
    unsafe { instance.get_physical_device_features2(physical, &mut has) };
    let base = has.features;
    // SAFETY: plain enumeration.
    let extensions = unsafe { instance.enumerate_device_extension_properties(physical) }
        .vk("vkEnumerateDeviceExtensionProperties")?;
    let line_ext = ash::ext::line_rasterization::NAME;
    if !extensions
        .iter()
        .any(|e| e.extension_name_as_c_str() == Ok(line_ext))
    {
        return Err(missing("VK_EXT_line_rasterization"));
    }
    let checks = [
        (has13.synchronization2, "synchronization2"),
        (has13.dynamic_rendering, "dynamicRendering"),
        (has12.timeline_semaphore, "timelineSemaphore"),
        (has_line.bresenham_lines, "bresenhamLines"),
        (base.shader_int64, "shaderInt64"),
    ];
    for (present, name) in checks {
        if present != vk::TRUE {
            return Err(missing(name));
        }
    }
    // What we enable.
    let mut line = vk::PhysicalDeviceLineRasterizationFeaturesEXT::default().bresenham_lines(true);
    // maintenance4 relaxes interface matching, so a shader variant whose
    // fragment stage no longer reads an input (a scene without lights) is
    // not a validation warning.
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
        .synchronization2(true)
        .dynamic_rendering(true)
        .maintenance4(has13.maintenance4 == vk::TRUE);
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default()
        .timeline_semaphore(true)
        .shader_buffer_int64_atomics(has12.shader_buffer_int64_atomics == vk::TRUE);
    // f64 lets the compute path reproduce fused f32 depth arithmetic exactly.
    let features = vk::PhysicalDeviceFeatures::default()
        .shader_int64(true)
        .shader_float64(base.shader_float64 == vk::TRUE)
        .fragment_stores_and_atomics(base.fragment_stores_and_atomics == vk::TRUE);
    let priorities = [1.0f32];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(queue_family)
        .queue_priorities(&priorities)];
    let ext_names = [line_ext.as_ptr()];
    let create = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .enabled_extension_names(&ext_names)
        .enabled_features(&features)
        .push_next(&mut line)
        .push_next(&mut f13)
        .push_next(&mut f12);
    // SAFETY: every pointer in `create` outlives the call.
    unsafe { instance.create_device(physical, &create, None) }.vk("vkCreateDevice")
}
