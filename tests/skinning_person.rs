//! Skinning on the project's own figure (spec §3, §7): the default figure (assets/) rigged to
//! its marching motion. `b` is checked against a plain dense reference (every bone, full W),
//! the render path (f32) against the f64 path for all three methods, and the rest pose against
//! the input mesh (the checks: tests/skinning_check; person-small: tests/course/skinning.rs).

mod common;
mod skinning_check;

use std::path::Path;
use std::sync::OnceLock;

use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::skinning::Skinning;

const MESH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

/// Frames spread over the motion (480 frames): the start, each quarter, the last.
const FRAMES: [usize; 5] = [0, 120, 240, 360, 479];

fn scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| {
        load_scene(
            Path::new(MESH),
            Path::new(MOTION),
            &Reporter { quiet: true },
        )
        .expect("the default figure loads and rigs")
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
        "the default figure",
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
        "the default figure",
    );
}

#[test]
fn the_three_methods_differ_only_where_bones_blend() {
    // Frame 60: a knee lifted and the elbows bent (the march's first quarter).
    skinning_check::the_three_methods_differ_only_where_bones_blend(
        scene(),
        skinning(),
        60,
        "the default figure",
    );
}
