//! The per-frame vertex data shared by the skinning (which writes it) and the renderer (which
//! streams it to the GPU). Vulkan-free on purpose: the skinning writes straight into the mapped
//! slice of the renderer's host-visible buffer through `&mut [Vertex]`.

use bytemuck::{Pod, Zeroable};

/// One mesh vertex as the shaders see it: the vertex stream of binding 0 (location 0: position,
/// location 1: normal; stride 24 bytes), which `src/render/shader_interface.rs` describes to
/// Vulkan and `shaders/mesh.vert` and `shaders/line.vert` read.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}
