//! The weights of spec §4: `(L + Δ(h)) W = Δ(h) C` (β = 1) for all B bones, with one sparse
//! Cholesky factorisation (faer) and B triangular solves. In: L, and the h and bones of the
//! [`SolveInput`]; out: W, dense and column-major. Vertices on a bone (h = ∞) are fixed to
//! their C row and moved to the right-hand side.

use std::time::{Duration, Instant};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{FaerError, SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use rayon::prelude::*;

use super::attachment::SolveInput;
use super::laplacian::Laplacian;
use crate::error::Error;

/// The parallelism of faer's numeric factorisation and solves: none. On a surface mesh the
/// supernodes are small, and faer's default (rayon, all threads) spent the time waking and
/// parking threads around them: the numeric factorisation at 87 765 vertices took 190 ms with
/// it and 91 ms without, back to back. faer's dense kernels split their work between threads
/// by output blocks, so each entry gets the same arithmetic either way; the `--digest` hashes
/// of benches/rig.rs (×25 and ×289) and the §5 files are unchanged.
const FACTOR_PAR: Par = Par::Seq;

/// From this many unknowns on, the factorisation is supernodal whatever faer's estimate of its
/// work would choose. On the default figure subdivided once (34 310 vertices) faer chose the
/// simplicial factorisation, which takes 7 instructions a multiply-add: the supernodal one,
/// whose dense blocks run in faer's matrix kernels, does the --write in 1.62 G instructions
/// instead of 1.88 G (factorisation 344 M -> 153 M). It changes the rounding of W (a sum
/// taken in another order): at 34 310 vertices by at most 4.6e-15 (BENCHMARKS.md, "Speed
/// against Blender"). Below it faer's choice stands, so the course meshes and the default
/// figure (at most 5 720 vertices, where the two are within 1 % of each other) keep every
/// bit; from about 87 000 vertices on faer chose the supernodal one itself.
const SUPERNODAL_FROM: usize = 16_384;

/// The lower triangle of L over the unknowns, by columns (= rows: it is symmetric), in faer's
/// compressed-column form: the diagonal first in each column (an isolated vertex gets a 0 there
/// for h to be added to), then the rows below it ascending.
pub(super) struct LowerSystem {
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
    /// `sp_cholesky` does before the numeric factorisation, except that from
    /// [`SUPERNODAL_FROM`] unknowns on the factorisation is always supernodal.
    fn symbolic(&self) -> Result<SymbolicCholesky<usize>, FaerError> {
        let n = self.col_ptr.len() - 1;
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: if n >= SUPERNODAL_FROM {
                SupernodalThreshold::FORCE_SUPERNODAL
            } else {
                SupernodalThreshold::AUTO
            },
            ..Default::default()
        };
        factorize_symbolic_cholesky(pattern, Side::Lower, Default::default(), params)
    }
}

/// The pattern of the system with every vertex an unknown, and its ordering and symbolic
/// factorisation: they depend on the mesh graph alone, so they are made beside the visibility
/// (see [`super::rig`]). Only a vertex on a bone (h = ∞) takes its row out, and then the
/// pattern is redone (rare: no course mesh has one).
pub(super) struct Pattern {
    system: LowerSystem,
    symbolic: Result<SymbolicCholesky<usize>, FaerError>,
}

impl Pattern {
    pub fn of_every_vertex(laplacian: &Laplacian) -> Pattern {
        let every_vertex: Vec<u32> = (0..laplacian.row_start.len() as u32 - 1).collect();
        let system = LowerSystem::new(laplacian, &every_vertex, None);
        let symbolic = system.symbolic();
        Pattern { system, symbolic }
    }
}

/// The unknowns of the system: every vertex but those on a bone (h = ∞), whose rows of W are
/// fixed to exactly C.
struct Unknowns {
    /// The vertices that are unknowns, ascending (unknown u is vertex `vertices[u]`).
    vertices: Vec<u32>,
    /// Each vertex's unknown number, `u32::MAX` for a fixed vertex.
    index: Vec<u32>,
}

impl Unknowns {
    fn new(heat: &[f64]) -> Unknowns {
        let mut index = vec![u32::MAX; heat.len()];
        let mut vertices: Vec<u32> = Vec::with_capacity(heat.len());
        for (i, h) in heat.iter().enumerate() {
            if h.is_finite() {
                index[i] = vertices.len() as u32;
                vertices.push(i as u32);
            }
        }
        Unknowns { vertices, index }
    }

