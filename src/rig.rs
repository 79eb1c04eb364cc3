//! The attachment of SPEC §4: closest bones S, closest visible bones C, heat h, the graph
//! Laplacian L of the mesh and the weights W, all in f64.
//!
//! W solves `(L + Δ(h)) W = Δ(h) C` (β = 1) for all B bones with one sparse Cholesky
//! factorisation (faer) and B solves. Vertices on a bone (d = 0, h = ∞) are fixed to their C
//! row and moved to the right-hand side; pieces of the mesh from which no bone is visible take
//! the fallback of §4 (S as C, 1/d² of the closest bone as h) for the solve only.

use std::borrow::Cow;
use std::time::{Duration, Instant};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use glam::DVec3;
use rayon::prelude::*;

use crate::error::Error;
use crate::obj::ObjMesh;
use crate::occlusion::Occluders;
use crate::skeleton::Skeleton;

/// The parallelism of faer's numeric factorisation and solves: none. On a surface mesh the
/// supernodes are small, and faer's default (rayon, all threads) spent the time waking and
/// parking threads around them: the numeric factorisation at 87 765 vertices took 190 ms with
/// it and 91 ms without, back to back. faer's dense kernels split their work between threads
/// by output blocks, so each entry gets the same arithmetic either way; the `--digest` hashes
/// of benches/rig.rs (×25 and ×289) and the §5 files are unchanged.
const FACTOR_PAR: Par = Par::Seq;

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
        // Sort each row by column in place (rows are short and insertion order is almost
        // sorted: only the diagonal, appended last, is usually out of place).
        for i in 0..vertex_count {
            let range = row_start[i]..row_start[i + 1];
            sort_by_index(&mut columns[range.clone()], &mut values[range]);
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
    /// Distances, S, C and h (the visibility queries dominate), with [`RigTimings::graph`]
    /// beside them: the wall time until both are done.
    pub visibility: Duration,
    /// L, the mesh's pieces, and the ordering and symbolic factorisation of the system's
    /// pattern: run beside the visibility, so inside [`RigTimings::visibility`]'s wall time.
    pub graph: Duration,
    /// After the visibility: the system's values and right-hand sides, and the numeric
    /// Cholesky factorisation.
    pub factorisation: Duration,
    /// The B triangular solves, and W laid out from their solution.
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

/// The closest point q of the bone segment `a`→`b` to `p`, computed exactly as §4 pins it
/// (every later test uses this q, so its bits are part of the contract):
/// `t = clamp(((p − a)·(b − a)) / ((b − a)·(b − a)), 0, 1)`, `q = a + t (b − a)`, each dot
/// product summed x + y + z in that order. The arithmetic is written out here rather than left
/// to glam's `dot` and operators, so that the order is visible and cannot change with glam's
/// internals; Rust never fuses `x * y + z` into a fused multiply-add unless asked (`mul_add`),
/// and nothing here asks. A zero-length bone (b − a = 0, so (b − a)·(b − a) = 0) is the point
/// a; so is a bone so short that (b − a)·(b − a) underflows to 0, where the formula would
/// divide by zero.
pub fn closest_point_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let (abx, aby, abz) = (b.x - a.x, b.y - a.y, b.z - a.z);
    let length2 = abx * abx + aby * aby + abz * abz;
    if length2 == 0.0 {
        return a;
    }
    let (apx, apy, apz) = (p.x - a.x, p.y - a.y, p.z - a.z);
    let t = ((apx * abx + apy * aby + apz * abz) / length2).clamp(0.0, 1.0);
    DVec3::new(a.x + t * abx, a.y + t * aby, a.z + t * abz)
}

