//! Frames in flight and the figure's buffers: one host-visible, persistently mapped vertex
//! buffer split into one slice per frame in flight, which the skinning writes directly every
//! frame (no per-frame allocation, kajiya's ring pattern), the static index buffers of the
//! triangle list and the line list (mesh edges, then bones), and the static per-vertex colour
//! buffer of §11 (a second vertex binding, white unless a weight or visibility view colours
//! the figure; written only when that view changes, never per frame).

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::device::{Base, GpuBuffer};
use super::pipelines::{Pipelines, PushConstants};
use super::vk_error;
use crate::error::Result;
use crate::render::DrawMode;
use crate::skinning::Vertex;

/// Two: the CPU fills one slice while the GPU draws from the other.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// One vertex's colour in the static colour buffer: R, G, B, A as 8-bit unsigned normalised
/// values (`R8G8B8A8_UNORM`, location 2 of the shaders). The shaders multiply the lit (solid)
/// or flat (lines) colour by it, so white leaves the figure as §6 draws it.
pub type VertexColour = [u8; 4];

/// The colour every vertex has until a view colours the figure.
pub const WHITE: VertexColour = [255, 255, 255, 255];

/// A bone drawn over the figure with no depth test, in a colour of its own (§11: the selected
/// bone of the weight view, visible inside a solid figure).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Highlight {
    /// 0-based bone number.
    pub bone: usize,
    /// Linear RGBA the line is drawn in.
    pub colour: [f32; 4],
}

/// The figure's geometry on the GPU.
pub struct FigureBuffers {
    /// `FRAMES_IN_FLIGHT` slices of `slice_len` vertices: the V mesh vertices, then the two
    /// endpoints of each of the B bones.
    vertices: GpuBuffer,
    pub mesh_vertex_count: usize,
    pub bone_count: usize,
    pub slice_len: usize,
    triangle_indices: GpuBuffer,
    triangle_index_count: u32,
    line_indices: GpuBuffer,
    line_index_count: u32,
    /// `slice_len` [`VertexColour`]s, one per vertex of a slice (binding 1, the same for every
    /// slice): host-visible, written by [`Self::set_colours`] only.
    colours: GpuBuffer,
}

