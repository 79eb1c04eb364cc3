//! The weight and visibility pictures of spec §11 on the project's own default figure
//! (`assets/`, no course data needed): `--render --show weights --bone N|NAME` colours each
//! forearm's own pixels near the top of the ramp and the other's near the bottom, with a
//! colour bar and the selected bone drawn over the figure; `--show visibility` colours exactly
//! the vertices that see no bone, on a copy of the figure with two boxes added (one that sees
//! no bone at all, one half out of the body); a bad `--bone` is a one-line error before the rig.
//! Every picture is drawn with `--validate`, and a validation message fails the test.

mod picture;
mod weights_checks;

use std::path::Path;
use std::process::Command;

use personviewer::app::colour_bar::ColourBar;
use personviewer::app::colouring::{
    viridis, VisibilityCounts, FALLBACK_PIECE, SEES_A_BONE, SEES_NO_BONE, SEES_ONLY_FAR_BONES,
    SELECTED_BONE,
};
use personviewer::figure::pieces::{character, Pieces};
use picture::{scratch_dir, Picture, BINARY, FIGURE_MESH, FIGURE_MOTION};
use weights_checks::{
    bone_from, check_forearm_pictures, check_visibility_pictures, class_of, figure_with_boxes,
    load, render, Class, Projection,
};

#[test]
fn each_forearm_is_at_the_top_of_the_ramp_in_its_own_picture_and_at_the_bottom_in_the_other() {
    let dir = scratch_dir("weights-figure-forearms");
    check_forearm_pictures(FIGURE_MESH, FIGURE_MOTION, &dir, (1200, 900));
}

#[test]
fn the_visibility_picture_colours_exactly_the_vertices_that_see_no_bone() {
    let dir = scratch_dir("weights-figure-visibility");
    let mesh = figure_with_boxes(&dir);
    let scene = load(&mesh, FIGURE_MOTION);
    let before = scene.mesh.positions.len() - 16;
    // The floating box takes the fallback; of the other, the four corners in front (z+, bit 4
    // of the corner number) are outside the body and see no bone, the four behind see one.
    for k in 0..16 {
        let expected = match k {
            0..8 => Class::Fallback,
            _ if k & 4 != 0 => Class::SeesNoBone,
            _ => Class::SeesABone,
        };
        assert_eq!(
            class_of(&scene, before + k),
            expected,
            "corner {k} of the boxes (vertex {})",
            before + k + 1
        );
    }
    assert_eq!(
        (scene.rig.fallback_components, scene.rig.fallback_vertices),
        (1, 8),
        "one piece, the floating box, takes the fallback"
    );
    let seen = check_visibility_pictures(&scene, &mesh, FIGURE_MOTION, &dir, (1200, 900));
    assert!(
        scene.rig.far_visible.iter().all(|&f| !f),
        "no vertex of the figure with boxes sees only far bones"
    );
    // Both boxes are in front of the figure, nothing covers their corners: every corner of a
    // colour's class is in sight and shows it, in both pictures.
    for s in seen
        .into_iter()
        .filter(|s| s.class != Class::SeesOnlyFarBones)
    {
        assert!(
            s.in_sight >= 4 && s.shown.len() == s.in_sight,
            "{s:?}: every vertex of the class in sight should show its colour"
        );
    }
}

