//! Fewer joints a vertex (spec §12): for the glTF export, whose readers play at most 4 joints a
//! vertex in one set (`JOINTS_0`/`WEIGHTS_0`; 8 in two sets for the engines that read both),
//! and for `--influences N`, which plays the reduced weights in the program itself.
//!
//! A joint is a node at the parent end of a bone. Bone b (p → c) moves rigidly with p (spec §3:
//! `M_b = G_p(t) · G_p(rest)⁻¹`), so the bones that share a parent move as one: the program's
//! linear blend skinning is the same with each vertex's weights summed per joint. The rows
//! summed are the ones the skinning itself plays (the smallest bone weights dropped while they
//! total at most [`WEIGHT_PRUNE_TOTAL`](super::WEIGHT_PRUNE_TOTAL), then renormalised), so
//! "the full weights" here are exactly what `--pose-out` without `--influences` skins with.
//!
//! For a vertex with more than N joints, the N joints and weights `a` (≥ 0, summing to 1) are
//! chosen to minimise, over every frame t of the motion,
//!
//! ```text
//!     Σ_t |Σ_j (a_j − w_j) M_j(t) v|²  +  λ Σ_j (a_j − w_j)²,      λ = μ · F · H²
//! ```
//!
//! (w: the vertex's full joint weights, v its rest position, F the number of frames, H the
//! figure's height): linear blend skinning with `a` reproduces the full weights' over the
//! whole motion in the least-squares sense, and the second term keeps `a` near `w`, so that
//! the weights still mean what the rig meant under motions other than this one. The first
//! term is a quadratic form `dᵀ G d` in `d = a − w` whose Gram matrix
//! `G_jk = Σ_t (M_j(t) v)·(M_k(t) v)` is, for the homogeneous `h = (v, 1)`,
//! `hᵀ (Σ_t M_jᵀ M_k) h`: the 4×4 sums over the frames are made once per pair of joints
//! ([`moments`]), and each vertex's G then costs 10 multiply-adds a pair of its joints,
//! whatever the number of frames. The search ([`search`]) starts from the N heaviest joints
//! and swaps one chosen joint for one of the [`Reduction::candidates`] heaviest as long as a
//! swap lowers the objective; a subset is bounded below by its optimum with the sum constraint
//! alone, and solved with `a ≥ 0` as well only when that bound beats the best found.
//! Everything is per vertex and runs on all cores.
//!
//! The weights are then rounded to f32 as the file stores them (the heaviest is 1 minus the
//! others, so each vertex sums to 1 in f32), and the largest difference over the motion
//! between linear blend skinning with those weights and with the full ones is found exactly
//! ([`difference`]): `dᵀ G d` bounds every frame's squared distance from above, so only the
//! vertices whose bound exceeds the largest distance met so far are played frame by frame.
//! The vertices near that largest are refitted for their worst frame ([`refit`]) and the
//! search goes on from there.

mod difference;
mod moments;
mod refit;
mod rows;
mod search;

use glam::DVec3;
use rayon::prelude::*;

use super::pruned_len;
use crate::model::motion::Bvh;
use crate::model::skeleton::Skeleton;
use crate::rig::Rig;

pub use difference::Difference;

/// The most joints a vertex `--influences` takes: two sets of 4.
pub const MAX_INFLUENCES: usize = 8;

/// The most candidates a vertex can have (subsets are bit masks of them).
pub const MAX_CANDIDATES: usize = 16;

/// How the reduction is made; [`Reduction::new`] gives the settings of spec §12.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reduction {
    /// N: joints a vertex, 1 to [`MAX_INFLUENCES`].
    pub per_vertex: usize,
    /// μ of `λ = μ · F · H²`: how strongly the weights are kept near the full ones.
    pub regularisation: f64,
    /// The most candidates a vertex chooses among: its heaviest joints, up to 16.
    pub candidates: usize,
    /// A vertex whose heaviest N joints already reproduce the full weights to this root mean
    /// square over the frames (a fraction of the height) keeps them without a search.
    pub good_enough: f64,
}

impl Reduction {
    /// N joints a vertex with the settings of spec §12 (docs/gltf.md has the measurements
    /// they come from).
    pub fn new(per_vertex: usize) -> Reduction {
        assert!(
            (1..=MAX_INFLUENCES).contains(&per_vertex),
            "1 to {MAX_INFLUENCES} joints a vertex"
        );
        Reduction {
            per_vertex,
            regularisation: 1e-6,
            candidates: 12,
            good_enough: 1e-5,
        }
    }
}

/// The skin's joints: the nodes at the parent end of a bone, in node order (the order of the
/// glTF skin's `joints`), and the joint of every bone.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Joints {
    /// The node of each joint.
    pub nodes: Vec<usize>,
    /// The joint of each bone (its parent's).
    pub of_bone: Vec<u32>,
    /// The first bone of each joint: its transform is the joint's.
    pub first_bone: Vec<usize>,
}

