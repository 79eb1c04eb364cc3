//! The motion's skeleton reduced to what the fitting matches (spec §13: the skeleton's chains
//! and extremities, its symmetry): the rest positions, the extremities (each leaf of the tree
//! joined with the leaves that branch off close to it: the fingers of a hand, the toes of a
//! foot, the eyes and the top of a head), and, once the extremities have their roles, the
//! chains between them: each leg from the pelvis to the ankle, each arm from the chest to the
//! wrist, the spine from the pelvis to the chest and the neck from the chest to the head.
//! Names are not read here; [`names`](super::names) only hints which side is left.

use glam::DVec3;

use crate::model::motion::Bvh;

/// An extremity: the highest node whose whole subtree lies within [`EXTREMITY_REACH`] of it.
#[derive(Clone, Debug)]
pub struct Extremity {
    /// The node where the extremity starts (a wrist, an ankle or a toe, a head or a neck).
    pub anchor: usize,
    /// The anchor and every node below it.
    pub nodes: Vec<usize>,
}

/// How far (as a share of the skeleton's height) the nodes of one extremity may reach from its
/// anchor: more than a hand with its fingers or a foot with its toes, less than a forearm.
pub const EXTREMITY_REACH: f64 = 0.15;

/// The skeleton as the fitting sees it.
#[derive(Clone, Debug)]
pub struct SourceSkeleton {
    /// Rest position of every node.
    pub rest: Vec<DVec3>,
    pub parent: Vec<Option<usize>>,
    pub children: Vec<Vec<usize>>,
    /// Vertical extent of the rest pose.
    pub height: f64,
    pub extremities: Vec<Extremity>,
}

impl SourceSkeleton {
    pub fn new(bvh: &Bvh) -> SourceSkeleton {
        SourceSkeleton::with_height(bvh, 0.0)
    }

    /// [`SourceSkeleton::new`] for a character's own skeleton, measured against the height of
    /// its mesh where that is more: a head's mesh reaches above its joints, and a hand's
    /// fingers are an extremity by the body's measure. (RobotExpressive's joints span 70 % of
    /// its height, the top of its large head having no joint: by the joints' height each of its
    /// long fingers was an extremity of its own, and its arms ended at a finger.)
    pub fn with_height(bvh: &Bvh, height: f64) -> SourceSkeleton {
        let mut rest = vec![DVec3::ZERO; bvh.nodes.len()];
        for (i, node) in bvh.nodes.iter().enumerate() {
            rest[i] = node.offset + node.parent.map_or(DVec3::ZERO, |p| rest[p]);
        }
        let (low, high) = rest
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.y), h.max(p.y))
            });
        let height = (high - low).max(0.0).max(height);
        let parent = bvh.nodes.iter().map(|n| n.parent).collect();
        let children = bvh.children();
        let mut skeleton = SourceSkeleton {
            rest,
            parent,
            children,
            height,
            extremities: Vec::new(),
        };
        skeleton.extremities = skeleton.find_extremities();
        skeleton
    }

    /// The subtree of `node` (itself first, then depth first).
    pub fn subtree(&self, node: usize) -> Vec<usize> {
        let mut nodes = vec![node];
        let mut k = 0;
        while k < nodes.len() {
            nodes.extend(self.children[nodes[k]].iter().copied());
            k += 1;
        }
        nodes
    }

    /// How far the farthest node of `node`'s subtree lies from it.
    fn reach(&self, node: usize) -> f64 {
        self.subtree(node)
            .iter()
            .map(|&n| self.rest[n].distance(self.rest[node]))
            .fold(0.0, f64::max)
    }

    /// Every extremity: from each leaf, the highest ancestor whose subtree stays within
    /// reach; leaves that share it are one extremity.
    fn find_extremities(&self) -> Vec<Extremity> {
        let limit = EXTREMITY_REACH * self.height;
        let mut anchors: Vec<usize> = Vec::new();
        for leaf in (0..self.rest.len()).filter(|&n| self.children[n].is_empty()) {
            let mut anchor = leaf;
            while let Some(p) = self.parent[anchor] {
                if self.parent[p].is_none() || self.reach(p) > limit {
                    break;
                }
                anchor = p;
            }
            if !anchors.contains(&anchor) {
                anchors.push(anchor);
            }
        }
        anchors
            .into_iter()
            .map(|anchor| Extremity {
                anchor,
                nodes: self.subtree(anchor),
            })
            .collect()
    }

    /// The nodes from `ancestor` down to `node`, both included; `None` unless `ancestor` is
    /// above `node` (or is it).
    pub fn path_down(&self, ancestor: usize, node: usize) -> Option<Vec<usize>> {
        let mut path = vec![node];
        let mut n = node;
        while n != ancestor {
            n = self.parent[n]?;
            path.push(n);
        }
        path.reverse();
        Some(path)
    }

    /// The lowest common ancestor of `a` and `b`, if they are in one tree.
    pub fn common_ancestor(&self, a: usize, b: usize) -> Option<usize> {
        let mut above_a = vec![a];
        let mut n = a;
        while let Some(p) = self.parent[n] {
            above_a.push(p);
            n = p;
        }
        let mut n = b;
        loop {
            if above_a.contains(&n) {
                return Some(n);
            }
            n = self.parent[n]?;
        }
    }

    /// Length of the bones from the root down to `node`.
    pub fn reach_from_root(&self, node: usize) -> f64 {
        let mut length = 0.0;
        let mut n = node;
        while let Some(p) = self.parent[n] {
            length += self.rest[n].distance(self.rest[p]);
            n = p;
        }
        length
    }

    /// Length of the bones along `path`.
    pub fn length(&self, path: &[usize]) -> f64 {
        path_length(path, &self.rest)
    }
}

