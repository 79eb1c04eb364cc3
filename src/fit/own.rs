//! Fitting onto a character's own skeleton (spec §13, §15): a glTF skin or FBX deformers give
//! the joints an artist placed. The character's skeleton is read as a person the same way the
//! BVH's is ([`super::person`]: legs, arms, neck and head by their chains and extremities, the
//! names only as hints), and the BVH's joints on the chains that both have are pinned to the
//! artist's: the hips, ankles, shoulders, wrists, pelvis, chest and the head's first joint to
//! their counterparts, and the joints between them (knees, elbows, the spine, the
//! collarbones between the chest and the shoulders, the neck) to the
//! artist's joints between the same two, in order, where the two chains have as many; where
//! they do not, at the same share of the chain's length along the artist's chain. Everything
//! else (feet, hands, fingers, the head's end) is placed from the shape as without a
//! skeleton, moved with the pinned joint it hangs from.

use glam::DVec3;

use super::chains::SourceSkeleton;
use super::person::SkeletonPerson;
use crate::model::character::OwnSkeleton;
use crate::model::motion::{Bvh, Channel, Node, NodeKind};

/// The character's skeleton as a BVH of one frame at rest (the fitting's reading of a
/// skeleton): every joint a JOINT (a ROOT where it has no parent) with rotation channels, its
/// offset from its parent's position; leaves that carry no weight under a joint with no other
/// children are end markers (an exporter's: Mixamo's `HeadTop_End`, and the eye joints of a
/// character without eyes beside it): the farthest is the joint's End Site, so the head is
/// the `Head` joint, not the top of the skull; below each other joint without
/// children an End Site half its bone's length on along the bone (a glTF skin or FBX deformers
/// have no End Sites, and the head's extremity must start at the head, not below it).
pub fn own_bvh(own: &OwnSkeleton) -> Bvh {
    let count = own.joints.len();
    let mut children_of = vec![0usize; count];
    for joint in &own.joints {
        if let Some(p) = joint.parent {
            children_of[p] += 1;
        }
    }
    // The end markers: leaves without weight whose parent has no other kind of child. Of a
    // parent's markers the one farthest from it is its End Site (Mixamo's head ends at
    // HeadTop_End, not at the eye joints beside it); the others are left out.
    let unweighted_leaf: Vec<bool> = (0..count)
        .map(|j| !own.joints[j].weighted && children_of[j] == 0 && own.joints[j].parent.is_some())
        .collect();
    let mut other_children = vec![0usize; count];
    for (j, joint) in own.joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            other_children[p] += usize::from(!unweighted_leaf[j]);
        }
    }
    let marker: Vec<bool> = (0..count)
        .map(|j| unweighted_leaf[j] && own.joints[j].parent.is_some_and(|p| other_children[p] == 0))
        .collect();
    let mut end_at: Vec<Option<usize>> = vec![None; count];
    for (j, joint) in own.joints.iter().enumerate() {
        if marker[j] {
            let p = joint.parent.expect("a marker has a parent");
            let reach = |k: usize| own.joints[k].position.distance(own.joints[p].position);
            if end_at[p].is_none_or(|e| reach(j) > reach(e)) {
                end_at[p] = Some(j);
            }
        }
    }
    let has_child: Vec<bool> = (0..count)
        .map(|j| children_of[j] > 0 && end_at[j].is_none())
        .collect();
    // A target hung from a root where a leaf's bone, carried on, ends (an IK rig's foot: the
    // leg's chain stops at the knee, RobotExpressive's): the leaf's End Site, not a limb.
    let target = ik_targets(own, &children_of, &has_child);
    let end_site: Vec<Option<DVec3>> = target
        .iter()
        .zip(&end_at)
        .map(|(t, e)| t.or(*e).map(|k| own.joints[k].position))
        .collect();
    let mut skipped = marker;
    for &t in target.iter().flatten() {
        skipped[t] = true;
    }
    // Children in the joints' order (parents come first), so a depth-first walk from each
    // root gives the BVH's node order.
    let mut children = vec![Vec::new(); count];
    let mut roots = Vec::new();
    for (j, joint) in own.joints.iter().enumerate() {
        match joint.parent {
            Some(p) => children[p].push(j),
            None => roots.push(j),
        }
    }
    let mut nodes: Vec<Node> = Vec::with_capacity(2 * count);
    let mut first_channel = 0;
    let mut stack: Vec<(usize, Option<usize>)> = roots.iter().rev().map(|&r| (r, None)).collect();
    while let Some((j, parent_node)) = stack.pop() {
        if skipped[j] {
            continue;
        }
        let joint = &own.joints[j];
        let parent_position = joint.parent.map_or(DVec3::ZERO, |p| own.joints[p].position);
        nodes.push(Node {
            kind: if parent_node.is_some() {
                NodeKind::Joint
            } else {
                NodeKind::Root
            },
            name: joint.name.clone(),
            parent: parent_node,
            offset: joint.position - parent_position,
            first_channel,
            channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
            line: 0,
        });
        first_channel += 3;
        let node = nodes.len() - 1;
        if !has_child[j] {
            let bone = joint
                .parent
                .map_or(DVec3::ZERO, |_| joint.position - parent_position);
            nodes.push(Node {
                kind: NodeKind::EndSite,
                name: String::new(),
                parent: Some(node),
                offset: end_site[j].map_or(0.5 * bone, |e| e - joint.position),
                first_channel,
                channels: Vec::new(),
                line: 0,
            });
        }
        for &c in children[j].iter().rev() {
            stack.push((c, Some(node)));
        }
    }
    Bvh {
        nodes,
        channel_count: first_channel,
        frame_time: 1.0,
        motion: vec![0.0; first_channel],
        frame_count: 1,
    }
}

