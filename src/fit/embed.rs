//! The fitted rest pose as the motion can drive it (spec §13: in every frame every fitted bone
//! points where its source bone points). All the bones hanging from one joint move together,
//! so the angles between them are the skeleton's and only the joint's turn is free: each
//! joint gets one rotation (its *correction*) from the skeleton's rest directions to the fitted
//! ones, and its children lie along their corrected source directions at lengths of their
//! own. A joint with one child turns by the least rotation on top of its parent's that points
//! the child at its place; a joint with several takes the rotation that points them best
//! (Horn's quaternion solution of the orientation problem, leaning to its parent's turn where
//! the children leave it free); a joint whose only children are End Sites or bones of no length
//! keeps its parent's turn, so End Sites keep the direction of their bone, and so does a joint
//! without rotation channels, which the motion could not turn otherwise.

use glam::{DQuat, DVec3};

use super::chains::SourceSkeleton;
use crate::model::motion::{Bvh, NodeKind};

/// The fitted rest pose.
#[derive(Clone, Debug)]
pub struct Embedding {
    /// Rest position of every node.
    pub positions: Vec<DVec3>,
    /// For every node, the rotation that takes the skeleton's (turned) rest directions of its
    /// children to the fitted ones.
    pub turns: Vec<DQuat>,
}

/// The rest pose nearest `targets` that keeps the bones of `source` (turned to face the mesh)
/// as the motion moves them; the root at its target.
pub fn embed(bvh: &Bvh, source: &SourceSkeleton, targets: &[DVec3]) -> Embedding {
    let n = bvh.nodes.len();
    let mut positions = vec![DVec3::ZERO; n];
    let mut turns = vec![DQuat::IDENTITY; n];
    for j in 0..n {
        if bvh.nodes[j].parent.is_none() {
            positions[j] = targets[j];
        }
        let parent_turn = bvh.nodes[j].parent.map_or(DQuat::IDENTITY, |p| turns[p]);
        let tiny = 1e-12 * source.height.max(1e-300);
        // Children that decide the joint's turn: with a length, and not End Sites.
        let deciding: Vec<(DVec3, DVec3)> = source.children[j]
            .iter()
            .filter(|&&c| bvh.nodes[c].kind != NodeKind::EndSite)
            .filter_map(|&c| {
                let from = source.rest[c] - source.rest[j];
                let to = targets[c] - positions[j];
                (from.length() > tiny && to.length() > tiny).then_some((from, to))
            })
            .collect();
        // A joint without rotation channels cannot turn other than its parent (a root without
        // them not at all).
        let can_turn = bvh.nodes[j].channels.iter().any(|c| c.is_rotation());
        turns[j] = match deciding.as_slice() {
            _ if !can_turn => parent_turn,
            [] => parent_turn,
            [(from, to)] => {
                let carried = parent_turn * from.normalize();
                (DQuat::from_rotation_arc(carried, to.normalize()) * parent_turn).normalize()
            }
            pairs => best_turn(pairs, parent_turn),
        };
        for &c in &source.children[j] {
            let from = source.rest[c] - source.rest[j];
            let length = from.length();
            positions[c] = if length <= tiny {
                positions[j]
            } else {
                let direction = turns[j] * (from / length);
                let to = targets[c] - positions[j];
                let along = to.dot(direction).max(0.05 * to.length());
                positions[j] + direction * along
            };
        }
    }
    Embedding { positions, turns }
}

/// The rotation that takes each `from` direction nearest its `to` (weighted by the length of
/// `to`), leaning a little to `lean` where the directions leave it free.
fn best_turn(pairs: &[(DVec3, DVec3)], lean: DQuat) -> DQuat {
    // S = Σ w a bᵀ over the pairs, and a slight pull of the axes towards `lean`'s.
    let mut s = [[0.0f64; 3]; 3];
    let mut total = 0.0;
    let add = |a: DVec3, b: DVec3, w: f64, s: &mut [[f64; 3]; 3]| {
        for (row, ai) in s.iter_mut().zip(a.to_array()) {
            for (cell, bj) in row.iter_mut().zip(b.to_array()) {
                *cell += w * ai * bj;
            }
        }
    };
    for &(from, to) in pairs {
        let w = to.length();
        total += w;
        add(from.normalize(), to / w, w, &mut s);
    }
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        add(axis, lean * axis, 1e-3 * total, &mut s);
    }
    let n = horn_matrix(&s);
    let q = largest_eigenvector(n);
    DQuat::from_xyzw(q[1], q[2], q[3], q[0]).normalize()
}

/// Horn's 4 × 4 matrix, whose eigenvector of the largest eigenvalue is the best rotation
/// (w, x, y, z) taking the `a`s to the `b`s of `s = Σ w a bᵀ`.
fn horn_matrix(s: &[[f64; 3]; 3]) -> [[f64; 4]; 4] {
    let [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]] = *s;
    [
        [xx + yy + zz, yz - zy, zx - xz, xy - yx],
        [yz - zy, xx - yy - zz, xy + yx, zx + xz],
        [zx - xz, xy + yx, -xx + yy - zz, yz + zy],
        [xy - yx, zx + xz, yz + zy, -xx - yy + zz],
    ]
}

/// The unit eigenvector of the largest eigenvalue of a symmetric 4 × 4 matrix (cyclic Jacobi).
fn largest_eigenvector(mut a: [[f64; 4]; 4]) -> [f64; 4] {
    let mut v = [[0.0; 4]; 4];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..50 {
        let off: f64 = (0..4)
            .flat_map(|i| (0..4).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                // The plane rotation (c, s) that zeroes a[p][q].
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = if theta == 0.0 {
                    1.0
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (row_p, row_q) = (a[p], a[q]);
                for (k, (apk, aqk)) in row_p.into_iter().zip(row_q).enumerate() {
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let best = (0..4)
        .max_by(|&i, &j| a[i][i].total_cmp(&a[j][j]))
        .expect("four eigenvalues");
    [v[0][best], v[1][best], v[2][best], v[3][best]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_turn_of_exact_pairs_is_the_turn_that_made_them() {
        let turn = DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.4, 1.9);
        let froms = [
            DVec3::X,
            DVec3::new(0.2, 1.0, -0.3),
            DVec3::new(-1.0, -0.5, 0.4),
        ];
        let pairs: Vec<(DVec3, DVec3)> = froms.iter().map(|&a| (a, 2.0 * (turn * a))).collect();
        let found = best_turn(&pairs, DQuat::IDENTITY);
        for &a in &froms {
            let (want, got) = ((turn * a).normalize(), (found * a).normalize());
            assert!(
                want.distance(got) < 5e-3,
                "{a}: expected {want}, found {got}"
            );
        }
    }

    #[test]
    fn two_opposite_children_leave_the_turn_about_them_to_the_parent() {
        let lean = DQuat::from_rotation_x(0.5);
        let pairs = [(DVec3::X, DVec3::X), (DVec3::NEG_X, DVec3::NEG_X)];
        let found = best_turn(&pairs, lean);
        assert!(
            found.angle_between(lean) < 1e-6,
            "expected the parent's turn {lean}, found {found}"
        );
    }
}
