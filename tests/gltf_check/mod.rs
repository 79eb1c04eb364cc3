//! Checks of a glTF export shared by `gltf_export.rs` (the project's own figures) and the
//! course suite's `course/gltf.rs` (the course meshes): the Khronos glTF Validator run
//! through `scripts/validate_gltf.js`, and a reader of our own over the `gltf` crate that
//! plays the file by the glTF rules (node TRS animated by LINEAR samplers, joint matrices =
//! global joint transform × inverse bind matrix, weighted sum over JOINTS_n/WEIGHTS_n) to
//! compare with the program's own f64 linear blend skinning.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::figure_height;
use glam::{DMat4, DQuat, DVec3};
use personviewer::app::scene::Scene;
use personviewer::model::skeleton::world_transforms;
use personviewer::skinning::SkinMethod;

/// The program, for end-to-end runs.
pub const PROGRAM: &str = env!("CARGO_BIN_EXE_personviewer");

/// What the validator said about one file.
#[derive(Debug)]
pub struct Validation {
    pub errors: u64,
    pub warnings: u64,
    pub infos: u64,
    pub hints: u64,
    /// `CODE (severity) at POINTER: message` for each issue, grouped by code with counts.
    pub summary: String,
}

/// Runs the Khronos glTF Validator on `file` (`scripts/setup.sh` installs it).
pub fn validate(file: &Path) -> Validation {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/validate_gltf.js");
    let validator = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/node_modules/gltf-validator/package.json"
    );
    assert!(
        Path::new(validator).exists(),
        "the Khronos glTF Validator is not installed: run `sh scripts/setup.sh` (or `make test`)"
    );
    let output = Command::new("node")
        .arg(script)
        .arg(file)
        .output()
        .expect("node runs (scripts/setup.sh installs Debian's nodejs)");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = stdout.lines().next().unwrap_or_else(|| {
        panic!(
            "the validator printed no report for {}: {}",
            file.display(),
            String::from_utf8_lossy(&output.stderr)
        )
    });
    let report: serde_json::Value = serde_json::from_str(line).expect("the report is JSON");
    let count = |key: &str| report[key].as_u64().expect("an issue count");
    let mut codes: std::collections::BTreeMap<String, (u64, String)> = Default::default();
    for message in report["messages"].as_array().expect("messages") {
        let code = message["code"].as_str().unwrap_or("?");
        let severity = ["error", "warning", "info", "hint"]
            [message["severity"].as_u64().unwrap_or(0).min(3) as usize];
        let entry = codes.entry(format!("{code} ({severity})")).or_insert((
            0,
            format!(
                "{}: {}",
                message["pointer"].as_str().unwrap_or(""),
                message["message"].as_str().unwrap_or("")
            ),
        ));
        entry.0 += 1;
    }
    let summary = codes
        .iter()
        .map(|(code, (n, first))| format!("{n} × {code}, first at {first}"))
        .collect::<Vec<_>>()
        .join("; ");
    Validation {
        errors: count("numErrors"),
        warnings: count("numWarnings"),
        infos: count("numInfos"),
        hints: count("numHints"),
        summary,
    }
}

/// §12: the validator reports no error and no warning; infos and hints are printed.
pub fn assert_valid(file: &Path) {
    let v = validate(file);
    println!(
        "validator on {}: {} errors, {} warnings, {} infos, {} hints{}{}",
        file.display(),
        v.errors,
        v.warnings,
        v.infos,
        v.hints,
        if v.summary.is_empty() { "" } else { ": " },
        v.summary
    );
    assert!(
        v.errors == 0 && v.warnings == 0,
        "the Khronos glTF Validator should report 0 errors and 0 warnings on {}, got {} errors \
         and {} warnings ({} infos, {} hints): {}",
        file.display(),
        v.errors,
        v.warnings,
        v.infos,
        v.hints,
        v.summary
    );
}

/// Runs `personviewer MESH MOTION --gltf FILE --quiet` and checks it succeeded.
pub fn export(mesh: &Path, motion: &Path, file: &Path) {
    export_with(mesh, motion, file, &[]);
}

