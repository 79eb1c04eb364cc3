//! The default figure's variants (src/figure/variants.rs) are what the main suite tests the
//! course files' properties on (spec §10): each variant must really have the property it
//! claims, or the tests built on it would check nothing.

use personviewer::figure::variants::{figure, obj_text, TextStyle, Variant, BLIND_CUBE_VERTICES};
use personviewer::io::obj::parse_obj;
use personviewer::rig::rig;

use std::path::Path;

#[test]
fn the_blind_piece_sees_no_bone_and_takes_the_fallback() {
    let (mesh, bvh) = figure(Variant {
        blind_piece: true,
        ..Variant::default()
    });
    let skeleton = personviewer::model::skeleton::Skeleton::new(&bvh);
    let rig = rig(&mesh, &skeleton, &mut |_| {}).expect("the variant rigs");
    let v = rig.vertex_count;
    assert_eq!(
        (rig.fallback_components, rig.fallback_vertices),
        (1, BLIND_CUBE_VERTICES),
        "one piece, the cube's {BLIND_CUBE_VERTICES} vertices, should take the fallback"
    );
    for i in v - BLIND_CUBE_VERTICES..v {
        assert!(
            rig.visible.row(i).is_empty() && rig.heat[i] == 0.0,
            "cube vertex {} should see no bone (C empty, h = 0)",
            i + 1
        );
        let sum: f64 = rig.weight_row(i).iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "cube vertex {}: W sums to {sum}",
            i + 1
        );
    }
    let seeing = (0..v - BLIND_CUBE_VERTICES)
        .filter(|&i| !rig.visible.row(i).is_empty())
        .count();
    assert_eq!(
        seeing,
        v - BLIND_CUBE_VERTICES,
        "every body vertex still sees a bone"
    );
}

#[test]
fn the_vertex_on_a_bone_has_infinite_heat_and_its_c_row_as_weights() {
    let (mesh, bvh) = figure(Variant {
        vertex_on_bone: true,
        ..Variant::default()
    });
    let skeleton = personviewer::model::skeleton::Skeleton::new(&bvh);
    let rig = rig(&mesh, &skeleton, &mut |_| {}).expect("the variant rigs");
    let on_bone = rig.vertex_count - 3;
    assert_eq!(rig.heat[on_bone], f64::INFINITY, "h = 1/0² = ∞ on a bone");
    // The bones that meet at the chest joint: the spine's, the neck's and both collars'.
    let chest = bvh
        .nodes
        .iter()
        .position(|n| n.name == "Chest")
        .expect("a Chest");
    let meeting: Vec<u32> = (0..skeleton.bones.len() as u32)
        .filter(|&b| {
            let bone = &skeleton.bones[b as usize];
            bone.parent == chest || bone.child == chest
        })
        .collect();
    let c = rig.visible.row(on_bone);
    assert_eq!(
        c,
        meeting.as_slice(),
        "C is every bone that meets at the chest joint"
    );
    assert_eq!(
        c.len(),
        4,
        "spine, neck and the two collars meet at the chest"
    );
    for j in 0..rig.bone_count {
        let expected = if c.contains(&(j as u32)) { 0.25 } else { 0.0 };
        assert_eq!(
            rig.weight(on_bone, j),
            expected,
            "W row of the vertex on the bone is exactly its C row (bone {})",
            j + 1
        );
    }
}

#[test]
fn text_styles_read_back_to_the_same_mesh() {
    let (mesh, _) = figure(Variant {
        polygons: true,
        texcoords: true,
        groups: true,
        ..Variant::default()
    });
    assert!(
        mesh.faces().all(|f| f.len() == 4),
        "the polygon variant keeps the quads"
    );
    assert_eq!(
        mesh.texcoords.len(),
        mesh.positions.len(),
        "one vt per vertex"
    );
    assert!(
        mesh.passthrough.iter().any(|p| p.text.starts_with("g ")),
        "groups are there"
    );
    for style in [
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
    ] {
        let text = obj_text(&mesh, style);
        assert_eq!(text.contains("\r\n"), style.crlf, "{style:?}: line ends");
        if style.normals_first {
            let first_vn = text.find("\nvn ").expect("normals");
            let first_v = text.find("\nv ").expect("vertices");
            assert!(
                first_vn < first_v,
                "{style:?}: a vn line comes before the first v line"
            );
        }
        let read = parse_obj(Path::new("variant.obj"), &text).expect("the text reads back");
        assert_eq!(read, mesh, "{style:?}: the same mesh, bit for bit");
    }
}
