//! Our OBJ reader (spec §2): file order kept, every index form, negative indices, groups, and
//! the same triangles as tobj once tobj's renumbering is mapped back, on the project's own
//! figure as real files differ from it (quads, `vt`, groups, CRLF, each `vn` before its `v`).
//! The course meshes get the same checks in tests/course/readers.rs.

use std::path::Path;

#[path = "common/mod.rs"]
mod common;

use common::edges_by_sorting;
use glam::DVec3;
use personviewer::figure::variants::{figure, obj_text, TextStyle, Variant};
use personviewer::io::obj::{parse_obj, write_obj_text};
use personviewer::model::mesh::{Corner, ObjMesh};

const MIXED: &str = "# two objects, groups, every face form, relative indices\r\n\
mtllib skin.mtl\n\
o first\n\
v 0 0 0\n\
v 1 0 0\n\
v 1 1 0\n\
v 0 1 0\n\
v 9 9 9\n\
vt 0 0\n\
vt 1 0\n\
vt 1 1\n\
vn 0 0 1\n\
g front\n\
usemtl a\n\
f 1 2 3\n\
f 1/1 3/3 4/2\n\
g back   side\n\
f 1//1 3//1 2//1\n\
f 1/1/1 4/2/1 3/3/1\t\n\
o second\n\
v 0 0 2\n\
v 1 0 2\n\
v 0 1 2\n\
v 1 1 2\n\
s 1\n\
f -4 -3 -1 -2\n\
f -4/-3/-1 -2/-2/-1 -1/-1/-1\n";

#[test]
fn mixed_forms_groups_and_negative_indices_are_read_in_file_order() {
    let mesh = parse_obj(Path::new("mixed.obj"), MIXED).expect("the mixed file is valid OBJ");
    assert_eq!(
        mesh.vertex_count(),
        9,
        "every v line is a vertex, used or not"
    );
    assert_eq!(
        mesh.positions[4],
        DVec3::new(9.0, 9.0, 9.0),
        "vertex 5 is the unused one, kept in place"
    );
    assert_eq!(mesh.face_count(), 6);
    assert_eq!(
        mesh.face(1),
        &[
            Corner {
                v: 0,
                vt: Some(0),
                vn: None
            },
            Corner {
                v: 2,
                vt: Some(2),
                vn: None
            },
            Corner {
                v: 3,
                vt: Some(1),
                vn: None
            }
        ],
        "f a/b keeps its texture indices"
    );
    assert_eq!(
        mesh.face(2)[1],
        Corner {
            v: 2,
            vt: None,
            vn: Some(0)
        },
        "f a//c"
    );
    assert_eq!(
        mesh.face(3)[2],
        Corner {
            v: 2,
            vt: Some(2),
            vn: Some(0)
        },
        "f a/b/c"
    );
    // -4 after 9 vertices is vertex 6 (0-based 5): the quad of the second object.
    let quad: Vec<u32> = mesh.face(4).iter().map(|c| c.v).collect();
    assert_eq!(
        quad,
        vec![5, 6, 8, 7],
        "relative indices count back from the last v read"
    );
    assert_eq!(
        mesh.face(5)[1],
        Corner {
            v: 7,
            vt: Some(1),
            vn: Some(0)
        },
        "relative vt and vn indices count back from their own lists"
    );
    // The quad is fan-triangulated from its first corner for the rig (§4).
    let triangles = mesh.triangles();
    assert_eq!(triangles.len(), 1 + 1 + 1 + 1 + 2 + 1);
    assert_eq!(&triangles[4..6], &[[5, 6, 8], [5, 8, 7]]);
    // Groups and materials survive a round trip in place.
    let again =
        parse_obj(Path::new("again.obj"), &write_obj_text(&mesh)).expect("our output is valid OBJ");
    assert_eq!(
        again, mesh,
        "writing and reading back must give the same mesh, groups included"
    );
    let text = write_obj_text(&mesh);
    assert!(
        text.contains("g back side\nf 1//1 3//1 2//1\n"),
        "group statement stays before its faces:\n{text}"
    );
}

