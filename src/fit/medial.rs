//! The medial tree of the body (spec §13: the mesh's medial axis): curves along the middle of
//! every part of the interior, from each extremity (a fingertip, a toe, the top of the head) to
//! the thickest point of the body. Built as TEASAR builds a skeleton of a voxel shape (Sato et
//! al., "TEASAR: Tree-structure Extraction Algorithm for Accurate and Robust Skeletons", 2000):
//!
//! 1. The root is the deepest cell of the body's middle (the cells whose farthest cell along
//!    the body is nearly the nearest): a head thicker than the torso is an extremity, not the
//!    root.
//! 2. Shortest paths from the root through the interior, once plainly (how far along the body
//!    each cell is) and once with every step made dear near the surface (`1 + 5000 (1 − d/dₘₐₓ)¹⁶`
//!    times its length, d the distance to the surface): those paths keep to the middle.
//! 3. The cell farthest along the body that is not yet covered is an extremity; its dear path is
//!    followed back until it meets the tree, and the cells within a few times the local radius
//!    of that path count as covered. Repeated until every cell is covered.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec3;

use super::distance::DistanceField;
use super::interior::Interior;

/// One branch of the tree: a path of cells from an extremity to the tree.
#[derive(Clone, Debug)]
pub struct Branch {
    /// Cell centres from the extremity (first) to the point where the branch meets the tree
    /// (last: a point of an earlier branch, or the root).
    pub points: Vec<DVec3>,
    /// Distance to the surface at each point.
    pub radii: Vec<f64>,
    /// The branch this one meets and the index of the point where it meets it; `None` for a
    /// branch that ends at the root.
    pub joins: Option<(usize, usize)>,
}

impl Branch {
    /// Length along the branch from its extremity to where it meets the tree.
    pub fn length(&self) -> f64 {
        self.points.windows(2).map(|w| w[0].distance(w[1])).sum()
    }
}

/// The medial tree: branches in the order they were found (the farthest extremity first).
#[derive(Clone, Debug)]
pub struct MedialTree {
    pub branches: Vec<Branch>,
}

/// How far round each path the cells count as covered: this many times the local radius, plus
/// [`COVER_CELLS`] cells.
const COVER_SCALE: f64 = 1.8;
const COVER_CELLS: f64 = 1.5;

/// The medial tree of `interior`, whose distance field is `field`.
pub fn medial_tree(interior: &Interior, field: &DistanceField) -> MedialTree {
    let cells = Cells::new(interior);
    let depth: Vec<f64> = cells.cell.iter().map(|&c| field.at(c)).collect();
    let deepest_anywhere = (0..depth.len())
        .max_by(|&a, &b| depth[a].total_cmp(&depth[b]))
        .expect("an interior has a cell");
    let max_depth = depth[deepest_anywhere].max(1e-12);
    let (deepest, from_deepest) = central_root(&cells, &depth, deepest_anywhere);
    let along = if deepest == deepest_anywhere {
        from_deepest
    } else {
        cells.shortest_paths(deepest, |_| 1.0).0
    };
    let (_, parent) = cells.shortest_paths(deepest, |to| {
        1.0 + 5000.0 * (1.0 - (depth[to] / max_depth).clamp(0.0, 1.0)).powi(16)
    });
    let mut order: Vec<u32> = (0..cells.cell.len() as u32).collect();
    order.sort_unstable_by(|&a, &b| along[b as usize].total_cmp(&along[a as usize]));
    let mut covered = vec![false; cells.cell.len()];
    // For a cell of the tree: its branch and index there.
    let mut on_tree: Vec<Option<(u32, u32)>> = vec![None; cells.cell.len()];
    on_tree[deepest] = Some((u32::MAX, 0));
    let mut branches: Vec<Branch> = Vec::new();
    for &start in &order {
        if covered[start as usize] {
            continue;
        }
        let path = trace(start as usize, &parent, &on_tree);
        let last = *path.last().expect("a path has its start");
        let joins = on_tree[last].filter(|&(b, _)| b != u32::MAX);
        let id = branches.len() as u32;
        for (k, &c) in path.iter().enumerate() {
            if on_tree[c].is_none() {
                on_tree[c] = Some((id, k as u32));
            }
        }
        cells.cover(&path, &depth, interior.grid.cell, &mut covered);
        let grid = &interior.grid;
        branches.push(Branch {
            points: path
                .iter()
                .map(|&c| grid.centre_of(cells.cell[c]))
                .collect(),
            radii: path.iter().map(|&c| depth[c]).collect(),
            joins: joins.map(|(b, k)| (b as usize, k as usize)),
        });
    }
    MedialTree { branches }
}

