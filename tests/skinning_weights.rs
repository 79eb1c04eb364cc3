//! Hand-made weights and bone transforms: the centre of rotation of `B` for sets of three
//! and four bones (spec §7), rows the rig never makes (empty, many bones), and the agreement
//! of the render path with the f64 path on them.

use glam::{DMat4, DQuat, DVec3};
use personviewer::skinning::Vertex;
use personviewer::skinning::{SkinMethod, Skinning};

/// A rigid transform turning by `angle` about `axis` through `centre`.
fn rotation_about(centre: DVec3, axis: DVec3, angle: f64) -> DMat4 {
    DMat4::from_translation(centre)
        * DMat4::from_axis_angle(axis.normalize(), angle)
        * DMat4::from_translation(-centre)
}

/// A small grid of points around `centre`, with unit normals.
fn points_around(centre: DVec3) -> (Vec<DVec3>, Vec<DVec3>) {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            let offset = DVec3::new(i as f64 * 0.3 - 0.45, j as f64 * 0.2 - 0.3, 0.1 * i as f64);
            positions.push(centre + offset);
            normals.push(DVec3::new(1.0, i as f64, j as f64).normalize());
        }
    }
    (positions, normals)
}

#[test]
fn spherical_turns_three_bones_about_their_common_centre() {
    // Three bones turning about different axes through one point c: the least-squares
    // centre is exactly c (the system has full rank), so B is the blended rotation about c.
    let c = DVec3::new(1.0, 2.0, -0.5);
    let transforms = [
        rotation_about(c, DVec3::new(0.0, 1.0, 0.2), 0.7),
        rotation_about(c, DVec3::new(1.0, 0.0, 0.3), -0.4),
        rotation_about(c, DVec3::new(0.2, 0.3, 1.0), 1.1),
    ];
    let (positions, normals) = points_around(c + DVec3::new(0.2, 0.1, 0.0));
    let v = positions.len();
    let row = [0.5, 0.3, 0.2];
    let mut weights = vec![0.0; v * 3];
    for (j, &w) in row.iter().enumerate() {
        weights[j * v..(j + 1) * v].fill(w);
    }
    let skinning = Skinning::from_weights(&positions, &normals, &weights, 3);
    let (skinned, skinned_normals) = skinning.skin_f64(SkinMethod::Spherical, &transforms);
    let quaternions: Vec<DQuat> = transforms
        .iter()
        .map(|m| DQuat::from_mat4(m).normalize())
        .collect();
    let mut blend = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    for (q, &w) in quaternions.iter().zip(&row) {
        let q = if q.dot(quaternions[0]) < 0.0 { -*q } else { *q };
        blend += q * w;
    }
    let blend = blend.normalize();
    for i in 0..v {
        let expected = blend * (positions[i] - c) + c;
        let expected_normal = blend * normals[i];
        assert!(
            skinned[i].distance(expected) <= 1e-12 && skinned_normals[i].distance(expected_normal) <= 1e-12,
            "point {i} should turn by the blended rotation about the common centre {c} to {expected}, is at {}",
            skinned[i]
        );
    }
}

#[test]
fn spherical_uses_the_least_squares_centre_of_four_unrelated_bones() {
    // Four bones with no common fixed point: r_c minimises Σ_pairs |(R_a − R_b) r − (t_b − t_a)|².
    // Its gradient vanishes there; a point off it moves the skinned vertices.
    let transforms = [
        rotation_about(DVec3::new(0.0, 1.0, 0.0), DVec3::X, 0.5),
        rotation_about(DVec3::new(0.3, 1.2, 0.1), DVec3::Y, -0.6),
        DMat4::from_translation(DVec3::new(0.1, -0.2, 0.05))
            * rotation_about(DVec3::new(-0.2, 0.9, 0.0), DVec3::Z, 0.8),
        rotation_about(DVec3::new(0.1, 1.1, -0.3), DVec3::new(1.0, 1.0, 0.0), 0.3),
    ];
    let row = [0.4, 0.3, 0.2, 0.1];
    let position = DVec3::new(0.1, 1.0, 0.0);
    let skinning = Skinning::from_weights(&[position], &[DVec3::Y], &row, 4);
    let (skinned, _) = skinning.skin_f64(SkinMethod::Spherical, &transforms);

    // Reference: the normal equations solved here with a plain 3×3 inverse (full rank).
    let mut normal_matrix = glam::DMat3::ZERO;
    let mut right_side = DVec3::ZERO;
    for a in 0..4 {
        for b in a + 1..4 {
            let difference =
                glam::DMat3::from_mat4(transforms[a]) - glam::DMat3::from_mat4(transforms[b]);
            let offset = transforms[b].w_axis.truncate() - transforms[a].w_axis.truncate();
            normal_matrix += difference.transpose() * difference;
            right_side += difference.transpose() * offset;
        }
    }
    assert!(
        normal_matrix.determinant().abs() > 1e-6,
        "the test's system has full rank"
    );
    let centre = normal_matrix.inverse() * right_side;
    let quaternions: Vec<DQuat> = transforms
        .iter()
        .map(|m| DQuat::from_mat4(m).normalize())
        .collect();
    let mut blend = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let mut carried = DVec3::ZERO;
    for ((q, m), &w) in quaternions.iter().zip(&transforms).zip(&row) {
        let q = if q.dot(quaternions[0]) < 0.0 { -*q } else { *q };
        blend += q * w;
        carried += w * m.transform_point3(centre);
    }
    let expected = blend.normalize() * (position - centre) + carried;
    assert!(
        skinned[0].distance(expected) <= 1e-10,
        "B should place the vertex by the least-squares centre {centre}: expected {expected}, got {}",
        skinned[0]
    );
}

