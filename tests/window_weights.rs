//! The weight and visibility views in the real viewer window (spec §11) under Xvfb, driven by
//! real key presses with the validation layer on: `v`, `[`, `]` and `V` change the picture
//! and the title, the other keys keep working in those views, and `q` still exits 0 with no
//! validation message. On the project's default figure with two boxes added (the visibility
//! view then has vertices of both colours; see tests/weights_view.rs), no course data needed.

mod common;
mod picture;
mod weights_checks;
mod xvfb;

use std::time::Duration;

use common::one_line_failure;
use personviewer::app::colouring::bone_label;
use picture::{scratch_dir, Picture, FIGURE_MOTION};
use weights_checks::{class_shown, figure_with_boxes, load, Class};
use xvfb::{wait_for, Display, Viewer};

/// Pixels whose colour is not a grey (the figure is white or grey outside these views).
fn coloured(picture: &Picture) -> usize {
    picture
        .rgb
        .chunks_exact(3)
        .filter(|p| {
            let (max, min) = (p.iter().max().unwrap_or(&0), p.iter().min().unwrap_or(&0));
            max - min > 24
        })
        .count()
}

/// Pixels that show each class of the visibility view.
fn shown(picture: &Picture, class: Class) -> usize {
    picture
        .rgb
        .chunks_exact(3)
        .filter(|p| class_shown([p[0], p[1], p[2]]) == class)
        .count()
}

#[test]
fn v_brackets_and_capital_v_change_the_picture_and_the_title_and_every_key_still_works() {
    let dir = scratch_dir("window-weights");
    let mesh = figure_with_boxes(&dir);
    let scene = load(&mesh, FIGURE_MOTION);
    let bones = scene.skeleton.bones.len();
    let label = |b: usize| {
        format!(
            "bone {}/{bones} {}",
            b + 1,
            bone_label(&scene.bvh, &scene.skeleton, b)
        )
    };
    let sees_no_bone = scene.rig.heat.iter().filter(|&&h| h == 0.0).count();
    let visibility = format!(
        "visibility: {sees_no_bone} see no bone, {} of them in 1 blind piece",
        scene.rig.fallback_vertices
    );

    let display = Display::start();
    let viewer = Viewer::start(&display, &[&mesh, FIGURE_MOTION]);
    let start = viewer.settled();
    assert_eq!(coloured(&start), 0, "the figure starts white on black");
    assert!(
        !viewer.title().contains("bone"),
        "title: {}",
        viewer.title()
    );

    // v: the weight view of bone 1; ] the next bone, [ back, [ again wraps to the last.
    viewer.key("v", 1);
    viewer.title_with(&label(0));
    let first = viewer.settled();
    assert!(first != start, "v changes the picture");
    assert!(coloured(&first) > 1000, "v colours the figure by weight");
    viewer.key("bracketright", 1);
    viewer.title_with(&label(1));
    let second = viewer.settled();
    assert!(second != first, "] shows another bone's weights");
    viewer.key("bracketleft", 1);
    viewer.title_with(&label(0));
    wait_for("[ to bring back bone 1's picture", || {
        (viewer.screenshot() == first).then_some(())
    });
    viewer.key("bracketleft", 1);
    viewer.title_with(&label(bones - 1));

    // The other keys in the weight view: L solid (still coloured), b/B/D, m, the camera, s,
    // p and P, l.
    viewer.key("L", 1);
    viewer.title_with("solid");
    let solid = viewer.settled();
    assert!(
        solid != first && coloured(&solid) > 1000,
        "L: the weight view, solid"
    );
    viewer.key("B", 1);
    viewer.title_with("spherical");
    viewer.key("m", 1);
    viewer.title_with("4× msaa");
    viewer.key("m", 1);
    wait_for("m again to turn multisampling off", || {
        (!viewer.title().contains("msaa")).then_some(())
    });
    let before = viewer.settled();
    viewer.key("Right", 20);
    let moved = viewer.settled();
    assert!(moved != before, "→ moves the camera in the weight view");
    viewer.key("p", 1);
    viewer.title_with("playing");
    std::thread::sleep(Duration::from_millis(300));
    let playing = viewer.screenshot();
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        viewer.screenshot() != playing,
        "p plays in the weight view: the picture changes over time"
    );
    viewer.key("P", 1);
    viewer.title_with("paused");
    assert!(
        viewer.title().contains(&label(bones - 1)),
        "the bone stays selected while playing: {}",
        viewer.title()
    );
    viewer.key("s", 1);
    viewer.key("b", 1);
    viewer.title_with("rest pose");
    viewer.title_with("linear");
    wait_for("s to bring back the solid rest pose", || {
        (viewer.screenshot() == solid).then_some(())
    });

    // V: the visibility view, with its counts in the title and both of its colours.
    viewer.key("V", 1);
    viewer.title_with(&visibility);
    let seen = viewer.settled();
    assert!(seen != solid, "V changes the picture");
    assert!(
        !viewer.title().contains("bone "),
        "the visibility view replaces the weight view: {}",
        viewer.title()
    );
    for class in [Class::SeesNoBone, Class::Fallback] {
        assert!(
            shown(&seen, class) > 20,
            "V shows the colour of {class:?}: {} pixels",
            shown(&seen, class)
        );
    }
    viewer.key("l", 1);
    viewer.title_with("wire");
    let seen_wire = viewer.settled();
    assert!(
        seen_wire != seen && shown(&seen_wire, Class::Fallback) > 20,
        "l: the visibility view in the wire frame"
    );
    // v from the visibility view: the weight view again, on the bone last selected; v: off.
    viewer.key("v", 1);
    viewer.title_with(&label(bones - 1));
    viewer.key("v", 1);
    wait_for("v to turn the views off", || {
        (viewer.screenshot() == start).then_some(())
    });
    assert!(
        !viewer.title().contains("bone") && !viewer.title().contains("visibility"),
        "title: {}",
        viewer.title()
    );

    viewer.quit_cleanly();
}

#[test]
fn the_viewer_can_start_in_a_view_and_refuses_a_bad_bone_before_the_rig() {
    let display = Display::start();
    let viewer = Viewer::start(
        &display,
        &[
            picture::FIGURE_MESH,
            FIGURE_MOTION,
            "--show",
            "weights",
            "--bone",
            "LeftHand",
        ],
    );
    let title = viewer.title_with("LeftForeArm→LeftHand");
    assert!(title.contains("bone "), "title: {title}");
    assert!(
        coloured(&viewer.settled()) > 1000,
        "the weight view from the start"
    );
    viewer.quit_cleanly();

    // A mesh whose rig prints a line (its blind piece's fallback): a refusal after the rig
    // would show it before the error.
    let dir = scratch_dir("window-weights-bad-bone");
    let mesh = figure_with_boxes(&dir);
    for bone in ["0", "26", "Elbow"] {
        let output =
            display.run_to_end(&[&mesh, FIGURE_MOTION, "--show", "weights", "--bone", bone]);
        let line = one_line_failure(&output, &format!("--bone {bone} in the viewer"));
        assert!(
            line.starts_with("personviewer: --bone"),
            "--bone {bone}: the line names the option, got {line}"
        );
    }
}
