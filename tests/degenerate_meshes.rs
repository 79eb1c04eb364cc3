//! Degenerate but valid meshes rig without NaN or infinity in W (spec §4): zero-area
//! triangles, duplicate vertices, vertices used by no face, a vertex exactly on a bone (h = ∞,
//! W row = C row), a vertex on a joint (a tie of two bones), a zero-length bone, and a piece
//! of the mesh from which no bone is visible (the §4 fallback). A skeleton without bones is
//! the rig's own error.
//!
//! Every figure is a closed box around a two-bone skeleton along +y (bone 1 from (0,0,0) to
//! (0,1,0), bone 2 from (0,1,0) to (0,2,0)), plus the degenerate parts under test.

use std::path::Path;

use personviewer::error::Error;
use personviewer::export::outputs::write_outputs;
use personviewer::io::bvh::parse_bvh;
use personviewer::io::obj::parse_obj;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::{rig, Rig};

/// Vertices 1–8 and the 12 triangles of the box x, z ∈ [−0.5, 0.5], y ∈ [−0.5, 2.5].
const BOX: &str = "\
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 0.5 2.5 -0.5
v -0.5 2.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v 0.5 2.5 0.5
v -0.5 2.5 0.5
f 1 4 3
f 1 3 2
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 8 7
f 4 7 3
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6
";

const TWO_BONES: &str = "\
HIERARCHY
ROOT hips
{
	OFFSET 0 0 0
	CHANNELS 3 Zrotation Yrotation Xrotation
	JOINT spine
	{
		OFFSET 0 1 0
		CHANNELS 3 Zrotation Yrotation Xrotation
		End Site
		{
			OFFSET 0 1 0
		}
	}
}
MOTION
Frames: 1
Frame Time: 0.01
0 0 0 0 0 0
";

fn rig_of(obj: &str, bvh: &str) -> Rig {
    rig_with_files(obj, bvh, None)
}

/// Rigs the figure; with `out_dir`, also writes the §5 files there.
fn rig_with_files(obj: &str, bvh: &str, out_dir: Option<&Path>) -> Rig {
    let mesh = parse_obj(Path::new("test.obj"), obj).expect("the test mesh is valid OBJ");
    let motion = parse_bvh(Path::new("test.bvh"), bvh).expect("the test motion is valid BVH");
    let skeleton = Skeleton::new(&motion);
    let rig = rig(&mesh, &skeleton, &mut |_| {}).expect("a degenerate but valid mesh must rig");
    if let Some(dir) = out_dir {
        write_outputs(dir, &mesh, &motion, &rig).expect("write the §5 files");
    }
    rig
}

/// Every weight finite and every row summing to 1 (spec §4), with the vertex named on failure.
fn assert_weights_finite_and_rows_sum_to_one(rig: &Rig) {
    for i in 0..rig.vertex_count {
        let row = rig.weight_row(i);
        assert!(
            row.iter().all(|w| w.is_finite()),
            "vertex {}: expected finite weights, found {row:?}",
            i + 1
        );
        let sum: f64 = row.iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "vertex {}: expected the weights to sum to 1, found {sum} ({row:?})",
            i + 1
        );
    }
}

/// Row i of C as weights: 1/k on each of its k bones.
fn visible_row_as_weights(rig: &Rig, i: usize) -> Vec<f64> {
    let bones = rig.visible.row(i);
    let mut row = vec![0.0; rig.bone_count];
    for &j in bones {
        row[j as usize] = 1.0 / bones.len() as f64;
    }
    row
}

#[test]
fn zero_area_triangles_duplicate_and_unused_vertices_rig_to_finite_weights() {
    let obj = format!(
        "{BOX}\
         v -0.5 -0.5 -0.5\n\
         v 0 -0.5 -0.5\n\
         v 0 0.5 0.2\n\
         f 9 2 6\n\
         f 1 1 2\n\
         f 1 10 2\n\
         f 1 9 1\n"
    );
    // v 9 duplicates v 1 (same position, own number, used by a face); v 10 lies on the edge
    // 1–2, so "f 1 10 2" is collinear; "f 1 1 2" and "f 1 9 1" repeat corners; v 11 is in no
    // face.
    let rig = rig_of(&obj, TWO_BONES);
    assert_eq!(
        rig.vertex_count, 11,
        "no vertex may be merged or dropped (spec §2)"
    );
    assert_weights_finite_and_rows_sum_to_one(&rig);
    // The duplicate is a vertex of its own, bound like the one it duplicates.
    assert_eq!(
        rig.closest.row(8),
        rig.closest.row(0),
        "vertex 9 (a duplicate of vertex 1) should have vertex 1's closest bones"
    );
    // An unused vertex has no edge: its row of L is empty, so W_i = C_i exactly.
    assert!(
        rig.laplacian.row(10).next().is_none(),
        "vertex 11 is in no face: expected an empty row of L"
    );
    assert_eq!(
        rig.weight_row(10),
        visible_row_as_weights(&rig, 10),
        "vertex 11 (in no face) should have W row = C row"
    );
}

