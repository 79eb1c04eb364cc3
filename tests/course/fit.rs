//! `--fit` on the course meshes (spec §13): foreign skeletons made from rundive's rest pose (the
//! true skeleton of person-small and person-tiny) and from the default figure's, fitted into
//! person-small, person-tiny and the figure, each against the mesh's true joints.
//! (tests/fitting.rs checks the same on the project's own figure alone.)

use std::path::Path;

use glam::DVec3;
use personviewer::figure;
use personviewer::fit::{fit_into, mesh_shape, GRID_CELLS};
use personviewer::io::bvh::read_bvh;
use personviewer::io::obj::read_obj;
use personviewer::model::mesh::ObjMesh;
use personviewer::model::motion::Bvh;

use crate::data::{data, MOTION};
use crate::fit_check::{accuracy, box_scaled, foreign, motion_error, Change, TARGET};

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
        ("facing −X", vec![Facing(-90.0)]),
        ("renamed j1…", vec![Renamed]),
        ("fingers", vec![Fingers]),
        ("fewer joints", vec![Fewer]),
    ]
}

/// The meshes with their true skeletons.
fn meshes() -> Vec<(&'static str, ObjMesh, Bvh)> {
    let rundive = read_bvh(Path::new(MOTION)).expect("rundive reads");
    let (figure_mesh, figure_bvh) = figure::generate();
    vec![
        (
            "person-small",
            read_obj(&data("person-small.obj")).expect("reads"),
            rundive.clone(),
        ),
        (
            "person-tiny",
            read_obj(&data("person-tiny.obj")).expect("reads"),
            rundive,
        ),
        ("figure", figure_mesh, figure_bvh),
    ]
}

#[test]
fn foreign_skeletons_from_rundive_and_the_figure_fit_into_every_mesh() {
    let rundive = read_bvh(Path::new(MOTION)).expect("rundive reads");
    let (_, figure_bvh) = figure::generate();
    let mut failures = Vec::new();
    for (mesh_name, mesh, truth) in meshes() {
        let shape = mesh_shape(&mesh, GRID_CELLS).expect("the mesh has an inside");
        for (skeleton_name, skeleton) in [("rundive", &rundive), ("figure", &figure_bvh)] {
            for (what, changes) in variants() {
                let source = foreign(skeleton, &changes);
                let label = format!("{skeleton_name} {what} | {mesh_name}");
                let fitted = match fit_into(&shape, &source.bvh) {
                    Ok(f) => f,
                    Err(e) => {
                        failures.push(format!("{label}: no fit: {e:?}"));
                        continue;
                    }
                };
                let a = accuracy(&mesh, &truth, &source, &fitted.bvh);
                eprintln!("{}", a.table_row(&label));
                if !a.meets_target() {
                    failures.push(format!("{label}: {a:?}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{TARGET}:\n{}", failures.join("\n"));
}

#[test]
fn rundive_retargeted_onto_a_fitted_skeleton_points_every_bone_as_the_source_does() {
    let rundive = read_bvh(Path::new(MOTION)).expect("rundive reads");
    let mesh = read_obj(&data("person-small.obj")).expect("reads");
    let shape = mesh_shape(&mesh, GRID_CELLS).expect("an inside");
    for changes in [
        vec![Change::ArmsDown(60.0), Change::Facing(90.0)],
        vec![Change::Scale(100.0), Change::Fewer, Change::Renamed],
    ] {
        let source = foreign(&rundive, &changes);
        let fitted = fit_into(&shape, &source.bvh).expect("a fit");
        let (direction, twist) = motion_error(&source.bvh, &fitted.bvh, fitted.turn);
        assert!(
            direction <= 1.0 && twist <= 1.0,
            "{changes:?}: expected every bone within 1° of its source's direction and turn, \
             found {direction:.4}° and {twist:.4}°"
        );
    }
}

#[test]
fn the_rig_of_a_fitted_rundive_leaves_no_more_blind_pieces_than_the_true_one() {
    let rundive = read_bvh(Path::new(MOTION)).expect("rundive reads");
    for mesh_name in ["person-small.obj", "person-tiny.obj"] {
        let mesh = read_obj(&data(mesh_name)).expect("reads");
        let blind = |bvh: &Bvh| {
            personviewer::rig::rig(
                &mesh,
                &personviewer::model::skeleton::Skeleton::new(bvh),
                &mut |_| (),
            )
            .expect("the mesh rigs")
            .fallback_components
        };
        let own = blind(&rundive);
        let source = foreign(&rundive, &[Change::ArmsDown(60.0), Change::Scale(0.01)]);
        let shape = mesh_shape(&mesh, GRID_CELLS).expect("an inside");
        let fitted = fit_into(&shape, &source.bvh).expect("a fit").bvh;
        assert!(
            blind(&fitted) <= own,
            "{mesh_name}: {} pieces see no bone, the true skeleton leaves {own}",
            blind(&fitted)
        );
    }
}

#[test]
fn the_fit_is_nearer_the_true_joints_than_the_skeleton_scaled_to_the_mesh_box() {
    let rundive = read_bvh(Path::new(MOTION)).expect("rundive reads");
    let (_, figure_bvh) = figure::generate();
    for (mesh_name, mesh, truth) in meshes() {
        let shape = mesh_shape(&mesh, GRID_CELLS).expect("the mesh has an inside");
        for (skeleton_name, skeleton) in [("rundive", &rundive), ("figure", &figure_bvh)] {
            for changes in [
                vec![],
                vec![Change::Limbs(1.25, 0.75)],
                vec![Change::Limbs(0.75, 1.25)],
                vec![Change::ArmsDown(60.0)],
                vec![Change::Fewer],
            ] {
                let source = foreign(skeleton, &changes);
                let fitted = fit_into(&shape, &source.bvh).expect("a fit");
                let boxed = box_scaled(&source.bvh, &mesh, fitted.turn);
                let (fit, base) = (
                    accuracy(&mesh, &truth, &source, &fitted.bvh),
                    accuracy(&mesh, &truth, &source, &boxed),
                );
                eprintln!(
                    "baseline | {skeleton_name} {changes:?} | {mesh_name} | {:.2} % | {:.2} % | {} of {} |",
                    100.0 * base.mean,
                    100.0 * base.worst,
                    base.outside,
                    base.joints
                );
                assert!(
                    fit.mean < base.mean && fit.outside <= base.outside,
                    "{skeleton_name} {changes:?} in {mesh_name}: the fit ({fit:?}) should beat the box ({base:?})"
                );
            }
        }
    }
}
