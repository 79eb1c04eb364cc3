//! The readers of the main crate, compiled into the fuzz crate under the main crate's name, so
//! the targets call `personviewer::obj::parse_obj` and `personviewer::bvh::parse_bvh` exactly.
//!
//! Why not a path dependency on `..`: that would build the whole viewer (ash, winit, faer,
//! gpu-allocator and shaderc's C++ from source) with the sanitizer, about half an hour on the
//! shared 2-core machine, to fuzz five files that use only glam. These are the same source files
//! (`#[path]`), not copies; if a reader starts to use another module of the crate, add it here.
#![allow(dead_code)]

#[path = "../../src/bvh.rs"]
pub mod bvh;
#[path = "../../src/error.rs"]
pub mod error;
#[path = "../../src/numfmt.rs"]
pub mod numfmt;
#[path = "../../src/obj.rs"]
pub mod obj;
#[path = "../../src/skeleton.rs"]
pub mod skeleton;
#[path = "../../src/text.rs"]
pub mod text;
