//! The person found in the skeleton and in the mesh (spec §13): the roles of
//! [`matching`](super::matching) turned into chains — each leg from the pelvis to the ankle,
//! each arm from the chest to the wrist, the neck from the chest to the head — with the facing
//! of each and the left and right of each pair. Errors say what was missing.

use glam::DVec3;

use super::body::{foot_turn, MeshLimb};
use super::chains::{arm_chain, leg_chain, ArmChain, LegChain, SourceSkeleton};
use super::matching::{
    facing, horizontal, humanoid_roles, left_first, Layout, Roles, WORST_PERSON,
};
use super::names::{side_of_chain, Side};
use crate::model::motion::Bvh;

/// The person in the skeleton. Pairs are `[left, right]`.
#[derive(Clone, Debug)]
pub struct SkeletonPerson {
    pub legs: [LegChain; 2],
    pub arms: [ArmChain; 2],
    /// Where the legs meet and where the arms meet.
    pub pelvis: usize,
    pub chest: usize,
    /// The chain from the chest (first) to the first node of the head's extremity (last).
    pub neck: Vec<usize>,
    /// The head's extremity: its first node and every node below it.
    pub head: Vec<usize>,
    /// Which way the skeleton faces (horizontal, unit).
    pub forward: DVec3,
}

/// The person in the mesh: indices into its limbs, pairs `[left, right]`.
#[derive(Clone, Debug)]
pub struct MeshPerson {
    pub legs: [usize; 2],
    pub arms: [usize; 2],
    pub head: usize,
    pub forward: DVec3,
}

/// Extremities taken into the matching, the farthest reaching first.
const MOST_CANDIDATES: usize = 12;

/// The person in `skeleton` (whose node names are `bvh`'s), or why there is none.
pub fn skeleton_person(skeleton: &SourceSkeleton, bvh: &Bvh) -> Result<SkeletonPerson, String> {
    let count = skeleton.extremities.len();
    if count < 5 {
        return Err(format!(
            "the skeleton has {count} extremit{} (ends of limbs or a head), where a person has two legs, two arms and a head",
            if count == 1 { "y" } else { "ies" }
        ));
    }
    let anchors: Vec<usize> = skeleton.extremities.iter().map(|e| e.anchor).collect();
    let layout = Layout {
        points: anchors.iter().map(|&a| skeleton.rest[a]).collect(),
        reach: anchors
            .iter()
            .map(|&a| skeleton.reach_from_root(a))
            .collect(),
        low: skeleton
            .rest
            .iter()
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min),
        high: skeleton
            .rest
            .iter()
            .map(|p| p.y)
            .fold(f64::NEG_INFINITY, f64::max),
    };
    let roles = best_roles(&layout, "skeleton")?;
    let legs_at = roles.legs.map(|l| anchors[l]);
    let arms_at = roles.arms.map(|a| anchors[a]);
    let pelvis = common(skeleton, legs_at, "legs")?;
    let chest = common(skeleton, arms_at, "arms")?;
    let lowest = |e: usize| {
        *skeleton.extremities[e]
            .nodes
            .iter()
            .min_by(|&&a, &&b| skeleton.rest[a].y.total_cmp(&skeleton.rest[b].y))
            .expect("an extremity has nodes")
    };
    let legs = roles.legs.map(|l| {
        let path = skeleton
            .path_down(pelvis, lowest(l))
            .expect("below the pelvis");
        leg_chain(skeleton, &path)
    });
    let arms = arms_at.map(|w| arm_chain(skeleton, skeleton.path_down(chest, w).expect("below")));
    let head = anchors[roles.head];
    let neck = skeleton.path_down(chest, head).ok_or_else(|| {
        "the skeleton's head does not hang from the joint where its arms meet".to_string()
    })?;
    let forward = skeleton_forward(skeleton, bvh, &legs, &arms, roles)?;
    let legs = order(legs, forward, |l: &LegChain| skeleton.rest[l.ankle]);
    let arms = order(arms, forward, |a: &ArmChain| skeleton.rest[a.wrist]);
    Ok(SkeletonPerson {
        legs,
        arms,
        pelvis,
        chest,
        neck,
        head: skeleton.extremities[roles.head].nodes.clone(),
        forward,
    })
}

