//! The rigged, animated figure as glTF 2.0 (spec §12): `--gltf FILE.glb|FILE.gltf` and the
//! viewer's key `g`. What comes in is a [`RiggedFigure`] (mesh, skeleton, motion, W); what
//! goes out is one GLB file (JSON chunk + one BIN chunk) or a `.gltf` JSON file with its
//! `.bin` beside it.
//!
//! - Nodes (`document.rs`): glTF node n is BVH node n of §2 (End Sites too, named `NAME_end`),
//!   its OFFSET as `translation`; the mesh node comes after them, a root of its own. Several
//!   BVH ROOTs hang under one more node without a transform.
//! - Mesh (`mesh.rs`): one primitive (an OBJ) or one for each primitive a character was read
//!   with (§15), the triangles of §4, positions and rest normals in f32, `TEXCOORD_0` only
//!   where every vertex has exactly one texture coordinate; a character's materials, textures,
//!   samplers and images (`looks.rs`), the images embedded in the buffer.
//! - Skin (`skin.rs`): the joints are the nodes at the parent end of a bone, the weights of a
//!   joint's bones added up; each vertex keeps the joints and weights of
//!   [`RiggedFigure::influences`] (chosen by `skinning::influences` to reproduce the full
//!   weights' skinning), in sets of four ([`joint_weights`]).
//! - Animation (`animation.rs`): one, keys at `k × Frame Time` from §3's local transforms.
//!
//! Below them: the JSON objects (`json.rs`), the binary buffer and its accessors (`buffer.rs`),
//! the GLB and `.gltf` containers (`container.rs`) and the files written (`file.rs`).

use glam::DVec3;

use crate::model::character::Character;
use crate::model::mesh::ObjMesh;
use crate::model::motion::Bvh;
use crate::model::skeleton::Skeleton;
use crate::skinning::influences::Reduced;

mod animation;
mod buffer;
mod container;
mod document;
mod file;
mod json;
mod looks;
mod mesh;
mod skin;

pub use container::GltfAsset;
pub use document::Limit;
pub use document::{build_gltf, node_names};
pub use file::{viewer_gltf_path, write_gltf, GltfForm};
pub use skin::{joint_weights, skin_joints, JointWeights};

/// What the export reads: the model as read, what was derived from it once for drawing (the
/// rest normals, the fan triangles of §4), and the rig's weights reduced to the joints each
/// vertex keeps.
#[derive(Clone, Copy)]
pub struct RiggedFigure<'a> {
    pub mesh: &'a ObjMesh,
    /// A glTF's or FBX's primitives, materials and images (spec §15), given back whole.
    pub character: Option<&'a Character>,
    pub bvh: &'a Bvh,
    pub skeleton: &'a Skeleton,
    /// One unit normal per vertex in the rest pose.
    pub rest_normals: &'a [DVec3],
    /// Fan-triangulated faces (0-based vertex indices).
    pub triangles: &'a [[u32; 3]],
    /// The joints and weights each vertex keeps (spec §12: chosen to reproduce linear blend
    /// skinning with the full weights over the motion).
    pub influences: &'a Reduced,
}
