//! The readers (spec §2, §3) on the course files: person-tiny's and person-small's triangles
//! as tobj reads them, person-tiny's counts and file order (a `vn` before each `v`), every
//! side of person-small once in its edges, and rundive's bone numbering (B = 37, 10
//! zero-length links). tests/obj_reader.rs, tests/bvh_reader.rs and the unit tests of
//! src/io/obj.rs check the same on the project's own figure.

use glam::DVec3;
use personviewer::io::bvh::read_bvh;
use personviewer::io::obj::read_obj;
use personviewer::model::motion::NodeKind;
use personviewer::model::skeleton::Skeleton;

use crate::common::edges_by_sorting;
use crate::data::data;

#[test]
fn edges_of_person_small_are_every_side_once_sorted() {
    let mesh = read_obj(&data("person-small.obj")).expect("person-small.obj");
    let edges = mesh.edges();
    assert_eq!(
        edges,
        edges_by_sorting(&mesh),
        "edges of person-small differ from sorting all sides"
    );
}

/// tobj renumbers positions by first use and drops unused ones; mapped back through the
/// positions, its triangles must be ours.
#[test]
fn same_triangles_as_tobj_on_the_course_meshes() {
    for name in ["person-tiny.obj", "person-small.obj"] {
        let path = data(name);
        let ours = read_obj(&path).expect("course mesh reads");
        let (models, _) = tobj::load_obj(
            &path,
            &tobj::LoadOptions {
                single_index: false,
                triangulate: true,
                ..Default::default()
            },
        )
        .expect("tobj reads the course mesh");
        let mut theirs: Vec<[[f32; 3]; 3]> = Vec::new();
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
        let ours_tris: Vec<[[f32; 3]; 3]> = ours
            .triangles()
            .iter()
            .map(|t| t.map(|v| ours.positions[v as usize].as_vec3().to_array()))
            .collect();
        assert_eq!(
            ours_tris.len(),
            theirs.len(),
            "{name}: triangle count differs from tobj"
        );
        for (k, (a, b)) in ours_tris.iter().zip(&theirs).enumerate() {
            assert_eq!(
                a, b,
                "{name}: triangle {k} differs from tobj's after mapping its indices back"
            );
        }
    }
}

#[test]
fn course_mesh_keeps_the_file_order_and_counts() {
    let mesh = read_obj(&data("person-tiny.obj")).expect("person-tiny reads");
    assert_eq!(mesh.vertex_count(), 1030);
    assert_eq!(mesh.face_count(), 1999);
    assert_eq!(mesh.normals.len(), 1030);
    // The first v line of the file is vertex 1 (the file puts a vn before each v).
    assert_eq!(mesh.positions[0], DVec3::new(0.399710, 6.430270, 0.879869));
    assert_eq!(mesh.positions[1], DVec3::new(0.168443, 6.513324, 0.861873));
}

#[test]
fn rundive_bones_are_numbered_as_the_spec_says() {
    let bvh = read_bvh(&data("rundive.bvh")).expect("rundive reads");
    let joints = bvh
        .nodes
        .iter()
        .filter(|n| n.kind != NodeKind::EndSite)
        .count();
    let ends = bvh.nodes.len() - joints;
    assert_eq!((joints, ends), (31, 7), "31 joints and 7 End Sites");
    assert_eq!(bvh.frame_count, 427);
    let skeleton = Skeleton::new(&bvh);
    assert_eq!(skeleton.bones.len(), 37, "B = 37 for rundive (§2)");
    let first = skeleton.bones[0];
    assert_eq!(
        (
            bvh.nodes[first.parent].name.as_str(),
            bvh.nodes[first.child].name.as_str()
        ),
        ("Hips", "LHipJoint")
    );
    let last = skeleton.bones[36];
    assert_eq!(
        bvh.nodes[last.parent].name, "RThumb",
        "bone 37 starts at RThumb"
    );
    assert_eq!(
        bvh.nodes[last.child].kind,
        NodeKind::EndSite,
        "bone 37 ends at RThumb's End Site"
    );
    let zero_length = skeleton.bones.iter().filter(|b| b.head == b.tail).count();
    assert_eq!(
        zero_length, 10,
        "rundive has 10 zero-length links, each still a bone"
    );
}
