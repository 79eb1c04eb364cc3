//! The largest difference over the motion between linear blend skinning with the reduced
//! weights (as f32 stores them) and with the full weights: `max_i max_t |Σ_j d_ij M_j(t) v_i|`,
//! `d_i` the difference of vertex i's two rows.
//!
//! Playing every vertex at every frame costs as much as skinning the whole motion. Instead each
//! vertex's `dᵀ G d = Σ_t |Δ_i(t)|²`, which its reduction has at hand, bounds its largest
//! squared distance from above: the vertices are played frame by frame from the largest bound
//! down, and the search stops at the first bound below the largest distance found. The
//! bound carries a margin for the rounding of G (F + 16 roundings of each of its terms), so
//! the answer is the exact maximum of the f64 skinning, not an estimate.

use glam::DVec3;
use rayon::prelude::*;

use super::moments::JointMotion;
use super::rows::Rows;

/// Vertices played at once while the bounds are above the largest distance found.
const BATCH: usize = 64;

/// Where the reduced weights differ most from the full ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Difference {
    /// The distance between the two skinned positions, in the mesh's units.
    pub distance: f64,
    /// The figure's height (the largest extent of its rest-pose box).
    pub height: f64,
    /// The vertex (0-based; OBJ vertex `vertex + 1`).
    pub vertex: usize,
    /// The motion frame (0-based); `None` when the motion has no frame.
    pub frame: Option<usize>,
}

impl Difference {
    /// [`Difference::distance`] as a fraction of the height.
    pub fn of_height(&self) -> f64 {
        if self.height > 0.0 {
            self.distance / self.height
        } else {
            self.distance
        }
    }
}

/// The bound of the module docs for one vertex: `dᵀ G d` with its rounding margin, `d` the
/// played weights less the full row (both as (joint, weight)).
pub(super) fn bound(row: &[(u32, f64)], played: &[(u32, f64)], gram: &[f64], frames: usize) -> f64 {
    let n = row.len();
    let mut d: Vec<f64> = row.iter().map(|&(_, w)| -w).collect();
    for &(joint, w) in played {
        match row.iter().position(|&(j, _)| j == joint) {
            Some(p) => d[p] += w,
            // A joint outside the row cannot be bounded by its G: play the vertex.
            None => return f64::INFINITY,
        }
    }
    let mut total = 0.0;
    let mut largest_diagonal: f64 = 0.0;
    for p in 0..n {
        let gd: f64 = (0..n).map(|q| gram[p * n + q] * d[q]).sum();
        total += d[p] * gd;
        largest_diagonal = largest_diagonal.max(gram[p * n + p]);
    }
    let spread: f64 = d.iter().map(|x| x.abs()).sum();
    let margin = (frames as f64 + 16.0 + n as f64) * f64::EPSILON * spread * spread;
    total.max(0.0) + margin * largest_diagonal
}

/// What the played weights are.
pub(super) struct Played<'a> {
    pub(super) rows: &'a Rows,
    pub(super) motion: &'a JointMotion,
    pub(super) positions: &'a [DVec3],
    pub(super) per_vertex: usize,
    pub(super) slot_joints: &'a [u32],
    pub(super) slot_weights: &'a [f32],
}

impl Played<'_> {
    /// Vertex i's weights as the skinning plays them: the stored f32 weights (those > 0)
    /// renormalised in f64.
    pub(super) fn played_row(&self, i: usize) -> Vec<(u32, f64)> {
        let slots = i * self.per_vertex..(i + 1) * self.per_vertex;
        let mut stored: Vec<(u32, f64)> = self.slot_joints[slots.clone()]
            .iter()
            .zip(&self.slot_weights[slots])
            .filter(|&(_, &w)| w > 0.0)
            .map(|(&j, &w)| (j, f64::from(w)))
            .collect();
        let total: f64 = stored.iter().map(|&(_, w)| w).sum();
        for entry in &mut stored {
            entry.1 /= total;
        }
        stored
    }

    /// Vertex i's largest distance over the frames, and its frame.
    fn largest_of(&self, i: usize) -> (f64, Option<usize>) {
        let full = self.rows.row(i);
        // The stored weights renormalised as the skinning does, less the full ones.
        let mut d: Vec<(u32, f64)> = full.iter().map(|&(j, w)| (j, -w)).collect();
        for (joint, w) in self.played_row(i) {
            match d.iter_mut().find(|(j, _)| *j == joint) {
                Some(entry) => entry.1 += w,
                None => d.push((joint, w)),
            }
        }
        let v = self.positions[i];
        // A full row without weights leaves the vertex at rest (the skinning's rule).
        let rest_weight = if full.is_empty() { -1.0 } else { 0.0 };
        largest_over_frames(self.motion, &d, v, rest_weight)
    }
}

