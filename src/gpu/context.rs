//! The one Vulkan context: instance, physical device, device, compute queue and allocator,
//! destroyed in reverse creation order after `device_wait_idle`.

use std::ffi::{CStr, c_void};
use std::mem::ManuallyDrop;
use std::sync::Mutex;

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::pipeline::{TexelBuffers, texel_binding_count, texel_format};
use super::vk_error;
use crate::error::Error;
use crate::layout::BINDING_COUNT;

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

/// Which device to use: an index into `specula devices`' list, or a (case-insensitive)
/// substring of its name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DeviceSelector {
    Index(usize),
    Name(String),
}

impl std::str::FromStr for DeviceSelector {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.parse() {
            Ok(i) => DeviceSelector::Index(i),
            Err(_) => DeviceSelector::Name(s.to_string()),
        })
    }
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

/// What `specula devices` shows of a device.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub device_type: String,
    pub driver: String,
    pub api_version: String,
    pub max_storage_buffer_range: u32,
    pub max_texel_buffer_elements: u32,
    pub max_compute_work_group_count: [u32; 3],
    pub max_compute_work_group_invocations: u32,
    pub max_push_constants_size: u32,
    pub min_storage_buffer_offset_alignment: u64,
    pub subgroup_size: u32,
    pub timestamp_period_ns: f32,
    pub device_local_bytes: u64,
    /// Whether the device can bind the scene's arrays as storage texel buffers
    /// ([`TexelBuffers::Storage`]): enough storage image descriptors a stage and a set,
    /// and both texel formats usable so.
    pub storage_texel_buffers: bool,
    /// Lower is preferred: discrete, integrated, virtual, CPU, other.
    rank: u32,
}

impl DeviceInfo {
    /// Whether the device is a Vulkan implementation on the host's processor (lavapipe).
    /// The CPU backend outruns it on the same cores, so `auto` does not pick it.
    pub fn is_cpu(&self) -> bool {
        self.device_type == "CPU"
    }

    /// Whether the device works in the host's own memory (lavapipe): the host then
    /// writes the scene's buffers in place rather than through a staging copy, which
    /// would hold the scene in memory twice more. Integrated GPUs may too, but where
    /// their device-local heap is a small carve-out the allocator would fall back to
    /// slower memory, so they keep the staging copy until measured.
    pub fn shares_host_memory(&self) -> bool {
        self.is_cpu()
    }

