//! `--pose-out FILE.obj --frame N --skin METHOD` (spec §9), run as a user runs it, on the
//! project's own figure: the file reads back as the same mesh (vertex count, faces) with the
//! skinned positions and normals of the library's f64 path; a frame past the end is refused
//! before the rig. (The checks: tests/skinning_check; person-tiny: tests/course/skinning.rs.)

mod common;
mod skinning_check;

use std::path::Path;

use common::{write_figure, TempDir};
use personviewer::figure::variants::{TextStyle, Variant};

const MESH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

#[test]
fn pose_out_writes_the_mesh_skinned_at_the_frame() {
    let dir = TempDir::new("pose-out");
    skinning_check::pose_out_writes_the_mesh_skinned_at_the_frame(
        Path::new(MESH),
        Path::new(MOTION),
        300,
        &dir.0,
    );
}

#[test]
fn pose_out_refuses_a_frame_past_the_end_of_the_motion() {
    // The figure with a piece that sees no bone, whose note the rig would print first if the
    // frame were checked after it; its motion's frame count read from the text.
    let files = TempDir::new("pose-out-range-input");
    let blind = Variant {
        blind_piece: true,
        ..Variant::default()
    };
    let (mesh, motion) = write_figure(&files.0, "blind", blind, TextStyle::default());
    let frames = common::frames_line(&motion);
    let dir = TempDir::new("pose-out-range");
    skinning_check::pose_out_refuses_a_frame_past_the_end_of_the_motion(
        &mesh, &motion, frames, &dir.0,
    );
}
