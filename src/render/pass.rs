//! The figure pass (spec §6, §11): its render pass and pipelines, and the one function that
//! records it from a [`DrawParams`]: the triangle list or the line list over the figure's
//! buffers, then the highlighted bone over everything. The same pass serves the window and
//! the offscreen picture; only the render pass's final layout differs (present, or the copy
//! out). Above one sample per pixel (§11 anti-aliasing) the pass draws into multisampled
//! attachments and resolves the colour into the target at its end, and the pipelines
//! rasterise with the same sample count.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::figure::{FigureBuffers, IndexRange};
use super::looks::Looks;
use super::owned::Owned;
use super::pipelines::{Pipelines, TexturedPipelines};
use super::shader_interface::{PushConstants, PUSH_STAGES};
use super::DrawMode;
use crate::error::Result;

/// A bone drawn over the figure with no depth test, in a colour of its own (§11: the selected
/// bone of the weight view, visible inside a solid figure).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Highlight {
    /// 0-based bone number.
    pub bone: usize,
    /// Linear RGBA the line is drawn in.
    pub colour: [f32; 4],
}

/// What one frame draws: the figure as `mode`, seen through `push`, and `highlight`'s bone
/// over it; the solid figure with its materials and textures when `textured` and the
/// renderer has a textured look (issue 24), else plain.
#[derive(Clone, Copy, Debug)]
pub struct DrawParams {
    pub mode: DrawMode,
    pub push: PushConstants,
    pub highlight: Option<Highlight>,
    pub textured: bool,
}

/// Where a pass is drawn: a framebuffer of the pass and its size.
#[derive(Clone, Copy, Debug)]
pub struct PassTarget {
    pub framebuffer: vk::Framebuffer,
    pub extent: vk::Extent2D,
}

/// The render pass and the pipelines made for it (dropped first).
pub struct FigurePass {
    pipelines: Pipelines,
    render_pass: Owned<vk::RenderPass>,
    samples: vk::SampleCountFlags,
    device: Arc<Device>,
}

impl FigurePass {
    /// A pass that draws `samples` samples per pixel (one the device offers) into a target
    /// image of `colour_format`, which it leaves in `final_layout` (PRESENT_SRC for a
    /// swapchain, TRANSFER_SRC for the copy out); with the textured look's pipelines when
    /// `textured`.
    pub fn new(
        device: &Arc<Device>,
        colour_format: vk::Format,
        final_layout: vk::ImageLayout,
        samples: vk::SampleCountFlags,
        textured: bool,
    ) -> Result<FigurePass> {
        let attachments =
            attachment_descriptions(colour_format, device.depth_format, samples, final_layout);
        let render_pass = create_render_pass(device, &attachments)?;
        Ok(FigurePass {
            pipelines: Pipelines::new(device, render_pass.handle(), samples, textured)?,
            render_pass,
            samples,
            device: device.clone(),
        })
    }

    pub fn render_pass(&self) -> vk::RenderPass {
        self.render_pass.handle()
    }

    pub fn samples(&self) -> vk::SampleCountFlags {
        self.samples
    }

    /// Whether the pass has the textured look's pipelines.
    pub fn textured(&self) -> bool {
        self.pipelines.textured.is_some()
    }