/// The best roles of `layout`, or why it looks like no person.
fn best_roles(layout: &Layout, what: &str) -> Result<Roles, String> {
    match humanoid_roles(layout) {
        Some((roles, score)) if score <= WORST_PERSON => Ok(roles),
        _ => Err(format!(
            "the {what} does not have the shape of a person standing upright with the limbs apart (two legs, two arms and a head)"
        )),
    }
}

/// The node where both of a pair of limbs hang from, which must be above both.
fn common(skeleton: &SourceSkeleton, pair: [usize; 2], what: &str) -> Result<usize, String> {
    skeleton
        .common_ancestor(pair[0], pair[1])
        .filter(|&c| c != pair[0] && c != pair[1])
        .ok_or_else(|| format!("the skeleton's two {what} do not hang from one joint"))
}

/// A pair as `[left, right]` for a body facing `forward`.
fn order<T>(pair: [T; 2], forward: DVec3, at: impl Fn(&T) -> DVec3) -> [T; 2] {
    let left = left_first([at(&pair[0]), at(&pair[1])], forward);
    let [a, b] = pair;
    if left {
        [a, b]
    } else {
        [b, a]
    }
}

/// Which way the skeleton faces: from the names of its pairs if they say left and right, else
/// from its toes (the foot below the ankle points forward), else from its head's extremity (a
/// nose), else +Z.
fn skeleton_forward(
    skeleton: &SourceSkeleton,
    bvh: &Bvh,
    legs: &[LegChain; 2],
    arms: &[ArmChain; 2],
    roles: Roles,
) -> Result<DVec3, String> {
    let rest = |n: usize| skeleton.rest[n];
    // Each pair's line from its second member to its first, both lines the same way round.
    let legs_across = horizontal(rest(legs[0].hip) - rest(legs[1].hip));
    let arms_across = horizontal(rest(arms[0].shoulder) - rest(arms[1].shoulder));
    let arms_flip = if arms_across.dot(legs_across) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let across = legs_across + arms_flip * arms_across;
    let side = |chain: &[usize]| side_of_chain(chain.iter().map(|&n| bvh.nodes[n].name.as_str()));
    for (first, second, line) in [
        (side(&legs[0].chain), side(&legs[1].chain), legs_across),
        (side(&arms[0].chain), side(&arms[1].chain), arms_across),
    ] {
        if let (Some(a), Some(b)) = (first, second) {
            if a != b {
                // forward = left × up: a body facing +Z has its left at +X.
                let left = if a == Side::Left { line } else { -line };
                if let Some(f) = facing(line, left.cross(DVec3::Y)) {
                    return Ok(f);
                }
            }
        }
    }
    let mut toes = DVec3::ZERO;
    for (leg, &e) in legs.iter().zip(&roles.legs) {
        for &n in &skeleton.extremities[e].nodes {
            toes += horizontal(rest(n) - rest(leg.ankle));
        }
    }
    let head = &skeleton.extremities[roles.head];
    let nose: DVec3 = head
        .nodes
        .iter()
        .map(|&n| horizontal(rest(n) - rest(head.anchor)))
        .sum();
    Ok(facing(across, toes)
        .or_else(|| facing(across, nose))
        .or_else(|| facing(across, DVec3::Z))
        .unwrap_or(DVec3::Z))
}

/// How far apart along the medial tree (as a share of the body's height) the tips of one
/// extremity of the mesh may lie: the toes and the heel of a foot (a sixth of the height apart
/// on person-small), the fingers of a hand, the top of the head and the nose (a quarter). The
/// limbs of two extremities are at least two forearms apart.
pub const MESH_EXTREMITY_REACH: f64 = 0.3;