#[test]
fn rows_the_rig_never_makes_are_handled_by_every_path() {
    // 300 bones (more than the packed render path's 8-bit ids, so the portable kernels run)
    // and 40 (the packed AVX2 kernels run where the CPU has them); a vertex with no weight at
    // all (it keeps its rest pose).
    for bone_count in [300, 40] {
        let positions: Vec<DVec3> = (0..50)
            .map(|i| DVec3::new(i as f64 * 0.1, (i % 7) as f64 * 0.2, 0.5))
            .collect();
        let normals: Vec<DVec3> = (0..50)
            .map(|i| DVec3::new(0.3, 1.0, (i % 5) as f64 * 0.1).normalize())
            .collect();
        let v = positions.len();
        let mut weights = vec![0.0; v * bone_count];
        for i in 1..v {
            let bones = [
                (i * 37) % bone_count,
                (i * 53 + 7) % bone_count,
                bone_count - 1 - i % 40,
            ];
            let row = [0.6, 0.3, 0.1];
            for (&j, &w) in bones.iter().zip(&row) {
                weights[j * v + i] += w;
            }
        }
        let transforms: Vec<DMat4> = (0..bone_count)
            .map(|j| {
                let angle = j as f64 * 0.01;
                DMat4::from_translation(DVec3::new(0.0, angle, -angle))
                    * DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), angle)
            })
            .collect();
        let skinning = Skinning::from_weights(&positions, &normals, &weights, bone_count);
        let mut out = vec![Vertex::default(); v];
        for method in SkinMethod::ALL {
            let (skinned, skinned_normals) = skinning.skin_f64(method, &transforms);
            assert_eq!(
                (skinned[0], skinned_normals[0]),
                (positions[0], normals[0]),
                "{}: a vertex without weights keeps its rest pose",
                method.name()
            );
            skinning.skin_into(method, &transforms, &mut out);
            for i in 0..v {
                let p = DVec3::from(out[i].position.map(f64::from));
                let n = DVec3::from(out[i].normal.map(f64::from));
                assert!(
                p.distance(skinned[i]) <= 1e-5 && n.distance(skinned_normals[i]) <= 1e-5,
                "{} with {bone_count} bones: vertex {} on the render path should be where the f64 path puts it ({}), is at {p}",
                method.name(),
                i + 1,
                skinned[i]
            );
            }
        }
    }
}

#[test]
fn every_kernel_puts_every_vertex_in_its_place_across_several_chunks() {
    // 10 000 vertices: more than two of the chunks the kernels group by row length, with rows
    // of 0 to 20 bones in a scrambled order, so a vertex written to a wrong place, a group
    // read from the wrong words, or a chunk boundary off by one shows up.
    let bone_count = 40;
    let v = 10_000;
    let positions: Vec<DVec3> = (0..v)
        .map(|i| {
            DVec3::new(
                (i % 101) as f64 * 0.01,
                (i % 89) as f64 * 0.02,
                (i % 13) as f64 * 0.1,
            )
        })
        .collect();
    let normals: Vec<DVec3> = (0..v)
        .map(|i| DVec3::new(0.3, 1.0, (i % 5) as f64 * 0.1 - 0.2).normalize())
        .collect();
    let mut weights = vec![0.0; v * bone_count];
    let mut lengths = std::collections::BTreeSet::new();
    for i in 0..v {
        let length = (i * 13 + i / 21) % 21;
        lengths.insert(length);
        for k in 0..length {
            let j = (i * 31 + k * 17) % bone_count;
            weights[j * v + i] += 1.0 + k as f64;
        }
        let total: f64 = (0..bone_count).map(|j| weights[j * v + i]).sum();
        if total > 0.0 {
            for j in 0..bone_count {
                weights[j * v + i] /= total;
            }
        }
    }
    assert_eq!(
        lengths.len(),
        21,
        "the rows should have every length from 0 to 20"
    );
    let transforms: Vec<DMat4> = (0..bone_count)
        .map(|j| {
            let angle = j as f64 * 0.05;
            DMat4::from_translation(DVec3::new(angle, 0.5 * angle, -angle))
                * DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), angle)
        })
        .collect();
    let skinning = Skinning::from_weights(&positions, &normals, &weights, bone_count);
    let mut out = vec![Vertex::default(); v];
    for method in SkinMethod::ALL {
        let (skinned, skinned_normals) = skinning.skin_f64(method, &transforms);
        for kernels in skinning.kernels_available() {
            out.fill(Vertex::default());
            skinning.skin_into_with(kernels, method, &transforms, &mut out);
            for i in 0..v {
                let p = DVec3::from(out[i].position.map(f64::from));
                let n = DVec3::from(out[i].normal.map(f64::from));
                assert!(
                    p.distance(skinned[i]) <= 1e-5 && n.distance(skinned_normals[i]) <= 1e-5,
                    "{} on the {kernels:?} kernels: vertex {} should be at {} with normal {}, is at {p} with normal {n}",
                    method.name(),
                    i + 1,
                    skinned[i],
                    skinned_normals[i]
                );
            }
        }
    }
}
