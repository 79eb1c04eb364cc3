//! The window's swapchain: the swapchain, a view and framebuffer per image, one set of draw
//! attachments (depth, and the multisampled colour resolved into the swapchain image, spec
//! §11), and a render-finished semaphore per image (presentation holds it until the image
//! comes back, so it cannot belong to a frame in flight). Rebuilt, passing the old
//! swapchain, on resize, suboptimal and out-of-date.

use std::sync::Arc;

use ash::vk;

use super::attachments::DrawAttachments;
use super::device::Device;
use super::owned::Owned;
use super::pass::FigurePass;
use super::resources::create_view;
use crate::error::{Error, Result};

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

/// The swapchain and what is made per image, declared in the order they drop: the
/// semaphores, the framebuffers, the views, the attachments, then the swapchain itself.
pub struct Swapchain {
    /// Per swapchain image: signalled by the submission that drew it, waited on by present.
    render_finished: Vec<Owned<vk::Semaphore>>,
    framebuffers: Vec<Owned<vk::Framebuffer>>,
    _views: Vec<Owned<vk::ImageView>>,
    _attachments: DrawAttachments,
    handle: Owned<vk::SwapchainKHR>,
    pub extent: vk::Extent2D,
}

/// What a swapchain is made from, fixed for the window's life.
#[derive(Clone, Copy)]
pub struct SwapchainDesc<'a> {
    pub surface_loader: &'a ash::khr::surface::Instance,
    pub surface: vk::SurfaceKHR,
    pub format: vk::SurfaceFormatKHR,
    pub present_mode: vk::PresentModeKHR,
}

impl Swapchain {
    /// A swapchain drawn into by `pass` for a window of `window_size` pixels, replacing `old`
    /// (may be null). `None` when the surface has no area (a minimised window): nothing can
    /// be drawn.
    pub fn new(
        device: &Arc<Device>,
        desc: &SwapchainDesc<'_>,
        pass: &FigurePass,
        window_size: (u32, u32),
        old: vk::SwapchainKHR,
    ) -> Result<Option<Swapchain>> {
        // SAFETY: plain Vulkan query.
        let caps = unsafe {
            desc.surface_loader
                .get_physical_device_surface_capabilities(device.physical_device, desc.surface)
        }
        .map_err(Error::vulkan("reading the surface's capabilities"))?;
        let extent = surface_extent(&caps, window_size);
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        let handle = create_swapchain(device, desc, &caps, extent, old)?;
        let functions = device.swapchain_functions();
        // SAFETY: plain Vulkan query on the swapchain just made.
        let images = unsafe { functions.get_swapchain_images(handle.handle()) }
            .map_err(Error::vulkan("listing swapchain images"))?;
        let attachments =
            DrawAttachments::new(device, "window", extent, desc.format.format, pass.samples())?;
        let mut views = Vec::with_capacity(images.len());
        let mut framebuffers = Vec::with_capacity(images.len());
        let mut render_finished = Vec::with_capacity(images.len());
        for &image in &images {
            let view = create_view(
                device,
                image,
                desc.format.format,
                vk::ImageAspectFlags::COLOR,
            )?;
            framebuffers.push(attachments.create_framebuffer(
                device,
                pass.render_pass(),
                view.handle(),
                extent,
            )?);
            views.push(view);
            // SAFETY: plain Vulkan call, made from `device`.
            render_finished.push(unsafe {
                Owned::create(device, "creating a semaphore", |raw| {
                    raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                })
            }?);
        }
        Ok(Some(Swapchain {
            render_finished,
            framebuffers,
            _views: views,
            _attachments: attachments,
            handle,
            extent,
        }))
    }

    pub fn handle(&self) -> vk::SwapchainKHR {
        self.handle.handle()
    }

    pub fn framebuffer(&self, image: usize) -> vk::Framebuffer {
        self.framebuffers[image].handle()
    }

    pub fn render_finished(&self, image: usize) -> vk::Semaphore {
        self.render_finished[image].handle()
    }
}

/// The size to make the swapchain: the surface's, or, where the window decides
/// (`u32::MAX`), the window's within the surface's limits.
fn surface_extent(caps: &vk::SurfaceCapabilitiesKHR, window_size: (u32, u32)) -> vk::Extent2D {
    if caps.current_extent.width != u32::MAX {
        return caps.current_extent;
    }
    vk::Extent2D {
        width: window_size
            .0
            .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
        height: window_size
            .1
            .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
    }
}

fn create_swapchain(
    device: &Arc<Device>,
    desc: &SwapchainDesc<'_>,
    caps: &vk::SurfaceCapabilitiesKHR,
    extent: vk::Extent2D,
    old: vk::SwapchainKHR,
) -> Result<Owned<vk::SwapchainKHR>> {
    let mut image_count = caps.min_image_count + 1;
    if caps.max_image_count > 0 {
        image_count = image_count.min(caps.max_image_count);
    }
    let info = vk::SwapchainCreateInfoKHR::default()
        .surface(desc.surface)
        .min_image_count(image_count)
        .image_format(desc.format.format)
        .image_color_space(desc.format.color_space)
        .image_extent(extent)
        .image_array_layers(1)
        .image_usage(vk::ImageUsageFlags::COLOR_ATTACHMENT)
        .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
        .pre_transform(caps.current_transform)
        .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
        .present_mode(desc.present_mode)
        .clipped(true)
        .old_swapchain(old);
    let functions = device.swapchain_functions();
    // SAFETY: plain Vulkan call, made from `device` (through its swapchain functions).
    unsafe {
        Owned::create(device, "creating the swapchain", |_| {
            functions.create_swapchain(&info, None)
        })
    }
}
