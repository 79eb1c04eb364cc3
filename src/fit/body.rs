//! The mesh's body as the fitting sees it (spec §13: the mesh's shape, through its medial
//! axis): one path along the middle of the body from each extremity of the medial tree to its
//! root, and the cross-sections of the interior across a path, from which the places where a
//! rigger puts the joints are read: where a limb joins the body (the crotch, the armpit), where
//! a foot turns up into the leg (the ankle), where a limb is narrowest before its end widens
//! (the wrist).

use glam::DVec3;

use super::grid::Grid;
use super::interior::Interior;
use super::medial::{Branch, MedialTree};

/// A path along the middle of the body from an extremity to the medial tree's root.
#[derive(Clone, Debug)]
pub struct MeshLimb {
    /// From the extremity (first) to the root, smoothed.
    pub points: Vec<DVec3>,
    /// Length along the path from the extremity to each point.
    pub arc: Vec<f64>,
}

impl MeshLimb {
    pub fn tip(&self) -> DVec3 {
        self.points[0]
    }

    /// The point `s` along the path from the extremity (clamped to the path).
    pub fn at(&self, s: f64) -> DVec3 {
        let k = self.arc.partition_point(|&a| a < s);
        if k == 0 {
            return self.points[0];
        }
        if k >= self.points.len() {
            return *self.points.last().expect("a path has points");
        }
        let (a, b) = (self.arc[k - 1], self.arc[k]);
        let t = if b > a { (s - a) / (b - a) } else { 0.0 };
        self.points[k - 1].lerp(self.points[k], t)
    }

    /// The path's direction at `s`, from the extremity inward, over `window` either side.
    pub fn direction(&self, s: f64, window: f64) -> DVec3 {
        (self.at(s + window) - self.at(s - window)).normalize_or_zero()
    }

    pub fn length(&self) -> f64 {
        *self.arc.last().expect("a path has points")
    }
}

/// Branches shorter than this share of the body's height are bumps, not extremities.
const SHORTEST_BRANCH: f64 = 0.04;

/// A branch that runs along cells next to the outside (half a cell deep: the part is at most
/// two cells thick) over its first [`STRAND_REACH`] of the body's height is a strand (a strap, a
/// cable, an antenna), not an extremity: on the fitting's grid (1/160 of the longest side) that
/// is thinner than a finger, for longer than any finger (a middle finger is about 5 % of the
/// height). Mixamo's Ely has a strap from each shoulder to its forearm whose free end lies
/// farther along the body than the fingertips: taken for the hand, it turned the hand back to
/// the shoulder. Every limb of seven rigged characters and the course meshes is at least 0.9
/// cells deep there.
const STRAND_REACH: f64 = 0.08;

/// Whether `branch` is a strand (see [`STRAND_REACH`]) on a grid of cells of side `cell`. The
/// depths the distance field gives are √k − ½ cells: below ¾ of a cell only the surface's
/// own cells, half a cell deep.
fn is_strand(branch: &Branch, height: f64, cell: f64) -> bool {
    let mut along = 0.0;
    for (k, &radius) in branch.radii.iter().enumerate() {
        if radius >= 0.75 * cell {
            return false;
        }
        if along >= STRAND_REACH * height {
            return true;
        }
        if let Some(next) = branch.points.get(k + 1) {
            along += branch.points[k].distance(*next);
        }
    }
    false
}

/// The paths from every extremity of `tree` (on a grid of cells of side `cell`) to its root. A
/// strand is no extremity, but the branches that meet it go on along it to the root.
pub fn mesh_limbs(tree: &MedialTree, height: f64, cell: f64) -> Vec<MeshLimb> {
    let mut limbs = Vec::new();
    for (b, branch) in tree.branches.iter().enumerate() {
        if branch.length() < SHORTEST_BRANCH * height || is_strand(branch, height, cell) {
            continue;
        }
        let mut points = Vec::new();
        let (mut current, mut from) = (b, 0usize);
        loop {
            let branch = &tree.branches[current];
            points.extend_from_slice(&branch.points[from..]);
            match branch.joins {
                Some((next, at)) => {
                    // The join point is this branch's last point; go on after it.
                    points.pop();
                    current = next;
                    from = at;
                }
                None => break,
            }
        }
        let points = smooth(&points);
        let mut arc = vec![0.0; points.len()];
        for k in 1..points.len() {
            arc[k] = arc[k - 1] + points[k].distance(points[k - 1]);
        }
        limbs.push(MeshLimb { points, arc });
    }
    limbs
}

