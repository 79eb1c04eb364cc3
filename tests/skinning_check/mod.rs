//! Skinning checked on a rigged figure (spec §3, §7): `b` against a plain dense reference
//! written here (every bone, full W), the render path (f32) against the f64 path for all three
//! methods, the rest pose against the input mesh, and `--pose-out` run as a user runs it.
//! Used by `skinning_person.rs` and `skinning_pose_out.rs` on the project's own figure and by
//! the course suite on person-small and person-tiny.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::Path;
use std::process::Command;

use crate::common::figure_height;
use crate::common::one_line_failure;
use glam::{DMat4, DVec3};
use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::io::obj::read_obj;
use personviewer::skinning::Vertex;
use personviewer::skinning::{Kernels, SkinMethod, Skinning, WEIGHT_PRUNE_TOTAL};

/// Linear blend skinning the obvious way: for every vertex, every bone, with the weights
/// `weight(i, j)`; normals through the blended linear part, renormalised.
fn reference_linear(
    scene: &Scene,
    transforms: &[DMat4],
    weight: impl Fn(usize, usize) -> f64,
) -> (Vec<DVec3>, Vec<DVec3>) {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..scene.mesh.positions.len() {
        let v = scene.mesh.positions[i];
        let n = scene.rest_normals[i];
        let mut p = DVec3::ZERO;
        let mut m = DVec3::ZERO;
        for (j, transform) in transforms.iter().enumerate() {
            let w = weight(i, j);
            p += w * transform.transform_point3(v);
            m += w * transform.transform_vector3(n);
        }
        positions.push(p);
        normals.push(m.normalize());
    }
    (positions, normals)
}

fn max_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| x.distance(*y))
        .fold(0.0, f64::max)
}

/// Row i of W as the issue allows it to be stored: the smallest weights dropped while
/// together they sum to at most `WEIGHT_PRUNE_TOTAL`, the rest renormalised.
fn pruned_row(scene: &Scene, i: usize) -> Vec<(usize, f64)> {
    let mut row: Vec<(usize, f64)> = (0..scene.rig.bone_count)
        .map(|j| (j, scene.rig.weight(i, j)))
        .collect();
    // Smallest first; of equal weights the higher bone id goes first (as the library does).
    row.sort_by(|a, b| a.1.abs().total_cmp(&b.1.abs()).then(b.0.cmp(&a.0)));
    let mut dropped = 0.0;
    let mut first_kept = 0;
    while first_kept < row.len() && dropped + row[first_kept].1.abs() <= WEIGHT_PRUNE_TOTAL {
        dropped += row[first_kept].1.abs();
        first_kept += 1;
    }
    let kept = &row[first_kept..];
    let total: f64 = kept.iter().map(|r| r.1).sum();
    kept.iter().map(|&(j, w)| (j, w / total)).collect()
}

pub fn weights_are_pruned_rows_that_sum_to_one_heaviest_first(
    scene: &Scene,
    skinning: &Skinning,
    name: &str,
) {
    let v = scene.mesh.positions.len();
    println!(
        "{name}: {} vertices, {} bones, {} weights kept of {} (mean {:.2} per vertex), {} bone sets for B",
        v,
        scene.rig.bone_count,
        skinning.influence_count(),
        v * scene.rig.bone_count,
        skinning.influence_count() as f64 / v as f64,
        skinning.spherical_set_count()
    );
    for i in 0..v {
        let row: Vec<(usize, f64)> = skinning.influences_of(i).collect();
        assert!(
            row.windows(2).all(|p| p[0].1 >= p[1].1),
            "weights of vertex {} should be stored heaviest first: {row:?}",
            i + 1
        );
        let mut stored = row.clone();
        stored.sort_by_key(|r| r.0);
        let mut expected = pruned_row(scene, i);
        expected.sort_by_key(|r| r.0);
        assert_eq!(
            stored.iter().map(|r| r.0).collect::<Vec<_>>(),
            expected.iter().map(|r| r.0).collect::<Vec<_>>(),
            "vertex {}: the kept bones should be those left after dropping the smallest weights summing to at most {WEIGHT_PRUNE_TOTAL}",
            i + 1
        );
        for (s, e) in stored.iter().zip(&expected) {
            assert!(
                (s.1 - e.1).abs() <= 1e-15,
                "vertex {}, bone {}: kept weight should be {} (renormalised), is {}",
                i + 1,
                s.0 + 1,
                e.1,
                s.1
            );
        }
    }
}

