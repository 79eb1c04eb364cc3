//! The inside of the mesh as cells of a grid (spec §13: the fitting needs to know what is inside
//! the character). Rays along each of the three axes through every column of cell centres
//! count the surface's crossings with their orientation: the winding number says, cell by cell,
//! whether that axis sees the cell inside. A column whose crossings do not add up to zero runs
//! through a hole of the surface and has no say. Each cell is inside when most of the axes that
//! have a say there see it inside, so a few holes (an open neck, a missing eye) do not leak;
//! nested or overlapping closed pieces (eyes in a head, clothes over a body) count once. Of
//! what is inside, the largest connected part is the body; loose pieces beside it (a prop, a
//! cube at the feet) are left out.

use glam::DVec3;
use rayon::prelude::*;

use super::grid::Grid;

/// The cells inside the body.
#[derive(Clone, Debug)]
pub struct Interior {
    pub grid: Grid,
    pub inside: Vec<bool>,
    /// How many cells are inside.
    pub count: usize,
}

impl Interior {
    /// Whether `p` lies in a cell inside the body (false outside the grid).
    pub fn contains(&self, p: DVec3) -> bool {
        self.grid
            .cell_of(p)
            .is_some_and(|c| self.inside[self.grid.index(c)])
    }
}

/// Why a mesh has no inside the fitting can use.
#[derive(Clone, Debug, PartialEq)]
pub enum NoInside {
    /// No triangle, or all of them flat to a point.
    NoSurface,
    /// So many rays cross the surface an odd number of times that inside and outside cannot
    /// be told apart: the share of such rays.
    NotClosed { open_share: f64 },
    /// The surface encloses nothing.
    Empty,
}

impl std::fmt::Display for NoInside {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoInside::NoSurface => f.write_str("the mesh has no inside to fit a skeleton into: it has no triangle with an area"),
            NoInside::NotClosed { open_share } => write!(
                f,
                "the mesh has no inside to fit a skeleton into: it is not closed ({:.0}% of the rays through it cross its surface an odd number of times)",
                open_share * 100.0
            ),
            NoInside::Empty => f.write_str(
                "the mesh has no inside to fit a skeleton into: its surface encloses nothing",
            ),
        }
    }
}

/// Above this share of rays through holes the mesh counts as open.
const MOST_OPEN_SHARE: f64 = 0.25;

/// The interior of the triangles over `positions`, on a grid of `cells` cells along the
/// longest side of their box.
pub fn interior(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    cells: usize,
) -> Result<Interior, NoInside> {
    let (min, max) = used_box(positions, triangles).ok_or(NoInside::NoSurface)?;
    let grid = Grid::around(min, max, cells).ok_or(NoInside::NoSurface)?;
    // Bit a: axis a sees the cell inside; bit 3 + a: axis a has a say there.
    let mut votes = vec![0u8; grid.len()];
    let (mut open, mut crossed) = (0usize, 0usize);
    for axis in 0..3 {
        let stats = cast_axis(&grid, positions, triangles, axis, &mut votes);
        open += stats.open_columns;
        crossed += stats.crossed_columns;
    }
    if crossed == 0 {
        return Err(NoInside::NoSurface);
    }
    let open_share = open as f64 / crossed as f64;
    if open_share > MOST_OPEN_SHARE {
        return Err(NoInside::NotClosed { open_share });
    }
    let inside: Vec<bool> = votes
        .par_iter()
        .map(|&v| {
            let says = (v >> 3).count_ones();
            let sees_inside = (v & 7 & (v >> 3)).count_ones();
            2 * sees_inside > says
        })
        .collect();
    let inside = largest_part(&grid, inside);
    let count = inside.iter().filter(|&&i| i).count();
    if count == 0 {
        return Err(NoInside::Empty);
    }
    Ok(Interior {
        grid,
        inside,
        count,
    })
}

/// The box of the vertices that some triangle uses.
fn used_box(positions: &[DVec3], triangles: &[[u32; 3]]) -> Option<(DVec3, DVec3)> {
    let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for t in triangles {
        for &v in t {
            let p = positions[v as usize];
            min = min.min(p);
            max = max.max(p);
        }
    }
    (min.x <= max.x).then_some((min, max))
}

struct AxisStats {
    open_columns: usize,
    crossed_columns: usize,
}

/// One crossing of a ray with the surface: the column, where along the ray, and +1 where the
/// surface faces along the ray (the ray leaves a body wound counter-clockwise from outside),
/// −1 where it faces against it.
#[derive(Clone, Copy)]
struct Crossing {
    column: u32,
    depth: f64,
    sign: i8,
}

