//! The one Vulkan context: instance, physical device, device, compute queue and allocator,
//! destroyed in reverse creation order after `device_wait_idle`; and the validation
//! layer's messages.

use std::ffi::{CStr, c_void};
use std::mem::ManuallyDrop;
use std::sync::Mutex;

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::device::{self, DeviceInfo, DeviceSelector};
use super::texels::TexelBuffers;
use super::vk_error;
use crate::error::Error;
use crate::units::human_bytes;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Validation-layer messages (warnings and errors) received so far.
static VALIDATION_MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Takes the validation-layer messages received so far.
pub fn take_validation_messages() -> Vec<String> {
    std::mem::take(
        &mut *VALIDATION_MESSAGES
            .lock()
            .unwrap_or_else(|e| e.into_inner()),
    )
}

/// How to create the context.
#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    pub device: Option<DeviceSelector>,
    /// Enable `VK_LAYER_KHRONOS_validation` when it is installed (also enabled by the
    /// environment variable `SPECULA_VALIDATION=1`).
    pub validation: bool,
    /// Treat the device's `maxStorageBufferRange` as at most this many bytes: renders as a
    /// smaller device would, to check that a scene fits one (and to test the limits).
    pub storage_buffer_limit: Option<u64>,
    /// Treat the device's `maxTexelBufferElements` as at most this many texels, likewise.
    pub texel_buffer_limit: Option<u64>,
    /// Treat the device as having at most this many bytes of device-local memory.
    pub device_memory_limit: Option<u64>,
    /// Upload through a staging buffer even where the device works in the host's memory,
    /// as on a discrete GPU (to test that path on lavapipe).
    pub staged_upload: bool,
    /// Read the scene's arrays through uniform texel buffers even where the device has
    /// the descriptors for storage ones (to test that path on lavapipe).
    pub uniform_texel_buffers: bool,
    /// Treat the device's `maxComputeWorkGroupCount[0]` as at most this many workgroups
    /// (at least one): the dispatches that cover a list, the trace kernel's rays and the
    /// Gouraud pass's vertices, are then sliced as on such a device, to test the slicing
    /// without lists of millions. Vulkan guarantees 65535; a render's tiles (at most 128
    /// workgroups a side) are dispatched whole whatever this says.
    pub dispatch_group_limit: Option<u32>,
}

