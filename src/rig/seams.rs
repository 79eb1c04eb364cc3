//! Seams (spec §15): a glTF or FBX splits one point of the surface into several vertices
//! along UV seams and hard edges, where an OBJ shares its `v` line. For those formats the rig
//! treats the vertices at one position as one point: it is computed on the joined surface —
//! one vertex a point, the faces on the points — so the pieces of §4 are counted over it, and
//! every vertex then takes its point's S, C, h and row of W. No crack can open at a seam: the
//! vertices of a point are skinned with the same weights from the same position. In L (and
//! L.out) the vertices of a point are adjacent to each other and to every vertex of the
//! points next to theirs.

use std::collections::HashMap;

use glam::DVec3;

use super::{rig_from_parts, Attachment, BeforeWeights, BoneSets, Laplacian, Rig};
use crate::error::Error;
use crate::model::mesh::{Corner, ObjMesh};
use crate::model::skeleton::Skeleton;

/// S, C, h and L with a row for every vertex.
struct ExpandedBefore {
    closest: BoneSets,
    visible: BoneSets,
    heat: Vec<f64>,
    laplacian: Laplacian,
}

/// Which point each vertex lies at.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Seams {
    /// Per vertex: its point (0-based, numbered by first vertex).
    pub point_of: Vec<u32>,
    /// Per point: its vertices, ascending; the first is the point's representative.
    point_start: Vec<u32>,
    point_vertices: Vec<u32>,
}

impl Seams {
    /// The points of `positions` (bit-identical positions, −0 as +0, are one point); `None`
    /// when every vertex has a position of its own.
    pub fn of(positions: &[DVec3]) -> Option<Seams> {
        let key = |p: DVec3| (p + DVec3::ZERO).to_array().map(f64::to_bits);
        let mut points: HashMap<[u64; 3], u32> = HashMap::with_capacity(positions.len());
        let point_of: Vec<u32> = positions
            .iter()
            .map(|&p| {
                let next = points.len() as u32;
                *points.entry(key(p)).or_insert(next)
            })
            .collect();
        let count = points.len();
        if count == positions.len() {
            return None;
        }
        let mut point_start = vec![0u32; count + 1];
        for &p in &point_of {
            point_start[p as usize + 1] += 1;
        }
        for p in 0..count {
            point_start[p + 1] += point_start[p];
        }
        let mut fill = point_start[..count].to_vec();
        let mut point_vertices = vec![0u32; positions.len()];
        for (v, &p) in point_of.iter().enumerate() {
            point_vertices[fill[p as usize] as usize] = v as u32;
            fill[p as usize] += 1;
        }
        Some(Seams {
            point_of,
            point_start,
            point_vertices,
        })
    }

    pub fn point_count(&self) -> usize {
        self.point_start.len() - 1
    }

    /// The vertices at point `p`, ascending.
    pub fn vertices(&self, p: usize) -> &[u32] {
        &self.point_vertices[self.point_start[p] as usize..self.point_start[p + 1] as usize]
    }

    /// The joined surface: one vertex a point (at its position), every face on the points.
    pub fn joined_mesh(&self, mesh: &ObjMesh) -> ObjMesh {
        let positions = (0..self.point_count())
            .map(|p| mesh.positions[self.vertices(p)[0] as usize])
            .collect();
        let corners = mesh
            .corners
            .iter()
            .map(|c| Corner {
                v: self.point_of[c.v as usize],
                vt: None,
                vn: None,
            })
            .collect();
        ObjMesh {
            positions,
            corners,
            face_start: mesh.face_start.clone(),
            ..ObjMesh::default()
        }
    }

