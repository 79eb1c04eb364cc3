//! The mesh: vertices in the order of their `v` lines (spec §2: nothing renumbered, merged or
//! split), texture coordinates, normals and faces with their index structure, as read from an
//! OBJ file by [`crate::io::obj`]; and what the later stages derive from it: the
//! fan-triangulated faces (§4), every edge once (the adjacency of §4 and the wire frame of §6)
//! and one rest normal per vertex.

use glam::DVec3;

/// One corner of a face: 0-based indices into the mesh's `v`, `vt` and `vn` lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Corner {
    pub v: u32,
    pub vt: Option<u32>,
    pub vn: Option<u32>,
}

/// A statement we keep but do not interpret (`o`, `g`, `s`, `usemtl`, `mtllib`, `l`, …), with
/// the number of faces that came before it, so the writer puts it back in place.
#[derive(Clone, Debug, PartialEq)]
pub struct Passthrough {
    pub faces_before: usize,
    pub text: String,
}

/// A mesh as read from an OBJ file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjMesh {
    /// `v` lines, in file order (vertex i is `positions[i - 1]`).
    pub positions: Vec<DVec3>,
    /// Extra numbers after x y z on a `v` line (w, or r g b colours): (vertex index, numbers).
    pub position_extras: Vec<(u32, Vec<f64>)>,
    /// `vt` lines: up to three numbers each.
    pub texcoords: Vec<Vec<f64>>,
    /// `vn` lines, in file order.
    pub normals: Vec<DVec3>,
    /// All face corners, face after face; face f is `corners[face_start[f]..face_start[f + 1]]`.
    pub corners: Vec<Corner>,
    /// Start of each face in `corners`, plus one final entry equal to `corners.len()`.
    pub face_start: Vec<u32>,
    /// Group, object, smoothing and material statements, kept for the writer.
    pub passthrough: Vec<Passthrough>,
}

impl ObjMesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn face_count(&self) -> usize {
        self.face_start.len().saturating_sub(1)
    }

    /// The corners of face `f` (0-based).
    pub fn face(&self, f: usize) -> &[Corner] {
        &self.corners[self.face_start[f] as usize..self.face_start[f + 1] as usize]
    }

    pub fn faces(&self) -> impl Iterator<Item = &[Corner]> + '_ {
        (0..self.face_count()).map(move |f| self.face(f))
    }

    /// Triangles (0-based vertex indices) of every face, polygons fan-triangulated from their
    /// first corner (spec §4).
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let mut triangles =
            Vec::with_capacity(self.corners.len().saturating_sub(2 * self.face_count()));
        triangles.extend(self.fan_triangles());
        triangles
    }

    /// [`ObjMesh::triangles`] one at a time, for a pass that needs no list of them.
    pub fn fan_triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.faces().flat_map(|face| {
            (1..face.len() - 1).map(move |k| [face[0].v, face[k].v, face[k + 1].v])
        })
    }

    /// Every mesh edge once (0-based vertex pairs, smaller index first, sorted): the sides of
    /// each face polygon. This is the adjacency A of spec §4 and the wire frame of §6.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        // Bucketed by the smaller end (a counting sort), then each short bucket sorted and
        // deduplicated: the same sorted list as sorting all (a, b) pairs, without the general
        // sort that was a tenth of the rig of a 100 000-vertex mesh.
        let sides = || {
            self.faces().flat_map(|face| {
                (0..face.len()).filter_map(move |k| {
                    let (a, b) = (face[k].v, face[(k + 1) % face.len()].v);
                    (a != b).then(|| [a.min(b), a.max(b)])
                })
            })
        };
        let n = self.positions.len();
        let mut bucket_start = vec![0u32; n + 1];
        for [a, _] in sides() {
            bucket_start[a as usize + 1] += 1;
        }
        for a in 0..n {
            bucket_start[a + 1] += bucket_start[a];
        }
        let mut fill = bucket_start[..n].to_vec();
        let mut larger = vec![0u32; bucket_start[n] as usize];
        for [a, b] in sides() {
            larger[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
        }
        drop(fill);
        let mut edges = Vec::with_capacity(larger.len() / 2 + 1);
        for a in 0..n {
            let bucket = &mut larger[bucket_start[a] as usize..bucket_start[a + 1] as usize];
            bucket.sort_unstable();
            let mut previous = None;
            for &b in bucket.iter() {
                if previous != Some(b) {
                    edges.push([a as u32, b]);
                    previous = Some(b);
                }
            }
        }
        edges
    }

    /// One normal per vertex, for shading and skinning: the `vn` of the first face corner that
    /// uses the vertex with a normal; otherwise the area-weighted normal of its triangles; for a
    /// vertex in no face, +Y. The result is unit length.
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let n = self.positions.len();
        let mut normals = vec![DVec3::ZERO; n];
        let mut from_file = vec![false; n];
        for c in &self.corners {
            if let Some(vn) = c.vn {
                let v = c.v as usize;
                if !from_file[v] {
                    from_file[v] = true;
                    normals[v] = self.normals[vn as usize];
                }
            }
        }
        // Usually every vertex has its `vn` and the area pass has nothing to add.
        let area_normals_needed = from_file.iter().any(|&f| !f);
        for [a, b, c] in self.fan_triangles().filter(|_| area_normals_needed) {
            let (pa, pb, pc) = (
                self.positions[a as usize],
                self.positions[b as usize],
                self.positions[c as usize],
            );
            // Twice the triangle's area along its normal: larger triangles weigh more.
            let area_normal = (pb - pa).cross(pc - pa);
            for v in [a, b, c] {
                if !from_file[v as usize] {
                    normals[v as usize] += area_normal;
                }
            }
        }
        for normal in &mut normals {
            let length = normal.length();
            *normal = if length > 0.0 && length.is_finite() {
                *normal / length
            } else {
                DVec3::Y
            };
        }
        normals
    }
}
