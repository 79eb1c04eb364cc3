//! The attachment of spec §4 on the project's own figure, checked against its definitions:
//! the default figure, its quads kept as polygons, and the variant with a blind piece (a cube
//! that sees no bone) and a vertex on a bone (h = ∞); that the blind piece still gets weights
//! is tests/figure_variants.rs. The course meshes get the same checks, with the course's
//! numbers, in tests/course/rig.rs.

mod reference_rig;

use std::path::Path;

use personviewer::figure::variants::{figure, Variant, BLIND_CUBE_VERTICES};
use personviewer::io::bvh::parse_bvh;
use personviewer::io::obj::parse_obj;
use personviewer::model::mesh::ObjMesh;
use personviewer::model::motion::Bvh;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::{rig, Rig};
use reference_rig::{assert_laplacian_of_the_faces, assert_weight_rows_sum_to_one};

/// The variant with both of the course meshes' oddities: a piece that sees no bone (the
/// cube, the last [`BLIND_CUBE_VERTICES`] vertices before the last 3) and a triangle whose
/// first corner is on two bones at once (the last 3 vertices).
const ODD: Variant = Variant {
    blind_piece: true,
    vertex_on_bone: true,
    polygons: false,
    texcoords: false,
    groups: false,
};

const POLYGONS: Variant = Variant {
    blind_piece: false,
    vertex_on_bone: false,
    polygons: true,
    texcoords: false,
    groups: false,
};

fn rigged(variant: Variant) -> (ObjMesh, Bvh, Skeleton, Rig) {
    let (mesh, bvh) = figure(variant);
    let skeleton = Skeleton::new(&bvh);
    let rig = rig(&mesh, &skeleton, &mut |_| {}).expect("the figure rigs");
    (mesh, bvh, skeleton, rig)
}

/// B as §2 counts it: one bone per link from a node to its parent, so nodes − ROOTs.
fn bones_of(bvh: &Bvh) -> usize {
    bvh.nodes.len() - bvh.nodes.iter().filter(|n| n.parent.is_none()).count()
}

#[test]
fn weight_rows_sum_to_one_and_are_finite() {
    for (variant, what) in [
        (Variant::default(), "the default figure"),
        (ODD, "the figure with a blind piece and a vertex on a bone"),
        (POLYGONS, "the figure's quads"),
    ] {
        let (mesh, bvh, _, rig) = rigged(variant);
        assert_eq!(rig.bone_count, bones_of(&bvh), "{what}: B = nodes − ROOTs");
        assert_eq!(
            rig.vertex_count,
            mesh.positions.len(),
            "{what}: one row per vertex"
        );
        assert_weight_rows_sum_to_one(&rig, what);
    }
}

#[test]
fn laplacian_rows_sum_to_zero_and_it_is_symmetric() {
    // Quads: A holds a quad's four sides but not its diagonals (§4: vertices that share an
    // edge of some face), which a triangulated figure would add.
    for (variant, what) in [
        (Variant::default(), "the default figure"),
        (POLYGONS, "the figure's quads"),
    ] {
        let (mesh, _, _, rig) = rigged(variant);
        assert_laplacian_of_the_faces(&rig, &mesh, what);
    }
}

#[test]
fn closest_and_visible_bones_match_a_brute_force_check_on_the_figure() {
    let (mesh, _, skeleton, rig) = rigged(ODD);
    let v = rig.vertex_count;
    let triangles = mesh.triangles();
    let cube = v - 3 - BLIND_CUBE_VERTICES..v - 3;
    // Brute force costs every triangle for every bone: every 11th vertex of the body, and
    // every vertex of the cube and of the triangle on the bone.
    let checked: Vec<usize> = (0..cube.start).step_by(11).chain(cube.start..v).collect();
    let mut bare_rows = Vec::new();
    for &i in &checked {
        let expected = reference_rig::row(&mesh.positions, &triangles, &skeleton, i);
        assert_eq!(
            rig.closest.row(i),
            expected.closest.as_slice(),
            "S row {}: the closest bones",
            i + 1
        );
        assert_eq!(
            rig.visible.row(i),
            expected.visible.as_slice(),
            "C row {}: the closest visible bones, by brute force",
            i + 1
        );
        assert_eq!(
            rig.heat[i].to_bits(),
            expected.heat.to_bits(),
            "h row {}: {} expected, {} found",
            i + 1,
            expected.heat,
            rig.heat[i]
        );
        if expected.visible.is_empty() {
            bare_rows.push(i);
        }
    }
    assert_eq!(
        bare_rows,
        cube.clone().collect::<Vec<_>>(),
        "of the vertices checked, the cube's and only those see no bone"
    );
    assert_eq!(
        rig.heat[v - 3],
        f64::INFINITY,
        "the vertex on the chest joint is at distance 0 from a bone: h = ∞"
    );
    assert_eq!(
        (rig.fallback_components, rig.fallback_vertices),
        (1, BLIND_CUBE_VERTICES),
        "the cube is the one piece that sees no bone"
    );
}

/// Two bones from one joint, at right angles; every vertex of the mesh lies on the mirror
/// plane x = y between them, so each is equidistant from both (§4 ties: 1/2 each).
#[test]
fn a_vertex_equidistant_from_two_bones_sharing_a_joint_gets_both_half_each() {
    let bvh = parse_bvh(
        Path::new("fork.bvh"),
        "HIERARCHY\nROOT J\n{\nOFFSET 0 0 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 1 0 0\n}\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n",
    )
    .expect("fork skeleton");
    let mesh = parse_obj(
        Path::new("fork.obj"),
        "v 0.5 0.5 0.3\nv 0.5 0.5 -0.3\nv 2 2 0\nv 0.25 0.25 0.8\nf 1 2 3\nf 1 3 4\n",
    )
    .expect("fork mesh");
    let skeleton = Skeleton::new(&bvh);
    let rig = rig(&mesh, &skeleton, &mut |_| {}).expect("rigs");
    for i in 0..4 {
        assert_eq!(
            rig.closest.row(i),
            &[0, 1],
            "S row {}: both bones tie",
            i + 1
        );
        assert_eq!(
            rig.visible.row(i),
            &[0, 1],
            "C row {}: both bones tie and are visible",
            i + 1
        );
        for j in 0..2 {
            let w = rig.weight(i, j);
            assert!(
                (w - 0.5).abs() < 1e-12,
                "W[{}][{}] = {w}, expected 1/2",
                i + 1,
                j + 1
            );
        }
    }
}
