//! The Vulkan devices: what `specula devices` shows of each, and which one a renderer
//! takes.

use ash::vk;

use super::texels::{self, TexelBuffers};
use crate::error::Error;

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

impl std::fmt::Display for DeviceSelector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DeviceSelector::Index(i) => write!(f, "{i}"),
            DeviceSelector::Name(name) => f.write_str(name),
        }
    }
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
    /// ([`ContextOptions::uniform_texel_buffers`](super::ContextOptions)).
    pub fn texel_buffers(&self) -> TexelBuffers {
        if self.storage_texel_buffers {
            TexelBuffers::Storage
        } else {
            TexelBuffers::Uniform
        }
    }
}

/// A device that can run the kernels: its description, handle, and compute queue family
/// (with whether the family writes timestamps).
pub(super) struct Candidate {
    pub info: DeviceInfo,
    pub physical_device: vk::PhysicalDevice,
    pub queue_family: u32,
    pub timestamps: bool,
}

/// Every device of `instance` with a compute queue, in enumeration order.
pub(super) fn candidates(instance: &ash::Instance) -> Result<Vec<Candidate>, Error> {
    // SAFETY: plain enumeration on a live instance.
    let devices = unsafe { instance.enumerate_physical_devices() }
        .map_err(super::vk_error("listing devices"))?;
    Ok(devices
        .iter()
        .enumerate()
        .filter_map(|(index, &physical_device)| {
            let (queue_family, timestamps) = compute_queue_family(instance, physical_device)?;
            Some(Candidate {
                info: describe(instance, index, physical_device),
                physical_device,
                queue_family,
                timestamps,
            })
        })
        .collect())
}

/// The candidate `selector` names, or the preferred one (a discrete GPU before an
/// integrated one, before a CPU implementation).
pub(super) fn choose(
    mut candidates: Vec<Candidate>,
    selector: Option<&DeviceSelector>,
) -> Result<Candidate, Error> {
    if candidates.is_empty() {
        return Err(Error::Gpu(
            "no Vulkan device with a compute queue (install mesa-vulkan-drivers for lavapipe)"
                .into(),
        ));
    }
    let chosen = match selector {
        None => {
            candidates.sort_by_key(|c| (c.info.rank, c.info.index));
            Some(0)
        }
        Some(DeviceSelector::Index(i)) => candidates.iter().position(|c| c.info.index == *i),
        Some(DeviceSelector::Name(name)) => {
            let lower = name.to_lowercase();
            candidates
                .iter()
                .position(|c| c.info.name.to_lowercase().contains(&lower))
        }
    };
    match (chosen, selector) {
        (Some(i), _) => Ok(candidates.swap_remove(i)),
        (None, selector) => Err(Error::NoSuchDevice {
            wanted: selector.map_or_else(String::new, |s| s.to_string()),
            found: candidates.len(),
        }),
    }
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
    let needed = texels::texel_binding_count();
    let formats_usable = texels::texel_formats().all(|format| {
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