/// For each leaf joint (no child but end markers: `has_child` false), the IK target that ends
/// it: a weighted joint without children hung from a root, that lies on the leaf's bone
/// carried on beyond the leaf (within [`IK_TARGET_ANGLE`] of it, at most twice the bone's
/// length on). RobotExpressive's thighs end at the knees, its feet hang from the root on the
/// floor below them: read so, its legs were the root's two one-joint chains to the feet, its
/// hips on the floor.
fn ik_targets(own: &OwnSkeleton, children_of: &[usize], has_child: &[bool]) -> Vec<Option<usize>> {
    let count = own.joints.len();
    let candidate = |t: usize| {
        let joint = &own.joints[t];
        joint.weighted
            && children_of[t] == 0
            && joint.parent.is_some_and(|p| own.joints[p].parent.is_none())
    };
    (0..count)
        .map(|leaf| {
            let joint = &own.joints[leaf];
            let p = joint.parent?;
            if has_child[leaf] || own.joints[p].parent.is_none() || candidate(leaf) {
                return None;
            }
            let bone = joint.position - own.joints[p].position;
            let length = bone.length();
            if length <= 0.0 {
                return None;
            }
            (0..count)
                .filter(|&t| candidate(t))
                .filter_map(|t| {
                    let to = own.joints[t].position - joint.position;
                    let along = to.dot(bone) / length;
                    let off = (to - along / length * bone).length();
                    (along > 0.0
                        && along <= 2.0 * length
                        && off <= along * IK_TARGET_ANGLE.to_radians().tan())
                    .then_some((off, t))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, t)| t)
        })
        .collect()
}

/// How far from a leaf's bone, carried on, an IK target may lie (degrees, seen from the leaf).
const IK_TARGET_ANGLE: f64 = 20.0;