impl Joints {
    pub fn new(skeleton: &Skeleton) -> Joints {
        let node_count = skeleton
            .bones
            .iter()
            .map(|b| b.parent.max(b.child) + 1)
            .max()
            .unwrap_or(0);
        let mut first_bone = vec![usize::MAX; node_count];
        for (b, bone) in skeleton.bones.iter().enumerate() {
            first_bone[bone.parent] = first_bone[bone.parent].min(b);
        }
        let nodes: Vec<usize> = (0..node_count)
            .filter(|&n| first_bone[n] != usize::MAX)
            .collect();
        let mut joint_of_node = vec![0u32; node_count];
        for (joint, &node) in nodes.iter().enumerate() {
            joint_of_node[node] = joint as u32;
        }
        Joints {
            of_bone: skeleton
                .bones
                .iter()
                .map(|b| joint_of_node[b.parent])
                .collect(),
            first_bone: nodes.iter().map(|&n| first_bone[n]).collect(),
            nodes,
        }
    }

    pub fn count(&self) -> usize {
        self.nodes.len()
    }
}

/// The reduced weights: `per_vertex` slots a vertex, heaviest first, each vertex's f32
/// weights summing to 1 as f32 stores them (the heaviest is 1 minus the others); unused
/// slots are joint 0 with weight 0.
#[derive(Clone, Debug)]
pub struct Reduced {
    pub per_vertex: usize,
    pub joints: Joints,
    /// `per_vertex` joint indices (into [`Joints::nodes`]) a vertex.
    pub slot_joints: Vec<u32>,
    pub slot_weights: Vec<f32>,
    /// The largest difference over the motion from the full weights' linear blend skinning.
    pub difference: Difference,
}

impl Reduced {
    /// Vertex `i`'s used slots as (joint, weight).
    pub fn row(&self, i: usize) -> impl Iterator<Item = (u32, f32)> + '_ {
        let range = i * self.per_vertex..(i + 1) * self.per_vertex;
        self.slot_joints[range.clone()]
            .iter()
            .zip(&self.slot_weights[range])
            .filter(|&(_, &w)| w > 0.0)
            .map(|(&j, &w)| (j, w))
    }

    /// The most joints any vertex uses.
    pub fn most_used(&self) -> usize {
        (0..self.vertex_count())
            .into_par_iter()
            .map(|i| self.row(i).count())
            .max()
            .unwrap_or(0)
    }

    pub fn vertex_count(&self) -> usize {
        self.slot_weights.len() / self.per_vertex.max(1)
    }

    /// The reduced weights as a dense column-major W over the bones (`V × B`, as the rig's),
    /// for the skinning to play: a joint's weight is shared among its bones in proportion to
    /// their weights in `full` (the rig's W), so that the weight view still shows each bone's
    /// part (all of it on the joint's first bone where the rig gave its bones nothing). Bones
    /// of one joint move alike, so linear blend skinning with this W is the f32 weights'.
    pub fn bone_weights(&self, full: &[f64], bone_count: usize) -> Vec<f64> {
        let v = self.vertex_count();
        assert_eq!(full.len(), v * bone_count, "W must be V × B, column-major");
        let mut joint_total = vec![0.0f64; self.joints.count() * v];
        for (b, &joint) in self.joints.of_bone.iter().enumerate() {
            let column = &full[b * v..(b + 1) * v];
            let totals = &mut joint_total[joint as usize * v..(joint as usize + 1) * v];
            for (total, &w) in totals.iter_mut().zip(column) {
                *total += w.max(0.0);
            }
        }
        let mut weights = vec![0.0f64; v * bone_count];
        for i in 0..v {
            for (joint, w) in self.row(i) {
                let (joint, w) = (joint as usize, f64::from(w));
                let total = joint_total[joint * v + i];
                if total > 0.0 {
                    for (b, _) in self.bones_of(joint) {
                        weights[b * v + i] = w * full[b * v + i].max(0.0) / total;
                    }
                } else {
                    weights[self.joints.first_bone[joint] * v + i] = w;
                }
            }
        }
        weights
    }

    fn bones_of(&self, joint: usize) -> impl Iterator<Item = (usize, u32)> + '_ {
        self.joints
            .of_bone
            .iter()
            .copied()
            .enumerate()
            .filter(move |&(_, j)| j as usize == joint)
    }
}

/// The figure's height: the largest extent of its rest-pose box (the unit the differences are
/// reported in).
pub fn figure_height(positions: &[DVec3]) -> f64 {
    let (min, max) = positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(min, max), &p| (min.min(p), max.max(p)),
    );
    (max - min).max_element().max(0.0)
}

