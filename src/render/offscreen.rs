//! The offscreen picture as a target of the [`Renderer`] (spec §9 `--render`): the figure pass
//! draws into an R8G8B8A8 colour image (through multisampled attachments resolved into it,
//! §11), which the same command buffer then copies out into a host-visible buffer, read back
//! as RGBA rows once the submission is done. Needs no surface, so it runs on lavapipe with no
//! display. One frame in flight: each picture is read back before the next is drawn.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::attachments::{supported_samples, DrawAttachments};
use super::core::Core;
use super::device::Device;
use super::figure::Geometry;
use super::looks::LookDesc;
use super::owned::Owned;
use super::pass::{DrawParams, FigurePass};
use super::renderer::{Renderer, Target};
use super::resources::{GpuBuffer, GpuImage, ImageDesc};
use crate::error::Result;
use crate::skinning::Vertex;

pub const COLOUR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The renderer of `--render`'s pictures.
pub type HeadlessRenderer = Renderer<OffscreenTarget>;

/// The colour image the picture ends in, the draw attachments (depth, and the multisampled
/// colour resolved into `colour`), the framebuffer over them, and the readback buffer;
/// declared in the order they drop.
pub struct OffscreenTarget {
    framebuffer: Owned<vk::Framebuffer>,
    _attachments: DrawAttachments,
    colour: GpuImage,
    readback: GpuBuffer,
    extent: vk::Extent2D,
    device: Arc<Device>,
}

impl OffscreenTarget {
    /// A target of `extent` pixels for `pass`.
    fn new(device: &Arc<Device>, pass: &FigurePass, extent: vk::Extent2D) -> Result<Self> {
        let colour = GpuImage::new(
            device,
            &ImageDesc {
                name: "offscreen colour",
                extent,
                format: COLOUR_FORMAT,
                samples: vk::SampleCountFlags::TYPE_1,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                aspect: vk::ImageAspectFlags::COLOR,
                mip_levels: 1,
            },
        )?;
        let attachments =
            DrawAttachments::new(device, "offscreen", extent, COLOUR_FORMAT, pass.samples())?;
        let framebuffer =
            attachments.create_framebuffer(device, pass.render_pass(), colour.view(), extent)?;
        let readback = GpuBuffer::new(
            device,
            "offscreen readback",
            u64::from(extent.width) * u64::from(extent.height) * 4,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(OffscreenTarget {
            framebuffer,
            _attachments: attachments,
            colour,
            readback,
            extent,
            device: device.clone(),
        })
    }
}

impl Target for OffscreenTarget {
    const FRAMES_IN_FLIGHT: usize = 1;

    fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    fn acquire(&mut self, _image_available: vk::Semaphore) -> Result<Option<usize>> {
        // One image, free once the last picture's submission is done (the renderer waited).
        Ok(Some(0))
    }

    fn framebuffer(&self, _image: usize) -> vk::Framebuffer {
        self.framebuffer.handle()
    }

    /// Copy out: the colour image into the readback buffer, made visible to the host.
    unsafe fn cmd_after_pass(&self, cb: vk::CommandBuffer, _image: usize) {
        let raw = &self.device.raw;
        // The render pass left the colour image in TRANSFER_SRC_OPTIMAL, and its external
        // dependency orders the copy after the colour writes.
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: self.extent.width,
                height: self.extent.height,
                depth: 1,
            });
        // Makes the copy's writes visible to the host reads after the fence wait.
        let barrier = vk::BufferMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(self.readback.handle())
            .offset(0)
            .size(vk::WHOLE_SIZE);
        // SAFETY: plain Vulkan recording calls; the caller guarantees `cb` is recording.
        unsafe {
            raw.cmd_copy_image_to_buffer(
                cb,
                self.colour.image(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.readback.handle(),
                &[region],
            );
            raw.cmd_pipeline_barrier(
                cb,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[],
                &[barrier],
                &[],
            );
        }
    }

    fn semaphores(
        &self,
        _image_available: vk::Semaphore,
        _image: usize,
    ) -> (Option<vk::Semaphore>, Option<vk::Semaphore>) {
        // Nothing to wait for before drawing, nobody to signal after: the picture is read
        // back after the submission's fence.
        (None, None)
    }

    fn finish(&mut self, _image: usize) -> Result<()> {
        Ok(())
    }
}

impl Renderer<OffscreenTarget> {
    /// A renderer for `geometry` (with its textured `look`, if any) in pictures of `size`
    /// pixels, with up to `samples` samples per pixel (1: no multisampling; fewer where the
    /// device offers fewer, see [`Self::samples`]).
    pub fn new(
        validate: bool,
        size: (u32, u32),
        samples: u32,
        geometry: &Geometry<'_>,
        look: Option<&LookDesc>,
    ) -> Result<HeadlessRenderer> {
        let core = Arc::new(Core::new(validate, &[])?);
        let device = Device::new(core, None)?;
        let extent = vk::Extent2D {
            width: size.0,
            height: size.1,
        };
        let samples = supported_samples(&device, samples, COLOUR_FORMAT);
        let layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        let pass = FigurePass::new(&device, COLOUR_FORMAT, layout, samples, look.is_some())?;
        let target = OffscreenTarget::new(&device, &pass, extent)?;
        Renderer::assemble(device, pass, target, geometry, look)
    }

    /// The samples per pixel the pictures are drawn with.
    pub fn samples(&self) -> u32 {
        self.pass.samples().as_raw()
    }

    /// Draws the figure that `fill` writes (mesh `[..V]`, bone endpoints `[V..]`) as
    /// `params` says, and returns the picture as RGBA rows, top row first.
    pub fn render(
        &mut self,
        params: &DrawParams,
        fill: impl FnOnce(&mut [Vertex]),
    ) -> Result<Vec<u8>> {
        self.draw_frame(None, fill, |_| *params)?;
        self.wait_for_all_frames()?;
        Ok(self.target.readback.mapped_mut().to_vec())
    }
}