/// The length of the chain of nodes `path` with the nodes at `positions`.
pub fn path_length(path: &[usize], positions: &[DVec3]) -> f64 {
    path.windows(2)
        .map(|w| positions[w[0]].distance(positions[w[1]]))
        .sum()
}

/// A leg: from the pelvis (the node where both legs meet) down to the ankle, and the foot below.
#[derive(Clone, Debug)]
pub struct LegChain {
    /// Pelvis first, ankle last.
    pub chain: Vec<usize>,
    /// Where the leg proper starts: the first node of the downward run that ends at the ankle.
    pub hip: usize,
    pub ankle: usize,
}

/// The ankle of a leg whose path from the pelvis to its lowest extremity node is `path`: the end
/// of the run of bones that point down (zero-length bones continue a run) after which the chain
/// turns to the toes.
pub fn leg_chain(skeleton: &SourceSkeleton, path: &[usize]) -> LegChain {
    let down = |k: usize| {
        let bone = skeleton.rest[path[k]] - skeleton.rest[path[k - 1]];
        let length = bone.length();
        if length <= 1e-9 * skeleton.height.max(1e-300) {
            None
        } else {
            Some(-bone.y / length > std::f64::consts::FRAC_1_SQRT_2)
        }
    };
    let mut run_start = None;
    let mut ankle = *path.last().expect("a leg has nodes");
    for k in 1..path.len() {
        match (down(k), run_start) {
            (Some(true), None) => run_start = Some(k - 1),
            (Some(false), Some(_)) => {
                ankle = path[k - 1];
                break;
            }
            _ => {}
        }
    }
    let hip = path[run_start.unwrap_or(0)];
    let end = path.iter().position(|&n| n == ankle).expect("on the path");
    LegChain {
        chain: path[..=end].to_vec(),
        hip,
        ankle,
    }
}

/// An arm: from the chest (the node where both arms meet) to the wrist.
#[derive(Clone, Debug)]
pub struct ArmChain {
    /// Chest first, wrist last.
    pub chain: Vec<usize>,
    /// The start of the upper arm: the start of the second-last bone of the chain that has a
    /// length.
    pub shoulder: usize,
    pub wrist: usize,
}