/// Casts the rays along `axis` and records in `votes` what they say.
fn cast_axis(
    grid: &Grid,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    axis: usize,
    votes: &mut [u8],
) -> AxisStats {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut crossings: Vec<Crossing> = triangles
        .par_chunks(4096)
        .flat_map_iter(|chunk| {
            let mut found = Vec::new();
            for t in chunk {
                triangle_crossings(grid, positions, *t, [u, v, axis], &mut found);
            }
            found
        })
        .collect();
    crossings
        .par_sort_unstable_by(|a, b| a.column.cmp(&b.column).then(a.depth.total_cmp(&b.depth)));
    let mut stats = AxisStats {
        open_columns: 0,
        crossed_columns: 0,
    };
    // A column no ray crossing reaches is outside all along: a say, and no inside vote.
    let say = 8u8 << axis;
    votes.par_iter_mut().for_each(|vote| *vote |= say);
    for column in crossings.chunk_by(|a, b| a.column == b.column) {
        stats.crossed_columns += 1;
        let c = column[0].column as usize;
        let (iu, iv) = (c % grid.dims[u], c / grid.dims[u]);
        let total: i32 = column.iter().map(|c| c.sign as i32).sum();
        if total == 0 {
            fill_column(grid, [u, v, axis], iu, iv, column, votes);
        } else {
            // Through a hole: this axis has no say along the column.
            stats.open_columns += 1;
            for k in 0..grid.dims[axis] {
                votes[grid.index(column_cell([u, v, axis], iu, iv, k))] &= !say;
            }
        }
    }
    stats
}

/// Marks the cells of one closed column that its winding number puts inside.
fn fill_column(
    grid: &Grid,
    [u, v, axis]: [usize; 3],
    iu: usize,
    iv: usize,
    column: &[Crossing],
    votes: &mut [u8],
) {
    let mut next = 0;
    let mut winding = 0i32;
    for k in 0..grid.dims[axis] {
        let depth = grid.origin[axis] + (k as f64 + 0.5) * grid.cell;
        while next < column.len() && column[next].depth < depth {
            winding += column[next].sign as i32;
            next += 1;
        }
        if winding != 0 {
            votes[grid.index(column_cell([u, v, axis], iu, iv, k))] |= 1 << axis;
        }
    }
}

/// Cell `k` along `axis` of the column (`iu`, `iv`).
fn column_cell([u, v, axis]: [usize; 3], iu: usize, iv: usize, k: usize) -> [usize; 3] {
    let mut coords = [0; 3];
    coords[u] = iu;
    coords[v] = iv;
    coords[axis] = k;
    coords
}

/// The rays along `axes[2]` through the column centres that triangle `t` covers, seen in the
/// plane of `axes[0]`, `axes[1]`. A centre on an edge shared by two triangles belongs to exactly
/// one of them: each edge function is computed from the edge's ends in the order of their
/// vertex numbers (the same value for both triangles), and a zero counts for the triangle that
/// lies on its positive side.
fn triangle_crossings(
    grid: &Grid,
    positions: &[DVec3],
    t: [u32; 3],
    [u, v, axis]: [usize; 3],
    found: &mut Vec<Crossing>,
) {
    let p = t.map(|i| positions[i as usize]);
    let flat = p.map(|q| [q[u], q[v]]);
    let area = edge_function(flat[0], flat[1], flat[2]);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    let orientation = area.signum();
    let to_cell = |x: f64, a: usize| (x - grid.origin[a]) / grid.cell - 0.5;
    let (lo_u, hi_u) = span(flat.map(|q| to_cell(q[0], u)), grid.dims[u]);
    let (lo_v, hi_v) = span(flat.map(|q| to_cell(q[1], v)), grid.dims[v]);
    for iv in lo_v..hi_v {
        let cv = grid.origin[v] + (iv as f64 + 0.5) * grid.cell;
        for iu in lo_u..hi_u {
            let cu = grid.origin[u] + (iu as f64 + 0.5) * grid.cell;
            let x = [cu, cv];
            let mut weights = [0.0; 3];
            let mut covered = true;
            for k in 0..3 {
                let (a, b) = (k, (k + 1) % 3);
                let (first, second, flip) = if t[a] < t[b] {
                    (flat[a], flat[b], 1.0)
                } else {
                    (flat[b], flat[a], -1.0)
                };
                let canonical = edge_function(first, second, x);
                let side = orientation * flip;
                let e = side * canonical;
                if e < 0.0 || (e == 0.0 && side < 0.0) {
                    covered = false;
                    break;
                }
                // The weight of the corner opposite edge k.
                weights[(k + 2) % 3] = e.abs();
            }
            if !covered {
                continue;
            }
            let sum: f64 = weights.iter().sum();
            let depth = if sum > 0.0 {
                (weights[0] * p[0][axis] + weights[1] * p[1][axis] + weights[2] * p[2][axis]) / sum
            } else {
                p[0][axis]
            };
            found.push(Crossing {
                column: (iu + grid.dims[u] * iv) as u32,
                depth,
                sign: orientation as i8,
            });
        }
    }
}

