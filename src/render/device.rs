//! The second layer: the physical device (a real GPU when there is one, lavapipe otherwise),
//! the logical device with one graphics queue, a command pool and the gpu-allocator
//! `Allocator`; plus the buffer and image wrappers every later layer allocates through.

use std::mem::ManuallyDrop;

use ash::vk;
use gpu_allocator::vulkan::{
    Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc,
};
use gpu_allocator::MemoryLocation;

use super::core::Core;
use super::{allocation_error, vk_error, NO_DEVICE};
use crate::error::{Error, Result};

/// Device, queue and allocator. Owned after [`Core`] by every holder, so it drops first.
pub struct Base {
    pub physical_device: vk::PhysicalDevice,
    pub device_name: String,
    pub device: ash::Device,
    pub queue_family: u32,
    pub queue: vk::Queue,
    pub command_pool: vk::CommandPool,
    pub depth_format: vk::Format,
    /// Dropped by hand before the device is destroyed (STYLE guideline 2).
    pub allocator: ManuallyDrop<Allocator>,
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

impl Base {
    /// Picks a device with a graphics queue (that can also present, when `can_present` says
    /// so for a window surface) and creates it; `swapchain` enables VK_KHR_swapchain.
    pub fn new(
        core: &Core,
        swapchain: bool,
        can_present: &dyn Fn(vk::PhysicalDevice, u32) -> bool,
    ) -> Result<Base> {
        let instance = &core.instance;
        // SAFETY: plain Vulkan query.
        let devices = unsafe { instance.enumerate_physical_devices() }
            .map_err(vk_error("listing Vulkan devices"))?;
        let mut candidates: Vec<(u32, vk::PhysicalDevice, u32, String)> = Vec::new();
        for physical in devices {
            // SAFETY: plain Vulkan queries on a handle the instance returned.
            let (properties, families) = unsafe {
                (
                    instance.get_physical_device_properties(physical),
                    instance.get_physical_device_queue_family_properties(physical),
                )
            };
            let family = families.iter().enumerate().position(|(index, f)| {
                f.queue_flags.contains(vk::QueueFlags::GRAPHICS)
                    && can_present(physical, index as u32)
            });
            if let Some(family) = family {
                let name = properties
                    .device_name_as_c_str()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                candidates.push((
                    preference(properties.device_type),
                    physical,
                    family as u32,
                    name,
                ));
            }
        }
        candidates.sort_by_key(|c| c.0);
        let (_, physical_device, queue_family, device_name) = candidates
            .into_iter()
            .next()
            .ok_or_else(|| Error::NoDevice(NO_DEVICE.into()))?;

        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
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
        let device = unsafe { instance.create_device(physical_device, &device_info, None) }
            .map_err(vk_error("creating the Vulkan device"))?;
        // SAFETY: the family and index were requested in device_info.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: plain Vulkan call.
        let command_pool = match unsafe { device.create_command_pool(&pool_info, None) } {
            Ok(pool) => pool,
            Err(e) => {
                // SAFETY: nothing else was made from the device.
                unsafe { device.destroy_device(None) };
                return Err(vk_error("creating a command pool")(e));
            }
        };
        let depth_format = [
            vk::Format::D32_SFLOAT,
            vk::Format::X8_D24_UNORM_PACK32,
            vk::Format::D16_UNORM,
        ]
        .into_iter()
        .find(|&format| {
            // SAFETY: plain Vulkan query.
            let props =
                unsafe { instance.get_physical_device_format_properties(physical_device, format) };
            props
                .optimal_tiling_features
                .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
        })
        .unwrap_or(vk::Format::D16_UNORM);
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
                // SAFETY: only the pool was made from the device.
                unsafe {
                    device.destroy_command_pool(command_pool, None);
                    device.destroy_device(None);
                }
                return Err(allocation_error("the allocator")(e));
            }
        };
        Ok(Base {
            physical_device,
            device_name,
            device,
            queue_family,
            queue,
            command_pool,
            depth_format,
            allocator: ManuallyDrop::new(allocator),
        })
    }

    /// Creates a buffer with its own named allocation.
    pub fn create_buffer(
        &mut self,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<GpuBuffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: plain Vulkan call.
        let buffer = unsafe { self.device.create_buffer(&info, None) }
            .map_err(vk_error("creating a buffer"))?;
        // SAFETY: plain Vulkan query on the buffer just made.
        let requirements = unsafe { self.device.get_buffer_memory_requirements(buffer) };
        let allocation = self
            .allocator
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| {
                // SAFETY: the buffer is unused.
                unsafe { self.device.destroy_buffer(buffer, None) };
                allocation_error(name)(e)
            })?;
        // SAFETY: plain Vulkan call; the allocation satisfies the buffer's requirements.
        let bound = unsafe {
            self.device
                .bind_buffer_memory(buffer, allocation.memory(), allocation.offset())
        };
        if let Err(e) = bound {
            // SAFETY: the buffer is unused.
            unsafe { self.device.destroy_buffer(buffer, None) };
            let _ = self.allocator.free(allocation);
            return Err(vk_error("binding buffer memory")(e));
        }
        Ok(GpuBuffer {
            buffer,
            size,
            allocation: Some(allocation),
        })
    }

    /// Creates a 2D image (one mip, one layer, optimal tiling, one sample) and a view of it.
    pub fn create_image(
        &mut self,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Result<GpuImage> {
        self.create_image_multisampled(
            name,
            extent,
            format,
            vk::SampleCountFlags::TYPE_1,
            usage,
            aspect,
        )
    }

    /// Creates a 2D image of `samples` samples per pixel (one mip, one layer, optimal
    /// tiling) and a view of it, its memory from the allocator.
    pub fn create_image_multisampled(
        &mut self,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
        samples: vk::SampleCountFlags,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Result<GpuImage> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: plain Vulkan call.
        let image = unsafe { self.device.create_image(&info, None) }
            .map_err(vk_error("creating an image"))?;
        // SAFETY: plain Vulkan query.
        let requirements = unsafe { self.device.get_image_memory_requirements(image) };
        let memory = self
            .allocator
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(allocation_error(name));
        let memory = match memory {
            Ok(memory) => memory,
            Err(e) => {
                // SAFETY: the image is unused.
                unsafe { self.device.destroy_image(image, None) };
                return Err(e);
            }
        };
        // SAFETY: plain Vulkan calls; the memory handle is only bound to this image, which
        // `GpuImage::destroy` destroys before the allocation is freed.
        let view = unsafe {
            self.device
                .bind_image_memory(image, memory.memory(), memory.offset())
                .map_err(vk_error("binding image memory"))
                .and_then(|()| {
                    self.device
                        .create_image_view(
                            &vk::ImageViewCreateInfo::default()
                                .image(image)
                                .view_type(vk::ImageViewType::TYPE_2D)
                                .format(format)
                                .subresource_range(subresource_range(aspect)),
                            None,
                        )
                        .map_err(vk_error("creating an image view"))
                })
        };
        let view = match view {
            Ok(view) => view,
            Err(e) => {
                // SAFETY: the image is unused.
                unsafe { self.device.destroy_image(image, None) };
                let _ = self.allocator.free(memory);
                return Err(e);
            }
        };
        Ok(GpuImage {
            image,
            view,
            memory: Some(memory),
        })
    }
}

