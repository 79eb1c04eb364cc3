//! The sparse rows of W laid out again for the vector kernels of `b` and `D`: chunk by chunk
//! (the chunks the skinning hands to its threads), the vertices of a chunk are grouped by the
//! length of their row, and the rest vertices and the rows are stored in that order: the
//! rows' weights as f32 integers (units of 1/`PACKED_WEIGHT_ONE`, exact) and their bone ids as
//! bytes, 5 bytes an influence.
//!
//! Why: on person-small a row keeps 1 to 17 bones, and neighbouring vertices rarely keep the
//! same number. A loop over a row whose length changes from vertex to vertex mispredicts its
//! exit almost every vertex, and the flush costs about as much as the vertex's arithmetic.
//! Within a group the loop runs the same number of times for every vertex, so the branch
//! predictor is right. The output stays in vertex order: each vertex is written to its place
//! in the chunk (`order`), which is small enough (96 KB) to stay in cache while it fills.

use super::{Influences, CHUNK_VERTICES};
use crate::skinning::Vertex;

/// Rows of one length inside a chunk.
#[derive(Clone, Copy, Debug)]
struct Group {
    /// Bones per row.
    length: u32,
    /// Vertices in the group.
    vertices: u32,
}

#[derive(Clone, Debug, Default)]
pub(super) struct Runs {
    /// Chunk c's groups are `groups[chunk_groups[c]..chunk_groups[c + 1]]`.
    chunk_groups: Vec<u32>,
    /// Chunk c's influences start at `weights[chunk_start[c]]` (and `bones[…]`).
    chunk_start: Vec<usize>,
    groups: Vec<Group>,
    /// For each vertex in group order, its index within its chunk.
    order: Vec<u16>,
    /// The rest vertices, in group order.
    rest: Vec<Vertex>,
    /// The rows' weights in units of 1/[`PACKED_WEIGHT_ONE`](super::PACKED_WEIGHT_ONE)
    /// (integers, exact in f32), in group order. Kept as floats, not packed with the bone
    /// ids: each is then broadcast straight from memory, where unpacking cost two shuffles
    /// an influence on the one port that shuffles.
    weights: Vec<f32>,
    /// The rows' bone ids, in group order (a byte each: at most 256 bones pack).
    bones: Vec<u8>,
}

/// Asks for the cache line of `address` (a hint: it cannot fault and changes no memory).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn prefetch_line(address: *const i8) {
    // SAFETY: SSE, the only feature `_mm_prefetch` needs, is part of every x86_64 CPU.
    unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(address) }
}

/// Vertices whose rows are grouped together (a quarter of a chunk): their output, 24 KB,
/// stays in the first-level cache while the groups fill it in.
const BLOCK_VERTICES: usize = 1024;

/// How many vertices ahead (in group order) [`Runs::prefetch`] requests lines.
const PREFETCH_AHEAD: usize = 48;

const _: () = assert!(
    CHUNK_VERTICES <= 1 << 16,
    "a chunk index must fit the u16 of `order`"
);

impl Runs {
    /// Lays out `influences` (see `Influences::quantised_row`) and the rest vertices `rest`.
    /// `None` when some row cannot be quantised.
    pub(super) fn new(influences: &Influences, rest: &[Vertex]) -> Option<Runs> {
        let vertex_count = rest.len();
        let mut runs = Runs {
            chunk_groups: vec![0],
            chunk_start: Vec::new(),
            groups: Vec::new(),
            order: Vec::with_capacity(vertex_count),
            rest: Vec::with_capacity(vertex_count),
            weights: Vec::with_capacity(influences.bone.len()),
            bones: Vec::with_capacity(influences.bone.len()),
        };
        let mut by_length: Vec<(u32, u16)> = Vec::with_capacity(CHUNK_VERTICES);
        let mut row = Vec::new();
        for first in (0..vertex_count).step_by(CHUNK_VERTICES) {
            let last = (first + CHUNK_VERTICES).min(vertex_count);
            runs.chunk_start.push(runs.weights.len());
            by_length.clear();
            by_length.extend(
                (first..last).map(|i| (influences.range(i).len() as u32, (i - first) as u16)),
            );
            // Stable: within a group the vertices keep their order, so reads and writes of
            // a group still walk forwards. Grouped block by block, so that the writes of a
            // block's groups stay within 24 KB, which the first-level cache holds.
            let block_and_length =
                |&(length, index): &(u32, u16)| (index as usize / BLOCK_VERTICES, length);
            by_length.sort_by_key(block_and_length);
            for (k, &(length, index)) in by_length.iter().enumerate() {
                if k == 0
                    || block_and_length(&by_length[k - 1]) != block_and_length(&(length, index))
                {
                    runs.groups.push(Group {
                        length,
                        vertices: 0,
                    });
                }
                if let Some(group) = runs.groups.last_mut() {
                    group.vertices += 1;
                }
                let vertex = first + index as usize;
                runs.order.push(index);
                runs.rest.push(rest[vertex]);
                influences.quantised_row(vertex, &mut row)?;
                runs.weights.extend(row.iter().map(|&(_, q)| q as f32));
                runs.bones.extend(row.iter().map(|&(bone, _)| bone));
            }
            runs.chunk_groups.push(runs.groups.len() as u32);
        }
        Some(runs)
    }