    /// Records the pass into `cb`: cleared to black and far depth, the figure from vertex
    /// slice `slice` as `params` says (with `looks` when textured), then the highlighted bone
    /// three pixels wide over it.
    ///
    /// # Safety
    /// `cb` is recording, outside a render pass; `target.framebuffer` belongs to this pass;
    /// `looks` was made for `figure`.
    pub unsafe fn record(
        &self,
        cb: vk::CommandBuffer,
        target: PassTarget,
        figure: &FigureBuffers,
        looks: Option<&Looks>,
        slice: usize,
        params: &DrawParams,
    ) {
        let device = &self.device.raw;
        let pipeline = match params.mode {
            DrawMode::Solid => &self.pipelines.mesh,
            DrawMode::Wire => &self.pipelines.line,
        };
        let (streams, offsets) = figure.vertex_streams(slice);
        let textured = match (&self.pipelines.textured, looks) {
            (Some(pipelines), Some(looks)) if params.textured && params.mode == DrawMode::Solid => {
                Some((pipelines, looks))
            }
            _ => None,
        };
        // SAFETY: plain Vulkan recording calls; the caller guarantees `cb` is recording.
        unsafe {
            self.cmd_begin(cb, target);
            if let Some((pipelines, looks)) = textured {
                let streams = [streams[0], streams[1], looks.uv_buffer()];
                let offsets = [offsets[0], offsets[1], 0];
                device.cmd_bind_vertex_buffers(cb, 0, &streams, &offsets);
                self.cmd_draw_textured(cb, figure, pipelines, looks, &params.push);
            } else {
                device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline.handle());
                self.cmd_push(cb, &params.push);
                device.cmd_bind_vertex_buffers(cb, 0, &streams, &offsets);
                self.cmd_draw_indices(cb, figure.indices(params.mode));
            }
            if let Some((highlight, line)) = params
                .highlight
                .and_then(|h| Some((h, figure.bone_line(h.bone)?)))
            {
                self.cmd_draw_highlight(cb, target.extent, &params.push, highlight, line);
            }
            device.cmd_end_render_pass(cb);
        }
    }

    /// Begins the pass over `target`, cleared to black and far depth, with a viewport and
    /// scissor covering it.
    unsafe fn cmd_begin(&self, cb: vk::CommandBuffer, target: PassTarget) {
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
            extent: target.extent,
        };
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.render_pass.handle())
            .framebuffer(target.framebuffer)
            .render_area(area)
            .clear_values(&clear);
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: target.extent.width as f32,
            height: target.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let device = &self.device.raw;
        // SAFETY: plain Vulkan recording calls.
        unsafe {
            device.cmd_begin_render_pass(cb, &begin, vk::SubpassContents::INLINE);
            device.cmd_set_viewport(cb, 0, &[viewport]);
            device.cmd_set_scissor(cb, 0, &[area]);
        }
    }

    /// The textured look: the opaque runs (OPAQUE, MASK) in order, then the blended ones
    /// farthest first, each with its material's set and pipeline. The streams are bound.
    unsafe fn cmd_draw_textured(
        &self,
        cb: vk::CommandBuffer,
        figure: &FigureBuffers,
        pipelines: &TexturedPipelines,
        looks: &Looks,
        push: &PushConstants,
    ) {
        let device = &self.device.raw;
        let layout = pipelines.layout.handle();
        let eye = glam::Vec4::from(push.light_position).truncate();
        let triangles = figure.indices(DrawMode::Solid).buffer;
        let mut bound = None;
        // SAFETY: plain Vulkan recording calls; the caller guarantees `cb` is recording.
        unsafe {
            device.cmd_bind_index_buffer(cb, triangles, 0, vk::IndexType::UINT32);
            for part in looks.opaque.iter().chain(looks.blended_far_to_near(eye)) {
                let pipeline = pipelines.for_material(part.blend, part.double_sided);
                if bound != Some(pipeline) {
                    device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
                    if bound.is_none() {
                        device.cmd_push_constants(
                            cb,
                            layout,
                            PUSH_STAGES,
                            0,
                            bytemuck::bytes_of(push),
                        );
                    }
                    bound = Some(pipeline);
                }
                device.cmd_bind_descriptor_sets(
                    cb,
                    vk::PipelineBindPoint::GRAPHICS,
                    layout,
                    0,
                    &[part.set],
                    &[],
                );
                device.cmd_draw_indexed(cb, part.index_count, 1, part.first_index, 0, 0);
            }
        }
    }

    unsafe fn cmd_push(&self, cb: vk::CommandBuffer, push: &PushConstants) {
        let layout = self.pipelines.layout.handle();
        // SAFETY: plain Vulkan recording call.
        unsafe {
            self.device
                .raw
                .cmd_push_constants(cb, layout, PUSH_STAGES, 0, bytemuck::bytes_of(push))
        }
    }

    unsafe fn cmd_draw_indices(&self, cb: vk::CommandBuffer, range: IndexRange) {
        let device = &self.device.raw;
        // SAFETY: plain Vulkan recording calls.
        unsafe {
            device.cmd_bind_index_buffer(cb, range.buffer, 0, vk::IndexType::UINT32);
            device.cmd_draw_indexed(cb, range.count, 1, range.first, 0, 0);
        }
    }

    /// The bone's `line` again over everything (no depth test) in the highlight's colour,
    /// three pixels wide in a target of `extent`: the line once more one pixel to each side,
    /// across and along (lines wider than one pixel are an optional device feature; five
    /// thin ones are not). The vertex streams stay bound.
    unsafe fn cmd_draw_highlight(
        &self,
        cb: vk::CommandBuffer,
        extent: vk::Extent2D,
        push: &PushConstants,
        highlight: Highlight,
        line: IndexRange,
    ) {
        let overlay = self.pipelines.overlay.handle();
        // SAFETY: plain Vulkan recording call.
        unsafe {
            self.device
                .raw
                .cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, overlay)
        };
        let pixel = [
            2.0 / extent.width.max(1) as f32,
            2.0 / extent.height.max(1) as f32,
        ];
        for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let mut over = PushConstants {
                diffuse: highlight.colour,
                ..*push
            };
            // Clip-space x' = x + dx·w moves the line by dx in normalised device coordinates.
            for column in &mut over.mvp {
                column[0] += dx * pixel[0] * column[3];
                column[1] += dy * pixel[1] * column[3];
            }
            // SAFETY: plain Vulkan recording calls.
            unsafe {
                self.cmd_push(cb, &over);
                self.cmd_draw_indices(cb, line);
            }
        }
    }
}