/// What every vertex's reduction reads: W's rows, the joints' motion and the pair sums.
struct Setting<'a> {
    rig: &'a Rig,
    joints: &'a Joints,
    rows: &'a rows::Rows,
    motion: &'a moments::JointMotion,
    moments: &'a moments::Moments,
    search: search::Search,
}

/// Reduces the rig's weights of `positions` (the rest pose the rig was made on) to
/// `reduction.per_vertex` joints a vertex, fitted over every frame of `bvh`.
pub fn reduce(
    rig: &Rig,
    skeleton: &Skeleton,
    bvh: &Bvh,
    positions: &[DVec3],
    reduction: Reduction,
) -> Reduced {
    assert_eq!(
        rig.vertex_count,
        positions.len(),
        "the rig of these vertices"
    );
    let n = reduction.per_vertex;
    assert!((1..=MAX_INFLUENCES).contains(&n), "1 to 8 joints a vertex");
    let joints = Joints::new(skeleton);
    let height = figure_height(positions);
    let motion = moments::JointMotion::new(skeleton, bvh, &joints, positions);
    // The pair sums are one product on this thread: the rows are made beside it, on the
    // pool's threads.
    let (moments, rows) = std::thread::scope(|scope| {
        let rows = scope.spawn(|| rows::Rows::new(rig, &joints));
        let moments = moments::Moments::new(&motion);
        (moments, rows.join().expect("the rows of W"))
    });
    let frames = motion.frame_count() as f64;
    let setting = Setting {
        rig,
        joints: &joints,
        rows: &rows,
        motion: &motion,
        moments: &moments,
        search: search::Search {
            per_vertex: n,
            lambda: reduction.regularisation * frames.max(1.0) * height * height,
            candidates: reduction.candidates,
            good_enough_total: frames * (reduction.good_enough * height).powi(2),
        },
    };
    let v = positions.len();
    let mut slot_joints = vec![0u32; v * n];
    let mut slot_weights = vec![0f32; v * n];
    let mut bounds = vec![0f64; v];
    // Vertices a task: few enough that both cores stay busy to the end.
    let chunk = 256;
    slot_joints
        .par_chunks_mut(chunk * n)
        .zip(slot_weights.par_chunks_mut(chunk * n))
        .zip(bounds.par_chunks_mut(chunk))
        .enumerate()
        .for_each(|(c, ((out_joints, out_weights), out_bounds))| {
            let first = c * chunk;
            let mut scratch = search::Scratch::default();
            for (k, bound) in out_bounds.iter_mut().enumerate() {
                let slots = k * n..(k + 1) * n;
                *bound = reduce_vertex(
                    &setting,
                    first + k,
                    positions[first + k],
                    rows.row(first + k),
                    &mut scratch,
                    (&mut out_joints[slots.clone()], &mut out_weights[slots]),
                );
            }
        });
    let mut reduced = Reduced {
        per_vertex: n,
        joints: joints.clone(),
        slot_joints,
        slot_weights,
        difference: Difference {
            distance: 0.0,
            height,
            vertex: 0,
            frame: None,
        },
    };
    reduced.difference = refit_worst(&setting, positions, &mut reduced, &mut bounds);
    reduced
}

fn played<'a>(
    setting: &Setting<'a>,
    positions: &'a [DVec3],
    reduced: &'a Reduced,
) -> difference::Played<'a> {
    difference::Played {
        rows: setting.rows,
        motion: setting.motion,
        positions,
        per_vertex: reduced.per_vertex,
        slot_joints: &reduced.slot_joints,
        slot_weights: &reduced.slot_weights,
    }
}

/// The reduction's largest difference, after refitting (see `refit`) the vertices within
/// [`refit::REFIT_SHARE`] of it, again while the largest is then a vertex not refitted yet (at
/// most [`REFIT_ROUNDS`] times).
fn refit_worst(
    setting: &Setting,
    positions: &[DVec3],
    reduced: &mut Reduced,
    bounds: &mut [f64],
) -> Difference {
    let n = reduced.per_vertex;
    let height = reduced.difference.height;
    let refit = refit::Refit {
        rows: setting.rows,
        motion: setting.motion,
        positions,
        lambda: setting.search.lambda,
    };
    let mut sweep = difference::Sweep::new(&played(setting, positions, reduced), bounds, height);
    let mut refitted = vec![false; bounds.len()];
    for _ in 0..REFIT_ROUNDS {
        let view = played(setting, positions, reduced);
        let floor = refit::REFIT_SHARE * sweep.largest().distance;
        let chosen: Vec<(usize, Vec<(u32, f64)>)> = sweep
            .above(floor)
            .par_iter()
            .filter(|&&(i, _)| !refitted[i])
            .filter_map(|&(i, distance)| Some((i, refit.vertex(i, &view.played_row(i), distance)?)))
            .collect();
        let mut scratch = search::Scratch::default();
        for (i, weights) in &chosen {
            let slots = i * n..(i + 1) * n;
            reduced.slot_joints[slots.clone()].fill(0);
            reduced.slot_weights[slots.clone()].fill(0.0);
            let played = round_to_f32(
                weights,
                &mut reduced.slot_joints[slots.clone()],
                &mut reduced.slot_weights[slots],
            );
            bounds[*i] = vertex_bound(setting, positions[*i], *i, &played, &mut scratch);
            refitted[*i] = true;
        }
        let changed: Vec<u32> = chosen.iter().map(|&(i, _)| i as u32).collect();
        sweep.replay(&played(setting, positions, reduced), bounds, &changed);
        if changed.is_empty() || refitted[sweep.largest().vertex] {
            break;
        }
    }
    sweep.largest()
}

