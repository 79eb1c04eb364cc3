//! `--write` end to end on the project's own figure (spec §5): the seven files, their formats
//! to the character, and bit-identical read-back of meshout.obj and motionout.bvh, for the
//! default figure and for the figure as real files differ from it (a piece that sees no bone,
//! a vertex on a bone, quads, `vt`, groups, CRLF, each `vn` before its `v`); h.out against
//! §4's definition. (The checks: tests/files_check; the course meshes: tests/course/files.rs.)

mod common;
mod files_check;
mod reference_rig;

use std::path::{Path, PathBuf};

use common::{write_figure, TempDir};
use files_check::{check_files, section5_text, write_files};
use personviewer::figure::variants::{figure, TextStyle, Variant, BLIND_CUBE_VERTICES};
use personviewer::model::skeleton::Skeleton;

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(name)
}

/// Every oddity of the course files at once.
const ODD: Variant = Variant {
    blind_piece: true,
    vertex_on_bone: true,
    polygons: true,
    texcoords: true,
    groups: true,
};

/// V: the `v` lines of an OBJ file, counted here.
fn vertices_in(mesh: &Path) -> usize {
    let text = std::fs::read_to_string(mesh).expect("read the mesh");
    text.lines().filter(|l| l.starts_with("v ")).count()
}

/// B: the nodes of a BVH file (ROOT, JOINT and End Site lines) less its ROOTs (§2), counted
/// here.
fn bones_in(motion: &Path) -> usize {
    let text = std::fs::read_to_string(motion).expect("read the motion");
    let starts = |word: &str| {
        text.lines()
            .filter(|l| l.trim_start().starts_with(word))
            .count()
    };
    starts("JOINT ") + starts("End Site")
}

#[test]
fn figure_files_follow_section_5() {
    let (mesh, motion) = (asset("figure.obj"), asset("figure.bvh"));
    check_files(&mesh, &motion, vertices_in(&mesh), bones_in(&motion));
}

#[test]
fn odd_figure_files_follow_section_5() {
    let input = TempDir::new("odd-figure");
    let style = TextStyle {
        crlf: true,
        normals_first: true,
    };
    let (mesh, motion) = write_figure(&input.0, "odd", ODD, style);
    check_files(&mesh, &motion, vertices_in(&mesh), bones_in(&motion));
}

/// h.out's lines for the first vertex, the blind cube's first (no bone visible: 0) and the
/// vertex on a bone (∞) are §4's h, found here by brute force, in §5's form.
#[test]
fn h_out_holds_one_over_the_squared_distance_of_the_closest_visible_bone() {
    let input = TempDir::new("h-figure");
    let odd = Variant {
        blind_piece: true,
        vertex_on_bone: true,
        ..Variant::default()
    };
    let (mesh_path, motion_path) = write_figure(&input.0, "odd", odd, TextStyle::default());
    let dir = TempDir::new("h-figure-out");
    write_files(&mesh_path, &motion_path, &dir.0);
    let h = std::fs::read_to_string(dir.0.join("h.out")).expect("h.out");
    let lines: Vec<&str> = h.lines().collect();
    let (mesh, bvh) = figure(odd);
    let skeleton = Skeleton::new(&bvh);
    let triangles = mesh.triangles();
    let v = mesh.positions.len();
    for (i, what) in [
        (0, "the first vertex"),
        (v - 3 - BLIND_CUBE_VERTICES, "the cube's first vertex"),
        (v - 3, "the vertex on the chest joint"),
    ] {
        let expected = reference_rig::row(&mesh.positions, &triangles, &skeleton, i).heat;
        assert_eq!(
            lines[i],
            format!("{} {}", i + 1, section5_text(expected)),
            "h.out line {} ({what}): 1/d² of its closest visible bone, §5's form",
            i + 1
        );
    }
    assert!(
        lines[v - 3].ends_with(" inf") && lines[v - 3 - BLIND_CUBE_VERTICES].ends_with(" 0"),
        "h = inf on a bone and 0 where no bone is visible: {:?}, {:?}",
        lines[v - 3],
        lines[v - 3 - BLIND_CUBE_VERTICES]
    );
}