/// The root of the tree: the deepest cell of the body's middle, where the body's middle is
/// the cells whose farthest cell along the body (their eccentricity, from the two ends of the
/// body's longest path: exact on a tree) is within [`CENTRE_MARGIN`] of half that path (the
/// least eccentricity, on a tree). The deepest cell anywhere may lie in an extremity thicker
/// than the torso (a disc or a box of a head on a thin neck): rooted there, that extremity has
/// no branch of its own. The deepest cell's own eccentricity is its farthest cell's distance,
/// so the two other passes are only made when it is not central. Returns the root and the
/// plain path lengths from `deepest`.
fn central_root(cells: &Cells, depth: &[f64], deepest: usize) -> (usize, Vec<f64>) {
    let farthest = |d: &[f64]| {
        (0..d.len())
            .filter(|&c| d[c].is_finite())
            .max_by(|&a, &b| d[a].total_cmp(&d[b]))
            .expect("the source is reached")
    };
    let from_deepest = cells.shortest_paths(deepest, |_| 1.0).0;
    let a = farthest(&from_deepest);
    let from_a = cells.shortest_paths(a, |_| 1.0).0;
    let b = farthest(&from_a);
    let limit = (1.0 + CENTRE_MARGIN) * from_a[b] / 2.0;
    if from_deepest[a] <= limit {
        return (deepest, from_deepest);
    }
    let from_b = cells.shortest_paths(b, |_| 1.0).0;
    let root = (0..depth.len())
        .filter(|&c| from_a[c].max(from_b[c]) <= limit)
        .max_by(|&p, &q| depth[p].total_cmp(&depth[q]))
        .unwrap_or(deepest);
    (root, from_deepest)
}

/// How far the root's eccentricity may exceed the least, as a share of the least. A person's
/// least is half the path from a toe to the far fingertips; the chest's is about 1.3 times
/// that (the course meshes' deepest cells, kept as their roots), the head's 1.5–1.6 times.
const CENTRE_MARGIN: f64 = 0.4;

/// The dear path from `start` back to the first cell already on the tree (included).
fn trace(start: usize, parent: &[u32], on_tree: &[Option<(u32, u32)>]) -> Vec<usize> {
    let mut path = vec![start];
    let mut c = start;
    while on_tree[c].is_none() {
        let p = parent[c];
        if p == u32::MAX {
            break;
        }
        c = p as usize;
        path.push(c);
    }
    path
}

/// The interior's cells numbered 0.. in grid order, with their neighbours.
struct Cells<'a> {
    interior: &'a Interior,
    /// Grid index of each interior cell.
    cell: Vec<usize>,
    /// Interior number of each grid cell (`u32::MAX` outside).
    number: Vec<u32>,
}