#[test]
fn errors_name_the_file_and_line() {
    let cases = [
        ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", 3, "vertex 3"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", 4, "index 0"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n",
            4,
            "before the first",
        ),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "at least 3 corners"),
        ("v 0 0 nan\n", 1, "finite"),
        ("v 0 0 0\nv 1 x 0\n", 2, "number"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n",
            5,
            "normal 2",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", 3, "no faces"),
        ("HIERARCHY\nROOT Hips\n", 1, "HIERARCHY"),
    ];
    for (text, line, words) in cases {
        let err = parse_obj(Path::new("bad.obj"), text)
            .expect_err(&format!("should be refused:\n{text}"));
        let message = err.to_string();
        assert!(
            message.starts_with(&format!("bad.obj:{line}: ")),
            "expected the message to start with bad.obj:{line}:, got {message}"
        );
        assert!(
            message.contains(words),
            "expected '{words}' in the message, got {message}"
        );
    }
}

/// The figure's quads with a `vt` per vertex and groups, as the course files have them.
const REAL_FILE_LIKE: Variant = Variant {
    blind_piece: true,
    vertex_on_bone: false,
    polygons: true,
    texcoords: true,
    groups: true,
};

/// Every layout of the text: LF or CRLF, normals after the vertices or each before its `v`.
const STYLES: [TextStyle; 4] = [
    TextStyle {
        crlf: false,
        normals_first: false,
    },
    TextStyle {
        crlf: true,
        normals_first: false,
    },
    TextStyle {
        crlf: false,
        normals_first: true,
    },
    TextStyle {
        crlf: true,
        normals_first: true,
    },
];

/// Our triangles of `mesh` (its faces fan-triangulated from their first corner, §4), as f32
/// positions.
fn our_triangles(mesh: &ObjMesh) -> Vec<[[f32; 3]; 3]> {
    mesh.triangles()
        .iter()
        .map(|t| t.map(|v| mesh.positions[v as usize].as_vec3().to_array()))
        .collect()
}

/// tobj's triangles of the OBJ `text`, its indices mapped back through its positions.
fn tobj_triangles(text: &str) -> Vec<[[f32; 3]; 3]> {
    let (models, _) = tobj::load_obj_buf(
        &mut text.as_bytes(),
        &tobj::LoadOptions {
            single_index: false,
            triangulate: true,
            ..Default::default()
        },
        |_| Err(tobj::LoadError::OpenFileFailed),
    )
    .expect("tobj reads the figure");
    let mut theirs = Vec::new();
    for model in &models {
        let m = &model.mesh;
        for t in m.indices.chunks(3) {
            theirs.push([0, 1, 2].map(|k| {
                let i = t[k] as usize;
                [
                    m.positions[3 * i],
                    m.positions[3 * i + 1],
                    m.positions[3 * i + 2],
                ]
            }));
        }
    }
    theirs
}

/// tobj renumbers positions by first use and drops unused ones; mapped back through the
/// positions, its triangles must be ours.
#[test]
fn same_triangles_as_tobj_on_the_figure_and_its_variants() {
    for (variant, what) in [
        (Variant::default(), "the default figure"),
        (
            REAL_FILE_LIKE,
            "the figure with quads, vt, groups and a cube",
        ),
    ] {
        let (mesh, _) = figure(variant);
        for style in STYLES {
            let text = obj_text(&mesh, style);
            let ours = parse_obj(Path::new("figure.obj"), &text).expect("the figure reads");
            let (ours, theirs) = (our_triangles(&ours), tobj_triangles(&text));
            assert_eq!(
                ours.len(),
                theirs.len(),
                "{what}, {style:?}: triangle count differs from tobj"
            );
            for (k, (a, b)) in ours.iter().zip(&theirs).enumerate() {
                assert_eq!(
                    a, b,
                    "{what}, {style:?}: triangle {k} differs from tobj's after mapping its \
                     indices back"
                );
            }
        }
    }
}

