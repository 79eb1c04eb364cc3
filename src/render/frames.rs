//! What one frame in flight owns (its vertex slice is the figure's: [`super::figure`]). A
//! swapchain image's render-finished semaphore belongs to the swapchain instead, because
//! presentation holds it until that image returns.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::owned::Owned;
use crate::error::{Error, Result};

pub struct Frame {
    /// Allocated from `pool`, and freed with it.
    pub command_buffer: vk::CommandBuffer,
    _pool: Owned<vk::CommandPool>,
    /// Signalled when the acquired swapchain image may be drawn (windowed only).
    pub image_available: Owned<vk::Semaphore>,
    /// Signalled when this frame's submission is done: its command buffer and vertex slice
    /// may be reused. Made signalled, so the first wait returns at once.
    pub fence: Owned<vk::Fence>,
}

impl Frame {
    pub fn new(device: &Arc<Device>) -> Result<Frame> {
        let fence_info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
        // The buffer is begun once per submission, which resets it.
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: plain Vulkan calls, each made from `device`.
        unsafe {
            let fence = Owned::create(device, "creating a fence", |raw| {
                raw.create_fence(&fence_info, None)
            })?;
            let image_available = Owned::create(device, "creating a semaphore", |raw| {
                raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            })?;
            let pool = Owned::create(device, "creating a command pool", |raw| {
                raw.create_command_pool(&pool_info, None)
            })?;
            let command_buffer = device
                .raw
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(pool.handle())
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
                .map_err(Error::vulkan("allocating a command buffer"))?[0];
            Ok(Frame {
                command_buffer,
                _pool: pool,
                image_available,
                fence,
            })
        }
    }
}