/// The pinned place of each BVH node (`None`: placed from the shape), given the BVH's person
/// and the character's (both in the mesh's frame: the BVH's turned to face the mesh).
pub fn pins(
    source: &SourceSkeleton,
    person: &SkeletonPerson,
    own: &SourceSkeleton,
    own_person: &SkeletonPerson,
) -> Vec<Option<DVec3>> {
    let mut pins = vec![None; source.rest.len()];
    let pin_chain = |pins: &mut Vec<Option<DVec3>>, ours: &[usize], theirs: &[usize]| {
        for (node, place) in chain_places(source, ours, own, theirs) {
            pins[node] = Some(place);
        }
    };
    for side in 0..2 {
        let (leg, own_leg) = (&person.legs[side], &own_person.legs[side]);
        let (ours, theirs) = (
            leg_line(source, person.pelvis, leg.ankle),
            leg_line(own, own_person.pelvis, own_leg.ankle),
        );
        // Joint for joint from the hip down, as far as the shorter line goes (a skeleton
        // without toes leaves the other's toes to move with its foot).
        let (ours, mut theirs) = (distinct(source, &ours), distinct(own, &theirs));
        // A leg whose chain stops at the knee (an IK rig's, its foot a target hung from the
        // root) ends at its End Site: the ankle, where the target holds the foot.
        if let [_, knee] = theirs[..] {
            if let [end] = own.children[knee][..] {
                if own.children[end].is_empty() {
                    theirs.push(end);
                }
            }
        }
        let n = ours.len().min(theirs.len());
        for (&node, &joint) in ours[..n].iter().zip(&theirs[..n]) {
            pins[node] = Some(own.rest[joint]);
        }
        let (arm, own_arm) = (&person.arms[side], &own_person.arms[side]);
        pin_chain(
            &mut pins,
            &path(source, arm.shoulder, arm.wrist),
            &path(own, own_arm.shoulder, own_arm.wrist),
        );
        // The collarbone: from the chest out to the shoulder, as the artist's chain goes
        // there (left to the shape, it was as far from the artist's as the shape fit puts
        // it, above the neck on CesiumMan).
        pin_chain(
            &mut pins,
            &path(source, person.chest, arm.shoulder),
            &path(own, own_person.chest, own_arm.shoulder),
        );
    }
    pin_chain(
        &mut pins,
        &path(source, person.pelvis, person.chest),
        &path(own, own_person.pelvis, own_person.chest),
    );
    pin_chain(
        &mut pins,
        &to_head(source, &person.neck),
        &to_head(own, &own_person.neck),
    );
    pins
}

/// A chain on down to the last joint with children below it (the neck's to the head joint, a
/// leg's to the toes), each step to the child whose subtree reaches farthest. (Where the
/// head's extremity starts depends on how long its end is, which a glTF skin or FBX deformers
/// do not say.)
fn to_head(skeleton: &SourceSkeleton, neck: &[usize]) -> Vec<usize> {
    let mut chain = neck.to_vec();
    // A head longer than an extremity's 15 % of the height (Kenney's) starts its extremity at
    // the End Site on its top: the chain stops at the joint below it, not on the crown.
    while chain.len() > 1
        && chain
            .last()
            .is_some_and(|&n| skeleton.children[n].is_empty())
    {
        chain.pop();
    }
    let reach = |n: usize| -> f64 {
        let from = skeleton.rest[n];
        skeleton
            .subtree(n)
            .iter()
            .map(|&m| skeleton.rest[m].distance(from))
            .fold(0.0, f64::max)
    };
    while let Some(&last) = chain.last() {
        let next = skeleton.children[last]
            .iter()
            .copied()
            .filter(|&c| !skeleton.children[c].is_empty())
            .max_by(|&a, &b| {
                (reach(a) + skeleton.rest[a].distance(skeleton.rest[last]))
                    .total_cmp(&(reach(b) + skeleton.rest[b].distance(skeleton.rest[last])))
            });
        match next {
            Some(c) => chain.push(c),
            None => break,
        }
    }
    chain
}

/// A leg from its hip joint (the first joint below the pelvis away from it: a hip stub of no
/// length at the pelvis is not the hip) down through the ankle to the last joint with children
/// (the toes, where the skeleton has them). Which joint ends the downward run (the fitting's
/// ankle) depends on how steeply a skeleton's foot points, so two skeletons' legs are paired
/// joint for joint from the hip down instead: hip, knee, ankle, toes.
fn leg_line(skeleton: &SourceSkeleton, pelvis: usize, ankle: usize) -> Vec<usize> {
    let tiny = 1e-6 * skeleton.height.max(1e-300);
    let line = to_head(skeleton, &path(skeleton, pelvis, ankle));
    let at_pelvis = line
        .iter()
        .take_while(|&&n| skeleton.rest[n].distance(skeleton.rest[pelvis]) <= tiny)
        .count();
    let start = at_pelvis.min(line.len() - 1);
    line[start..].to_vec()
}

/// The joints of a chain each at a place of its own (the first of several at one place).
fn distinct(skeleton: &SourceSkeleton, chain: &[usize]) -> Vec<usize> {
    let tiny = 1e-6 * skeleton.height.max(1e-300);
    let mut kept: Vec<usize> = Vec::with_capacity(chain.len());
    for &n in chain {
        let new_place = kept
            .last()
            .is_none_or(|&k| skeleton.rest[k].distance(skeleton.rest[n]) > tiny);
        if new_place {
            kept.push(n);
        }
    }
    kept
}

