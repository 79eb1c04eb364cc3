//! Buffers and images with their memory (kajiya style: every allocation named, each described
//! by a value). Each holds its handles in [`Owned`] guards and its memory in a [`Memory`],
//! declared after them, so what is bound to memory is destroyed before the memory is freed.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::Device;
use super::owned::{Memory, Owned};
use crate::error::{Error, Result};

/// A buffer and its memory.
pub struct GpuBuffer {
    buffer: Owned<vk::Buffer>,
    memory: Memory,
    size: u64,
}

impl GpuBuffer {
    /// A buffer of `size` bytes with its own allocation named `name`.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<GpuBuffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: plain Vulkan call, made from `device`.
        let buffer = unsafe {
            Owned::create(device, "creating a buffer", |raw| {
                raw.create_buffer(&info, None)
            })
        }?;
        // SAFETY: plain Vulkan query on the buffer just made.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(buffer.handle()) };
        let memory = bound_memory(
            device,
            name,
            requirements,
            location,
            true,
            |memory, offset| {
                // SAFETY: plain Vulkan call; the memory satisfies the buffer's requirements.
                unsafe {
                    device
                        .raw
                        .bind_buffer_memory(buffer.handle(), memory, offset)
                }
                .map_err(Error::vulkan("binding buffer memory"))
            },
        )?;
        Ok(GpuBuffer {
            buffer,
            memory,
            size,
        })
    }

    /// A host-visible buffer holding `bytes`, written once here (index buffers, texture
    /// coordinates, uniform blocks: data that does not change).
    pub fn with_bytes(
        device: &Arc<Device>,
        name: &str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<GpuBuffer> {
        let mut buffer = GpuBuffer::new(
            device,
            name,
            bytes.len() as u64,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        buffer.mapped_mut()[..bytes.len()].copy_from_slice(bytes);
        Ok(buffer)
    }

    pub fn handle(&self) -> vk::Buffer {
        self.buffer.handle()
    }

    /// The persistently mapped bytes, `size` of them.
    ///
    /// # Panics
    /// If the buffer is not host-visible (every caller's buffer is, by its `location`).
    pub fn mapped_mut(&mut self) -> &mut [u8] {
        let size = self.size as usize;
        let bytes = self
            .memory
            .mapped_mut()
            .expect("a host-visible buffer is persistently mapped");
        &mut bytes[..size]
    }
}

/// What a 2D image is made as: one layer, optimal tiling, memory on the GPU.
pub struct ImageDesc<'a> {
    /// The allocation's name.
    pub name: &'a str,
    pub extent: vk::Extent2D,
    pub format: vk::Format,
    pub samples: vk::SampleCountFlags,
    pub usage: vk::ImageUsageFlags,
    /// What the view sees (colour or depth).
    pub aspect: vk::ImageAspectFlags,
    /// Mip levels: 1 for the attachments, a texture's whole chain.
    pub mip_levels: u32,
}

/// An image, a view of all of it, and its memory; dropped in that order.
pub struct GpuImage {
    view: Owned<vk::ImageView>,
    image: Owned<vk::Image>,
    _memory: Memory,
}

impl GpuImage {
    pub fn new(device: &Arc<Device>, desc: &ImageDesc<'_>) -> Result<GpuImage> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.extent.width,
                height: desc.extent.height,
                depth: 1,
            })
            .mip_levels(desc.mip_levels)
            .array_layers(1)
            .samples(desc.samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: plain Vulkan call, made from `device`.
        let image = unsafe {
            Owned::create(device, "creating an image", |raw| {
                raw.create_image(&info, None)
            })
        }?;
        // SAFETY: plain Vulkan query on the image just made.
        let requirements = unsafe { device.raw.get_image_memory_requirements(image.handle()) };
        let memory = bound_memory(
            device,
            desc.name,
            requirements,
            MemoryLocation::GpuOnly,
            false,
            |memory, offset| {
                // SAFETY: plain Vulkan call; the memory is bound to this image only, which
                // drops before the memory is freed.
                unsafe { device.raw.bind_image_memory(image.handle(), memory, offset) }
                    .map_err(Error::vulkan("binding image memory"))
            },
        )?;
        let range = vk::ImageSubresourceRange {
            level_count: desc.mip_levels,
            ..subresource_range(desc.aspect)
        };
        let view = create_view_of(device, image.handle(), desc.format, range)?;
        Ok(GpuImage {
            view,
            image,
            _memory: memory,
        })
    }

    pub fn image(&self) -> vk::Image {
        self.image.handle()
    }

    pub fn view(&self) -> vk::ImageView {
        self.view.handle()
    }
}

/// A 2D view of all of `image`, one mip level (also a swapchain's, which the swapchain owns).
pub fn create_view(
    device: &Arc<Device>,
    image: vk::Image,
    format: vk::Format,
    aspect: vk::ImageAspectFlags,
) -> Result<Owned<vk::ImageView>> {
    create_view_of(device, image, format, subresource_range(aspect))
}

/// A 2D view of `range` of `image`.
fn create_view_of(
    device: &Arc<Device>,
    image: vk::Image,
    format: vk::Format,
    range: vk::ImageSubresourceRange,
) -> Result<Owned<vk::ImageView>> {
    let info = vk::ImageViewCreateInfo::default()
        .image(image)
        .view_type(vk::ImageViewType::TYPE_2D)
        .format(format)
        .subresource_range(range);
    // SAFETY: plain Vulkan call, made from `device`.
    unsafe {
        Owned::create(device, "creating an image view", |raw| {
            raw.create_image_view(&info, None)
        })
    }
}

/// Memory named `name` for an object of `requirements` in `location`, bound to it by `bind`
/// (given the memory and the offset in it). `linear`: for a buffer, not for an image of
/// optimal tiling.
fn bound_memory(
    device: &Arc<Device>,
    name: &str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
    bind: impl FnOnce(vk::DeviceMemory, u64) -> Result<()>,
) -> Result<Memory> {
    let memory = Memory::new(
        device,
        device.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?,
    );
    let allocation = memory.allocation();
    // SAFETY: the memory handle is only bound (with its offset), and the owner of what it is
    // bound to drops before `memory` frees the allocation (module docs).
    bind(unsafe { allocation.memory() }, allocation.offset())?;
    Ok(memory)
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
