//! What the three deformations must show on a limb (spec §7): a capped cylinder made here
//! around two collinear bones, weighted by our own rig (§4).
//!
//! - twisted 180° about the bone axis at the joint: `b` pinches the limb to a line there (the
//!   "candy wrapper"), `B` and `D` keep its cross-section;
//! - bent 90° at the joint: `B` and `D` keep every ring's radius and the enclosed volume, `b`
//!   narrows the elbow;
//! - weighted entirely to one bone, the mesh moves exactly with that bone under all three.

mod limb;

use std::path::Path;
use std::sync::OnceLock;

use glam::{DMat4, DVec3};
use limb::{cylinder, limb_bvh, RADIUS};
use personviewer::io::bvh::parse_bvh;
use personviewer::io::obj::parse_obj;
use personviewer::model::mesh::ObjMesh;
use personviewer::model::motion::Bvh;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::rig;
use personviewer::skinning::Vertex;
use personviewer::skinning::{SkinMethod, Skinning};

/// Ring intervals along the cylinder (ring k at y = k · LENGTH / RINGS, k = 0..=RINGS), and
/// vertices per ring.
const RINGS: usize = 40;
const SEGMENTS: usize = 32;

/// The limb's motion (tests/limb): 0 rest, 1 the joint twisted 180° about y, 2 the joint bent
/// 90° about z, 3 a general pose (root moved and turned, joint turned about all three axes).
const FRAMES: [&str; 4] = [
    "0 0 0 0 0 0 0 0 0",
    "0 0 0 0 0 0 0 0 180",
    "0 0 0 0 0 0 90 0 0",
    "1 -2 3 30 -40 50 20 -35 60",
];

const TWIST: usize = 1;
const BEND: usize = 2;
const GENERAL: usize = 3;

struct Limb {
    mesh: ObjMesh,
    bvh: Bvh,
    skeleton: Skeleton,
    normals: Vec<DVec3>,
    skinning: Skinning,
}

fn limb() -> &'static Limb {
    static LIMB: OnceLock<Limb> = OnceLock::new();
    LIMB.get_or_init(|| {
        let mesh = parse_obj(
            Path::new("cylinder.obj"),
            &cylinder(RINGS + 1, SEGMENTS, &[]),
        )
        .expect("the cylinder parses");
        let bvh =
            parse_bvh(Path::new("limb.bvh"), &limb_bvh(&FRAMES)).expect("the limb skeleton parses");
        let skeleton = Skeleton::new(&bvh);
        assert_eq!(skeleton.bones.len(), 2, "the limb has two bones");
        let rig = rig(&mesh, &skeleton, &mut |_| {}).expect("the cylinder rigs");
        let normals = mesh.vertex_normals();
        let skinning = Skinning::new(&mesh.positions, &normals, &rig);
        Limb {
            mesh,
            bvh,
            skeleton,
            normals,
            skinning,
        }
    })
}

/// Each ring's smallest and largest distance of its vertices from its centroid.
fn ring_radii(positions: &[DVec3]) -> Vec<(f64, f64)> {
    (0..=RINGS)
        .map(|k| {
            let ring = &positions[k * SEGMENTS..(k + 1) * SEGMENTS];
            let centroid = ring.iter().sum::<DVec3>() / SEGMENTS as f64;
            ring.iter()
                .map(|p| p.distance(centroid))
                .fold((f64::INFINITY, 0.0_f64), |(lo, hi), d| {
                    (lo.min(d), hi.max(d))
                })
        })
        .collect()
}

