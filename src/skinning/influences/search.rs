//! One vertex's choice of joints and weights (see the module docs of `influences`).
//!
//! With H = G + λI and c = H w over the vertex's joints, the objective is
//! `f(a) = (a − w)ᵀ H (a − w) = aᵀ H a − 2 cᵀ a + wᵀ c`. On a subset S of the joints with
//! `Σ a = 1` alone it is minimised in closed form: with r the subset's last joint and
//! `a = e_r + Σ_{p≠r} u_p (e_p − e_r)`, the u solve an (|S| − 1)-square positive definite system
//! (the null-space method; H ⪰ λI makes it definite). That optimum is a lower bound of the
//! subset's optimum with `a ≥ 0` too, and equals it when its weights come out non-negative;
//! otherwise a primal active-set method (Lawson and Hanson's, with the sum constraint) finds
//! it. The subsets are tried in the order of their bounds and the search stops at the first
//! bound that cannot beat the best found.

use super::{MAX_CANDIDATES, MAX_INFLUENCES};

/// What a vertex's search is asked (see [`super::Reduction`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Search {
    pub(super) per_vertex: usize,
    /// λ.
    pub(super) lambda: f64,
    /// The most candidates (the heaviest joints of the row) a vertex chooses among.
    pub(super) candidates: usize,
    /// `dᵀ G d` (summed over the frames) at or under which the heaviest joints are kept.
    pub(super) good_enough_total: f64,
}

/// The most unknowns of a subset's reduced system.
const REDUCED: usize = MAX_INFLUENCES - 1;

/// A vertex's joints and weights, heaviest first, each weight > 0, summing to 1.
#[derive(Clone, Copy, Debug)]
pub(super) struct Choice {
    entries: [(u32, f64); MAX_INFLUENCES],
    len: usize,
}

impl Choice {
    pub(super) fn as_slice(&self) -> &[(u32, f64)] {
        &self.entries[..self.len]
    }

    /// The joints of `row` at `idx` with the weights `a` (those > 0), heaviest first.
    fn of(row: &[(u32, f64)], idx: &[usize], a: &[f64]) -> Choice {
        let mut choice = Choice {
            entries: [(0, 0.0); MAX_INFLUENCES],
            len: 0,
        };
        for (&p, &w) in idx.iter().zip(a) {
            if w > 0.0 {
                choice.entries[choice.len] = (row[p].0, w);
                choice.len += 1;
            }
        }
        choice.entries[..choice.len].sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        choice
    }
}

/// Buffers reused from vertex to vertex of a chunk.
#[derive(Default)]
pub(super) struct Scratch {
    /// G over the row's joints, row-major.
    pub(super) gram: Vec<f64>,
    /// The row's joints.
    pub(super) joints: Vec<u32>,
    hessian: Vec<f64>,
    linear: Vec<f64>,
    difference: Vec<f64>,
}

/// The quadratic of one vertex: `H` (`n × n`, row-major) and `c`.
pub(super) struct Problem<'a> {
    pub(super) n: usize,
    pub(super) hessian: &'a [f64],
    pub(super) linear: &'a [f64],
}

