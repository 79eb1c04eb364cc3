//! Balls round a joint (spec §16, `--weights robust`): a piece of the mesh that is a sphere
//! with a joint inside it — the joint spheres of a robot, a ball at a mannequin's elbow —
//! moves rigidly with that joint. Turning about a point inside it, a sphere keeps its shape
//! and nearly its place; weights blended across it, as heat blends them across any piece,
//! would squash it when the joint bends. Mixamo's X Bot binds 94 of its 95 pieces, its joint
//! spheres among them, each to one joint.

use glam::DVec3;

use super::segment::{closest_point_on_segment, distance};
use crate::model::skeleton::Skeleton;

/// A piece is a ball when every vertex and every triangle's centroid lies at least this far,
/// as a fraction of the farthest vertex's distance, from the centre of its bounding box: a
/// cube's triangles have their centroids at 0.64 of its corners' distance; a sphere of 16
/// segments and 11 rings (the main suite's) at 0.976, of 8 segments and 7 rings at 0.917.
pub const BALL_ROUNDNESS: f64 = 0.9;

/// The fewest vertices a ball has (an octahedron's 6 lie on a sphere too, and are no ball).
pub const BALL_VERTICES: usize = 20;

/// The largest share of the mesh's vertices a ball that turns with a joint may hold: a
/// character that is mostly one ball, with bones inside it to bend it, still bends.
pub const BALL_SHARE: f64 = 0.1;

/// A ball turns with the bone from its joint unless the bone into the joint passes nearer its
/// centre by more than this fraction of its radius: a ball centred on a joint (within a
/// twentieth of its radius) turns with the joint, and looks the same whichever of the two
/// bones it follows; one whose centre lies back along the bone into the joint sits at that
/// bone's end and moves with it.
pub const BALL_CENTRED: f64 = 0.05;

/// The bone that the piece of `positions` and `triangles` (numbered within the piece) turns
/// with, when it is a ball with a joint inside it (the joint nearest its centre, within
/// [`BALL_ROUNDNESS`] of the radius): the first bone from the joint, which moves with it
/// (§3), unless the bone into the joint passes nearer the centre ([`BALL_CENTRED`]); at a
/// leaf, the bone into it; round several joints apart, the bone into the first of them. None
/// for any other piece, and for a ball of more than [`BALL_SHARE`] of the `mesh_vertices`.
pub(super) fn ball_bone(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    skeleton: &Skeleton,
    mesh_vertices: usize,
) -> Option<u32> {
    if positions.len() < BALL_VERTICES
        || positions.len() as f64 > BALL_SHARE * mesh_vertices as f64
        || triangles.is_empty()
    {
        return None;
    }
    let (min, max) = positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let centre = (min + max) / 2.0;
    let radius = positions
        .iter()
        .map(|p| p.distance(centre))
        .fold(0.0, f64::max);
    if !(radius > 0.0 && radius.is_finite()) {
        return None;
    }
    let floor = BALL_ROUNDNESS * radius;
    let round = positions.iter().all(|p| p.distance(centre) >= floor)
        && triangles.iter().all(|t| {
            let c =
                (positions[t[0] as usize] + positions[t[1] as usize] + positions[t[2] as usize])
                    / 3.0;
            c.distance(centre) >= floor
        });
    if !round {
        return None;
    }
    let place = |k: usize| skeleton.rest_world[k].w_axis.truncate();
    let at: Vec<f64> = (0..skeleton.rest_world.len())
        .map(|k| place(k).distance(centre))
        .collect();
    let (joint, &d) = at.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))?;
    if d >= floor {
        return None;
    }
    let bones = &skeleton.bones;
    // Several joints inside (nodes that turn a bone: an End Site turns none), apart by more
    // than BALL_CENTRED of the radius (joints at one place turn as one): the ball cannot turn
    // with them all, so it turns with none of them and follows the bone into the first, the
    // one whose parent is outside the ball (of such, the one nearest the centre): it moves
    // with the chain below, and the joints inside turn within it.
    let mut inside = vec![false; at.len()];
    for b in bones {
        inside[b.parent] = at[b.parent] < floor;
    }
    let joints: Vec<usize> = (0..at.len()).filter(|&k| inside[k]).collect();
    let apart = joints
        .iter()
        .any(|&a| (joints.iter()).any(|&b| place(a).distance(place(b)) > BALL_CENTRED * radius));
    if apart {
        let first = (bones.iter().enumerate())
            .filter(|(_, b)| inside[b.child] && !inside[b.parent])
            .min_by(|a, b| at[a.1.child].total_cmp(&at[b.1.child]));
        if let Some((k, _)) = first {
            return Some(k as u32);
        }
    }
    // One joint (or the root among several): the bone from the joint, unless the bone into it
    // passes nearer the centre by more than BALL_CENTRED of the radius.
    let to_centre = |k: usize| {
        let b = &bones[k];
        distance(centre, closest_point_on_segment(centre, b.head, b.tail))
    };
    let from = bones.iter().position(|b| b.parent == joint);
    let into = bones.iter().position(|b| b.child == joint);
    match (from, into) {
        (Some(f), Some(i)) if to_centre(i) < to_centre(f) - BALL_CENTRED * radius => Some(i as u32),
        (Some(f), _) => Some(f as u32),
        (None, i) => i.map(|i| i as u32),
    }
}

