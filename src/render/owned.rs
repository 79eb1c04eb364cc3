//! The guard every Vulkan object of the renderer lives in. A handle is put into an [`Owned`]
//! (an allocation into a [`Memory`]) by the statement that creates it, and destroyed when that
//! owner drops. So a constructor needs no rollback: when a step fails, `?` returns and Rust
//! drops what the earlier steps made, in the reverse order of their creation; a finished
//! struct drops its fields in the order it declares them, which every struct of this folder
//! lists leaves first (a framebuffer before its image views, a pipeline before its layout).
//!
//! Each owner holds the [`Device`] it was made from, so the device (and the instance behind
//! it) outlives all of them. What an owner cannot know is whether the GPU still uses its
//! object: the holders that submit work wait for the device to be idle before they let go of
//! what the work used ([`super::renderer::Renderer`]'s `Drop`, the window's swapchain
//! rebuild, a change of the static colours).

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::Allocation;

use super::device::Device;
use crate::error::{Error, Result};

/// A handle that is destroyed through the device that made it.
pub trait DeviceObject: Copy {
    /// # Safety
    /// `self` was made from `device`, is destroyed only here, and the device no longer uses
    /// it (its submissions have completed).
    unsafe fn destroy(self, device: &Device);
}

macro_rules! destroyed_by {
    ($($handle:ty => $destroy:ident),* $(,)?) => {
        $(
            impl DeviceObject for $handle {
                unsafe fn destroy(self, device: &Device) {
                    // SAFETY: the caller guarantees the handle is this device's and unused.
                    unsafe { device.raw.$destroy(self, None) }
                }
            }
        )*
    };
}

destroyed_by! {
    vk::Buffer => destroy_buffer,
    vk::Image => destroy_image,
    vk::ImageView => destroy_image_view,
    vk::Framebuffer => destroy_framebuffer,
    vk::RenderPass => destroy_render_pass,
    vk::PipelineLayout => destroy_pipeline_layout,
    vk::Pipeline => destroy_pipeline,
    vk::ShaderModule => destroy_shader_module,
    vk::CommandPool => destroy_command_pool,
    vk::Fence => destroy_fence,
    vk::Semaphore => destroy_semaphore,
    vk::Sampler => destroy_sampler,
    vk::DescriptorSetLayout => destroy_descriptor_set_layout,
    vk::DescriptorPool => destroy_descriptor_pool,
}

impl DeviceObject for vk::SwapchainKHR {
    unsafe fn destroy(self, device: &Device) {
        // SAFETY: the caller guarantees the swapchain is this device's and unused; a device
        // that made a swapchain has the swapchain functions.
        unsafe { device.swapchain_functions().destroy_swapchain(self, None) }
    }
}

/// One Vulkan handle and the device it is destroyed with, when this drops.
pub struct Owned<H: DeviceObject> {
    handle: H,
    device: Arc<Device>,
}

impl<H: DeviceObject> Owned<H> {
    /// Takes over `handle`.
    ///
    /// # Safety
    /// `handle` was made from `device`, and nothing else destroys it.
    pub unsafe fn new(device: &Arc<Device>, handle: H) -> Owned<H> {
        Owned {
            handle,
            device: device.clone(),
        }
    }

    /// Runs `create`, the Vulkan call that makes one handle from `device`, and owns what it
    /// made; its failure is the error of `action` ("creating a fence").
    ///
    /// # Safety
    /// `create` makes the handle from `device.raw`, and gives it to nobody else.
    pub unsafe fn create(
        device: &Arc<Device>,
        action: &'static str,
        create: impl FnOnce(&ash::Device) -> ash::prelude::VkResult<H>,
    ) -> Result<Owned<H>> {
        let handle = create(&device.raw).map_err(Error::vulkan(action))?;
        // SAFETY: the caller guarantees the handle is this device's and nobody else's.
        Ok(unsafe { Owned::new(device, handle) })
    }

    pub fn handle(&self) -> H {
        self.handle
    }
}

impl<H: DeviceObject> Drop for Owned<H> {
    fn drop(&mut self) {
        // SAFETY: `new`'s caller made the handle from this device and gave it to this owner
        // alone; the holders that submit work wait for it before they drop (module docs).
        unsafe { self.handle.destroy(&self.device) }
    }
}

/// Memory from the device's allocator, freed when this drops; the buffer or image bound to it
/// is declared before it by its holder, so it goes first.
pub struct Memory {
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl Memory {
    pub fn new(device: &Arc<Device>, allocation: Allocation) -> Memory {
        Memory {
            allocation: Some(allocation),
            device: device.clone(),
        }
    }

    pub fn allocation(&self) -> &Allocation {
        self.allocation
            .as_ref()
            .expect("the allocation is held until the memory drops")
    }

    /// The persistently mapped bytes (host-visible memory only). gpu-allocator gives
    /// `CpuToGpu` and `GpuToCpu` memory that is HOST_COHERENT, so writes need no flush and
    /// reads after a fence wait need no invalidate.
    pub fn mapped_mut(&mut self) -> Option<&mut [u8]> {
        self.allocation
            .as_mut()
            .and_then(Allocation::mapped_slice_mut)
    }
}

impl Drop for Memory {
    fn drop(&mut self) {
        if let Some(allocation) = self.allocation.take() {
            self.device.free(allocation);
        }
    }
}
