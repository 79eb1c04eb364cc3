//! The readers of the main crate, compiled into the fuzz crate under the main crate's name and
//! module paths, so the targets call `personviewer::io::obj::parse_obj` and
//! `personviewer::io::bvh::parse_bvh` exactly.
//!
//! Why not a path dependency on `..`: that would build the whole viewer (ash, winit, faer,
//! gpu-allocator and shaderc's C++ from source) with the sanitizer, about half an hour on the
//! shared 2-core machine, to fuzz a few files that use only glam. These are the same source
//! files (`#[path]`), not copies; if a reader starts to use another module of the crate, add it
//! here. (Each folder's `mod.rs` names the files of the same folder of the main crate.)
#![allow(dead_code)]

#[path = "../../src/error.rs"]
pub mod error;

pub mod io;
pub mod model;