pub fn linear_agrees_with_a_dense_reference_at_several_frames(
    scene: &Scene,
    skinning: &Skinning,
    frames: &[usize],
) {
    let height = figure_height(&scene.mesh.positions);
    let v = scene.mesh.positions.len();
    let b = scene.rig.bone_count;
    let mut pruned = vec![0.0; v * b];
    for i in 0..v {
        for (j, w) in pruned_row(scene, i) {
            pruned[i * b + j] = w;
        }
    }
    for &frame in frames {
        let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
        let (positions, normals) = skinning.skin_f64(SkinMethod::Linear, &transforms);

        // The arithmetic: the same (pruned) weights give the same figure to 1e-9.
        let (same_w, same_w_normals) =
            reference_linear(scene, &transforms, |i, j| pruned[i * b + j]);
        let position_error = max_distance(&positions, &same_w);
        let normal_error = max_distance(&normals, &same_w_normals);
        assert!(
            position_error <= 1e-9 && normal_error <= 1e-9,
            "frame {frame}: b should match the dense reference with the pruned W to 1e-9, differs by {position_error:e} (positions) and {normal_error:e} (normals)"
        );

        // The pruning: within 1e-6 of the figure's height of the full-W result.
        let (full_w, _) = reference_linear(scene, &transforms, |i, j| scene.rig.weight(i, j));
        let pruning_error = max_distance(&positions, &full_w);
        println!(
            "frame {frame}: |b − dense(pruned W)| = {position_error:.2e}, |b − dense(full W)| = {pruning_error:.2e} = {:.2e} × height",
            pruning_error / height
        );
        assert!(
            pruning_error <= 1e-6 * height,
            "frame {frame}: pruning W (dropped total ≤ {WEIGHT_PRUNE_TOTAL}) should move no vertex more than 1e-6 × height ({:e}) from the full-W result, moved one by {pruning_error:e}",
            1e-6 * height
        );
    }
}

pub fn rest_pose_gives_the_input_mesh_back_under_all_three(scene: &Scene, skinning: &Skinning) {
    let identities = scene.skeleton.bone_transforms_at(&scene.bvh, None);
    for method in SkinMethod::ALL {
        let (positions, normals) = skinning.skin_f64(method, &identities);
        let position_error = max_distance(&positions, &scene.mesh.positions);
        let normal_error = max_distance(&normals, &scene.rest_normals);
        assert!(
            position_error <= 1e-12 && normal_error <= 1e-12,
            "{}: the rest pose should give the input mesh back to 1e-12, differs by {position_error:e} (positions) and {normal_error:e} (normals)",
            method.name()
        );
    }
}

