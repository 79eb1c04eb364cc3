//! The main crate's `src/model` types the readers build (see `../lib.rs`).
#[path = "../../../src/model/character.rs"]
pub mod character;
#[path = "../../../src/model/mesh.rs"]
pub mod mesh;
#[path = "../../../src/model/motion.rs"]
pub mod motion;
#[path = "../../../src/model/skeleton.rs"]
pub mod skeleton;