impl FigureBuffers {
    pub fn new(
        base: &mut Base,
        mesh_vertex_count: usize,
        bone_count: usize,
        triangles: &[[u32; 3]],
        edges: &[[u32; 2]],
    ) -> Result<FigureBuffers> {
        let slice_len = mesh_vertex_count + 2 * bone_count;
        let vertex_bytes = (FRAMES_IN_FLIGHT * slice_len * std::mem::size_of::<Vertex>()) as u64;
        let mut vertices = base.create_buffer(
            "figure vertices (one slice per frame in flight)",
            vertex_bytes,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let triangle_list: Vec<u32> = triangles.iter().flatten().copied().collect();
        let mut line_list: Vec<u32> = edges.iter().flatten().copied().collect();
        for b in 0..bone_count {
            let first = (mesh_vertex_count + 2 * b) as u32;
            line_list.extend([first, first + 1]);
        }
        let mut made = Vec::new();
        for (name, list) in [
            ("triangle indices", &triangle_list),
            ("line indices", &line_list),
        ] {
            match upload_indices(base, name, list) {
                Ok(buffer) => made.push(buffer),
                Err(e) => {
                    // SAFETY: nothing has used these buffers.
                    unsafe {
                        vertices.destroy(base);
                        for mut buffer in made {
                            buffer.destroy(base);
                        }
                    }
                    return Err(e);
                }
            }
        }
        let colours = base.create_buffer(
            "figure vertex colours",
            (slice_len * std::mem::size_of::<VertexColour>()) as u64,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
        );
        let colours = match colours {
            Ok(buffer) => buffer,
            Err(e) => {
                // SAFETY: nothing has used these buffers.
                unsafe {
                    vertices.destroy(base);
                    for mut buffer in made {
                        buffer.destroy(base);
                    }
                }
                return Err(e);
            }
        };
        let line_indices = made.pop().expect("two index buffers were made");
        let triangle_indices = made.pop().expect("two index buffers were made");
        let mut figure = FigureBuffers {
            vertices,
            mesh_vertex_count,
            bone_count,
            slice_len,
            triangle_indices,
            triangle_index_count: triangle_list.len() as u32,
            line_indices,
            line_index_count: line_list.len() as u32,
            colours,
        };
        for k in 0..FRAMES_IN_FLIGHT {
            figure.slice_mut(k).fill(Vertex::default());
        }
        figure.colours_mut().fill(WHITE);
        Ok(figure)
    }

    /// Holds nothing; a placeholder while its owner is being built (destroying it is a no-op).
    pub fn new_empty() -> FigureBuffers {
        FigureBuffers {
            vertices: GpuBuffer::null(),
            mesh_vertex_count: 0,
            bone_count: 0,
            slice_len: 0,
            triangle_indices: GpuBuffer::null(),
            triangle_index_count: 0,
            line_indices: GpuBuffer::null(),
            line_index_count: 0,
            colours: GpuBuffer::null(),
        }
    }

    /// The vertices of frame-in-flight `k`: mesh vertices `[..V]`, bone endpoints `[V..]`.
    /// The caller must have waited for that frame's fence (the GPU may read it until then).
    pub fn slice_mut(&mut self, k: usize) -> &mut [Vertex] {
        let len = self.slice_len;
        let bytes = self
            .vertices
            .mapped_mut()
            .expect("the vertex buffer is host-visible and persistently mapped");
        // bytemuck checks length and alignment at run time (Vulkan maps memory aligned to
        // minMemoryMapAlignment ≥ 64 and the buffer starts at an allocation offset aligned
        // for a vertex buffer); Vertex is Pod, so any bytes are a valid Vertex.
        let all: &mut [Vertex] = bytemuck::cast_slice_mut(bytes);
        &mut all[k * len..(k + 1) * len]
    }

    fn colours_mut(&mut self) -> &mut [VertexColour] {
        let bytes = self
            .colours
            .mapped_mut()
            .expect("the colour buffer is host-visible and persistently mapped");
        bytemuck::cast_slice_mut(bytes)
    }

    /// Writes the static per-vertex colours: `colours[..V]` for the mesh vertices, then two
    /// per bone (the bones' lines), `slice_len` in all. The caller must make sure the GPU is
    /// not drawing with the buffer (a submission that used it has completed).
    pub fn set_colours(&mut self, colours: &[VertexColour]) {
        assert_eq!(
            colours.len(),
            self.slice_len,
            "one colour per vertex of a slice (mesh vertices, then two per bone)"
        );
        self.colours_mut().copy_from_slice(colours);
    }

    /// Records the figure's draw for slice `k` inside a begun render pass: the triangle list
    /// (solid) or the line list (wire: every edge once, then the bones); then, with a
    /// `highlight`, that bone's line again over everything (no depth test) in its colour,
    /// three pixels wide in a target of `extent`.
    ///
    /// # Safety
    /// `cb` is recording inside a render pass compatible with `pipelines`.
    #[allow(clippy::too_many_arguments)]
    pub unsafe fn cmd_draw(
        &self,
        device: &ash::Device,
        cb: vk::CommandBuffer,
        pipelines: &Pipelines,
        k: usize,
        mode: DrawMode,
        push: &PushConstants,
        highlight: Option<Highlight>,
        extent: vk::Extent2D,
    ) {
        let offset = (k * self.slice_len * std::mem::size_of::<Vertex>()) as u64;
        let (pipeline, indices, count) = match mode {
            DrawMode::Solid => (
                pipelines.mesh,
                self.triangle_indices.buffer,
                self.triangle_index_count,
            ),
            DrawMode::Wire => (
                pipelines.line,
                self.line_indices.buffer,
                self.line_index_count,
            ),
        };
        // SAFETY: plain Vulkan recording calls on a recording command buffer.
        unsafe {
            device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
            device.cmd_push_constants(
                cb,
                pipelines.layout,
                vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                0,
                bytemuck::bytes_of(push),
            );
            device.cmd_bind_vertex_buffers(
                cb,
                0,
                &[self.vertices.buffer, self.colours.buffer],
                &[offset, 0],
            );
            device.cmd_bind_index_buffer(cb, indices, 0, vk::IndexType::UINT32);
            device.cmd_draw_indexed(cb, count, 1, 0, 0, 0);
        }
        let Some(highlight) = highlight.filter(|h| h.bone < self.bone_count) else {
            return;
        };
        // The bones' two indices each close the line list.
        let first_bone_index = self.line_index_count - 2 * self.bone_count as u32;
        // SAFETY: as above; the vertex buffers stay bound.
        unsafe {
            device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipelines.overlay);
            device.cmd_bind_index_buffer(cb, self.line_indices.buffer, 0, vk::IndexType::UINT32);
        }
        // Three pixels wide: the line again one pixel to each side, across and along (lines
        // wider than one pixel are an optional device feature; five thin ones are not).
        let pixel = [
            2.0 / extent.width.max(1) as f32,
            2.0 / extent.height.max(1) as f32,
        ];
        for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let mut over = PushConstants {
                diffuse: highlight.colour,
                ..*push
            };
            // Clip-space x' = x + dx·w moves the line by dx in normalised device coordinates.
            for column in &mut over.mvp {
                column[0] += dx * pixel[0] * column[3];
                column[1] += dy * pixel[1] * column[3];
            }
            // SAFETY: as above.
            unsafe {
                device.cmd_push_constants(
                    cb,
                    pipelines.layout,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    bytemuck::bytes_of(&over),
                );
                device.cmd_draw_indexed(
                    cb,
                    2,
                    1,
                    first_bone_index + 2 * highlight.bone as u32,
                    0,
                    0,
                );
            }
        }
    }

    /// # Safety
    /// The device must no longer use the buffers.
    pub unsafe fn destroy(&mut self, base: &mut Base) {
        // SAFETY: the caller guarantees the buffers are unused.
        unsafe {
            self.vertices.destroy(base);
            self.triangle_indices.destroy(base);
            self.line_indices.destroy(base);
            self.colours.destroy(base);
        }
    }
}

