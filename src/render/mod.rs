//! The explicit Vulkan renderer (spec §6, §9, §10, §11): one [`renderer::Renderer`] that
//! draws the figure pass into one of two targets, the window ([`window`]: acquire and present)
//! or an offscreen image ([`offscreen`]: copy out).
//!
//! The layers are types, one file each (hypermine style): [`core::Core`] (entry, instance,
//! validation messenger) → [`device::Device`] (physical device, device, queue, allocator) →
//! the guards every object lives in ([`owned`]) and the buffers and images
//! ([`resources`]) → [`shader_interface`] (vertex streams, push constants, SPIR-V) →
//! [`pipelines`] → [`pass::FigurePass`] (the render pass and its pipelines, and the one
//! function that records it from a [`pass::DrawParams`]) over [`figure::FigureBuffers`] (the
//! vertex ring the skinning writes into, the indices, the static colours of §11) and the
//! [`frames`] in flight. The targets hold their own images: [`swapchain`] and the draw
//! [`attachments`] (depth, and the multisampled colour) for the window, the colour image and
//! the readback buffer for the offscreen picture. [`renderer`] runs a frame in five steps:
//! wait, acquire, fill, record, submit. docs/renderer.md tells the design.
//!
//! The renderer knows nothing of OBJ or BVH: it draws a triangle list and a line list over
//! [`crate::skinning::Vertex`] records that the caller fills every frame, each vertex times a
//! colour the caller sets when it changes, and optionally one bone's line over everything.

pub mod attachments;
pub mod core;
pub mod device;
pub mod figure;
pub mod frames;
pub mod looks;
pub mod offscreen;
pub mod owned;
pub mod pass;
pub mod pipelines;
pub mod renderer;
pub mod resources;
pub mod shader_interface;
pub mod swapchain;
pub mod textures;
pub mod window;

/// How the figure is drawn (§6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawMode {
    Wire,
    Solid,
}

impl DrawMode {
    pub fn name(self) -> &'static str {
        match self {
            DrawMode::Wire => "wire",
            DrawMode::Solid => "solid",
        }
    }
}

/// The sample counts the renderer can be asked for, and `--samples` takes: Vulkan's counts a
/// device may offer for a 2D colour attachment, up to 8 (16 and above are rare and add little
/// at these line widths).
pub const SAMPLE_COUNTS: [u32; 4] = [1, 2, 4, 8];

/// The one line §8 asks for when there is no Vulkan device to draw with.
pub const NO_DEVICE: &str =
    "no Vulkan device found; install a Vulkan driver (Debian: mesa-vulkan-drivers provides lavapipe)";