    /// Bytes one pass over every chunk reads: rest records, output places, weights, bones.
    pub(super) fn streamed_bytes(&self) -> usize {
        std::mem::size_of_val(&self.rest[..])
            + std::mem::size_of_val(&self.order[..])
            + std::mem::size_of_val(&self.weights[..])
            + std::mem::size_of_val(&self.bones[..])
    }

    /// Requests the cache lines that the vertex [`PREFETCH_AHEAD`] places after `at` in
    /// group order will need: its rest record, its influences (about where they start) and its
    /// output record. A prefetch is only a hint: it cannot fault and changes no memory. At a
    /// million vertices the streams are more than this machine's hardware prefetcher keeps
    /// up with: without these, `b` took half as long again.
    #[inline(always)]
    fn prefetch(&self, at: usize, influence: usize, out: &[Vertex]) {
        #[cfg(target_arch = "x86_64")]
        {
            let ahead = at + PREFETCH_AHEAD;
            if let (Some(rest), Some(&index)) = (self.rest.get(ahead), self.order.get(ahead)) {
                prefetch_line((rest as *const Vertex).cast());
                // The output of a vertex in the next chunk is not in `out`: no request.
                if let Some(target) = out.get(index as usize) {
                    prefetch_line((target as *const Vertex).cast());
                }
            }
            if let Some(w) = self.weights.get(influence + 8 * PREFETCH_AHEAD) {
                prefetch_line((w as *const f32).cast());
            }
            if let Some(b) = self.bones.get(influence + 8 * PREFETCH_AHEAD) {
                prefetch_line((b as *const u8).cast());
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (at, influence, out);
    }

    /// Calls `skin(rest vertex, its weights, its bones, its output vertex)` for every vertex of
    /// chunk `chunk` (vertices `chunk · CHUNK_VERTICES ..`, whose output is `out`), group by
    /// group. Vertices without influences get their rest vertex. `#[inline(always)]` so that
    /// the kernels' `skin` is compiled into their own target features.
    #[inline(always)]
    pub(super) fn for_each(
        &self,
        chunk: usize,
        out: &mut [Vertex],
        mut skin: impl FnMut(&Vertex, &[f32], &[u8], &mut Vertex),
    ) {
        let mut at = chunk * CHUNK_VERTICES;
        let mut influence = self.chunk_start[chunk];
        let groups = self.chunk_groups[chunk] as usize..self.chunk_groups[chunk + 1] as usize;
        for group in &self.groups[groups] {
            let length = group.length as usize;
            let end = at + group.vertices as usize;
            let order = &self.order[at..end];
            let rest = &self.rest[at..end];
            if length == 0 {
                for (&index, rest_vertex) in order.iter().zip(rest) {
                    out[index as usize] = *rest_vertex;
                }
            } else {
                let rows = influence..influence + length * order.len();
                let weights = &self.weights[rows.clone()];
                let bones = &self.bones[rows.clone()];
                for (k, (((&index, rest_vertex), weights), bones)) in order
                    .iter()
                    .zip(rest)
                    .zip(weights.chunks_exact(length))
                    .zip(bones.chunks_exact(length))
                    .enumerate()
                {
                    self.prefetch(at + k, influence + k * length, out);
                    skin(rest_vertex, weights, bones, &mut out[index as usize]);
                }
                influence = rows.end;
            }
            at = end;
        }
    }
}
