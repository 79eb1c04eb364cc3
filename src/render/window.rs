//! The windowed renderer: the layers of [`super`] over a window surface, with two frames in
//! flight. Each frame: wait for its fence, acquire an image, let the caller write the vertex
//! slice, record, submit, present. Out-of-date and suboptimal swapchains are rebuilt before
//! the next acquire; a window with no area draws nothing until it has one again. A change of
//! the sample count (§11 multisampling, [`WindowRenderer::set_samples`]) is made at that
//! rebuild too: new render pass and pipelines, then the swapchain's attachments for them.

use std::time::{Duration, Instant};

use ash::vk;
use winit::raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::attachments::supported_samples;
use super::core::Core;
use super::device::Base;
use super::frames::{FigureBuffers, Frame, Highlight, VertexColour, FRAMES_IN_FLIGHT};
use super::offscreen::begin_figure_commands;
use super::pipelines::{create_render_pass, Pipelines, PushConstants};
use super::swapchain::{choose_surface_format, SurfaceTarget, SwapchainState};
use super::vk_error;
use crate::error::Result;
use crate::render::DrawMode;
use crate::skinning::Vertex;

/// Where one frame's time went (the benchmark's split).
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameTimings {
    /// Waiting for this frame-in-flight's previous submission (GPU work) to finish.
    pub gpu_wait: Duration,
    /// vkAcquireNextImageKHR.
    pub acquire: Duration,
    /// The caller's fill of the mapped vertex slice: skinning, written straight into the
    /// host-visible buffer, so this is also the upload.
    pub skinning: Duration,
    /// Recording the command buffer.
    pub record: Duration,
    /// vkQueueSubmit and vkQueuePresentKHR.
    pub present: Duration,
    pub total: Duration,
}

/// What a draw call did.
#[derive(Clone, Copy, Debug)]
pub enum DrawOutcome {
    Drawn(FrameTimings),
    /// The window has no area (minimised): nothing drawn, nothing to do until it is resized.
    NoArea,
    /// The swapchain was out of date; it is rebuilt on the next call.
    Retry,
}

pub struct WindowRenderer {
    frames: Vec<Frame>,
    figure: FigureBuffers,
    pipelines: Pipelines,
    swapchain: Option<SwapchainState>,
    render_pass: vk::RenderPass,
    /// Samples per pixel of the render pass, the pipelines and the swapchain's attachments.
    samples: vk::SampleCountFlags,
    /// What `set_samples` asked for (one the device offers); made at the next rebuild.
    wanted_samples: vk::SampleCountFlags,
    format: vk::SurfaceFormatKHR,
    present_mode: vk::PresentModeKHR,
    swapchain_loader: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    surface_loader: ash::khr::surface::Instance,
    /// Per frame in flight, the key of the pose its vertex slice holds (see `draw`).
    slice_holds: Vec<Option<u64>>,
    next_frame: usize,
    needs_rebuild: bool,
    base: Base,
    core: Core,
}