/// The nodes from `top` down to `bottom` (just the two when the path is not found).
fn path(skeleton: &SourceSkeleton, top: usize, bottom: usize) -> Vec<usize> {
    skeleton
        .path_down(top, bottom)
        .unwrap_or_else(|| vec![top, bottom])
}

/// Where each node of our chain goes on theirs: the ends on the ends; the joints between (those
/// after a bone with a length) in order on theirs when both have as many, else at the same
/// share of the length along their polyline.
fn chain_places(
    source: &SourceSkeleton,
    ours: &[usize],
    own: &SourceSkeleton,
    theirs: &[usize],
) -> Vec<(usize, DVec3)> {
    let points = |skeleton: &SourceSkeleton, chain: &[usize]| -> Vec<DVec3> {
        chain.iter().map(|&n| skeleton.rest[n]).collect()
    };
    let (our_points, their_points) = (points(source, ours), points(own, theirs));
    let inner = |pts: &[DVec3], height: f64| -> Vec<usize> {
        let tiny = 1e-6 * height.max(1e-300);
        (1..pts.len().saturating_sub(1))
            .filter(|&k| pts[k].distance(pts[k - 1]) > tiny)
            .collect()
    };
    let our_inner = inner(&our_points, source.height);
    let their_inner = inner(&their_points, own.height);
    let shares = |pts: &[DVec3]| -> Vec<f64> {
        let mut along = vec![0.0];
        for w in pts.windows(2) {
            along.push(along.last().unwrap() + w[0].distance(w[1]));
        }
        let total = *along.last().unwrap();
        along
            .into_iter()
            .map(|a| if total > 0.0 { a / total } else { 0.0 })
            .collect()
    };
    let (our_share, their_share) = (shares(&our_points), shares(&their_points));
    let at_share = |s: f64| -> DVec3 {
        for k in 1..their_points.len() {
            if s <= their_share[k] || k == their_points.len() - 1 {
                let span = their_share[k] - their_share[k - 1];
                let t = if span > 0.0 {
                    ((s - their_share[k - 1]) / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                return their_points[k - 1].lerp(their_points[k], t);
            }
        }
        their_points[0]
    };
    let mut places = Vec::with_capacity(ours.len());
    let same_count = our_inner.len() == their_inner.len();
    for (k, &node) in ours.iter().enumerate() {
        let place = if k == 0 {
            their_points[0]
        } else if k == ours.len() - 1 {
            *their_points.last().expect("a chain")
        } else if let (true, Some(i)) = (same_count, our_inner.iter().position(|&j| j == k)) {
            their_points[their_inner[i]]
        } else if same_count {
            // A joint after a bone of no length: where the joint before it went.
            places
                .last()
                .map_or(their_points[0], |&(_, p): &(usize, DVec3)| p)
        } else {
            at_share(our_share[k])
        };
        places.push((node, place));
    }
    places
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::character::OwnJoint;

    /// The End Site below node `node` of `bvh`.
    fn end_site(bvh: &Bvh, node: usize) -> &Node {
        let end = bvh
            .nodes
            .iter()
            .find(|n| n.parent == Some(node))
            .expect("the node has a child");
        assert_eq!(end.kind, NodeKind::EndSite, "its child is an End Site");
        end
    }

    fn joint(name: &str, parent: Option<usize>, y: f64, weighted: bool) -> OwnJoint {
        OwnJoint {
            name: name.to_string(),
            parent,
            position: DVec3::new(0.0, y, 0.0),
            weighted,
        }
    }

    #[test]
    fn an_unweighted_only_child_leaf_is_its_parents_end_site_and_other_leaves_get_half_a_bone() {
        // Hips → Neck → Head → HeadTop_End (no weight: Mixamo's end marker), and Hips → Tail
        // (weighted leaf) and Neck → Eye, Neck → Ear (unweighted, but not an only child).
        let own = OwnSkeleton {
            joints: vec![
                joint("Hips", None, 1.0, true),
                joint("Neck", Some(0), 1.5, true),
                joint("Head", Some(1), 1.6, true),
                joint("HeadTop_End", Some(2), 1.8, false),
                joint("Tail", Some(0), 0.8, true),
                joint("Eye", Some(1), 1.65, false),
                joint("Ear", Some(1), 1.62, false),
            ],
        };
        let bvh = own_bvh(&own);
        let named = |name: &str| bvh.nodes.iter().position(|n| n.name == name);
        assert_eq!(named("HeadTop_End"), None, "the marker is not a joint");
        let head_end = end_site(&bvh, named("Head").expect("Head is a joint"));
        assert!(
            (head_end.offset - DVec3::new(0.0, 0.2, 0.0)).length() < 1e-12,
            "the Head's End Site is where HeadTop_End was: {:?}",
            head_end.offset
        );
        let tail_end = end_site(&bvh, named("Tail").expect("a weighted leaf stays a joint"));
        assert!(
            (tail_end.offset - DVec3::new(0.0, -0.1, 0.0)).length() < 1e-12,
            "a weighted leaf's End Site half its bone on: {:?}",
            tail_end.offset
        );
        for name in ["Eye", "Ear"] {
            assert!(
                named(name).is_some(),
                "{name}: an unweighted leaf beside a weighted joint stays a joint"
            );
        }
    }

    #[test]
    fn of_several_unweighted_leaves_the_farthest_is_the_end_site() {
        // Neck → Head, and under Head only unweighted leaves: HeadTop_End (0.2 up) and two eye
        // joints (0.05 forward): Mixamo's Ely, whose eyes have no mesh.
        let mut own = OwnSkeleton {
            joints: vec![
                joint("Neck", None, 1.5, true),
                joint("Head", Some(0), 1.6, true),
                joint("HeadTop_End", Some(1), 1.8, false),
                joint("LeftEye", Some(1), 1.65, false),
                joint("RightEye", Some(1), 1.65, false),
            ],
        };
        own.joints[3].position.z = 0.05;
        own.joints[4].position.z = 0.05;
        let bvh = own_bvh(&own);
        let names: Vec<&str> = bvh.nodes.iter().map(|n| n.name.as_str()).collect();
        assert_eq!(
            names,
            ["Neck", "Head", ""],
            "the eyes and the marker are not joints"
        );
        assert!((bvh.nodes[2].offset - DVec3::new(0.0, 0.2, 0.0)).length() < 1e-12);
    }

    #[test]
    fn a_foot_hung_from_the_root_below_a_knee_is_the_legs_end_not_a_limb() {
        // RobotExpressive's kind of rig: Root on the floor → Body → Thigh → Knee (a leaf: the
        // leg's chain stops there), and Root → Foot on the floor below the knee (an IK target,
        // moving the foot's mesh), Root → Pole in front of the knee (no weight).
        let mut own = OwnSkeleton {
            joints: vec![
                joint("Root", None, 0.0, false),
                joint("Body", Some(0), 1.4, true),
                joint("Thigh", Some(1), 1.3, true),
                joint("Knee", Some(2), 0.8, true),
                joint("Foot", Some(0), 0.05, true),
                joint("Pole", Some(0), 0.8, false),
            ],
        };
        own.joints[2].position.x = 0.2;
        own.joints[3].position.x = 0.22;
        own.joints[4].position.x = 0.25;
        own.joints[5].position.z = 1.0;
        let bvh = own_bvh(&own);
        let named = |name: &str| bvh.nodes.iter().position(|n| n.name == name);
        assert_eq!(named("Foot"), None, "the IK foot is not a joint of its own");
        assert!(
            named("Pole").is_some(),
            "the pole target, off the leg's line, stays"
        );
        let knee_end = end_site(&bvh, named("Knee").expect("the knee stays a joint"));
        assert!(
            (knee_end.offset - DVec3::new(0.03, -0.75, 0.0)).length() < 1e-12,
            "the knee's End Site is at the foot: {:?}",
            knee_end.offset
        );
        // A foot beside the leg's line (30° off it) is a limb of its own.
        own.joints[4].position.x = 0.22 + 0.75 * 30f64.to_radians().tan();
        assert!(
            own_bvh(&own).nodes.iter().any(|n| n.name == "Foot"),
            "a joint off the leg's line stays a joint"
        );
    }
}
