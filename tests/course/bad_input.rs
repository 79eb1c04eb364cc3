//! Bad input on the course files (spec §8): rundive.bvh and person-tiny.obj given in the wrong
//! order is one line naming the BVH file given as the mesh, exit status 2, nothing written.
//! (The bad-input corpus, tests/corpus/cases.txt, has the same case on its own ok.bvh and
//! ok.obj.) Run, as the corpus cases are, from tests/corpus with relative file names.

use std::process::Command;

use crate::common::{TempDir, CORPUS};

#[test]
fn the_course_files_in_the_wrong_order_are_one_line_and_write_nothing() {
    let (mesh, motion) = (
        "../../../shared/data/rundive.bvh",
        "../../../shared/data/person-tiny.obj",
    );
    let out_dir = TempDir::new("course-swapped-out");
    let output = Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .args([mesh, motion, "--write", "--out-dir"])
        .arg(&out_dir.0)
        .current_dir(CORPUS)
        .output()
        .expect("run personviewer");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(2),
        "the swapped course files exit with status 2, stderr: {stderr}"
    );
    assert_eq!(
        stderr,
        "personviewer: ../../../shared/data/rundive.bvh:1: expected an OBJ statement (v, vn, vt, \
         f, g, o, …), found 'HIERARCHY' (a BVH file: the mesh comes first, personviewer MESH.obj \
         MOTION.bvh)\n",
        "exactly one line naming the BVH file given as the mesh"
    );
    assert!(
        output.stdout.is_empty(),
        "nothing on stdout, got {}",
        String::from_utf8_lossy(&output.stdout)
    );
    assert_eq!(
        out_dir.entries(),
        Vec::<String>::new(),
        "nothing written into the output directory"
    );
}