/// |p − q|, the distance d of §4: `sqrt(dx·dx + dy·dy + dz·dz)`, summed x + y + z, written out
/// as [`closest_point_on_segment`] is.
pub fn distance(p: DVec3, q: DVec3) -> f64 {
    let (dx, dy, dz) = (p.x - q.x, p.y - q.y, p.z - q.z);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// True when `d` ties with `smaller` (≤ d): they differ by at most 1e-9 of the larger.
fn ties(smaller: f64, d: f64) -> bool {
    d - smaller <= TIE_TOLERANCE * d
}

/// Sorts `index` ascending, moving `value` along: insertion sort, linear on the nearly sorted
/// short rows it gets, and no allocation (a million rows each collected into a Vec of pairs
/// cost more than the sort).
fn sort_by_index<I: Copy + Ord>(index: &mut [I], value: &mut [f64]) {
    for k in 1..index.len() {
        let (key, v) = (index[k], value[k]);
        let mut at = k;
        while at > 0 && index[at - 1] > key {
            index[at] = index[at - 1];
            value[at] = value[at - 1];
            at -= 1;
        }
        index[at] = key;
        value[at] = v;
    }
}

/// S and C of a run of vertices in flat form, with each vertex's distance to its closest bone
/// and to its closest visible bone (None when it sees none).
struct Attachments {
    closest: BoneSets,
    visible: BoneSets,
    closest_distance: Vec<f64>,
    visible_distance: Vec<Option<f64>>,
}

impl Attachments {
    fn with_capacity(vertices: usize) -> Attachments {
        let sets = || BoneSets {
            start: {
                let mut start = Vec::with_capacity(vertices + 1);
                start.push(0);
                start
            },
            bones: Vec::with_capacity(vertices + vertices / 4),
        };
        Attachments {
            closest: sets(),
            visible: sets(),
            closest_distance: Vec::with_capacity(vertices),
            visible_distance: Vec::with_capacity(vertices),
        }
    }

    /// The attachments of consecutive runs of vertices as one.
    fn concatenate(pieces: Vec<Attachments>) -> Attachments {
        let vertices = pieces.iter().map(|p| p.closest_distance.len()).sum();
        let mut all = Attachments::with_capacity(vertices);
        for piece in pieces {
            for (sets, part) in [
                (&mut all.closest, &piece.closest),
                (&mut all.visible, &piece.visible),
            ] {
                let base = sets.bones.len() as u32;
                sets.bones.extend_from_slice(&part.bones);
                sets.start.extend(part.start[1..].iter().map(|&s| s + base));
            }
            all.closest_distance
                .extend_from_slice(&piece.closest_distance);
            all.visible_distance
                .extend_from_slice(&piece.visible_distance);
        }
        all
    }
}

/// Appends S, C and the distances of one vertex to `out`: bones in order of distance,
/// visibility tested from the nearest outwards until the first visible bone and the bones
/// tied with it are known.
fn attach_vertex(
    vertex: u32,
    p: DVec3,
    skeleton: &Skeleton,
    occluders: &Occluders,
    order: &mut Vec<(f64, u32, DVec3)>,
    answers: &mut Vec<([u64; 3], bool)>,
    out: &mut Attachments,
) {
    order.clear();
    answers.clear();
    for (j, bone) in skeleton.bones.iter().enumerate() {
        let q = closest_point_on_segment(p, bone.head, bone.tail);
        order.push((distance(p, q), j as u32, q));
    }
    let d_min = order.iter().map(|e| e.0).fold(f64::INFINITY, f64::min);
    out.closest
        .bones
        .extend(order.iter().filter(|e| ties(d_min, e.0)).map(|e| e.1));
    out.closest.start.push(out.closest.bones.len() as u32);
    let visible_first = out.visible.bones.len();
    let mut visible_distance = None;
    // Bones nearest first, picked one at a time: most vertices see their closest bone, so a
    // full sort of all B distances would be wasted. A tested bone's distance becomes ∞.
    // The nearest untested bone, the lower-numbered one of equal distances: `order` is in
    // bone order and `<` keeps the first (distances are square roots, never NaN or −0, so
    // `<` orders them as `total_cmp` would).
    let nearest_untested = |order: &[(f64, u32, DVec3)]| {
        let mut nearest: Option<usize> = None;
        for (k, e) in order.iter().enumerate() {
            if e.0.is_finite() && nearest.is_none_or(|n| e.0 < order[n].0) {
                nearest = Some(k);
            }
        }
        nearest.map(|k| (k, order[k]))
    };
    while let Some((k, (d, j, q))) = nearest_untested(order) {
        if let Some(dv) = visible_distance {
            if !ties(dv, d) {
                break;
            }
        }
        // A bone at distance 0 is visible (§4). Bones that meet at a joint often have the
        // same closest point, the joint: the same segment, whose answer is known (a quarter
        // of person-small's queries). Compared bit for bit, so that the answer reused is the
        // one the query would give.
        let key = q.to_array().map(f64::to_bits);
        let seen = answers.iter().find(|a| a.0 == key).map(|a| a.1);
        let visible = d == 0.0
            || seen.unwrap_or_else(|| {
                let visible = !occluders.blocked(vertex, p, q);
                answers.push((key, visible));
                visible
            });
        if visible {
            out.visible.bones.push(j);
            visible_distance.get_or_insert(d);
        }
        order[k].0 = f64::INFINITY;
    }
    out.visible.bones[visible_first..].sort_unstable();
    out.visible.start.push(out.visible.bones.len() as u32);
    out.closest_distance.push(d_min);
    out.visible_distance.push(visible_distance);
}

/// S, C and the distances of every vertex: the visibility queries on all cores, in runs of
/// vertices each into flat S and C (not two Vecs per vertex: a million vertices would mean two
/// million allocations).
fn attach_all(mesh: &ObjMesh, triangles: &[[u32; 3]], skeleton: &Skeleton) -> Attachments {
    let occluders = Occluders::new(&mesh.positions, triangles);
    const RUN: usize = 512;
    let pieces: Vec<Attachments> = mesh
        .positions
        .par_chunks(RUN)
        .enumerate()
        .map(|(run, positions)| {
            let mut out = Attachments::with_capacity(positions.len());
            let mut order = Vec::with_capacity(skeleton.bones.len());
            let mut answers = Vec::with_capacity(skeleton.bones.len());
            for (k, &p) in positions.iter().enumerate() {
                let vertex = (run * RUN + k) as u32;
                attach_vertex(
                    vertex,
                    p,
                    skeleton,
                    &occluders,
                    &mut order,
                    &mut answers,
                    &mut out,
                );
            }
            out
        })
        .collect();
    // The tree (a quarter of a GB at a million vertices) is dropped here, before the
    // factorisation's peak.
    Attachments::concatenate(pieces)
}

/// The lower triangle of L over the unknowns, by columns (= rows: it is symmetric), in faer's
/// compressed-column form: the diagonal first in each column (an isolated vertex gets a 0 there
/// for h to be added to), then the rows below it ascending.
struct LowerSystem {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
}

impl LowerSystem {
    /// `unknowns`: the vertices that are unknowns, ascending (unknown u is vertex
    /// `unknowns[u]`); the others are left out of the system. `unknown_index[i]` is vertex
    /// i's unknown number (`u32::MAX` for a fixed vertex), `None` when every vertex is one.
    fn new(laplacian: &Laplacian, unknowns: &[u32], unknown_index: Option<&[u32]>) -> LowerSystem {
        let n = unknowns.len();
        let capacity = laplacian.columns.len() / 2 + n;
        let mut col_ptr: Vec<usize> = Vec::with_capacity(n + 1);
        let mut row_idx: Vec<usize> = Vec::with_capacity(capacity);
        let mut values: Vec<f64> = Vec::with_capacity(capacity);
        col_ptr.push(0);
        for (u, &i) in unknowns.iter().enumerate() {
            let i = i as usize;
            row_idx.push(u);
            values.push(0.0);
            // Row i of L is sorted by vertex and unknown numbers ascend with vertex numbers,
            // so the rows below the diagonal come out ascending.
            for (k, value) in laplacian.row(i) {
                let k = k as usize;
                if k == i {
                    values[col_ptr[u]] = value;
                } else if k > i {
                    let row = unknown_index.map_or(k as u32, |index| index[k]);
                    if row != u32::MAX {
                        row_idx.push(row as usize);
                        values.push(value);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
        LowerSystem {
            col_ptr,
            row_idx,
            values,
        }
    }

    /// faer's ordering (AMD) and symbolic Cholesky factorisation of the pattern: what
    /// `sp_cholesky` does before the numeric factorisation, so the factor is the same.
    fn symbolic(&self) -> Result<SymbolicCholesky<usize>, faer::sparse::FaerError> {
        let n = self.col_ptr.len() - 1;
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        factorize_symbolic_cholesky(pattern, Side::Lower, Default::default(), Default::default())
    }
}

/// Computes S, C, h, L and W for `mesh` bound to `skeleton`. `progress` gets a line for each
/// stage of a large rig (§9: progress for steps that take over about a second).
pub fn rig(
    mesh: &ObjMesh,
    skeleton: &Skeleton,
    progress: &mut dyn FnMut(&str),
) -> Result<Rig, Error> {
    rig_from_parts(mesh, None, None, skeleton, progress)
}

/// [`rig`] with the mesh's `triangles()` and `edges()` already made (the scene keeps them for
/// drawing, so they are built once).
pub fn rig_with_topology(
    mesh: &ObjMesh,
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    skeleton: &Skeleton,
    progress: &mut dyn FnMut(&str),
) -> Result<Rig, Error> {
    rig_from_parts(mesh, Some(triangles), Some(edges), skeleton, progress)
}

/// [`rig`], with the triangles and edges made here (each on the side of the rig that needs
/// it, so the edges are sorted beside the visibility) unless they are given.
fn rig_from_parts(
    mesh: &ObjMesh,
    triangles: Option<&[[u32; 3]]>,
    edges: Option<&[[u32; 2]]>,
    skeleton: &Skeleton,
    progress: &mut dyn FnMut(&str),
) -> Result<Rig, Error> {
    let vertex_count = mesh.vertex_count();
    let bone_count = skeleton.bones.len();
    if bone_count == 0 {
        return Err(Error::Usage("the skeleton has no bones".into()));
    }
    let large = vertex_count >= 200_000;
    if large {
        progress(&format!(
            "rigging {vertex_count} vertices to {bone_count} bones: visibility and ordering…"
        ));
    }
    // The visibility (both cores) and everything that depends only on the mesh graph — L, its
    // pieces, and faer's fill-reducing ordering and symbolic Cholesky factorisation of the
    // system's pattern (single-threaded) — at once: the symbolic part fills the second core
    // while the first one's share of the queries would otherwise wait on it later. The pattern
    // is that of every vertex unknown; only a vertex on a bone (h = ∞) takes its row out, and
    // then the pattern is redone after the visibility (rare: no course mesh has one).
    let started = Instant::now();
    let ((attachments, heat), graph) = rayon::join(
        || {
            let triangles = triangles.map_or_else(|| Cow::Owned(mesh.triangles()), Cow::Borrowed);
            let attachments = attach_all(mesh, &triangles, skeleton);
            let heat: Vec<f64> = attachments
                .visible_distance
                .iter()
                .map(|a| match a {
                    Some(d) => 1.0 / (d * d),
                    None => 0.0,
                })
                .collect();
            (attachments, heat)
        },
        || {
            let started = Instant::now();
            let edges = edges.map_or_else(|| Cow::Owned(mesh.edges()), Cow::Borrowed);
            let laplacian = Laplacian::from_edges(vertex_count, &edges);
            let component = connected_components(vertex_count, &edges);
            let all_unknown: Vec<u32> = (0..vertex_count as u32).collect();
            let pattern = LowerSystem::new(&laplacian, &all_unknown, None);
            let symbolic = pattern.symbolic();
            (laplacian, component, pattern, symbolic, started.elapsed())
        },
    );
    let visibility = started.elapsed();
    let (laplacian, component, full_pattern, full_symbolic, graph_time) = graph;

    let started = Instant::now();
    if large {
        progress("rigging: factorising the system…");
    }
    // Pieces in which no vertex sees a bone would make the system singular (§4).
    let component_count = component.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut component_sees = vec![false; component_count];
    for (i, a) in attachments.visible_distance.iter().enumerate() {
        if a.is_some() {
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
            let d = attachments.closest_distance[i];
            solve_heat[i] = 1.0 / (d * d);
        }
    }
    let fallback_components = component_sees.iter().filter(|&&s| !s).count();
    let solve_bones = |i: usize| -> &[u32] {
        if uses_fallback[i] {
            attachments.closest.row(i)
        } else {
            attachments.visible.row(i)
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
    let (mut system, symbolic) = if n == vertex_count {
        (full_pattern, full_symbolic)
    } else {
        drop(full_pattern);
        let system = LowerSystem::new(&laplacian, &unknowns, Some(&unknown_index));
        let symbolic = system.symbolic();
        (system, symbolic)
    };

    // h added to the diagonal of L: the lower triangle of (L + Δh) over the unknowns. The
    // diagonal comes first in its column. An isolated vertex has no L_ii, and its diagonal is
    // h alone: 0 + h is h, bit for bit (h ≥ 0).
    for (u, &i) in unknowns.iter().enumerate() {
        system.values[system.col_ptr[u]] += solve_heat[i as usize];
    }
    // The right-hand sides Δh·C + A·W_fixed: needed by the solves, not by the factorisation,
    // so they are made on the other core while faer factorises on one.
    let right_hand_sides = || {
        // Zeros written, not calloc'd: the loop below reads each entry before writing it, and
        // on fresh zero pages that is two faults a page, the second with a TLB shootdown on
        // every core.
        let mut rhs = Vec::with_capacity(n * bone_count);
        rhs.resize(n * bone_count, 0.0);
        for (u, &i) in unknowns.iter().enumerate() {
            let i = i as usize;
            if n < vertex_count {
                for (k, value) in laplacian.row(i) {
                    let k = k as usize;
                    if k != i && unknown_index[k] == u32::MAX {
                        // −L_ik · W_k moves to the right-hand side. W_k is 1/|C_k| on the
                        // bones of C_k and 0 elsewhere; the zero terms are skipped, which
                        // changes no bit: every term of the right-hand side is ≥ 0, so it
                        // never holds a −0 to flip.
                        let bones = solve_bones(k);
                        let weight = 1.0 / bones.len() as f64;
                        for &j in bones {
                            rhs[j as usize * n + u] -= value * weight;
                        }
                    }
                }
            }
            let bones = solve_bones(i);
            for &j in bones {
                rhs[j as usize * n + u] += solve_heat[i] / bones.len() as f64;
            }
        }
        rhs
    };

    let mut factorisation = started.elapsed();
    let mut solves = Duration::ZERO;
    let mut rhs;
    if n > 0 {
        let cannot = |e: &dyn std::fmt::Debug| {
            Error::Usage(format!(
                "the weight system could not be factorised ({e:?}); the mesh may have non-finite or coincident data"
            ))
        };
        let symbolic = symbolic.map_err(|e| cannot(&e))?;
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &system.col_ptr, None, &system.row_idx);
        let matrix = SparseColMatRef::new(pattern, &system.values);
        // What faer's `sp_cholesky` does, with the parallelism chosen here (see FACTOR_PAR).
        let factorise = || -> Result<Vec<f64>, Error> {
            // Written zeros, as faer's own `Llt` makes them (see the right-hand sides).
            let mut factor_values = Vec::with_capacity(symbolic.len_val());
            factor_values.resize(symbolic.len_val(), 0.0);
            let mut scratch = MemBuffer::try_new(
                symbolic.factorize_numeric_llt_scratch::<f64>(FACTOR_PAR, Default::default()),
            )
            .map_err(|e| cannot(&e))?;
            symbolic
                .factorize_numeric_llt::<f64>(
                    &mut factor_values,
                    matrix,
                    Side::Lower,
                    Default::default(),
                    FACTOR_PAR,
                    MemStack::new(&mut scratch),
                    Default::default(),
                )
                .map_err(|e| cannot(&e))?;
            Ok(factor_values)
        };
        let (factor_values, made) = rayon::join(factorise, right_hand_sides);
        let factor_values = factor_values?;
        rhs = made;
        let llt = LltRef::new(&symbolic, &factor_values);
        factorisation = started.elapsed();
        if large {
            progress(&format!("rigging: {bone_count} solves…"));
        }
        let started_solves = Instant::now();
        // The B columns are independent: solve them in as many blocks as there are threads,
        // each block on its own core, each block's solve on that core alone. faer's solve
        // walks the supernodes in order and their dense blocks are too small on a mesh for
        // its own threads to help. A column's arithmetic is the same whichever block it is in
        // (the digests of benches/rig.rs and the §5 files agree bit for bit).
        let blocks = rayon::current_num_threads().clamp(1, bone_count);
        let block_columns = bone_count.div_ceil(blocks);
        rhs.par_chunks_mut(block_columns * n).for_each(|block| {
            let columns = block.len() / n;
            let mut scratch =
                MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(columns, FACTOR_PAR));
            llt.solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(block, n, columns),
                FACTOR_PAR,
                MemStack::new(&mut scratch),
            );
        });
        solves = started_solves.elapsed();
    } else {
        rhs = right_hand_sides();
    }
    // W in the solution's place (at a million vertices a second V×B array is 240 MB): when
    // vertices are fixed, each column's unknowns spread out to their vertices and the fixed
    // rows get C, back to front, so that nothing is overwritten before it has moved (the
    // destination j·V + i is never before the source j·n + u).
    let started_spread = Instant::now();
    let mut weights = rhs;
    if n < vertex_count {
        weights.resize(vertex_count * bone_count, 0.0);
        for j in (0..bone_count).rev() {
            let mut u = n;
            for i in (0..vertex_count).rev() {
                weights[j * vertex_count + i] = if unknown_index[i] != u32::MAX {
                    u -= 1;
                    weights[j * n + u]
                } else {
                    let bones = solve_bones(i);
                    if bones.contains(&(j as u32)) {
                        1.0 / bones.len() as f64
                    } else {
                        0.0
                    }
                };
            }
        }
    }
    // Counted with the solves, as the copy into W was.
    solves += started_spread.elapsed();
    let timings = RigTimings {
        visibility,
        graph: graph_time,
        factorisation,
        solves,
    };
    Ok(Rig {
        vertex_count,
        bone_count,
        closest: attachments.closest,
        visible: attachments.visible,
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
