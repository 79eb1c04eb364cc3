//! personviewer: rigs a person mesh (OBJ) to a skeleton with motion (BVH) — the skin
//! attachment weights of SPEC §4 — and plays the motion with smooth skinning (§7), drawn with
//! Vulkan.
//!
//! Data flows one way, one folder per stage:
//!
//! | stage | in | out |
//! | --- | --- | --- |
//! | [`io`] | OBJ and BVH text | the model (and its text form, for the writers) |
//! | [`model`] | what the readers found | mesh, motion, skeleton (rest pose, bones, transforms) |
//! | [`fit`] | mesh, and a skeleton not made for it (`--fit`) | the skeleton fitted inside the mesh, its motion retargeted (§13) |
//! | [`rig`] | mesh and skeleton | S, C, h, L and W of §4 |
//! | [`skinning`] | rest pose, W, one frame's bone transforms | that frame's vertices |
//! | [`render`] | vertices, triangles, edges, camera matrices | pictures (window or offscreen) |
//! | [`export`] | model and rig | the §5 files, the glTF of §12 |
//!
//! Each stage imports only the stages above it in the table ([`export`] only those up to
//! [`rig`]). [`app`] puts the stages together for the command line: loading a scene, the viewer
//! window, `--render`, `--pose-out`, `--write`, `--gltf`. [`figure`] makes the default figure
//! the README runs. Nothing before [`render`] knows Vulkan; [`render`] knows nothing of OBJ or
//! BVH.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod app;
pub mod error;
pub mod export;
pub mod figure;
pub mod fit;
pub mod io;
pub mod model;
pub mod render;
pub mod rig;
pub mod skinning;
