//! The pipelines of spec §6 and §11, made from the programs of [`super::shader_interface`]:
//! the wire frame and the bones (a line list), the solid figure (a triangle list, lit), and
//! the highlighted bone (lines again, with no depth test, drawn over everything), and for a
//! figure with a textured look its four (opaque or blended, culled or double-sided). Viewport and
//! scissor are dynamic, so a resize does not rebuild them; the render pass's sample count does.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::owned::Owned;
use super::shader_interface::{
    spirv_words, ShaderProgram, LINE_PROGRAM, MATERIAL_SET_BINDINGS, MESH_PROGRAM,
    PUSH_CONSTANT_RANGES, TEXTURED_BINDINGS, TEXTURED_PROGRAM, VERTEX_BINDINGS,
};
use crate::error::{Error, Result};

/// The three pipelines and their layout, and the textured look's when the figure has one;
/// declared in the order they drop: the pipelines before the layout they were made with.
pub struct Pipelines {
    pub textured: Option<TexturedPipelines>,
    pub line: Owned<vk::Pipeline>,
    pub mesh: Owned<vk::Pipeline>,
    /// Lines with no depth test and no depth write: drawn last, over everything.
    pub overlay: Owned<vk::Pipeline>,
    pub layout: Owned<vk::PipelineLayout>,
}

/// The textured look's pipelines (issue 24), one per way a material is drawn: opaque (OPAQUE
/// and MASK, the shader discards below the cutoff) or blended (BLEND: over what is drawn,
/// depth-tested but not written), each culling back faces or double-sided; and their layout,
/// the material set's layout and the push constants.
pub struct TexturedPipelines {
    pub opaque: Owned<vk::Pipeline>,
    pub opaque_double_sided: Owned<vk::Pipeline>,
    pub blend: Owned<vk::Pipeline>,
    pub blend_double_sided: Owned<vk::Pipeline>,
    pub layout: Owned<vk::PipelineLayout>,
    _set_layout: Owned<vk::DescriptorSetLayout>,
}

impl TexturedPipelines {
    /// The pipeline for a material that `blend`s or not, double-sided or not.
    pub fn for_material(&self, blend: bool, double_sided: bool) -> vk::Pipeline {
        match (blend, double_sided) {
            (false, false) => self.opaque.handle(),
            (false, true) => self.opaque_double_sided.handle(),
            (true, false) => self.blend.handle(),
            (true, true) => self.blend_double_sided.handle(),
        }
    }
}

/// What a pipeline draws.
#[derive(Clone, Copy, PartialEq)]
enum Primitives {
    Lines,
    Triangles,
    LinesOnTop,
    Textured { blend: bool, double_sided: bool },
}

impl Primitives {
    fn program(self) -> &'static ShaderProgram {
        match self {
            Primitives::Triangles => &MESH_PROGRAM,
            Primitives::Lines | Primitives::LinesOnTop => &LINE_PROGRAM,
            Primitives::Textured { .. } => &TEXTURED_PROGRAM,
        }
    }

    fn bindings(self) -> &'static [vk::VertexInputBindingDescription] {
        match self {
            Primitives::Textured { .. } => &TEXTURED_BINDINGS,
            _ => &VERTEX_BINDINGS,
        }
    }

    fn depth_tested(self) -> bool {
        self != Primitives::LinesOnTop
    }

    /// Blended parts are depth-tested against the opaque ones but do not hide each other.
    fn depth_written(self) -> bool {
        match self {
            Primitives::LinesOnTop => false,
            Primitives::Textured { blend, .. } => !blend,
            _ => true,
        }
    }

    fn blended(self) -> bool {
        matches!(self, Primitives::Textured { blend: true, .. })
    }

    /// Back faces culled only for a textured material that is not double-sided (glTF's
    /// rule); everything else is drawn from both sides (meshes from the wild are not
    /// consistently wound, and the shading is two-sided).
    fn cull(self) -> vk::CullModeFlags {
        match self {
            Primitives::Textured {
                double_sided: false,
                ..
            } => vk::CullModeFlags::BACK,
            _ => vk::CullModeFlags::NONE,
        }
    }
}

/// What every pipeline of the figure pass is made for.
struct PassSetup<'a> {
    device: &'a Arc<Device>,
    render_pass: vk::RenderPass,
    samples: vk::SampleCountFlags,
}