/// Refit rounds at most (see [`refit_worst`]).
const REFIT_ROUNDS: usize = 4;

/// The bound of [`difference`] for vertex `i` playing `played`.
fn vertex_bound(
    setting: &Setting,
    position: DVec3,
    i: usize,
    played: &[(u32, f64)],
    scratch: &mut search::Scratch,
) -> f64 {
    let row = setting.rows.row(i);
    scratch.joints.clear();
    scratch.joints.extend(row.iter().map(|&(j, _)| j));
    scratch.gram.resize(row.len() * row.len(), 0.0);
    setting.moments.gram(
        setting.motion,
        setting.motion.centred(position),
        &scratch.joints,
        &mut scratch.gram,
    );
    difference::bound(row, played, &scratch.gram, setting.motion.frame_count())
}

/// One vertex: writes its slots and returns the bound of [`difference`] (its reduced
/// weights' squared distance from the full ones' summed over the frames, rounding included).
fn reduce_vertex(
    setting: &Setting,
    vertex: usize,
    position: DVec3,
    row: &[(u32, f64)],
    scratch: &mut search::Scratch,
    (slot_joints, slot_weights): (&mut [u32], &mut [f32]),
) -> f64 {
    slot_joints.fill(0);
    slot_weights.fill(0.0);
    if row.is_empty() {
        // No weight to play (a hand-made W; the rig's rows sum to 1): the joint of its closest
        // bone carries it, as the fallback of spec §4 would. The skinning leaves such a vertex
        // at rest, so its difference is measured frame by frame.
        let closest = setting.rig.closest.row(vertex).first();
        slot_joints[0] = closest.map_or(0, |&b| setting.joints.of_bone[b as usize]);
        slot_weights[0] = 1.0;
        return f64::INFINITY;
    }
    let n = row.len();
    scratch.gram.resize(n * n, 0.0);
    scratch.joints.clear();
    scratch.joints.extend(row.iter().map(|&(j, _)| j));
    setting.moments.gram(
        setting.motion,
        setting.motion.centred(position),
        &scratch.joints,
        &mut scratch.gram,
    );
    let chosen = search::choose(&setting.search, row, scratch);
    let chosen = match chosen.as_slice() {
        // Not reached (a sum of 1 has a positive weight); the heaviest joint keeps it all.
        [] => &[(row[0].0, 1.0)][..],
        chosen => chosen,
    };
    let played = round_to_f32(chosen, slot_joints, slot_weights);
    difference::bound(
        row,
        &played[..],
        &scratch.gram,
        setting.motion.frame_count(),
    )
}

/// Writes `chosen` (joint, weight > 0, heaviest first) into the slots in f32: the smallest
/// dropped while together they stay within [`WEIGHT_PRUNE_TOTAL`](super::WEIGHT_PRUNE_TOTAL)
/// (as the skinning would drop them when it plays these weights), the others renormalised,
/// each rounded, the heaviest 1 minus the others' f32 values (so that the vertex sums to 1 as
/// stored). Returns the weights as the skinning plays them: the f32 values renormalised in
/// f64.
fn round_to_f32(
    chosen: &[(u32, f64)],
    slot_joints: &mut [u32],
    slot_weights: &mut [f32],
) -> Vec<(u32, f64)> {
    let kept = pruned_len(chosen, 1);
    let total: f64 = chosen[..kept].iter().map(|&(_, w)| w).sum();
    let mut others = 0.0;
    for (slot, &(joint, w)) in chosen[..kept].iter().enumerate().skip(1) {
        let w = (w / total) as f32;
        slot_joints[slot] = joint;
        slot_weights[slot] = w;
        others += f64::from(w);
    }
    slot_joints[0] = chosen[0].0;
    slot_weights[0] = (1.0 - others) as f32;
    let stored: f64 = slot_weights[..kept].iter().map(|&w| f64::from(w)).sum();
    (0..kept)
        .map(|slot| (slot_joints[slot], f64::from(slot_weights[slot]) / stored))
        .collect()
}