impl Drop for Base {
    fn drop(&mut self) {
        // SAFETY: every holder destroys the objects made from this device before dropping
        // Base, after waiting for the device to be idle; the allocator goes before the device.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_command_pool(self.command_pool, None);
            self.device.destroy_device(None);
        }
    }
}

/// The whole of one mip level and layer of an image.
pub fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A buffer and its memory.
pub struct GpuBuffer {
    pub buffer: vk::Buffer,
    pub size: u64,
    pub allocation: Option<Allocation>,
}

impl GpuBuffer {
    /// No buffer (destroying it is a no-op).
    pub fn null() -> GpuBuffer {
        GpuBuffer {
            buffer: vk::Buffer::null(),
            size: 0,
            allocation: None,
        }
    }

    /// The persistently mapped bytes (host-visible buffers only). gpu-allocator gives
    /// `CpuToGpu` and `GpuToCpu` memory that is HOST_COHERENT, so writes need no flush and
    /// reads after a fence wait need no invalidate.
    pub fn mapped_mut(&mut self) -> Option<&mut [u8]> {
        let size = self.size as usize;
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .map(|s| &mut s[..size])
    }

    /// # Safety
    /// The device must no longer use the buffer.
    pub unsafe fn destroy(&mut self, base: &mut Base) {
        if let Some(allocation) = self.allocation.take() {
            // SAFETY: plain Vulkan call; the caller guarantees the buffer is unused.
            unsafe { base.device.destroy_buffer(self.buffer, None) };
            let _ = base.allocator.free(allocation);
        }
    }
}

/// An image, its view and its memory.
pub struct GpuImage {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub memory: Option<Allocation>,
}

impl GpuImage {
    /// No image (destroying it is a no-op).
    pub fn null() -> GpuImage {
        GpuImage {
            image: vk::Image::null(),
            view: vk::ImageView::null(),
            memory: None,
        }
    }

    /// # Safety
    /// The device must no longer use the image.
    pub unsafe fn destroy(&mut self, base: &mut Base) {
        if let Some(memory) = self.memory.take() {
            // SAFETY: plain Vulkan calls; the caller guarantees the image is unused.
            unsafe {
                base.device.destroy_image_view(self.view, None);
                base.device.destroy_image(self.image, None);
            }
            let _ = base.allocator.free(memory);
        }
    }
}
