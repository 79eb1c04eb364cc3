//! The one renderer: the figure pass, the figure's buffers and the frames in flight over a
//! [`Target`], the window ([`super::window`]: acquire and present) or the offscreen picture
//! ([`super::offscreen`]: copy out). A frame is five steps, each a function of its own:
//! wait for the frame in flight's last submission, acquire the image to draw into, fill the
//! frame's vertex slice, record the figure pass (and what the target does after it), submit.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ash::vk;

use super::device::Device;
use super::figure::{FigureBuffers, Geometry};
use super::frames::Frame;
use super::looks::{LookDesc, Looks};
use super::pass::{DrawParams, FigurePass, PassTarget};
use super::shader_interface::VertexColour;
use crate::error::{Error, Result};
use crate::skinning::Vertex;

/// Where the figure pass draws, and what happens around the pass.
pub trait Target {
    /// How many frames may be in flight: each has a vertex slice of its own.
    const FRAMES_IN_FLIGHT: usize;

    /// The size of the images drawn into.
    fn extent(&self) -> vk::Extent2D;

    /// The image the next frame is drawn into, its readiness signalled on `image_available`
    /// if the target has to wait for it; `None` when the target cannot take a frame now.
    fn acquire(&mut self, image_available: vk::Semaphore) -> Result<Option<usize>>;

    /// The framebuffer (of the renderer's pass) over `image`.
    fn framebuffer(&self, image: usize) -> vk::Framebuffer;

    /// Records what follows the pass in the same command buffer.
    ///
    /// # Safety
    /// `cb` is recording, outside a render pass, after the pass drew into `image`.
    unsafe fn cmd_after_pass(&self, cb: vk::CommandBuffer, image: usize);

    /// The semaphore the submission waits on before drawing (the one given to `acquire`,
    /// if it was signalled) and the one it signals when done, for `finish`.
    fn semaphores(
        &self,
        image_available: vk::Semaphore,
        image: usize,
    ) -> (Option<vk::Semaphore>, Option<vk::Semaphore>);

    /// After the submission of the frame that drew `image` (the window presents it).
    fn finish(&mut self, image: usize) -> Result<()>;
}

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

/// The renderer over a target `T`. Its fields drop in the order declared, after `Drop` has
/// waited for the device: the frames, the buffers, the target, the pass; the device (and the
/// instance) when the last owner lets go of it.
pub struct Renderer<T: Target> {
    pub(super) frames: Vec<Frame>,
    /// The textured look (issue 24), when the figure has one.
    pub(super) looks: Option<Looks>,
    pub(super) figure: FigureBuffers,
    pub(super) target: T,
    pub(super) pass: FigurePass,
    /// Per frame in flight, the key of the pose its vertex slice holds (see `fill`).
    slice_holds: Vec<Option<u64>>,
    next_frame: usize,
    pub(super) device: Arc<Device>,
}

impl<T: Target> Renderer<T> {
    /// The renderer for `geometry` drawn by `pass` into `target`: the figure's buffers, its
    /// textured look when `look` describes one, and `T::FRAMES_IN_FLIGHT` frames.
    pub(super) fn assemble(
        device: Arc<Device>,
        pass: FigurePass,
        target: T,
        geometry: &Geometry<'_>,
        look: Option<&LookDesc>,
    ) -> Result<Renderer<T>> {
        let figure = FigureBuffers::new(&device, geometry, T::FRAMES_IN_FLIGHT)?;
        let looks = match look {
            Some(desc) => Some(Looks::new(&device, desc, figure.slice_len())?),
            None => None,
        };
        let frames = (0..T::FRAMES_IN_FLIGHT)
            .map(|_| Frame::new(&device))
            .collect::<Result<Vec<_>>>()?;
        Ok(Renderer {
            frames,
            looks,
            figure,
            target,
            pass,
            slice_holds: vec![None; T::FRAMES_IN_FLIGHT],
            next_frame: 0,
            device,
        })
    }

    /// The mip levels of each texture of the textured look (none without one).
    pub fn texture_levels(&self) -> &[u32] {
        self.looks
            .as_ref()
            .map_or(&[], |l| &l.levels[..l.levels.len() - 1])
    }

    /// The Vulkan device's name (lavapipe: "llvmpipe (LLVM …)").
    pub fn device_name(&self) -> &str {
        &self.device.name
    }

    /// Sets the static per-vertex colours (§11 views), one per vertex of a slice (mesh, then
    /// two per bone). Waits for the device to be idle first, since frames in flight read the
    /// buffer: this is for a change of view or selection (a key press), not for every frame.
    pub fn set_colours(&mut self, colours: &[VertexColour]) -> Result<()> {
        self.device.wait_idle()?;
        self.figure.set_colours(colours);
        Ok(())
    }

