//! Our BVH reader (spec §2, §3): the quirks of real files, bone numbering (on the project's own
//! figure; rundive's B = 37 is in tests/course/readers.rs), forward kinematics.

use std::path::Path;

use glam::DVec3;
use personviewer::io::bvh::{parse_bvh, read_bvh, write_bvh_text};
use personviewer::model::motion::{Channel, NodeKind};
use personviewer::model::skeleton::{world_transforms, Skeleton};

/// Two ROOTs, CRLF, tabs, trailing blanks, a named End Site, position channels on a JOINT,
/// mixed channel orders, lower-case channel names, `.0083333`.
const QUIRKY: &str = "HIERARCHY\r\nROOT Body \t\r\n{\r\n\tOFFSET 1 2 3  \r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n\
\tJOINT Arm\r\n\t{\r\n\t\tOFFSET 2 0 0\r\n\t\tCHANNELS 4 Yrotation xposition Xrotation Zrotation \r\n\
\t\tEnd Site Hand\r\n\t\t{\r\n\t\t\tOFFSET 0 1 0\r\n\t\t}\r\n\t}\r\n}\r\n\
ROOT Prop\r\n{\r\n\tOFFSET 0 0 5\r\n\tCHANNELS 1 Zrotation\r\n\tEnd Site\r\n\t{\r\n\t\tOFFSET 1 0 0\r\n\t}\r\n}\r\n\
MOTION\r\nFrames:\t2\r\nFrame Time: .0083333\r\n\
0 0 0 0 0 0  0 0 0 0  0 \r\n\
10 0 0 90 0 0  0 1 0 0  90\r\n\r\n";

#[test]
fn quirky_file_reads_with_every_node_in_depth_first_order() {
    let bvh = parse_bvh(Path::new("quirky.bvh"), QUIRKY).expect("quirky but valid BVH");
    let names: Vec<&str> = bvh.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, vec!["Body", "Arm", "Hand", "Prop", ""]);
    assert_eq!(bvh.nodes[2].kind, NodeKind::EndSite);
    assert_eq!(bvh.nodes[3].parent, None, "the second ROOT has no parent");
    assert_eq!(bvh.channel_count, 11);
    assert_eq!(bvh.frame_count, 2);
    assert_eq!(bvh.frame_time, 0.0083333);
    assert_eq!(
        bvh.nodes[1].channels,
        vec![
            Channel::Yrotation,
            Channel::Xposition,
            Channel::Xrotation,
            Channel::Zrotation
        ]
    );
    // Several ROOTs: one bone per parent→child link (§2), so B = nodes − roots.
    let skeleton = Skeleton::new(&bvh);
    assert_eq!(skeleton.bones.len(), 3);
    assert_eq!(skeleton.bones[0].head, DVec3::new(1.0, 2.0, 3.0));
    assert_eq!(skeleton.bones[0].tail, DVec3::new(3.0, 2.0, 3.0));
    assert_eq!(skeleton.bones[2].head, DVec3::new(0.0, 0.0, 5.0));
    // Frame 1: Body moved +10 in x and turned 90° about z, Arm slid 1 along its x, Prop
    // turned 90° about z. The Hand End Site: Body · T(2,0,0) · T(1,0,0) · (0,1,0).
    let world = world_transforms(&bvh, Some(bvh.frame(1)));
    let at = |i: usize| world[i].w_axis.truncate();
    let close = |a: DVec3, b: DVec3| (a - b).length() < 1e-12;
    assert!(
        close(at(0), DVec3::new(11.0, 2.0, 3.0)),
        "Body at {}",
        at(0)
    );
    assert!(
        close(at(1), DVec3::new(11.0, 5.0, 3.0)),
        "Arm at {} (rotated offset 3,0,0)",
        at(1)
    );
    assert!(
        close(at(2), DVec3::new(10.0, 5.0, 3.0)),
        "Hand at {}",
        at(2)
    );
    assert!(
        close(at(4), DVec3::new(0.0, 1.0, 5.0)),
        "Prop's end at {}",
        at(4)
    );
}

#[test]
fn rotation_channels_multiply_in_listed_order() {
    // CHANNELS Zrotation Xrotation: R = Rz · Rx. Rz(90)·Rx(90) maps (0,1,0) to (−0,0,1)→
    // Rx(90)(0,1,0) = (0,0,1); Rz(90)(0,0,1) = (0,0,1). And (0,0,1): Rx → (0,−1,0), Rz → (1,0,0).
    let text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 Zrotation Xrotation\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n90 90\n";
    let bvh = parse_bvh(Path::new("order.bvh"), text).expect("valid");
    let world = world_transforms(&bvh, Some(bvh.frame(0)));
    let end = world[1].w_axis.truncate();
    assert!(
        (end - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12,
        "Rz·Rx applied to (0,0,1) gave {end}"
    );
}

/// A node of a BVH text as read here, by the braces: its name, its parent, its rest position.
struct TextNode {
    name: String,
    parent: Option<usize>,
    offset: DVec3,
    rest: DVec3,
}

/// The hierarchy of a BVH text read plainly, line by line (ROOT, JOINT, End Site, OFFSET and
/// the braces), and its frame count: what the numbering of §2 is checked against.
fn read_hierarchy_plainly(text: &str) -> (Vec<TextNode>, usize) {
    let mut nodes: Vec<TextNode> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    let mut frames = None;
    for line in text.lines().map(str::trim) {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["ROOT" | "JOINT", name] | ["End", "Site", name] => nodes.push(TextNode {
                name: name.to_string(),
                parent: open.last().copied(),
                offset: DVec3::ZERO,
                rest: DVec3::ZERO,
            }),
            ["End", "Site"] => nodes.push(TextNode {
                name: String::new(),
                parent: open.last().copied(),
                offset: DVec3::ZERO,
                rest: DVec3::ZERO,
            }),
            ["{"] => open.push(nodes.len() - 1),
            ["}"] => {
                open.pop();
            }
            ["OFFSET", x, y, z] => {
                let node = nodes.len() - 1;
                let offset = DVec3::new(x.parse().unwrap(), y.parse().unwrap(), z.parse().unwrap());
                let base = nodes[node].parent.map_or(DVec3::ZERO, |p| nodes[p].rest);
                nodes[node].offset = offset;
                nodes[node].rest = base + offset;
            }
            ["Frames:", n] => frames = Some(n.parse().expect("a frame count")),
            _ => {}
        }
    }
    (nodes, frames.expect("a Frames: line"))
}

