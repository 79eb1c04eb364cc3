//! What the glTF and FBX readers share: the mesh and the [`Character`] laid out primitive after
//! primitive (spec §15's numbering: each primitive's vertices in its own order, the primitives
//! one after another).

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::model::character::{Character, CharacterFormat, OwnSkeleton, Primitive};
use crate::model::mesh::{Corner, ObjMesh};

/// One primitive as a reader found it, in world space at rest (+Y up, metres).
pub struct PrimitiveData {
    pub name: String,
    pub positions: Vec<DVec3>,
    /// One unit normal a vertex, when the file has them.
    pub normals: Option<Vec<DVec3>>,
    /// `TEXCOORD_0` as glTF has it (origin at the top left).
    pub uvs: Option<Vec<[f64; 2]>>,
    /// 0-based into this primitive's vertices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    pub material: Option<u32>,
}

/// How far from the origin a character's vertex may lie at rest, in metres, along any axis:
/// past the Moon, so that a model placed on the Earth (3D Tiles' coordinates, 6.4e6 m) reads,
/// while a node scaled by 1e30, whose vertices would rig for hours (every exact predicate
/// between them and the body's taken to its last expansion), is refused.
pub const MAX_REST_DISTANCE: f64 = 1e9;

/// The mesh and the character, filled one primitive at a time.
pub struct CharacterBuilder {
    pub mesh: ObjMesh,
    pub character: Character,
}

impl CharacterBuilder {
    pub fn new(format: CharacterFormat) -> Self {
        CharacterBuilder {
            mesh: ObjMesh {
                face_start: vec![0],
                ..ObjMesh::default()
            },
            character: Character {
                format,
                mesh_count: 0,
                primitives: Vec::new(),
                materials: Vec::new(),
                textures: Vec::new(),
                samplers: Vec::new(),
                images: Vec::new(),
                skeleton: None,
                dropped: Vec::new(),
            },
        }
    }

    /// Appends a primitive: its vertices after the mesh's, its triangles as faces whose
    /// corners name the vertex's own `vt` and `vn` (OBJ's `v/vt/vn` with all three equal
    /// where the file has UVs and normals). UVs are kept in OBJ's convention, `(u, 1 − v)`.
    pub fn push(&mut self, primitive: PrimitiveData) {
        let mesh = &mut self.mesh;
        let first_vertex = mesh.positions.len() as u32;
        let first_face = mesh.face_count() as u32;
        let first_vt = mesh.texcoords.len() as u32;
        let first_vn = mesh.normals.len() as u32;
        let count = primitive.positions.len() as u32;
        mesh.positions.extend(&primitive.positions);
        let has_uv = primitive.uvs.is_some();
        if let Some(uvs) = &primitive.uvs {
            mesh.texcoords
                .extend(uvs.iter().map(|&[u, v]| vec![u, 1.0 - v]));
        }
        let has_normal = primitive.normals.is_some();
        if let Some(normals) = &primitive.normals {
            mesh.normals.extend(normals);
        }
        mesh.corners.reserve(3 * primitive.triangles.len());
        for triangle in &primitive.triangles {
            for &k in triangle {
                mesh.corners.push(Corner {
                    v: first_vertex + k,
                    vt: has_uv.then_some(first_vt + k),
                    vn: has_normal.then_some(first_vn + k),
                });
            }
            mesh.face_start.push(mesh.corners.len() as u32);
        }
        self.character.primitives.push(Primitive {
            name: primitive.name,
            vertices: first_vertex..first_vertex + count,
            faces: first_face..mesh.face_count() as u32,
            material: primitive.material,
        });
    }

    /// The file's own skeleton as its reader made it: kept, or what was wrong with it among
    /// what is left out (the mesh still reads).
    pub fn set_skeleton(&mut self, read: std::result::Result<Option<OwnSkeleton>, String>) {
        match read {
            Ok(skeleton) => self.character.skeleton = skeleton,
            Err(why) => self.character.dropped.push(why),
        }
    }

    /// The mesh and character, or the error of a file without a triangle, with a vertex beyond
    /// [`MAX_REST_DISTANCE`] or with a position or texture coordinate that is not finite (a
    /// glTF validator's error; ufbx reads an FBX's NaN as it is).
    pub fn finish(self, path: &Path) -> Result<(ObjMesh, Character)> {
        let of = |v: usize| {
            (self.character.primitives.iter())
                .find(|p| p.vertices.contains(&(v as u32)))
                .map_or(String::new(), |p| format!(" (of {:?})", p.name))
        };
        let mesh = &self.mesh;
        let misplaced = |p: &DVec3| !p.is_finite() || p.abs().max_element() > MAX_REST_DISTANCE;
        if let Some((v, p)) = (mesh.positions.iter().enumerate()).find(|(_, p)| misplaced(p)) {
            let far = p.abs().max_element();
            let why = if p.is_finite() {
                format!("lies {far:.1e} m from the origin at rest, beyond ±{MAX_REST_DISTANCE:e} m (a node's transform that flings it?)")
            } else {
                format!(
                    "has a position that is not finite at rest ({}, {}, {})",
                    p.x, p.y, p.z
                )
            };
            return Err(Error::input(
                path,
                format!("vertex {}{} {why}", v + 1, of(v)),
            ));
        }
        let uv_not_finite = |c: &&Corner| {
            c.vt.is_some_and(|t| !mesh.texcoords[t as usize].iter().all(|x| x.is_finite()))
        };
        if let Some(c) = mesh.corners.iter().find(uv_not_finite) {
            let uv = &mesh.texcoords[c.vt.unwrap_or_default() as usize];
            let nan = uv.iter().any(|x| x.is_nan());
            return Err(Error::input(
                path,
                format!(
                    "vertex {}{} has a texture coordinate that is not finite ({})",
                    c.v + 1,
                    of(c.v as usize),
                    if nan { "NaN" } else { "an infinity" }
                ),
            ));
        }
        if self.mesh.face_count() == 0 {
            let left_out = match self.character.dropped.first() {
                Some(what) => format!(" (left out: {what})"),
                None => String::new(),
            };
            return Err(Error::input(
                path,
                format!("expected a mesh with triangles, found none{left_out}"),
            ));
        }
        Ok((self.mesh, self.character))
    }
}

/// `n` at unit length; +Y for a normal of no length or not finite (as §6's rest normals).
pub fn unit(n: DVec3) -> DVec3 {
    let length = n.length();
    if length > 0.0 && length.is_finite() {
        n / length
    } else {
        DVec3::Y
    }
}