/// The extremities of the body, as the limbs whose tips lie within [`MESH_EXTREMITY_REACH`] of
/// each other along the medial tree, the one reaching farthest first — as the skeleton's
/// extremities join the leaves close to each other.
pub fn extremities(limbs: &[MeshLimb], height: f64) -> Vec<Vec<usize>> {
    let reach = MESH_EXTREMITY_REACH * height;
    let mut group: Vec<usize> = (0..limbs.len()).collect();
    fn find(group: &mut [usize], mut a: usize) -> usize {
        while group[a] != a {
            group[a] = group[group[a]];
            a = group[a];
        }
        a
    }
    for a in 0..limbs.len() {
        for b in a + 1..limbs.len() {
            if along_tree(&limbs[a], &limbs[b]) <= reach {
                let (ra, rb) = (find(&mut group, a), find(&mut group, b));
                group[ra] = rb;
            }
        }
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); limbs.len()];
    for l in 0..limbs.len() {
        let g = find(&mut group, l);
        members[g].push(l);
    }
    members.retain(|m| !m.is_empty());
    for m in &mut members {
        m.sort_by(|&a, &b| limbs[b].length().total_cmp(&limbs[a].length()));
    }
    members
}

/// The distance along the medial tree between the tips of two limbs: each one's length up to
/// where their paths to the root meet (their shared end, give or take the smoothing's reach).
fn along_tree(a: &MeshLimb, b: &MeshLimb) -> f64 {
    let same = |p: DVec3, q: DVec3| p.distance_squared(q) <= 1e-18 * (1.0 + p.length_squared());
    let (mut i, mut j) = (a.points.len(), b.points.len());
    while i > 0 && j > 0 && same(a.points[i - 1], b.points[j - 1]) {
        i -= 1;
        j -= 1;
    }
    let at = |limb: &MeshLimb, k: usize| limb.arc[k.min(limb.arc.len() - 1)];
    at(a, i) + at(b, j)
}

/// The person in the mesh's `limbs` (paths from each extremity of its medial tree), whose
/// interior reaches from `low` to `high`, or why there is none.
pub fn mesh_person(
    limbs: &[MeshLimb],
    low: f64,
    high: f64,
    cell: f64,
) -> Result<MeshPerson, String> {
    let groups = extremities(limbs, high - low);
    let mut candidates: Vec<usize> = groups.iter().map(|g| g[0]).collect();
    candidates.sort_by(|&a, &b| limbs[b].length().total_cmp(&limbs[a].length()));
    candidates.truncate(MOST_CANDIDATES);
    if candidates.len() < 5 {
        return Err(format!(
            "the mesh has {} extremit{} (ends of limbs or a head), where a person has two legs, two arms and a head",
            candidates.len(),
            if candidates.len() == 1 { "y" } else { "ies" }
        ));
    }
    let layout = Layout {
        points: candidates.iter().map(|&c| limbs[c].tip()).collect(),
        reach: candidates.iter().map(|&c| limbs[c].length()).collect(),
        low,
        high,
    };
    let roles = best_roles(&layout, "mesh")?;
    let pick = |k: usize| candidates[k];
    let (legs, arms) = (roles.legs.map(pick), roles.arms.map(pick));
    // The head's path is the one to its top (not to the nose or the chin).
    let head = groups
        .iter()
        .find(|g| g[0] == pick(roles.head))
        .and_then(|g| {
            g.iter()
                .copied()
                .max_by(|&a, &b| limbs[a].tip().y.total_cmp(&limbs[b].tip().y))
        })
        .unwrap_or(pick(roles.head));
    let legs_across = horizontal(limbs[legs[0]].tip() - limbs[legs[1]].tip());
    let arms_across = horizontal(limbs[arms[0]].tip() - limbs[arms[1]].tip());
    let across = arms_across + legs_across * arms_across.dot(legs_across).signum();
    let mut toes = DVec3::ZERO;
    for &leg in &legs {
        let limb = &limbs[leg];
        if let Some(ankle) = foot_turn(limb, cell, DVec3::Y) {
            toes += horizontal(limb.tip() - limb.at(ankle));
        }
    }
    let forward = facing(across, toes)
        .or_else(|| facing(across, DVec3::Z))
        .or_else(|| facing(across, DVec3::X))
        .unwrap_or(DVec3::Z);
    let tips = |pair: [usize; 2]| order(pair, forward, |&l| limbs[l].tip());
    Ok(MeshPerson {
        legs: tips(legs),
        arms: tips(arms),
        head,
        forward,
    })
}