/// [`export`] with more arguments (`--influences N`).
pub fn export_with(mesh: &Path, motion: &Path, file: &Path, more: &[&str]) {
    let output = Command::new(PROGRAM)
        .arg(mesh)
        .arg(motion)
        .arg("--gltf")
        .arg(file)
        .arg("--quiet")
        .args(more)
        .output()
        .expect("run personviewer");
    assert!(
        output.status.success(),
        "personviewer --gltf {} should succeed, got {:?}: {}",
        file.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

/// A glTF file read back with the `gltf` crate, buffers loaded.
pub struct ReadBack {
    pub gltf: gltf::Gltf,
    pub buffers: Vec<Vec<u8>>,
}

impl ReadBack {
    /// The one primitive of the one mesh (spec §12).
    pub fn primitive(&self) -> gltf::Primitive<'_> {
        let mesh = self.gltf.meshes().next().expect("one mesh");
        assert_eq!(mesh.primitives().count(), 1, "§12: one primitive");
        mesh.primitives().next().expect("a primitive")
    }
}

/// Reads a `.glb` (its BIN chunk) or a `.gltf` (its buffers by relative URI).
pub fn read_back(file: &Path) -> ReadBack {
    let bytes = std::fs::read(file).expect("read the exported file");
    let gltf = gltf::Gltf::from_slice(&bytes)
        .unwrap_or_else(|e| panic!("the gltf crate should read {}: {e}", file.display()));
    let mut buffers = Vec::new();
    for buffer in gltf.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().expect("a GLB has its BIN chunk"),
            gltf::buffer::Source::Uri(uri) => {
                let path: PathBuf = file.parent().expect("a folder").join(percent_decode(uri));
                std::fs::read(&path)
                    .unwrap_or_else(|e| panic!("the buffer {} should read: {e}", path.display()))
            }
        };
        assert!(
            data.len() >= buffer.length(),
            "buffer {} holds {} bytes, fewer than its byteLength {}",
            buffer.index(),
            data.len(),
            buffer.length()
        );
        buffers.push(data);
    }
    ReadBack { gltf, buffers }
}

fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).expect("ASCII");
            out.push(u8::from_str_radix(hex, 16).expect("a percent escape"));
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).expect("UTF-8 file name")
}

/// One animation channel.
pub struct Track {
    pub node: usize,
    /// `rotation` (else `translation`).
    pub rotation: bool,
    pub times: Vec<f64>,
    /// Keys as 4-vectors: x y z w for a rotation, x y z 0 for a translation.
    pub values: Vec<[f64; 4]>,
}

/// The file's vertices, joints and weights per vertex, and its animation, as the gltf crate
/// reads them.
pub struct Played {
    pub positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    pub indices: Vec<u32>,
    /// Per vertex: (joint index into the skin, weight), every slot of every set.
    pub influences: Vec<Vec<(usize, f64)>>,
    pub joints: Vec<usize>,
    pub inverse_bind: Vec<DMat4>,
    /// Per node: rest translation, rotation (from the node's TRS).
    pub rest: Vec<(DVec3, DQuat)>,
    pub parent: Vec<Option<usize>>,
    pub tracks: Vec<Track>,
    /// The key times of the first track (the frames of the motion).
    pub times: Vec<f64>,
    pub mesh_node: usize,
}