/// Sets the rows of W (column-major, a row per vertex) of the vertices that a ball holds
/// (`held[v]`: the bone of its ball, [`ball_bone`]) to weight 1 on that bone.
pub(super) fn hold(weights: &mut [f64], held: &[Option<u32>]) {
    let vertex_count = held.len();
    let rows: Vec<(usize, usize)> = (held.iter().enumerate())
        .filter_map(|(v, b)| b.map(|b| (v, b as usize)))
        .collect();
    if rows.is_empty() {
        return;
    }
    for (bone, column) in weights.chunks_mut(vertex_count).enumerate() {
        for &(v, b) in &rows {
            column[v] = f64::from(b == bone);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::skeleton::Bone;
    use glam::DMat4;

    /// A sphere of 16 segments and 7 rings round `centre`: positions and triangles.
    fn sphere(centre: DVec3, radius: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let (rings, segments) = (7u32, 16u32);
        let mut positions = vec![centre + radius * DVec3::Y];
        for ring in 1..=rings {
            let polar = std::f64::consts::PI * f64::from(ring) / f64::from(rings + 1);
            for s in 0..segments {
                let azimuth = std::f64::consts::TAU * f64::from(s) / f64::from(segments);
                let n = DVec3::new(
                    polar.sin() * azimuth.cos(),
                    polar.cos(),
                    polar.sin() * azimuth.sin(),
                );
                positions.push(centre + radius * n);
            }
        }
        positions.push(centre - radius * DVec3::Y);
        let at = |ring: u32, s: u32| 1 + ring * segments + s % segments;
        let bottom = positions.len() as u32 - 1;
        let mut triangles = Vec::new();
        for s in 0..segments {
            triangles.push([0, at(0, s + 1), at(0, s)]);
            for ring in 0..rings - 1 {
                triangles.push([at(ring, s), at(ring, s + 1), at(ring + 1, s + 1)]);
                triangles.push([at(ring, s), at(ring + 1, s + 1), at(ring + 1, s)]);
            }
            triangles.push([at(rings - 1, s), at(rings - 1, s + 1), bottom]);
        }
        (positions, triangles)
    }

    /// A chain of joints up the y axis at the heights `heights`, bone k from joint k to k + 1.
    fn chain_at(heights: &[f64]) -> Skeleton {
        let at: Vec<DVec3> = heights.iter().map(|&y| y * DVec3::Y).collect();
        let bones = (1..at.len())
            .map(|child| Bone {
                parent: child - 1,
                child,
                head: at[child - 1],
                tail: at[child],
            })
            .collect();
        Skeleton {
            bones,
            rest_world: at.iter().map(|&p| DMat4::from_translation(p)).collect(),
            rest_world_inverse: at.iter().map(|&p| DMat4::from_translation(-p)).collect(),
        }
    }

    /// A chain of three joints up the y axis, 1 apart: bone 0 from the root to the middle
    /// joint, bone 1 from it to the top.
    fn chain() -> Skeleton {
        chain_at(&[0.0, 1.0, 2.0])
    }

    #[test]
    fn a_sphere_round_a_joint_turns_with_the_joint_or_with_the_bone_it_sits_back_on() {
        let skeleton = chain();
        let (positions, triangles) = sphere(DVec3::Y, 0.2);
        // The rest of the mesh: 19 more such pieces.
        let n = 20 * positions.len();
        assert_eq!(
            ball_bone(&positions, &triangles, &skeleton, n),
            Some(1),
            "centred on the middle joint: the bone from it"
        );
        // Off the joint by a tenth of the radius sideways, and still centred enough.
        let (positions, triangles) = sphere(DVec3::new(0.02, 1.0, 0.0), 0.2);
        assert_eq!(ball_bone(&positions, &triangles, &skeleton, n), Some(1));
        // Back along the bone into the joint by half the radius: that bone.
        let (positions, triangles) = sphere(DVec3::new(0.0, 0.9, 0.0), 0.2);
        assert_eq!(ball_bone(&positions, &triangles, &skeleton, n), Some(0));
        // At the top (a leaf): the bone into it.
        let (positions, triangles) = sphere(2.0 * DVec3::Y, 0.2);
        assert_eq!(ball_bone(&positions, &triangles, &skeleton, n), Some(1));
    }

    #[test]
    fn a_sphere_round_two_joints_turns_with_the_bone_into_the_first() {
        // X Bot's chest ball round Spine1 and Spine2, which its artist binds to Spine below.
        // Joints at 0, 1, 1.4 and 3 up the y axis: bones 0 (0→1), 1 (1→1.4), 2 (1.4→3).
        let (positions, triangles) = sphere(1.2 * DVec3::Y, 0.4);
        let n = 20 * positions.len();
        assert_eq!(
            ball_bone(&positions, &triangles, &chain_at(&[0.0, 1.0, 1.4, 3.0]), n),
            Some(0),
            "round the joints at 1 and 1.4: the bone into the one at 1"
        );
        // Two joints at one place turn as one: the bone from them.
        let (positions, triangles) = sphere(DVec3::Y, 0.4);
        assert_eq!(
            ball_bone(&positions, &triangles, &chain_at(&[0.0, 1.0, 1.0, 3.0]), n),
            Some(1),
            "round two joints at 1: the bone from the first"
        );
    }

    #[test]
    fn no_joint_inside_a_large_share_of_the_mesh_or_a_box_is_no_ball() {
        let skeleton = chain();
        let (positions, triangles) = sphere(DVec3::new(0.5, 1.0, 0.0), 0.2);
        let n = positions.len();
        assert_eq!(
            ball_bone(&positions, &triangles, &skeleton, n),
            None,
            "no joint inside"
        );
        let (positions, triangles) = sphere(DVec3::Y, 0.2);
        assert_eq!(
            ball_bone(&positions, &triangles, &skeleton, 5 * n),
            None,
            "a fifth of the mesh: a body that is a ball bends"
        );
        assert_eq!(
            ball_bone(&positions, &triangles, &skeleton, 20 * n),
            Some(1)
        );
        // A box round the joint, each face a grid of 4 × 4 points: its corners lie on a
        // sphere, its faces' middles well inside it.
        let (mut positions, mut triangles) = (Vec::new(), Vec::new());
        for axis in 0..3 {
            for side in [-1.0, 1.0] {
                let first = positions.len() as u32;
                for a in 0..4 {
                    for b in 0..4 {
                        let mut p = [0.0; 3];
                        p[axis] = side;
                        p[(axis + 1) % 3] = -1.0 + 2.0 * f64::from(a) / 3.0;
                        p[(axis + 2) % 3] = -1.0 + 2.0 * f64::from(b) / 3.0;
                        positions.push(DVec3::Y + 0.2 * DVec3::from_array(p));
                    }
                }
                for a in 0..3 {
                    for b in 0..3 {
                        let k = first + 4 * a + b;
                        triangles.push([k, k + 4, k + 5]);
                        triangles.push([k, k + 5, k + 1]);
                    }
                }
            }
        }
        let n = 20 * positions.len();
        assert_eq!(
            ball_bone(&positions, &triangles, &skeleton, n),
            None,
            "a box"
        );
    }

    #[test]
    fn a_held_vertex_takes_weight_1_on_its_bone_and_the_others_keep_their_rows() {
        // 3 vertices, 2 bones, column-major.
        let mut weights = vec![0.3, 0.5, 0.9, 0.7, 0.5, 0.1];
        hold(&mut weights, &[None, Some(1), Some(0)]);
        assert_eq!(weights, vec![0.3, 0.0, 1.0, 0.7, 1.0, 0.0]);
    }
}
