//! The render pass and the pipelines of SPEC §6 and §11: a line list (every mesh edge once plus
//! the bones) and a depth-tested triangle list with smooth normals and push-constant lighting,
//! both reading the static per-vertex colour of [`super::frames::VertexColour`] beside the
//! skinned vertices; and the same line list without a depth test, for the selected bone drawn
//! over the figure.
//! The same objects serve the window and the offscreen target; only the render pass's final
//! layout differs. Above one sample per pixel (§11 anti-aliasing) the pass draws into
//! multisampled attachments and resolves the colour into the target at its end, and the
//! pipelines rasterise with the same sample count.

use ash::vk;
use bytemuck::{Pod, Zeroable};

use super::frames::VertexColour;
use super::{read_spirv, vk_error};
use crate::error::Result;
use crate::skinning::Vertex;

/// The pipelines' push constants. Must match the `Push` block of every file in `shaders/`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PushConstants {
    /// Projection · view (the model is the world: the skinning writes world positions).
    pub mvp: [[f32; 4]; 4],
    /// World position of the point light; the camera's eye, so the light follows the camera.
    pub light_position: [f32; 4],
    pub ambient: [f32; 4],
    /// The material's diffuse colour (lines use it unlit).
    pub diffuse: [f32; 4],
}

const MESH_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/mesh.vert.spv"));
const MESH_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/mesh.frag.spv"));
const LINE_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/line.vert.spv"));
const LINE_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/line.frag.spv"));

/// At one sample: one colour and one depth attachment, cleared to black and far; the colour
/// ends in `final_layout` (PRESENT_SRC for a swapchain, TRANSFER_SRC for the readback copy).
/// Above: a multisampled colour and depth, cleared and never stored, and the target as a
/// resolve attachment that receives the average of each pixel's samples and ends in
/// `final_layout`. The attachment order is [`super::attachments::DrawAttachments`]'s.
pub fn create_render_pass(
    device: &ash::Device,
    colour_format: vk::Format,
    depth_format: vk::Format,
    samples: vk::SampleCountFlags,
    final_layout: vk::ImageLayout,
) -> Result<vk::RenderPass> {
    let multisampled = samples != vk::SampleCountFlags::TYPE_1;
    let drawn_colour = vk::AttachmentDescription::default()
        .format(colour_format)
        .samples(samples)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED);
    let drawn_colour = if multisampled {
        // Only the resolved pixels are kept.
        drawn_colour
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .final_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
    } else {
        drawn_colour
            .store_op(vk::AttachmentStoreOp::STORE)
            .final_layout(final_layout)
    };
    let depth = vk::AttachmentDescription::default()
        .format(depth_format)
        .samples(samples)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
    // Every pixel of the target is written by the resolve: its old contents do not matter.
    let resolve_target = vk::AttachmentDescription::default()
        .format(colour_format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::DONT_CARE)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(final_layout);
    let all_attachments = [drawn_colour, depth, resolve_target];
    let attachments = if multisampled {
        &all_attachments[..]
    } else {
        &all_attachments[..2]
    };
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
    let subpass = [if multisampled {
        subpass.resolve_attachments(&resolve_ref)
    } else {
        subpass
    }];
    // Waits for the previous use of the attachments (the swapchain image's acquire, the last
    // frame's colour and depth writes: the multisampled images and the depth image are shared
    // by the frames in flight) before clearing them; and makes the colour writes (the resolve
    // is one) visible to the readback copy after the pass.
    let dependencies = [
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
            .src_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            )
            .dst_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
    ];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(attachments)
        .subpasses(&subpass)
        .dependencies(&dependencies);
    // SAFETY: plain Vulkan call.
    unsafe { device.create_render_pass(&info, None) }.map_err(vk_error("creating a render pass"))
}

/// The pipeline layout and the three pipelines.
pub struct Pipelines {
    pub layout: vk::PipelineLayout,
    pub line: vk::Pipeline,
    pub mesh: vk::Pipeline,
    /// Lines with no depth test and no depth write: drawn last, over everything.
    pub overlay: vk::Pipeline,
}

/// What a pipeline draws: its primitives and whether they are depth-tested.
#[derive(Clone, Copy, PartialEq)]
enum Primitives {
    Lines,
    Triangles,
    LinesOnTop,
}

impl Pipelines {
    /// Null handles, a placeholder while the owner is being built (destroying them is a no-op).
    pub fn null() -> Pipelines {
        Pipelines {
            layout: vk::PipelineLayout::null(),
            line: vk::Pipeline::null(),
            mesh: vk::Pipeline::null(),
            overlay: vk::Pipeline::null(),
        }
    }

