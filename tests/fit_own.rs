//! `--fit` onto a character's own skeleton (spec §13, §15): Blender's FBX of the default figure
//! carries the figure's skeleton as its armature (tests/data/figure-blender.fbx); foreign
//! skeletons made from the figure's (tests/fit_check: scaled, moved, other proportions, arms
//! down, turned, renamed, with fingers, with fewer joints) are fitted onto it, and the 13
//! humanoid joints must land within 0.5 % of the height of the artist's joints (the figure's
//! own), where the shape alone puts them at 1–4 %.

mod common;
mod fit_check;

use std::path::Path;

use fit_check::{accuracy, foreign, Change};
use glam::DVec3;
use personviewer::fit::{fit, fit_to_own};
use personviewer::io::bvh::read_bvh;
use personviewer::io::fbx::read_fbx;

const FBX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/figure-blender.fbx");
const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

#[test]
fn foreign_skeletons_land_on_the_characters_own_joints() {
    let (mesh, character) = read_fbx(Path::new(FBX)).expect("the FBX reads");
    let own = character.skeleton.expect("the FBX's armature");
    let truth = read_bvh(Path::new(MOTION)).expect("the figure's motion");
    let cases: [(&str, Vec<Change>); 5] = [
        (
            "itself, centimetres, moved",
            vec![
                Change::Scale(100.0),
                Change::Move(DVec3::new(30.0, -5.0, 12.0)),
            ],
        ),
        (
            "long legs, short arms, renamed",
            vec![Change::Limbs(1.25, 0.75), Change::Renamed],
        ),
        (
            "arms down, facing +X",
            vec![Change::ArmsDown(60.0), Change::Facing(90.0)],
        ),
        ("fingers", vec![Change::Fingers]),
        ("fewer joints", vec![Change::Fewer]),
    ];
    let mut failures = Vec::new();
    for (name, changes) in &cases {
        let foreign = foreign(&truth, changes);
        let pinned = fit_to_own(&mesh, &foreign.bvh, &own).expect("fits onto the own skeleton");
        let on_own = accuracy(&mesh, &truth, &foreign, &pinned.bvh);
        let shape = fit(&mesh, &foreign.bvh).expect("fits from the shape");
        let from_shape = accuracy(&mesh, &truth, &foreign, &shape.bvh);
        println!(
            "{name}: onto the own skeleton mean {:.3} % worst {:.3} % ({}); from the shape alone mean {:.2} % worst {:.2} %",
            100.0 * on_own.mean,
            100.0 * on_own.worst,
            on_own.worst_joint,
            100.0 * from_shape.mean,
            100.0 * from_shape.worst
        );
        let (bone_angle, twist) = fit_check::motion_error(&foreign.bvh, &pinned.bvh, pinned.turn);
        let (shape_angle, _) = fit_check::motion_error(&foreign.bvh, &shape.bvh, shape.turn);
        println!(
            "{name}: bones off their source's direction by at most {bone_angle:.2}° (twist {twist:.2}°) onto the own skeleton, {shape_angle:.2}° from the shape"
        );
        // A joint of several children turns them all by one correction, so where the two
        // skeletons' angles between those children differ, the bones keep that difference
        // (the pelvis of the skeleton without hip joints: about 20°).
        if bone_angle > 20.0 {
            failures.push(format!(
                "{name}: a bone {bone_angle:.2}° off its source's direction"
            ));
        }
        // The collarbones (not among the 13) lie where the artist's do, between the chest and
        // the shoulders: left to the shape they sat above the neck on CesiumMan.
        let height = fit_check::mesh_height(&mesh);
        let (true_rest, fitted_rest) = (
            personviewer::model::skeleton::Skeleton::new(&truth).rest_positions(),
            personviewer::model::skeleton::Skeleton::new(&pinned.bvh).rest_positions(),
        );
        for collarbone in ["LeftShoulder", "RightShoulder"] {
            let Some(node) = foreign
                .origin
                .iter()
                .position(|o| o.as_deref() == Some(collarbone))
            else {
                continue;
            };
            let truth_node = truth
                .nodes
                .iter()
                .position(|n| n.name == collarbone)
                .unwrap();
            let off = fitted_rest[node].distance(true_rest[truth_node]) / height;
            if off > 0.005 {
                failures.push(format!(
                    "{name}: {collarbone} {:.3} % of the height from the artist's",
                    100.0 * off
                ));
            }
        }
        if on_own.worst > 0.005 || !on_own.left_on_left {
            failures.push(format!(
                "{name}: worst {:.3} % at {} (left on left: {})",
                100.0 * on_own.worst,
                on_own.worst_joint,
                on_own.left_on_left
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "§13: with the character's own skeleton the 13 humanoid joints and the collarbones \
         should land within 0.5 % of the height of the artist's:\n{}",
        failures.join("\n")
    );
}

#[test]
fn a_fit_whose_spine_lies_far_from_upright_says_so() {
    // The Fox (a quadruped) read as a person: its own skeleton's spine lies along its body,
    // and the fit, pinned to it, leans 74° from up. Here the figure's own skeleton with
    // everything from the spine up turned 70° forward about the hips: a person bent double,
    // which no standing person's rest pose is. The figure's own skeleton as it is says nothing.
    let (mesh, character) = read_fbx(Path::new(FBX)).expect("the FBX reads");
    let own = character.skeleton.expect("the FBX's armature");
    let truth = read_bvh(Path::new(MOTION)).expect("the figure's motion");
    let upright = fit_to_own(&mesh, &truth, &own).expect("fits onto the own skeleton");
    assert_eq!(upright.leaning, None, "the figure stands upright");
    let index = |name: &str| {
        own.joints
            .iter()
            .position(|j| j.name == name)
            .unwrap_or_else(|| panic!("the armature has {name}"))
    };
    let (hips, spine) = (index("Hips"), index("Spine"));
    let mut bent = own.clone();
    let turn = glam::DQuat::from_rotation_x(70f64.to_radians());
    let centre = own.joints[hips].position;
    for n in 0..bent.joints.len() {
        let mut ancestor = Some(n);
        while let Some(a) = ancestor.filter(|&a| a != spine) {
            ancestor = own.joints[a].parent;
        }
        if ancestor == Some(spine) {
            bent.joints[n].position = centre + turn * (own.joints[n].position - centre);
        }
    }
    let fitted = fit_to_own(&mesh, &truth, &bent).expect("fits onto the bent skeleton");
    let said = fitted.leaning.unwrap_or_default();
    assert!(
        said.starts_with("the fitted spine leans 7") && said.contains("not a person standing"),
        "expected the spine's lean (about 70°) said, got {said:?}"
    );
}
