//! Pieces carried by the surface they sit on (spec §16, `--weights robust`): a piece with no
//! bone inside it — an eye in its socket, a bolt on a robot's head, a button, a cap over a
//! joint — moves as the pieces with bones that it sits on do. Each of its vertices takes the
//! rows of W of the [`NEAREST`] nearest vertices of those pieces, averaged with weights 1/d²,
//! so its rows sum to 1 as theirs do and vary smoothly over it.

use std::collections::{BTreeMap, BTreeSet};

use glam::DVec3;
use rayon::prelude::*;

/// How many vertices of the pieces it sits on a carried vertex takes its weights from.
pub const NEAREST: usize = 8;

/// The share of a carried piece's vertices that a piece with bones must be nearest to for the
/// carried piece to sit on it: a piece nearest to fewer only passes by. RobotExpressive's right
/// boot, a piece with no bone inside between its shin and its foot, has the fingers of the hand
/// hanging beside it nearest to 4 of its 35 vertices (the shin to 13, the foot to 14): with
/// each vertex's nearest vertices on any piece, the side of the boot followed the fingers.
pub const SITS_ON: f64 = 0.25;

/// Replaces the rows of W (column-major, a row per position) of the `carried` vertices by
/// the 1/d²-weighted mean of the rows of their [`NEAREST`] nearest vertices on the pieces
/// (`component`) that their piece sits on: of the pieces neither carried nor `aside` (robust's
/// balls, whose rows are their own: empty for none), those that hold the nearest of them to
/// at least [`SITS_ON`] of the piece's vertices (when none does, every such piece). Nothing
/// changes when no vertex is carried, or none is left to carry them.
pub fn carry(
    weights: &mut [f64],
    positions: &[DVec3],
    carried: &[bool],
    aside: &[bool],
    component: &[u32],
    height: f64,
) {
    let vertex_count = positions.len();
    let source = |v: usize| !carried[v] && !aside.get(v).is_some_and(|&a| a);
    if vertex_count == 0 || !carried.contains(&true) || !(0..vertex_count).any(source) {
        return;
    }
    let bone_count = weights.len() / vertex_count;
    let Some(all) = Tree::over(positions, source) else {
        return;
    };
    let carried_vertices: Vec<usize> = (0..vertex_count)
        .filter(|&v| carried[v] && positions[v].is_finite())
        .collect();
    // What each carried piece sits on: the pieces of its vertices' nearest sources, counted
    // (indexed by piece; empty for the pieces not carried).
    let pieces = component.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let nearest_piece: Vec<u32> = carried_vertices
        .par_iter()
        .map(|&v| component[all.nearest_to(positions[v])[0].1 as usize])
        .collect();
    let mut votes: Vec<BTreeMap<u32, usize>> = vec![BTreeMap::new(); pieces];
    for (&v, &piece) in carried_vertices.iter().zip(&nearest_piece) {
        *votes[component[v] as usize].entry(piece).or_insert(0) += 1;
    }
    let sits_on: Vec<BTreeSet<u32>> = votes
        .iter()
        .map(|found| {
            let total: usize = found.values().sum();
            found
                .iter()
                .filter(|&(_, &n)| n as f64 >= SITS_ON * total as f64)
                .map(|(&piece, _)| piece)
                .collect()
        })
        .collect();
    // A tree over the vertices of each set of pieces that some carried piece sits on (an
    // empty set: every piece, `all`); many pieces, strands of hair say, sit on one body.
    let mut sets: Vec<&BTreeSet<u32>> = sits_on.iter().filter(|set| !set.is_empty()).collect();
    sets.sort_unstable();
    sets.dedup();
    let trees: Vec<Tree> = sets
        .par_iter()
        .map(|set| {
            Tree::over(positions, |w| source(w) && set.contains(&component[w]))
                .expect("a piece sat on has vertices")
        })
        .collect();
    let tree_of = |piece: u32| match sets.binary_search(&&sits_on[piece as usize]) {
        Ok(k) => &trees[k],
        Err(_) => &all,
    };
    let floor = (1e-9 * height.max(f64::MIN_POSITIVE)).powi(2);
    // Each carried vertex's sources and their shares (summing to 1), found on all cores; then
    // W filled a column at a time (column-major: a column's reads stay near each other). The
    // sources are not carried, so the columns can be written as they are read.
    let shares: Vec<Vec<(u32, f64)>> = carried_vertices
        .par_iter()
        .map(|&v| {
            let near = tree_of(component[v]).nearest_to(positions[v]);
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
    let Some(tree) = Tree::over(positions, |v| source[v]) else {
        return vec![f64::INFINITY; queries.len()];
    };
    queries
        .par_iter()
        .map(|&p| tree.nearest_to(p)[0].0.sqrt())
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

    /// A tree over the vertices with finite positions that `keep` keeps; `None` when none is.
    fn over(positions: &'a [DVec3], keep: impl Fn(usize) -> bool) -> Option<Tree<'a>> {
        let order: Vec<u32> = (0..positions.len())
            .filter(|&v| keep(v) && positions[v].is_finite())
            .map(|v| v as u32)
            .collect();
        (!order.is_empty()).then(|| Tree::new(positions, order))
    }

    /// The [`NEAREST`] sources nearest to `p` (fewer when there are fewer), nearest first, as
    /// squared distance and vertex.
    fn nearest_to(&self, p: DVec3) -> Vec<(f64, u32)> {
        let mut near = Vec::with_capacity(NEAREST + 1);
        self.nearest(p, 0, self.order.len(), 0, &mut near);
        near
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
        carry(&mut weights, &positions, &carried, &[], &[0; 11], 10.0);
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

    #[test]
    fn a_carried_piece_follows_what_it_sits_on_not_what_passes_by_its_edge() {
        // Piece 0: 11 vertices along x (0..10) at y = 0 with rows (1, 0). Piece 1: 3 vertices
        // at x = 10.5..11.5, y = 1.2 with rows (0, 1) — a hand passing by. Piece 2, carried:
        // 12 vertices at x = 0..11, y = 1; the last two lie nearer to piece 1 than to piece 0
        // (2 of 12: under a quarter).
        let mut positions: Vec<DVec3> = (0..11).map(|x| DVec3::new(x as f64, 0.0, 0.0)).collect();
        positions.extend((0..3).map(|k| DVec3::new(10.5 + 0.5 * k as f64, 1.2, 0.0)));
        positions.extend((0..12).map(|x| DVec3::new(x as f64, 1.0, 0.0)));
        let n = positions.len();
        let component: Vec<u32> = (0..n)
            .map(|v| [0, 1, 2][(v >= 11) as usize + (v >= 14) as usize])
            .collect();
        let carried: Vec<bool> = component.iter().map(|&c| c == 2).collect();
        let mut weights = vec![0.0; 2 * n];
        for v in 0..14 {
            let hand = (component[v] == 1) as u32 as f64;
            weights[v] = 1.0 - hand;
            weights[n + v] = hand;
        }
        carry(&mut weights, &positions, &carried, &[], &component, 12.0);
        for v in 14..n {
            assert!(
                (weights[v] - 1.0).abs() < 1e-12 && weights[n + v].abs() < 1e-12,
                "vertex {v} (x = {}) should move with the piece it sits on, rows (1, 0): ({}, {})",
                positions[v].x,
                weights[v],
                weights[n + v]
            );
        }
        // The same piece with half its vertices nearest the other piece sits on both.
        for p in &mut positions[14..20] {
            p.y = 1.5;
        }
        for k in 0..3 {
            positions[11 + k] = DVec3::new(1.0 + 2.0 * k as f64, 2.0, 0.0);
        }
        carry(&mut weights, &positions, &carried, &[], &component, 12.0);
        assert!(
            weights[n + 15] > 0.5,
            "vertex 15, beside the other piece, should take its rows: {}",
            weights[n + 15]
        );
    }

    #[test]
    fn a_vertex_set_aside_carries_nothing_and_with_no_other_source_nothing_changes() {
        // Vertex 0 with rows (1, 0) far off, vertex 1 set aside (a ball) with rows (0, 1)
        // right beside vertex 2, which is carried.
        let positions = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(5.01, 0.0, 0.0),
        ];
        let carried = [false, false, true];
        let aside = [false, true, false];
        let component = [0, 1, 2];
        let mut weights = vec![1.0, 0.0, 0.5, 0.0, 1.0, 0.5];
        carry(&mut weights, &positions, &carried, &aside, &component, 5.0);
        assert_eq!(
            (weights[2], weights[5]),
            (1.0, 0.0),
            "carried by vertex 0, not by the one set aside beside it"
        );
        assert_eq!(
            (weights[1], weights[4]),
            (0.0, 1.0),
            "the one set aside keeps its row"
        );
        // With vertex 0 carried too, nothing is left to carry them: nothing changes.
        let mut weights = vec![0.5, 0.0, 0.5, 0.5, 1.0, 0.5];
        carry(
            &mut weights,
            &positions,
            &[true, false, true],
            &aside,
            &component,
            5.0,
        );
        assert_eq!(weights, vec![0.5, 0.0, 0.5, 0.5, 1.0, 0.5]);
    }
}
