//! The headless target (SPEC §9 `--render`): the same pipelines draw into an offscreen
//! R8G8B8A8 colour image (through multisampled attachments resolved into it, §11) and a depth
//! image; the colour is copied into a host-visible buffer and read back as RGBA rows. Needs no
//! surface, so it runs on lavapipe with no display.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::attachments::{supported_samples, DrawAttachments};
use super::core::Core;
use super::device::{Base, GpuBuffer, GpuImage};
use super::frames::{FigureBuffers, Frame, Highlight, VertexColour};
use super::pipelines::{create_render_pass, Pipelines, PushConstants};
use super::vk_error;
use crate::error::Result;
use crate::render::DrawMode;
use crate::skinning::Vertex;

pub const COLOUR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The colour image the picture ends in, the draw attachments (depth, and the multisampled
/// colour resolved into `colour`), the render pass and framebuffer over them, and the
/// readback buffer.
pub struct OffscreenTarget {
    pub extent: vk::Extent2D,
    pub render_pass: vk::RenderPass,
    colour: GpuImage,
    attachments: DrawAttachments,
    framebuffer: vk::Framebuffer,
    readback: GpuBuffer,
}

impl OffscreenTarget {
    /// A target of `extent` pixels drawn with `samples` samples per pixel (one the device
    /// offers: [`supported_samples`]).
    pub fn new(
        base: &mut Base,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
    ) -> Result<OffscreenTarget> {
        let mut target = OffscreenTarget {
            extent,
            render_pass: vk::RenderPass::null(),
            colour: GpuImage::null(),
            attachments: DrawAttachments::null(),
            framebuffer: vk::Framebuffer::null(),
            readback: GpuBuffer::null(),
        };
        match target.create_parts(base, samples) {
            Ok(()) => Ok(target),
            Err(e) => {
                // SAFETY: nothing was submitted; null parts are skipped.
                unsafe { target.destroy(base) };
                Err(e)
            }
        }
    }

    fn create_parts(&mut self, base: &mut Base, samples: vk::SampleCountFlags) -> Result<()> {
        let extent = self.extent;
        self.render_pass = create_render_pass(
            &base.device,
            COLOUR_FORMAT,
            base.depth_format,
            samples,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        )?;
        self.colour = base.create_image(
            "offscreen colour",
            extent,
            COLOUR_FORMAT,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
        )?;
        self.attachments = DrawAttachments::new(base, "offscreen", extent, COLOUR_FORMAT, samples)?;
        self.framebuffer = self.attachments.create_framebuffer(
            &base.device,
            self.render_pass,
            self.colour.view,
            extent,
        )?;
        self.readback = base.create_buffer(
            "offscreen readback",
            u64::from(extent.width) * u64::from(extent.height) * 4,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(())
    }

    /// # Safety
    /// The device must no longer use the target.
    pub unsafe fn destroy(&mut self, base: &mut Base) {
        // SAFETY: the caller guarantees the objects are unused.
        unsafe {
            base.device.destroy_framebuffer(self.framebuffer, None);
            self.readback.destroy(base);
            self.attachments.destroy(base);
            self.colour.destroy(base);
            base.device.destroy_render_pass(self.render_pass, None);
        }
    }
}

/// Everything `--render` needs, in creation order; torn down in reverse by `Drop`.
pub struct HeadlessRenderer {
    frame: Frame,
    figure: FigureBuffers,
    pipelines: Pipelines,
    target: OffscreenTarget,
    // Dropped after the leaves above (Drop below), Base before Core.
    base: Base,
    _core: Core,
}

impl HeadlessRenderer {
    /// A renderer for a figure of `mesh_vertex_count` vertices and `bone_count` bones, with
    /// up to `samples` samples per pixel (1: no multisampling; fewer where the device offers
    /// fewer, see [`Self::samples`]).
    pub fn new(
        validate: bool,
        size: (u32, u32),
        samples: u32,
        mesh_vertex_count: usize,
        bone_count: usize,
        triangles: &[[u32; 3]],
        edges: &[[u32; 2]],
    ) -> Result<HeadlessRenderer> {
        let core = Core::new(validate, &[])?;
        let mut base = Base::new(&core, false, &|_, _| true)?;
        let extent = vk::Extent2D {
            width: size.0,
            height: size.1,
        };
        // A step that fails frees what the earlier steps made before `base` and `core` drop:
        // the device must not be destroyed with objects alive (--validate would say so).
        let samples = supported_samples(&core, &base, samples, COLOUR_FORMAT);
        let mut target = OffscreenTarget::new(&mut base, extent, samples)?;
        let mut pipelines = match Pipelines::new(&base.device, target.render_pass, samples) {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: nothing was submitted.
                unsafe { target.destroy(&mut base) };
                return Err(e);
            }
        };
        let figure = FigureBuffers::new(&mut base, mesh_vertex_count, bone_count, triangles, edges);
        let frame = figure.and_then(|f| Frame::new(&base).map(|fr| (f, fr)));
        let (figure, frame) = match frame {
            Ok(made) => made,
            Err(e) => {
                // SAFETY: nothing was submitted.
                unsafe {
                    pipelines.destroy(&base.device);
                    target.destroy(&mut base);
                }
                return Err(e);
            }
        };
        Ok(HeadlessRenderer {
            frame,
            figure,
            pipelines,
            target,
            base,
            _core: core,
        })
    }

    /// The samples per pixel the pictures are drawn with.
    pub fn samples(&self) -> u32 {
        self.target.attachments.samples.as_raw()
    }

    /// The Vulkan device's name (lavapipe: "llvmpipe (LLVM …)").
    pub fn device_name(&self) -> &str {
        &self.base.device_name
    }

    /// The vertex slice the next [`Self::render`] draws: mesh `[..V]`, bone endpoints `[V..]`.
    /// `render` waits for its submission, so the slice is free whenever this is called.
    pub fn vertices_mut(&mut self) -> &mut [Vertex] {
        self.figure.slice_mut(0)
    }

    /// Sets the static per-vertex colours (§11 views; white at first): one per vertex of
    /// [`Self::vertices_mut`]. `render` waits for its submission, so the buffer is free.
    pub fn set_colours(&mut self, colours: &[VertexColour]) {
        self.figure.set_colours(colours);
    }

    /// Draws the figure (and `highlight`'s bone over it) and returns the picture as RGBA rows,
    /// top row first.
    pub fn render(
        &mut self,
        mode: DrawMode,
        push: &PushConstants,
        highlight: Option<Highlight>,
    ) -> Result<Vec<u8>> {
        let device = &self.base.device;
        let cb = self.frame.command_buffer;
        let extent = self.target.extent;
        // SAFETY: plain Vulkan calls; the previous submission was waited on before returning,
        // so the command buffer and slice are free.
        unsafe {
            device
                .reset_fences(&[self.frame.fence])
                .map_err(vk_error("resetting a fence"))?;
            begin_figure_commands(
                device,
                cb,
                self.target.render_pass,
                self.target.framebuffer,
                extent,
            )?;
            self.figure.cmd_draw(
                device,
                cb,
                &self.pipelines,
                0,
                mode,
                push,
                highlight,
                extent,
            );
            device.cmd_end_render_pass(cb);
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
                    width: extent.width,
                    height: extent.height,
                    depth: 1,
                });
            device.cmd_copy_image_to_buffer(
                cb,
                self.target.colour.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.target.readback.buffer,
                &[region],
            );
            // Makes the copy's writes visible to the host reads below.
            let barrier = vk::BufferMemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(self.target.readback.buffer)
                .offset(0)
                .size(vk::WHOLE_SIZE);
            device.cmd_pipeline_barrier(
                cb,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[],
                &[barrier],
                &[],
            );
            device
                .end_command_buffer(cb)
                .map_err(vk_error("ending a command buffer"))?;
            let cbs = [cb];
            let submit = [vk::SubmitInfo::default().command_buffers(&cbs)];
            device
                .queue_submit(self.base.queue, &submit, self.frame.fence)
                .map_err(vk_error("submitting the offscreen frame"))?;
            device
                .wait_for_fences(&[self.frame.fence], true, u64::MAX)
                .map_err(vk_error("waiting for the offscreen frame"))?;
        }
        let pixels = self
            .target
            .readback
            .mapped_mut()
            .expect("the readback buffer is host-visible");
        Ok(pixels.to_vec())
    }
}