/// A moving average over five points (fewer at the ends; the ends stay): the cell centres'
/// stairs made into a curve.
fn smooth(points: &[DVec3]) -> Vec<DVec3> {
    let n = points.len();
    (0..n)
        .map(|k| {
            if k == 0 || k + 1 == n {
                return points[k];
            }
            let reach = 2.min(k).min(n - 1 - k);
            let sum: DVec3 = points[k - reach..=k + reach].iter().copied().sum();
            sum / (2 * reach + 1) as f64
        })
        .collect()
}

/// A cut across the body: the interior cells within half a cell of a plane that are connected
/// (within the plane) to the cell at its centre.
#[derive(Clone, Copy, Debug)]
pub struct Section {
    pub area: f64,
    pub centroid: DVec3,
}

/// The section of `interior` through `centre` across `normal`, out to `reach` from the centre;
/// `None` when the centre is not inside (nor within a cell of an inside point of the plane).
/// The plane is sampled on a square lattice of half a cell, whatever its tilt to the grid:
/// the points whose cell is inside and that join the centre's through neighbours on the
/// lattice. (Counting the cells within half a cell of a tilted plane, the area went up and
/// down by 15–25 % from one cut to the next along a limb at 70° to the grid's axes.)
pub fn section(interior: &Interior, centre: DVec3, normal: DVec3, reach: f64) -> Option<Section> {
    let grid = &interior.grid;
    let step = 0.5 * grid.cell;
    let (u, v) = normal.normalize_or_zero().any_orthonormal_pair();
    let point = |(i, j): (i32, i32)| centre + (f64::from(i) * u + f64::from(j) * v) * step;
    let inside = |(i, j): (i32, i32)| {
        let p = point((i, j));
        f64::from(i * i + j * j) * step * step <= reach * reach && interior.contains(p)
    };
    let start = (-2..=2)
        .flat_map(|i| (-2..=2).map(move |j| (i, j)))
        .filter(|&ij| inside(ij))
        .min_by_key(|&(i, j)| i * i + j * j)?;
    // The points seen, in a square of side 2 half + 1 about the centre, made twice as wide
    // whenever the cut reaches its edge (a limb's cut fits the first; one as wide as the
    // grid's diagonal, √3 of its longest side, the last).
    let most = 4 * grid.dims.iter().copied().max().unwrap_or(0) as i32;
    let mut half = 32;
    let (count, sum) = loop {
        let side = (2 * half + 1) as usize;
        let at = |(i, j): (i32, i32)| (i + half) as usize * side + (j + half) as usize;
        let mut seen = vec![false; side * side];
        let mut stack = vec![start];
        seen[at(start)] = true;
        let (mut count, mut sum, mut edge) = (0usize, DVec3::ZERO, false);
        while let Some((i, j)) = stack.pop() {
            count += 1;
            sum += point((i, j));
            for n in [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)] {
                if n.0.abs() > half || n.1.abs() > half {
                    edge = true;
                } else if !seen[at(n)] && inside(n) {
                    seen[at(n)] = true;
                    stack.push(n);
                }
            }
        }
        if !edge || half >= most {
            break (count, sum);
        }
        half *= 2;
    };
    Some(Section {
        area: count as f64 * step * step,
        centroid: sum / count as f64,
    })
}

/// The vertical extent of the interior.
pub fn vertical_extent(interior: &Interior) -> (f64, f64) {
    let grid: &Grid = &interior.grid;
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, &inside) in interior.inside.iter().enumerate() {
        if inside {
            let y = grid.centre_of(i).y;
            low = low.min(y);
            high = high.max(y);
        }
    }
    let half = 0.5 * grid.cell;
    (low - half, high + half)
}

/// The cuts across `limb` every cell along it from `from` to `to` (arc lengths), each across
/// the path's direction there.
pub fn profile(interior: &Interior, limb: &MeshLimb, from: f64, to: f64) -> Vec<(f64, Section)> {
    let step = interior.grid.cell;
    let window = 2.0 * step;
    let mut cuts = Vec::new();
    let mut s = from.max(0.0);
    while s <= to.min(limb.length()) {
        let normal = limb.direction(s, window);
        if normal != DVec3::ZERO {
            let reach = f64::INFINITY;
            if let Some(cut) = section(interior, limb.at(s), normal, reach) {
                cuts.push((s, cut));
            }
        }
        s += step;
    }
    cuts
}