/// The instance and its debug messenger, destroyed when dropped: the last thing a
/// [`Context`] drops, and what a failed creation unwinds to.
struct InstanceOwner {
    _entry: ash::Entry,
    instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

impl Drop for InstanceOwner {
    fn drop(&mut self) {
        // SAFETY: the device and everything made from it are gone (Context drops its
        // device before this field), so the instance has no children left.
        unsafe {
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// Owns every Vulkan object that lives as long as the renderer.
pub struct Context {
    pub info: DeviceInfo,
    pub(crate) device: ash::Device,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    pub(crate) timestamps: bool,
    pub(crate) allocator: ManuallyDrop<Allocator>,
    /// Whether validation was requested and the layer found.
    pub validation: bool,
    /// Whether uploads write the scene's buffers in place
    /// ([`DeviceInfo::shares_host_memory`]) rather than through a staging buffer.
    upload_in_place: bool,
    /// How the kernels read the scene's arrays.
    pub texel_buffers: TexelBuffers,
    /// Declared last: dropped after `Drop for Context` has destroyed the device.
    _owner: InstanceOwner,
}

/// Address space a Vulkan driver may need before its first pipeline is built: lavapipe
/// maps its JIT's and its threads' memory up front, and under a lower `RLIMIT_AS` it
/// crashes or hangs inside `vkCreateComputePipelines` instead of returning an error
/// (docs/performance.md has the floor measured). Refused first, with the numbers.
pub const MIN_ADDRESS_SPACE: u64 = 1536 << 20;

fn check_address_space() -> Result<(), Error> {
    match crate::memory::address_space_limit() {
        Some(limit) if limit < MIN_ADDRESS_SPACE => Err(Error::Gpu(format!(
            "the driver needs about {} of address space, and this process may map only {} (its RLIMIT_AS, `ulimit -v`)",
            human_bytes(MIN_ADDRESS_SPACE),
            human_bytes(limit)
        ))),
        _ => Ok(()),
    }
}

fn load_entry() -> Result<ash::Entry, Error> {
    check_address_space()?;
    // SAFETY: loading the Vulkan loader library runs its initialisers; the loader is
    // designed to be loaded this way and we keep `Entry` alive as long as any object.
    unsafe { ash::Entry::load() }.map_err(|e| {
        Error::Gpu(format!(
            "no Vulkan loader ({e}); install libvulkan1 and a driver such as mesa-vulkan-drivers"
        ))
    })
}

fn create_instance(entry: &ash::Entry, validation: bool) -> Result<(ash::Instance, bool), Error> {
    // SAFETY: plain query of the loader.
    let layers = unsafe { entry.enumerate_instance_layer_properties() }
        .map_err(vk_error("listing instance layers"))?;
    let has_layer = layers
        .iter()
        .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
    let validation = validation && has_layer;
    let app = vk::ApplicationInfo::default()
        .application_name(c"specula")
        .api_version(vk::API_VERSION_1_1);
    let layer_names = [VALIDATION_LAYER.as_ptr()];
    let extension_names = [ash::ext::debug_utils::NAME.as_ptr()];
    let mut info = vk::InstanceCreateInfo::default().application_info(&app);
    if validation {
        info = info
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&extension_names);
    }
    // SAFETY: `info` and everything it points to outlive the call.
    let instance = unsafe { entry.create_instance(&info, None) }
        .map_err(vk_error("creating the Vulkan instance"))?;
    Ok((instance, validation))
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data pointer whose message is a C string.
    let message = unsafe {
        data.as_ref()
            .and_then(|d| d.message_as_c_str())
            .map(|m| m.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    VALIDATION_MESSAGES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(format!("{severity:?}: {message}"));
    vk::FALSE
}

impl Context {
    pub fn new(options: &ContextOptions) -> Result<Context, Error> {
        let validation_wanted =
            options.validation || std::env::var("SPECULA_VALIDATION").is_ok_and(|v| v == "1");
        let entry = load_entry()?;
        let (instance, validation) = create_instance(&entry, validation_wanted)?;
        let mut owner = InstanceOwner {
            _entry: entry,
            instance,
            debug: None,
        };
        if validation {
            let loader = ash::ext::debug_utils::Instance::new(&owner._entry, &owner.instance);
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
                .pfn_user_callback(Some(debug_callback));
            // SAFETY: the callback is a plain function valid for the program's life.
            let messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .map_err(vk_error("creating the debug messenger"))?;
            owner.debug = Some((loader, messenger));
        }
        Self::with_instance(owner, validation, options)
    }

    fn with_instance(
        owner: InstanceOwner,
        validation: bool,
        options: &ContextOptions,
    ) -> Result<Context, Error> {
        let instance = &owner.instance;
        let chosen = device::choose(device::candidates(instance)?, options.device.as_ref())?;
        let (mut info, physical_device, queue_family, timestamps) = (
            chosen.info,
            chosen.physical_device,
            chosen.queue_family,
            chosen.timestamps,
        );
        if let Some(limit) = options.device_memory_limit {
            info.device_local_bytes = info.device_local_bytes.min(limit);
        }
        if let Some(limit) = options.storage_buffer_limit {
            info.max_storage_buffer_range = info
                .max_storage_buffer_range
                .min(limit.min(u32::MAX as u64) as u32);
        }
        if let Some(limit) = options.dispatch_group_limit {
            info.max_compute_work_group_count[0] =
                info.max_compute_work_group_count[0].min(limit.max(1));
        }
        if let Some(limit) = options.texel_buffer_limit {
            info.max_texel_buffer_elements = info
                .max_texel_buffer_elements
                .min(limit.min(u32::MAX as u64) as u32);
        }
        let priorities = [1.0];
        let queue_info = vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities);
        let device_info =
            vk::DeviceCreateInfo::default().queue_create_infos(std::slice::from_ref(&queue_info));
        // SAFETY: `device_info` and its pointers outlive the call.
        let device = unsafe { instance.create_device(physical_device, &device_info, None) }
            .map_err(vk_error("creating the device"))?;
        // SAFETY: queue 0 of a family we requested one queue from.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the device has no objects yet.
                unsafe { device.destroy_device(None) };
                return Err(Error::Gpu(format!("creating the memory allocator: {e}")));
            }
        };
        Ok(Context {
            upload_in_place: info.shares_host_memory() && !options.staged_upload,
            texel_buffers: if options.uniform_texel_buffers {
                TexelBuffers::Uniform
            } else {
                info.texel_buffers()
            },
            info,
            device,
            queue,
            queue_family,
            timestamps,
            allocator: ManuallyDrop::new(allocator),
            validation,
            _owner: owner,
        })
    }
}

/// Every Vulkan device with a compute queue, in enumeration order.
pub fn list_devices() -> Result<Vec<DeviceInfo>, Error> {
    let entry = load_entry()?;
    let (instance, _) = create_instance(&entry, false)?;
    let result = device::candidates(&instance).map(|c| c.into_iter().map(|c| c.info).collect());
    // SAFETY: nothing created from the instance is alive any more.
    unsafe { instance.destroy_instance(None) };
    result
}

impl Context {
    /// Whether uploads write the scene's buffers in place rather than through a staging
    /// buffer: where the device works in the host's memory, unless
    /// [`ContextOptions::staged_upload`] asked otherwise.
    pub fn uploads_in_place(&self) -> bool {
        self.upload_in_place
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: every resource made from the device was destroyed by value before the
        // context drops (buffers, pipelines and pools are never kept past a render); we wait
        // for the device, then destroy in reverse creation order.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
        }
        // `self._owner` drops next and destroys the instance.
    }
}