/// The volume enclosed by the (closed, outward-facing) mesh: Σ a·(b × c)/6 over its triangles.
fn enclosed_volume(mesh: &ObjMesh, positions: &[DVec3]) -> f64 {
    mesh.triangles()
        .iter()
        .map(|&[a, b, c]| {
            let (a, b, c) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

fn transforms(frame: usize) -> Vec<DMat4> {
    let limb = limb();
    limb.skeleton.bone_transforms_at(&limb.bvh, Some(frame))
}

#[test]
fn the_rig_weights_the_joint_ring_half_and_half() {
    // The premise of the twist and bend tests: the ring at the joint blends both bones.
    let limb = limb();
    let joint_ring = RINGS / 2;
    for s in 0..SEGMENTS {
        let i = joint_ring * SEGMENTS + s;
        let row: Vec<(usize, f64)> = limb.skinning.influences_of(i).collect();
        assert!(
            row.len() == 2 && (row[0].1 - 0.5).abs() < 0.05,
            "vertex {} on the joint ring should weigh both bones about equally, has {row:?}",
            i + 1
        );
    }
}

#[test]
fn a_180_degree_twist_pinches_linear_and_keeps_spherical_and_dual_quaternion_round() {
    let limb = limb();
    let twist = transforms(TWIST);
    for method in SkinMethod::ALL {
        let (positions, _) = limb.skinning.skin_f64(method, &twist);
        let radii = ring_radii(&positions);
        // Near the joint: the rings between the two bones' middles.
        let near_joint = RINGS / 4..=3 * RINGS / 4;
        let narrowest = radii[near_joint.clone()]
            .iter()
            .map(|r| r.1)
            .fold(f64::INFINITY, f64::min);
        let smallest_anywhere = radii.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        println!(
            "twist 180°, {:>9}: narrowest ring near the joint {:.4} of the rest radius, smallest vertex distance {:.4}",
            method.name(),
            narrowest / RADIUS,
            smallest_anywhere / RADIUS
        );
        match method {
            SkinMethod::Linear => assert!(
                narrowest < 0.1 * RADIUS,
                "b should collapse the twisted limb near the joint below 0.1 of its radius ({}), narrowest ring is {narrowest}",
                0.1 * RADIUS
            ),
            _ => assert!(
                smallest_anywhere > 0.9 * RADIUS,
                "{} should keep every ring of the twisted limb above 0.9 of its radius ({}), one vertex is {smallest_anywhere} from its ring's centre",
                method.name(),
                0.9 * RADIUS
            ),
        }
    }
}

#[test]
fn a_90_degree_bend_keeps_rings_and_volume_under_spherical_and_dual_quaternion() {
    let limb = limb();
    let bend = transforms(BEND);
    let rest_volume = enclosed_volume(&limb.mesh, &limb.mesh.positions);
    let rest_radii = ring_radii(&limb.mesh.positions);
    // The polygon's vertices lie on the circle: that is the rest radius of every ring.
    for &(lo, hi) in &rest_radii {
        assert!((lo - RADIUS).abs() < 1e-12 && (hi - RADIUS).abs() < 1e-12);
    }
    let mut linear_narrowest = f64::INFINITY;
    for method in SkinMethod::ALL {
        let (positions, _) = limb.skinning.skin_f64(method, &bend);
        let radii = ring_radii(&positions);
        let narrowest = radii.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let widest = radii.iter().map(|r| r.1).fold(0.0, f64::max);
        let volume = enclosed_volume(&limb.mesh, &positions);
        println!(
            "bend 90°, {:>9}: ring radii {:.4} to {:.4} of the rest radius, volume {:.4} of the rest volume",
            method.name(),
            narrowest / RADIUS,
            widest / RADIUS,
            volume / rest_volume
        );
        match method {
            SkinMethod::Linear => linear_narrowest = narrowest,
            _ => {
                assert!(
                    narrowest >= 0.95 * RADIUS && widest <= 1.05 * RADIUS,
                    "{} should keep every ring of the bent limb within 5% of the rest radius {RADIUS}, rings range from {narrowest} to {widest}",
                    method.name()
                );
                assert!(
                    (volume / rest_volume - 1.0).abs() <= 0.02,
                    "{} should keep the bent limb's volume within 2% of {rest_volume}, it is {volume}",
                    method.name()
                );
            }
        }
    }
    assert!(
        linear_narrowest < 0.9 * RADIUS,
        "b should narrow the bent elbow measurably (a ring below 0.9 of the radius, {}), its narrowest is {linear_narrowest}",
        0.9 * RADIUS
    );
}

#[test]
fn a_mesh_weighted_to_one_bone_moves_exactly_with_it_under_all_three() {
    let limb = limb();
    let v = limb.mesh.positions.len();
    for bone in 0..2 {
        let mut weights = vec![0.0; v * 2];
        weights[bone * v..(bone + 1) * v].fill(1.0);
        let skinning = Skinning::from_weights(&limb.mesh.positions, &limb.normals, &weights, 2);
        for frame in [TWIST, BEND, GENERAL] {
            let m = transforms(frame)[bone];
            let mut out = vec![Vertex::default(); v];
            for method in SkinMethod::ALL {
                let (positions, normals) =
                    skinning.skin_f64(method, &[transforms(frame)[0], transforms(frame)[1]]);
                skinning.skin_into(method, &transforms(frame), &mut out);
                for i in 0..v {
                    let expected = m.transform_point3(limb.mesh.positions[i]);
                    let expected_normal = m.transform_vector3(limb.normals[i]);
                    let error = positions[i].distance(expected);
                    let normal_error = normals[i].distance(expected_normal);
                    assert!(
                        error <= 1e-9 && normal_error <= 1e-9,
                        "frame {frame}, {}: vertex {} weighted to bone {} alone should move with it to {expected} (normal {expected_normal}), got {} ({}), off by {error:e} / {normal_error:e}",
                        method.name(),
                        i + 1,
                        bone + 1,
                        positions[i],
                        normals[i]
                    );
                    let rendered = DVec3::from(out[i].position.map(f64::from));
                    assert!(
                        rendered.distance(expected) <= 1e-5,
                        "frame {frame}, {} (f32 path): vertex {} should be at {expected}, is at {rendered}",
                        method.name(),
                        i + 1
                    );
                }
            }
        }
    }
}

#[test]
fn spherical_and_dual_quaternion_agree_where_two_bones_turn_about_their_joint() {
    // With two bones meeting at a joint, the relative motion is a rotation about the joint:
    // B's least-squares centre lies on its axis and DQ's blend turns about the same point, by
    // the same blended quaternion. A wrong centre of rotation in B would show here.
    // Compared where both use the same weights: rows whose every weight is ≥ 0.01 (B drops
    // smaller ones, D keeps them).
    let limb = limb();
    let same_weights: Vec<usize> = (0..limb.mesh.positions.len())
        .filter(|&i| limb.skinning.influences_of(i).all(|(_, w)| w >= 0.01))
        .collect();
    let blended = same_weights
        .iter()
        .filter(|&&i| limb.skinning.influences_of(i).count() == 2)
        .count();
    assert!(
        blended >= 2 * SEGMENTS,
        "at least two rings should blend both bones with weights ≥ 0.01, {blended} vertices do"
    );
    for frame in [TWIST, BEND, GENERAL] {
        let t = transforms(frame);
        let (spherical, spherical_normals) = limb.skinning.skin_f64(SkinMethod::Spherical, &t);
        let (dual, dual_normals) = limb.skinning.skin_f64(SkinMethod::DualQuaternion, &t);
        for &i in &same_weights {
            let error = spherical[i].distance(dual[i]);
            let normal_error = spherical_normals[i].distance(dual_normals[i]);
            assert!(
                error <= 1e-9 && normal_error <= 1e-9,
                "frame {frame}: vertex {} should be placed alike by B and D, B at {} and D at {} (normals {} and {})",
                i + 1,
                spherical[i],
                dual[i],
                spherical_normals[i],
                dual_normals[i]
            );
        }
    }
}
