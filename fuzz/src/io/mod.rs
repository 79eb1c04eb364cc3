//! The main crate's `src/io` readers and what they use (see `../lib.rs`).
#[path = "../../../src/io/bvh.rs"]
pub mod bvh;
#[path = "../../../src/io/numfmt.rs"]
pub mod numfmt;
#[path = "../../../src/io/obj.rs"]
pub mod obj;
#[path = "../../../src/io/text.rs"]
pub mod text;
