//! Files in and out. In: OBJ and BVH text ([`obj`], [`bvh`], both on [`text`]'s line reading
//! and number parsing), turned into the [`crate::model`] types with every error naming the
//! file and line (SPEC §8). Out: the files of SPEC §5 ([`outputs`]: meshout.obj,
//! motionout.bvh and the rig's S, C, h, L, W), each written atomically, with floats in the
//! shortest text that reads back to the same bits ([`numfmt`]).

pub mod bvh;
pub mod gltf;
pub mod numfmt;
pub mod obj;
pub mod outputs;
pub mod text;
