//! `--pose-out FILE.obj --frame N --skin METHOD` (SPEC §9), run as a user runs it, on
//! person-tiny + rundive: the file reads back as the same mesh (vertex count, faces) with the
//! skinned positions and normals of the library's f64 path.

use std::path::{Path, PathBuf};
use std::process::Command;

use personviewer::app::scene::{load_scene, Reporter};
use personviewer::io::obj::read_obj;
use personviewer::skinning::SkinMethod;

const MESH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/person-tiny.obj"
);
const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/rundive.bvh");

/// A fresh, empty directory for one test's files.
fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("personviewer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary directory");
    dir
}

fn pose_out(file: &Path, frame: &str, skin: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .args([MESH, MOTION, "--pose-out"])
        .arg(file)
        .args(["--frame", frame, "--skin", skin])
        .output()
        .expect("personviewer runs")
}

#[test]
fn pose_out_writes_the_mesh_skinned_at_the_frame() {
    let dir = scratch_dir("pose-out");
    let scene = load_scene(
        Path::new(MESH),
        Path::new(MOTION),
        &Reporter { quiet: true },
    )
    .expect("person-tiny and rundive load");
    let skinning = scene.skinning();
    let frame = 300;
    let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
    for method in SkinMethod::ALL {
        let file = dir.join(format!("pose-{}.obj", method.name()));
        let output = pose_out(&file, &frame.to_string(), method.name());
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
        "person-tiny's vertices should carry their own vn"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pose_out_refuses_a_frame_past_the_end_of_the_motion() {
    let dir = scratch_dir("pose-out-range");
    let file = dir.join("pose.obj");
    // rundive has 427 frames: 0 to 426.
    let output = pose_out(&file, "427", "linear");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(2),
        "a frame past the end should exit with status 2, stderr: {stderr}"
    );
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    // The frame is refused as soon as the motion is read, before the rig: so not even
    // person-tiny's note about its blind pieces (printed after the rig) comes first.
    assert!(
        lines.len() == 1,
        "exactly one error line, before any rig note, got: {stderr}"
    );
    let last = lines.last().copied().unwrap_or("");
    assert!(
        last.starts_with("personviewer: ") && last.contains("427") && last.contains("0 to 426"),
        "the error should name the frame and the frames there are, got: {stderr}"
    );
    assert!(!file.exists(), "nothing should be written for a bad frame");
    let leftovers: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
    assert!(
        leftovers.is_empty(),
        "no temporary file should be left: {leftovers:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