    fn len(&self) -> usize {
        self.vertices.len()
    }

    fn every_vertex(&self) -> bool {
        self.vertices.len() == self.index.len()
    }
}

/// W, column-major (`weights[j * V + i]`), and the time of the factorisation (from `started`,
/// so it includes what came before it since then) and of the solves.
pub(super) struct Solved {
    pub weights: Vec<f64>,
    pub factorisation: Duration,
    pub solves: Duration,
}

/// Solves for W. `pattern` is [`Pattern::of_every_vertex`] of `laplacian`; `progress` gets a
/// line before the solves when `large`.
pub(super) fn solve_weights(
    laplacian: &Laplacian,
    input: &SolveInput,
    pattern: Pattern,
    bone_count: usize,
    started: Instant,
    progress: &mut dyn FnMut(&str),
    large: bool,
) -> Result<Solved, Error> {
    let unknowns = Unknowns::new(&input.heat);
    let n = unknowns.len();
    let (mut system, symbolic) = if unknowns.every_vertex() {
        (pattern.system, pattern.symbolic)
    } else {
        drop(pattern);
        let system = LowerSystem::new(laplacian, &unknowns.vertices, Some(&unknowns.index));
        let symbolic = system.symbolic();
        (system, symbolic)
    };
    // h added to the diagonal of L: the lower triangle of (L + Δh) over the unknowns. The
    // diagonal comes first in its column. An isolated vertex has no L_ii, and its diagonal is
    // h alone: 0 + h is h, bit for bit (h ≥ 0).
    for (u, &i) in unknowns.vertices.iter().enumerate() {
        system.values[system.col_ptr[u]] += input.heat[i as usize];
    }
    let right_hand_sides = || right_hand_sides(laplacian, input, &unknowns, bone_count);
    let mut solves = Duration::ZERO;
    let (mut weights, factorisation) = if n > 0 {
        let symbolic = symbolic.map_err(|e| cannot_factorise(&e))?;
        // The right-hand sides are needed by the solves, not by the factorisation, so they are
        // made on the other core while faer factorises on one.
        let (factor_values, mut rhs) =
            rayon::join(|| factorise(&symbolic, &system), right_hand_sides);
        let factor_values =
            factor_values.map_err(|e| heat_too_small(&system, input, &unknowns).unwrap_or(e))?;
        let factorisation = started.elapsed();
        if large {
            progress(&format!("rigging: {bone_count} solves…"));
        }
        let started_solves = Instant::now();
        solve_in_blocks(
            &LltRef::new(&symbolic, &factor_values),
            &mut rhs,
            n,
            bone_count,
        );
        solves = started_solves.elapsed();
        (rhs, factorisation)
    } else {
        (right_hand_sides(), started.elapsed())
    };
    // Counted with the solves, as the copy into W was.
    let started_spread = Instant::now();
    spread_fixed_rows(&mut weights, input, &unknowns, bone_count);
    solves += started_spread.elapsed();
    Ok(Solved {
        weights,
        factorisation,
        solves,
    })
}

/// Below this share of L's diagonal on every vertex, h cannot hold the system away from L's
/// null space in f64 (L's rows sum to 0; ε is 1.1e-16).
const NEGLIGIBLE_HEAT: f64 = 1e-12;

