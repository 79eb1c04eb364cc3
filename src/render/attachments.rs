//! The figure's draw attachments and anti-aliasing (SPEC §11): how many samples a pixel gets
//! (the most the device offers for the colour and depth formats, up to what was asked), the
//! depth image, and, when multisampling, the multisampled colour image that the render pass
//! resolves into the target at its end (the swapchain image or the offscreen colour image).
//! Both live only inside the render pass, so they are TRANSIENT_ATTACHMENT images with lazily
//! allocated memory where the device has it. Owned by the swapchain state or the offscreen
//! target, and rebuilt with it on resize.

use ash::vk;

use super::core::Core;
use super::device::{Base, GpuImage};
use super::{vk_error, SAMPLE_COUNTS};
use crate::error::Result;

/// The sample count to draw with: the largest power of two up to `requested` that the
/// device's framebuffer limits and both formats (as attachments of this renderer's usage)
/// offer. One sample is always offered, so this never fails.
pub fn supported_samples(
    core: &Core,
    base: &Base,
    requested: u32,
    colour_format: vk::Format,
) -> vk::SampleCountFlags {
    // SAFETY: plain Vulkan query.
    let limits = unsafe {
        core.instance
            .get_physical_device_properties(base.physical_device)
    }
    .limits;
    let format_counts = |format: vk::Format, usage: vk::ImageUsageFlags| {
        // SAFETY: plain Vulkan query.
        unsafe {
            core.instance.get_physical_device_image_format_properties(
                base.physical_device,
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
            base.depth_format,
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
/// order of [`super::pipelines::create_render_pass`] with the target's own colour image.
pub struct DrawAttachments {
    pub samples: vk::SampleCountFlags,
    /// Resolved into the target at the end of the pass; null at one sample, where the pass
    /// draws into the target directly.
    multisampled_colour: GpuImage,
    depth: GpuImage,
}

impl DrawAttachments {
    /// No images, one sample (destroying it is a no-op); a placeholder while the owner is
    /// being built.
    pub fn null() -> DrawAttachments {
        DrawAttachments {
            samples: vk::SampleCountFlags::TYPE_1,
            multisampled_colour: GpuImage::null(),
            depth: GpuImage::null(),
        }
    }

    /// Attachments of `extent` for a target of `colour_format`; `owner` names the
    /// allocations ("window", "offscreen").
    pub fn new(
        base: &mut Base,
        owner: &str,
        extent: vk::Extent2D,
        colour_format: vk::Format,
        samples: vk::SampleCountFlags,
    ) -> Result<DrawAttachments> {
        let mut attachments = DrawAttachments {
            samples,
            multisampled_colour: GpuImage::null(),
            depth: GpuImage::null(),
        };
        // The depth is cleared at the start of the pass and never stored: transient too.
        let depth = base.create_image_multisampled(
            &format!("{owner} depth"),
            extent,
            base.depth_format,
            samples,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
            vk::ImageAspectFlags::DEPTH,
        )?;
        attachments.depth = depth;
        if samples != vk::SampleCountFlags::TYPE_1 {
            let colour = base.create_image_multisampled(
                &format!("{owner} multisampled colour"),
                extent,
                colour_format,
                samples,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                vk::ImageAspectFlags::COLOR,
            );
            match colour {
                Ok(colour) => attachments.multisampled_colour = colour,
                Err(e) => {
                    // SAFETY: nothing has used the depth image.
                    unsafe { attachments.destroy(base) };
                    return Err(e);
                }
            }
        }
        Ok(attachments)
    }

    /// A framebuffer of `render_pass` that draws into `target` (a view of the swapchain
    /// image or of the offscreen colour image) of `extent`.
    pub fn create_framebuffer(
        &self,
        device: &ash::Device,
        render_pass: vk::RenderPass,
        target: vk::ImageView,
        extent: vk::Extent2D,
    ) -> Result<vk::Framebuffer> {
        // Must match create_render_pass: [colour, depth] at one sample, [multisampled
        // colour, depth, resolve target] above.
        let one = [target, self.depth.view];
        let many = [self.multisampled_colour.view, self.depth.view, target];
        let views: &[vk::ImageView] = if self.samples == vk::SampleCountFlags::TYPE_1 {
            &one
        } else {
            &many
        };
        // SAFETY: plain Vulkan call.
        unsafe {
            device.create_framebuffer(
                &vk::FramebufferCreateInfo::default()
                    .render_pass(render_pass)
                    .attachments(views)
                    .width(extent.width)
                    .height(extent.height)
                    .layers(1),
                None,
            )
        }
        .map_err(vk_error("creating a framebuffer"))
    }

    /// # Safety
    /// The device must no longer use the images (nor framebuffers over them).
    pub unsafe fn destroy(&mut self, base: &mut Base) {
        // SAFETY: the caller guarantees the images are unused; null images are skipped.
        unsafe {
            self.multisampled_colour.destroy(base);
            self.depth.destroy(base);
        }
    }
}
