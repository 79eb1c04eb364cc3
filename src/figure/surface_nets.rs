//! Surface nets (Gibson 1998) on a regular grid of [`GRID_STEP`] around the body, relaxed: the
//! default figure's mesh. In: the implicit [`Body`]; out: a closed, consistently oriented
//! quad mesh ([`QuadMesh`]) with unit normals, split into triangles (or kept as quads) at the
//! end.
//!
//! Plain surface nets leave slivers where the surface passes close to a grid point (the
//! vertices of the cells around it crowd together). So the quads are built first, then every
//! vertex is moved a few times to the mean of its neighbours and pulled back onto the surface
//! (tangential relaxation: the connectivity, hence closedness and orientation, is untouched),
//! and only then are the quads split, along the diagonal that gives the better triangles.

use glam::DVec3;

use super::body::Body;
use super::skeleton::round_to;
use super::GRID_STEP;
use crate::model::mesh::{Corner, ObjMesh};

/// Rounds of tangential relaxation of the vertices (see the module docs).
const RELAXATION_ROUNDS: usize = 6;

/// The polygonised surface: positions and normals rounded as the files write them, and quads
/// wound counter-clockwise seen from outside.
pub(super) struct QuadMesh {
    pub positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    pub quads: Vec<[u32; 4]>,
}

/// The body's values on the grid points.
struct Grid {
    origin: DVec3,
    size: [usize; 3],
    values: Vec<f64>,
}

impl Grid {
    /// Two empty cells of margin on every side, so no crossing touches the grid's border; the
    /// origin on a multiple of the step, so the grid does not depend on rounding of the bounds.
    fn sample(body: &Body) -> Grid {
        let step = GRID_STEP;
        let origin = ((body.min / step).floor() - 2.0) * step;
        let far = ((body.max / step).ceil() + 2.0) * step;
        let n = ((far - origin) / step).round().as_uvec3() + 1;
        let mut grid = Grid {
            origin,
            size: [n.x as usize, n.y as usize, n.z as usize],
            values: Vec::new(),
        };
        let [nx, ny, nz] = grid.size;
        grid.values = vec![0.0; nx * ny * nz];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let g = [i, j, k];
                    let (at, value) = (grid.index(g), body.value(grid.point(g)));
                    grid.values[at] = value;
                }
            }
        }
        grid
    }

    fn point(&self, g: [usize; 3]) -> DVec3 {
        self.origin + DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64) * GRID_STEP
    }

    fn index(&self, g: [usize; 3]) -> usize {
        g[0] + self.size[0] * (g[1] + self.size[1] * g[2])
    }

    fn value(&self, g: [usize; 3]) -> f64 {
        self.values[self.index(g)]
    }

    fn inside(&self, g: [usize; 3]) -> bool {
        self.value(g) < 0.0
    }

    /// The number of the cell whose lowest corner is `g`.
    fn cell_index(&self, g: [usize; 3]) -> usize {
        g[0] + (self.size[0] - 1) * (g[1] + (self.size[1] - 1) * g[2])
    }

    /// One vertex per cell with corners on both sides, at the mean of the crossings on the
    /// cell's edges: the vertex of each cell (`u32::MAX` for none) and their positions.
    fn cell_vertices(&self) -> (Vec<u32>, Vec<DVec3>) {
        let [nx, ny, nz] = self.size;
        let mut cell_vertex = vec![u32::MAX; (nx - 1) * (ny - 1) * (nz - 1)];
        let mut positions: Vec<DVec3> = Vec::new();
        for k in 0..nz - 1 {
            for j in 0..ny - 1 {
                for i in 0..nx - 1 {
                    let corner = |c: usize| [i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)];
                    let inside = (0..8).filter(|&c| self.inside(corner(c))).count();
                    if inside == 0 || inside == 8 {
                        continue;
                    }
                    let mut sum = DVec3::ZERO;
                    let mut crossings = 0.0;
                    for c in 0..8 {
                        for bit in [1, 2, 4] {
                            if c & bit != 0 {
                                continue;
                            }
                            let (a, b) = (corner(c), corner(c | bit));
                            let (va, vb) = (self.value(a), self.value(b));
                            if (va < 0.0) != (vb < 0.0) {
                                sum += self.point(a).lerp(self.point(b), va / (va - vb));
                                crossings += 1.0;
                            }
                        }
                    }
                    cell_vertex[self.cell_index([i, j, k])] = positions.len() as u32;
                    positions.push(sum / crossings);
                }
            }
        }
        (cell_vertex, positions)
    }

    /// One quad per grid edge the surface crosses, joining the four cells around the edge,
    /// wound counter-clockwise seen from outside.
    fn crossing_quads(&self, cell_vertex: &[u32]) -> Vec<[u32; 4]> {
        let [nx, ny, nz] = self.size;
        let mut quads: Vec<[u32; 4]> = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let g = [i, j, k];
                    for axis in 0..3 {
                        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
                        if g[axis] + 1 >= self.size[axis] || g[b] == 0 || g[c] == 0 {
                            continue;
                        }
                        let mut h = g;
                        h[axis] += 1;
                        let low_inside = self.inside(g);
                        if low_inside == self.inside(h) {
                            continue;
                        }
                        // Cells at (b−1, c−1), (b, c−1), (b, c), (b−1, c): counter-clockwise
                        // about +axis, since axis × b = c.
                        let mut quad = [0u32; 4];
                        for (q, (db, dc)) in
                            [(1, 1), (0, 1), (0, 0), (1, 0)].into_iter().enumerate()
                        {
                            let mut cell = g;
                            cell[b] -= db;
                            cell[c] -= dc;
                            quad[q] = cell_vertex[self.cell_index(cell)];
                        }
                        if !low_inside {
                            // Inside at the far end: the outward normal is −axis.
                            quad.reverse();
                        }
                        quads.push(quad);
                    }
                }
            }
        }
        quads
    }
}