#[test]
fn the_visibility_picture_shows_the_vertices_that_see_only_far_bones_in_a_colour_of_their_own() {
    let dir = scratch_dir("weights-figure-far-bones");
    // The figure with a ball round each knee and elbow joint and a cap beside it, inside the
    // body (personviewer::figure::pieces): the ball hides the joint's bones from the cap, which
    // sees only bones far down the limb (spec §16's warning), and the ball and the cap hide
    // them from some of the skin in front of the knees.
    let (figure, _, pieces) = character(Pieces {
        joint_caps: true,
        eyes: false,
        jacket: false,
    });
    let mesh = dir.join("figure-with-caps.obj");
    std::fs::write(&mesh, personviewer::io::obj::write_obj_text(&figure)).expect("write it");
    let mesh = mesh.to_str().expect("UTF-8 path");
    let scene = load(mesh, FIGURE_MOTION);
    for cap in &pieces.caps {
        for v in cap.clone() {
            assert_eq!(
                class_of(&scene, v),
                Class::SeesOnlyFarBones,
                "cap vertex {} sees only far bones",
                v + 1
            );
        }
    }
    for ball in &pieces.balls {
        assert!(
            ball.clone()
                .all(|v| class_of(&scene, v) == Class::SeesABone),
            "the balls see their joint's bones"
        );
    }
    let far = scene.rig.far_visible.iter().filter(|&&f| f).count();
    let in_body = pieces
        .body
        .clone()
        .filter(|&v| class_of(&scene, v) == Class::SeesOnlyFarBones)
        .count();
    assert!(in_body > 0, "some of the skin sees only far bones too");
    assert_eq!(far, 4 * pieces.caps[0].len() + in_body);
    assert!(
        VisibilityCounts::of(&scene.rig)
            .describe()
            .ends_with(&format!("; {far} see only far bones")),
        "the V view's title counts them"
    );
    let colours = [SEES_NO_BONE, FALLBACK_PIECE, SEES_A_BONE];
    assert!(
        !colours.contains(&SEES_ONLY_FAR_BONES),
        "a colour of its own"
    );
    let seen = check_visibility_pictures(&scene, mesh, FIGURE_MOTION, &dir, (1200, 900));
    let of = |mode: &str| {
        seen.iter()
            .find(|s| s.mode == mode && s.class == Class::SeesOnlyFarBones)
            .expect("both pictures were checked")
    };
    // Solid: the skin in front of the knees shows the colour at each of its vertices in sight
    // (checked above); the caps are hidden.
    assert!(of("solid").in_sight >= 10, "{:?}", of("solid"));
    // Wire: the caps show through the body's wire frame.
    let wire = of("wire");
    for (k, cap) in pieces.caps.iter().enumerate() {
        let shown = wire.shown.iter().filter(|&v| cap.contains(v)).count();
        assert!(
            2 * shown >= cap.len(),
            "cap {k}: most of its vertices show the colour through the wire frame ({shown} of {})",
            cap.len()
        );
    }
}

#[test]
fn a_weights_picture_has_a_colour_bar_marked_0_and_1_and_the_bone_drawn_over_the_figure() {
    let dir = scratch_dir("weights-figure-bar");
    let scene = load(FIGURE_MESH, FIGURE_MOTION);
    let bone = bone_from(&scene, "LeftForeArm");
    let number = (bone + 1).to_string();
    for mode in ["solid", "wire"] {
        let file = dir.join(format!("bar-{mode}.png"));
        let picture = render(
            FIGURE_MESH,
            FIGURE_MOTION,
            &file,
            &["--show", "weights", "--bone", &number, "--mode", mode],
        );
        let bar = ColourBar::layout((800, 600)).expect("800x600 has room for the bar");
        let x = (bar.x0 + bar.x1) / 2;
        for y in bar.y0..bar.y1 {
            let expected = viridis(bar.value_at_row(y));
            assert_eq!(
                picture.pixel(x, y),
                expected,
                "{mode}: row {y} of the bar should show the ramp at {:.3}",
                bar.value_at_row(y)
            );
        }
        assert_eq!(
            picture.pixel(x, bar.y0),
            viridis(1.0),
            "{mode}: the bar's top is 1"
        );
        assert_eq!(
            picture.pixel(x, bar.y1 - 1),
            viridis(0.0),
            "{mode}: its bottom is 0"
        );
        // The marks: white pixels left of the bar, at its top (the 1) and bottom (the 0).
        let (left, top, _, bottom) = bar.extent;
        let white = |y0: usize, y1: usize| {
            (y0..y1)
                .flat_map(|y| (left..bar.x0).map(move |x| (x, y)))
                .filter(|&(x, y)| picture.pixel(x, y) == [255, 255, 255])
                .count()
        };
        assert!(
            white(top, bar.y0 + 8) >= 20 && white(bar.y1 - 8, bottom) >= 20,
            "{mode}: the marks 1 and 0 are drawn beside the bar"
        );
        // The selected bone lies inside the arm, and is drawn over it in its own colour.
        let projection = Projection::of(&scene, (800, 600));
        let b = scene.skeleton.bones[bone];
        let red = [
            (SELECTED_BONE[0] * 255.0).round() as u8,
            (SELECTED_BONE[1] * 255.0).round() as u8,
            (SELECTED_BONE[2] * 255.0).round() as u8,
        ];
        let mut on_the_line = 0;
        for k in 1..20 {
            let p = b.head.lerp(b.tail, f64::from(k) / 20.0);
            let (px, py) = projection.pixel_of(p).expect("the bone is in the picture");
            if picture.pixel(px, py) == red {
                on_the_line += 1;
            }
        }
        assert!(
            on_the_line >= 17,
            "{mode}: the selected bone should be drawn over the figure in {red:?}: {on_the_line} of 19 points along it are"
        );
    }
}

