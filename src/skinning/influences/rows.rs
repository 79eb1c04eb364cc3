//! The full weights of a vertex as the reduction reads them: W's row as the skinning plays it
//! (the smallest bone weights dropped while together they stay within
//! [`WEIGHT_PRUNE_TOTAL`](crate::skinning::WEIGHT_PRUNE_TOTAL), the rest renormalised: the
//! skinning's rule, [`keep_heaviest`]), summed per joint, heaviest first (ties by joint).

use rayon::prelude::*;

use super::Joints;
use crate::rig::Rig;
use crate::skinning::keep_heaviest;

/// Vertices a chunk: about 32 768 values of W transposed at a time, so that each bone's column
/// is read in one contiguous run (W is column-major), and between 64 and 1024 vertices.
pub(super) fn chunk_vertices(bone_count: usize) -> usize {
    (32_768 / bone_count.max(1)).clamp(64, 1024)
}

/// The rows of vertices `first..first + len`, one after the other.
pub(super) struct ChunkRows<'a> {
    joints: &'a Joints,
    bone_count: usize,
    /// W of the chunk, row-major (`len × B`).
    block: Vec<f64>,
    bones: Vec<(u32, f64)>,
    row: Vec<(u32, f64)>,
}

impl<'a> ChunkRows<'a> {
    pub(super) fn new(rig: &Rig, joints: &'a Joints, first: usize, len: usize) -> ChunkRows<'a> {
        let (v, b) = (rig.vertex_count, rig.bone_count);
        let mut block = vec![0.0; len * b];
        for j in 0..b {
            let column = &rig.weights[j * v + first..j * v + first + len];
            for (k, &w) in column.iter().enumerate() {
                block[k * b + j] = w;
            }
        }
        ChunkRows {
            joints,
            bone_count: b,
            block,
            bones: Vec::with_capacity(b),
            row: Vec::with_capacity(joints.count()),
        }
    }

    /// The joint weights of vertex `first + k`: (joint, weight), heaviest first, summing to 1;
    /// empty for a row without a usable weight (the skinning leaves that vertex at rest).
    pub(super) fn row(&mut self, k: usize) -> &[(u32, f64)] {
        let b = self.bone_count;
        self.bones.clear();
        self.bones.extend(
            self.block[k * b..(k + 1) * b]
                .iter()
                .enumerate()
                .filter(|&(_, &w)| w != 0.0)
                .map(|(j, &w)| (j as u32, w)),
        );
        keep_heaviest(&mut self.bones);
        let total: f64 = self.bones.iter().map(|&(_, w)| w).sum();
        self.row.clear();
        if !(total.is_finite() && total > 0.0) {
            return &self.row;
        }
        for &(bone, w) in &self.bones {
            let joint = self.joints.of_bone[bone as usize];
            let w = w / total;
            match self.row.iter_mut().find(|(j, _)| *j == joint) {
                Some(entry) => entry.1 += w,
                None => self.row.push((joint, w)),
            }
        }
        self.row
            .sort_unstable_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        &self.row
    }
}

/// Every vertex's joint weights (see [`ChunkRows::row`]), made once for the search, the
/// largest difference and the refit.
pub(super) struct Rows {
    /// Vertex i's entries are `start[i]..start[i + 1]`.
    start: Vec<usize>,
    entries: Vec<(u32, f64)>,
}

impl Rows {
    /// The rows of every vertex of `rig`, chunk by chunk on all cores.
    pub(super) fn new(rig: &Rig, joints: &Joints) -> Rows {
        let v = rig.vertex_count;
        let chunk = chunk_vertices(rig.bone_count);
        // Each chunk's row lengths and entries.
        type Chunk = (Vec<usize>, Vec<(u32, f64)>);
        let chunks: Vec<Chunk> = (0..v.div_ceil(chunk))
            .into_par_iter()
            .map(|c| {
                let (first, len) = (c * chunk, chunk.min(v - c * chunk));
                let mut rows = ChunkRows::new(rig, joints, first, len);
                let mut lengths = Vec::with_capacity(len);
                let mut entries = Vec::with_capacity(8 * len);
                for k in 0..len {
                    let row = rows.row(k);
                    lengths.push(row.len());
                    entries.extend_from_slice(row);
                }
                (lengths, entries)
            })
            .collect();
        let mut start = Vec::with_capacity(v + 1);
        start.push(0);
        let mut entries = Vec::with_capacity(chunks.iter().map(|c| c.1.len()).sum());
        for (lengths, chunk_entries) in chunks {
            start.extend(lengths.iter().scan(entries.len(), |end, &len| {
                *end += len;
                Some(*end)
            }));
            entries.extend(chunk_entries);
        }
        Rows { start, entries }
    }

    /// Vertex i's joint weights as (joint, weight), heaviest first.
    pub(super) fn row(&self, i: usize) -> &[(u32, f64)] {
        &self.entries[self.start[i]..self.start[i + 1]]
    }
}