    /// Pipelines for `render_pass`, rasterising `samples` samples per pixel (the pass's).
    pub fn new(
        device: &ash::Device,
        render_pass: vk::RenderPass,
        samples: vk::SampleCountFlags,
    ) -> Result<Pipelines> {
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: std::mem::size_of::<PushConstants>() as u32,
        }];
        // SAFETY: plain Vulkan call.
        let layout = unsafe {
            device.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&ranges),
                None,
            )
        }
        .map_err(vk_error("creating a pipeline layout"))?;
        let mut pipelines = Pipelines {
            layout,
            line: vk::Pipeline::null(),
            mesh: vk::Pipeline::null(),
            overlay: vk::Pipeline::null(),
        };
        let made = (|| -> Result<()> {
            let create = |what| create_pipeline(device, render_pass, layout, what, samples);
            pipelines.line = create(Primitives::Lines)?;
            pipelines.mesh = create(Primitives::Triangles)?;
            pipelines.overlay = create(Primitives::LinesOnTop)?;
            Ok(())
        })();
        match made {
            Ok(()) => Ok(pipelines),
            Err(e) => {
                // SAFETY: nothing used the pipelines yet.
                unsafe { pipelines.destroy(device) };
                Err(e)
            }
        }
    }

    /// # Safety
    /// The device must no longer use the pipelines.
    pub unsafe fn destroy(&mut self, device: &ash::Device) {
        // SAFETY: plain Vulkan calls; destroying a null handle is allowed.
        unsafe {
            device.destroy_pipeline(self.line, None);
            device.destroy_pipeline(self.mesh, None);
            device.destroy_pipeline(self.overlay, None);
            device.destroy_pipeline_layout(self.layout, None);
        }
        self.line = vk::Pipeline::null();
        self.mesh = vk::Pipeline::null();
        self.overlay = vk::Pipeline::null();
        self.layout = vk::PipelineLayout::null();
    }
}

fn create_shader(device: &ash::Device, spirv: &[u8]) -> Result<vk::ShaderModule> {
    let code = read_spirv(spirv);
    // SAFETY: plain Vulkan call.
    unsafe { device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&code), None) }
        .map_err(vk_error("creating a shader module"))
}

fn create_pipeline(
    device: &ash::Device,
    render_pass: vk::RenderPass,
    layout: vk::PipelineLayout,
    primitives: Primitives,
    samples: vk::SampleCountFlags,
) -> Result<vk::Pipeline> {
    let (vertex_spirv, fragment_spirv, topology) = match primitives {
        Primitives::Triangles => (MESH_VERT, MESH_FRAG, vk::PrimitiveTopology::TRIANGLE_LIST),
        Primitives::Lines | Primitives::LinesOnTop => {
            (LINE_VERT, LINE_FRAG, vk::PrimitiveTopology::LINE_LIST)
        }
    };
    let vertex = create_shader(device, vertex_spirv)?;
    let fragment = match create_shader(device, fragment_spirv) {
        Ok(f) => f,
        Err(e) => {
            // SAFETY: the module is unused.
            unsafe { device.destroy_shader_module(vertex, None) };
            return Err(e);
        }
    };
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vertex)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(fragment)
            .name(c"main"),
    ];
    // Binding 0: the skinned vertices (a slice of the per-frame ring); binding 1: the static
    // colours, one per vertex, the same for every slice.
    let bindings = [
        vk::VertexInputBindingDescription {
            binding: 0,
            stride: std::mem::size_of::<Vertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        },
        vk::VertexInputBindingDescription {
            binding: 1,
            stride: std::mem::size_of::<VertexColour>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        },
    ];
    // Must match skinning::Vertex (position at 0, normal at 12) and frames::VertexColour, and
    // the inputs of shaders/mesh.vert (locations 0, 1, 2) and shaders/line.vert (0 and 2: the
    // lines read no normal).
    let colour = vk::VertexInputAttributeDescription {
        location: 2,
        binding: 1,
        format: vk::Format::R8G8B8A8_UNORM,
        offset: 0,
    };
    let all_attributes = [
        vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 0,
        },
        vk::VertexInputAttributeDescription {
            location: 1,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 12,
        },
        colour,
    ];
    let line_attributes = [all_attributes[0], colour];
    let attributes = if topology == vk::PrimitiveTopology::LINE_LIST {
        &line_attributes[..]
    } else {
        &all_attributes[..]
    };
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(attributes);
    let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(topology);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        // No culling: meshes from the wild are not consistently wound, and the shading is
        // two-sided.
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    // Coverage is sampled per sample, shading once per pixel (no sample shading): the
    // edges of triangles and lines are smoothed, at little more fragment work.
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
    let depth_tested = primitives != Primitives::LinesOnTop;
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(depth_tested)
        .depth_write_enable(depth_tested)
        .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
    let blend_attachment = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let info = [vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(&rasterization)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .render_pass(render_pass)
        .subpass(0)];
    // SAFETY: plain Vulkan calls; the modules may go once the pipeline exists.
    let result = unsafe {
        let result = device.create_graphics_pipelines(vk::PipelineCache::null(), &info, None);
        device.destroy_shader_module(vertex, None);
        device.destroy_shader_module(fragment, None);
        result
    };
    result
        .map(|p| p[0])
        .map_err(|(_, e)| vk_error("creating a graphics pipeline")(e))
}