    /// The rig of `mesh` on its joined surface, each vertex given its point's rows.
    pub fn rig(
        &self,
        mesh: &ObjMesh,
        skeleton: &Skeleton,
        attachment: Attachment,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Rig, Error> {
        self.rig_beside(mesh, skeleton, attachment, progress, |_| ())
            .map(|(rig, ())| rig)
    }

    /// [`Seams::rig`] with `beside` run on the vertices' S, C, h and L as soon as the joined
    /// surface's are known (as [`super::rig_beside`] does).
    pub fn rig_beside<R: Send>(
        &self,
        mesh: &ObjMesh,
        skeleton: &Skeleton,
        attachment: Attachment,
        progress: &mut dyn FnMut(&str),
        beside: impl FnOnce(BeforeWeights<'_>) -> R + Send,
    ) -> Result<(Rig, R), Error> {
        let joined = self.joined_mesh(mesh);
        let (rig, (before, result)) = rig_from_parts(
            &joined,
            None,
            None,
            skeleton,
            attachment,
            progress,
            |before| {
                // S, C, h and L of the vertices, made once: for `beside` here, and for the
                // rig after the solve (which does not change them).
                let before = ExpandedBefore {
                    closest: self.bone_sets(before.closest),
                    visible: self.bone_sets(before.visible),
                    heat: self.per_vertex(before.heat),
                    laplacian: self.laplacian(before.laplacian),
                };
                let result = beside(BeforeWeights {
                    vertex_count: self.point_of.len(),
                    closest: &before.closest,
                    visible: &before.visible,
                    heat: &before.heat,
                    laplacian: &before.laplacian,
                });
                (before, result)
            },
        )?;
        Ok((self.expanded(rig, before), result))
    }

    fn per_vertex<T: Copy>(&self, per_point: &[T]) -> Vec<T> {
        self.point_of
            .iter()
            .map(|&p| per_point[p as usize])
            .collect()
    }

    fn bone_sets(&self, per_point: &BoneSets) -> BoneSets {
        let mut start = Vec::with_capacity(self.point_of.len() + 1);
        start.push(0u32);
        let mut bones = Vec::with_capacity(per_point.bones.len());
        for &p in &self.point_of {
            bones.extend_from_slice(per_point.row(p as usize));
            start.push(bones.len() as u32);
        }
        BoneSets { start, bones }
    }

    /// L over the vertices: the vertices of a point adjacent to each other and to every
    /// vertex of each point adjacent to theirs.
    fn laplacian(&self, joined: &Laplacian) -> Laplacian {
        let mut edges = Vec::new();
        for p in 0..self.point_count() {
            let here = self.vertices(p);
            for (k, &a) in here.iter().enumerate() {
                for &b in &here[k + 1..] {
                    edges.push([a, b]);
                }
            }
            for (q, _) in joined.row(p).filter(|&(q, _)| q as usize > p) {
                for &a in here {
                    for &b in self.vertices(q as usize) {
                        edges.push([a.min(b), a.max(b)]);
                    }
                }
            }
        }
        edges.sort_unstable();
        Laplacian::from_edges(self.point_of.len(), &edges)
    }

    /// The joined surface's rig with a row for every vertex (S, C, h and L already expanded).
    fn expanded(&self, rig: Rig, before: ExpandedBefore) -> Rig {
        let points = rig.vertex_count;
        let vertex_count = self.point_of.len();
        let mut weights = vec![0.0; vertex_count * rig.bone_count];
        for (column, joined) in weights
            .chunks_exact_mut(vertex_count)
            .zip(rig.weights.chunks_exact(points))
        {
            for (w, &p) in column.iter_mut().zip(&self.point_of) {
                *w = joined[p as usize];
            }
        }
        let fallback = self.per_vertex(&rig.fallback);
        let far_visible = self.per_vertex(&rig.far_visible);
        Rig {
            vertex_count,
            bone_count: rig.bone_count,
            closest: before.closest,
            visible: before.visible,
            heat: before.heat,
            laplacian: before.laplacian,
            weights,
            fallback_components: rig.fallback_components,
            fallback_vertices: fallback.iter().filter(|&&f| f).count(),
            fallback,
            far_visible,
            timings: rig.timings,
        }
    }
}