pub fn arm_chain(skeleton: &SourceSkeleton, chain: Vec<usize>) -> ArmChain {
    let wrist = *chain.last().expect("an arm has nodes");
    let tiny = 1e-9 * skeleton.height.max(1e-300);
    let mut long_bones = 0;
    let mut shoulder = chain[0];
    for k in (1..chain.len()).rev() {
        if skeleton.rest[chain[k]].distance(skeleton.rest[chain[k - 1]]) > tiny {
            long_bones += 1;
            if long_bones == 2 {
                shoulder = chain[k - 1];
                break;
            }
        }
    }
    ArmChain {
        chain,
        shoulder,
        wrist,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::figure;

    pub(crate) fn node(bvh: &Bvh, name: &str) -> usize {
        bvh.nodes
            .iter()
            .position(|n| n.name == name)
            .unwrap_or_else(|| panic!("no node {name}"))
    }

    #[test]
    fn the_figure_has_five_extremities_at_its_wrists_ankles_and_head() {
        let (_, bvh) = figure::generate();
        let skeleton = SourceSkeleton::new(&bvh);
        let mut anchors: Vec<&str> = skeleton
            .extremities
            .iter()
            .map(|e| bvh.nodes[e.anchor].name.as_str())
            .collect();
        anchors.sort();
        assert_eq!(
            anchors,
            ["Head", "LeftFoot", "LeftHand", "RightFoot", "RightHand"],
            "the extremities' first nodes"
        );
        let foot = skeleton
            .extremities
            .iter()
            .find(|e| e.anchor == node(&bvh, "LeftFoot"))
            .expect("the left foot");
        assert_eq!(foot.nodes.len(), 3, "ankle, toe and the toe's End Site");
    }

    #[test]
    fn long_fingers_are_one_hand_by_the_height_of_the_mesh_they_belong_to() {
        // A root, an upper arm and a forearm, and a hand of two fingers 0.2 long from the
        // wrist: by the joints' own height (0.8) each finger is an extremity of its own; by
        // the mesh's (2.0: a large head above the joints) the hand is one, at the wrist.
        let text = "HIERARCHY\nROOT Root\n{\n OFFSET 0 1 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n\
            JOINT Arm\n {\n  OFFSET 0.1 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n\
            JOINT Wrist\n  {\n   OFFSET 0 -0.6 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n\
            JOINT FingerA\n   {\n    OFFSET 0.05 -0.1 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n\
            End Site\n    {\n     OFFSET 0 -0.1 0\n    }\n   }\n\
            JOINT FingerB\n   {\n    OFFSET -0.05 -0.1 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n\
            End Site\n    {\n     OFFSET 0 -0.1 0\n    }\n   }\n  }\n }\n}\n\
            MOTION\nFrames: 1\nFrame Time: 1\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";
        let bvh =
            crate::io::bvh::parse_bvh(std::path::Path::new("hand.bvh"), text).expect("parses");
        let anchors = |skeleton: &SourceSkeleton| -> Vec<String> {
            let mut names: Vec<String> = skeleton
                .extremities
                .iter()
                .map(|e| bvh.nodes[e.anchor].name.clone())
                .collect();
            names.sort();
            names
        };
        let own = SourceSkeleton::new(&bvh);
        assert!(
            (own.height - 0.8).abs() < 1e-12,
            "the joints span 0.8: {}",
            own.height
        );
        assert_eq!(
            anchors(&own),
            ["FingerA", "FingerB"],
            "by the joints' height"
        );
        let measured = SourceSkeleton::with_height(&bvh, 2.0);
        assert_eq!(
            anchors(&measured),
            ["Wrist"],
            "by the mesh's height, one hand"
        );
        let lower = SourceSkeleton::with_height(&bvh, 0.5);
        assert_eq!(
            lower.height, own.height,
            "a lower mesh does not shrink the skeleton's measure"
        );
    }

    #[test]
    fn a_leg_runs_down_from_the_hip_to_the_ankle_and_an_arm_ends_at_the_wrist() {
        let (_, bvh) = figure::generate();
        let skeleton = SourceSkeleton::new(&bvh);
        let hips = node(&bvh, "Hips");
        let toe_end = node(&bvh, "LeftToeBase") + 1;
        let path = skeleton.path_down(hips, toe_end).expect("below the hips");
        let leg = leg_chain(&skeleton, &path);
        assert_eq!(leg.hip, node(&bvh, "LeftUpLeg"));
        assert_eq!(leg.ankle, node(&bvh, "LeftFoot"));
        assert_eq!(leg.chain.len(), 4, "hips, hip, knee, ankle");
        let chest = node(&bvh, "Chest");
        let wrist = node(&bvh, "RightHand");
        let arm = arm_chain(
            &skeleton,
            skeleton.path_down(chest, wrist).expect("below the chest"),
        );
        assert_eq!(arm.shoulder, node(&bvh, "RightArm"));
        assert_eq!(
            skeleton.common_ancestor(wrist, node(&bvh, "LeftHand")),
            Some(chest)
        );
        assert_eq!(skeleton.path_down(wrist, chest), None, "not above");
    }
}
