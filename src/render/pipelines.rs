//! The pipelines of spec §6 and §11, made from the programs of [`super::shader_interface`]:
//! the wire frame and the bones (a line list), the solid figure (a triangle list, lit), and
//! the highlighted bone (lines again, with no depth test, drawn over everything). Viewport and
//! scissor are dynamic, so a resize does not rebuild them; the render pass's sample count does.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::owned::Owned;
use super::shader_interface::{
    spirv_words, ShaderProgram, LINE_PROGRAM, MESH_PROGRAM, PUSH_CONSTANT_RANGES, VERTEX_BINDINGS,
};
use crate::error::{Error, Result};

/// The three pipelines and their layout, declared in the order they drop: the pipelines
/// before the layout they were made with.
pub struct Pipelines {
    pub line: Owned<vk::Pipeline>,
    pub mesh: Owned<vk::Pipeline>,
    /// Lines with no depth test and no depth write: drawn last, over everything.
    pub overlay: Owned<vk::Pipeline>,
    pub layout: Owned<vk::PipelineLayout>,
}

/// What a pipeline draws: its primitives and whether they are depth-tested.
#[derive(Clone, Copy, PartialEq)]
enum Primitives {
    Lines,
    Triangles,
    LinesOnTop,
}

impl Primitives {
    fn program(self) -> &'static ShaderProgram {
        match self {
            Primitives::Triangles => &MESH_PROGRAM,
            Primitives::Lines | Primitives::LinesOnTop => &LINE_PROGRAM,
        }
    }

    fn depth_tested(self) -> bool {
        self != Primitives::LinesOnTop
    }
}

/// What every pipeline of the figure pass is made for.
struct PassSetup<'a> {
    device: &'a Arc<Device>,
    render_pass: vk::RenderPass,
    layout: vk::PipelineLayout,
    samples: vk::SampleCountFlags,
}

impl Pipelines {
    /// Pipelines for `render_pass`, rasterising `samples` samples per pixel (the pass's).
    pub fn new(
        device: &Arc<Device>,
        render_pass: vk::RenderPass,
        samples: vk::SampleCountFlags,
    ) -> Result<Pipelines> {
        let info =
            vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&PUSH_CONSTANT_RANGES);
        // SAFETY: plain Vulkan call, made from `device`.
        let layout = unsafe {
            Owned::create(device, "creating a pipeline layout", |raw| {
                raw.create_pipeline_layout(&info, None)
            })
        }?;
        let setup = PassSetup {
            device,
            render_pass,
            layout: layout.handle(),
            samples,
        };
        Ok(Pipelines {
            line: setup.create_pipeline(Primitives::Lines)?,
            mesh: setup.create_pipeline(Primitives::Triangles)?,
            overlay: setup.create_pipeline(Primitives::LinesOnTop)?,
            layout,
        })
    }
}

impl PassSetup<'_> {
    fn create_shader(&self, spirv: &[u8]) -> Result<Owned<vk::ShaderModule>> {
        let code = spirv_words(spirv);
        let info = vk::ShaderModuleCreateInfo::default().code(&code);
        // SAFETY: plain Vulkan call, made from `self.device`.
        unsafe {
            Owned::create(self.device, "creating a shader module", |raw| {
                raw.create_shader_module(&info, None)
            })
        }
    }

    /// One pipeline; its shader modules go when it exists.
    fn create_pipeline(&self, primitives: Primitives) -> Result<Owned<vk::Pipeline>> {
        let program = primitives.program();
        let vertex = self.create_shader(program.vertex)?;
        let fragment = self.create_shader(program.fragment)?;
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vertex.handle())
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fragment.handle())
                .name(c"main"),
        ];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&VERTEX_BINDINGS)
            .vertex_attribute_descriptions(program.attributes);
        let input_assembly =
            vk::PipelineInputAssemblyStateCreateInfo::default().topology(program.topology);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        // Coverage is sampled per sample, shading once per pixel (no sample shading): the
        // edges of triangles and lines are smoothed, at little more fragment work.
        let multisample =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(self.samples);
        let depth = depth_state(primitives.depth_tested());
        let blend_attachment = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let rasterization = rasterization_state();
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
            .layout(self.layout)
            .render_pass(self.render_pass)
            .subpass(0)];
        // SAFETY: plain Vulkan call; every pointer in `info` refers to locals of this function.
        let made = unsafe {
            self.device
                .raw
                .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
        };
        let pipeline = made.map_err(|(_, e)| Error::vulkan("creating a graphics pipeline")(e))?[0];
        // SAFETY: the pipeline is this device's, owned from here on.
        Ok(unsafe { Owned::new(self.device, pipeline) })
    }
}

fn rasterization_state() -> vk::PipelineRasterizationStateCreateInfo<'static> {
    vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        // No culling: meshes from the wild are not consistently wound, and the shading is
        // two-sided.
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0)
}

fn depth_state(tested: bool) -> vk::PipelineDepthStencilStateCreateInfo<'static> {
    vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(tested)
        .depth_write_enable(tested)
        .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL)
}