impl WindowRenderer {
    /// A renderer for a figure of `mesh_vertex_count` vertices and `bone_count` bones, with
    /// up to `samples` samples per pixel (1: no multisampling; fewer where the device offers
    /// fewer, see [`Self::samples`]).
    ///
    /// # Safety
    /// `display` and `window` are valid handles of a window that outlives the renderer.
    #[allow(clippy::too_many_arguments)]
    pub unsafe fn new(
        validate: bool,
        samples: u32,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        mesh_vertex_count: usize,
        bone_count: usize,
        triangles: &[[u32; 3]],
        edges: &[[u32; 2]],
    ) -> Result<WindowRenderer> {
        let extensions = ash_window::enumerate_required_extensions(display)
            .map_err(vk_error("finding the window system's Vulkan extensions"))?;
        let core = Core::new(validate, extensions)?;
        let surface_loader = ash::khr::surface::Instance::new(&core.entry, &core.instance);
        // SAFETY: the caller guarantees the handles are valid and outlive the renderer.
        let surface = unsafe {
            ash_window::create_surface(&core.entry, &core.instance, display, window, None)
        }
        .map_err(vk_error("creating the window surface"))?;
        let can_present = |physical: vk::PhysicalDevice, family: u32| {
            // SAFETY: plain Vulkan query.
            unsafe { surface_loader.get_physical_device_surface_support(physical, family, surface) }
                .unwrap_or(false)
        };
        let base = match Base::new(&core, true, &can_present) {
            Ok(b) => b,
            Err(e) => {
                // SAFETY: the surface is unused.
                unsafe { surface_loader.destroy_surface(surface, None) };
                return Err(e);
            }
        };
        let swapchain_loader = ash::khr::swapchain::Device::new(&core.instance, &base.device);
        // SAFETY: plain Vulkan queries.
        let (formats, modes) = unsafe {
            (
                surface_loader
                    .get_physical_device_surface_formats(base.physical_device, surface)
                    .unwrap_or_default(),
                surface_loader
                    .get_physical_device_surface_present_modes(base.physical_device, surface)
                    .unwrap_or_default(),
            )
        };
        let format = choose_surface_format(&formats);
        let samples = supported_samples(&core, &base, samples, format.format);
        // FIFO paces the loop by the display and is always there; MAILBOX, where offered,
        // keeps that pacing with less latency.
        let present_mode = if modes.contains(&vk::PresentModeKHR::MAILBOX) {
            vk::PresentModeKHR::MAILBOX
        } else {
            vk::PresentModeKHR::FIFO
        };
        let mut renderer = WindowRenderer {
            frames: Vec::new(),
            figure: FigureBuffers::new_empty(),
            pipelines: Pipelines::null(),
            swapchain: None,
            render_pass: vk::RenderPass::null(),
            samples,
            wanted_samples: samples,
            format,
            present_mode,
            swapchain_loader,
            surface,
            surface_loader,
            slice_holds: Vec::new(),
            next_frame: 0,
            needs_rebuild: true,
            base,
            core,
        };
        // From here on, Drop tears down whatever was made if a step fails.
        (renderer.render_pass, renderer.pipelines) =
            create_pass_and_pipelines(&renderer.base, format.format, samples)?;
        renderer.figure = FigureBuffers::new(
            &mut renderer.base,
            mesh_vertex_count,
            bone_count,
            triangles,
            edges,
        )?;
        for _ in 0..FRAMES_IN_FLIGHT {
            let frame = Frame::new(&renderer.base)?;
            renderer.frames.push(frame);
        }
        Ok(renderer)
    }

    /// The samples per pixel the window is drawn with (from the next frame on, after
    /// [`Self::set_samples`]).
    pub fn samples(&self) -> u32 {
        self.wanted_samples.as_raw()
    }

    /// Draws from the next frame on with up to `requested` samples per pixel (1: no
    /// multisampling; fewer where the device offers fewer). Returns the count it will use.
    pub fn set_samples(&mut self, requested: u32) -> u32 {
        self.wanted_samples =
            supported_samples(&self.core, &self.base, requested, self.format.format);
        if self.wanted_samples != self.samples {
            self.needs_rebuild = true;
        }
        self.wanted_samples.as_raw()
    }

    /// Sets the static per-vertex colours (§11 views), one per vertex of a slice (mesh, then
    /// two per bone). Waits for the device to be idle first, since frames in flight read the
    /// buffer: this is for a change of view or selection (a key press), not for every frame.
    pub fn set_colours(&mut self, colours: &[VertexColour]) -> Result<()> {
        // SAFETY: plain Vulkan call; after it no submission reads the colour buffer.
        unsafe { self.base.device.device_wait_idle() }
            .map_err(vk_error("waiting for the device"))?;
        self.figure.set_colours(colours);
        Ok(())
    }

    /// The window changed size: rebuild the swapchain before the next acquire.
    pub fn resized(&mut self) {
        self.needs_rebuild = true;
    }