/// The surface of `body` as relaxed quads (see the module docs).
pub(super) fn surface_nets(body: &Body) -> QuadMesh {
    let grid = Grid::sample(body);
    let (cell_vertex, positions) = grid.cell_vertices();
    let quads = grid.crossing_quads(&cell_vertex);
    let positions: Vec<DVec3> = relax(body, positions, &quads)
        .iter()
        .map(|p| p.to_array().map(|x| round_to(x, 5)).into())
        .collect();
    let normals: Vec<DVec3> = positions
        .iter()
        .map(|&p| {
            let normal = body.gradient(p).normalize();
            normal.to_array().map(|x| round_to(x, 6)).into()
        })
        .collect();
    QuadMesh {
        positions,
        normals,
        quads,
    }
}

/// Every vertex onto the surface, then [`RELAXATION_ROUNDS`] times to the mean of its
/// neighbours along quad sides and back onto the surface.
fn relax(body: &Body, mut positions: Vec<DVec3>, quads: &[[u32; 4]]) -> Vec<DVec3> {
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
    for quad in quads {
        for s in 0..4 {
            let (a, b) = (quad[s], quad[(s + 1) % 4]);
            neighbours[a as usize].push(b);
            neighbours[b as usize].push(a);
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
    }
    for p in &mut positions {
        *p = body.project(*p);
    }
    for _ in 0..RELAXATION_ROUNDS {
        positions = neighbours
            .iter()
            .map(|list| {
                let mean = list
                    .iter()
                    .fold(DVec3::ZERO, |sum, &k| sum + positions[k as usize])
                    / list.len() as f64;
                body.project(mean)
            })
            .collect();
    }
    positions
}

impl QuadMesh {
    /// The mesh with each quad split along the diagonal that gives the better triangles: the
    /// default figure.
    pub fn triangulated(&self) -> ObjMesh {
        let positions = &self.positions;
        let faces = self.quads.iter().flat_map(|q| {
            let split_02 = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
            let split_13 = [[q[1], q[2], q[3]], [q[1], q[3], q[0]]];
            let quality = |pair: &[[u32; 3]; 2]| {
                pair.iter()
                    .map(|t| smallest_angle_cosine_complement(t.map(|v| positions[v as usize])))
                    .fold(f64::INFINITY, f64::min)
            };
            if quality(&split_02) >= quality(&split_13) {
                split_02
            } else {
                split_13
            }
        });
        self.mesh_of(faces.map(|t| t.to_vec()))
    }

    /// The mesh with its quads as 4-corner faces (spec §4 fan-triangulates them from their
    /// first corner).
    pub fn polygons(&self) -> ObjMesh {
        self.mesh_of(self.quads.iter().map(|q| q.to_vec()))
    }

    /// An OBJ mesh of these positions and normals with `faces` (`f v//v …`: each vertex its own
    /// normal).
    fn mesh_of(&self, faces: impl Iterator<Item = Vec<u32>>) -> ObjMesh {
        let mut corners = Vec::with_capacity(self.quads.len() * 6);
        let mut face_start = Vec::with_capacity(self.quads.len() * 2 + 1);
        face_start.push(0u32);
        for face in faces {
            for v in face {
                corners.push(Corner {
                    v,
                    vt: None,
                    vn: Some(v),
                });
            }
            face_start.push(corners.len() as u32);
        }
        ObjMesh {
            positions: self.positions.clone(),
            position_extras: Vec::new(),
            texcoords: Vec::new(),
            normals: self.normals.clone(),
            corners,
            face_start,
            passthrough: Vec::new(),
        }
    }
}

/// `1 − cos` of the triangle's smallest angle: larger is better, 0 for a degenerate one.
fn smallest_angle_cosine_complement(corners: [DVec3; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let (a, b, c) = (corners[k], corners[(k + 1) % 3], corners[(k + 2) % 3]);
            let (u, v) = (b - a, c - a);
            let lengths = u.length() * v.length();
            if lengths == 0.0 {
                0.0
            } else {
                1.0 - u.dot(v) / lengths
            }
        })
        .fold(f64::INFINITY, f64::min)
}
