//! A course case of the visibility decided exactly (spec §4): on person-small with
//! rundive, the segment from vertex 2242 to its closest point on bone 18 (nearer than bone
//! 17; its closest bone, 19, is hidden anyway) meets edges shared by two triangles exactly,
//! so bone 18 is hidden too and the closest visible bone is bone 17 alone. Rounding let that segment slip between the triangles (β + γ just
//! above 1 in both of a pair).

use std::path::Path;

use personviewer::app::scene::{load_scene, Reporter};
use personviewer::rig::exact;
use personviewer::rig::{closest_point_on_segment, distance};

use crate::data::data;

#[test]
fn person_small_vertex_2242_sees_bone_17_only() {
    let scene = load_scene(
        Path::new(&data("person-small.obj")),
        Path::new(&data("rundive.bvh")),
        &Reporter { quiet: true },
    )
    .expect("person-small and rundive load and rig");
    // 1-based in the files, 0-based here.
    let (vertex, bone_17, bone_18) = (2241, 16, 17);
    assert_eq!(
        scene.rig.visible.row(vertex),
        &[bone_17 as u32],
        "C row 2242: expected bone 17 alone (C.out line `2242 17`), got bones {:?} (1-based)",
        scene
            .rig
            .visible
            .row(vertex)
            .iter()
            .map(|b| b + 1)
            .collect::<Vec<_>>()
    );
    // Why: the segment to bone 18 is blocked only where it crosses
    // edges shared by two triangles: every triangle it meets shares an edge with another one
    // it meets (on this mesh it crosses two such cracks, into a piece of the surface and out).
    let p = scene.mesh.positions[vertex];
    let bone = &scene.skeleton.bones[bone_18];
    let q = closest_point_on_segment(p, bone.head, bone.tail);
    let occluders: Vec<[u32; 3]> = scene
        .triangles
        .iter()
        .filter(|t| {
            !t.contains(&(vertex as u32))
                && exact::segment_hits_triangle(p, q, &t.map(|v| scene.mesh.positions[v as usize]))
        })
        .copied()
        .collect();
    let shares_an_edge = |t: &[u32; 3]| {
        occluders
            .iter()
            .any(|o| o != t && o.iter().filter(|v| t.contains(v)).count() == 2)
    };
    assert!(
        !occluders.is_empty() && occluders.iter().all(shares_an_edge),
        "the segment from vertex 2242 to bone 18 should meet triangles only in pairs across \
         shared edges, met {occluders:?} (0-based vertices)"
    );
    let to_17 = {
        let b = &scene.skeleton.bones[bone_17];
        distance(p, closest_point_on_segment(p, b.head, b.tail))
    };
    assert!(
        distance(p, q) < to_17,
        "bone 18 is nearer to vertex 2242 than bone 17 ({} against {to_17})",
        distance(p, q)
    );
}