pub fn play(read: &ReadBack) -> Played {
    let gltf = &read.gltf;
    let buffers = |b: gltf::Buffer| Some(&read.buffers[b.index()][..]);
    let primitive = read.primitive();
    let reader = primitive.reader(buffers);
    let positions: Vec<DVec3> = reader
        .read_positions()
        .expect("POSITION")
        .map(|p| glam::Vec3::from(p).as_dvec3())
        .collect();
    let normals: Vec<DVec3> = reader
        .read_normals()
        .expect("NORMAL")
        .map(|n| glam::Vec3::from(n).as_dvec3())
        .collect();
    let indices: Vec<u32> = reader
        .read_indices()
        .map(|i| i.into_u32().collect())
        .unwrap_or_default();
    let mut influences = vec![Vec::new(); positions.len()];
    for set in 0.. {
        let (Some(joints), Some(weights)) = (reader.read_joints(set), reader.read_weights(set))
        else {
            break;
        };
        for ((row, j), w) in influences
            .iter_mut()
            .zip(joints.into_u16())
            .zip(weights.into_f32())
        {
            for k in 0..4 {
                row.push((j[k] as usize, w[k] as f64));
            }
        }
    }
    let skin = gltf.skins().next().expect("one skin");
    let joints: Vec<usize> = skin.joints().map(|n| n.index()).collect();
    let inverse_bind: Vec<DMat4> = skin
        .reader(buffers)
        .read_inverse_bind_matrices()
        .expect("inverseBindMatrices")
        .map(|m| glam::Mat4::from_cols_array_2d(&m).as_dmat4())
        .collect();
    let node_count = gltf.nodes().count();
    let mut parent = vec![None; node_count];
    let mut rest = Vec::with_capacity(node_count);
    let mut mesh_node = usize::MAX;
    for node in gltf.nodes() {
        for child in node.children() {
            parent[child.index()] = Some(node.index());
        }
        let (t, r, s) = node.transform().decomposed();
        assert_eq!(s, [1.0; 3], "no scale in a BVH skeleton");
        rest.push((
            glam::Vec3::from(t).as_dvec3(),
            glam::Quat::from_array(r).as_dquat(),
        ));
        if node.mesh().is_some() {
            mesh_node = node.index();
        }
    }
    let mut tracks = Vec::new();
    for animation in gltf.animations() {
        for channel in animation.channels() {
            assert_eq!(
                channel.sampler().interpolation(),
                gltf::animation::Interpolation::Linear,
                "§12: LINEAR"
            );
            let r = channel.reader(buffers);
            let times: Vec<f64> = r.read_inputs().expect("input").map(f64::from).collect();
            let (rotation, values): (bool, Vec<[f64; 4]>) = match r.read_outputs().expect("output")
            {
                gltf::animation::util::ReadOutputs::Translations(t) => (
                    false,
                    t.map(|v| [v[0] as f64, v[1] as f64, v[2] as f64, 0.0])
                        .collect(),
                ),
                gltf::animation::util::ReadOutputs::Rotations(q) => {
                    (true, q.into_f32().map(|v| v.map(f64::from)).collect())
                }
                _ => panic!("§12: only rotation and translation channels"),
            };
            if rotation {
                // §12: unit quaternions, sign-continuous, so LINEAR's slerp between two keys
                // takes the short way (checked here: playing at the keys alone cannot see it).
                for (k, pair) in values.windows(2).enumerate() {
                    let (a, b) = (DQuat::from_array(pair[0]), DQuat::from_array(pair[1]));
                    assert!(
                        (b.length() - 1.0).abs() < 1e-6 && a.dot(b) >= 0.0,
                        "node {}: rotation keys {k} and {} should be unit quaternions on the \
                         same side of the sphere, are {a} and {b}",
                        channel.target().node().index(),
                        k + 1
                    );
                }
            }
            tracks.push(Track {
                node: channel.target().node().index(),
                rotation,
                times,
                values,
            });
        }
    }
    let times = tracks.first().map(|t| t.times.clone()).unwrap_or_default();
    Played {
        positions,
        normals,
        indices,
        influences,
        joints,
        inverse_bind,
        rest,
        parent,
        tracks,
        times,
        mesh_node,
    }
}