/// The pass's attachments. At one sample: the target's colour and the depth, cleared to
/// black and far; the colour ends in `final_layout`. Above: a multisampled colour and depth,
/// cleared and never stored, and the target as a resolve attachment that receives the
/// average of each pixel's samples and ends in `final_layout`. The order is
/// [`super::attachments::DrawAttachments::create_framebuffer`]'s.
fn attachment_descriptions(
    colour_format: vk::Format,
    depth_format: vk::Format,
    samples: vk::SampleCountFlags,
    final_layout: vk::ImageLayout,
) -> Vec<vk::AttachmentDescription> {
    let multisampled = samples != vk::SampleCountFlags::TYPE_1;
    let cleared = |format, samples| {
        vk::AttachmentDescription::default()
            .format(format)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
    };
    let drawn_colour = if multisampled {
        // Only the resolved pixels are kept.
        cleared(colour_format, samples)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .final_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
    } else {
        cleared(colour_format, samples)
            .store_op(vk::AttachmentStoreOp::STORE)
            .final_layout(final_layout)
    };
    let depth = cleared(depth_format, samples)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
    // Every pixel of the target is written by the resolve: its old contents do not matter.
    let resolve_target = cleared(colour_format, vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::DONT_CARE)
        .store_op(vk::AttachmentStoreOp::STORE)
        .final_layout(final_layout);
    if multisampled {
        vec![drawn_colour, depth, resolve_target]
    } else {
        vec![drawn_colour, depth]
    }
}

/// One subpass over `attachments` (colour 0, depth 1, and resolve 2 when there is a third).
fn create_render_pass(
    device: &Arc<Device>,
    attachments: &[vk::AttachmentDescription],
) -> Result<Owned<vk::RenderPass>> {
    let colour_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_ref = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let resolve_ref = [vk::AttachmentReference {
        attachment: 2,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let subpass = vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour_ref)
        .depth_stencil_attachment(&depth_ref);
    let subpass = [if attachments.len() == 3 {
        subpass.resolve_attachments(&resolve_ref)
    } else {
        subpass
    }];
    let dependencies = dependencies();
    let info = vk::RenderPassCreateInfo::default()
        .attachments(attachments)
        .subpasses(&subpass)
        .dependencies(&dependencies);
    // SAFETY: plain Vulkan call, made from `device`.
    unsafe {
        Owned::create(device, "creating a render pass", |raw| {
            raw.create_render_pass(&info, None)
        })
    }
}

/// Waits for the previous use of the attachments (the swapchain image's acquire, the last
/// frame's colour and depth writes: the multisampled images and the depth image are shared
/// by the frames in flight) before clearing them; and makes the colour writes (the resolve
/// is one) visible to the copy out after the pass.
fn dependencies() -> [vk::SubpassDependency; 2] {
    let attachment_writes =
        vk::AccessFlags::COLOR_ATTACHMENT_WRITE | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE;
    [
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                    | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
            )
            .dst_stage_mask(
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                    | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS,
            )
            .src_access_mask(attachment_writes)
            .dst_access_mask(attachment_writes),
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
    ]
}
