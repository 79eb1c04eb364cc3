//! Fuzz target: the FBX reader (spec §15) on arbitrary bytes. ufbx is fuzzed upstream; this
//! target checks what our side makes of whatever ufbx accepts: a consistent character or a
//! typed error, never a panic or an index past the data.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use personviewer::io::fbx::parse_fbx;

fuzz_target!(|data: &[u8]| {
    let Ok((mesh, character)) = parse_fbx(Path::new("/nonexistent/fuzz.fbx"), data) else {
        return;
    };
    let v = mesh.positions.len() as u32;
    for c in &mesh.corners {
        assert!(c.v < v);
        assert!(c.vt.is_none_or(|t| (t as usize) < mesh.texcoords.len()));
        assert!(c.vn.is_none_or(|n| (n as usize) < mesh.normals.len()));
    }
    let mut next_vertex = 0;
    for p in &character.primitives {
        assert_eq!(p.vertices.start, next_vertex);
        next_vertex = p.vertices.end;
        assert!(p.material.is_none_or(|m| (m as usize) < character.materials.len()));
    }
    assert_eq!(next_vertex, v);
    for t in &character.textures {
        assert!((t.image as usize) < character.images.len());
    }
    assert!(mesh.positions.iter().all(|p| p.is_finite()));
    if let Some(skeleton) = &character.skeleton {
        for (k, j) in skeleton.joints.iter().enumerate() {
            assert!(j.parent.is_none_or(|p| p < k), "parents come first");
            assert!(j.position.is_finite(), "a joint at a finite place");
        }
    }
    let _ = mesh.triangles();
    let _ = mesh.edges();
});
