//! The attachment of SPEC §4: closest bones S, closest visible bones C, heat h, the graph
//! Laplacian L of the mesh and the weights W, all in f64.
//!
//! W solves `(L + Δ(h)) W = Δ(h) C` (β = 1) for all B bones with one sparse Cholesky
//! factorisation (faer) and B solves. Vertices on a bone (d = 0, h = ∞) are fixed to their C
//! row and moved to the right-hand side; pieces of the mesh from which no bone is visible take
//! the fallback of §4 (S as C, 1/d² of the closest bone as h) for the solve only.

use std::time::{Duration, Instant};

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{MatMut, Side};
use glam::DVec3;
use rayon::prelude::*;

use crate::error::Error;
use crate::obj::ObjMesh;
use crate::occlusion::Occluders;
use crate::skeleton::Skeleton;

/// Two distances tie when they differ by at most this fraction of the larger (§4).
pub const TIE_TOLERANCE: f64 = 1e-9;

/// A set of bones per vertex, stored flat: vertex i's bones (0-based, ascending) are
/// `bones[start[i]..start[i + 1]]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoneSets {
    pub start: Vec<u32>,
    pub bones: Vec<u32>,
}

impl BoneSets {
    pub fn row(&self, i: usize) -> &[u32] {
        &self.bones[self.start[i] as usize..self.start[i + 1] as usize]
    }

    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn from_rows(rows: &[Vec<u32>]) -> BoneSets {
        let mut start = Vec::with_capacity(rows.len() + 1);
        let mut bones = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        start.push(0);
        for row in rows {
            bones.extend_from_slice(row);
            start.push(bones.len() as u32);
        }
        BoneSets { start, bones }
    }
}

/// L = Δ(A·1) − A in compressed rows (columns ascending, diagonal included where nonzero).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Laplacian {
    pub row_start: Vec<usize>,
    pub columns: Vec<u32>,
    pub values: Vec<f64>,
}

impl Laplacian {
    /// Row i as (column, value) pairs.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let range = self.row_start[i]..self.row_start[i + 1];
        self.columns[range.clone()]
            .iter()
            .copied()
            .zip(self.values[range].iter().copied())
    }

    /// From the mesh edges (each once, smaller index first).
    pub fn from_edges(vertex_count: usize, edges: &[[u32; 2]]) -> Laplacian {
        let mut degree = vec![0u32; vertex_count];
        for &[a, b] in edges {
            degree[a as usize] += 1;
            degree[b as usize] += 1;
        }
        let mut row_start = Vec::with_capacity(vertex_count + 1);
        row_start.push(0usize);
        for (i, &d) in degree.iter().enumerate() {
            let diagonal = usize::from(d > 0);
            row_start.push(row_start[i] + d as usize + diagonal);
        }
        let nnz = row_start[vertex_count];
        let mut columns = vec![0u32; nnz];
        let mut values = vec![0.0; nnz];
        let mut fill: Vec<usize> = row_start[..vertex_count].to_vec();
        for &[a, b] in edges {
            for (row, col) in [(a, b), (b, a)] {
                let k = fill[row as usize];
                columns[k] = col;
                values[k] = -1.0;
                fill[row as usize] += 1;
            }
        }
        for (i, &d) in degree.iter().enumerate() {
            if d > 0 {
                let k = fill[i];
                columns[k] = i as u32;
                values[k] = d as f64;
            }
        }
        // Sort each row by column (rows are short: insertion order is almost sorted).
        for i in 0..vertex_count {
            let range = row_start[i]..row_start[i + 1];
            let mut pairs: Vec<(u32, f64)> = columns[range.clone()]
                .iter()
                .copied()
                .zip(values[range.clone()].iter().copied())
                .collect();
            pairs.sort_unstable_by_key(|p| p.0);
            for (k, (c, v)) in range.zip(pairs) {
                columns[k] = c;
                values[k] = v;
            }
        }
        Laplacian {
            row_start,
            columns,
            values,
        }
    }
}

