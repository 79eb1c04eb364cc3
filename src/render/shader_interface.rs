//! What the renderer and the shaders of `shaders/` agree on, in one place: the vertex
//! streams (binding 0, the skinned [`Vertex`] records of the per-frame ring that the skinning
//! writes; binding 1, the static [`VertexColour`] of spec §11; binding 2, the textured look's
//! static texture coordinates), the attributes each shader program reads from them, the push
//! constants, the textured look's material set, and the SPIR-V `build.rs` compiles from each
//! file. Every file in `shaders/` says "must match src/render/shader_interface.rs".
//!
//! [`Vertex`] itself is the skinning's (it is written before anything here runs) and knows no
//! Vulkan; this module describes it to Vulkan.

use std::mem::{offset_of, size_of};

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::skinning::Vertex;

/// One vertex's colour in the static colour stream: R, G, B, A as 8-bit unsigned normalised
/// values (`R8G8B8A8_UNORM`, location 2). The shaders multiply the lit (solid) or flat
/// (lines) colour by it, so white leaves the figure as spec §6 draws it.
pub type VertexColour = [u8; 4];

/// The colour every vertex has until a view colours the figure.
pub const WHITE: VertexColour = [255, 255, 255, 255];

/// The pipelines' push constants: the `Push` block of every file in `shaders/`.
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

/// The stages that read the push constants.
pub const PUSH_STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// The one push-constant range of the pipeline layout: all of [`PushConstants`].
pub const PUSH_CONSTANT_RANGES: [vk::PushConstantRange; 1] = [vk::PushConstantRange {
    stage_flags: PUSH_STAGES,
    offset: 0,
    size: size_of::<PushConstants>() as u32,
}];

// Vulkan guarantees 128 bytes of push constants; the shaders' block is 112.
const _: () = assert!(size_of::<PushConstants>() == 112);
// The layout `shaders/*.vert` read: two tightly packed vec3.
const _: () = assert!(size_of::<Vertex>() == 24);

/// Binding 0, the skinned vertices (a slice of the per-frame ring); binding 1, the static
/// colours, one per vertex, the same for every slice. Bound in this order by the figure pass.
pub const VERTEX_BINDINGS: [vk::VertexInputBindingDescription; 2] = [
    vk::VertexInputBindingDescription {
        binding: 0,
        stride: size_of::<Vertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    },
    vk::VertexInputBindingDescription {
        binding: 1,
        stride: size_of::<VertexColour>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    },
];

/// `layout(location = 0) in vec3 position`.
const POSITION: vk::VertexInputAttributeDescription = vk::VertexInputAttributeDescription {
    location: 0,
    binding: 0,
    format: vk::Format::R32G32B32_SFLOAT,
    offset: offset_of!(Vertex, position) as u32,
};

/// `layout(location = 1) in vec3 normal` (the solid figure only).
const NORMAL: vk::VertexInputAttributeDescription = vk::VertexInputAttributeDescription {
    location: 1,
    binding: 0,
    format: vk::Format::R32G32B32_SFLOAT,
    offset: offset_of!(Vertex, normal) as u32,
};

/// `layout(location = 2) in vec4 colour`, from the static colour stream.
const COLOUR: vk::VertexInputAttributeDescription = vk::VertexInputAttributeDescription {
    location: 2,
    binding: 1,
    format: vk::Format::R8G8B8A8_UNORM,
    offset: 0,
};

/// `layout(location = 3) in vec2 uv`, from the static texture coordinates (the textured
/// look only).
const UV: vk::VertexInputAttributeDescription = vk::VertexInputAttributeDescription {
    location: 3,
    binding: 2,
    format: vk::Format::R32G32_SFLOAT,
    offset: 0,
};

/// The textured look's streams: [`VERTEX_BINDINGS`] and binding 2, the static texture
/// coordinates (one `[f32; 2]` per vertex of a slice, the same for every slice).
pub const TEXTURED_BINDINGS: [vk::VertexInputBindingDescription; 3] = [
    VERTEX_BINDINGS[0],
    VERTEX_BINDINGS[1],
    vk::VertexInputBindingDescription {
        binding: 2,
        stride: size_of::<[f32; 2]>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    },
];

