//! The window as a target of the [`Renderer`]: a surface and its swapchain, two frames in
//! flight, acquire before the pass and present after it. Out-of-date and suboptimal
//! swapchains are rebuilt before the next acquire; a window with no area draws nothing until
//! it has one again. A change of the sample count (spec §11 multisampling,
//! [`WindowRenderer::set_samples`]) is made at that rebuild too: a new figure pass, then the
//! swapchain's attachments and framebuffers for it.

use std::sync::Arc;

use ash::vk;
use winit::raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::attachments::supported_samples;
use super::core::Core;
use super::device::{CanPresent, Device};
use super::figure::Geometry;
use super::looks::LookDesc;
use super::pass::{DrawParams, FigurePass};
use super::renderer::{FrameTimings, Renderer, Target};
use super::swapchain::{choose_surface_format, Swapchain, SwapchainDesc};
use crate::error::{Error, Result};
use crate::skinning::Vertex;

/// The renderer of the viewer window.
pub type WindowRenderer = Renderer<WindowTarget>;

/// What a draw call did.
#[derive(Clone, Copy, Debug)]
pub enum DrawOutcome {
    Drawn(FrameTimings),
    /// The window has no area (minimised): nothing drawn, nothing to do until it is resized.
    NoArea,
    /// The swapchain was out of date; it is rebuilt on the next call.
    Retry,
}

/// A window's surface, destroyed when it drops (after the swapchain made for it, which its
/// holder declares first).
struct Surface {
    loader: ash::khr::surface::Instance,
    handle: vk::SurfaceKHR,
    _core: Arc<Core>,
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: plain Vulkan call; the swapchain of this surface is gone (module docs).
        unsafe { self.loader.destroy_surface(self.handle, None) }
    }
}

/// The window's surface and swapchain, and how it is drawn.
pub struct WindowTarget {
    /// `None` until the first draw, and while the window has no area.
    swapchain: Option<Swapchain>,
    surface: Surface,
    format: vk::SurfaceFormatKHR,
    present_mode: vk::PresentModeKHR,
    /// What `set_samples` asked for (one the device offers); made at the next rebuild.
    wanted_samples: vk::SampleCountFlags,
    needs_rebuild: bool,
    device: Arc<Device>,
}

impl WindowTarget {
    fn new(device: &Arc<Device>, surface: Surface, samples: u32) -> WindowTarget {
        let physical = device.physical_device;
        // SAFETY: plain Vulkan queries.
        let (formats, modes) = unsafe {
            (
                surface
                    .loader
                    .get_physical_device_surface_formats(physical, surface.handle)
                    .unwrap_or_default(),
                surface
                    .loader
                    .get_physical_device_surface_present_modes(physical, surface.handle)
                    .unwrap_or_default(),
            )
        };
        let format = choose_surface_format(&formats);
        // FIFO paces the loop by the display and is always there; MAILBOX, where offered,
        // keeps that pacing with less latency.
        let present_mode = if modes.contains(&vk::PresentModeKHR::MAILBOX) {
            vk::PresentModeKHR::MAILBOX
        } else {
            vk::PresentModeKHR::FIFO
        };
        WindowTarget {
            swapchain: None,
            wanted_samples: supported_samples(device, samples, format.format),
            surface,
            format,
            present_mode,
            needs_rebuild: true,
            device: device.clone(),
        }
    }

    /// A new swapchain for `pass` and a window of `window_size`, in place of the old one.
    fn rebuild(&mut self, pass: &FigurePass, window_size: (u32, u32)) -> Result<()> {
        let desc = SwapchainDesc {
            surface_loader: &self.surface.loader,
            surface: self.surface.handle,
            format: self.format,
            present_mode: self.present_mode,
        };
        let old = self.swapchain.take();
        let old_handle = old
            .as_ref()
            .map_or(vk::SwapchainKHR::null(), Swapchain::handle);
        let made = Swapchain::new(&self.device, &desc, pass, window_size, old_handle);
        // The device is idle (the caller waited), and the new swapchain has taken over the
        // surface: the old one may go, whether or not the new one was made.
        drop(old);
        self.swapchain = made?;
        self.needs_rebuild = false;
        Ok(())
    }

    fn swapchain(&self) -> &Swapchain {
        self.swapchain
            .as_ref()
            .expect("a frame is drawn only into a window that has a swapchain")
    }
}

impl Target for WindowTarget {
    const FRAMES_IN_FLIGHT: usize = 2;

    fn extent(&self) -> vk::Extent2D {
        self.swapchain().extent
    }

    fn acquire(&mut self, image_available: vk::Semaphore) -> Result<Option<usize>> {
        // SAFETY: plain Vulkan call; the semaphore is unsignalled (its last wait completed
        // with the fence the renderer waited on).
        let acquired = unsafe {
            self.device.swapchain_functions().acquire_next_image(
                self.swapchain().handle(),
                u64::MAX,
                image_available,
                vk::Fence::null(),
            )
        };
        match acquired {
            Ok((image, suboptimal)) => {
                // Drawn anyway; rebuilt before the next acquire.
                self.needs_rebuild |= suboptimal;
                Ok(Some(image as usize))
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.needs_rebuild = true;
                Ok(None)
            }
            Err(e) => Err(Error::vulkan("acquiring a swapchain image")(e)),
        }
    }

    fn framebuffer(&self, image: usize) -> vk::Framebuffer {
        self.swapchain().framebuffer(image)
    }

    unsafe fn cmd_after_pass(&self, _cb: vk::CommandBuffer, _image: usize) {
        // The pass leaves the image in PRESENT_SRC; presentation needs nothing recorded.
    }

