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
use super::rows::row_of;
use super::Joints;
use crate::rig::Rig;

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
    pub(super) rig: &'a Rig,
    pub(super) joints: &'a Joints,
    pub(super) motion: &'a JointMotion,
    pub(super) positions: &'a [DVec3],
    pub(super) per_vertex: usize,
    pub(super) slot_joints: &'a [u32],
    pub(super) slot_weights: &'a [f32],
}

impl Played<'_> {
    /// Vertex i's largest distance over the frames, and its frame.
    fn largest_of(&self, i: usize) -> (f64, Option<usize>) {
        let full = row_of(self.rig, self.joints, i);
        let slots = i * self.per_vertex..(i + 1) * self.per_vertex;
        let stored: Vec<(u32, f64)> = self.slot_joints[slots.clone()]
            .iter()
            .zip(&self.slot_weights[slots])
            .filter(|&(_, &w)| w > 0.0)
            .map(|(&j, &w)| (j, f64::from(w)))
            .collect();
        // The stored weights renormalised as the skinning does, less the full ones.
        let total: f64 = stored.iter().map(|&(_, w)| w).sum();
        let mut d: Vec<(u32, f64)> = full.iter().map(|&(j, w)| (j, -w)).collect();
        for &(joint, w) in &stored {
            match d.iter_mut().find(|(j, _)| *j == joint) {
                Some(entry) => entry.1 += w / total,
                None => d.push((joint, w / total)),
            }
        }
        let v = self.positions[i];
        // A full row without weights leaves the vertex at rest (the skinning's rule).
        let rest_weight = if full.is_empty() { -1.0 } else { 0.0 };
        let mut largest = (0.0, None);
        for t in 0..self.motion.frame_count() {
            let moved: DVec3 = d.iter().map(|&(j, x)| self.motion.carry(t, j, v) * x).sum();
            let distance = (moved + v * rest_weight).length();
            if distance > largest.0 || largest.1.is_none() {
                largest = (distance, Some(t));
            }
        }
        largest
    }
}

/// The exact largest difference, given each vertex's bound.
pub(super) fn largest(played: &Played, bounds: &[f64], height: f64) -> Difference {
    let mut best = Difference {
        distance: 0.0,
        height,
        vertex: 0,
        frame: None,
    };
    if played.motion.frame_count() == 0 {
        return best;
    }
    let mut order: Vec<u32> = (0..bounds.len() as u32)
        .filter(|&i| bounds[i as usize] > 0.0)
        .collect();
    let visit = |batch: &[u32], best: &mut Difference| {
        let found = batch
            .par_iter()
            .map(|&i| (played.largest_of(i as usize), i as usize))
            .max_by(|x, y| x.0 .0.total_cmp(&y.0 .0).then(y.1.cmp(&x.1)));
        if let Some(((distance, frame), vertex)) = found {
            if distance > best.distance || best.frame.is_none() {
                *best = Difference {
                    distance,
                    height,
                    vertex,
                    frame,
                };
            }
        }
    };
    // The largest bound first: its distance prunes most of the others at once.
    if let Some(&first) = order.iter().max_by(|&&x, &&y| {
        bounds[x as usize]
            .total_cmp(&bounds[y as usize])
            .then(y.cmp(&x))
    }) {
        visit(&[first], &mut best);
    }
    order.retain(|&i| bounds[i as usize] > best.distance * best.distance);
    order.par_sort_unstable_by(|&x, &y| {
        bounds[y as usize]
            .total_cmp(&bounds[x as usize])
            .then(x.cmp(&y))
    });
    for batch in order.chunks(BATCH) {
        if bounds[batch[0] as usize] <= best.distance * best.distance {
            break;
        }
        visit(batch, &mut best);
    }
    if best.frame.is_none() {
        best.frame = Some(0);
    }
    best
}
