//! Our BVH reader (SPEC §2, §3): the quirks of real files, bone numbering, forward kinematics.

use std::path::Path;

use glam::DVec3;
use personviewer::io::bvh::{parse_bvh, read_bvh, write_bvh_text};
use personviewer::model::motion::{Channel, NodeKind};
use personviewer::model::skeleton::{world_transforms, Skeleton};

fn data(name: &str) -> String {
    format!("{}/../shared/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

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

#[test]
fn rundive_bones_are_numbered_as_the_spec_says() {
    let bvh = read_bvh(Path::new(&data("rundive.bvh"))).expect("rundive reads");
    let joints = bvh
        .nodes
        .iter()
        .filter(|n| n.kind != NodeKind::EndSite)
        .count();
    let ends = bvh.nodes.len() - joints;
    assert_eq!((joints, ends), (31, 7), "31 joints and 7 End Sites");
    assert_eq!(bvh.frame_count, 427);
    let skeleton = Skeleton::new(&bvh);
    assert_eq!(skeleton.bones.len(), 37, "B = 37 for rundive (§2)");
    let first = skeleton.bones[0];
    assert_eq!(
        (
            bvh.nodes[first.parent].name.as_str(),
            bvh.nodes[first.child].name.as_str()
        ),
        ("Hips", "LHipJoint")
    );
    let last = skeleton.bones[36];
    assert_eq!(
        bvh.nodes[last.parent].name, "RThumb",
        "bone 37 starts at RThumb"
    );
    assert_eq!(
        bvh.nodes[last.child].kind,
        NodeKind::EndSite,
        "bone 37 ends at RThumb's End Site"
    );
    let zero_length = skeleton.bones.iter().filter(|b| b.head == b.tail).count();
    assert_eq!(
        zero_length, 10,
        "rundive has 10 zero-length links, each still a bone"
    );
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
