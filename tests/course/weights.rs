//! The weight and visibility pictures of spec §11 on the course data (person-tiny + rundive
//! from `../shared/data`): the left and the right forearm's pictures, person-tiny's two blind
//! pieces (its eyebrows) and the other vertices that see no bone in the visibility pictures,
//! and a bad `--bone` refused in one line before the rig. A module of the course-data suite
//! (`tests/course/main.rs`); the checks themselves are shared with the default figure's
//! `tests/weights_view.rs`.

use std::process::Command;

use crate::common::one_line_failure;
use crate::data::{MESH_SMALL, MESH_TINY, MOTION};
use crate::picture::{scratch_dir, BINARY};
use crate::weights_checks::{
    check_forearm_pictures, check_visibility_pictures, class_of, load, Class,
};
use personviewer::app::colouring::VisibilityCounts;
use personviewer::rig::connected_components;

#[test]
fn person_tiny_forearms_are_at_the_top_of_the_ramp_in_their_own_picture_and_at_the_bottom_in_the_other(
) {
    let dir = scratch_dir("course-weights-forearms");
    // The camera frames the whole run: the figure is small, so the picture is large.
    check_forearm_pictures(MESH_TINY, MOTION, &dir, (2400, 1800));
}

#[test]
fn person_tiny_visibility_pictures_colour_its_blind_pieces_and_nothing_else() {
    let dir = scratch_dir("course-weights-visibility");
    let scene = load(MESH_TINY, MOTION);
    // h.out has 27 zeros; 6 of those vertices make up the two blind pieces (the eyebrows).
    let v = scene.mesh.positions.len();
    let classes: Vec<Class> = (0..v).map(|i| class_of(&scene, i)).collect();
    let count = |c: Class| classes.iter().filter(|&&k| k == c).count();
    assert_eq!(
        (count(Class::SeesNoBone), count(Class::Fallback)),
        (21, 6),
        "person-tiny: 27 vertices with h = 0, 6 of them in its 2 blind pieces"
    );
    assert_eq!(
        scene.rig.fallback_components, 2,
        "person-tiny's two blind pieces"
    );
    assert_eq!(
        count(Class::SeesOnlyFarBones),
        3,
        "person-tiny: 3 vertices see only bones past 10 % of the height beyond their closest (spec §16)"
    );
    let seen = check_visibility_pictures(&scene, MESH_TINY, MOTION, &dir, (2400, 1800));
    // The camera sees person-tiny from behind: the eyebrows are hidden in the solid picture
    // (checked there as far as they are in sight), and seen through the wire frame, where
    // each blind piece must show its colour.
    let component = connected_components(v, &scene.edges);
    let mut pieces: Vec<u32> = (0..v)
        .filter(|&i| classes[i] == Class::Fallback)
        .map(|i| component[i])
        .collect();
    pieces.sort_unstable();
    pieces.dedup();
    assert_eq!(pieces.len(), 2, "the fallback vertices lie in two pieces");
    let wire = |class: Class| {
        seen.iter()
            .find(|s| s.mode == "wire" && s.class == class)
            .expect("the wire picture was checked")
    };
    for piece in pieces {
        assert!(
            wire(Class::Fallback)
                .shown
                .iter()
                .any(|&i| component[i] == piece),
            "blind piece {piece} shows its colour in the wire frame: {:?}",
            wire(Class::Fallback)
        );
    }
    let no_bone = wire(Class::SeesNoBone);
    assert!(
        4 * no_bone.shown.len() >= 3 * no_bone.in_sight,
        "most vertices that see no bone show their colour in the wire frame (lines nearer the eye may cover a few): {no_bone:?}"
    );
    let far = wire(Class::SeesOnlyFarBones);
    assert!(
        far.in_sight > 0 && !far.shown.is_empty(),
        "the vertices that see only far bones show their colour in the wire frame: {far:?}"
    );
}

#[test]
fn person_small_has_16_vertices_that_see_only_far_bones_and_the_title_says_so() {
    let scene = load(MESH_SMALL, MOTION);
    let v = scene.mesh.positions.len();
    let far = (0..v)
        .filter(|&i| class_of(&scene, i) == Class::SeesOnlyFarBones)
        .count();
    assert_eq!(
        far, 16,
        "person-small: the 16 vertices --weights visible warns of"
    );
    let title = VisibilityCounts::of(&scene.rig).describe();
    assert!(
        title.ends_with("; 16 see only far bones"),
        "the V view's title counts them: {title}"
    );
}

#[test]
fn person_tiny_bad_bones_are_one_line_and_exit_status_2_before_the_rig() {
    let dir = scratch_dir("course-weights-bad-bone");
    let file = dir.join("never.png");
    let file = file.to_str().expect("UTF-8 path");
    // rundive's skeleton has 37 bones (spec §2).
    for (bone, expected) in [
        ("0", "--bone 0: bones are numbered from 1"),
        ("38", "has 37 bones, numbered 1 to 37"),
        ("LeftElbow", "no bone of the skeleton of"),
    ] {
        let output = Command::new(BINARY)
            .args([
                MESH_TINY, MOTION, "--render", file, "--show", "weights", "--bone", bone,
            ])
            .output()
            .expect("run personviewer");
        // person-tiny's rig says on stderr that two pieces see no bone: one line only means
        // the bone was refused before the rig.
        let line = one_line_failure(&output, &format!("--bone {bone}"));
        assert!(
            line.contains(expected),
            "--bone {bone}: expected '{expected}', got: {line}"
        );
        assert!(!std::path::Path::new(file).exists(), "no picture written");
    }
}
