//! The discrete matching (spec §13): which extremity is which. The same question is asked of
//! the skeleton (its extremities' first nodes) and of the mesh (the ends of its medial tree):
//! which two are the feet, which two the hands and which one the head. Every assignment is
//! scored on the layout of a person standing upright with the limbs apart — the feet at the
//! bottom, the head at the top, each pair as long as each other (the length ratio of its two
//! paths to the body's middle) and placed either side of the body, the hands well apart, the
//! limbs reaching far — and the best one is kept. Then the facing of each, the one turn about
//! the vertical between them, and the left and the right of each pair.

use glam::{DQuat, DVec3};

/// Points to choose from, each with the length of its path to the body's middle.
#[derive(Clone, Debug)]
pub struct Layout {
    pub points: Vec<DVec3>,
    pub reach: Vec<f64>,
    /// Vertical extent of the body.
    pub low: f64,
    pub high: f64,
}

/// Indices into a [`Layout`]: the two feet, the two hands and the head (each pair in no order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Roles {
    pub legs: [usize; 2],
    pub arms: [usize; 2],
    pub head: usize,
}

/// Above this score no assignment looks like a person.
pub const WORST_PERSON: f64 = 4.0;

/// The best assignment of roles to the points of `layout`, with its score (lower is better);
/// `None` with fewer than five points.
pub fn humanoid_roles(layout: &Layout) -> Option<(Roles, f64)> {
    let n = layout.points.len();
    let mut best: Option<(Roles, f64)> = None;
    for l0 in 0..n {
        for l1 in l0 + 1..n {
            for a0 in (0..n).filter(|&a| a != l0 && a != l1) {
                for a1 in (a0 + 1..n).filter(|&a| a != l0 && a != l1) {
                    for head in (0..n).filter(|&h| ![l0, l1, a0, a1].contains(&h)) {
                        let roles = Roles {
                            legs: [l0, l1],
                            arms: [a0, a1],
                            head,
                        };
                        let score = score(layout, roles);
                        if best.is_none_or(|(_, s)| score < s) {
                            best = Some((roles, score));
                        }
                    }
                }
            }
        }
    }
    best
}

/// The score of one assignment: a sum of squared shares of the body's height.
fn score(layout: &Layout, roles: Roles) -> f64 {
    let height = (layout.high - layout.low).max(1e-300);
    let p = |i: usize| layout.points[i];
    let r = |i: usize| layout.reach[i] / height;
    let flat = |v: DVec3| DVec3::new(v.x, 0.0, v.z);
    let [l0, l1] = roles.legs;
    let [a0, a1] = roles.arms;
    let mut score = 0.0;
    // Feet at the bottom, head at the top.
    for leg in roles.legs {
        score += 20.0 * ((p(leg).y - layout.low) / height).powi(2);
    }
    score += 10.0 * ((layout.high - p(roles.head).y) / height).powi(2);
    // Each pair as long as each other.
    for [a, b] in [roles.legs, roles.arms] {
        score += 20.0 * ((r(a) - r(b)) / (r(a) + r(b)).max(1e-300)).powi(2);
    }
    // The hands and the head over the feet's middle, the hands well apart and above the feet.
    let middle = flat(p(l0) + p(l1)) / 2.0;
    score += 20.0 * (flat(p(a0) + p(a1)) / 2.0 - middle).length_squared() / height.powi(2);
    score += 10.0 * (flat(p(roles.head)) - middle).length_squared() / height.powi(2);
    let spread = p(a0).distance(p(a1)) / height;
    score += 20.0 * (0.3 - spread).max(0.0).powi(2);
    for arm in roles.arms {
        let above = (p(arm).y - p(l0).y.max(p(l1).y)) / height;
        score += 20.0 * (0.15 - above).max(0.0).powi(2);
    }
    // Limbs that reach far: the ends of the feet and hands, not bumps beside them.
    for limb in [l0, l1, a0, a1] {
        score += 20.0 * (0.25 - r(limb)).max(0.0).powi(2) - 0.5 * r(limb);
    }
    score += 20.0 * (0.08 - r(roles.head)).max(0.0).powi(2);
    score
}

/// The horizontal part of `v`.
pub fn horizontal(v: DVec3) -> DVec3 {
    DVec3::new(v.x, 0.0, v.z)
}

/// Which way a body faces, given the side-to-side line through a pair of its limbs
/// (`side_to_side`, either way) and a hint of forward (the toes, a nose, the names): the
/// horizontal direction across the line on the hint's side; `None` when the hint does not say.
pub fn facing(side_to_side: DVec3, forward_hint: DVec3) -> Option<DVec3> {
    let across = horizontal(side_to_side).cross(DVec3::Y).normalize_or_zero();
    let along = forward_hint.dot(across);
    if across == DVec3::ZERO || along.abs() < 1e-9 * forward_hint.length().max(1e-300) {
        return None;
    }
    Some(across * along.signum())
}

