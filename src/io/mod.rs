//! The readers: OBJ and BVH text ([`obj`], [`bvh`], both on [`text`]'s line reading and
//! number parsing), and the characters of spec §15 ([`gltf`], [`fbx`], laid out by
//! [`character`], which also picks the reader by the file's name), turned into the [`crate::model`] types with every error naming the file
//! and line (spec §8). Each reader has its writer beside it, the same model back as text with
//! floats in the shortest form that reads back to the same bits ([`numfmt`]); the files of
//! spec §5 are put together and written by the export stage (`src/export/`).

pub mod bvh;
pub mod character;
pub mod fbx;
pub mod gltf;
pub mod numfmt;
pub mod obj;
pub mod text;