#[test]
fn a_vertex_exactly_on_a_bone_has_infinite_heat_and_its_c_row_as_weights() {
    // A loose triangle inside the box with vertex 9 on bone 1, and a loose triangle with
    // vertex 12 on the joint between bones 1 and 2 (a tie: 1/2 each).
    let obj = format!(
        "{BOX}\
         v 0 0.5 0\n\
         v 0.2 0.5 0\n\
         v 0 0.5 0.2\n\
         v 0 1 0\n\
         v 0.2 1 0\n\
         v 0 1 0.2\n\
         f 9 10 11\n\
         f 12 13 14\n"
    );
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("degenerate_meshes-on-bone-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).expect("create the output directory");
    let rig = rig_with_files(&obj, TWO_BONES, Some(&out_dir));
    let h_out = std::fs::read_to_string(out_dir.join("h.out")).expect("read h.out");
    let w_out = std::fs::read_to_string(out_dir.join("W.out")).expect("read W.out");
    let _ = std::fs::remove_dir_all(&out_dir);
    assert_weights_finite_and_rows_sum_to_one(&rig);
    assert_eq!(
        rig.heat[8],
        f64::INFINITY,
        "vertex 9 lies on bone 1: expected h = inf"
    );
    assert_eq!(
        rig.weight_row(8),
        vec![1.0, 0.0],
        "vertex 9 on bone 1: W row = C row"
    );
    assert_eq!(
        rig.heat[11],
        f64::INFINITY,
        "vertex 12 lies on the joint: expected h = inf"
    );
    assert_eq!(rig.visible.row(11), [0, 1], "vertex 12 ties bones 1 and 2");
    assert_eq!(
        rig.weight_row(11),
        vec![0.5, 0.5],
        "vertex 12 on the joint: W row = C row"
    );
    assert!(
        h_out.lines().any(|line| line == "9 inf"),
        "h.out should print inf for vertex 9 (spec §4), found:\n{h_out}"
    );
    assert!(
        w_out.lines().any(|line| line == "9 1 0") && w_out.lines().any(|line| line == "12 0.5 0.5"),
        "W.out should hold C's rows for vertices 9 and 12, found:\n{w_out}"
    );
}

#[test]
fn a_zero_length_bone_is_a_point_and_rigs_to_finite_weights() {
    // Bone 3 runs from the spine's end to an End Site at the same place: a point (spec §2).
    let bvh = TWO_BONES.replace(
        "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n",
        "\t\tJOINT neck\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n\
         \t\t\tEnd Site\n\t\t\t{\n\t\t\t\tOFFSET 0 0 0\n\t\t\t}\n\t\t}\n",
    )
    .replace("0 0 0 0 0 0\n", "0 0 0 0 0 0 0 0 0\n");
    let rig = rig_of(BOX, &bvh);
    assert_eq!(
        rig.bone_count, 3,
        "hips→spine, spine→neck, neck→End Site (zero length)"
    );
    assert_weights_finite_and_rows_sum_to_one(&rig);
}

#[test]
fn a_piece_that_sees_no_bone_takes_the_fallback_and_rigs_to_finite_weights() {
    // A loose triangle outside the closed box: every segment from it to a bone crosses the
    // box, so no bone is visible from that piece (C rows empty, h = 0) and §4's fallback
    // (S as C, 1/d² of the closest bone as h) makes its system solvable.
    let obj = format!(
        "{BOX}\
         v 3 0.5 0\n\
         v 3.2 0.5 0\n\
         v 3 0.7 0\n\
         f 9 10 11\n"
    );
    let rig = rig_of(&obj, TWO_BONES);
    assert_eq!(
        rig.fallback_components, 1,
        "expected one piece on the fallback"
    );
    assert_eq!(
        rig.fallback_vertices, 3,
        "expected its three vertices on the fallback"
    );
    for i in 8..11 {
        assert!(
            rig.visible.row(i).is_empty(),
            "vertex {}: expected no visible bone (C.out is just i)",
            i + 1
        );
        assert_eq!(
            rig.heat[i],
            0.0,
            "vertex {}: expected h = 0 in h.out",
            i + 1
        );
    }
    assert_weights_finite_and_rows_sum_to_one(&rig);
    // The piece is nearest bone 1 everywhere (y = 0.5, 0.7): the fallback binds it there.
    for i in 8..11 {
        assert_eq!(
            rig.closest.row(i),
            [0],
            "vertex {}: closest bone is bone 1",
            i + 1
        );
        assert!(
            (rig.weight(i, 0) - 1.0).abs() < 1e-9,
            "vertex {}: expected the fallback to bind it to bone 1, found {:?}",
            i + 1,
            rig.weight_row(i)
        );
    }
}

#[test]
fn a_skeleton_without_bones_is_a_rig_error_the_caller_can_tell_apart() {
    // `load_scene` refuses such a motion at its ROOT's line; a library caller that rigs one
    // gets the rig's own error, not a command-line one.
    let single = "HIERARCHY\nROOT hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Yrotation Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n";
    let mesh = parse_obj(Path::new("test.obj"), BOX).expect("the box is valid OBJ");
    let motion = parse_bvh(Path::new("test.bvh"), single).expect("one ROOT is valid BVH");
    match rig(&mesh, &Skeleton::new(&motion), &mut |_| {}) {
        Err(Error::Rig(message)) => assert!(
            message.contains("no bones"),
            "the error should say the skeleton has no bones, got: {message}"
        ),
        Err(other) => panic!("expected Error::Rig, got {other:?}"),
        Ok(_) => panic!("a skeleton without bones cannot be rigged"),
    }
}