impl Problem<'_> {
    fn h(&self, p: usize, q: usize) -> f64 {
        self.hessian[p * self.n + q]
    }

    /// `aᵀ H a − 2 cᵀ a` for the weights `a` on the joints `idx`.
    fn value(&self, idx: &[usize], a: &[f64]) -> f64 {
        let mut value = 0.0;
        for (i, &p) in idx.iter().enumerate() {
            let row: f64 = idx.iter().zip(a).map(|(&q, &aq)| self.h(p, q) * aq).sum();
            value += a[i] * (row - 2.0 * self.linear[p]);
        }
        value
    }

    /// The minimum on the joints `idx` with `Σ a = 1` alone: its value (less `wᵀ c`) and
    /// weights; `None` when the reduced system is not numerically definite.
    fn sum_constrained(&self, idx: &[usize]) -> Option<(f64, [f64; MAX_INFLUENCES])> {
        let m = idx.len();
        let r = idx[m - 1];
        let base = self.h(r, r) - 2.0 * self.linear[r];
        if m == 1 {
            let mut a = [0.0; MAX_INFLUENCES];
            a[0] = 1.0;
            return Some((base, a));
        }
        match m - 1 {
            1 => self.reduced::<1>(idx, base),
            2 => self.reduced::<2>(idx, base),
            3 => self.reduced::<3>(idx, base),
            4 => self.reduced::<4>(idx, base),
            5 => self.reduced::<5>(idx, base),
            6 => self.reduced::<6>(idx, base),
            _ => self.reduced::<REDUCED>(idx, base),
        }
    }

    /// [`Problem::sum_constrained`] for a subset of `K + 1` joints: the `K`-square system of
    /// the null-space method, of a size known to the compiler (a subset search solves tens of
    /// thousands of them).
    fn reduced<const K: usize>(
        &self,
        idx: &[usize],
        base: f64,
    ) -> Option<(f64, [f64; MAX_INFLUENCES])> {
        let r = idx[K];
        let h_rr = self.h(r, r);
        // H is symmetric, so H(r, q) is H(q, r).
        let h_r: [f64; K] = std::array::from_fn(|p| self.h(idx[p], r));
        let mut matrix = [[0.0; K]; K];
        let mut gradient = [0.0; K];
        for p in 0..K {
            let ip = idx[p];
            gradient[p] = h_r[p] - h_rr - (self.linear[ip] - self.linear[r]);
            for q in 0..=p {
                matrix[p][q] = self.h(ip, idx[q]) - h_r[p] - h_r[q] + h_rr;
            }
        }
        let mut u = gradient.map(|g| -g);
        cholesky(&mut matrix)?;
        cholesky_solve(&matrix, &mut u);
        let mut a = [0.0; MAX_INFLUENCES];
        let mut value = base;
        let mut last = 1.0;
        for p in 0..K {
            value += gradient[p] * u[p];
            a[p] = u[p];
            last -= u[p];
        }
        a[K] = last;
        Some((value, a))
    }

    /// The minimum on the joints `idx` with `Σ a = 1` and `a ≥ 0`, from the feasible `start`:
    /// its value (less `wᵀ c`) and weights.
    pub(super) fn nonnegative(&self, idx: &[usize], start: &[f64]) -> (f64, [f64; MAX_INFLUENCES]) {
        let m = idx.len();
        let mut a = [0.0; MAX_INFLUENCES];
        a[..m].copy_from_slice(&start[..m]);
        let mut free = [true; MAX_INFLUENCES];
        let tolerance = 1e-12 * (0..m).map(|p| self.h(idx[p], idx[p])).fold(0.0, f64::max);
        let (mut positions, mut sub) = ([0usize; MAX_INFLUENCES], [0usize; MAX_INFLUENCES]);
        for _ in 0..4 * m + 4 {
            let mut len = 0;
            for p in (0..m).filter(|&p| free[p]) {
                (positions[len], sub[len]) = (p, idx[p]);
                len += 1;
            }
            let (positions, sub) = (&positions[..len], &sub[..len]);
            let Some((_, z)) = self.sum_constrained(sub) else {
                break;
            };
            if z[..sub.len()].iter().all(|&x| x >= 0.0) {
                a = [0.0; MAX_INFLUENCES];
                for (&p, &x) in positions.iter().zip(&z) {
                    a[p] = x;
                }
                // Optimal when no joint held at 0 would lower f by taking weight from the others:
                // its gradient is not below theirs (they share one, the sum's multiplier).
                let gradient = |p: usize| -> f64 {
                    (0..m).map(|q| self.h(idx[p], idx[q]) * a[q]).sum::<f64>() - self.linear[idx[p]]
                };
                let shared =
                    positions.iter().map(|&p| gradient(p)).sum::<f64>() / positions.len() as f64;
                let entering = (0..m)
                    .filter(|&p| !free[p])
                    .map(|p| (p, gradient(p) - shared))
                    .filter(|&(_, g)| g < -tolerance)
                    .min_by(|x, y| x.1.total_cmp(&y.1));
                match entering {
                    Some((p, _)) => free[p] = true,
                    None => break,
                }
                continue;
            }
            // Step from a towards z until the first free weight reaches 0; it leaves.
            let mut step = 1.0;
            for (i, &p) in positions.iter().enumerate() {
                if z[i] < 0.0 {
                    step = f64::min(step, a[p] / (a[p] - z[i]));
                }
            }
            for (i, &p) in positions.iter().enumerate() {
                a[p] += step * (z[i] - a[p]);
                if a[p] <= 1e-15 || (z[i] < 0.0 && a[p] <= step * 1e-12) {
                    a[p] = 0.0;
                    free[p] = false;
                }
            }
            if !free.iter().take(m).any(|&f| f) {
                break;
            }
        }
        (self.value(idx, &a[..m]), a)
    }
}