/// The largest of `|Σ_j d_j M_j(t) v + rest_weight · v|` over the frames t, and its first
/// frame; on x86_64 processors with AVX2 the same operations in wider registers (the blend of
/// the 12 numbers of each matrix is most of the work, and no operation is fused, so the
/// answer is the same to the bit).
fn largest_over_frames(
    motion: &JointMotion,
    d: &[(u32, f64)],
    v: DVec3,
    rest_weight: f64,
) -> (f64, Option<usize>) {
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, the only precondition of the function.
        return unsafe { largest_over_frames_avx2(motion, d, v, rest_weight) };
    }
    largest_over_frames_portable(motion, d, v, rest_weight)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn largest_over_frames_avx2(
    motion: &JointMotion,
    d: &[(u32, f64)],
    v: DVec3,
    rest_weight: f64,
) -> (f64, Option<usize>) {
    largest_over_frames_portable(motion, d, v, rest_weight)
}

#[inline(always)]
fn largest_over_frames_portable(
    motion: &JointMotion,
    d: &[(u32, f64)],
    v: DVec3,
    rest_weight: f64,
) -> (f64, Option<usize>) {
    let mut largest = (0.0, None);
    // The square of the largest: a frame whose square is not above it cannot be farther (the
    // square root is monotonic), so only the others pay for the root.
    let mut largest_square = f64::NEG_INFINITY;
    for t in 0..motion.frame_count() {
        let moved = motion.carry_blend(t, d, v) + v * rest_weight;
        let square = moved.dot(moved);
        if square > largest_square || largest.1.is_none() {
            let distance = square.sqrt();
            if distance > largest.0 || largest.1.is_none() {
                largest = (distance, Some(t));
                largest_square = square;
            }
        }
    }
    largest
}

/// The search of the module docs, kept so that it can go on after some vertices change:
/// vertices are played from the largest bound down until the next bound is under the largest
/// distance found; [`Sweep::replay`] plays changed vertices again and goes on as far as the
/// new largest needs.
pub(super) struct Sweep {
    /// Vertices to play, the largest bound first; `order[next..]` not played yet.
    order: Vec<u32>,
    next: usize,
    /// The vertices left out of `order` (bound at most `held_below`), unsorted.
    held: Vec<u32>,
    held_below: f64,
    /// Each vertex's largest distance and frame once played.
    maxima: Vec<Option<(f64, usize)>>,
    best: Difference,
    has_frames: bool,
}

impl Sweep {
    /// Plays the vertices that can decide the largest difference.
    pub(super) fn new(played: &Played, bounds: &[f64], height: f64) -> Sweep {
        let mut sweep = Sweep {
            order: Vec::new(),
            next: 0,
            held: Vec::new(),
            held_below: 0.0,
            maxima: vec![None; bounds.len()],
            best: Difference {
                distance: 0.0,
                height,
                vertex: 0,
                frame: None,
            },
            has_frames: played.motion.frame_count() > 0,
        };
        if !sweep.has_frames {
            return sweep;
        }
        // The largest bound first: its distance leaves most of the others out at once.
        let first = (0..bounds.len() as u32)
            .filter(|&i| bounds[i as usize] > 0.0)
            .max_by(|&x, &y| {
                bounds[x as usize]
                    .total_cmp(&bounds[y as usize])
                    .then(y.cmp(&x))
            });
        if let Some(first) = first {
            sweep.play(played, &[first]);
        }
        let below = sweep.best.distance * sweep.best.distance;
        let (order, held): (Vec<u32>, Vec<u32>) = (0..bounds.len() as u32)
            .into_par_iter()
            .filter(|&i| bounds[i as usize] > 0.0 && sweep.maxima[i as usize].is_none())
            .partition(|&i| bounds[i as usize] > below);
        (sweep.order, sweep.held, sweep.held_below) = (order, held, below);
        sort_by_bound(&mut sweep.order, bounds);
        sweep.run(played, bounds);
        sweep
    }

    /// The largest difference: at a frame of the motion (the first when no vertex moves
    /// apart), or at rest for a motion without frames.
    pub(super) fn largest(&self) -> Difference {
        let mut best = self.best;
        if best.frame.is_none() && self.has_frames {
            best.frame = Some(0);
        }
        best
    }