/// `forward` moved onto the nearest of ±X, ±Z when it is within [`SNAP_DEGREES`] of it:
/// skeletons and meshes are made facing along an axis, and a foot turned a little out should
/// not turn the whole motion.
pub fn snap_to_axis(forward: DVec3) -> DVec3 {
    let forward = horizontal(forward).normalize_or_zero();
    for axis in [DVec3::X, DVec3::NEG_X, DVec3::Z, DVec3::NEG_Z] {
        if forward.dot(axis) >= SNAP_DEGREES.to_radians().cos() {
            return axis;
        }
    }
    forward
}

pub const SNAP_DEGREES: f64 = 20.0;

/// The turn about +Y that takes the horizontal direction `from` to `to`.
pub fn turn_between(from: DVec3, to: DVec3) -> DQuat {
    let angle = from.z.atan2(from.x) - to.z.atan2(to.x);
    DQuat::from_rotation_y(angle)
}

/// The left one of a pair, for a body facing `forward` (+Y up): its left is `forward × … `
/// such that a body facing +Z has its left at +X.
pub fn left_first(pair: [DVec3; 2], forward: DVec3) -> bool {
    let left = DVec3::Y.cross(forward);
    pair[0].dot(left) >= pair[1].dot(left)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn person() -> Layout {
        // Feet, hands, head and two bumps (a heel, a thumb), T-pose, 10 tall.
        Layout {
            points: vec![
                DVec3::new(-4.5, 6.0, 0.0),
                DVec3::new(0.6, 0.0, 0.5),
                DVec3::new(0.2, 10.0, 0.0),
                DVec3::new(4.5, 6.0, 0.0),
                DVec3::new(-0.6, 0.0, 0.5),
                DVec3::new(-0.6, 0.1, -0.3),
                DVec3::new(4.2, 5.9, 0.4),
            ],
            // A heel's path is about nine tenths as long as the toes' (person-small).
            reach: vec![5.0, 8.0, 3.0, 5.0, 8.0, 7.3, 4.7],
            low: 0.0,
            high: 10.0,
        }
    }

    #[test]
    fn feet_hands_and_head_are_found_among_bumps() {
        let (roles, score) = humanoid_roles(&person()).expect("seven points");
        let mut legs = roles.legs;
        legs.sort();
        let mut arms = roles.arms;
        arms.sort();
        assert_eq!(legs, [1, 4]);
        assert_eq!(arms, [0, 3]);
        assert_eq!(roles.head, 2);
        assert!(score < WORST_PERSON, "a person scores well: {score}");
    }

    #[test]
    fn four_points_are_no_person_and_a_pile_of_points_scores_badly() {
        let mut layout = person();
        layout.points.truncate(4);
        layout.reach.truncate(4);
        assert!(humanoid_roles(&layout).is_none());
        let pile = Layout {
            points: (0..6)
                .map(|k| DVec3::new(k as f64 * 0.1, 5.0, 0.0))
                .collect(),
            reach: vec![1.0; 6],
            low: 0.0,
            high: 10.0,
        };
        let (_, score) = humanoid_roles(&pile).expect("six points");
        assert!(score > WORST_PERSON, "a pile is no person: {score}");
    }

    #[test]
    fn facing_turn_and_left_follow_the_right_hand_rule() {
        assert_eq!(facing(DVec3::X, DVec3::new(0.1, 0.0, 1.0)), Some(DVec3::Z));
        assert_eq!(
            facing(DVec3::X, DVec3::new(0.1, 0.0, -1.0)),
            Some(-DVec3::Z)
        );
        assert_eq!(facing(DVec3::X, DVec3::X), None);
        assert_eq!(snap_to_axis(DVec3::new(0.2, 0.0, -1.0)), DVec3::NEG_Z);
        let diagonal = DVec3::new(1.0, 0.0, 1.0).normalize();
        assert!(
            snap_to_axis(diagonal).distance(diagonal) < 1e-12,
            "not snapped"
        );
        for (from, to) in [
            (DVec3::Z, DVec3::X),
            (DVec3::NEG_Z, DVec3::Z),
            (DVec3::X, diagonal),
        ] {
            let turned = turn_between(from, to) * from;
            assert!(turned.distance(to) < 1e-12, "{from} → {to}: {turned}");
        }
        assert!(left_first([DVec3::X, DVec3::NEG_X], DVec3::Z));
        assert!(!left_first([DVec3::X, DVec3::NEG_X], DVec3::NEG_Z));
    }
}