/// A host-visible index buffer, written once at creation.
fn upload_indices(base: &mut Base, name: &str, indices: &[u32]) -> Result<GpuBuffer> {
    let bytes: &[u8] = bytemuck::cast_slice(indices);
    let mut buffer = base.create_buffer(
        name,
        bytes.len() as u64,
        vk::BufferUsageFlags::INDEX_BUFFER,
        MemoryLocation::CpuToGpu,
    )?;
    buffer.mapped_mut().expect("index buffers are host-visible")[..bytes.len()]
        .copy_from_slice(bytes);
    Ok(buffer)
}

/// What one frame in flight owns (STYLE guideline 6). Its render-finished semaphore belongs
/// to the swapchain image instead, because presentation holds it until that image returns.
pub struct Frame {
    /// Signalled when this frame's submission is done: its command buffer and vertex slice
    /// may be reused.
    pub fence: vk::Fence,
    /// Signalled when the acquired swapchain image may be drawn (windowed only).
    pub image_available: vk::Semaphore,
    pub command_buffer: vk::CommandBuffer,
}

impl Frame {
    pub fn new(base: &Base) -> Result<Frame> {
        let device = &base.device;
        let mut frame = Frame {
            fence: vk::Fence::null(),
            image_available: vk::Semaphore::null(),
            command_buffer: vk::CommandBuffer::null(),
        };
        // SAFETY: plain Vulkan calls.
        let made = unsafe {
            (|| -> Result<()> {
                frame.fence = device
                    .create_fence(
                        &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                        None,
                    )
                    .map_err(vk_error("creating a fence"))?;
                frame.image_available = device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                    .map_err(vk_error("creating a semaphore"))?;
                frame.command_buffer = device
                    .allocate_command_buffers(
                        &vk::CommandBufferAllocateInfo::default()
                            .command_pool(base.command_pool)
                            .level(vk::CommandBufferLevel::PRIMARY)
                            .command_buffer_count(1),
                    )
                    .map_err(vk_error("allocating a command buffer"))?[0];
                Ok(())
            })()
        };
        match made {
            Ok(()) => Ok(frame),
            Err(e) => {
                // SAFETY: nothing was submitted; null handles are skipped.
                unsafe { frame.destroy(base) };
                Err(e)
            }
        }
    }

    /// # Safety
    /// The frame's submission must be complete (its fence waited on).
    pub unsafe fn destroy(&mut self, base: &Base) {
        // SAFETY: plain Vulkan calls; the caller guarantees nothing is pending. Destroying a
        // null fence or semaphore is allowed; a null command buffer is not freed.
        unsafe {
            if self.command_buffer != vk::CommandBuffer::null() {
                base.device
                    .free_command_buffers(base.command_pool, &[self.command_buffer]);
            }
            base.device.destroy_semaphore(self.image_available, None);
            base.device.destroy_fence(self.fence, None);
        }
    }
}