impl<'a> Cells<'a> {
    fn new(interior: &'a Interior) -> Cells<'a> {
        let mut number = vec![u32::MAX; interior.grid.len()];
        let mut cell = Vec::with_capacity(interior.count);
        for (i, &inside) in interior.inside.iter().enumerate() {
            if inside {
                number[i] = cell.len() as u32;
                cell.push(i);
            }
        }
        Cells {
            interior,
            cell,
            number,
        }
    }

    /// Dijkstra from `source` over the 26-neighbourhood, each step costing its length (in
    /// cells) times `cost(to)`: the distances and each cell's predecessor.
    fn shortest_paths(&self, source: usize, cost: impl Fn(usize) -> f64) -> (Vec<f64>, Vec<u32>) {
        let n = self.cell.len();
        let grid = &self.interior.grid;
        let mut distance = vec![f64::INFINITY; n];
        let mut parent = vec![u32::MAX; n];
        let mut heap = BinaryHeap::new();
        distance[source] = 0.0;
        heap.push(Visit(0.0, source as u32));
        while let Some(Visit(d, c)) = heap.pop() {
            let c = c as usize;
            if d > distance[c] {
                continue;
            }
            for (neighbour, step) in grid.neighbours(grid.coords(self.cell[c])) {
                let m = self.number[neighbour];
                if m == u32::MAX {
                    continue;
                }
                let m = m as usize;
                let through = d + step * cost(m);
                if through < distance[m] {
                    distance[m] = through;
                    parent[m] = c as u32;
                    heap.push(Visit(through, m as u32));
                }
            }
        }
        (distance, parent)
    }

    /// Marks as covered every interior cell within the covering radius of a cell of `path`.
    fn cover(&self, path: &[usize], depth: &[f64], cell_size: f64, covered: &mut [bool]) {
        let grid = &self.interior.grid;
        for &c in path {
            let radius = COVER_SCALE * depth[c].max(0.0) / cell_size + COVER_CELLS;
            let reach = radius.ceil() as isize;
            let centre = grid.coords(self.cell[c]).map(|v| v as isize);
            for dz in -reach..=reach {
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        if ((dx * dx + dy * dy + dz * dz) as f64) > radius * radius {
                            continue;
                        }
                        let q = [centre[0] + dx, centre[1] + dy, centre[2] + dz];
                        if (0..3).any(|a| q[a] < 0 || q[a] >= grid.dims[a] as isize) {
                            continue;
                        }
                        let m = self.number[grid.index(q.map(|v| v as usize))];
                        if m != u32::MAX {
                            covered[m as usize] = true;
                        }
                    }
                }
            }
        }
    }
}

/// A cell to visit, nearest first.
#[derive(PartialEq)]
struct Visit(f64, u32);

impl Eq for Visit {}

impl PartialOrd for Visit {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Visit {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::fit::interior::{interior, tests::cube};

    /// The boxes of a plus sign: a long bar along x crossed by a shorter one along y, and a
    /// cube at the crossing, deeper than both, where the root is.
    pub(crate) const PLUS: [(DVec3, DVec3); 3] = [
        (DVec3::new(-4.0, -0.4, -0.4), DVec3::new(4.0, 0.4, 0.4)),
        (DVec3::new(-0.4, -2.5, -0.4), DVec3::new(0.4, 2.5, 0.4)),
        (DVec3::splat(-1.0), DVec3::splat(1.0)),
    ];

    /// One mesh of closed boxes, each `(min, max)`.
    pub(crate) fn boxes(list: &[(DVec3, DVec3)]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let (mut positions, mut triangles) = (Vec::new(), Vec::new());
        for &(lo, hi) in list {
            let (p, t) = cube(lo, hi, false);
            let first = positions.len() as u32;
            positions.extend(p);
            triangles.extend(t.iter().map(|t| t.map(|i| i + first)));
        }
        (positions, triangles)
    }

    fn plus() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        boxes(&PLUS)
    }

    #[test]
    fn a_plus_sign_has_four_long_branches_along_its_arms() {
        let (positions, triangles) = plus();
        let inside = interior(&positions, &triangles, 80).expect("closed boxes");
        let field = DistanceField::new(&inside);
        let tree = medial_tree(&inside, &field);
        let long: Vec<&Branch> = tree.branches.iter().filter(|b| b.length() > 1.0).collect();
        assert_eq!(
            long.len(),
            4,
            "expected one long branch per arm, found lengths {:?}",
            tree.branches.iter().map(Branch::length).collect::<Vec<_>>()
        );
        let mut tips: Vec<DVec3> = long.iter().map(|b| b.points[0]).collect();
        tips.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        let expected = [
            DVec3::new(-4.0, 0.0, 0.0),
            DVec3::new(0.0, -2.5, 0.0),
            DVec3::new(0.0, 2.5, 0.0),
            DVec3::new(4.0, 0.0, 0.0),
        ];
        for (tip, want) in tips.iter().zip(expected) {
            assert!(
                tip.distance(want) < 0.8,
                "expected an extremity near {want}, found {tip}"
            );
        }
        // The branches keep to the middle of the bars, once away from the corner of the bar's
        // end where each starts.
        for branch in &long {
            for p in branch
                .points
                .iter()
                .filter(|p| p.distance(branch.points[0]) > 0.8)
            {
                let off_axis = p.x.abs().min(p.y.abs());
                assert!(
                    off_axis.max(p.z.abs()) < 0.25,
                    "a point of a branch off the middle: {p}"
                );
            }
        }
    }
}
