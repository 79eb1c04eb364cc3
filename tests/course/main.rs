//! The course-data suite (spec §10): tests on the real course files in `../shared/data`, which
//! are not the project's to ship. Built only with the `course-data` feature, which `make test`
//! turns on whenever that folder holds the files; each property tested here also has a test on
//! the project's own data in the main suite.

#[path = "../common/mod.rs"]
mod common;
#[path = "../files_check/mod.rs"]
mod files_check;
#[path = "../fit_check/mod.rs"]
mod fit_check;
#[path = "../gltf_check/mod.rs"]
mod gltf_check;
#[path = "../picture/mod.rs"]
mod picture;
#[path = "../reference_rig/mod.rs"]
mod reference_rig;
#[path = "../render_check/mod.rs"]
mod render_check;
#[path = "../skinning_check/mod.rs"]
mod skinning_check;
#[path = "../weights_checks/mod.rs"]
mod weights_checks;

mod data;

mod bad_input;
mod exact;
mod files;
mod fit;
mod gltf;
mod pictures;
mod readers;
mod rig;
mod skinning;
mod weights;
mod weights_robust;
