//! The definitions of spec §4 written out plainly (the closest point of a bone, visibility by
//! brute force over every triangle, S, C and h of one vertex), for the tests that check the
//! rig against them: `rig_data.rs` and `write_files.rs` on the project's own figure, the
//! course suite on the course meshes. Nothing here is borrowed from the rig, so that a mistake
//! in the rig's own code shows as a disagreement.
#![allow(dead_code)] // each test crate uses its own subset

use glam::DVec3;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::exact::segment_hits_triangle;
use personviewer::rig::TIE_TOLERANCE;

/// The closest point of segment a–b to p (§4: t clamped to [0, 1]; a zero-length bone is a).
pub fn closest_point_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    if ab.length_squared() == 0.0 {
        return a;
    }
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    a + ab * t
}

/// Whether bone `bone` is visible from vertex `i`: no triangle that does not contain i meets
/// the segment from the vertex to its closest point on the bone (a bone at distance 0 is
/// visible). Brute force over every triangle; a triangle whose box misses the segment's box
/// cannot meet it, so only the others are tested.
pub fn visible_brute_force(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    skeleton: &Skeleton,
    i: usize,
    bone: usize,
) -> bool {
    let p = positions[i];
    let b = &skeleton.bones[bone];
    let q = closest_point_on_segment(p, b.head, b.tail);
    if p == q {
        return true;
    }
    let (low, high) = (p.min(q), p.max(q));
    !triangles.iter().any(|t| {
        let corners = t.map(|v| positions[v as usize]);
        let (t_low, t_high) = (
            corners[0].min(corners[1]).min(corners[2]),
            corners[0].max(corners[1]).max(corners[2]),
        );
        !t.contains(&(i as u32))
            && t_low.cmple(high).all()
            && low.cmple(t_high).all()
            && segment_hits_triangle(p, q, &corners)
    })
}

/// Row i of S, C and h as §4 defines them, 0-based bones.
#[derive(Debug, PartialEq)]
pub struct Row {
    pub closest: Vec<u32>,
    pub visible: Vec<u32>,
    pub heat: f64,
}

/// S, C and h of vertex `i`, from the distances to every bone and brute-force visibility.
pub fn row(positions: &[DVec3], triangles: &[[u32; 3]], skeleton: &Skeleton, i: usize) -> Row {
    let p = positions[i];
    let distances: Vec<f64> = skeleton
        .bones
        .iter()
        .map(|b| p.distance(closest_point_on_segment(p, b.head, b.tail)))
        .collect();
    // Two distances tie when they differ by at most TIE_TOLERANCE of the larger.
    let ties = |d: f64, best: f64| d - best <= TIE_TOLERANCE * d;
    let closest_of = |bones: &[usize]| -> (Vec<u32>, Option<f64>) {
        let best = bones.iter().map(|&j| distances[j]).reduce(f64::min);
        let set = best.map_or(Vec::new(), |best| {
            bones
                .iter()
                .filter(|&&j| ties(distances[j], best))
                .map(|&j| j as u32)
                .collect()
        });
        (set, best)
    };
    let every: Vec<usize> = (0..skeleton.bones.len()).collect();
    let seen: Vec<usize> = every
        .iter()
        .copied()
        .filter(|&j| visible_brute_force(positions, triangles, skeleton, i, j))
        .collect();
    let (closest, _) = closest_of(&every);
    let (visible, best_visible) = closest_of(&seen);
    Row {
        closest,
        visible,
        heat: best_visible.map_or(0.0, |d| 1.0 / (d * d)),
    }
}

/// Every weight finite and every row of W summing to 1 within 1e-9 (spec §4).
pub fn assert_weight_rows_sum_to_one(rig: &personviewer::rig::Rig, what: &str) {
    for i in 0..rig.vertex_count {
        let row = rig.weight_row(i);
        assert!(
            row.iter().all(|w| w.is_finite()),
            "{what}: W row {} has a non-finite weight",
            i + 1
        );
        let sum: f64 = row.iter().sum();
        assert!(
            (sum - 1.0).abs() <= 1e-9,
            "{what}: W row {} sums to {sum}, expected 1 within 1e-9",
            i + 1
        );
    }
}

/// L = Δ(A·1) − A (spec §4) with A from the sides of the faces: rows sum to 0, columns
/// ascending, symmetric, −1 exactly where two vertices share a side of some face, the degree
/// on the diagonal, and one −1 per side in each direction. The sides are found here from the
/// faces, not taken from the mesh's own edge list.
pub fn assert_laplacian_of_the_faces(
    rig: &personviewer::rig::Rig,
    mesh: &personviewer::model::mesh::ObjMesh,
    what: &str,
) {
    use std::collections::{HashMap, HashSet};
    let l = &rig.laplacian;
    let v = rig.vertex_count;
    let mut entries = HashMap::new();
    for i in 0..v {
        let sum: f64 = l.row(i).map(|(_, x)| x).sum();
        assert_eq!(
            sum,
            0.0,
            "{what}: row {} of L sums to {sum}, expected 0",
            i + 1
        );
        let columns: Vec<u32> = l.row(i).map(|(k, _)| k).collect();
        assert!(
            columns.windows(2).all(|w| w[0] < w[1]),
            "{what}: row {} columns not ascending",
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
            "{what}: L[{},{}] = {x} but L[{},{}] differs",
            i + 1,
            k + 1,
            k + 1,
            i + 1
        );
    }
    let sides: HashSet<[u32; 2]> = mesh
        .faces()
        .flat_map(|face| {
            (0..face.len()).filter_map(move |k| {
                let (a, b) = (face[k].v, face[(k + 1) % face.len()].v);
                (a != b).then(|| [a.min(b), a.max(b)])
            })
        })
        .collect();
    for i in 0..v {
        let neighbours = l.row(i).filter(|&(k, _)| k as usize != i).count();
        for (k, x) in l.row(i) {
            if k as usize == i {
                assert_eq!(
                    x,
                    neighbours as f64,
                    "{what}: L[{0},{0}] is the degree of vertex {0}",
                    i + 1
                );
            } else {
                assert_eq!(
                    x,
                    -1.0,
                    "{what}: L[{},{}] off the diagonal is −1",
                    i + 1,
                    k + 1
                );
                let pair = [(i as u32).min(k), (i as u32).max(k)];
                assert!(
                    sides.contains(&pair),
                    "{what}: L[{},{}] is set but they share no side of a face",
                    i + 1,
                    k + 1
                );
            }
        }
    }
    let off_diagonal = entries.iter().filter(|(&(i, k), _)| i != k).count();
    assert_eq!(
        off_diagonal,
        2 * sides.len(),
        "{what}: L has one −1 per side of a face in each direction"
    );
}
