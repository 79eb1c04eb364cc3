//! The model: what the files say, in the program's terms. [`mesh`] (vertices, faces and what
//! derives from them: triangles, edges, rest normals), [`motion`] (the BVH's nodes, channels
//! and frames), [`character`] (a glTF's or FBX's primitives, materials, images and own
//! skeleton) and [`skeleton`] (bones, rest pose and the transforms of §3). In: the readers'
//! values from [`crate::io`]; out: what the rig, the skinning and the camera read.

pub mod character;
pub mod mesh;
pub mod motion;
pub mod skeleton;
