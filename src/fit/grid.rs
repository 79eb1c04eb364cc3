//! The regular grid of cubic cells the fitting sees the mesh through (spec §13): the mesh's
//! box with a margin, cut into cells of one size. Cell (i, j, k) has index
//! `i + nx·(j + ny·k)`, so a line of cells along x is contiguous.

use glam::DVec3;

/// Cells of side `cell` from `origin` (the corner of cell (0, 0, 0)), `dims` along x, y, z.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub origin: DVec3,
    pub cell: f64,
    pub dims: [usize; 3],
}

/// Empty cells kept round the mesh's box on every side, so that every boundary cell is outside.
const MARGIN: usize = 2;

impl Grid {
    /// A grid over the box `min`..`max` with `cells` cells along its longest side and
    /// [`MARGIN`] cells beyond it on each side; `None` for an empty or flat-to-a-point box.
    /// The origin is moved by a small fraction of a cell so that cell centres do not line up
    /// with the round coordinates meshes are often made of (a centre exactly on a vertex or
    /// an edge is the one case a ray cast cannot decide cleanly).
    pub fn around(min: DVec3, max: DVec3, cells: usize) -> Option<Grid> {
        let extent = max - min;
        let longest = extent.max_element();
        if !(longest > 0.0 && longest.is_finite()) || cells == 0 {
            return None;
        }
        let cell = longest / cells as f64;
        let dims = extent
            .to_array()
            .map(|e| (e / cell).ceil() as usize + 1 + 2 * MARGIN);
        let shift = DVec3::new(0.013_7, 0.029_3, 0.041_9) * cell;
        let origin = min - DVec3::splat(MARGIN as f64 * cell) - shift;
        Some(Grid { origin, cell, dims })
    }

    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    pub fn coords(&self, index: usize) -> [usize; 3] {
        let i = index % self.dims[0];
        let rest = index / self.dims[0];
        [i, rest % self.dims[1], rest / self.dims[1]]
    }

    /// The centre of cell `coords`.
    pub fn centre(&self, coords: [usize; 3]) -> DVec3 {
        self.origin + (DVec3::from_array(coords.map(|c| c as f64)) + 0.5) * self.cell
    }

    pub fn centre_of(&self, index: usize) -> DVec3 {
        self.centre(self.coords(index))
    }

    /// The cell that holds `p`, if any.
    pub fn cell_of(&self, p: DVec3) -> Option<[usize; 3]> {
        let local = (p - self.origin) / self.cell;
        let mut coords = [0usize; 3];
        for axis in 0..3 {
            let c = local[axis].floor();
            if !(c >= 0.0 && c < self.dims[axis] as f64) {
                return None;
            }
            coords[axis] = c as usize;
        }
        Some(coords)
    }

    /// Position of `p` in cell units, measured so that cell centres are at whole numbers.
    pub fn continuous(&self, p: DVec3) -> DVec3 {
        (p - self.origin) / self.cell - 0.5
    }

    /// The up to 26 neighbours of cell `coords` (faces, edges and corners), with the distance
    /// between centres in cells.
    pub fn neighbours(&self, coords: [usize; 3]) -> impl Iterator<Item = (usize, f64)> + '_ {
        const STEPS: [f64; 4] = [0.0, 1.0, std::f64::consts::SQRT_2, 1.732_050_807_568_877_2];
        (0..27usize).filter_map(move |n| {
            let offset = [n % 3, (n / 3) % 3, n / 9].map(|d| d as isize - 1);
            if offset == [0, 0, 0] {
                return None;
            }
            let mut c = [0usize; 3];
            for axis in 0..3 {
                let v = coords[axis] as isize + offset[axis];
                if v < 0 || v >= self.dims[axis] as isize {
                    return None;
                }
                c[axis] = v as usize;
            }
            let steps = offset.iter().filter(|&&d| d != 0).count();
            Some((self.index(c), STEPS[steps]))
        })
    }

    /// The up to 6 face neighbours of cell `coords`.
    pub fn face_neighbours(&self, coords: [usize; 3]) -> impl Iterator<Item = usize> + '_ {
        (0..6usize).filter_map(move |n| {
            let axis = n / 2;
            let mut c = coords;
            if n % 2 == 0 {
                c[axis] = c[axis].checked_sub(1)?;
            } else {
                c[axis] += 1;
                if c[axis] >= self.dims[axis] {
                    return None;
                }
            }
            Some(self.index(c))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_and_coords_are_inverse_and_centres_lie_in_their_cells() {
        let grid = Grid::around(DVec3::new(-1.0, 0.0, 2.0), DVec3::new(1.0, 3.0, 2.5), 12)
            .expect("a box with volume");
        assert_eq!(grid.cell, 0.25);
        assert_eq!(grid.dims, [13, 17, 7]);
        for index in [0, 1, 13, 200, grid.len() - 1] {
            let coords = grid.coords(index);
            assert_eq!(grid.index(coords), index);
            assert_eq!(grid.cell_of(grid.centre(coords)), Some(coords));
        }
        assert_eq!(grid.cell_of(DVec3::splat(-100.0)), None);
    }

    #[test]
    fn neighbours_are_26_inside_and_fewer_at_a_corner() {
        let grid = Grid::around(DVec3::ZERO, DVec3::ONE, 4).expect("a cube");
        assert_eq!(grid.neighbours([3, 3, 3]).count(), 26);
        assert_eq!(grid.neighbours([0, 0, 0]).count(), 7);
        assert_eq!(grid.face_neighbours([0, 0, 0]).count(), 3);
        assert_eq!(grid.face_neighbours([3, 3, 3]).count(), 6);
        let diagonal = grid
            .neighbours([3, 3, 3])
            .find(|&(n, _)| n == grid.index([4, 4, 4]))
            .expect("the corner neighbour");
        assert!((diagonal.1 - 3f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_flat_or_empty_box_has_no_grid() {
        assert!(Grid::around(DVec3::ONE, DVec3::ONE, 10).is_none());
        assert!(Grid::around(DVec3::ZERO, DVec3::ONE, 0).is_none());
    }
}