impl Played {
    /// The skinned positions at animation time `t`, by the glTF rules: each channel sampled
    /// LINEAR (lerp, slerp for rotations) at t, node locals T·R, globals down the hierarchy,
    /// joint matrices `global · inverse bind`, and `Σ w · joint matrix · v`.
    pub fn skin_at(&self, t: f64) -> Vec<DVec3> {
        let mut local: Vec<(DVec3, DQuat)> = self.rest.clone();
        for Track {
            node,
            rotation,
            times,
            values,
        } in &self.tracks
        {
            let k = times.partition_point(|&x| x <= t).saturating_sub(1);
            let next = (k + 1).min(times.len() - 1);
            let s = if next == k {
                0.0
            } else {
                ((t - times[k]) / (times[next] - times[k])).clamp(0.0, 1.0)
            };
            let (a, b) = (values[k], values[next]);
            if *rotation {
                let (qa, qb) = (DQuat::from_array(a), DQuat::from_array(b));
                local[*node].1 = qa.slerp(qb, s);
            } else {
                let (va, vb) = (DVec3::new(a[0], a[1], a[2]), DVec3::new(b[0], b[1], b[2]));
                local[*node].0 = va.lerp(vb, s);
            }
        }
        let mut global: Vec<Option<DMat4>> = vec![None; local.len()];
        fn world(
            n: usize,
            local: &[(DVec3, DQuat)],
            parent: &[Option<usize>],
            global: &mut Vec<Option<DMat4>>,
        ) -> DMat4 {
            if let Some(g) = global[n] {
                return g;
            }
            let m = DMat4::from_rotation_translation(local[n].1, local[n].0);
            let g = match parent[n] {
                Some(p) => world(p, local, parent, global) * m,
                None => m,
            };
            global[n] = Some(g);
            g
        }
        let joint_matrices: Vec<DMat4> = self
            .joints
            .iter()
            .zip(&self.inverse_bind)
            .map(|(&node, ibm)| world(node, &local, &self.parent, &mut global) * *ibm)
            .collect();
        self.positions
            .iter()
            .zip(&self.influences)
            .map(|(&p, row)| {
                row.iter()
                    .map(|&(j, w)| joint_matrices[j].transform_point3(p) * w)
                    .sum()
            })
            .collect()
    }
}

/// The file played at the key times of `frames` against the program's f64 linear blend
/// skinning with the full W (what `--pose-out --skin linear` writes) of the same frames: the
/// largest distance over those frames divided by the figure's height (printed per frame). The
/// differences are f32 and the cut to 8 joints per vertex (§12).
pub fn difference_from_linear_skinning(scene: &Scene, played: &Played, frames: &[usize]) -> f64 {
    let skinning = scene.skinning();
    let height = figure_height(&scene.mesh.positions);
    let mut worst: f64 = 0.0;
    for &frame in frames {
        let bones = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
        let ours = skinning.skin_positions_f64(SkinMethod::Linear, &bones);
        let t = played.times[frame];
        let theirs = played.skin_at(t);
        assert_eq!(ours.len(), theirs.len(), "one glTF vertex per OBJ vertex");
        let (at, largest) = largest_distance(&ours, &theirs);
        println!(
            "frame {frame} (t = {t} s): glTF vs linear skinning with the full W: largest \
             difference {:.3e} of the height (vertex {})",
            largest / height,
            at + 1
        );
        worst = worst.max(largest / height);
    }
    worst
}

/// The file played at the key times of `frames` against f64 linear blend skinning with the
/// file's own joints and weights and the program's bone transforms (§3): what is left is f32
/// rounding, so this checks the nodes, the animation and the inverse bind matrices on their
/// own, apart from the 8-joint cut. Returns the largest distance over the frames divided by
/// the figure's height.
pub fn difference_with_the_files_weights(scene: &Scene, played: &Played, frames: &[usize]) -> f64 {
    let height = figure_height(&scene.mesh.positions);
    let mut worst: f64 = 0.0;
    for &frame in frames {
        let world = world_transforms(&scene.bvh, Some(scene.bvh.frame(frame)));
        let joint_motion: Vec<DMat4> = played
            .joints
            .iter()
            .map(|&node| world[node] * scene.skeleton.rest_world_inverse[node])
            .collect();
        let ours: Vec<DVec3> = scene
            .mesh
            .positions
            .iter()
            .zip(&played.influences)
            .map(|(&p, row)| {
                row.iter()
                    .map(|&(j, w)| joint_motion[j].transform_point3(p) * w)
                    .sum()
            })
            .collect();
        let theirs = played.skin_at(played.times[frame]);
        let (at, largest) = largest_distance(&ours, &theirs);
        println!(
            "frame {frame}: glTF vs linear skinning with the file's weights: {:.3e} of the \
             height (vertex {})",
            largest / height,
            at + 1
        );
        worst = worst.max(largest / height);
    }
    worst
}

fn largest_distance(a: &[DVec3], b: &[DVec3]) -> (usize, f64) {
    a.iter()
        .zip(b)
        .map(|(a, b)| a.distance(*b))
        .enumerate()
        .fold(
            (0, 0.0f64),
            |best, (i, d)| if d > best.1 { (i, d) } else { best },
        )
}