/// Where the time of a rig went.
#[derive(Clone, Copy, Debug, Default)]
pub struct RigTimings {
    /// Distances, S, C and h (the visibility queries dominate).
    pub visibility: Duration,
    /// Building L and the system, ordering and Cholesky factorisation.
    pub factorisation: Duration,
    /// The B triangular solves.
    pub solves: Duration,
}

/// The attachment of a mesh to a skeleton.
#[derive(Clone, Debug)]
pub struct Rig {
    pub vertex_count: usize,
    pub bone_count: usize,
    /// S: the closest bones of each vertex.
    pub closest: BoneSets,
    /// C: the closest visible bones of each vertex (empty when none is visible).
    pub visible: BoneSets,
    /// h_i = 1/d_i² of the closest visible bone (∞ at distance 0), 0 when none is visible.
    pub heat: Vec<f64>,
    pub laplacian: Laplacian,
    /// W, column-major: the weight of vertex i on bone j is `weights[j * vertex_count + i]`.
    pub weights: Vec<f64>,
    /// Connected pieces in which no vertex sees a bone, and their vertices (§4 fallback).
    pub fallback_components: usize,
    pub fallback_vertices: usize,
    pub timings: RigTimings,
}

impl Rig {
    /// W_ij (0-based vertex and bone).
    pub fn weight(&self, vertex: usize, bone: usize) -> f64 {
        self.weights[bone * self.vertex_count + vertex]
    }

    /// Row i of W, all B bones in order.
    pub fn weight_row(&self, vertex: usize) -> Vec<f64> {
        (0..self.bone_count)
            .map(|j| self.weight(vertex, j))
            .collect()
    }
}

/// The closest point of the segment `a`–`b` (a point when a = b) to `p`.
pub fn closest_point_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let length2 = ab.length_squared();
    if length2 == 0.0 {
        return a;
    }
    let t = ((p - a).dot(ab) / length2).clamp(0.0, 1.0);
    a + ab * t
}

/// True when `d` ties with `smaller` (≤ d): they differ by at most 1e-9 of the larger.
fn ties(smaller: f64, d: f64) -> bool {
    d - smaller <= TIE_TOLERANCE * d
}

struct VertexAttachment {
    closest: Vec<u32>,
    visible: Vec<u32>,
    closest_distance: f64,
    visible_distance: Option<f64>,
}

/// S, C and the distances for one vertex: bones in order of distance, visibility tested from
/// the nearest outwards until the first visible bone and the bones tied with it are known.
fn attach_vertex(
    vertex: u32,
    p: DVec3,
    skeleton: &Skeleton,
    occluders: &Occluders,
    order: &mut Vec<(f64, u32, DVec3)>,
) -> VertexAttachment {
    order.clear();
    for (j, bone) in skeleton.bones.iter().enumerate() {
        let q = closest_point_on_segment(p, bone.head, bone.tail);
        order.push((p.distance(q), j as u32, q));
    }
    let d_min = order.iter().map(|e| e.0).fold(f64::INFINITY, f64::min);
    let closest: Vec<u32> = order
        .iter()
        .filter(|e| ties(d_min, e.0))
        .map(|e| e.1)
        .collect();
    let mut visible = Vec::new();
    let mut visible_distance = None;
    // Bones nearest first, picked one at a time: most vertices see their closest bone, so a
    // full sort of all B distances would be wasted. A tested bone's distance becomes ∞.
    while let Some((k, &(d, j, q))) = order
        .iter()
        .enumerate()
        .filter(|(_, e)| e.0.is_finite())
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0).then(a.1 .1.cmp(&b.1 .1)))
    {
        if let Some(dv) = visible_distance {
            if !ties(dv, d) {
                break;
            }
        }
        // A bone at distance 0 is visible (§4).
        if d == 0.0 || !occluders.blocked(vertex, p, q) {
            visible.push(j);
            visible_distance.get_or_insert(d);
        }
        order[k].0 = f64::INFINITY;
    }
    visible.sort_unstable();
    VertexAttachment {
        closest,
        visible,
        closest_distance: d_min,
        visible_distance,
    }
}

