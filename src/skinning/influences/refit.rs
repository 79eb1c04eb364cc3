//! The vertices that decide the largest difference, refitted for it.
//!
//! The least-squares fit spreads a vertex's error over the frames; what a user sees, and what
//! `--gltf` reports, is its worst frame. So the vertices whose largest distance is within
//! [`REFIT_SHARE`] of the largest of all keep their joints and have their weights refitted
//! towards the smallest largest distance by Lawson's iteratively reweighted least squares: the
//! same regularised problem with each frame's squared distance weighted, the weights
//! multiplied by each frame's distance after every solve (frames that stay far gain weight,
//! near ones lose it), and the solve with the smallest largest distance kept. Few vertices
//! qualify, and each is its own problem over its N joints: they run in parallel.

use glam::DVec3;

use super::moments::JointMotion;
use super::rows::Rows;
use super::search::Problem;
use super::MAX_INFLUENCES;

/// Vertices whose largest distance is at least this share of the largest are refitted.
pub(super) const REFIT_SHARE: f64 = 0.6;

/// The most dot products a frame has: `y_p · target` and `y_p · y_q` (q ≥ p) for 8 joints.
const PRODUCTS: usize = MAX_INFLUENCES + MAX_INFLUENCES * (MAX_INFLUENCES + 1) / 2;

/// Lawson's reweighting steps a vertex.
const STEPS: usize = 16;

/// What a refit reads.
pub(super) struct Refit<'a> {
    pub(super) rows: &'a Rows,
    pub(super) motion: &'a JointMotion,
    pub(super) positions: &'a [DVec3],
    /// λ of the reduction.
    pub(super) lambda: f64,
}

impl Refit<'_> {
    /// Vertex `i`, playing `played` (joint, weight > 0, summing to 1) with the largest
    /// distance `current`: new weights on the same joints whose largest distance over the
    /// frames is smaller, heaviest first, or `None` when none is found.
    pub(super) fn vertex(
        &self,
        i: usize,
        played: &[(u32, f64)],
        current: f64,
    ) -> Option<Vec<(u32, f64)>> {
        let full = self.rows.row(i);
        let m = played.len();
        if full.is_empty() || m < 2 {
            return None;
        }
        let frames = self.motion.frame_count();
        let v = self.motion.centred(self.positions[i]);
        // Each frame: where the played joints carry the vertex, and where the full row does
        // (about the centre; the sum constraint cancels the centre's own path).
        let mut carried = vec![DVec3::ZERO; frames * m];
        let mut target = vec![DVec3::ZERO; frames];
        for t in 0..frames {
            for (p, &(joint, _)) in played.iter().enumerate() {
                carried[t * m + p] = self.motion.centred_carry(t, joint, v);
            }
            target[t] = full
                .iter()
                .map(|&(joint, w)| self.motion.centred_carry(t, joint, v) * w)
                .sum();
        }
        let prior: Vec<f64> = played
            .iter()
            .map(|&(joint, _)| full.iter().find(|e| e.0 == joint).map_or(0.0, |e| e.1))
            .collect();
        // Each frame's dot products, which every solve weights anew.
        let products: Vec<f64> = (0..frames)
            .flat_map(|t| {
                let (y, target) = (&carried[t * m..(t + 1) * m], target[t]);
                (0..m).flat_map(move |p| {
                    std::iter::once(y[p].dot(target)).chain((p..m).map(move |q| y[p].dot(y[q])))
                })
            })
            .collect();
        let fit = Fit {
            m,
            carried: &carried,
            products: &products,
            target: &target,
            prior: &prior,
            lambda: self.lambda,
        };
        let mut a = [0.0; MAX_INFLUENCES];
        for (x, &(_, w)) in a.iter_mut().zip(played) {
            *x = w;
        }
        let mut best = (fit.largest(&a, &mut Vec::new()), a);
        let mut omega = vec![1.0; frames];
        let mut distances = Vec::with_capacity(frames);
        for _ in 0..STEPS {
            a = fit.solve(&omega, &a);
            let largest = fit.largest(&a, &mut distances);
            if largest < best.0 {
                best = (largest, a);
            }
            // Lawson's step: each frame's weight times its distance, renormalised.
            let total: f64 = omega.iter().zip(&distances).map(|(o, d)| o * d).sum();
            if total <= 0.0 {
                break;
            }
            for (o, d) in omega.iter_mut().zip(&distances) {
                *o *= d * frames as f64 / total;
            }
        }
        if best.0 >= current {
            return None;
        }
        let mut chosen: Vec<(u32, f64)> = played
            .iter()
            .zip(&best.1)
            .filter(|&(_, &w)| w > 0.0)
            .map(|(&(joint, _), &w)| (joint, w))
            .collect();
        chosen.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        Some(chosen)
    }
}

/// One vertex's weighted problem over its played joints.
struct Fit<'a> {
    m: usize,
    /// `carried[t * m + p]`: joint p's position of the vertex at frame t.
    carried: &'a [DVec3],
    /// Each frame's `y_p · target` then `y_p · y_q` (q ≥ p) for p = 0, 1, …, one frame after
    /// the other (`y_p` = `carried[t * m + p]`).
    products: &'a [f64],
    /// The full row's position at each frame.
    target: &'a [DVec3],
    /// The full row's weights of the played joints (the regularisation's aim).
    prior: &'a [f64],
    lambda: f64,
}

impl Fit<'_> {
    /// Minimises `Σ_t ω_t |Σ_p a_p y_p(t) − target(t)|² + λ |a − prior|²` with `Σ a = 1`,
    /// `a ≥ 0`, from the feasible `start`.
    fn solve(&self, omega: &[f64], start: &[f64; MAX_INFLUENCES]) -> [f64; MAX_INFLUENCES] {
        let m = self.m;
        let mut hessian = [0.0; MAX_INFLUENCES * MAX_INFLUENCES];
        let mut linear = [0.0; MAX_INFLUENCES];
        // Each product's weighted sum over the frames, in one flat (vectorised) loop.
        let stride = m + m * (m + 1) / 2;
        let mut sums = [0.0; PRODUCTS];
        let sums = &mut sums[..stride];
        for (products, &o) in self.products.chunks_exact(stride).zip(omega) {
            for (sum, &product) in sums.iter_mut().zip(products) {
                *sum += o * product;
            }
        }
        let mut sums = sums.iter();
        for p in 0..m {
            linear[p] = *sums.next().expect("y_p · target");
            for q in p..m {
                hessian[p * m + q] = *sums.next().expect("y_p · y_q");
            }
        }
        for p in 0..m {
            hessian[p * m + p] += self.lambda;
            linear[p] += self.lambda * self.prior[p];
            for q in 0..p {
                hessian[p * m + q] = hessian[q * m + p];
            }
        }
        let problem = Problem {
            n: m,
            hessian: &hessian[..m * m],
            linear: &linear[..m],
        };
        let idx: Vec<usize> = (0..m).collect();
        problem.nonnegative(&idx, start).1
    }

    /// The largest distance over the frames with the weights `a`; each frame's into
    /// `distances`.
    fn largest(&self, a: &[f64; MAX_INFLUENCES], distances: &mut Vec<f64>) -> f64 {
        let m = self.m;
        distances.clear();
        distances.extend(self.target.iter().enumerate().map(|(t, &target)| {
            let y = &self.carried[t * m..(t + 1) * m];
            let moved: DVec3 = y.iter().zip(a).map(|(&y, &w)| y * w).sum();
            moved.distance(target)
        }));
        distances.iter().copied().fold(0.0, f64::max)
    }
}