impl Drop for HeadlessRenderer {
    fn drop(&mut self) {
        // SAFETY: after the idle wait nothing is in use; leaves go in reverse creation order,
        // then `base` (allocator, pool, device) and `_core` (messenger, instance) drop.
        unsafe {
            let _ = self.base.device.device_wait_idle();
            self.frame.destroy(&self.base);
            self.figure.destroy(&mut self.base);
            self.pipelines.destroy(&self.base.device);
            self.target.destroy(&mut self.base);
        }
    }
}

/// Starts recording `cb` for one submission (which resets it: the command pool allows
/// that) and begins the figure's render pass, cleared to black and far depth, with a viewport
/// and scissor covering `extent`.
///
/// # Safety
/// `cb` is not in use by the GPU (its last submission's fence was waited on);
/// `framebuffer` belongs to `render_pass`.
pub unsafe fn begin_figure_commands(
    device: &ash::Device,
    cb: vk::CommandBuffer,
    render_pass: vk::RenderPass,
    framebuffer: vk::Framebuffer,
    extent: vk::Extent2D,
) -> Result<()> {
    // SAFETY: plain Vulkan call; the caller guarantees `cb` is idle.
    unsafe {
        device.begin_command_buffer(
            cb,
            &vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
        )
    }
    .map_err(vk_error("beginning a command buffer"))?;
    let clear = [
        vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [0.0, 0.0, 0.0, 1.0],
            },
        },
        vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        },
    ];
    let area = vk::Rect2D {
        offset: vk::Offset2D { x: 0, y: 0 },
        extent,
    };
    // SAFETY: plain Vulkan recording calls.
    unsafe {
        device.cmd_begin_render_pass(
            cb,
            &vk::RenderPassBeginInfo::default()
                .render_pass(render_pass)
                .framebuffer(framebuffer)
                .render_area(area)
                .clear_values(&clear),
            vk::SubpassContents::INLINE,
        );
        device.cmd_set_viewport(
            cb,
            0,
            &[vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: extent.width as f32,
                height: extent.height as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            }],
        );
        device.cmd_set_scissor(cb, 0, &[area]);
    }
    Ok(())
}
