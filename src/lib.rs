//! personviewer: rigs a person mesh (OBJ) to a skeleton with motion (BVH) — the skin
//! attachment weights of spec §4 — and plays the motion with smooth skinning (§7), drawn with
//! Vulkan.
//!
//! Data flows one way, one folder per stage:
//!
//! | stage | in | out |
//! | --- | --- | --- |
//! | [`model`] | what the readers found | the types every stage shares: mesh, motion, skeleton (rest pose, bones, transforms) |
//! | [`io`] | OBJ and BVH text | the model (and its text form, for the writers) |
//! | [`fit`] | mesh, and a skeleton not made for it (`--fit`) | the skeleton fitted inside the mesh, its motion retargeted (§13) |
//! | [`rig`] | mesh and skeleton | S, C, h, L and W of §4 |
//! | [`skinning`] | rest pose, W, one frame's bone transforms | that frame's vertices; the few joints a vertex that reproduce W's skinning (§12) |
//! | [`render`] | vertices, triangles, edges, camera matrices | pictures (window or offscreen) |
//! | [`export`] | model, rig and the reduced joints | the §5 files, the glTF of §12 |
//!
//! Each stage imports only the stages above it in the table ([`export`] none of [`render`]).
//! [`app`] puts the stages together for the command line: loading a scene, the viewer window,
//! `--render`, `--pose-out`, `--write`, `--gltf`. [`figure`] makes the default figure the
//! README runs (the unit tests of the fitting and of the joints' reduction use it too). Nothing before [`render`] knows Vulkan;
//! [`render`] knows nothing of OBJ or BVH.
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
