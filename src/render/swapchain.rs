//! The window's swapchain state: the swapchain, a view and framebuffer per image, one set of
//! draw attachments (depth, and the multisampled colour resolved into the swapchain image,
//! §11), and a render-finished semaphore per image (presentation holds it until the image
//! comes back, so it cannot belong to a frame in flight). Rebuilt, passing the old
//! swapchain, on resize, suboptimal and out-of-date.

use ash::vk;

use super::attachments::DrawAttachments;
use super::device::{subresource_range, Base};
use super::vk_error;
use crate::error::Result;

/// The surface format the render pass is made for: 8-bit UNORM BGRA or RGBA so the greys
/// are the same numbers as in the offscreen PNGs (no sRGB curve on one side only).
pub fn choose_surface_format(formats: &[vk::SurfaceFormatKHR]) -> vk::SurfaceFormatKHR {
    [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM]
        .iter()
        .find_map(|&wanted| formats.iter().find(|f| f.format == wanted).copied())
        .or_else(|| formats.first().copied())
        .unwrap_or(vk::SurfaceFormatKHR {
            format: vk::Format::B8G8R8A8_UNORM,
            color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR,
        })
}

pub struct SwapchainState {
    pub swapchain: vk::SwapchainKHR,
    pub extent: vk::Extent2D,
    views: Vec<vk::ImageView>,
    pub framebuffers: Vec<vk::Framebuffer>,
    /// Per swapchain image: signalled by the submission that drew it, waited on by present.
    pub render_finished: Vec<vk::Semaphore>,
    attachments: DrawAttachments,
}

/// What a swapchain is made from, fixed for the window's life.
pub struct SurfaceTarget<'a> {
    pub loader: &'a ash::khr::swapchain::Device,
    pub surface_loader: &'a ash::khr::surface::Instance,
    pub surface: vk::SurfaceKHR,
    pub format: vk::SurfaceFormatKHR,
    pub present_mode: vk::PresentModeKHR,
    pub render_pass: vk::RenderPass,
    /// Samples per pixel of the render pass (one the device offers).
    pub samples: vk::SampleCountFlags,
}

impl SwapchainState {
    /// A swapchain for a window of `window_size` pixels, replacing `old` (may be null).
    /// `None` when the surface has no area (a minimised window): nothing can be drawn.
    pub fn new(
        base: &mut Base,
        target: &SurfaceTarget<'_>,
        window_size: (u32, u32),
        old: vk::SwapchainKHR,
    ) -> Result<Option<SwapchainState>> {
        // SAFETY: plain Vulkan query.
        let caps = unsafe {
            target
                .surface_loader
                .get_physical_device_surface_capabilities(base.physical_device, target.surface)
        }
        .map_err(vk_error("reading the surface's capabilities"))?;
        // u32::MAX means "the window decides": take the window's size within the limits.
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: window_size
                    .0
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: window_size
                    .1
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        let mut image_count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            image_count = image_count.min(caps.max_image_count);
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(target.surface)
            .min_image_count(image_count)
            .image_format(target.format.format)
            .image_color_space(target.format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::COLOR_ATTACHMENT)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(target.present_mode)
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: plain Vulkan calls.
        let swapchain = unsafe { target.loader.create_swapchain(&info, None) }
            .map_err(vk_error("creating the swapchain"))?;
        // SAFETY: plain Vulkan query on the swapchain just made.
        let images = unsafe { target.loader.get_swapchain_images(swapchain) }
            .map_err(vk_error("listing swapchain images"))?;
        let attachments =
            DrawAttachments::new(base, "window", extent, target.format.format, target.samples)
                .inspect_err(|_| {
                    // SAFETY: the new swapchain has not been used.
                    unsafe { target.loader.destroy_swapchain(swapchain, None) };
                })?;
        let mut state = SwapchainState {
            swapchain,
            extent,
            views: Vec::new(),
            framebuffers: Vec::new(),
            render_finished: Vec::new(),
            attachments,
        };
        for &image in &images {
            // SAFETY: plain Vulkan calls; what is made is pushed into `state` at once, so the
            // error path below destroys it.
            let made = unsafe {
                let view = base
                    .device
                    .create_image_view(
                        &vk::ImageViewCreateInfo::default()
                            .image(image)
                            .view_type(vk::ImageViewType::TYPE_2D)
                            .format(target.format.format)
                            .subresource_range(subresource_range(vk::ImageAspectFlags::COLOR)),
                        None,
                    )
                    .map_err(vk_error("creating a swapchain image view"))?;
                state.views.push(view);
                let framebuffer = state.attachments.create_framebuffer(
                    &base.device,
                    target.render_pass,
                    view,
                    extent,
                )?;
                state.framebuffers.push(framebuffer);
                let semaphore = base
                    .device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                    .map_err(vk_error("creating a semaphore"))?;
                state.render_finished.push(semaphore);
                Ok::<(), crate::error::Error>(())
            };
            if let Err(e) = made {
                // SAFETY: nothing was submitted with these objects.
                unsafe { state.destroy(base, target.loader) };
                return Err(e);
            }
        }
        Ok(Some(state))
    }

    /// # Safety
    /// The device must be idle (no submission or presentation using these objects pending).
    pub unsafe fn destroy(&mut self, base: &mut Base, loader: &ash::khr::swapchain::Device) {
        // SAFETY: plain Vulkan calls; the caller guarantees nothing is in use.
        unsafe {
            for &semaphore in &self.render_finished {
                base.device.destroy_semaphore(semaphore, None);
            }
            for &framebuffer in &self.framebuffers {
                base.device.destroy_framebuffer(framebuffer, None);
            }
            for &view in &self.views {
                base.device.destroy_image_view(view, None);
            }
            self.attachments.destroy(base);
            loader.destroy_swapchain(self.swapchain, None);
        }
        self.render_finished.clear();
        self.framebuffers.clear();
        self.views.clear();
    }
}
