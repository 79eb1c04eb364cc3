//! Skinning on the course figures (spec §3, §7, §9): person-small rigged to rundive against the
//! dense reference, the render path against the f64 path, the rest pose against the input; and
//! `--pose-out` on person-tiny + rundive (427 frames: 0 to 426). tests/skinning_person.rs and
//! tests/skinning_pose_out.rs run the same checks on the project's own figure.

use std::path::Path;
use std::sync::OnceLock;

use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::skinning::Skinning;

use crate::common::TempDir;
use crate::data::{MESH_SMALL, MESH_TINY, MOTION};
use crate::skinning_check;

/// Frames spread over the motion: start, run, take-off, dive, last.
const FRAMES: [usize; 5] = [0, 100, 213, 350, 426];

fn scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| {
        load_scene(
            Path::new(MESH_SMALL),
            Path::new(MOTION),
            &Reporter { quiet: true },
        )
        .expect("person-small and rundive load and rig")
    })
}

fn skinning() -> &'static Skinning {
    static SKINNING: OnceLock<Skinning> = OnceLock::new();
    SKINNING.get_or_init(|| scene().skinning())
}

#[test]
fn weights_are_pruned_rows_that_sum_to_one_heaviest_first() {
    skinning_check::weights_are_pruned_rows_that_sum_to_one_heaviest_first(
        scene(),
        skinning(),
        "person-small",
    );
}

#[test]
fn linear_agrees_with_a_dense_reference_at_several_frames() {
    skinning_check::linear_agrees_with_a_dense_reference_at_several_frames(
        scene(),
        skinning(),
        &FRAMES,
    );
}

#[test]
fn rest_pose_gives_the_input_mesh_back_under_all_three() {
    skinning_check::rest_pose_gives_the_input_mesh_back_under_all_three(scene(), skinning());
}

#[test]
fn render_path_agrees_with_the_f64_path_for_all_three() {
    skinning_check::render_path_agrees_with_the_f64_path_for_all_three(
        scene(),
        skinning(),
        &FRAMES,
        "person-small",
    );
}

#[test]
fn the_three_methods_differ_only_where_bones_blend() {
    skinning_check::the_three_methods_differ_only_where_bones_blend(
        scene(),
        skinning(),
        213,
        "person-small",
    );
}

#[test]
fn pose_out_writes_the_mesh_skinned_at_the_frame() {
    let dir = TempDir::new("course-pose-out");
    skinning_check::pose_out_writes_the_mesh_skinned_at_the_frame(
        Path::new(MESH_TINY),
        Path::new(MOTION),
        300,
        &dir.0,
    );
}

#[test]
fn pose_out_refuses_a_frame_past_the_end_of_the_motion() {
    // rundive has 427 frames: 0 to 426; person-tiny has two blind pieces, which the rig notes.
    let dir = TempDir::new("course-pose-out-range");
    skinning_check::pose_out_refuses_a_frame_past_the_end_of_the_motion(
        Path::new(MESH_TINY),
        Path::new(MOTION),
        427,
        &dir.0,
    );
}
