//! The explicit Vulkan renderer (SPEC §6, §9, §10), in layers that are types, one file each
//! (hypermine style): [`core::Core`] (entry, instance, validation messenger) →
//! [`device::Base`] (physical device, device, queue, allocator) → [`swapchain::SwapchainState`]
//! or [`offscreen::OffscreenTarget`] (each with its [`attachments::DrawAttachments`]: depth and
//! the multisampled colour of §11) → [`pipelines::Pipelines`] → [`frames`] (frames in flight,
//! the host-visible vertex ring the skinning writes into, and the static per-vertex colours of
//! §11's views). [`window::WindowRenderer`] and [`offscreen::HeadlessRenderer`] own a whole
//! stack each.
//!
//! The renderer knows nothing of OBJ or BVH: it draws a triangle list and a line list over
//! [`crate::skinning::Vertex`] records that the caller fills every frame, each vertex times a
//! colour the caller sets when it changes, and optionally one bone's line over everything.

pub mod attachments;
pub mod core;
pub mod device;
pub mod frames;
pub mod offscreen;
pub mod pipelines;
pub mod swapchain;
pub mod window;

use ash::vk;

use crate::error::Error;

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

/// The sample counts the renderer can be asked for (and `--samples` takes) (Vulkan's counts a device may offer for a 2D colour
/// attachment, up to 8; 16 and above are rare and add little at these line widths).
pub const SAMPLE_COUNTS: [u32; 4] = [1, 2, 4, 8];

/// The one line §8 asks for when there is no Vulkan device to draw with.
pub const NO_DEVICE: &str =
    "no Vulkan device found; install a Vulkan driver (Debian: mesa-vulkan-drivers provides lavapipe)";

/// A failed Vulkan call as the crate's error: what was being done and Vulkan's result code.
pub fn vk_error(what: &'static str) -> impl FnOnce(vk::Result) -> Error {
    Error::vulkan(what)
}

/// A failed gpu-allocator request as the crate's error.
pub fn allocation_error(what: &str) -> impl FnOnce(gpu_allocator::AllocationError) -> Error + '_ {
    move |err| Error::Allocation {
        what: what.to_string(),
        message: err.to_string(),
    }
}

/// Loads a SPIR-V module compiled by `build.rs`; `read_spv` copies it into `u32` words, so
/// the embedded bytes need no particular alignment.
pub fn read_spirv(bytes: &[u8]) -> Vec<u32> {
    // The bytes come from shaderc at build time: a malformed module is a build bug.
    ash::util::read_spv(&mut std::io::Cursor::new(bytes)).expect("build.rs wrote valid SPIR-V")
}
