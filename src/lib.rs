//! personviewer: rigs a person mesh (OBJ) to a skeleton with motion (BVH) — skin attachment
//! weights as SPEC §4 — and plays the motion with smooth skinning (§7), drawn with Vulkan.
//!
//! Data flows one way: files ([`obj`], [`bvh`]) → model ([`skeleton`]) → rig ([`rig`]) →
//! skinning ([`skinning`]) → frame data ([`frame`]) → renderer ([`render`]). Nothing below the
//! renderer knows Vulkan; the renderer knows nothing of OBJ or BVH.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod bvh;
pub mod camera;
pub mod cli;
pub mod error;
pub mod exact;
pub mod figure;
pub mod frame;
pub mod headless;
pub mod numfmt;
pub mod obj;
pub mod occlusion;
pub mod outputs;
pub mod pose;
pub mod render;
pub mod rig;
pub mod scene;
pub mod skeleton;
pub mod skinning;
pub mod text;
pub mod viewer;