pub fn render_path_agrees_with_the_f64_path_for_all_three(
    scene: &Scene,
    skinning: &Skinning,
    frames: &[usize],
    name: &str,
) {
    let height = figure_height(&scene.mesh.positions);
    let mut out = vec![Vertex::default(); scene.mesh.positions.len()];
    // Where the CPU has them, the vector kernels must be among those compared (and be what
    // `skin_into` uses): otherwise this test would check the portable ones alone.
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
        assert_eq!(
            skinning.kernels_available(),
            [Kernels::Portable, Kernels::Avx2],
            "{name}'s rows all quantise, so the AVX2 kernels should be available"
        );
    }
    for &frame in frames {
        let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
        for method in SkinMethod::ALL {
            let (positions, normals) = skinning.skin_f64(method, &transforms);
            for kernels in skinning.kernels_available() {
                let path = format!("{kernels:?}");
                out.fill(Vertex::default());
                skinning.skin_into_with(kernels, method, &transforms, &mut out);
                let mut position_error: f64 = 0.0;
                let mut normal_error: f64 = 0.0;
                let mut unit_error: f64 = 0.0;
                for (i, vertex) in out.iter().enumerate() {
                    let p = DVec3::from(vertex.position.map(f64::from));
                    let n = DVec3::from(vertex.normal.map(f64::from));
                    position_error = position_error.max(p.distance(positions[i]));
                    normal_error = normal_error.max(n.distance(normals[i]));
                    unit_error = unit_error.max((n.length() - 1.0).abs());
                }
                // f32 carries about 7 digits: 1e-5 of the height is a generous bound on its
                // rounding, and far below any real difference between methods or frames.
                assert!(
                position_error <= 1e-5 * height && normal_error <= 1e-4 && unit_error <= 1e-5,
                "frame {frame}, {} ({path} kernel): the f32 render path should match the f64 path (positions within {:e}, normals within 1e-4 and unit), differs by {position_error:e}, {normal_error:e}, |n|−1 up to {unit_error:e}",
                method.name(),
                1e-5 * height
            );
            }
        }
    }
}

pub fn the_three_methods_differ_only_where_bones_blend(
    scene: &Scene,
    skinning: &Skinning,
    frame: usize,
    name: &str,
) {
    // Where a vertex's weight sits on one bone the three deformations coincide; they differ
    // at joints. A mix-up of bones or transforms between the methods would show everywhere.
    let height = figure_height(&scene.mesh.positions);
    let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
    let (linear, _) = skinning.skin_f64(SkinMethod::Linear, &transforms);
    let mut rigid_vertices = 0;
    for method in [SkinMethod::Spherical, SkinMethod::DualQuaternion] {
        let (other, _) = skinning.skin_f64(method, &transforms);
        let mut largest: f64 = 0.0;
        for i in 0..linear.len() {
            let heaviest = skinning.influences_of(i).next().map_or(0.0, |(_, w)| w);
            let difference = linear[i].distance(other[i]);
            largest = largest.max(difference);
            if heaviest > 0.999_999 {
                rigid_vertices += 1;
                assert!(
                    difference <= 1e-5 * height,
                    "vertex {} is weighted to one bone, so {} should put it where b does; differs by {difference:e}",
                    i + 1,
                    method.name()
                );
            }
        }
        println!(
            "frame {frame}: largest |{} − linear| = {largest:.4}",
            method.name()
        );
        assert!(
            largest > 1e-3 * height,
            "{} should differ from b somewhere at the joints of frame {frame}, differs by at most {largest:e}",
            method.name()
        );
    }
    assert!(
        rigid_vertices > 0,
        "{name} should have vertices weighted to one bone"
    );
}

fn pose_out(
    mesh: &Path,
    motion: &Path,
    file: &Path,
    frame: &str,
    skin: &str,
) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .arg(mesh)
        .arg(motion)
        .arg("--pose-out")
        .arg(file)
        .args(["--frame", frame, "--skin", skin])
        .output()
        .expect("personviewer runs")
}