    fn rebuild(&mut self, window_size: (u32, u32)) -> Result<()> {
        // SAFETY: plain Vulkan call; after it no frame uses the old swapchain's objects.
        unsafe { self.base.device.device_wait_idle() }
            .map_err(vk_error("waiting for the device"))?;
        // A new sample count: a new pass and pipelines first (on failure the old ones stay
        // whole), the old ones destroyed after the framebuffers made for them.
        let replaced = if self.wanted_samples != self.samples {
            let (pass, pipelines) =
                create_pass_and_pipelines(&self.base, self.format.format, self.wanted_samples)?;
            self.samples = self.wanted_samples;
            Some((
                std::mem::replace(&mut self.render_pass, pass),
                std::mem::replace(&mut self.pipelines, pipelines),
            ))
        } else {
            None
        };
        let old = self.swapchain.take();
        let target = SurfaceTarget {
            loader: &self.swapchain_loader,
            surface_loader: &self.surface_loader,
            surface: self.surface,
            format: self.format,
            present_mode: self.present_mode,
            render_pass: self.render_pass,
            samples: self.samples,
        };
        let made = SwapchainState::new(
            &mut self.base,
            &target,
            window_size,
            old.as_ref()
                .map_or(vk::SwapchainKHR::null(), |s| s.swapchain),
        );
        if let Some(mut old) = old {
            // SAFETY: the device is idle; the new swapchain has taken over the surface.
            unsafe { old.destroy(&mut self.base, &self.swapchain_loader) };
        }
        if let Some((pass, mut pipelines)) = replaced {
            // SAFETY: the device is idle and the framebuffers of this pass are gone.
            unsafe {
                pipelines.destroy(&self.base.device);
                self.base.device.destroy_render_pass(pass, None);
            }
        }
        self.swapchain = made?;
        self.needs_rebuild = false;
        Ok(())
    }