/// The numbers on a statement's line, read here rather than by the reader under test.
fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .skip(1)
        .map(|x| x.parse().expect("a number"))
        .collect()
}

#[test]
fn figure_file_keeps_the_file_order_and_counts() {
    let (mesh, _) = figure(REAL_FILE_LIKE);
    for style in STYLES {
        let text = obj_text(&mesh, style);
        let read = parse_obj(Path::new("figure.obj"), &text).expect("the figure reads");
        let lines: Vec<&str> = text.lines().map(|l| l.trim_end_matches('\r')).collect();
        let count = |keyword: &str| lines.iter().filter(|l| l.starts_with(keyword)).count();
        assert_eq!(
            (
                read.vertex_count(),
                read.normals.len(),
                read.texcoords.len()
            ),
            (count("v "), count("vn "), count("vt ")),
            "{style:?}: one vertex per v line, one normal per vn line, one vt per vt line"
        );
        assert_eq!(
            read.face_count(),
            count("f "),
            "{style:?}: one face per f line"
        );
        let f_lines = lines.iter().filter(|l| l.starts_with("f "));
        for (k, (face, line)) in read.faces().zip(f_lines).enumerate() {
            assert_eq!(
                face.len(),
                line.split_whitespace().count() - 1,
                "{style:?}: face {} has the corners of the {}-th f line (quads stay quads)",
                k + 1,
                k + 1
            );
        }
        // The k-th v line of the file is vertex k, wherever the vn lines are.
        let v_lines: Vec<&str> = lines
            .iter()
            .copied()
            .filter(|l| l.starts_with("v "))
            .collect();
        let vn_lines: Vec<&str> = lines
            .iter()
            .copied()
            .filter(|l| l.starts_with("vn "))
            .collect();
        for k in [0, 1, v_lines.len() - 1] {
            assert_eq!(
                read.positions[k].to_array().to_vec(),
                numbers(v_lines[k]),
                "{style:?}: vertex {} is the {}-th v line",
                k + 1,
                k + 1
            );
            assert_eq!(
                read.normals[k].to_array().to_vec(),
                numbers(vn_lines[k]),
                "{style:?}: normal {} is the {}-th vn line",
                k + 1,
                k + 1
            );
        }
    }
}

#[test]
fn edges_are_every_polygon_side_once_sorted() {
    // Quads, a pentagon, a triangle with a repeated corner (no edge from a vertex to
    // itself), sides shared in both directions, and a vertex in no face.
    let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 3 3\nv 5 5 5\n\
                f 1 2 3 4\nf 2 5 6 3\nf 6 5 2 1 4\nf 3 3 6\nf 4 1 2\n";
    let mesh = parse_obj(Path::new("edges.obj"), text).expect("valid OBJ");
    let edges = mesh.edges();
    assert_eq!(
        edges,
        edges_by_sorting(&mesh),
        "edges differ from sorting all sides"
    );
    assert!(
        edges.contains(&[0, 3]) && edges.contains(&[2, 5]) && !edges.contains(&[2, 2]),
        "expected the sides 1-4 and 3-6 and no 3-3 loop, got {edges:?}"
    );
}

#[test]
fn edges_of_the_figure_are_every_side_once_sorted() {
    // The default figure's triangles, and its quads kept as quads (whose diagonals are
    // no edges). person-small's: the course suite (tests/course/readers.rs).
    for polygons in [false, true] {
        let (mesh, _) = figure(Variant {
            polygons,
            ..Variant::default()
        });
        let edges = mesh.edges();
        assert_eq!(
            edges,
            edges_by_sorting(&mesh),
            "edges of the figure (quads: {polygons}) differ from sorting all sides"
        );
    }
}
