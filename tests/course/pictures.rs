//! `--render` on the course figures (spec §6, §8, §11): person-tiny's rest pose against its
//! reference images (tests/reference/tiny-rest-*.png), person-small + rundive framed in every
//! tenth of its 427 frames (it travels about 60 units while 15 tall), and rundive's frames
//! beyond 426 refused before person-tiny's rig. tests/render_headless.rs runs the same checks
//! on the project's own figure.

use crate::data::{MESH_SMALL, MESH_TINY, MOTION};
use crate::render_check::{
    check_every_frame_is_framed, check_frames_beyond_the_motion_are_refused, check_rest_solid,
    check_rest_wire, Figure,
};

const TINY: Figure = Figure {
    name: "tiny",
    mesh: MESH_TINY,
    motion: MOTION,
};

#[test]
fn rest_pose_solid_matches_the_reference_and_is_shaded() {
    check_rest_solid(&TINY);
}

#[test]
fn rest_pose_wire_matches_the_reference_and_is_lines() {
    check_rest_wire(&TINY);
}

#[test]
fn every_frame_of_the_motion_is_framed() {
    check_every_frame_is_framed(MESH_SMALL, MOTION, 427, 10);
}

#[test]
fn frames_beyond_the_motion_are_refused() {
    check_frames_beyond_the_motion_are_refused(MESH_TINY, MOTION, 427);
}