    /// How the kernels read the scene's arrays on this device, unless told otherwise
    /// ([`ContextOptions::uniform_texel_buffers`]).
    pub fn texel_buffers(&self) -> TexelBuffers {
        if self.storage_texel_buffers {
            TexelBuffers::Storage
        } else {
            TexelBuffers::Uniform
        }
    }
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

fn load_entry() -> Result<ash::Entry, Error> {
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

fn describe(instance: &ash::Instance, index: usize, pd: vk::PhysicalDevice) -> DeviceInfo {
    // SAFETY: `pd` came from this instance's enumeration.
    let props = unsafe { instance.get_physical_device_properties(pd) };
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
    // SAFETY: Vulkan 1.1 core query into structures we own.
    unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
    let driver = if props.api_version >= vk::API_VERSION_1_2 {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        // SAFETY: the device reports Vulkan 1.2, where driver properties are core.
        unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
        let name = driver
            .driver_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned());
        let info = driver
            .driver_info_as_c_str()
            .map(|s| s.to_string_lossy().into_owned());
        match (name, info) {
            (Ok(n), Ok(i)) if !i.is_empty() => format!("{n} {i}"),
            (Ok(n), _) => n,
            _ => String::from("unknown"),
        }
    } else {
        format!("driver version {:#x}", props.driver_version)
    };
    // SAFETY: as above.
    let memory = unsafe { instance.get_physical_device_memory_properties(pd) };
    let device_local_bytes = memory.memory_heaps[..memory.memory_heap_count as usize]
        .iter()
        .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
        .map(|h| h.size)
        .sum();
    let (device_type, rank) = match props.device_type {
        vk::PhysicalDeviceType::DISCRETE_GPU => ("discrete GPU", 0),
        vk::PhysicalDeviceType::INTEGRATED_GPU => ("integrated GPU", 1),
        vk::PhysicalDeviceType::VIRTUAL_GPU => ("virtual GPU", 2),
        vk::PhysicalDeviceType::CPU => ("CPU", 3),
        _ => ("other", 4),
    };
    let v = props.api_version;
    DeviceInfo {
        index,
        name: props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        device_type: device_type.to_string(),
        driver,
        api_version: format!(
            "{}.{}.{}",
            vk::api_version_major(v),
            vk::api_version_minor(v),
            vk::api_version_patch(v)
        ),
        max_storage_buffer_range: props.limits.max_storage_buffer_range,
        max_texel_buffer_elements: props.limits.max_texel_buffer_elements,
        max_compute_work_group_count: props.limits.max_compute_work_group_count,
        max_compute_work_group_invocations: props.limits.max_compute_work_group_invocations,
        max_push_constants_size: props.limits.max_push_constants_size,
        min_storage_buffer_offset_alignment: props.limits.min_storage_buffer_offset_alignment,
        subgroup_size: subgroup.subgroup_size,
        timestamp_period_ns: props.limits.timestamp_period,
        device_local_bytes,
        storage_texel_buffers: storage_texel_buffers(instance, pd, &props.limits),
        rank,
    }
}

/// Whether the device can bind every texel binding as a storage texel buffer.
fn storage_texel_buffers(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    limits: &vk::PhysicalDeviceLimits,
) -> bool {
    let needed = texel_binding_count();
    let formats_usable = (0..BINDING_COUNT).filter_map(texel_format).all(|format| {
        // SAFETY: `pd` came from this instance's enumeration.
        let props = unsafe { instance.get_physical_device_format_properties(pd, format) };
        props
            .buffer_features
            .contains(vk::FormatFeatureFlags::STORAGE_TEXEL_BUFFER)
    });
    limits.max_per_stage_descriptor_storage_images >= needed
        && limits.max_descriptor_set_storage_images >= needed
        && formats_usable
}

fn compute_queue_family(instance: &ash::Instance, pd: vk::PhysicalDevice) -> Option<(u32, bool)> {
    // SAFETY: `pd` came from this instance's enumeration.
    let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
    families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
        .map(|i| (i as u32, families[i].timestamp_valid_bits > 0))
}

/// Every Vulkan device with a compute queue, in enumeration order.
pub fn list_devices() -> Result<Vec<DeviceInfo>, Error> {
    let entry = load_entry()?;
    let (instance, _) = create_instance(&entry, false)?;
    // SAFETY: plain enumeration on a live instance.
    let result = unsafe { instance.enumerate_physical_devices() }
        .map_err(vk_error("listing devices"))
        .map(|pds| {
            pds.iter()
                .enumerate()
                .filter(|(_, pd)| compute_queue_family(&instance, **pd).is_some())
                .map(|(i, pd)| describe(&instance, i, *pd))
                .collect()
        });
    // SAFETY: nothing created from the instance is alive any more.
    unsafe { instance.destroy_instance(None) };
    result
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
        // SAFETY: plain enumeration on a live instance.
        let pds = unsafe { instance.enumerate_physical_devices() }
            .map_err(vk_error("listing devices"))?;
        let mut candidates: Vec<(DeviceInfo, vk::PhysicalDevice, u32, bool)> = pds
            .iter()
            .enumerate()
            .filter_map(|(i, &pd)| {
                let (family, timestamps) = compute_queue_family(instance, pd)?;
                Some((describe(instance, i, pd), pd, family, timestamps))
            })
            .collect();
        if candidates.is_empty() {
            return Err(Error::Gpu(
                "no Vulkan device with a compute queue (install mesa-vulkan-drivers for lavapipe)"
                    .into(),
            ));
        }
        let chosen = match &options.device {
            None => {
                candidates.sort_by_key(|c| (c.0.rank, c.0.index));
                0
            }
            Some(DeviceSelector::Index(i)) => candidates
                .iter()
                .position(|c| c.0.index == *i)
                .ok_or_else(|| {
                    Error::Gpu(format!(
                        "--device {i}: no such device ({} found; see `specula devices`)",
                        pds.len()
                    ))
                })?,
            Some(DeviceSelector::Name(name)) => {
                let lower = name.to_lowercase();
                candidates
                    .iter()
                    .position(|c| c.0.name.to_lowercase().contains(&lower))
                    .ok_or_else(|| {
                        Error::Gpu(format!(
                            "--device {name}: no device name contains it (see `specula devices`)"
                        ))
                    })?
            }
        };
        let (mut info, physical_device, queue_family, timestamps) = candidates.swap_remove(chosen);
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
