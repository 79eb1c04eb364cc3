//! Pieces carried by the surface they sit on (spec §16, `--weights robust`): a piece with no
//! bone inside it — an eye in its socket, a bolt on a robot's head, a button, a cap over a
//! joint — moves as the nearest surface of the pieces with bones does. Each of its vertices
//! takes the rows of W of the [`NEAREST`] nearest vertices of those pieces, averaged with
//! weights 1/d², so its rows sum to 1 as theirs do and vary smoothly over it.

use glam::DVec3;
use rayon::prelude::*;

/// How many vertices of the pieces with bones a carried vertex takes its weights from.
pub const NEAREST: usize = 8;

/// Replaces the rows of W (column-major, a row per position) of the `carried` vertices by
/// the 1/d²-weighted mean of the rows of their [`NEAREST`] nearest vertices that are not
/// carried. Nothing changes when every vertex is carried, or none.
pub fn carry(weights: &mut [f64], positions: &[DVec3], carried: &[bool], height: f64) {
    let vertex_count = positions.len();
    if vertex_count == 0 || !carried.contains(&true) || !carried.contains(&false) {
        return;
    }
    let bone_count = weights.len() / vertex_count;
    let sources: Vec<u32> = (0..vertex_count as u32)
        .filter(|&v| !carried[v as usize] && positions[v as usize].is_finite())
        .collect();
    let tree = Tree::new(positions, sources);
    let floor = (1e-9 * height.max(f64::MIN_POSITIVE)).powi(2);
    // Each carried vertex's sources and their shares (summing to 1), found on all cores; then
    // W filled a column at a time (column-major: a column's reads stay near each other). The
    // sources are not carried, so the columns can be written as they are read.
    let carried_vertices: Vec<usize> = (0..vertex_count)
        .filter(|&v| carried[v] && positions[v].is_finite())
        .collect();
    let shares: Vec<Vec<(u32, f64)>> = carried_vertices
        .par_iter()
        .map(|&v| {
            let mut near = Vec::with_capacity(NEAREST + 1);
            tree.nearest(positions[v], 0, tree.order.len(), 0, &mut near);
            let total: f64 = near.iter().map(|&(d2, _)| 1.0 / (d2 + floor)).sum();
            near.iter()
                .map(|&(d2, w)| (w, 1.0 / (d2 + floor) / total))
                .collect()
        })
        .collect();
    weights
        .par_chunks_mut(vertex_count)
        .take(bone_count)
        .for_each(|column| {
            for (&v, sources) in carried_vertices.iter().zip(&shares) {
                column[v] = sources
                    .iter()
                    .map(|&(w, share)| share * column[w as usize])
                    .sum();
            }
        });
}

/// For each of `queries`, the distance to the nearest vertex of `positions` where `source` is
/// true (∞ when there is none).
pub fn distance_to_nearest(positions: &[DVec3], source: &[bool], queries: &[DVec3]) -> Vec<f64> {
    let sources: Vec<u32> = (0..positions.len() as u32)
        .filter(|&v| source[v as usize] && positions[v as usize].is_finite())
        .collect();
    if sources.is_empty() {
        return vec![f64::INFINITY; queries.len()];
    }
    let tree = Tree::new(positions, sources);
    queries
        .par_iter()
        .map(|&p| {
            let mut near = Vec::with_capacity(NEAREST + 1);
            tree.nearest(p, 0, tree.order.len(), 0, &mut near);
            near.first().map_or(f64::INFINITY, |&(d2, _)| d2.sqrt())
        })
        .collect()
}

/// A k-d tree over the source vertices: `order` holds them so that each range's middle
/// element splits it on the range's axis (x, y, z by depth), nearer ones before it.
struct Tree<'a> {
    positions: &'a [DVec3],
    order: Vec<u32>,
}

impl<'a> Tree<'a> {
    fn new(positions: &'a [DVec3], mut order: Vec<u32>) -> Tree<'a> {
        fn build(positions: &[DVec3], order: &mut [u32], depth: usize) {
            if order.len() <= 1 {
                return;
            }
            let axis = depth % 3;
            let middle = order.len() / 2;
            order.select_nth_unstable_by(middle, |&a, &b| {
                positions[a as usize][axis].total_cmp(&positions[b as usize][axis])
            });
            let (low, high) = order.split_at_mut(middle);
            build(positions, low, depth + 1);
            build(positions, &mut high[1..], depth + 1);
        }
        build(positions, &mut order, 0);
        Tree { positions, order }
    }

    /// Adds to `near` (kept sorted, squared distance and vertex, at most [`NEAREST`]) the
    /// nearest sources to `p` in `order[from..to]`, split at depth `depth`.
    fn nearest(&self, p: DVec3, from: usize, to: usize, depth: usize, near: &mut Vec<(f64, u32)>) {
        if from >= to {
            return;
        }
        let middle = from + (to - from) / 2;
        let v = self.order[middle];
        let q = self.positions[v as usize];
        let d2 = q.distance_squared(p);
        if near.len() < NEAREST || d2 < near[near.len() - 1].0 {
            let at = near.partition_point(|&(e, w)| (e, w) < (d2, v));
            near.insert(at, (d2, v));
            near.truncate(NEAREST);
        }
        let axis = depth % 3;
        let offset = p[axis] - q[axis];
        let (first, second) = if offset < 0.0 {
            ((from, middle), (middle + 1, to))
        } else {
            ((middle + 1, to), (from, middle))
        };
        self.nearest(p, first.0, first.1, depth + 1, near);
        if near.len() < NEAREST || offset * offset < near[near.len() - 1].0 {
            self.nearest(p, second.0, second.1, depth + 1, near);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_carried_vertex_takes_the_rows_of_its_nearest_uncarried_vertices() {
        // Vertices 0..8 on a line along x with rows (x/8, 1 − x/8); vertex 9 carried, just
        // beside vertex 2; vertex 10 carried, far beyond the end.
        let mut positions: Vec<DVec3> = (0..9).map(|x| DVec3::new(x as f64, 0.0, 0.0)).collect();
        positions.push(DVec3::new(2.0, 0.001, 0.0));
        positions.push(DVec3::new(100.0, 0.0, 0.0));
        let n = positions.len();
        let mut weights = vec![0.0; 2 * n];
        for v in 0..9 {
            weights[v] = v as f64 / 8.0;
            weights[n + v] = 1.0 - v as f64 / 8.0;
        }
        weights[9] = 0.9;
        weights[10] = 0.9;
        let mut carried = vec![false; n];
        carried[9] = true;
        carried[10] = true;
        carry(&mut weights, &positions, &carried, 10.0);
        assert!(
            (weights[9] - 0.25).abs() < 1e-3,
            "beside vertex 2 (0.25): {}",
            weights[9]
        );
        for v in [9, 10] {
            assert!(
                (weights[v] + weights[n + v] - 1.0).abs() < 1e-12,
                "row {v} sums to 1"
            );
        }
        assert!(
            weights[10] > 0.5,
            "the far one takes the rows near its end: {}",
            weights[10]
        );
        assert_eq!(weights[3], 3.0 / 8.0, "rows not carried stay");
    }
}
