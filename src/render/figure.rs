//! The figure's buffers: one host-visible, persistently mapped vertex buffer split into one
//! slice per frame in flight, which the skinning writes directly every frame (no per-frame
//! allocation, kajiya's ring pattern); the static index buffers of the triangle list and the
//! line list (mesh edges, then bones); and the static per-vertex colour buffer of spec §11
//! (the second vertex stream of [`super::shader_interface`], white unless a weight or
//! visibility view colours the figure; written only when that view changes, never per frame).

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::device::Device;
use super::resources::GpuBuffer;
use super::shader_interface::{VertexColour, WHITE};
use super::DrawMode;
use crate::error::Result;
use crate::skinning::Vertex;

/// What the renderer draws, fixed for its life: `vertex_count` mesh vertices and
/// `bone_count` bones (two line endpoints each, after the mesh vertices), the mesh's
/// triangles and its edges (each once), as indices of mesh vertices.
#[derive(Clone, Copy, Debug)]
pub struct Geometry<'a> {
    pub vertex_count: usize,
    pub bone_count: usize,
    pub triangles: &'a [[u32; 3]],
    pub edges: &'a [[u32; 2]],
}

/// Indices to draw: `count` of `buffer`'s, from `first` on.
#[derive(Clone, Copy, Debug)]
pub struct IndexRange {
    pub buffer: vk::Buffer,
    pub first: u32,
    pub count: u32,
}

/// The figure's geometry on the GPU.
pub struct FigureBuffers {
    /// `slices` slices of `slice_len` vertices: the V mesh vertices, then the two endpoints
    /// of each of the B bones.
    vertices: GpuBuffer,
    /// `slice_len` [`VertexColour`]s, one per vertex of a slice (the same for every slice):
    /// host-visible, written by [`Self::set_colours`] only.
    colours: GpuBuffer,
    triangle_indices: GpuBuffer,
    triangle_index_count: u32,
    line_indices: GpuBuffer,
    line_index_count: u32,
    bone_count: usize,
    slice_len: usize,
}

impl FigureBuffers {
    /// Buffers for `geometry`, with `slices` vertex slices (one per frame in flight): every
    /// vertex zero, every colour white.
    pub fn new(
        device: &Arc<Device>,
        geometry: &Geometry<'_>,
        slices: usize,
    ) -> Result<FigureBuffers> {
        let Geometry {
            vertex_count,
            bone_count,
            triangles,
            edges,
        } = *geometry;
        let slice_len = vertex_count + 2 * bone_count;
        let vertices = GpuBuffer::new(
            device,
            "figure vertices (one slice per frame in flight)",
            (slices * slice_len * std::mem::size_of::<Vertex>()) as u64,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let colours = GpuBuffer::new(
            device,
            "figure vertex colours",
            (slice_len * std::mem::size_of::<VertexColour>()) as u64,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let triangle_list: Vec<u32> = triangles.iter().flatten().copied().collect();
        let mut line_list: Vec<u32> = edges.iter().flatten().copied().collect();
        for b in 0..bone_count {
            let first = (vertex_count + 2 * b) as u32;
            line_list.extend([first, first + 1]);
        }
        let mut figure = FigureBuffers {
            vertices,
            colours,
            triangle_indices: upload_indices(device, "triangle indices", &triangle_list)?,
            triangle_index_count: triangle_list.len() as u32,
            line_indices: upload_indices(device, "line indices", &line_list)?,
            line_index_count: line_list.len() as u32,
            bone_count,
            slice_len,
        };
        for k in 0..slices {
            figure.slice_mut(k).fill(Vertex::default());
        }
        figure.colours_mut().fill(WHITE);
        Ok(figure)
    }

    /// How many vertices a slice has: the mesh's, then two per bone.
    pub fn slice_len(&self) -> usize {
        self.slice_len
    }

    /// The vertices of slice `k`: mesh vertices `[..V]`, bone endpoints `[V..]`. The caller
    /// must have waited for the frame in flight that reads it (the GPU may read it until then).
    pub fn slice_mut(&mut self, k: usize) -> &mut [Vertex] {
        let len = self.slice_len;
        // bytemuck checks length and alignment at run time (Vulkan maps memory aligned to
        // minMemoryMapAlignment ≥ 64 and the buffer starts at an allocation offset aligned
        // for a vertex buffer); Vertex is Pod, so any bytes are a valid Vertex.
        let all: &mut [Vertex] = bytemuck::cast_slice_mut(self.vertices.mapped_mut());
        &mut all[k * len..(k + 1) * len]
    }

    fn colours_mut(&mut self) -> &mut [VertexColour] {
        bytemuck::cast_slice_mut(self.colours.mapped_mut())
    }

    /// Writes the static per-vertex colours: `colours[..V]` for the mesh vertices, then two
    /// per bone (the bones' lines), one per vertex of a slice. The caller must make sure the
    /// GPU is not drawing with the buffer (a submission that used it has completed).
    pub fn set_colours(&mut self, colours: &[VertexColour]) {
        assert_eq!(
            colours.len(),
            self.slice_len,
            "one colour per vertex of a slice (mesh vertices, then two per bone)"
        );
        self.colours_mut().copy_from_slice(colours);
    }

    /// The two vertex streams of slice `k` in the order of
    /// [`super::shader_interface::VERTEX_BINDINGS`], and their offsets.
    pub fn vertex_streams(&self, k: usize) -> ([vk::Buffer; 2], [vk::DeviceSize; 2]) {
        let offset = (k * self.slice_len * std::mem::size_of::<Vertex>()) as u64;
        ([self.vertices.handle(), self.colours.handle()], [offset, 0])
    }

    /// What `mode` draws: the triangle list (solid), or the line list (wire: every edge
    /// once, then the bones).
    pub fn indices(&self, mode: DrawMode) -> IndexRange {
        let (buffer, count) = match mode {
            DrawMode::Solid => (self.triangle_indices.handle(), self.triangle_index_count),
            DrawMode::Wire => (self.line_indices.handle(), self.line_index_count),
        };
        IndexRange {
            buffer,
            first: 0,
            count,
        }
    }

    /// The line of bone `bone` (0-based) alone; `None` past the last bone.
    pub fn bone_line(&self, bone: usize) -> Option<IndexRange> {
        // The bones' two indices each close the line list.
        let first_bone_index = self.line_index_count - 2 * self.bone_count as u32;
        (bone < self.bone_count).then(|| IndexRange {
            buffer: self.line_indices.handle(),
            first: first_bone_index + 2 * bone as u32,
            count: 2,
        })
    }
}

/// A host-visible index buffer, written once at creation.
fn upload_indices(device: &Arc<Device>, name: &str, indices: &[u32]) -> Result<GpuBuffer> {
    let bytes: &[u8] = bytemuck::cast_slice(indices);
    GpuBuffer::with_bytes(device, name, bytes, vk::BufferUsageFlags::INDEX_BUFFER)
}