    fn semaphores(
        &self,
        image_available: vk::Semaphore,
        image: usize,
    ) -> (Option<vk::Semaphore>, Option<vk::Semaphore>) {
        (
            Some(image_available),
            Some(self.swapchain().render_finished(image)),
        )
    }

    /// Present: `image` once its submission has signalled its render-finished semaphore.
    fn finish(&mut self, image: usize) -> Result<()> {
        let signal = [self.swapchain().render_finished(image)];
        let swapchains = [self.swapchain().handle()];
        let indices = [image as u32];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&signal)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: plain Vulkan call; the image was acquired and its drawing submitted.
        let presented = unsafe {
            self.device
                .swapchain_functions()
                .queue_present(self.device.queue, &info)
        };
        match presented {
            Ok(suboptimal) => self.needs_rebuild |= suboptimal,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.needs_rebuild = true,
            Err(e) => return Err(Error::vulkan("presenting a frame")(e)),
        }
        Ok(())
    }
}

impl Renderer<WindowTarget> {
    /// A renderer for `geometry` (with its textured `look`, if any) in the window of
    /// `display` and `window`, with up to `samples` samples per pixel (1: no multisampling;
    /// fewer where the device offers fewer, see [`Self::samples`]).
    ///
    /// # Safety
    /// `display` and `window` are valid handles of a window that outlives the renderer.
    pub unsafe fn new(
        validate: bool,
        samples: u32,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        geometry: &Geometry<'_>,
        look: Option<&LookDesc>,
    ) -> Result<WindowRenderer> {
        let extensions = ash_window::enumerate_required_extensions(display).map_err(
            Error::vulkan("finding the window system's Vulkan extensions"),
        )?;
        let core = Arc::new(Core::new(validate, extensions)?);
        // SAFETY: the caller guarantees the handles are valid and outlive the renderer.
        let handle = unsafe {
            ash_window::create_surface(&core.entry, core.instance(), display, window, None)
        }
        .map_err(Error::vulkan("creating the window surface"))?;
        let surface = Surface {
            loader: ash::khr::surface::Instance::new(&core.entry, core.instance()),
            handle,
            _core: core.clone(),
        };
        let can_present: CanPresent<'_> = &|physical, family| {
            // SAFETY: plain Vulkan query.
            unsafe {
                surface
                    .loader
                    .get_physical_device_surface_support(physical, family, surface.handle)
            }
            .unwrap_or(false)
        };
        let device = Device::new(core, Some(can_present))?;
        let target = WindowTarget::new(&device, surface, samples);
        let pass = FigurePass::new(
            &device,
            target.format.format,
            vk::ImageLayout::PRESENT_SRC_KHR,
            target.wanted_samples,
            look.is_some(),
        )?;
        Renderer::assemble(device, pass, target, geometry, look)
    }

    /// The samples per pixel the window is drawn with (from the next frame on, after
    /// [`Self::set_samples`]).
    pub fn samples(&self) -> u32 {
        self.target.wanted_samples.as_raw()
    }

    /// Draws from the next frame on with up to `requested` samples per pixel (1: no
    /// multisampling; fewer where the device offers fewer). Returns the count it will use.
    pub fn set_samples(&mut self, requested: u32) -> u32 {
        let format = self.target.format.format;
        self.target.wanted_samples = supported_samples(&self.device, requested, format);
        if self.target.wanted_samples != self.pass.samples() {
            self.target.needs_rebuild = true;
        }
        self.target.wanted_samples.as_raw()
    }

    /// The window changed size: rebuild the swapchain before the next acquire.
    pub fn resized(&mut self) {
        self.target.needs_rebuild = true;
    }

    /// Draws one frame into a window of `window_size`. `fill` writes the figure into the
    /// frame's vertex slice (mesh `[..V]`, bone endpoints `[V..]`) unless that slice holds
    /// `pose` already (the key of what `fill` writes: the same key, the same vertices);
    /// `params` says how the frame is drawn at the drawing size (width, height).
    pub fn draw(
        &mut self,
        window_size: (u32, u32),
        pose: u64,
        fill: impl FnOnce(&mut [Vertex]),
        params: impl FnOnce(u32, u32) -> DrawParams,
    ) -> Result<DrawOutcome> {
        if window_size.0 == 0 || window_size.1 == 0 {
            // Minimised: acquiring would fail or block; the caller waits for a resize.
            self.target.needs_rebuild = true;
            return Ok(DrawOutcome::NoArea);
        }
        if self.target.needs_rebuild || self.target.swapchain.is_none() {
            self.rebuild(window_size)?;
        }
        if self.target.swapchain.is_none() {
            return Ok(DrawOutcome::NoArea);
        }
        let drawn = self.draw_frame(Some(pose), fill, |extent| {
            params(extent.width, extent.height)
        })?;
        Ok(drawn.map_or(DrawOutcome::Retry, DrawOutcome::Drawn))
    }

    /// A new swapchain, and first a new figure pass if the sample count changed (on failure
    /// the old pass stays whole; it goes after the framebuffers made for it).
    fn rebuild(&mut self, window_size: (u32, u32)) -> Result<()> {
        // After this no frame uses the old swapchain's objects or the old pass.
        self.device.wait_idle()?;
        let wanted = self.target.wanted_samples;
        let _replaced = if wanted != self.pass.samples() {
            let format = self.target.format.format;
            let layout = vk::ImageLayout::PRESENT_SRC_KHR;
            let textured = self.pass.textured();
            let pass = FigurePass::new(&self.device, format, layout, wanted, textured)?;
            Some(std::mem::replace(&mut self.pass, pass))
        } else {
            None
        };
        self.target.rebuild(&self.pass, window_size)
    }
}
