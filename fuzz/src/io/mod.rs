//! The main crate's `src/io` readers and what they use (see `../lib.rs`).
#[path = "../../../src/io/bvh.rs"]
pub mod bvh;
#[path = "../../../src/io/character.rs"]
pub mod character;
#[path = "../../../src/io/fbx.rs"]
pub mod fbx;
#[path = "../../../src/io/gltf/mod.rs"]
pub mod gltf;
#[path = "../../../src/io/numfmt.rs"]
pub mod numfmt;
#[path = "../../../src/io/obj.rs"]
pub mod obj;
#[path = "../../../src/io/text.rs"]
pub mod text;