/// Twice the signed area of the triangle (a, b, x) in the plane.
fn edge_function(a: [f64; 2], b: [f64; 2], x: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (x[1] - a[1]) - (b[1] - a[1]) * (x[0] - a[0])
}

/// The cell indices whose centres may lie within the range of `coords` (in cell units,
/// centres at whole numbers), clamped to `0..len`.
fn span(coords: [f64; 3], len: usize) -> (usize, usize) {
    let lo = coords.iter().copied().fold(f64::INFINITY, f64::min).ceil();
    let hi = coords
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
        .floor();
    let lo = lo.max(0.0) as usize;
    let hi = (hi + 1.0).clamp(0.0, len as f64) as usize;
    (lo.min(hi), hi)
}

/// Only the largest 6-connected part of `inside`.
fn largest_part(grid: &Grid, mut inside: Vec<bool>) -> Vec<bool> {
    let mut label = vec![u32::MAX; grid.len()];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..grid.len() {
        if !inside[start] || label[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        let mut size = 0usize;
        label[start] = id;
        stack.push(start);
        while let Some(cell) = stack.pop() {
            size += 1;
            for n in grid.face_neighbours(grid.coords(cell)) {
                if inside[n] && label[n] == u32::MAX {
                    label[n] = id;
                    stack.push(n);
                }
            }
        }
        sizes.push(size);
    }
    if let Some(largest) = (0..sizes.len()).max_by_key(|&i| sizes[i]) {
        for (flag, &l) in inside.iter_mut().zip(&label) {
            *flag = *flag && l == largest as u32;
        }
    }
    inside
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A closed box from `min` to `max`, 12 triangles wound counter-clockwise from outside
    /// (or clockwise with `inward`).
    pub(crate) fn cube(min: DVec3, max: DVec3, inward: bool) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let positions: Vec<DVec3> = (0..8)
            .map(|k| {
                DVec3::new(
                    if k & 1 == 0 { min.x } else { max.x },
                    if k & 2 == 0 { min.y } else { max.y },
                    if k & 4 == 0 { min.z } else { max.z },
                )
            })
            .collect();
        const SIDES: [[u32; 4]; 6] = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut triangles = Vec::new();
        for [a, b, c, d] in SIDES {
            for t in [[a, b, c], [a, c, d]] {
                triangles.push(if inward { [t[0], t[2], t[1]] } else { t });
            }
        }
        (positions, triangles)
    }

    fn inside_at(interior: &Interior, p: DVec3) -> bool {
        assert!(
            interior.grid.cell_of(p).is_some(),
            "{p}: a point of the grid"
        );
        interior.contains(p)
    }

    #[test]
    fn a_closed_box_is_inside_whichever_way_it_is_wound() {
        for inward in [false, true] {
            let (positions, triangles) = cube(DVec3::ZERO, DVec3::new(2.0, 1.0, 1.0), inward);
            let interior = interior(&positions, &triangles, 40).expect("a closed box");
            // 40 cells along x: the box holds about 40 × 20 × 20 cell centres.
            let expected = 40 * 20 * 20;
            assert!(
                interior.count.abs_diff(expected) <= 2 * 40 * 20,
                "inward {inward}: expected about {expected} cells inside, found {}",
                interior.count
            );
            assert!(inside_at(&interior, DVec3::new(1.0, 0.5, 0.5)));
            assert!(inside_at(&interior, DVec3::new(0.05, 0.05, 0.95)));
            assert!(!inside_at(&interior, DVec3::new(-0.05, 0.5, 0.5)));
        }
    }

    #[test]
    fn a_box_inside_a_box_and_a_loose_box_beside_leave_one_body() {
        let (mut positions, mut triangles) = cube(DVec3::ZERO, DVec3::splat(2.0), false);
        for (lo, hi) in [
            (DVec3::splat(0.5), DVec3::splat(1.0)),
            (DVec3::new(3.0, 0.0, 0.0), DVec3::new(3.5, 0.5, 0.5)),
        ] {
            let (p, t) = cube(lo, hi, false);
            let first = positions.len() as u32;
            positions.extend(p);
            triangles.extend(t.iter().map(|t| t.map(|i| i + first)));
        }
        let interior = interior(&positions, &triangles, 70).expect("closed boxes");
        assert!(
            inside_at(&interior, DVec3::splat(0.75)),
            "the nested box is inside"
        );
        assert!(inside_at(&interior, DVec3::splat(1.5)));
        assert!(
            !inside_at(&interior, DVec3::new(3.25, 0.25, 0.25)),
            "the loose box is not the body"
        );
    }

    /// The unit cube's surface cut into `n` × `n` squares a side (two triangles each, wound
    /// counter-clockwise from outside), with square `hole` of the side z = 1 left out.
    fn tiled_cube(n: usize, hole: Option<usize>) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let (mut positions, mut triangles) = (Vec::new(), Vec::new());
        for axis in 0..3 {
            for high in [false, true] {
                for square in 0..n * n {
                    if high && axis == 2 && Some(square) == hole {
                        continue;
                    }
                    let (a, b) = (
                        (square % n) as f64 / n as f64,
                        (square / n) as f64 / n as f64,
                    );
                    let step = 1.0 / n as f64;
                    let corner = |s: f64, t: f64| {
                        let mut p = [0.0; 3];
                        p[axis] = if high { 1.0 } else { 0.0 };
                        p[(axis + 1) % 3] = s;
                        p[(axis + 2) % 3] = t;
                        DVec3::from_array(p)
                    };
                    let first = positions.len() as u32;
                    positions.extend([
                        corner(a, b),
                        corner(a + step, b),
                        corner(a + step, b + step),
                        corner(a, b + step),
                    ]);
                    let quad = if high { [0, 1, 2, 3] } else { [0, 3, 2, 1] };
                    triangles.push([quad[0], quad[1], quad[2]].map(|k| first + k));
                    triangles.push([quad[0], quad[2], quad[3]].map(|k| first + k));
                }
            }
        }
        (positions, triangles)
    }

    #[test]
    fn a_small_hole_does_not_leak_and_a_missing_side_is_open() {
        let (positions, triangles) = tiled_cube(5, Some(12));
        let holed = interior(&positions, &triangles, 30).expect("one square of 150 missing");
        assert!(inside_at(&holed, DVec3::splat(0.5)));
        assert!(
            inside_at(&holed, DVec3::new(0.5, 0.5, 0.95)),
            "under the hole"
        );
        let (positions, triangles) = tiled_cube(5, None);
        let closed = interior(&positions, &triangles, 30).expect("closed");
        assert_eq!(holed.count, closed.count, "the hole changes nothing");
        let (positions, mut triangles) = cube(DVec3::ZERO, DVec3::ONE, false);
        triangles.truncate(10);
        assert!(matches!(
            interior(&positions, &triangles, 30),
            Err(NoInside::NotClosed { .. })
        ));
    }

    #[test]
    fn a_flat_sheet_or_nothing_has_no_inside() {
        let positions = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        let sheet = [[0, 1, 3], [0, 3, 2]];
        assert!(matches!(
            interior(&positions, &sheet, 20),
            Err(NoInside::NotClosed { .. })
        ));
        assert_eq!(
            interior(&positions, &[], 20).unwrap_err(),
            NoInside::NoSurface
        );
        let (positions, triangles) = cube(DVec3::ZERO, DVec3::ONE, false);
        // Two opposite sides only: every ray through them crosses twice, but nothing is closed
        // along the other axes.
        let two_sides = [triangles[0], triangles[1], triangles[2], triangles[3]];
        assert!(interior(&positions, &two_sides, 20).is_err());
    }

    #[test]
    fn shared_edges_and_diagonals_count_once() {
        // Cell centres exactly on the diagonals of the box's faces: a grid whose cells line up
        // with the box once the small shift is taken out.
        let (positions, triangles) = cube(DVec3::ZERO, DVec3::splat(1.0), false);
        let mut grid = Grid::around(DVec3::ZERO, DVec3::ONE, 8).expect("a cube");
        grid.origin = DVec3::splat(-2.0 * grid.cell) - 0.5 * grid.cell;
        let mut votes = vec![0u8; grid.len()];
        for axis in 0..3 {
            let stats = cast_axis(&grid, &positions, &triangles, axis, &mut votes);
            assert_eq!(stats.open_columns, 0, "axis {axis}: every column closed");
            // Closed could also be two crossings in and two out (a diagonal or an edge taken
            // by both triangles of a face on both sides of the box): every column through the
            // box crosses it exactly once going in and once coming out.
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut crossings = Vec::new();
            for &t in &triangles {
                triangle_crossings(&grid, &positions, t, [u, v, axis], &mut crossings);
            }
            let mut per_column: std::collections::BTreeMap<u32, Vec<i8>> = Default::default();
            for c in &crossings {
                per_column.entry(c.column).or_default().push(c.sign);
            }
            assert!(!per_column.is_empty(), "axis {axis}: rays cross the box");
            for (column, mut signs) in per_column {
                signs.sort_unstable();
                assert_eq!(
                    signs,
                    [-1, 1],
                    "axis {axis}, column {column}: one crossing in, one out"
                );
            }
        }
    }
}