/// The file's skinned positions as three.js plays them (`scripts/three_pose.mjs`: GLTFLoader,
/// AnimationMixer, `SkinnedMesh.getVertexPosition`, headless in Node) at every key, one list
/// per motion frame; the positions come back as f32. `scratch` holds the positions file.
pub fn three_js_positions(file: &Path, scratch: &Path) -> Vec<Vec<DVec3>> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/three_pose.mjs");
    let three = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/node_modules/three/package.json"
    );
    assert!(
        Path::new(three).exists(),
        "three.js is not installed: run `sh scripts/setup.sh` (or `make test`)"
    );
    let out = scratch.join("three-positions.bin");
    let output = Command::new("node")
        .arg(script)
        .arg(file)
        .arg(&out)
        .arg("all")
        .output()
        .expect("node runs (scripts/setup.sh installs Debian's nodejs)");
    assert!(
        output.status.success(),
        "three.js should load and play {}: {}",
        file.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&output.stdout).expect("three_pose.mjs prints one JSON line");
    let vertices = report["vertices"].as_u64().expect("a vertex count") as usize;
    let bytes = std::fs::read(&out).expect("read three.js's positions");
    let _ = std::fs::remove_file(&out);
    let values: Vec<f64> = bytes
        .chunks_exact(4)
        .map(|b| f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])))
        .collect();
    assert_eq!(
        values.len() % (3 * vertices.max(1)),
        0,
        "whole frames of x y z"
    );
    values
        .chunks_exact(3 * vertices.max(1))
        .map(|frame| {
            frame
                .chunks_exact(3)
                .map(|p| DVec3::new(p[0], p[1], p[2]))
                .collect()
        })
        .collect()
}

/// The largest distance over the frames between `ours` (a skinning's positions at each
/// frame) and `theirs`, as a fraction of `height`, with its vertex (0-based) and frame.
pub fn largest_over_frames(
    ours: impl Iterator<Item = Vec<DVec3>>,
    theirs: &[Vec<DVec3>],
    height: f64,
) -> (f64, usize, usize) {
    let mut worst = (0.0, 0, 0);
    for (frame, (a, b)) in ours.zip(theirs).enumerate() {
        assert_eq!(a.len(), b.len(), "one position per vertex");
        let (at, d) = largest_distance(&a, b);
        if d / height > worst.0 {
            worst = (d / height, at, frame);
        }
    }
    worst
}

/// Each frame of `scene`'s motion skinned linearly in f64, with the weights the scene plays
/// (the full W, or those of `--influences` when it was given).
pub fn linear_skinning_frames(scene: &Scene) -> impl Iterator<Item = Vec<DVec3>> + '_ {
    let skinning = scene.skinning();
    (0..scene.bvh.frame_count).map(move |frame| {
        let bones = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
        skinning.skin_positions_f64(SkinMethod::Linear, &bones)
    })
}

/// What three.js shows of the export `file` of `scene` (the full weights; the default, 4
/// joints a vertex, exported), against the program with the same 4 joints (what
/// `--pose-out --influences 4` writes) and with the full weights, over every frame: the two
/// largest differences as fractions of the height. Prints both with their vertex and frame.
pub fn three_js_against_the_program(scene: &mut Scene, file: &Path, scratch: &Path) -> (f64, f64) {
    let height = figure_height(&scene.mesh.positions);
    let theirs = three_js_positions(file, scratch);
    assert_eq!(
        theirs.len(),
        scene.bvh.frame_count,
        "{}: one key a motion frame",
        file.display()
    );
    assert!(
        scene.played_influences.is_none(),
        "the scene plays the full weights"
    );
    let (full, full_at, full_frame) =
        largest_over_frames(linear_skinning_frames(scene), &theirs, height);
    scene.play_influences(4);
    let (same, same_at, same_frame) =
        largest_over_frames(linear_skinning_frames(scene), &theirs, height);
    scene.played_influences = None;
    println!(
        "{}: three.js against the program with 4 joints a vertex {same:.3e} of the height \
         (vertex {}, frame {same_frame}); against the full weights {full:.3e} (vertex {}, \
         frame {full_frame})",
        file.display(),
        same_at + 1,
        full_at + 1
    );
    (same, full)
}
