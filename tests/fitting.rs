//! `--fit` on the project's own data (spec §13): the default figure's skeleton changed as a
//! motion library's skeleton differs from it, fitted back into the figure. The same checks on
//! the course meshes are in tests/course/fit.rs.

mod common;
mod fit_check;

use std::path::Path;
use std::process::{Command, Output};

use common::{one_line_failure, TempDir, CORPUS};
use fit_check::{accuracy, foreign, motion_error, Change, Foreign, TARGET};
use glam::DVec3;
use personviewer::figure;
use personviewer::figure::variants::{add_box, box_head_figure, bvh_text, obj_text, TextStyle};
use personviewer::fit::{fit, fit_into, mesh_shape, GRID_CELLS};
use personviewer::io::bvh::read_bvh;
use personviewer::model::motion::Bvh;
use personviewer::model::skeleton::Skeleton;

/// The figure's skeleton as the skeletons of spec §13 differ from it.
fn variants() -> Vec<(&'static str, Vec<Change>)> {
    use Change::*;
    vec![
        ("itself", vec![]),
        (
            "0.01×, moved",
            vec![Scale(0.01), Move(DVec3::new(0.3, -0.05, 0.2))],
        ),
        (
            "100×, moved",
            vec![Scale(100.0), Move(DVec3::new(-500.0, 20.0, 80.0))],
        ),
        ("legs +25 %, arms −25 %", vec![Limbs(1.25, 0.75)]),
        ("legs −25 %, arms +25 %", vec![Limbs(0.75, 1.25)]),
        ("arms down 60°", vec![ArmsDown(60.0)]),
        ("facing −Z", vec![Facing(180.0)]),
        ("facing +X", vec![Facing(90.0)]),
        ("facing −X, renamed j1…", vec![Facing(-90.0), Renamed]),
        ("renamed j1…", vec![Renamed]),
        ("fingers", vec![Fingers]),
        ("fewer joints", vec![Fewer]),
        (
            "all at once",
            vec![
                Fingers,
                Limbs(1.2, 0.8),
                ArmsDown(60.0),
                Scale(100.0),
                Facing(90.0),
                Renamed,
            ],
        ),
    ]
}

#[test]
fn every_foreign_skeleton_fits_into_the_figure_where_its_own_skeleton_is() {
    let (mesh, truth) = figure::generate();
    assert_every_fit_meets_the_target(&mesh, &truth, variants(), "figure");
}

/// Fits each foreign variant of `truth` into `mesh` from its shape alone and asserts that
/// every one meets the fitting's target (printing a table row each, labelled `label`).
fn assert_every_fit_meets_the_target(
    mesh: &personviewer::model::mesh::ObjMesh,
    truth: &Bvh,
    variants: Vec<(&str, Vec<Change>)>,
    label: &str,
) {
    let shape = mesh_shape(mesh, GRID_CELLS).expect("the figure has an inside");
    let mut failures = Vec::new();
    for (what, changes) in variants {
        let source = foreign(truth, &changes);
        let fitted = fit_into(&shape, &source.bvh)
            .unwrap_or_else(|e| panic!("{what}: expected a fit, got {e:?}"));
        let a = accuracy(mesh, truth, &source, &fitted.bvh);
        eprintln!("{}", a.table_row(&format!("{what} | {label}")));
        if !a.meets_target() {
            failures.push(format!("{what}: {a:?}"));
        }
    }
    assert!(failures.is_empty(), "{TARGET}:\n{}", failures.join("\n"));
}