#[test]
fn figure_bones_are_numbered_as_the_spec_says() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");
    let text = std::fs::read_to_string(path).expect("assets/figure.bvh");
    let (nodes, frames) = read_hierarchy_plainly(&text);
    let bvh = read_bvh(Path::new(path)).expect("the figure's motion reads");
    let names: Vec<&str> = bvh.nodes.iter().map(|n| n.name.as_str()).collect();
    let expected: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(
        names, expected,
        "every node, in the depth-first order of the text"
    );
    let ends = text
        .lines()
        .filter(|l| l.trim().starts_with("End Site"))
        .count();
    assert_eq!(
        bvh.nodes
            .iter()
            .filter(|n| n.kind == NodeKind::EndSite)
            .count(),
        ends,
        "one End Site node per End Site of the text"
    );
    assert_eq!(
        bvh.frame_count, frames,
        "the frame count of the Frames: line"
    );
    // One bone per parent→child link, numbered by the child in depth-first order: the nodes
    // of the text after the ROOTs, each from its parent's rest position to its own.
    let links: Vec<(usize, usize)> = (0..nodes.len())
        .filter_map(|c| nodes[c].parent.map(|p| (p, c)))
        .collect();
    let skeleton = Skeleton::new(&bvh);
    assert_eq!(
        skeleton.bones.len(),
        links.len(),
        "B = nodes − ROOTs = {} for the figure (§2)",
        links.len()
    );
    for (b, (bone, &(parent, child))) in skeleton.bones.iter().zip(&links).enumerate() {
        assert_eq!(
            (bone.parent, bone.child),
            (parent, child),
            "bone {} links {} to {}",
            b + 1,
            nodes[parent].name,
            nodes[child].name
        );
        let close = |a: DVec3, b: DVec3| (a - b).length() <= 1e-12;
        assert!(
            close(bone.head, nodes[parent].rest) && close(bone.tail, nodes[child].rest),
            "bone {} runs from {} to {}, found {} to {}",
            b + 1,
            nodes[parent].rest,
            nodes[child].rest,
            bone.head,
            bone.tail
        );
    }
    // The figure has no OFFSET 0 0 0: a zero-length bone is tested in degenerate_meshes.rs
    // (a_zero_length_bone_is_a_point_and_rigs_to_finite_weights).
}

#[test]
fn errors_name_the_file_and_line() {
    let good_head = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\n";
    let cases = [
        (
            format!("{good_head}Frames: 2\nFrame Time: 0.1\n1\n"),
            14,
            "ends after 1",
        ),
        (
            format!("{good_head}Frames: 1\nFrame Time: 0.1\n1 2\n"),
            14,
            "needs 1 values",
        ),
        (
            format!("{good_head}Frames: 1\nFrame Time: 0.1\n1\n2\n"),
            15,
            "more motion rows",
        ),
        (
            format!("{good_head}Frames: 1\nFrame Time: 0.1\ninf\n"),
            14,
            "finite",
        ),
        (format!("{good_head}Frames: x\n"), 12, "frame count"),
        (
            "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 Zrotation Wrotation\n".to_string(),
            5,
            "Wrotation",
        ),
        (
            "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nJOINT\n{\n".to_string(),
            5,
            "name after 'JOINT'",
        ),
        (
            "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nMOTION\n".to_string(),
            5,
            "unbalanced",
        ),
        ("v 1 2 3\n".to_string(), 1, "HIERARCHY"),
        (String::new(), 1, "empty"),
    ];
    for (text, line, words) in cases {
        let err = parse_bvh(Path::new("bad.bvh"), &text)
            .expect_err(&format!("should be refused:\n{text}"));
        let message = err.to_string();
        assert!(
            message.starts_with(&format!("bad.bvh:{line}: ")),
            "expected the message to start with bad.bvh:{line}:, got {message}"
        );
        assert!(
            message.contains(words),
            "expected '{words}' in the message, got {message}"
        );
    }
}

#[test]
fn quirky_file_round_trips() {
    let bvh = parse_bvh(Path::new("quirky.bvh"), QUIRKY).expect("valid");
    let again = parse_bvh(Path::new("written.bvh"), &write_bvh_text(&bvh))
        .expect("our output is valid BVH");
    assert_eq!(again, bvh);
}