/// Where along `limb` (from its extremity, at least `after` along it) the limb joins a larger
/// part of the body: the first cut whose area is more than [`JOIN_GROWTH`] times that of the cut
/// two cells before it, and stays so a cell further on.
pub fn junction(interior: &Interior, limb: &MeshLimb, after: f64, before: f64) -> Option<f64> {
    let cuts = profile(interior, limb, after, before);
    (2..cuts.len().saturating_sub(1)).find_map(|k| {
        let base = cuts[k - 2].1.area;
        (cuts[k].1.area > JOIN_GROWTH * base && cuts[k + 1].1.area > JOIN_GROWTH * base)
            .then_some(cuts[k - 1].0)
    })
}

/// How much larger a cut must be than the one two cells before it to be where a limb joins.
const JOIN_GROWTH: f64 = 1.8;

/// Where along a leg's path (from the toes) it turns from running along the foot to running up
/// the leg: the first point after which the path rises at more than 45° for two cells.
pub fn foot_turn(limb: &MeshLimb, cell: f64, up: DVec3) -> Option<f64> {
    let limit = std::f64::consts::FRAC_1_SQRT_2;
    let mut s = 0.0;
    while s < limb.length() {
        let ahead = limb.at(s + 2.0 * cell) - limb.at(s);
        if ahead.length() > 0.0 && ahead.normalize().dot(up) > limit {
            return Some(s);
        }
        s += 0.5 * cell;
    }
    None
}

/// Where along an arm's path (from the fingertips) the hand joins the forearm: after the palm
/// (the largest cut within [`HAND_REACH`] of the `height` from the tip) the cuts shrink to the
/// forearm's narrowest before they widen again (by a quarter); the wrist is the first cut
/// within a tenth of that narrowest. `None` where the path shows no palm.
pub fn wrist_arc(interior: &Interior, limb: &MeshLimb, height: f64) -> Option<f64> {
    let cuts = profile(interior, limb, 0.0, 2.0 * HAND_REACH * height);
    let palm = (0..cuts.len())
        .filter(|&k| cuts[k].0 <= HAND_REACH * height)
        .max_by(|&a, &b| cuts[a].1.area.total_cmp(&cuts[b].1.area))?;
    let mut narrowest = cuts[palm].1.area;
    let mut end = cuts.len();
    for (k, cut) in cuts.iter().enumerate().skip(palm + 1) {
        if cut.1.area > 1.25 * narrowest {
            end = k;
            break;
        }
        narrowest = narrowest.min(cut.1.area);
    }
    if narrowest > 0.9 * cuts[palm].1.area {
        return None;
    }
    (palm + 1..end)
        .find(|&k| cuts[k].1.area <= 1.1 * narrowest)
        .map(|k| cuts[k].0)
}

/// How far from the fingertips (as a share of the body's height) the palm may lie.
pub const HAND_REACH: f64 = 0.15;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::distance::DistanceField;
    use crate::fit::interior::interior;
    use crate::fit::medial::medial_tree;
    use crate::fit::medial::tests::{boxes, PLUS};

    /// A plus sign of boxes ([`PLUS`]) and a strap on its bar: a thin post up from the bar's +x
    /// end, then a thin strip back along the bar towards the middle, whose free end lies farther
    /// along the body from the cube than the bar's end.
    fn plus_with_a_strap() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut list = PLUS.to_vec();
        list.extend([
            (DVec3::new(2.9, 0.3, -0.08), DVec3::new(3.06, 1.3, 0.08)),
            (DVec3::new(1.5, 1.14, -0.08), DVec3::new(3.06, 1.3, 0.08)),
        ]);
        boxes(&list)
    }

    #[test]
    fn a_strap_is_no_extremity_and_the_bar_under_it_keeps_its_own() {
        let (positions, triangles) = plus_with_a_strap();
        let inside = interior(&positions, &triangles, 80).expect("closed boxes");
        let field = DistanceField::new(&inside);
        let tree = medial_tree(&inside, &field);
        let limbs = mesh_limbs(&tree, 5.0, inside.grid.cell);
        let tips: Vec<DVec3> = limbs.iter().map(MeshLimb::tip).collect();
        // The strap: above the bar, beside the cube.
        assert!(
            tips.iter().all(|t| t.y < 0.5 || t.x < 1.0),
            "expected no extremity on the strap, found tips {tips:?}"
        );
        let bar_end = DVec3::new(4.0, 0.0, 0.0);
        let bar = limbs
            .iter()
            .find(|l| l.tip().distance(bar_end) < 0.8)
            .unwrap_or_else(|| panic!("expected an extremity at the bar's end, found {tips:?}"));
        for p in bar.points.iter().filter(|p| p.x > 1.2) {
            assert!(
                p.y.abs() < 0.4 && p.z.abs() < 0.4,
                "the bar's path leaves the bar at {p}"
            );
        }
    }
}