    /// The played vertices whose largest distance is over `floor`, with it.
    pub(super) fn above(&self, floor: f64) -> Vec<(usize, f64)> {
        self.maxima
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.filter(|&(d, _)| d > floor).map(|(d, _)| (i, d)))
            .collect()
    }

    /// After `changed` got new weights (and `bounds` new values): plays them again, finds the
    /// largest among everything played, and goes on playing as far as that needs.
    pub(super) fn replay(&mut self, played: &Played, bounds: &[f64], changed: &[u32]) {
        self.play(played, changed);
        self.best.distance = 0.0;
        self.best.frame = None;
        for (i, m) in self.maxima.iter().enumerate() {
            if let Some((distance, frame)) = *m {
                if distance > self.best.distance || self.best.frame.is_none() {
                    (self.best.distance, self.best.vertex) = (distance, i);
                    self.best.frame = Some(frame);
                }
            }
        }
        // A changed vertex's new bound may be under the distances it had: those not played
        // again are played in order with the others.
        self.run(played, bounds);
    }

    /// Plays `vertices` (in parallel) and records their largest distances.
    fn play(&mut self, played: &Played, vertices: &[u32]) {
        let found: Vec<(u32, (f64, Option<usize>))> = vertices
            .par_iter()
            .map(|&i| (i, played.largest_of(i as usize)))
            .collect();
        for (i, (distance, frame)) in found {
            self.maxima[i as usize] = Some((distance, frame.unwrap_or(0)));
            if distance > self.best.distance || self.best.frame.is_none() {
                self.best.distance = distance;
                self.best.vertex = i as usize;
                self.best.frame = frame;
            }
        }
    }

    /// Plays the vertices in bound order while a bound is over the largest distance squared,
    /// bringing back the held ones when the largest falls under what they were held for.
    fn run(&mut self, played: &Played, bounds: &[f64]) {
        loop {
            let below = self.best.distance * self.best.distance;
            while self.next < self.order.len() && bounds[self.order[self.next] as usize] > below {
                let end = (self.next + BATCH).min(self.order.len());
                let batch: Vec<u32> = self.order[self.next..end]
                    .iter()
                    .copied()
                    .filter(|&i| self.maxima[i as usize].is_none())
                    .collect();
                self.play(played, &batch);
                self.next = end;
            }
            if below >= self.held_below || self.held.is_empty() {
                return;
            }
            // The largest fell under what the held vertices were held for.
            let (back, held): (Vec<u32>, Vec<u32>) = self
                .held
                .par_iter()
                .partition(|&&i| bounds[i as usize] > below);
            (self.held, self.held_below) = (held, below);
            let mut rest: Vec<u32> = self.order[self.next..].to_vec();
            rest.extend(back);
            sort_by_bound(&mut rest, bounds);
            (self.order, self.next) = (rest, 0);
        }
    }
}

/// Sorts vertices by their bounds, the largest first (ties by vertex).
fn sort_by_bound(vertices: &mut [u32], bounds: &[f64]) {
    vertices.par_sort_unstable_by(|&x, &y| {
        bounds[y as usize]
            .total_cmp(&bounds[x as usize])
            .then(x.cmp(&y))
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figure;
    use crate::model::skeleton::Skeleton;
    use crate::skinning::influences::Joints;

    /// The frame loop the processor runs (AVX2 where it has it) against the portable one, on
    /// the default figure's motion: the same largest distance and frame, to the bit.
    #[test]
    fn the_frame_loop_in_avx2_registers_gives_the_portable_answer_to_the_bit() {
        let (mesh, bvh) = figure::generate();
        let skeleton = Skeleton::new(&bvh);
        let joints = Joints::new(&skeleton);
        let motion = JointMotion::new(&skeleton, &bvh, &joints, &mesh.positions);
        let mut seed = 11u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (k, &v) in mesh.positions.iter().enumerate().step_by(53) {
            // A difference of two rows over a few joints (summing to 0), or a played row
            // against the rest position (summing to 1, rest weight −1).
            let at_rest = k % 2 == 1;
            let mut d: Vec<(u32, f64)> = (0..1 + k % 7)
                .map(|_| ((next() * joints.count() as f64) as u32, next() - 0.5))
                .collect();
            let total: f64 = d.iter().map(|&(_, x)| x).sum();
            d.push((0, if at_rest { 1.0 } else { 0.0 } - total));
            let rest_weight = if at_rest { -1.0 } else { 0.0 };
            let portable = largest_over_frames_portable(&motion, &d, v, rest_weight);
            let run = largest_over_frames(&motion, &d, v, rest_weight);
            assert_eq!(
                (run.0.to_bits(), run.1),
                (portable.0.to_bits(), portable.1),
                "vertex {k}: the same largest distance and frame"
            );
            assert!(run.1.is_some() && run.0 > 0.0, "vertex {k}: a frame found");
        }
    }
}
