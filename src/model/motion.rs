//! The motion: a skeleton's nodes (ROOT, JOINT, End Site) in the depth-first order of spec §2,
//! their offsets and channels, and the motion rows, as read from a BVH file by
//! [`crate::io::bvh`]. In: nothing but the reader's values; out: what the skeleton
//! ([`super::skeleton`]), the camera and the writers read.

use glam::DVec3;

use crate::error::{Error, Result};

/// A channel of a node: a translation or a rotation (degrees) about one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// The channel named `name` (any case), as BVH files spell them.
    pub fn from_name(name: &str) -> Option<Channel> {
        const ALL: [Channel; 6] = [
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            Channel::Xrotation,
            Channel::Yrotation,
            Channel::Zrotation,
        ];
        ALL.into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name))
    }

    /// The axis (0 = x, 1 = y, 2 = z).
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    Root,
    Joint,
    EndSite,
}

/// A ROOT, JOINT or End Site.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub kind: NodeKind,
    /// The joint's name; for an End Site the name written after `End Site`, often empty.
    pub name: String,
    /// Index of the parent node; `None` for a ROOT.
    pub parent: Option<usize>,
    pub offset: DVec3,
    pub channels: Vec<Channel>,
    /// Index of this node's first channel in a motion row.
    pub first_channel: usize,
    /// The line of the file the node starts on (for messages about it).
    pub line: usize,
}

impl Node {
    /// This node's own channel values in the motion row `row`, in the order of `channels`.
    pub fn values<'a>(&self, row: &'a [f64]) -> &'a [f64] {
        &row[self.first_channel..][..self.channels.len()]
    }
}

/// A skeleton and its motion as read from a BVH file.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Every node in depth-first order of the text (spec §2).
    pub nodes: Vec<Node>,
    /// Number of values in one motion row (sum of all nodes' channels).
    pub channel_count: usize,
    pub frame_time: f64,
    /// `frame_count × channel_count` values, frame after frame.
    pub motion: Vec<f64>,
    pub frame_count: usize,
}

impl Bvh {
    /// The channel values of frame `f` (0-based).
    pub fn frame(&self, f: usize) -> &[f64] {
        &self.motion[f * self.channel_count..(f + 1) * self.channel_count]
    }

    /// An error unless `frame` (0-based) is one of the motion's frames; the one message for
    /// `--frame`, `--frames` and `--pose-out`.
    pub fn check_frame(&self, frame: usize) -> Result<()> {
        if frame < self.frame_count {
            Ok(())
        } else {
            Err(Error::Usage(format!(
                "frame {frame} is beyond the motion, which has frames 0 to {} ({} frames)",
                self.frame_count.saturating_sub(1),
                self.frame_count
            )))
        }
    }

    /// Children of each node, in order.
    pub fn children(&self) -> Vec<Vec<usize>> {
        let mut children = vec![Vec::new(); self.nodes.len()];
        for (i, node) in self.nodes.iter().enumerate() {
            if let Some(p) = node.parent {
                children[p].push(i);
            }
        }
        children
    }
}
