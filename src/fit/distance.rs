//! The distance field of the interior (spec §13: joints inside and centred in their part of the
//! mesh): for every cell, how far its centre lies from the body's surface, positive inside and
//! negative outside. Exact Euclidean distances between cell centres (Felzenszwalb and
//! Huttenlocher, "Distance Transforms of Sampled Functions", 2012: the lower envelope of
//! parabolas, one pass per axis), less half a cell, where the surface lies between an inside and
//! an outside centre. Sampled between centres by trilinear interpolation.

use glam::DVec3;
use rayon::prelude::*;

use super::grid::Grid;
use super::interior::Interior;

/// How deep inside the body every joint should be, in cells (the refinement moves a joint
/// nearer the surface in; the placement of a handless wrist starts there).
pub const MARGIN_CELLS: f64 = 0.75;

/// Signed distance to the surface at every cell centre (world units; inside positive).
#[derive(Clone, Debug)]
pub struct DistanceField {
    pub grid: Grid,
    pub distance: Vec<f64>,
}

impl DistanceField {
    pub fn new(interior: &Interior) -> DistanceField {
        let grid = interior.grid.clone();
        let to_outside = squared_distances(&grid, |i| interior.inside[i]);
        let to_inside = squared_distances(&grid, |i| !interior.inside[i]);
        let half = 0.5 * grid.cell;
        let distance = interior
            .inside
            .par_iter()
            .zip(to_outside.par_iter().zip(to_inside.par_iter()))
            .map(|(&inside, (&d_out, &d_in))| {
                if inside {
                    d_out.sqrt() * grid.cell - half
                } else {
                    half - d_in.sqrt() * grid.cell
                }
            })
            .collect();
        DistanceField { grid, distance }
    }

    /// The distance at cell `index`.
    pub fn at(&self, index: usize) -> f64 {
        self.distance[index]
    }

    /// The distance at `p`, interpolated between the eight cell centres round it; beyond the
    /// grid, the distance at its nearest cell less how far `p` lies beyond it.
    pub fn sample(&self, p: DVec3) -> f64 {
        let local = self.grid.continuous(p);
        let dims = self.grid.dims;
        let mut base = [0usize; 3];
        let mut frac = [0.0; 3];
        let mut beyond = 0.0;
        for axis in 0..3 {
            let top = (dims[axis] - 1) as f64;
            let clamped = local[axis].clamp(0.0, top);
            beyond += (local[axis] - clamped).powi(2);
            let b = clamped.floor().min((dims[axis] - 2) as f64).max(0.0);
            base[axis] = b as usize;
            frac[axis] = clamped - b;
        }
        let mut value = 0.0;
        for corner in 0..8 {
            let mut coords = base;
            let mut weight = 1.0;
            for axis in 0..3 {
                let up = (corner >> axis) & 1 == 1;
                if up {
                    coords[axis] = (coords[axis] + 1).min(dims[axis] - 1);
                }
                weight *= if up { frac[axis] } else { 1.0 - frac[axis] };
            }
            value += weight * self.distance[self.grid.index(coords)];
        }
        value - beyond.sqrt() * self.grid.cell
    }

    /// The gradient of [`DistanceField::sample`] by central differences a cell apart: it points
    /// away from the nearest surface, into the body.
    pub fn gradient(&self, p: DVec3) -> DVec3 {
        let h = 0.5 * self.grid.cell;
        let d = |axis: usize| {
            let mut step = DVec3::ZERO;
            step[axis] = h;
            (self.sample(p + step) - self.sample(p - step)) / (2.0 * h)
        };
        DVec3::new(d(0), d(1), d(2))
    }
}