/// A pipeline layout over `set_layouts` and the push constants.
fn create_layout(
    device: &Arc<Device>,
    set_layouts: &[vk::DescriptorSetLayout],
) -> Result<Owned<vk::PipelineLayout>> {
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(set_layouts)
        .push_constant_ranges(&PUSH_CONSTANT_RANGES);
    // SAFETY: plain Vulkan call, made from `device`.
    unsafe {
        Owned::create(device, "creating a pipeline layout", |raw| {
            raw.create_pipeline_layout(&info, None)
        })
    }
}

/// The layout of a material's descriptor set ([`MATERIAL_SET_BINDINGS`]). The pass's
/// pipelines and the looks' sets each make their own from the same bindings, so the pass can
/// be rebuilt (a new sample count) while the sets stay: layouts defined alike are compatible.
pub fn create_material_set_layout(device: &Arc<Device>) -> Result<Owned<vk::DescriptorSetLayout>> {
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&MATERIAL_SET_BINDINGS);
    // SAFETY: plain Vulkan call, made from `device`.
    unsafe {
        Owned::create(device, "creating a descriptor set layout", |raw| {
            raw.create_descriptor_set_layout(&info, None)
        })
    }
}

impl Pipelines {
    /// Pipelines for `render_pass`, rasterising `samples` samples per pixel (the pass's), and
    /// the textured look's when `textured`.
    pub fn new(
        device: &Arc<Device>,
        render_pass: vk::RenderPass,
        samples: vk::SampleCountFlags,
        textured: bool,
    ) -> Result<Pipelines> {
        let layout = create_layout(device, &[])?;
        let setup = PassSetup {
            device,
            render_pass,
            samples,
        };
        let textured = if textured {
            Some(setup.create_textured()?)
        } else {
            None
        };
        let l = layout.handle();
        Ok(Pipelines {
            textured,
            line: setup.create_pipeline(Primitives::Lines, l)?,
            mesh: setup.create_pipeline(Primitives::Triangles, l)?,
            overlay: setup.create_pipeline(Primitives::LinesOnTop, l)?,
            layout,
        })
    }
}

impl PassSetup<'_> {
    fn create_textured(&self) -> Result<TexturedPipelines> {
        let set_layout = create_material_set_layout(self.device)?;
        let layout = create_layout(self.device, &[set_layout.handle()])?;
        let l = layout.handle();
        let textured = |blend, double_sided| {
            self.create_pipeline(
                Primitives::Textured {
                    blend,
                    double_sided,
                },
                l,
            )
        };
        Ok(TexturedPipelines {
            opaque: textured(false, false)?,
            opaque_double_sided: textured(false, true)?,
            blend: textured(true, false)?,
            blend_double_sided: textured(true, true)?,
            layout,
            _set_layout: set_layout,
        })
    }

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
    fn create_pipeline(
        &self,
        primitives: Primitives,
        layout: vk::PipelineLayout,
    ) -> Result<Owned<vk::Pipeline>> {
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
            .vertex_binding_descriptions(primitives.bindings())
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
        let depth = depth_state(primitives.depth_tested(), primitives.depth_written());
        let blend_attachment = [blend_state(primitives.blended())];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let rasterization = rasterization_state(primitives.cull());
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

/// Front faces are counter-clockwise as seen in the picture (glTF's winding: the camera's
/// projection keeps the picture upright, so a face seen from its front turns the same way).
fn rasterization_state(
    cull: vk::CullModeFlags,
) -> vk::PipelineRasterizationStateCreateInfo<'static> {
    vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(cull)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0)
}

/// Straight alpha over what is drawn (BLEND), or the colour written as it is.
fn blend_state(blended: bool) -> vk::PipelineColorBlendAttachmentState {
    let written = vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA);
    if !blended {
        return written;
    }
    written
        .blend_enable(true)
        .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
        .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
        .color_blend_op(vk::BlendOp::ADD)
        .src_alpha_blend_factor(vk::BlendFactor::ONE)
        .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
        .alpha_blend_op(vk::BlendOp::ADD)
}

fn depth_state(tested: bool, written: bool) -> vk::PipelineDepthStencilStateCreateInfo<'static> {
    vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(tested)
        .depth_write_enable(written)
        .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL)
}
