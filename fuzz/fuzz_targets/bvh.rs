//! Fuzz target: the BVH reader on arbitrary bytes (issue 5). Whatever the bytes, the reader
//! must return a skeleton with motion or a typed error, never panic, hang or allocate without
//! bound (`Frames: 4000000000` with one row must not reserve for four billion rows).
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use personviewer::io::bvh::parse_bvh;
use personviewer::model::skeleton::Skeleton;
use personviewer::io::text::text_from_bytes;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.bvh");
    let Ok(text) = text_from_bytes(path, data.to_vec()) else {
        return;
    };
    let Ok(bvh) = parse_bvh(path, &text) else {
        return;
    };
    // What the rest of the program does with a motion the reader accepted.
    assert_eq!(bvh.motion.len(), bvh.frame_count * bvh.channel_count);
    let skeleton = Skeleton::new(&bvh);
    let _ = skeleton.bone_transforms_at(&bvh, None);
    if bvh.frame_count > 0 {
        let _ = skeleton.bone_transforms_at(&bvh, Some(bvh.frame_count - 1));
    }
    let written = personviewer::io::bvh::write_bvh_text(&bvh);
    let again = parse_bvh(path, &written).expect("motionout.bvh must read back");
    // Node lines differ between the two texts; everything else must be the same.
    assert_eq!(again.nodes.len(), bvh.nodes.len(), "same number of nodes");
    for (a, b) in again.nodes.iter().zip(&bvh.nodes) {
        assert_eq!(
            (
                a.kind,
                &a.name,
                a.parent,
                a.offset,
                &a.channels,
                a.first_channel
            ),
            (
                b.kind,
                &b.name,
                b.parent,
                b.offset,
                &b.channels,
                b.first_channel
            ),
            "node must read back"
        );
    }
    assert_eq!(again.frame_count, bvh.frame_count);
    assert_eq!(again.frame_time.to_bits(), bvh.frame_time.to_bits());
    assert_eq!(again.motion, bvh.motion, "motion must read back");
});