/// Why the factorisation failed, when h is negligible beside L on every vertex: §4's h = 1/d²
/// is in the mesh's unit and L has none, so a mesh in a large enough unit (the default figure
/// × 1e9) has no h to speak of.
fn heat_too_small(system: &LowerSystem, input: &SolveInput, unknowns: &Unknowns) -> Option<Error> {
    let largest = unknowns
        .vertices
        .iter()
        .enumerate()
        .map(|(u, &i)| {
            let h = input.heat[i as usize];
            let laplacian = system.values[system.col_ptr[u]] - h;
            if laplacian > 0.0 {
                h / laplacian
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max);
    (largest < NEGLIGIBLE_HEAT).then(|| {
        Error::Rig(format!(
            "the weight system could not be factorised: its h is at most {largest:.0e} of L's diagonal on every vertex, too little to count in f64 (spec §4's h = 1/d² is in the mesh's unit, L has none: the mesh is too large in its unit for §4; --weights robust's h has no unit)"
        ))
    })
}

fn cannot_factorise(e: &dyn std::fmt::Debug) -> Error {
    Error::Rig(format!(
        "the weight system could not be factorised ({e:?}); the mesh may have non-finite or coincident data"
    ))
}

/// The numeric Cholesky factorisation of the system: what faer's `sp_cholesky` does, with the
/// parallelism chosen here (see [`FACTOR_PAR`]).
fn factorise(symbolic: &SymbolicCholesky<usize>, system: &LowerSystem) -> Result<Vec<f64>, Error> {
    let n = system.col_ptr.len() - 1;
    let pattern =
        SymbolicSparseColMatRef::new_checked(n, n, &system.col_ptr, None, &system.row_idx);
    let matrix = SparseColMatRef::new(pattern, &system.values);
    // Written zeros, as faer's own `Llt` makes them (see the right-hand sides).
    let mut factor_values = Vec::with_capacity(symbolic.len_val());
    factor_values.resize(symbolic.len_val(), 0.0);
    let mut scratch = MemBuffer::try_new(
        symbolic.factorize_numeric_llt_scratch::<f64>(FACTOR_PAR, Default::default()),
    )
    .map_err(|e| cannot_factorise(&e))?;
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
        .map_err(|e| cannot_factorise(&e))?;
    Ok(factor_values)
}

/// The right-hand sides Δh·C + A·W_fixed over the unknowns, column-major (n × B).
fn right_hand_sides(
    laplacian: &Laplacian,
    input: &SolveInput,
    unknowns: &Unknowns,
    bone_count: usize,
) -> Vec<f64> {
    let n = unknowns.len();
    // Zeros written, not calloc'd: the loop below reads each entry before writing it, and on
    // fresh zero pages that is two faults a page, the second with a TLB shootdown on every
    // core.
    let mut rhs = Vec::with_capacity(n * bone_count);
    rhs.resize(n * bone_count, 0.0);
    for (u, &i) in unknowns.vertices.iter().enumerate() {
        let i = i as usize;
        if !unknowns.every_vertex() {
            for (k, value) in laplacian.row(i) {
                let k = k as usize;
                if k != i && unknowns.index[k] == u32::MAX {
                    // −L_ik · W_k moves to the right-hand side. W_k is 1/|C_k| on the bones
                    // of C_k and 0 elsewhere; the zero terms are skipped, which changes no
                    // bit: every term of the right-hand side is ≥ 0, so it never holds a −0
                    // to flip.
                    let bones = input.bones(k);
                    let weight = 1.0 / bones.len() as f64;
                    for &j in bones {
                        rhs[j as usize * n + u] -= value * weight;
                    }
                }
            }
        }
        let bones = input.bones(i);
        for &j in bones {
            rhs[j as usize * n + u] += input.heat[i] / bones.len() as f64;
        }
    }
    rhs
}

/// Solves the B columns of `rhs` (n × B, column-major) in place. The columns are independent:
/// they are solved in as many blocks as there are threads, each block on its own core, each
/// block's solve on that core alone. faer's solve walks the supernodes in order and their
/// dense blocks are too small on a mesh for its own threads to help. A column's arithmetic is
/// the same whichever block it is in (the digests of benches/rig.rs and the §5 files agree bit
/// for bit).
fn solve_in_blocks(llt: &LltRef<'_, usize, f64>, rhs: &mut [f64], n: usize, bone_count: usize) {
    let blocks = rayon::current_num_threads().clamp(1, bone_count);
    let block_columns = bone_count.div_ceil(blocks);
    let symbolic = llt.symbolic();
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
}

/// W in the solution's place (at a million vertices a second V×B array is 240 MB): when
/// vertices are fixed, each column's unknowns spread out to their vertices and the fixed rows
/// get C, back to front, so that nothing is overwritten before it has moved (the destination
/// j·V + i is never before the source j·n + u).
fn spread_fixed_rows(
    weights: &mut Vec<f64>,
    input: &SolveInput,
    unknowns: &Unknowns,
    bone_count: usize,
) {
    if unknowns.every_vertex() {
        return;
    }
    let (n, vertex_count) = (unknowns.len(), unknowns.index.len());
    weights.resize(vertex_count * bone_count, 0.0);
    for j in (0..bone_count).rev() {
        let mut u = n;
        for i in (0..vertex_count).rev() {
            weights[j * vertex_count + i] = if unknowns.index[i] != u32::MAX {
                u -= 1;
                weights[j * n + u]
            } else {
                let bones = input.bones(i);
                if bones.contains(&(j as u32)) {
                    1.0 / bones.len() as f64
                } else {
                    0.0
                }
            };
        }
    }
}