#[test]
fn knees_elbows_and_the_head_go_where_the_mesh_has_them_whatever_the_skeletons_proportions() {
    // A motion's skeleton has its performer's proportions (the CMU run's elbow lies at 0.46 of
    // its arm, the figure's at 0.53; its head joint stands higher above the shoulders) and may
    // have a twist joint in the thigh: the fitted joints are the mesh's, the same for every one
    // of them.
    use Change::*;
    let (mesh, truth) = figure::generate();
    let height = fit_check::mesh_height(&mesh);
    let shape = mesh_shape(&mesh, GRID_CELLS).expect("the figure has an inside");
    let joints = ["LeftLeg", "RightLeg", "LeftForeArm", "RightForeArm", "Head"];
    let fitted = |changes: &[Change]| {
        let source = foreign(&truth, changes);
        let bvh = fit_into(&shape, &source.bvh).expect("a fit").bvh;
        let rest = Skeleton::new(&bvh).rest_positions();
        joints.map(|name| rest[source.node(name)])
    };
    let own = fitted(&[]);
    let mut failures = Vec::new();
    for changes in [
        vec![Bends(0.40)],
        vec![Bends(0.62)],
        vec![Neck(1.6)],
        vec![Neck(0.6)],
        vec![Bends(0.45), Neck(1.4), Limbs(1.2, 0.8)],
        vec![ThighTwists],
    ] {
        let other = fitted(&changes);
        for (k, name) in joints.iter().enumerate() {
            let off = own[k].distance(other[k]) / height;
            if off > 0.005 {
                failures.push(format!("{changes:?}: {name} {:.2} %", 100.0 * off));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "expected every knee, elbow and head within 0.5 % of the height of where the figure's \
         own proportions put them; off:\n{}",
        failures.join("\n")
    );
}

/// A character modelled with its arms lowered (an A-pose, or nearly at its sides) fits from
/// its shape alone as one in a T-pose does: the default figure posed with each arm turned
/// down 30°, 45° and 70° at the shoulder, fitted with its own T-posed skeleton, has its 13 joints
/// where the posed skeleton has them. The cuts across an arm at 70° to the grid's axes went up
/// and down by 15–25 % from one cell to the next while they counted the cells within half a
/// cell of the cut's plane, and a wrist landed at that noise: 7.9 % of the height off at 30°,
/// 7.2 % at 70°.
#[test]
fn arms_modelled_lowered_fit_where_the_posed_skeleton_has_them() {
    use personviewer::io::obj::read_obj;
    use personviewer::model::skeleton::world_transforms;
    let (mesh, truth) = figure::generate();
    let height = fit_check::mesh_height(&mesh);
    let node = |name: &str| truth.nodes.iter().position(|x| x.name == name).expect(name);
    let mut failures = Vec::new();
    for degrees in [30.0, 45.0, 70.0] {
        // One frame: the first frame's root, every joint at rest but the arms, turned down.
        let mut lowered = truth.clone();
        let mut row = truth.frame(0).to_vec();
        for joint in &truth.nodes {
            for (k, channel) in joint.channels.iter().enumerate() {
                if channel.is_rotation() {
                    row[joint.first_channel + k] = 0.0;
                }
            }
            let down = match joint.name.as_str() {
                "LeftArm" => -degrees,
                "RightArm" => degrees,
                _ => continue,
            };
            let z = joint
                .channels
                .iter()
                .position(|c| c.name() == "Zrotation")
                .expect("the figure's arms turn about z");
            row[joint.first_channel + z] = down;
        }
        lowered.motion = row.clone();
        lowered.frame_count = 1;
        let dir = TempDir::new("fit-lowered-arms");
        let (mesh_path, motion_path) = write_mesh_and_motion(&dir.0, "figure.obj", &mesh, &lowered);
        let posed_path = dir.0.join("posed.obj");
        let s = |p: &Path| p.to_str().expect("a UTF-8 path").to_string();
        let out = program(&[
            &s(&mesh_path),
            &s(&motion_path),
            "--pose-out",
            &s(&posed_path),
            "--frame",
            "0",
        ]);
        assert!(out.status.success(), "--pose-out: {out:?}");
        let posed = read_obj(&posed_path).expect("the posed figure reads back");
        let fitted = fit(&posed, &truth)
            .unwrap_or_else(|e| panic!("arms down {degrees}°: expected a fit, got {e:?}"));
        let fitted_rest = Skeleton::new(&fitted.bvh).rest_positions();
        let world = world_transforms(&lowered, Some(&row));
        let offs: Vec<f64> = fit_check::HUMANOID
            .iter()
            .map(|name| {
                let n = node(name);
                fitted_rest[n].distance(world[n].w_axis.truncate()) / height
            })
            .collect();
        let mean = offs.iter().sum::<f64>() / offs.len() as f64;
        let (worst, name) = offs
            .iter()
            .zip(fit_check::HUMANOID)
            .max_by(|a, b| a.0.total_cmp(b.0))
            .expect("13 joints");
        if mean > 0.02 || *worst > 0.04 {
            failures.push(format!(
                "arms down {degrees}°: mean {:.2} %, worst {:.2} % ({name})",
                100.0 * mean,
                100.0 * worst
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "expected the 13 joints within 2 % of the height on average and 4 % at worst of the \
         posed skeleton's:\n{}",
        failures.join("\n")
    );
}

/// A fit whose two arms or two legs come out unlike each other says so (the mesh was not read
/// as a person with its limbs apart: RobotExpressive's hanging arms, BrainStem lying on its
/// side), and no fit of the figure does: the figure with its left forearm cut off at the
/// elbow and capped (as a mesh read wrongly puts an arm's end where no hand is) is named, the
/// figure itself with every foreign skeleton is not.
#[test]
fn a_fit_with_a_pair_of_limbs_unlike_each_other_says_so() {
    let (mesh, truth) = figure::generate();
    let shape = mesh_shape(&mesh, GRID_CELLS).expect("the figure has an inside");
    for (what, changes) in variants() {
        let source = foreign(&truth, &changes);
        let fitted = fit_into(&shape, &source.bvh).expect("a fit");
        assert!(
            fitted.lopsided.is_none() && fitted.leaning.is_none(),
            "{what}: expected no warning, got {:?} {:?}",
            fitted.lopsided,
            fitted.leaning
        );
    }
    let rest = Skeleton::new(&truth).rest_positions();
    let node = |name: &str| truth.nodes.iter().position(|x| x.name == name).expect(name);
    let elbow = rest[node("LeftForeArm")];
    let mut one_armed = faces_kept(&mesh, |corners| corners.iter().all(|p| p.x < elbow.x));
    add_box(
        &mut one_armed,
        elbow - DVec3::new(0.3, 0.0, 0.0),
        DVec3::new(0.3, 0.45, 0.45),
    );
    let fitted = fit(&one_armed, &truth).expect("a fit");
    let said = fitted.lopsided.unwrap_or_default();
    assert!(
        said.contains("left arm") && said.contains("a person's are alike"),
        "expected the arms named as unlike each other, got {said:?}"
    );
    // The program says so on one line, and goes on.
    let (out, stderr) = fit_and_write("one-armed.obj", &one_armed, &truth);
    assert!(
        out.status.success()
            && stderr
                .lines()
                .any(|l| l.starts_with("personviewer: warning: ") && l.contains("fitted left arm")),
        "expected exit 0 and a warning line naming the fitted left arm, got {:?}: {stderr}",
        out.status
    );
}

#[test]
fn a_head_deeper_than_the_torso_on_a_thin_neck_is_still_the_head() {
    // A box for a head, as game characters have (CesiumMan's disc, RiggedFigure's box): the
    // body's deepest point is in the head. The medial tree rooted there gave the head no
    // branch, and the neck went into a hand or a thigh (42–48 % of the height off).
    use Change::*;
    let (mesh, truth) = box_head_figure();
    let variants = vec![
        ("itself", vec![]),
        ("fingers, renamed", vec![Fingers, Renamed]),
        (
            "arms down 60°, facing +X",
            vec![ArmsDown(60.0), Facing(90.0)],
        ),
        ("0.01×, legs +25 %", vec![Scale(0.01), Limbs(1.25, 0.75)]),
    ];
    assert_every_fit_meets_the_target(&mesh, &truth, variants, "box head");
}

#[test]
fn the_fitted_skeleton_keeps_the_nodes_names_and_channels_of_the_source() {
    let (mesh, truth) = figure::generate();
    let source = foreign(
        &truth,
        &[Change::Fingers, Change::Renamed, Change::Scale(0.01)],
    );
    let fitted = fit(&mesh, &source.bvh).expect("a fit").bvh;
    assert_eq!(fitted.nodes.len(), source.bvh.nodes.len(), "same nodes");
    for (f, s) in fitted.nodes.iter().zip(&source.bvh.nodes) {
        assert_eq!(
            (&f.name, f.kind, f.parent, &f.channels),
            (&s.name, s.kind, s.parent, &s.channels),
            "node {} changed more than its offset",
            s.name
        );
    }
    assert_eq!(
        (fitted.frame_count, fitted.channel_count, fitted.frame_time),
        (
            source.bvh.frame_count,
            source.bvh.channel_count,
            source.bvh.frame_time
        ),
        "same frames"
    );
}

/// The fitted motion of `changes` and its largest errors of direction and of turn.
fn motion_errors(changes: &[Change]) -> (Foreign, f64, f64) {
    let (mesh, truth) = figure::generate();
    let source = foreign(&truth, changes);
    let fitted = fit(&mesh, &source.bvh).expect("a fit");
    let (direction, twist) = motion_error(&source.bvh, &fitted.bvh, fitted.turn);
    (source, direction, twist)
}

#[test]
fn in_every_frame_every_fitted_bone_points_where_its_source_bone_points_and_turns_with_it() {
    use Change::*;
    for changes in [
        vec![ArmsDown(60.0), Limbs(1.25, 0.75)],
        vec![Facing(90.0), Scale(0.01), Renamed],
        vec![Fingers, Facing(180.0)],
    ] {
        let (_, direction, twist) = motion_errors(&changes);
        assert!(
            direction <= 1.0 && twist <= 1.0,
            "{changes:?}: expected every bone within 1° of its source's direction and turn, \
             found {direction:.4}° and {twist:.4}°"
        );
    }
}

#[test]
fn the_root_moves_as_the_source_root_turned_and_scaled_by_the_legs() {
    let (mesh, truth) = figure::generate();
    let source = foreign(&truth, &[Change::Scale(100.0), Change::Facing(90.0)]);
    let fitted = fit(&mesh, &source.bvh).expect("a fit");
    assert!(
        (fitted.translation_scale - 0.01).abs() < 0.01 * 0.05,
        "expected the legs' ratio near 0.01 (the source 100× the figure), found {}",
        fitted.translation_scale
    );
    let first = source.bvh.nodes[0].first_channel;
    for frame in [0, source.bvh.frame_count / 2, source.bvh.frame_count - 1] {
        let t = |bvh: &Bvh| {
            let row = &bvh.frame(frame)[first..first + 3];
            DVec3::new(row[0], row[1], row[2])
        };
        let expected = fitted.translation_scale * (fitted.turn * t(&source.bvh));
        assert!(
            t(&fitted.bvh).distance(expected) < 1e-9,
            "frame {frame}: expected the root's translation {expected}, found {}",
            t(&fitted.bvh)
        );
    }
}

#[test]
fn the_rig_of_a_fitted_skeleton_leaves_no_more_blind_pieces_than_the_true_one() {
    let (mesh, truth) = figure::generate();
    let blind = |bvh: &Bvh| {
        personviewer::rig::rig(&mesh, &Skeleton::new(bvh), &mut |_| ())
            .expect("the figure rigs")
            .fallback_components
    };
    let own = blind(&truth);
    for changes in [
        vec![Change::ArmsDown(60.0), Change::Facing(90.0)],
        vec![Change::Fewer, Change::Limbs(0.75, 1.25)],
    ] {
        let source = foreign(&truth, &changes);
        let fitted = fit(&mesh, &source.bvh).expect("a fit").bvh;
        assert!(
            blind(&fitted) <= own,
            "{changes:?}: {} pieces see no bone, the true skeleton leaves {own}",
            blind(&fitted)
        );
    }
}

/// The figure's mesh and `bvh` written into `dir` as figure.obj and motion.bvh.
fn write_inputs(dir: &Path, bvh: &Bvh) -> (std::path::PathBuf, std::path::PathBuf) {
    write_mesh_and_motion(dir, "figure.obj", &figure::generate().0, bvh)
}

/// `mesh` as `dir/name` and `bvh` as `dir/motion.bvh`; their paths.
fn write_mesh_and_motion(
    dir: &Path,
    name: &str,
    mesh: &personviewer::model::mesh::ObjMesh,
    bvh: &Bvh,
) -> (std::path::PathBuf, std::path::PathBuf) {
    let (mesh_path, motion_path) = (dir.join(name), dir.join("motion.bvh"));
    std::fs::write(&mesh_path, obj_text(mesh, TextStyle::default())).expect("write the mesh");
    std::fs::write(&motion_path, bvh_text(bvh, false)).expect("write the motion");
    (mesh_path, motion_path)
}

/// `personviewer NAME motion.bvh --fit --write` on `mesh` and `bvh` in a folder of its own:
/// how it ended and its stderr.
fn fit_and_write(
    name: &str,
    mesh: &personviewer::model::mesh::ObjMesh,
    bvh: &Bvh,
) -> (Output, String) {
    let dir = TempDir::new("fit-and-write");
    let (mesh_path, motion_path) = write_mesh_and_motion(&dir.0, name, mesh, bvh);
    let s = |p: &Path| p.to_str().expect("a UTF-8 path").to_string();
    let out = program(&[
        &s(&mesh_path),
        &s(&motion_path),
        "--fit",
        "--write",
        "--out-dir",
        &s(&dir.0),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out, stderr)
}

fn program(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .args(args)
        .output()
        .expect("run personviewer")
}

#[test]
fn fit_then_write_gives_a_motion_that_rigs_the_same_read_back_without_fit() {
    let (_, truth) = figure::generate();
    let source = foreign(
        &truth,
        &[Change::Scale(0.01), Change::Facing(180.0), Change::Renamed],
    );
    let inputs = TempDir::new("fit-inputs");
    let (mesh, motion) = write_inputs(&inputs.0, &source.bvh);
    let (first, second) = (TempDir::new("fit-first"), TempDir::new("fit-second"));
    let s = |p: &Path| p.to_str().expect("a UTF-8 path").to_string();
    let fitted = program(&[
        &s(&mesh),
        &s(&motion),
        "--fit",
        "--write",
        "--out-dir",
        &s(&first.0),
        "-q",
    ]);
    assert!(fitted.status.success(), "--fit --write: {fitted:?}");
    let again = first.0.join("motionout.bvh");
    let plain = program(&[
        &s(&mesh),
        &s(&again),
        "--write",
        "--out-dir",
        &s(&second.0),
        "-q",
    ]);
    assert!(plain.status.success(), "motionout.bvh read back: {plain:?}");
    assert!(plain.stderr.is_empty(), "no warning read back: {plain:?}");
    for file in ["W.out", "S.out", "motionout.bvh"] {
        assert!(
            std::fs::read(first.0.join(file)).expect(file)
                == std::fs::read(second.0.join(file)).expect(file),
            "{file}: expected the same file fitted and read back"
        );
    }
    let written = read_bvh(&again).expect("motionout.bvh reads");
    assert_eq!(
        written.nodes[3].name, source.bvh.nodes[3].name,
        "the source's names"
    );
}

#[test]
fn fit_goes_with_pose_out_render_and_gltf() {
    // --write --fit is the read-back test above; the viewer takes --fit as these do.
    let (_, truth) = figure::generate();
    let source = foreign(&truth, &[Change::Scale(100.0), Change::ArmsDown(60.0)]);
    let inputs = TempDir::new("fit-actions");
    let (mesh, motion) = write_inputs(&inputs.0, &source.bvh);
    let s = |p: &Path| p.to_str().expect("a UTF-8 path").to_string();
    let posed = inputs.0.join("posed.obj");
    let out = program(&[
        &s(&mesh),
        &s(&motion),
        "--fit",
        "--pose-out",
        &s(&posed),
        "--frame",
        "40",
    ]);
    assert!(out.status.success(), "--fit --pose-out: {out:?}");
    // (§16's warning of vertices that see only far bones may come, as for any rig.)
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("lie outside the mesh"),
        "a fitted skeleton draws no warning that it lies outside the mesh: {out:?}"
    );
    let picture = inputs.0.join("fitted.png");
    let out = program(&[
        &s(&mesh),
        &s(&motion),
        "--fit",
        "--render",
        &s(&picture),
        "--frame",
        "40",
        "-q",
    ]);
    assert!(
        out.status.success() && picture.exists(),
        "--fit --render: {out:?}"
    );
    let glb = inputs.0.join("figure.glb");
    let out = program(&[&s(&mesh), &s(&motion), "--fit", "--gltf", &s(&glb), "-q"]);
    assert!(
        out.status.success() && glb.exists(),
        "--fit --gltf: {out:?}"
    );
}

#[test]
fn a_skeleton_mostly_outside_the_mesh_draws_a_warning_that_names_fit() {
    let (_, truth) = figure::generate();
    let source = foreign(&truth, &[Change::Scale(100.0)]);
    let inputs = TempDir::new("fit-warning");
    let (mesh, motion) = write_inputs(&inputs.0, &source.bvh);
    let s = |p: &Path| p.to_str().expect("a UTF-8 path").to_string();
    let posed = inputs.0.join("posed.obj");
    let out = program(&[
        &s(&mesh),
        &s(&motion),
        "--pose-out",
        &s(&posed),
        "--frame",
        "0",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "only a warning: {out:?}");
    assert!(
        stderr.contains("warning")
            && stderr.contains("lie outside the mesh")
            && stderr.contains("--fit"),
        "expected a warning naming --fit, got {stderr}"
    );
}

#[test]
fn a_mesh_with_no_inside_and_a_skeleton_with_no_person_are_one_line_exit_2_nothing_written() {
    let inputs = TempDir::new("fit-errors");
    let (_, truth) = figure::generate();
    let (figure_mesh, figure_motion) = write_inputs(&inputs.0, &truth);
    let sheet = inputs.0.join("sheet.obj");
    std::fs::write(
        &sheet,
        "v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n",
    )
    .expect("write the sheet");
    let chain = Path::new(CORPUS).join("ok.bvh");
    let boxed = Path::new(CORPUS).join("ok.obj");
    let s = |p: &Path| p.to_str().expect("a UTF-8 path").to_string();
    for (mesh, motion, names, says) in [
        (&sheet, &figure_motion, "sheet.obj", "no inside"),
        (&boxed, &figure_motion, "ok.obj", "mesh"),
        (&figure_mesh, &chain, "ok.bvh", "skeleton"),
    ] {
        let out_dir = TempDir::new("fit-errors-out");
        // Quiet: a fit of over a second says so first, and only the error line is checked.
        let out = program(&[
            &s(mesh),
            &s(motion),
            "--fit",
            "--write",
            "--out-dir",
            &s(&out_dir.0),
            "-q",
        ]);
        let line = one_line_failure(&out, names);
        assert!(
            line.contains(names) && line.contains(says),
            "expected the line to name {names} and say '{says}', got {line}"
        );
        assert!(
            out_dir.entries().is_empty(),
            "{names}: nothing written, found {:?}",
            out_dir.entries()
        );
    }
}

/// `mesh` with only the faces whose corners' positions `keep` keeps.
fn faces_kept(
    mesh: &personviewer::model::mesh::ObjMesh,
    keep: impl Fn(&[DVec3]) -> bool,
) -> personviewer::model::mesh::ObjMesh {
    let mut kept = mesh.clone();
    kept.corners.clear();
    kept.face_start = vec![0];
    for face in mesh.faces() {
        let corners: Vec<DVec3> = face.iter().map(|c| mesh.positions[c.v as usize]).collect();
        if keep(&corners) {
            kept.corners.extend_from_slice(face);
            kept.face_start.push(kept.corners.len() as u32);
        }
    }
    kept
}

/// The default figure with every face that has a corner above its neck joint left out (an
/// open neck: a character whose head is another file), its skeleton, and the cut's height.
fn headless_figure() -> (personviewer::model::mesh::ObjMesh, Bvh, f64) {
    let (mesh, bvh) = figure::generate();
    let rest = Skeleton::new(&bvh).rest_positions();
    let neck = bvh
        .nodes
        .iter()
        .position(|n| n.name == "Neck")
        .expect("a Neck");
    let cut = rest[neck].y;
    let headless = faces_kept(&mesh, |corners| corners.iter().all(|p| p.y < cut));
    assert!(
        headless.face_count() < mesh.face_count(),
        "the head was cut off"
    );
    (headless, bvh, cut)
}

/// Onto its own skeleton a body without a head fits: the artist's head stands in for the
/// missing extremity, and the pinned joints land on the artist's.
#[test]
fn a_headless_body_fits_onto_its_own_skeleton() {
    use personviewer::fit::fit_to_own;
    let (headless, bvh, _) = headless_figure();
    let rest = Skeleton::new(&bvh).rest_positions();
    let own = own_skeleton(&bvh);
    let fitted = fit_to_own(&headless, &bvh, &own)
        .unwrap_or_else(|e| panic!("onto its own skeleton a headless body fits: {e:?}"));
    let fitted_rest = Skeleton::new(&fitted.bvh).rest_positions();
    let height = fit_check::mesh_height(&figure::generate().0);
    for name in ["Head", "Neck", "LeftArm", "RightUpLeg", "LeftFoot"] {
        let n = bvh.nodes.iter().position(|x| x.name == name).expect(name);
        let off = fitted_rest[n].distance(rest[n]) / height;
        assert!(
            off < 1e-6,
            "{name}: pinned on the artist's joint, {off:.2e} of the height off"
        );
    }
}

/// From its shape alone a body without a head (four extremities: two legs, two arms and an
/// open neck) fits too (it was refused: "the mesh has 4 extremities"): a head stands in for the
/// missing one straight up from the body's middle, the skeleton's head above the open neck as
/// the skeleton's proportions put it, the other joints where they would be with the head on.
#[test]
fn a_headless_body_fits_from_its_shape_alone_with_its_head_above_the_neck() {
    let (mesh, _) = figure::generate();
    let (headless, bvh, cut) = headless_figure();
    let height = fit_check::mesh_height(&mesh);
    let whole =
        Skeleton::new(&fit(&mesh, &bvh).expect("the whole figure fits").bvh).rest_positions();
    let fitted = fit(&headless, &bvh)
        .unwrap_or_else(|e| panic!("from its shape alone a headless body fits: {e:?}"));
    let rest = Skeleton::new(&fitted.bvh).rest_positions();
    let truth = Skeleton::new(&bvh).rest_positions();
    let node = |name: &str| bvh.nodes.iter().position(|x| x.name == name).expect(name);
    let mut failures = Vec::new();
    for name in fit_check::HUMANOID.iter().filter(|&&n| n != "Head") {
        let n = node(name);
        let off = rest[n].distance(whole[n]) / height;
        if off > 0.01 {
            failures.push(format!(
                "{name}: {:.2} % from the whole figure's fit",
                100.0 * off
            ));
        }
    }
    let head = rest[node("Head")];
    if head.y <= cut {
        failures.push(format!(
            "Head at {:.3}, not above the cut at {cut:.3}",
            head.y
        ));
    }
    let off = head.distance(truth[node("Head")]) / height;
    if off > 0.04 {
        failures.push(format!("Head {:.2} % from the figure's own", 100.0 * off));
    }
    assert!(
        failures.is_empty(),
        "expected the 12 other humanoid joints within 1 % of the height of the whole figure's \
         fit and the head above the neck within 4 % of the figure's own:\n{}",
        failures.join("\n")
    );
    // The program says so, and goes on.
    let (out, stderr) = fit_and_write("headless.obj", &headless, &bvh);
    assert!(
        out.status.success() && stderr.contains("headless.obj: the mesh has no head"),
        "expected exit 0 and a line that the mesh has no head, got {:?}: {stderr}",
        out.status
    );
}

/// `bvh`'s skeleton as a skin's joints: every joint (not the End Sites) at its rest place, all
/// weighted.
fn own_skeleton(bvh: &Bvh) -> personviewer::model::character::OwnSkeleton {
    use personviewer::model::character::{OwnJoint, OwnSkeleton};
    let rest = Skeleton::new(bvh).rest_positions();
    let mut number = vec![None; bvh.nodes.len()];
    let mut joints = Vec::new();
    for (n, node) in bvh.nodes.iter().enumerate() {
        if node.kind == personviewer::model::motion::NodeKind::EndSite {
            continue;
        }
        number[n] = Some(joints.len());
        joints.push(OwnJoint {
            name: node.name.clone(),
            parent: node.parent.and_then(|p| number[p]),
            position: rest[n],
            weighted: true,
        });
    }
    OwnSkeleton { joints }
}

/// A character whose head joint lies far below its crown (Kenney's big head: the end marker a
/// quarter of the height above the head joint, so the skeleton's head extremity is only that
/// marker): a foreign skeleton's head is pinned on the artist's head joint, not on the crown
/// (it was, 27 % of the height above it).
#[test]
fn a_head_joint_far_below_its_crown_is_pinned_on_the_head_joint() {
    use personviewer::fit::fit_to_own;
    use personviewer::model::character::OwnJoint;
    let (mesh, bvh) = figure::generate();
    let rest = Skeleton::new(&bvh).rest_positions();
    let height = fit_check::mesh_height(&mesh);
    let mut own = own_skeleton(&bvh);
    let head = own
        .joints
        .iter()
        .position(|j| j.name == "Head")
        .expect("the figure has a Head");
    let crown = own.joints[head].position + DVec3::new(0.0, 0.25 * height, 0.0);
    own.joints.push(OwnJoint {
        name: "HeadTop_End".to_string(),
        parent: Some(head),
        position: crown,
        weighted: false,
    });
    let fitted = fit_to_own(&mesh, &bvh, &own).expect("fits onto its own skeleton");
    let fitted_rest = Skeleton::new(&fitted.bvh).rest_positions();
    for name in ["Head", "Neck"] {
        let n = bvh.nodes.iter().position(|x| x.name == name).expect(name);
        let off = fitted_rest[n].distance(rest[n]) / height;
        assert!(
            off < 1e-6,
            "{name}: expected on the artist's {name}, {:.2} % of the height off",
            100.0 * off
        );
    }
}

/// An IK rig (RobotExpressive's, Quaternius'): the legs' chains stop at the knees and each
/// foot is a target hung from the root on the floor below its knee. A foreign skeleton's hips,
/// knees and ankles land on the artist's hips, knees and feet (before, its hips were pinned on
/// the feet, as if the root's two one-joint chains to them were the legs).
#[test]
fn an_ik_rigs_feet_hung_from_the_root_end_its_legs() {
    use personviewer::fit::fit_to_own;
    use personviewer::model::character::{OwnJoint, OwnSkeleton};
    let (mesh, bvh) = figure::generate();
    let rest = Skeleton::new(&bvh).rest_positions();
    let height = fit_check::mesh_height(&mesh);
    let node = |name: &str| bvh.nodes.iter().position(|x| x.name == name).expect(name);
    let full = own_skeleton(&bvh);
    // The root on the floor, the figure's joints above it but the feet and toes, and the two
    // feet as IK targets hung from the root.
    let floor = OwnJoint {
        name: "Root".to_string(),
        parent: None,
        position: DVec3::new(rest[node("Hips")].x, 0.0, rest[node("Hips")].z),
        weighted: false,
    };
    let mut joints = vec![floor];
    let mut number = vec![None; full.joints.len()];
    for (k, joint) in full.joints.iter().enumerate() {
        if joint.name.contains("Foot") || joint.name.contains("Toe") {
            continue;
        }
        number[k] = Some(joints.len());
        joints.push(OwnJoint {
            parent: Some(joint.parent.and_then(|p| number[p]).unwrap_or(0)),
            ..joint.clone()
        });
    }
    for side in ["Left", "Right"] {
        joints.push(OwnJoint {
            name: format!("{side}FootIK"),
            parent: Some(0),
            position: rest[node(&format!("{side}Foot"))],
            weighted: true,
        });
    }
    let own = OwnSkeleton { joints };
    let fitted = fit_to_own(&mesh, &bvh, &own).expect("fits onto its own skeleton");
    let fitted_rest = Skeleton::new(&fitted.bvh).rest_positions();
    for side in ["Left", "Right"] {
        for joint in ["UpLeg", "Leg", "Foot"] {
            let name = format!("{side}{joint}");
            let n = node(&name);
            let off = fitted_rest[n].distance(rest[n]) / height;
            assert!(
                off < 1e-6,
                "{name}: expected on the artist's (the foot: its IK target), {:.2} % of the height off",
                100.0 * off
            );
        }
    }
}

/// The default figure with its hands cut off at the wrists (faces wholly beyond each wrist
/// joint along its forearm) and each forearm in a gauntlet (a box wider than the upper arm,
/// from the cuff to just short of the elbow), as Mixamo's Ely has them; and the wrists' rest
/// positions.
fn handless_figure() -> (personviewer::model::mesh::ObjMesh, Bvh, [DVec3; 2]) {
    let (mesh, bvh) = figure::generate();
    let rest = Skeleton::new(&bvh).rest_positions();
    let node = |name: &str| bvh.nodes.iter().position(|x| x.name == name).expect(name);
    let arms = [("LeftForeArm", "LeftHand"), ("RightForeArm", "RightHand")]
        .map(|(elbow, wrist)| (rest[node(elbow)], rest[node(wrist)]));
    let beyond = |p: DVec3| {
        arms.iter()
            .any(|&(elbow, wrist)| (p - wrist).dot(wrist - elbow) > 0.0)
    };
    let mut handless = faces_kept(&mesh, |corners| !corners.iter().all(|&p| beyond(p)));
    assert!(
        handless.face_count() < mesh.face_count(),
        "the hands were cut off"
    );
    for (elbow, wrist) in arms {
        let from = elbow.lerp(wrist, 0.08);
        add_box(
            &mut handless,
            0.5 * (from + wrist),
            DVec3::new(0.5 * (wrist.x - from.x).abs(), 0.55, 0.55),
        );
    }
    (handless, bvh, arms.map(|a| a.1))
}

/// From its shape alone a body without hands fits with its wrists at the cuffs and its elbows
/// at the narrowing above the gauntlets, whatever the skeleton's proportions. The narrowing
/// would make a "hand" of more of the arm than a hand takes (read as the wrist, the elbow lay
/// 14.7 % of the height inside the cuff): what lies beyond it is a forearm, and the arm ends at
/// the wrist. (Before, the skeleton's hand was scaled in from the cuff: 3.9 % of the height
/// with the figure's hand, 6.3 % on Mixamo's Ely with the CMU run's longer one.)
#[test]
fn a_handless_body_fits_from_its_shape_alone_with_its_wrists_at_the_cuffs() {
    let (mesh, _) = figure::generate();
    let (handless, bvh, wrists) = handless_figure();
    let height = fit_check::mesh_height(&mesh);
    let shape = mesh_shape(&handless, GRID_CELLS).expect("the handless figure has an inside");
    let rest = Skeleton::new(&bvh).rest_positions();
    let node = |name: &str| bvh.nodes.iter().position(|x| x.name == name).expect(name);
    let mut failures = Vec::new();
    for (what, changes) in variants() {
        let source = foreign(&bvh, &changes);
        let fitted = fit_into(&shape, &source.bvh)
            .unwrap_or_else(|e| panic!("{what}: from its shape alone a handless body fits: {e:?}"));
        let fitted_rest = Skeleton::new(&fitted.bvh).rest_positions();
        let sides = [("LeftHand", "LeftForeArm"), ("RightHand", "RightForeArm")];
        for ((wrist, elbow), cuff) in sides.into_iter().zip(wrists) {
            for (name, expected) in [(wrist, cuff), (elbow, rest[node(elbow)])] {
                let off = fitted_rest[source.node(name)].distance(expected) / height;
                if off > 0.02 {
                    failures.push(format!("{what}: {name} {:.2} %", 100.0 * off));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "expected each wrist within 2 % of the height of its cuff (the figure's own wrist) and \
         each elbow of the figure's own, for every skeleton; off:\n{}",
        failures.join("\n")
    );
}