#[test]
fn weights_pictures_follow_the_motion_with_frames_skin_and_size() {
    let dir = scratch_dir("weights-figure-frames");
    let pattern = dir.join("weights-{}.png");
    let pattern_text = pattern.to_str().expect("UTF-8 path");
    let output = picture::run_ok(&[
        FIGURE_MESH,
        FIGURE_MOTION,
        "--render",
        pattern_text,
        "--show",
        "weights",
        "--bone",
        "LeftHand",
        "--frames",
        "0:120:60",
        "--skin",
        "dq",
        "--size",
        "400x300",
        "--validate",
    ]);
    let listed = String::from_utf8_lossy(&output.stdout);
    assert_eq!(listed.lines().count(), 2, "two pictures listed: {listed}");
    let first = Picture::read(&dir.join("weights-0.png"));
    let second = Picture::read(&dir.join("weights-60.png"));
    assert_eq!((first.width, first.height), (400, 300), "--size is kept");
    assert!(first != second, "frames 0 and 60 are different poses");
    // --skin is applied: frame 60 under linear blend skinning is another picture.
    let linear = dir.join("weights-linear-60.png");
    picture::run_ok(&[
        FIGURE_MESH,
        FIGURE_MOTION,
        "--render",
        linear.to_str().expect("UTF-8 path"),
        "--show",
        "weights",
        "--bone",
        "LeftHand",
        "--frame",
        "60",
        "--skin",
        "linear",
        "--size",
        "400x300",
    ]);
    assert!(
        Picture::read(&linear) != second,
        "frame 60 with --skin dq differs from --skin linear"
    );
    let bar = ColourBar::layout((400, 300)).expect("room for a bar");
    for picture in [&first, &second] {
        assert_eq!(
            picture.pixel(bar.x0 + 1, bar.y0),
            viridis(1.0),
            "every weights picture has the bar"
        );
    }
}

/// A mesh whose skeleton lies far outside it: the program warns about that right after the
/// files are read, and rigs after the warning. A `--bone` error is the only line on stderr, so
/// it came before both.
fn far_away_mesh(dir: &Path) -> String {
    let path = dir.join("far-away.obj");
    std::fs::write(
        &path,
        "v 100 0 0\nv 101 0 0\nv 100 1 0\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n",
    )
    .expect("write the test mesh");
    path.to_str().expect("UTF-8 path").to_string()
}

#[test]
fn a_bad_bone_is_one_line_and_exit_status_2_before_the_rig() {
    let dir = scratch_dir("weights-figure-bad-bone");
    let mesh = far_away_mesh(&dir);
    // The default figure has 25 bones.
    let picture = dir.join("never.png");
    let picture = picture.to_str().expect("UTF-8 path");
    for (bone, expected) in [
        ("0", "--bone 0: bones are numbered from 1 (spec §2) (try --help)"),
        (
            "26",
            "--bone 26: the skeleton of FIGURE has 25 bones, numbered 1 to 25 (spec §2)",
        ),
        (
            "LeftElbow",
            "--bone LeftElbow: no bone of the skeleton of FIGURE ends at a node named 'LeftElbow' (give a joint's name or a bone number 1 to 25)",
        ),
    ] {
        let args = [
            mesh.as_str(),
            FIGURE_MOTION,
            "--render",
            picture,
            "--show",
            "weights",
            "--bone",
            bone,
        ];
        let output = Command::new(BINARY)
            .args(args)
            .output()
            .expect("run personviewer");
        let stderr = String::from_utf8_lossy(&output.stderr).replace(FIGURE_MOTION, "FIGURE");
        assert_eq!(
            output.status.code(),
            Some(2),
            "--bone {bone}: exit status 2, stderr: {stderr}"
        );
        assert_eq!(
            stderr.trim_end(),
            format!("personviewer: {expected}"),
            "--bone {bone}: exactly this one line, before the warning about the far-away mesh"
        );
        assert!(output.stdout.is_empty(), "--bone {bone}: nothing on stdout");
        assert!(
            !Path::new(picture).exists(),
            "--bone {bone}: no picture is written"
        );
    }
}