/// Computes S, C, h, L and W for `mesh` bound to `skeleton`. `progress` gets a line for each
/// stage of a large rig (§9: progress for steps that take over about a second).
pub fn rig(
    mesh: &ObjMesh,
    skeleton: &Skeleton,
    progress: &mut dyn FnMut(&str),
) -> Result<Rig, Error> {
    let vertex_count = mesh.vertex_count();
    let bone_count = skeleton.bones.len();
    if bone_count == 0 {
        return Err(Error::Usage("the skeleton has no bones".into()));
    }
    let large = vertex_count >= 200_000;
    let started = Instant::now();
    if large {
        progress(&format!(
            "rigging {vertex_count} vertices to {bone_count} bones: visibility…"
        ));
    }
    let triangles = mesh.triangles();
    let occluders = Occluders::new(&mesh.positions, &triangles);
    let attachments: Vec<VertexAttachment> = mesh
        .positions
        .par_iter()
        .enumerate()
        .map_init(Vec::new, |order, (i, &p)| {
            attach_vertex(i as u32, p, skeleton, &occluders, order)
        })
        .collect();
    let heat: Vec<f64> = attachments
        .iter()
        .map(|a| match a.visible_distance {
            Some(d) => 1.0 / (d * d),
            None => 0.0,
        })
        .collect();
    let visibility = started.elapsed();

    let started = Instant::now();
    if large {
        progress("rigging: factorising the system…");
    }
    let edges = mesh.edges();
    let laplacian = Laplacian::from_edges(vertex_count, &edges);

    // Pieces in which no vertex sees a bone would make the system singular (§4).
    let component = connected_components(vertex_count, &edges);
    let component_count = component.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut component_sees = vec![false; component_count];
    for (i, a) in attachments.iter().enumerate() {
        if a.visible_distance.is_some() {
            component_sees[component[i] as usize] = true;
        }
    }
    let mut fallback_vertices = 0;
    let mut solve_heat = heat.clone();
    let uses_fallback: Vec<bool> = (0..vertex_count)
        .map(|i| !component_sees[component[i] as usize])
        .collect();
    for i in 0..vertex_count {
        if uses_fallback[i] {
            fallback_vertices += 1;
            let d = attachments[i].closest_distance;
            solve_heat[i] = 1.0 / (d * d);
        }
    }
    let fallback_components = component_sees.iter().filter(|&&s| !s).count();
    let solve_bones = |i: usize| -> &[u32] {
        if uses_fallback[i] {
            &attachments[i].closest
        } else {
            &attachments[i].visible
        }
    };

    // Vertices with h = ∞ (on a bone) are fixed: W_i = C_i exactly. The rest are unknowns.
    let mut unknown_index = vec![u32::MAX; vertex_count];
    let mut unknowns: Vec<u32> = Vec::with_capacity(vertex_count);
    for i in 0..vertex_count {
        if solve_heat[i].is_finite() {
            unknown_index[i] = unknowns.len() as u32;
            unknowns.push(i as u32);
        }
    }
    let n = unknowns.len();
    let mut weights = vec![0.0; vertex_count * bone_count];
    for i in 0..vertex_count {
        if !solve_heat[i].is_finite() {
            let bones = solve_bones(i);
            for &j in bones {
                weights[j as usize * vertex_count + i] = 1.0 / bones.len() as f64;
            }
        }
    }

    // The lower triangle of (L + Δh) over the unknowns, by columns (= rows, it is symmetric),
    // and the right-hand sides Δh·C + A·W_fixed.
    let mut col_ptr: Vec<usize> = Vec::with_capacity(n + 1);
    let mut row_idx: Vec<usize> = Vec::with_capacity(laplacian.columns.len() / 2 + n);
    let mut values: Vec<f64> = Vec::with_capacity(laplacian.columns.len() / 2 + n);
    let mut rhs = vec![0.0; n * bone_count];
    col_ptr.push(0);
    for (u, &i) in unknowns.iter().enumerate() {
        let i = i as usize;
        let mut diagonal_done = false;
        for (k, value) in laplacian.row(i) {
            let k = k as usize;
            if k == i {
                row_idx.push(u);
                values.push(value + solve_heat[i]);
                diagonal_done = true;
            } else if unknown_index[k] == u32::MAX {
                // −L_ik · W_k moves to the right-hand side.
                for j in 0..bone_count {
                    rhs[j * n + u] -= value * weights[j * vertex_count + k];
                }
            } else if unknown_index[k] as usize > u {
                row_idx.push(unknown_index[k] as usize);
                values.push(value);
            }
        }
        if !diagonal_done {
            // An isolated vertex: its row of L is empty, so the diagonal is h alone. Sorted
            // order needs it first in its column, which it is (no other entries).
            row_idx.push(u);
            values.push(solve_heat[i]);
        }
        let bones = solve_bones(i);
        for &j in bones {
            rhs[j as usize * n + u] += solve_heat[i] / bones.len() as f64;
        }
        col_ptr.push(row_idx.len());
    }
    // Row indices of each column must ascend with the diagonal first: the Laplacian row is
    // sorted by vertex index and unknown indices ascend with vertex index, but the diagonal
    // was pushed in column order; fix each column's order.
    for u in 0..n {
        let range = col_ptr[u]..col_ptr[u + 1];
        let mut pairs: Vec<(usize, f64)> = row_idx[range.clone()]
            .iter()
            .copied()
            .zip(values[range.clone()].iter().copied())
            .collect();
        pairs.sort_unstable_by_key(|p| p.0);
        for (k, (r, v)) in range.zip(pairs) {
            row_idx[k] = r;
            values[k] = v;
        }
    }

    let mut factorisation = started.elapsed();
    let mut solves = Duration::ZERO;
    if n > 0 {
        let symbolic = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let matrix = SparseColMatRef::new(symbolic, &values);
        let llt = matrix.sp_cholesky(Side::Lower).map_err(|e| {
            Error::Usage(format!(
                "the weight system could not be factorised ({e:?}); the mesh may have non-finite or coincident data"
            ))
        })?;
        factorisation = started.elapsed();
        if large {
            progress(&format!("rigging: {bone_count} solves…"));
        }
        let started_solves = Instant::now();
        llt.solve_in_place(MatMut::from_column_major_slice_mut(&mut rhs, n, bone_count));
        if n == vertex_count {
            // No vertex is fixed: the solution already has W's layout.
            weights = rhs;
        } else {
            for j in 0..bone_count {
                for (u, &i) in unknowns.iter().enumerate() {
                    weights[j * vertex_count + i as usize] = rhs[j * n + u];
                }
            }
        }
        solves = started_solves.elapsed();
    }
    let timings = RigTimings {
        visibility,
        factorisation,
        solves,
    };
    let closest: Vec<Vec<u32>> = attachments.iter().map(|a| a.closest.clone()).collect();
    let visible: Vec<Vec<u32>> = attachments.into_iter().map(|a| a.visible).collect();
    Ok(Rig {
        vertex_count,
        bone_count,
        closest: BoneSets::from_rows(&closest),
        visible: BoneSets::from_rows(&visible),
        heat,
        laplacian,
        weights,
        fallback_components,
        fallback_vertices,
        timings,
    })
}

/// The connected piece of each vertex in the graph of mesh edges (union–find).
pub fn connected_components(vertex_count: usize, edges: &[[u32; 2]]) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    for &[a, b] in edges {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let mut label = vec![u32::MAX; vertex_count];
    let mut next = 0;
    (0..vertex_count as u32)
        .map(|i| {
            let root = find(&mut parent, i) as usize;
            if label[root] == u32::MAX {
                label[root] = next;
                next += 1;
            }
            label[root]
        })
        .collect()
}
