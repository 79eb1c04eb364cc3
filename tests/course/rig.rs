//! The attachment of spec §4 on the course meshes, checked against its definitions, with the
//! course's own numbers: B = 37 for rundive, person-tiny's 27 vertices that see no bone (6 of
//! them in its two blind pieces), person-small's two blind pieces of 16 vertices.
//! (tests/rig_data.rs checks the same on the project's own figure.)

use std::path::Path;

use personviewer::app::scene::{load_scene, Reporter, Scene};

use crate::data::{data, MOTION};
use crate::reference_rig::{
    assert_laplacian_of_the_faces, assert_weight_rows_sum_to_one, closest_point_on_segment,
    visible_brute_force,
};
use personviewer::rig::TIE_TOLERANCE;

fn scene(mesh: &str) -> Scene {
    load_scene(&data(mesh), Path::new(MOTION), &Reporter { quiet: true })
        .expect("course data loads and rigs")
}

#[test]
fn weight_rows_sum_to_one_and_are_finite() {
    for mesh in ["person-tiny.obj", "person-small.obj"] {
        let scene = scene(mesh);
        assert_eq!(scene.rig.bone_count, 37);
        assert_weight_rows_sum_to_one(&scene.rig, mesh);
    }
}

#[test]
fn laplacian_rows_sum_to_zero_and_it_is_symmetric() {
    let scene = scene("person-small.obj");
    assert_laplacian_of_the_faces(&scene.rig, &scene.mesh, "person-small");
}

#[test]
fn closest_and_visible_bones_match_a_brute_force_check_on_person_tiny() {
    let scene = scene("person-tiny.obj");
    let rig = &scene.rig;
    let visible_from = |i: usize, j: usize| {
        visible_brute_force(
            &scene.mesh.positions,
            &scene.triangles,
            &scene.skeleton,
            i,
            j,
        )
    };
    let mut bare_rows = 0;
    for i in 0..rig.vertex_count {
        let p = scene.mesh.positions[i];
        let distances: Vec<f64> = scene
            .skeleton
            .bones
            .iter()
            .map(|b| p.distance(closest_point_on_segment(p, b.head, b.tail)))
            .collect();
        let ties = |d: f64, best: f64| d - best <= TIE_TOLERANCE * d;
        let best = distances.iter().cloned().fold(f64::INFINITY, f64::min);
        let expected_s: Vec<u32> = (0..37)
            .filter(|&j| ties(distances[j as usize], best))
            .collect();
        assert_eq!(rig.closest.row(i), expected_s.as_slice(), "S row {}", i + 1);

        let visible: Vec<usize> = (0..37).filter(|&j| visible_from(i, j)).collect();
        let c = rig.visible.row(i);
        for &j in c {
            assert!(
                visible.contains(&(j as usize)),
                "C row {} lists bone {} that brute force finds hidden",
                i + 1,
                j + 1
            );
        }
        match visible.iter().map(|&j| distances[j]).reduce(f64::min) {
            Some(best_visible) => {
                let expected_c: Vec<u32> = visible
                    .iter()
                    .filter(|&&j| ties(distances[j], best_visible))
                    .map(|&j| j as u32)
                    .collect();
                assert_eq!(
                    c,
                    expected_c.as_slice(),
                    "C row {}: the closest visible bones",
                    i + 1
                );
                let expected_h = 1.0 / (best_visible * best_visible);
                assert_eq!(rig.heat[i], expected_h, "h row {}", i + 1);
            }
            None => {
                assert!(
                    c.is_empty(),
                    "vertex {} sees no bone, so its C row must be bare",
                    i + 1
                );
                assert_eq!(rig.heat[i], 0.0, "vertex {} sees no bone, so h = 0", i + 1);
                bare_rows += 1;
            }
        }
    }
    assert_eq!(
        rig.fallback_components, 2,
        "person-tiny has two pieces that see no bone"
    );
    // Vertices that see no bone but sit in a piece where others do keep a bare C row and
    // h = 0 without the fallback; the two blind pieces (eyebrows) hold 6 of the 27.
    assert_eq!(
        bare_rows, 27,
        "person-tiny has 27 vertices that see no bone"
    );
    assert_eq!(
        rig.fallback_vertices, 6,
        "the two blind pieces of person-tiny have 6 vertices"
    );
}

#[test]
fn person_small_blind_pieces_still_get_weights() {
    let scene = scene("person-small.obj");
    // Its two eyebrows (16 vertices) see no bone: the fallback of §4 weights them.
    assert_eq!(
        (scene.rig.fallback_components, scene.rig.fallback_vertices),
        (2, 16),
        "person-small's blind pieces (components, vertices)"
    );
    let rig = &scene.rig;
    let fallback: Vec<usize> = (0..rig.vertex_count).filter(|&i| rig.fallback[i]).collect();
    assert_eq!(
        fallback.len(),
        rig.fallback_vertices,
        "the vertices marked for the fallback are the count the rig reports"
    );
    for i in fallback {
        // h.out and C.out keep the spec's values for them: a bare C row and h = 0.
        assert!(
            rig.visible.row(i).is_empty() && rig.heat[i] == 0.0,
            "fallback vertex {} has a bare C row and h = 0, got C {:?}, h {}",
            i + 1,
            rig.visible.row(i),
            rig.heat[i]
        );
        // The solve weights them all the same: a row of finite weights summing to 1.
        let row = rig.weight_row(i);
        let sum: f64 = row.iter().sum();
        assert!(
            row.iter().all(|w| w.is_finite()) && (sum - 1.0).abs() < 1e-9,
            "fallback vertex {} gets weights that sum to 1, got sum {sum}",
            i + 1
        );
    }
}
