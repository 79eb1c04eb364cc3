//! The attachment of SPEC §4 on the course data, checked against its definitions.

use std::path::Path;

use glam::DVec3;
use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::io::bvh::parse_bvh;
use personviewer::io::obj::parse_obj;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::exact::segment_hits_triangle;
use personviewer::rig::{rig, TIE_TOLERANCE};

/// The closest point of segment a–b to p, written here rather than borrowed from the rig, so
/// that a mistake in the rig's own clamp would show as a disagreement.
fn closest_point_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    if ab.length_squared() == 0.0 {
        return a;
    }
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    a + ab * t
}

fn data(name: &str) -> String {
    format!("{}/../shared/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn scene(mesh: &str) -> Scene {
    load_scene(
        Path::new(&data(mesh)),
        Path::new(&data("rundive.bvh")),
        &Reporter { quiet: true },
    )
    .expect("course data loads and rigs")
}

#[test]
fn weight_rows_sum_to_one_and_are_finite() {
    for mesh in ["person-tiny.obj", "person-small.obj"] {
        let scene = scene(mesh);
        let rig = &scene.rig;
        assert_eq!(rig.bone_count, 37);
        for i in 0..rig.vertex_count {
            let row = rig.weight_row(i);
            assert!(
                row.iter().all(|w| w.is_finite()),
                "{mesh}: W row {} has a non-finite weight",
                i + 1
            );
            let sum: f64 = row.iter().sum();
            assert!(
                (sum - 1.0).abs() <= 1e-9,
                "{mesh}: W row {} sums to {sum}, expected 1 within 1e-9",
                i + 1
            );
        }
    }
}

#[test]
fn laplacian_rows_sum_to_zero_and_it_is_symmetric() {
    let scene = scene("person-small.obj");
    let l = &scene.rig.laplacian;
    let v = scene.rig.vertex_count;
    let mut entries = std::collections::HashMap::new();
    for i in 0..v {
        let sum: f64 = l.row(i).map(|(_, x)| x).sum();
        assert_eq!(sum, 0.0, "row {} of L sums to {sum}, expected 0", i + 1);
        let columns: Vec<u32> = l.row(i).map(|(k, _)| k).collect();
        assert!(
            columns.windows(2).all(|w| w[0] < w[1]),
            "row {} columns not ascending",
            i + 1
        );
        for (k, x) in l.row(i) {
            entries.insert((i as u32, k), x);
        }
    }
    for (&(i, k), &x) in &entries {
        assert_eq!(
            entries.get(&(k, i)),
            Some(&x),
            "L[{},{}] = {x} but L[{},{}] differs",
            i + 1,
            k + 1,
            k + 1,
            i + 1
        );
    }
    // A: vertices sharing an edge of some face, −1 each; the degree on the diagonal.
    let edges = scene.mesh.edges();
    let edge_set: std::collections::HashSet<[u32; 2]> = edges.iter().copied().collect();
    for i in 0..v {
        let neighbours = l.row(i).filter(|&(k, _)| k as usize != i).count();
        for (k, x) in l.row(i) {
            if k as usize == i {
                assert_eq!(
                    x,
                    neighbours as f64,
                    "L[{0},{0}] is the degree of vertex {0}",
                    i + 1
                );
            } else {
                assert_eq!(x, -1.0, "L[{},{}] off the diagonal is −1", i + 1, k + 1);
                let pair = [(i as u32).min(k), (i as u32).max(k)];
                assert!(
                    edge_set.contains(&pair),
                    "L[{},{}] is set but they share no edge",
                    i + 1,
                    k + 1
                );
            }
        }
    }
    let off_diagonal = entries.iter().filter(|(&(i, k), _)| i != k).count();
    assert_eq!(
        off_diagonal,
        2 * edges.len(),
        "L has one −1 per edge in each direction"
    );
}

/// Brute force over all triangles (no acceleration structure): the §4 visibility rule.
fn visible_brute_force(scene: &Scene, i: usize, bone: usize) -> bool {
    let p = scene.mesh.positions[i];
    let b = &scene.skeleton.bones[bone];
    let q = closest_point_on_segment(p, b.head, b.tail);
    if p == q {
        return true;
    }
    !scene.triangles.iter().any(|t| {
        !t.contains(&(i as u32))
            && segment_hits_triangle(p, q, &t.map(|v| scene.mesh.positions[v as usize]))
    })
}

#[test]
fn closest_and_visible_bones_match_a_brute_force_check_on_person_tiny() {
    let scene = scene("person-tiny.obj");
    let rig = &scene.rig;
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

        let visible: Vec<usize> = (0..37)
            .filter(|&j| visible_brute_force(&scene, i, j))
            .collect();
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
    let mut blind_rows = 0;
    for i in 0..scene.rig.vertex_count {
        if scene.rig.visible.row(i).is_empty() {
            blind_rows += 1;
            assert_eq!(scene.rig.heat[i], 0.0);
            assert!(
                scene.rig.weight_row(i).iter().all(|w| w.is_finite()),
                "vertex {} that sees no bone has a non-finite weight",
                i + 1
            );
            let sum: f64 = scene.rig.weight_row(i).iter().sum();
            assert!(
                (sum - 1.0).abs() < 1e-9,
                "fallback vertex {} weights sum to {sum}",
                i + 1
            );
        }
    }
    assert!(
        blind_rows >= scene.rig.fallback_vertices,
        "every fallback vertex has a bare C row: found {blind_rows} bare rows for {} fallback vertices",
        scene.rig.fallback_vertices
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