    /// Draws one frame. `fill` writes the figure into the frame's vertex slice (mesh
    /// `[..V]`, bone endpoints `[V..]`); `push` gives the push constants for the drawing
    /// size (width, height). `pose` names what `fill` writes (the same key, the same
    /// vertices): a slice that already holds it is drawn again as it is, so a still pose
    /// that is orbited, or a motion frame shown for several display frames, is skinned
    /// once per slice, not once per display frame. `highlight` draws a bone over the figure.
    pub fn draw(
        &mut self,
        window_size: (u32, u32),
        mode: DrawMode,
        highlight: Option<Highlight>,
        pose: u64,
        fill: impl FnOnce(&mut [Vertex]),
        push: impl FnOnce(u32, u32) -> PushConstants,
    ) -> Result<DrawOutcome> {
        let start = Instant::now();
        if window_size.0 == 0 || window_size.1 == 0 {
            // Minimised: acquiring would fail or block; the caller waits for a resize.
            self.needs_rebuild = true;
            return Ok(DrawOutcome::NoArea);
        }
        if self.needs_rebuild || self.swapchain.is_none() {
            self.rebuild(window_size)?;
        }
        let Some(swapchain) = self.swapchain.as_ref() else {
            return Ok(DrawOutcome::NoArea);
        };
        let device = &self.base.device;
        let frame = &self.frames[self.next_frame];
        let mut timings = FrameTimings::default();

        let t = Instant::now();
        // SAFETY: plain Vulkan call.
        unsafe { device.wait_for_fences(&[frame.fence], true, u64::MAX) }
            .map_err(vk_error("waiting for a frame"))?;
        timings.gpu_wait = t.elapsed();

        let t = Instant::now();
        // SAFETY: plain Vulkan call; the semaphore is unsignalled (its last wait completed
        // with the fence above).
        let acquired = unsafe {
            self.swapchain_loader.acquire_next_image(
                swapchain.swapchain,
                u64::MAX,
                frame.image_available,
                vk::Fence::null(),
            )
        };
        timings.acquire = t.elapsed();
        let image = match acquired {
            Ok((image, suboptimal)) => {
                // Drawn anyway; rebuilt before the next acquire.
                self.needs_rebuild |= suboptimal;
                image as usize
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.needs_rebuild = true;
                return Ok(DrawOutcome::Retry);
            }
            Err(e) => return Err(vk_error("acquiring a swapchain image")(e)),
        };

        let t = Instant::now();
        if self.slice_holds.len() != self.frames.len() {
            self.slice_holds = vec![None; self.frames.len()];
        }
        if self.slice_holds[self.next_frame] != Some(pose) {
            fill(self.figure.slice_mut(self.next_frame));
            self.slice_holds[self.next_frame] = Some(pose);
        }
        timings.skinning = t.elapsed();

        let t = Instant::now();
        let extent = swapchain.extent;
        let push = push(extent.width, extent.height);
        let cb = frame.command_buffer;
        // SAFETY: plain Vulkan calls; the fence wait above means the command buffer is no
        // longer in use.
        unsafe {
            begin_figure_commands(
                device,
                cb,
                self.render_pass,
                swapchain.framebuffers[image],
                extent,
            )?;
            self.figure.cmd_draw(
                device,
                cb,
                &self.pipelines,
                self.next_frame,
                mode,
                &push,
                highlight,
                extent,
            );
            device.cmd_end_render_pass(cb);
            device
                .end_command_buffer(cb)
                .map_err(vk_error("ending a command buffer"))?;
        }
        timings.record = t.elapsed();

        let t = Instant::now();
        let wait = [frame.image_available];
        let stages = [vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT];
        let signal = [swapchain.render_finished[image]];
        let cbs = [cb];
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(&wait)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cbs)
            .signal_semaphores(&signal)];
        let swapchains = [swapchain.swapchain];
        let indices = [image as u32];
        // SAFETY: plain Vulkan calls. The fence is reset only now that a submission that
        // signals it is certain to follow (an early return above leaves it signalled).
        let presented = unsafe {
            device
                .reset_fences(&[frame.fence])
                .map_err(vk_error("resetting a fence"))?;
            device
                .queue_submit(self.base.queue, &submit, frame.fence)
                .map_err(vk_error("submitting a frame"))?;
            self.swapchain_loader.queue_present(
                self.base.queue,
                &vk::PresentInfoKHR::default()
                    .wait_semaphores(&signal)
                    .swapchains(&swapchains)
                    .image_indices(&indices),
            )
        };
        timings.present = t.elapsed();
        match presented {
            Ok(suboptimal) => self.needs_rebuild |= suboptimal,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.needs_rebuild = true,
            Err(e) => return Err(vk_error("presenting a frame")(e)),
        }
        self.next_frame = (self.next_frame + 1) % FRAMES_IN_FLIGHT;
        timings.total = start.elapsed();
        Ok(DrawOutcome::Drawn(timings))
    }
}

/// The window's render pass (ending in PRESENT_SRC) and its pipelines, for `samples`.
fn create_pass_and_pipelines(
    base: &Base,
    format: vk::Format,
    samples: vk::SampleCountFlags,
) -> Result<(vk::RenderPass, Pipelines)> {
    let pass = create_render_pass(
        &base.device,
        format,
        base.depth_format,
        samples,
        vk::ImageLayout::PRESENT_SRC_KHR,
    )?;
    match Pipelines::new(&base.device, pass, samples) {
        Ok(pipelines) => Ok((pass, pipelines)),
        Err(e) => {
            // SAFETY: nothing used the pass.
            unsafe { base.device.destroy_render_pass(pass, None) };
            Err(e)
        }
    }
}

impl Drop for WindowRenderer {
    fn drop(&mut self) {
        // SAFETY: after the idle wait nothing is in use; objects go in reverse creation order,
        // then `base` (allocator, pool, device) and `core` (messenger, instance) drop.
        unsafe {
            let _ = self.base.device.device_wait_idle();
            for frame in &mut self.frames {
                frame.destroy(&self.base);
            }
            if let Some(mut swapchain) = self.swapchain.take() {
                swapchain.destroy(&mut self.base, &self.swapchain_loader);
            }
            self.figure.destroy(&mut self.base);
            self.pipelines.destroy(&self.base.device);
            self.base.device.destroy_render_pass(self.render_pass, None);
            self.surface_loader.destroy_surface(self.surface, None);
        }
        let _ = &self.core;
    }
}
