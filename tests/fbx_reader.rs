//! The FBX reader (spec §15) on an FBX that Blender's exporter wrote from the default figure
//! (tests/data/figure-blender.fbx, made by scripts/make_fbx.py: Blender's importers, its
//! automatic weights, a smart UV projection, one material): read in world space at rest, +Y
//! up, metres, each vertex where the figure's is; its armature as the character's own
//! skeleton at the BVH's rest joints; rigged with its seams joined and given back as glTF.

mod common;
mod gltf_check;

use std::path::Path;
use std::process::Command;

use common::{figure_height, TempDir};
use gltf_check::{assert_valid, PROGRAM};
use personviewer::io::fbx::read_fbx;
use personviewer::model::skeleton::Skeleton;

const FBX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/figure-blender.fbx");
const FIGURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

#[test]
fn blenders_fbx_of_the_figure_reads_where_the_figure_stands() {
    let (mesh, character) = read_fbx(Path::new(FBX)).expect("Blender's FBX reads");
    let figure = personviewer::io::obj::read_obj(Path::new(FIGURE)).expect("the figure");
    let height = figure_height(&figure.positions);
    assert_eq!(character.primitives.len(), 1);
    assert_eq!(character.materials.len(), 1);
    // One vertex per distinct (control point, normal, UV): Blender's smart UV projection and
    // its flat normals split the 5 720 points (its glTF exporter splits them the same way).
    assert_eq!(
        mesh.vertex_count(),
        6956,
        "§15: one vertex per (point, normal, UV)"
    );
    assert_eq!(mesh.texcoords.len(), mesh.vertex_count(), "a UV a vertex");
    assert_eq!(mesh.normals.len(), mesh.vertex_count(), "a normal a vertex");
    // Every vertex at one of the figure's points (the file's cm and Z-up converted).
    let mut worst = 0.0f64;
    for p in &mesh.positions {
        let nearest = figure
            .positions
            .iter()
            .map(|q| (*p - *q).length())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(nearest / height);
    }
    assert!(
        worst < 1e-5,
        "§15: each FBX vertex should lie on a point of the figure (+Y up, metres), worst \
         {worst:.2e} of the height"
    );
    assert!(
        figure_height(&mesh.positions) / height - 1.0 < 1e-6,
        "the same height"
    );
    // The armature: Blender made one bone per BVH joint that has a child (21), at the BVH's
    // rest positions.
    let own = character.skeleton.expect("§15: the deformers' skeleton");
    assert_eq!(own.joints.len(), 21);
    let bvh = personviewer::io::bvh::read_bvh(Path::new(MOTION)).expect("the motion");
    let rest = Skeleton::new(&bvh).rest_positions();
    for joint in &own.joints {
        let node = bvh
            .nodes
            .iter()
            .position(|n| n.name == joint.name)
            .unwrap_or_else(|| panic!("{}: a joint of figure.bvh", joint.name));
        let d = (joint.position - rest[node]).length() / height;
        assert!(
            d < 1e-5,
            "{} should be at the BVH's rest joint, is {d:.2e} of the height away",
            joint.name
        );
        if let Some(parent) = joint.parent {
            let parent_node = bvh.nodes[node].parent.expect("a parent in the BVH too");
            assert_eq!(own.joints[parent].name, bvh.nodes[parent_node].name);
        }
    }
}

#[test]
fn blenders_fbx_rigs_without_a_crack_and_exports_valid_gltf() {
    let dir = TempDir::new("fbx-rig");
    let posed = dir.0.join("posed.obj");
    let output = Command::new(PROGRAM)
        .args([FBX, MOTION, "--pose-out"])
        .arg(&posed)
        .args(["--frame", "300", "--quiet"])
        .output()
        .expect("run");
    assert!(
        output.status.success(),
        "--pose-out on the FBX: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let (mesh, _) = read_fbx(Path::new(FBX)).expect("reads");
    let text = std::fs::read_to_string(&posed).expect("the posed OBJ");
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("v ")).collect();
    assert_eq!(lines.len(), mesh.vertex_count());
    let mut first: std::collections::HashMap<[u64; 3], usize> = Default::default();
    let mut joined = 0;
    for (v, p) in mesh.positions.iter().enumerate() {
        let key = p.to_array().map(f64::to_bits);
        match first.get(&key) {
            Some(&a) => {
                joined += 1;
                assert_eq!(
                    lines[a],
                    lines[v],
                    "§15: FBX vertices {} and {} are one point and stay together posed",
                    a + 1,
                    v + 1
                );
            }
            None => {
                first.insert(key, v);
            }
        }
    }
    assert_eq!(joined, 6956 - 5720, "every split vertex rejoins its point");
    let glb = dir.0.join("figure.glb");
    let output = Command::new(PROGRAM)
        .args([FBX, MOTION, "--gltf"])
        .arg(&glb)
        .arg("--quiet")
        .output()
        .expect("run");
    assert!(output.status.success(), "--gltf of the FBX");
    assert_valid(&glb);
}

#[test]
fn ascii_and_binary_fbx_of_one_skinned_mesh_read_the_same() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let (ascii, ascii_character) =
        read_fbx(&Path::new(dir).join("maya_transformed_skin_7700_ascii.fbx"))
            .expect("Maya's ASCII FBX reads");
    let (binary, binary_character) =
        read_fbx(&Path::new(dir).join("maya_transformed_skin_7700_binary.fbx"))
            .expect("Maya's binary FBX reads");
    assert_eq!(ascii.vertex_count(), 48);
    assert_eq!(
        ascii, binary,
        "§15: the same mesh from ASCII and binary FBX"
    );
    assert_eq!(
        ascii_character.skeleton, binary_character.skeleton,
        "the same skeleton"
    );
    let skeleton = ascii_character.skeleton.expect("the skin's bones");
    assert_eq!(skeleton.joints.len(), 3);
    assert_eq!(skeleton.joints[0].parent, None);
    assert_eq!(skeleton.joints[2].parent, Some(1), "a chain of three");
}

#[test]
fn a_bone_whose_bind_pose_is_not_finite_leaves_the_skeleton_out_with_a_line() {
    // ufbx reads an FBX's NaN as it is; Maya's ASCII file with its first bone's bind
    // translation made NaN.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let text = std::fs::read_to_string(Path::new(dir).join("maya_transformed_skin_7700_ascii.fbx"))
        .expect("Maya's ASCII FBX");
    let bind = "-1,6.12323399573677e-17,0,0,0,-0,1,0,4,-2,0,1";
    assert_eq!(
        text.matches(bind).count(),
        1,
        "the first bone's TransformLink"
    );
    let broken = text.replace(bind, "-1,6.12323399573677e-17,0,0,0,-0,1,0,nan,-2,0,1");
    let out = TempDir::new("fbx-bind-nan");
    let path = out.0.join("bind-nan.fbx");
    std::fs::write(&path, broken).expect("write the FBX");
    let (mesh, character) = read_fbx(&path).expect("the mesh still reads");
    assert_eq!(mesh.vertex_count(), 48);
    assert_eq!(
        character.skeleton, None,
        "a skeleton with a NaN joint is no skeleton to fit by"
    );
    assert_eq!(
        character.dropped,
        vec![r#"its own skeleton: bone "joint1"'s bind pose is not finite"#.to_string()],
        "one line says what was left out"
    );
}