/// `--pose-out` of `mesh` + `motion` at `frame` with each method, into `dir`: the file reads
/// back as the same mesh with the skinned positions and normals of the library's f64 path.
pub fn pose_out_writes_the_mesh_skinned_at_the_frame(
    mesh: &Path,
    motion: &Path,
    frame: usize,
    dir: &Path,
) {
    let name = mesh.display();
    let scene = load_scene(mesh, motion, &Reporter { quiet: true }).expect("the figure loads");
    let skinning = scene.skinning();
    let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
    for method in SkinMethod::ALL {
        let file = dir.join(format!("pose-{}.obj", method.name()));
        let output = pose_out(mesh, motion, &file, &frame.to_string(), method.name());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            output.status.success(),
            "--pose-out --skin {} should succeed, exited {:?}: {stderr}",
            method.name(),
            output.status.code()
        );
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert_eq!(
            stdout.trim(),
            file.display().to_string(),
            "--pose-out should list the file it wrote on stdout"
        );

        let posed = read_obj(&file).expect("the posed mesh reads back as OBJ");
        assert_eq!(
            posed.positions.len(),
            scene.mesh.positions.len(),
            "same vertex count"
        );
        assert_eq!(
            posed.normals.len(),
            scene.mesh.normals.len(),
            "same vn count"
        );
        assert_eq!(
            posed.corners, scene.mesh.corners,
            "same faces, corner by corner"
        );
        assert_eq!(
            posed.face_start, scene.mesh.face_start,
            "same face structure"
        );

        let (positions, _) = skinning.skin_f64(method, &transforms);
        let normals = skinning.skin_file_normals(&scene.mesh, method, &transforms);
        for (i, (read, expected)) in posed.positions.iter().zip(&positions).enumerate() {
            assert!(
                read.distance(*expected) <= 1e-12,
                "{}: vertex {} should be written at its skinned position {expected}, is {read}",
                method.name(),
                i + 1
            );
        }
        for (k, (read, expected)) in posed.normals.iter().zip(&normals).enumerate() {
            // Skinning turns a normal and keeps its length (the file's vn need not be unit).
            let length = scene.mesh.normals[k].length();
            assert!(
                read.distance(*expected) <= 1e-12 && (read.length() - length).abs() < 1e-9,
                "{}: vn {} should be the skinned normal {expected} of length {length}, is {read}",
                method.name(),
                k + 1
            );
        }
        // The pose is the frame's, not the rest pose: the figure has moved.
        let moved = posed
            .positions
            .iter()
            .zip(&scene.mesh.positions)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f64::max);
        assert!(
            moved > 1.0,
            "frame {frame} should move the figure, moved at most {moved}"
        );
    }
    // A vn is skinned with the weights of the vertex that uses it: where that vertex's own
    // rest normal is this vn, the skinned vn points where the vertex's skinned normal does.
    let (_, vertex_normals) = skinning.skin_f64(SkinMethod::Linear, &transforms);
    let file_normals = skinning.skin_file_normals(&scene.mesh, SkinMethod::Linear, &transforms);
    let mut checked = 0;
    for (k, normal) in file_normals.iter().enumerate() {
        let owner = scene.mesh.corners.iter().find(|c| c.vn == Some(k as u32));
        if let Some(v) = owner.map(|c| c.v as usize) {
            if scene.mesh.normals[k]
                .normalize()
                .distance(scene.rest_normals[v])
                <= 1e-12
            {
                checked += 1;
                assert!(
                    normal.normalize().distance(vertex_normals[v]) <= 1e-9,
                    "vn {} is vertex {}'s normal and should turn as that vertex's normal does: {} vs {}",
                    k + 1,
                    v + 1,
                    normal.normalize(),
                    vertex_normals[v]
                );
            }
        }
    }
    assert!(
        checked > 0,
        "{name}: the vertices should carry their own vn"
    );
}

/// `--pose-out` at frame `frames` of a motion of `frames` frames, into the empty `dir`:
/// exit status 2, one line naming the frame and the frames there are, before any note of the
/// rig (`mesh` should have a piece that sees no bone, so that there would be one), nothing
/// written.
pub fn pose_out_refuses_a_frame_past_the_end_of_the_motion(
    mesh: &Path,
    motion: &Path,
    frames: usize,
    dir: &Path,
) {
    let file = dir.join("pose.obj");
    let output = pose_out(mesh, motion, &file, &frames.to_string(), "linear");
    // The frame is refused as soon as the motion is read, before the rig: so not even the
    // note about the mesh's blind pieces (printed after the rig) comes first.
    let line = one_line_failure(&output, "a frame past the end, before any rig note");
    assert!(
        line.contains(&frames.to_string()) && line.contains(&format!("0 to {}", frames - 1)),
        "the error should name the frame and the frames there are, got: {line}"
    );
    assert!(!file.exists(), "nothing should be written for a bad frame");
    let leftovers: Vec<_> = std::fs::read_dir(dir).expect("dir").collect();
    assert!(
        leftovers.is_empty(),
        "no temporary file should be left: {leftovers:?}"
    );
}
