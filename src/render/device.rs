//! The second layer: the physical device (a real GPU when there is one, lavapipe otherwise),
//! the logical device with one graphics queue, the depth format, and the gpu-allocator
//! `Allocator` every buffer and image of [`super::resources`] takes its memory from.

use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, Allocator, AllocatorCreateDesc};

use super::core::Core;
use super::NO_DEVICE;
use crate::error::{Error, Result};

/// Device, queue and allocator; shared (`Arc`) by every [`super::owned::Owned`] made from it,
/// so it drops after all of them. Its fields drop in order: the allocator (its memory blocks)
/// while the device exists, then the device, then this device's hold on the [`Core`].
pub struct Device {
    allocator: Mutex<Allocator>,
    /// VK_KHR_swapchain's functions, on a device made for a window.
    swapchain: Option<ash::khr::swapchain::Device>,
    pub raw: LogicalDevice,
    pub physical_device: vk::PhysicalDevice,
    pub name: String,
    pub queue_family: u32,
    pub queue: vk::Queue,
    pub depth_format: vk::Format,
    pub core: Arc<Core>,
}

/// The logical device, destroyed when it drops; read as the `ash::Device` it holds.
pub struct LogicalDevice(ash::Device);

impl std::ops::Deref for LogicalDevice {
    type Target = ash::Device;

    fn deref(&self) -> &ash::Device {
        &self.0
    }
}

impl Drop for LogicalDevice {
    fn drop(&mut self) {
        // SAFETY: every object made from the device is gone (its owners hold the `Device`
        // this is a field of) and the allocator, declared before, has freed its memory.
        unsafe { self.0.destroy_device(None) }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: plain Vulkan call; the fields (allocator, then device) drop after it.
        let _ = unsafe { self.raw.device_wait_idle() };
    }
}

/// A device with a graphics queue family that can do what was asked.
struct Candidate {
    physical_device: vk::PhysicalDevice,
    queue_family: u32,
    name: String,
    preference: u32,
}

/// Whether a queue family of a physical device can present to the window's surface.
pub type CanPresent<'a> = &'a dyn Fn(vk::PhysicalDevice, u32) -> bool;

impl Device {
    /// Picks a device with a graphics queue and creates it. For a window, `can_present` says
    /// which queue families can present to its surface, and the device gets VK_KHR_swapchain;
    /// `None` makes a device for offscreen pictures.
    pub fn new(core: Arc<Core>, can_present: Option<CanPresent<'_>>) -> Result<Arc<Device>> {
        let chosen = choose_physical_device(&core, can_present)?;
        let raw = LogicalDevice(create_logical_device(
            &core,
            &chosen,
            can_present.is_some(),
        )?);
        // SAFETY: the family and index were requested when the device was made.
        let queue = unsafe { raw.get_device_queue(chosen.queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: core.instance().clone(),
            device: raw.0.clone(),
            physical_device: chosen.physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| allocation_failed("the allocator", &e))?;
        let swapchain = can_present
            .is_some()
            .then(|| ash::khr::swapchain::Device::new(core.instance(), &raw));
        Ok(Arc::new(Device {
            allocator: Mutex::new(allocator),
            swapchain,
            depth_format: depth_format(&core, chosen.physical_device),
            raw,
            physical_device: chosen.physical_device,
            name: chosen.name,
            queue_family: chosen.queue_family,
            queue,
            core,
        }))
    }

    /// VK_KHR_swapchain's functions.
    ///
    /// # Panics
    /// On a device made without a surface: only a window target makes swapchains.
    pub fn swapchain_functions(&self) -> &ash::khr::swapchain::Device {
        self.swapchain
            .as_ref()
            .expect("swapchains are made only by a device made for a window")
    }

    /// Waits until the device has finished all submitted work.
    pub fn wait_idle(&self) -> Result<()> {
        // SAFETY: plain Vulkan call.
        unsafe { self.raw.device_wait_idle() }.map_err(Error::vulkan("waiting for the device"))
    }

    fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A panic while the lock was held left the allocator itself consistent: every
        // allocator call completes or fails as a whole.
        self.allocator
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Memory for `desc` from the allocator, named for its error.
    pub fn allocate(&self, desc: &AllocationCreateDesc<'_>) -> Result<Allocation> {
        self.allocator()
            .allocate(desc)
            .map_err(|e| allocation_failed(desc.name, &e))
    }

    /// Gives memory back to the allocator (its buffer or image destroyed before).
    pub fn free(&self, allocation: Allocation) {
        // Freeing fails only for memory of another allocator, which the owners never hold.
        let _ = self.allocator().free(allocation);
    }
}

fn allocation_failed(what: &str, err: &gpu_allocator::AllocationError) -> Error {
    Error::Allocation {
        what: what.to_string(),
        message: err.to_string(),
    }
}

/// How much a device type is preferred: a real GPU first, the CPU (lavapipe) last.
fn preference(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 4,
        _ => 3,
    }
}

/// The most preferred device with a graphics queue family (that can present, for a window).
fn choose_physical_device(core: &Core, can_present: Option<CanPresent<'_>>) -> Result<Candidate> {
    let instance = core.instance();
    // SAFETY: plain Vulkan query.
    let devices = unsafe { instance.enumerate_physical_devices() }
        .map_err(Error::vulkan("listing Vulkan devices"))?;
    let mut candidates: Vec<Candidate> = Vec::new();
    for physical_device in devices {
        // SAFETY: plain Vulkan queries on a handle the instance returned.
        let (properties, families) = unsafe {
            (
                instance.get_physical_device_properties(physical_device),
                instance.get_physical_device_queue_family_properties(physical_device),
            )
        };
        let family = families.iter().enumerate().position(|(index, f)| {
            f.queue_flags.contains(vk::QueueFlags::GRAPHICS)
                && can_present.is_none_or(|can| can(physical_device, index as u32))
        });
        if let Some(family) = family {
            candidates.push(Candidate {
                physical_device,
                queue_family: family as u32,
                name: properties
                    .device_name_as_c_str()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                preference: preference(properties.device_type),
            });
        }
    }
    candidates
        .into_iter()
        .min_by_key(|c| c.preference)
        .ok_or_else(|| Error::NoDevice(NO_DEVICE.into()))
}

fn create_logical_device(core: &Core, chosen: &Candidate, swapchain: bool) -> Result<ash::Device> {
    let priorities = [1.0f32];
    let queue_info = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(chosen.queue_family)
        .queue_priorities(&priorities)];
    let extensions = if swapchain {
        vec![ash::khr::swapchain::NAME.as_ptr()]
    } else {
        Vec::new()
    };
    let device_info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queue_info)
        .enabled_extension_names(&extensions);
    // SAFETY: plain Vulkan call; the infos outlive it.
    unsafe {
        core.instance()
            .create_device(chosen.physical_device, &device_info, None)
    }
    .map_err(Error::vulkan("creating the Vulkan device"))
}

/// The first depth format the device can attach, most precise first.
fn depth_format(core: &Core, physical_device: vk::PhysicalDevice) -> vk::Format {
    [
        vk::Format::D32_SFLOAT,
        vk::Format::X8_D24_UNORM_PACK32,
        vk::Format::D16_UNORM,
    ]
    .into_iter()
    .find(|&format| {
        // SAFETY: plain Vulkan query.
        let props = unsafe {
            core.instance()
                .get_physical_device_format_properties(physical_device, format)
        };
        props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
    })
    .unwrap_or(vk::Format::D16_UNORM)
}