/// A material of the textured look: the `Material` block (set 0, binding 1, std140) of
/// `shaders/textured.frag`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct MaterialUniform {
    /// Linear RGBA: glTF's baseColorFactor.
    pub base_colour: [f32; 4],
    /// x: MASK's alpha cutoff (below 0: none); y: 1 for BLEND, 0 otherwise; z, w unused.
    pub alpha: [f32; 4],
}

/// The material set of `shaders/textured.frag`: binding 0 the base colour texture (a combined
/// image sampler), binding 1 the [`MaterialUniform`], both read by the fragment shader.
pub const MATERIAL_SET_BINDINGS: [vk::DescriptorSetLayoutBinding<'static>; 2] = [
    vk::DescriptorSetLayoutBinding {
        binding: 0,
        descriptor_type: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        descriptor_count: 1,
        stage_flags: vk::ShaderStageFlags::FRAGMENT,
        p_immutable_samplers: std::ptr::null(),
        _marker: std::marker::PhantomData,
    },
    vk::DescriptorSetLayoutBinding {
        binding: 1,
        descriptor_type: vk::DescriptorType::UNIFORM_BUFFER,
        descriptor_count: 1,
        stage_flags: vk::ShaderStageFlags::FRAGMENT,
        p_immutable_samplers: std::ptr::null(),
        _marker: std::marker::PhantomData,
    },
];

/// A vertex and a fragment shader compiled by `build.rs`, the vertex attributes the vertex
/// shader reads, and the primitives it is drawn as.
pub struct ShaderProgram {
    pub vertex: &'static [u8],
    pub fragment: &'static [u8],
    pub attributes: &'static [vk::VertexInputAttributeDescription],
    pub topology: vk::PrimitiveTopology,
}

/// The solid figure (spec §6): `shaders/mesh.vert`, `shaders/mesh.frag`.
pub const MESH_PROGRAM: ShaderProgram = ShaderProgram {
    vertex: include_bytes!(concat!(env!("OUT_DIR"), "/mesh.vert.spv")),
    fragment: include_bytes!(concat!(env!("OUT_DIR"), "/mesh.frag.spv")),
    attributes: &[POSITION, NORMAL, COLOUR],
    topology: vk::PrimitiveTopology::TRIANGLE_LIST,
};

/// The textured look (issue 24): `shaders/textured.vert`, `shaders/textured.frag`, over
/// [`TEXTURED_BINDINGS`].
pub const TEXTURED_PROGRAM: ShaderProgram = ShaderProgram {
    vertex: include_bytes!(concat!(env!("OUT_DIR"), "/textured.vert.spv")),
    fragment: include_bytes!(concat!(env!("OUT_DIR"), "/textured.frag.spv")),
    attributes: &[POSITION, NORMAL, UV],
    topology: vk::PrimitiveTopology::TRIANGLE_LIST,
};

/// The wire frame, the bones and the highlighted bone (spec §6, §11): `shaders/line.vert`,
/// `shaders/line.frag`. Lines read no normal.
pub const LINE_PROGRAM: ShaderProgram = ShaderProgram {
    vertex: include_bytes!(concat!(env!("OUT_DIR"), "/line.vert.spv")),
    fragment: include_bytes!(concat!(env!("OUT_DIR"), "/line.frag.spv")),
    attributes: &[POSITION, COLOUR],
    topology: vk::PrimitiveTopology::LINE_LIST,
};

/// A SPIR-V module's words; `read_spv` copies the embedded bytes into `u32`s, so they need no
/// particular alignment.
pub fn spirv_words(bytes: &[u8]) -> Vec<u32> {
    // The bytes come from shaderc at build time: a malformed module is a build bug.
    ash::util::read_spv(&mut std::io::Cursor::new(bytes)).expect("build.rs wrote valid SPIR-V")
}