    /// Draws one frame: `fill` writes the figure into the frame's vertex slice (mesh `[..V]`,
    /// bone endpoints `[V..]`) unless the slice already holds `pose` (the same key, the same
    /// vertices; `None` always fills); `params` says how, for the target's size. `None` when
    /// the target could not take a frame (nothing was drawn).
    pub(super) fn draw_frame(
        &mut self,
        pose: Option<u64>,
        fill: impl FnOnce(&mut [Vertex]),
        params: impl FnOnce(vk::Extent2D) -> DrawParams,
    ) -> Result<Option<FrameTimings>> {
        let start = Instant::now();
        let mut timings = FrameTimings::default();
        let t = Instant::now();
        self.wait()?;
        timings.gpu_wait = t.elapsed();
        let t = Instant::now();
        let acquired = self.acquire()?;
        timings.acquire = t.elapsed();
        let Some(image) = acquired else {
            return Ok(None);
        };
        let t = Instant::now();
        self.fill(pose, fill);
        timings.skinning = t.elapsed();
        let t = Instant::now();
        self.record(image, &params(self.target.extent()))?;
        timings.record = t.elapsed();
        let t = Instant::now();
        self.submit(image)?;
        timings.present = t.elapsed();
        self.next_frame = (self.next_frame + 1) % self.frames.len();
        timings.total = start.elapsed();
        Ok(Some(timings))
    }

    /// Wait: until the next frame in flight's last submission is done, so its command buffer
    /// and vertex slice are free.
    fn wait(&self) -> Result<()> {
        let fence = self.frames[self.next_frame].fence.handle();
        // SAFETY: plain Vulkan call.
        unsafe { self.device.raw.wait_for_fences(&[fence], true, u64::MAX) }
            .map_err(Error::vulkan("waiting for a frame"))
    }

    /// Waits until every frame in flight's last submission is done.
    pub(super) fn wait_for_all_frames(&self) -> Result<()> {
        let fences: Vec<vk::Fence> = self.frames.iter().map(|f| f.fence.handle()).collect();
        // SAFETY: plain Vulkan call.
        unsafe { self.device.raw.wait_for_fences(&fences, true, u64::MAX) }
            .map_err(Error::vulkan("waiting for a frame"))
    }

    /// Acquire: the target's image to draw into.
    fn acquire(&mut self) -> Result<Option<usize>> {
        let semaphore = self.frames[self.next_frame].image_available.handle();
        self.target.acquire(semaphore)
    }

    /// Fill: the caller's vertices into the frame's slice, unless it holds `pose` already
    /// (a still pose that is orbited, or a motion frame shown for several display frames,
    /// is skinned once per slice, not once per display frame).
    fn fill(&mut self, pose: Option<u64>, fill: impl FnOnce(&mut [Vertex])) {
        let k = self.next_frame;
        if pose.is_none() || self.slice_holds[k] != pose {
            fill(self.figure.slice_mut(k));
            self.slice_holds[k] = pose;
        }
    }

    /// Record: the frame's command buffer, the figure pass into `image` and then what the
    /// target does after it.
    fn record(&self, image: usize, params: &DrawParams) -> Result<()> {
        let raw = &self.device.raw;
        let cb = self.frames[self.next_frame].command_buffer;
        let target = PassTarget {
            framebuffer: self.target.framebuffer(image),
            extent: self.target.extent(),
        };
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: plain Vulkan calls; `wait` made sure the command buffer is not in use, and
        // beginning it resets it (its pool allows that). The framebuffer is of this pass.
        unsafe {
            raw.begin_command_buffer(cb, &begin)
                .map_err(Error::vulkan("beginning a command buffer"))?;
            let looks = self.looks.as_ref();
            self.pass
                .record(cb, target, &self.figure, looks, self.next_frame, params);
            self.target.cmd_after_pass(cb, image);
            raw.end_command_buffer(cb)
                .map_err(Error::vulkan("ending a command buffer"))
        }
    }

    /// Submit: the command buffer, signalling the frame's fence; then the target's `finish`.
    fn submit(&mut self, image: usize) -> Result<()> {
        let frame = &self.frames[self.next_frame];
        let (wait, signal) = self
            .target
            .semaphores(frame.image_available.handle(), image);
        // At most one of each: slices of the options, nothing allocated per frame.
        let (wait, signal) = (wait.as_slice(), signal.as_slice());
        let stages = &[vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT][..wait.len()];
        let cbs = [frame.command_buffer];
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(wait)
            .wait_dst_stage_mask(stages)
            .command_buffers(&cbs)
            .signal_semaphores(signal)];
        let fence = frame.fence.handle();
        // SAFETY: plain Vulkan calls. The fence is reset only now that a submission that
        // signals it is certain to follow (an early return before leaves it signalled).
        unsafe {
            self.device
                .raw
                .reset_fences(&[fence])
                .map_err(Error::vulkan("resetting a fence"))?;
            self.device
                .raw
                .queue_submit(self.device.queue, &submit, fence)
                .map_err(Error::vulkan("submitting a frame"))?;
        }
        self.target.finish(image)
    }
}

impl<T: Target> Drop for Renderer<T> {
    fn drop(&mut self) {
        // Nothing the fields hold may be in use when they drop. A device that cannot wait is
        // lost, and then nothing is in use either.
        let _ = self.device.wait_idle();
    }
}