/// In-place Cholesky factor (lower triangle) of the `K × K` matrix; `None` when a pivot is
/// not positive.
fn cholesky<const K: usize>(matrix: &mut [[f64; K]; K]) -> Option<()> {
    for j in 0..K {
        let mut d = matrix[j][j];
        for &x in &matrix[j][..j] {
            d -= x * x;
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        matrix[j][j] = d;
        for i in j + 1..K {
            let mut s = matrix[i][j];
            for (&x, &y) in matrix[i][..j].iter().zip(&matrix[j][..j]) {
                s -= x * y;
            }
            matrix[i][j] = s / d;
        }
    }
    Some(())
}

/// Solves `L Lᵀ x = b` in place with the factor of [`cholesky`].
fn cholesky_solve<const K: usize>(factor: &[[f64; K]; K], b: &mut [f64; K]) {
    for i in 0..K {
        let mut s = b[i];
        for p in 0..i {
            s -= factor[i][p] * b[p];
        }
        b[i] = s / factor[i][i];
    }
    for i in (0..K).rev() {
        let mut s = b[i];
        for p in i + 1..K {
            s -= factor[p][i] * b[p];
        }
        b[i] = s / factor[i][i];
    }
}

/// The positions of the set bits of `mask`, lowest first.
fn positions(mask: u32, out: &mut [usize; MAX_INFLUENCES]) -> usize {
    let mut len = 0;
    let mut rest = mask;
    while rest != 0 {
        out[len] = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        len += 1;
    }
    len
}

/// `row`'s weights on `idx`, renormalised: a feasible start (they are > 0).
fn start_on(row: &[(u32, f64)], idx: &[usize]) -> [f64; MAX_INFLUENCES] {
    let total: f64 = idx.iter().map(|&p| row[p].1).sum();
    let mut a = [0.0; MAX_INFLUENCES];
    for (x, &p) in a.iter_mut().zip(idx) {
        *x = row[p].1 / total;
    }
    a
}

/// `dᵀ G d` for `d` = the weights `a` on `idx` less the row's weights.
fn motion_error(
    gram: &[f64],
    row: &[(u32, f64)],
    idx: &[usize],
    a: &[f64],
    d: &mut Vec<f64>,
) -> f64 {
    let n = row.len();
    d.clear();
    d.extend(row.iter().map(|&(_, w)| -w));
    for (&p, &x) in idx.iter().zip(a) {
        d[p] += x;
    }
    let mut total = 0.0;
    for p in 0..n {
        total += d[p] * (0..n).map(|q| gram[p * n + q] * d[q]).sum::<f64>();
    }
    total
}

/// The best weights on the joints of `mask` (positions in the row) and their value, when
/// they can beat `below`: the bound first, the non-negative solve only when the bound's
/// weights are not all ≥ 0.
fn solve_subset(
    problem: &Problem,
    row: &[(u32, f64)],
    mask: u32,
    below: f64,
) -> Option<(f64, [f64; MAX_INFLUENCES])> {
    let mut idx = [0usize; MAX_INFLUENCES];
    let len = positions(mask, &mut idx);
    let (bound, a) = problem.sum_constrained(&idx[..len])?;
    if bound >= below {
        return None;
    }
    if a[..len].iter().all(|&x| x >= 0.0) {
        return Some((bound, a));
    }
    let (value, a) = problem.nonnegative(&idx[..len], &start_on(row, &idx[..len]));
    (value < below).then_some((value, a))
}

/// The joints and weights of the vertex whose full row is `row` (heaviest first) and whose
/// Gram matrix is in `scratch.gram`: the heaviest N, then swaps of one chosen joint for one
/// other candidate as long as one lowers the objective (the best swap of each round taken).
pub(super) fn choose(search: &Search, row: &[(u32, f64)], scratch: &mut Scratch) -> Choice {
    let n = row.len();
    let wanted = search.per_vertex;
    let positive = row.iter().take_while(|&&(_, w)| w > 0.0).count();
    if positive == n && n <= wanted {
        let mut choice = Choice {
            entries: [(0, 0.0); MAX_INFLUENCES],
            len: n,
        };
        choice.entries[..n].copy_from_slice(row);
        return choice;
    }
    scratch.hessian.clear();
    scratch.hessian.extend_from_slice(&scratch.gram[..n * n]);
    for p in 0..n {
        scratch.hessian[p * n + p] += search.lambda;
    }
    scratch.linear.clear();
    for p in 0..n {
        let hw: f64 = (0..n).map(|q| scratch.hessian[p * n + q] * row[q].1).sum();
        scratch.linear.push(hw);
    }
    let problem = Problem {
        n,
        hessian: &scratch.hessian,
        linear: &scratch.linear,
    };
    let candidates = positive.min(search.candidates).min(MAX_CANDIDATES);
    let size = wanted.min(candidates);
    let mut idx = [0usize; MAX_INFLUENCES];
    for (p, x) in idx.iter_mut().enumerate().take(size) {
        *x = p;
    }
    let top = &idx[..size];
    let (mut best_value, mut best_a) = problem.nonnegative(top, &start_on(row, top));
    let mut best_mask: u32 = (1 << size) - 1;
    if candidates == size
        || motion_error(
            &scratch.gram,
            row,
            top,
            &best_a[..size],
            &mut scratch.difference,
        ) <= search.good_enough_total
    {
        return Choice::of(row, top, &best_a[..size]);
    }
    loop {
        let current = best_mask;
        for out in (0..candidates).filter(|&p| current & (1 << p) != 0) {
            for inn in (0..candidates).filter(|&p| current & (1 << p) == 0) {
                let mask = current & !(1 << out) | (1 << inn);
                if let Some((value, a)) = solve_subset(&problem, row, mask, best_value) {
                    (best_value, best_a, best_mask) = (value, a, mask);
                }
            }
        }
        if best_mask == current {
            break;
        }
    }
    let len = positions(best_mask, &mut idx);
    Choice::of(row, &idx[..len], &best_a[..len])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (the tests need no crate for it).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A Gram matrix `Σ_t y_t y_tᵀ` of `frames` random 3-vectors per joint (rank ≤ 3 × frames,
    /// as the skinning's), and a row of weights, heaviest first, summing to 1.
    fn problem(seed: u64, n: usize, frames: usize) -> (Vec<f64>, Vec<(u32, f64)>) {
        let mut random = Lcg(seed);
        let points: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..3 * frames).map(|_| random.next() - 0.5).collect())
            .collect();
        let mut gram = vec![0.0; n * n];
        for p in 0..n {
            for q in 0..n {
                gram[p * n + q] = points[p].iter().zip(&points[q]).map(|(a, b)| a * b).sum();
            }
        }
        let mut weights: Vec<f64> = (0..n).map(|_| random.next().powi(3) + 1e-3).collect();
        weights.sort_by(|a, b| b.total_cmp(a));
        let total: f64 = weights.iter().sum();
        let row = weights
            .iter()
            .enumerate()
            .map(|(j, w)| (j as u32 * 3 + 1, w / total))
            .collect();
        (gram, row)
    }

    fn quadratic<'a>(
        gram: &[f64],
        row: &[(u32, f64)],
        lambda: f64,
        scratch: &'a mut Scratch,
    ) -> Problem<'a> {
        let n = row.len();
        scratch.hessian = gram.to_vec();
        for p in 0..n {
            scratch.hessian[p * n + p] += lambda;
        }
        scratch.linear = (0..n)
            .map(|p| (0..n).map(|q| scratch.hessian[p * n + q] * row[q].1).sum())
            .collect();
        Problem {
            n,
            hessian: &scratch.hessian,
            linear: &scratch.linear,
        }
    }

    /// The exact minimum on `idx` with `Σ a = 1`, `a ≥ 0`, by enumeration: it is the
    /// sum-constrained minimum on its own support, so the least value among the supports
    /// whose sum-constrained minimum is non-negative.
    fn enumerated(problem: &Problem, idx: &[usize]) -> f64 {
        let mut best = f64::INFINITY;
        for mask in 1u32..1 << idx.len() {
            let support: Vec<usize> = (0..idx.len())
                .filter(|&p| mask & (1 << p) != 0)
                .map(|p| idx[p])
                .collect();
            if let Some((value, a)) = problem.sum_constrained(&support) {
                if a[..support.len()].iter().all(|&x| x >= -1e-12) {
                    best = best.min(value);
                }
            }
        }
        best
    }

    #[test]
    fn the_non_negative_solve_finds_the_exact_minimum_with_weights_summing_to_1() {
        for seed in 0..200 {
            let (gram, row) = problem(seed, 8, 2);
            let mut scratch = Scratch::default();
            let problem = quadratic(&gram, &row, 1e-6, &mut scratch);
            let idx = [0, 2, 3, 5, 7];
            let (value, a) = problem.nonnegative(&idx, &start_on(&row, &idx));
            let sum: f64 = a[..idx.len()].iter().sum();
            assert!(
                a.iter().all(|&x| x >= 0.0) && (sum - 1.0).abs() < 1e-12,
                "seed {seed}: weights {a:?} should be ≥ 0 and sum to 1 (sum {sum})"
            );
            let exact = enumerated(&problem, &idx);
            let scale = problem.h(0, 0).abs() + 1.0;
            assert!(
                (value - exact).abs() <= 1e-9 * scale,
                "seed {seed}: the active-set solve should reach the minimum {exact}, got {value}"
            );
        }
    }

    /// The objective `(a − w)ᵀ H (a − w)` of a choice (joints by id) against `row`.
    fn objective(problem: &Problem, row: &[(u32, f64)], choice: &[(u32, f64)]) -> f64 {
        let idx: Vec<usize> = choice
            .iter()
            .map(|&(j, _)| {
                row.iter()
                    .position(|&(r, _)| r == j)
                    .expect("a joint of the row")
            })
            .collect();
        let a: Vec<f64> = choice.iter().map(|&(_, w)| w).collect();
        let wc: f64 = row
            .iter()
            .zip(problem.linear)
            .map(|(&(_, w), c)| w * c)
            .sum();
        problem.value(&idx, &a) + wc
    }

    #[test]
    fn the_choice_uses_at_most_n_joints_and_no_swap_or_heaviest_n_does_better() {
        for seed in 0..100 {
            let (gram, row) = problem(1000 + seed, 10, 3);
            let search = Search {
                per_vertex: 4,
                lambda: 1e-6,
                candidates: 10,
                good_enough_total: 0.0,
            };
            let mut scratch = Scratch {
                gram: gram.clone(),
                ..Scratch::default()
            };
            let choice = choose(&search, &row, &mut scratch);
            let chosen = choice.as_slice();
            assert!(
                (1..=4).contains(&chosen.len()),
                "seed {seed}: 1 to 4 joints, got {chosen:?}"
            );
            let sum: f64 = chosen.iter().map(|&(_, w)| w).sum();
            assert!(
                chosen.iter().all(|&(_, w)| w > 0.0) && (sum - 1.0).abs() < 1e-12,
                "seed {seed}: weights > 0 summing to 1, got {chosen:?}"
            );
            assert!(
                chosen.windows(2).all(|p| p[0].1 >= p[1].1),
                "seed {seed}: heaviest first, got {chosen:?}"
            );
            let mut scratch = Scratch::default();
            let problem = quadratic(&gram, &row, 1e-6, &mut scratch);
            let found = objective(&problem, &row, chosen);
            let scale = problem.h(0, 0).abs() + 1.0;
            let heaviest = enumerated(&problem, &[0, 1, 2, 3]);
            let wc: f64 = row
                .iter()
                .zip(problem.linear)
                .map(|(&(_, w), c)| w * c)
                .sum();
            assert!(
                found <= heaviest + wc + 1e-9 * scale,
                "seed {seed}: the choice ({found}) should be no worse than the heaviest 4 \
                 re-weighted ({})",
                heaviest + wc
            );
            // Every subset one swap away from the choice's is no better (a choice of fewer
            // than 4 came from a subset of 4 with a zero weight, which one cannot name here).
            if chosen.len() < 4 {
                continue;
            }
            let mine: Vec<usize> = chosen
                .iter()
                .map(|&(j, _)| row.iter().position(|&(r, _)| r == j).expect("in the row"))
                .collect();
            for out in 0..4 {
                for inn in (0..row.len()).filter(|p| !mine.contains(p)) {
                    let mut other = mine.clone();
                    other[out] = inn;
                    let value = enumerated(&problem, &other) + wc;
                    assert!(
                        value >= found - 1e-9 * scale,
                        "seed {seed}: swapping {} for {inn} gives {value}, better than the \
                         choice's {found}",
                        mine[out]
                    );
                }
            }
        }
    }

    #[test]
    fn a_row_of_at_most_n_joints_is_kept_as_it_is() {
        let (gram, row) = problem(7, 3, 2);
        let search = Search {
            per_vertex: 4,
            lambda: 1e-6,
            candidates: 12,
            good_enough_total: 0.0,
        };
        let mut scratch = Scratch {
            gram,
            ..Scratch::default()
        };
        let choice = choose(&search, &row, &mut scratch);
        assert_eq!(
            choice.as_slice(),
            &row[..],
            "three joints of four kept exactly"
        );
    }
}
