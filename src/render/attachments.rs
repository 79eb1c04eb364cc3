//! The figure's draw attachments and anti-aliasing (spec §11): how many samples a pixel gets
//! (the most the device offers for the colour and depth formats, up to what was asked), the
//! depth image, and, when multisampling, the multisampled colour image that the render pass
//! resolves into the target at its end (the swapchain image or the offscreen colour image).
//! Both live only inside the render pass, so they are TRANSIENT_ATTACHMENT images. Owned by
//! the swapchain or the offscreen target, and rebuilt with it on resize.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::owned::Owned;
use super::resources::{GpuImage, ImageDesc};
use super::SAMPLE_COUNTS;
use crate::error::Result;

/// The sample count to draw with: the largest power of two up to `requested` that the
/// device's framebuffer limits and both formats (as attachments of this renderer's usage)
/// offer. One sample is always offered, so this never fails.
pub fn supported_samples(
    device: &Device,
    requested: u32,
    colour_format: vk::Format,
) -> vk::SampleCountFlags {
    let instance = device.core.instance();
    // SAFETY: plain Vulkan query.
    let limits = unsafe { instance.get_physical_device_properties(device.physical_device) }.limits;
    let format_counts = |format: vk::Format, usage: vk::ImageUsageFlags| {
        // SAFETY: plain Vulkan query.
        unsafe {
            instance.get_physical_device_image_format_properties(
                device.physical_device,
                format,
                vk::ImageType::TYPE_2D,
                vk::ImageTiling::OPTIMAL,
                usage | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                vk::ImageCreateFlags::empty(),
            )
        }
        .map_or(vk::SampleCountFlags::TYPE_1, |p| p.sample_counts)
    };
    let offered = limits.framebuffer_color_sample_counts
        & limits.framebuffer_depth_sample_counts
        & format_counts(colour_format, vk::ImageUsageFlags::COLOR_ATTACHMENT)
        & format_counts(
            device.depth_format,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        );
    SAMPLE_COUNTS
        .iter()
        .rev()
        .filter(|&&n| n <= requested)
        .map(|&n| vk::SampleCountFlags::from_raw(n))
        .find(|&count| offered.contains(count))
        .unwrap_or(vk::SampleCountFlags::TYPE_1)
}

/// The depth image and, above one sample, the multisampled colour image; in the attachment
/// order of the figure pass ([`super::pass`]) with the target's own colour image.
pub struct DrawAttachments {
    /// Resolved into the target at the end of the pass; none at one sample, where the pass
    /// draws into the target directly.
    multisampled_colour: Option<GpuImage>,
    depth: GpuImage,
    pub samples: vk::SampleCountFlags,
}

impl DrawAttachments {
    /// Attachments of `extent` for a target of `colour_format`; `owner` names the
    /// allocations ("window", "offscreen").
    pub fn new(
        device: &Arc<Device>,
        owner: &str,
        extent: vk::Extent2D,
        colour_format: vk::Format,
        samples: vk::SampleCountFlags,
    ) -> Result<DrawAttachments> {
        // The depth is cleared at the start of the pass and never stored: transient too.
        let depth = GpuImage::new(
            device,
            &ImageDesc {
                name: &format!("{owner} depth"),
                extent,
                format: device.depth_format,
                samples,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                aspect: vk::ImageAspectFlags::DEPTH,
                mip_levels: 1,
            },
        )?;
        let multisampled_colour = if samples == vk::SampleCountFlags::TYPE_1 {
            None
        } else {
            Some(GpuImage::new(
                device,
                &ImageDesc {
                    name: &format!("{owner} multisampled colour"),
                    extent,
                    format: colour_format,
                    samples,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT
                        | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                    aspect: vk::ImageAspectFlags::COLOR,
                    mip_levels: 1,
                },
            )?)
        };
        Ok(DrawAttachments {
            multisampled_colour,
            depth,
            samples,
        })
    }

    /// A framebuffer of `render_pass` that draws into `target` (a view of the swapchain
    /// image or of the offscreen colour image) of `extent`.
    pub fn create_framebuffer(
        &self,
        device: &Arc<Device>,
        render_pass: vk::RenderPass,
        target: vk::ImageView,
        extent: vk::Extent2D,
    ) -> Result<Owned<vk::Framebuffer>> {
        // The figure pass's order: [colour, depth] at one sample, [multisampled colour,
        // depth, resolve target] above.
        let views: Vec<vk::ImageView> = match &self.multisampled_colour {
            None => vec![target, self.depth.view()],
            Some(colour) => vec![colour.view(), self.depth.view(), target],
        };
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass)
            .attachments(&views)
            .width(extent.width)
            .height(extent.height)
            .layers(1);
        // SAFETY: plain Vulkan call, made from `device`.
        unsafe {
            Owned::create(device, "creating a framebuffer", |raw| {
                raw.create_framebuffer(&info, None)
            })
        }
    }
}