/// Squared distance (in cells) from every cell centre to the nearest centre of a cell where
/// `is_far` is false: zero there.
fn squared_distances(grid: &Grid, is_far: impl Fn(usize) -> bool + Sync) -> Vec<f64> {
    let [nx, ny, nz] = grid.dims;
    let mut d: Vec<f64> = (0..grid.len())
        .into_par_iter()
        .map(|i| if is_far(i) { f64::INFINITY } else { 0.0 })
        .collect();
    // Along x: each line is contiguous.
    d.par_chunks_mut(nx).for_each_init(
        || Envelope::new(nx),
        |envelope, line| envelope.transform(line),
    );
    // Along y and z: lines gathered from strided cells, one plane (or column of planes) per task.
    for (axis, len) in [(1usize, ny), (2usize, nz)] {
        let stride = if axis == 1 { nx } else { nx * ny };
        let lines: Vec<usize> = (0..grid.len())
            .filter(|&i| (i / stride) % len == 0)
            .collect();
        let results: Vec<(usize, Vec<f64>)> = lines
            .par_iter()
            .map_init(
                || Envelope::new(len),
                |envelope, &start| {
                    let mut line: Vec<f64> = (0..len).map(|k| d[start + k * stride]).collect();
                    envelope.transform(&mut line);
                    (start, line)
                },
            )
            .collect();
        for (start, line) in results {
            for (k, value) in line.into_iter().enumerate() {
                d[start + k * stride] = value;
            }
        }
    }
    d
}

/// Work space of the one-dimensional transform: the parabolas of the lower envelope.
struct Envelope {
    vertex: Vec<usize>,
    boundary: Vec<f64>,
    values: Vec<f64>,
}

impl Envelope {
    fn new(len: usize) -> Envelope {
        Envelope {
            vertex: vec![0; len],
            boundary: vec![0.0; len + 1],
            values: vec![0.0; len],
        }
    }

    /// `f[q] ← min over p of (q − p)² + f[p]`, in place.
    fn transform(&mut self, f: &mut [f64]) {
        let n = f.len();
        self.values[..n].copy_from_slice(f);
        let f_in = &self.values;
        // Only finite samples make parabolas; a line with none stays infinite.
        let mut k: isize = -1;
        for q in 0..n {
            if !f_in[q].is_finite() {
                continue;
            }
            loop {
                if k < 0 {
                    k = 0;
                    self.vertex[0] = q;
                    self.boundary[0] = f64::NEG_INFINITY;
                    self.boundary[1] = f64::INFINITY;
                    break;
                }
                let p = self.vertex[k as usize];
                let s = ((f_in[q] + (q * q) as f64) - (f_in[p] + (p * p) as f64))
                    / (2.0 * (q as f64 - p as f64));
                if s <= self.boundary[k as usize] {
                    k -= 1;
                    continue;
                }
                k += 1;
                self.vertex[k as usize] = q;
                self.boundary[k as usize] = s;
                self.boundary[k as usize + 1] = f64::INFINITY;
                break;
            }
        }
        if k < 0 {
            return;
        }
        let mut j = 0usize;
        for (q, out) in f.iter_mut().enumerate() {
            while self.boundary[j + 1] < q as f64 {
                j += 1;
            }
            let p = self.vertex[j];
            let dq = q as f64 - p as f64;
            *out = dq * dq + f_in[p];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::interior::{interior, tests::cube};

    #[test]
    fn one_line_is_the_squared_distance_to_the_nearest_zero() {
        let mut envelope = Envelope::new(7);
        let inf = f64::INFINITY;
        let mut line = [inf, 0.0, inf, inf, inf, 0.0, inf];
        envelope.transform(&mut line);
        assert_eq!(line, [1.0, 0.0, 1.0, 4.0, 1.0, 0.0, 1.0]);
        let mut none = [inf; 3];
        Envelope::new(3).transform(&mut none);
        assert!(none.iter().all(|v| v.is_infinite()));
    }

    #[test]
    fn the_field_of_a_box_is_the_distance_to_its_nearest_side() {
        let (positions, triangles) = cube(DVec3::ZERO, DVec3::new(4.0, 2.0, 2.0), false);
        let inside = interior(&positions, &triangles, 80).expect("a closed box");
        let field = DistanceField::new(&inside);
        let cell = field.grid.cell;
        for (p, expected) in [
            (DVec3::new(2.0, 1.0, 1.0), 1.0),
            (DVec3::new(0.5, 1.0, 1.0), 0.5),
            (DVec3::new(2.0, 0.3, 1.0), 0.3),
            (DVec3::new(2.0, -0.4, 1.0), -0.4),
            (DVec3::new(-1.0, 1.0, 1.0), -1.0),
        ] {
            let found = field.sample(p);
            assert!(
                (found - expected).abs() <= cell,
                "at {p}: expected {expected} within a cell ({cell}), found {found}"
            );
        }
        let g = field.gradient(DVec3::new(2.0, 0.3, 1.0));
        assert!(g.y > 0.9 && g.x.abs() < 0.1, "inward, away from y = 0: {g}");
    }
}
