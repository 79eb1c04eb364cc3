//! Fuzz target: the OBJ reader on arbitrary bytes (issue 5). Whatever the bytes, the reader
//! must return a mesh or a typed error, never panic, hang or allocate without bound; a mesh it
//! returns must be consistent (every face index names an entry), since the rig and the
//! writers index with them unchecked.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use personviewer::io::obj::parse_obj;
use personviewer::io::text::text_from_bytes;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.obj");
    let Ok(text) = text_from_bytes(path, data.to_vec()) else {
        return;
    };
    let Ok(mesh) = parse_obj(path, &text) else {
        return;
    };
    // What the rest of the program does with a mesh the reader accepted.
    for c in &mesh.corners {
        assert!((c.v as usize) < mesh.positions.len());
        assert!(c.vt.is_none_or(|t| (t as usize) < mesh.texcoords.len()));
        assert!(c.vn.is_none_or(|n| (n as usize) < mesh.normals.len()));
    }
    let _ = mesh.triangles();
    let _ = mesh.edges();
    let _ = mesh.vertex_normals();
    let written = personviewer::io::obj::write_obj_text(&mesh);
    let again = parse_obj(path, &written).expect("meshout.obj must read back");
    assert_eq!(
        again.positions, mesh.positions,
        "positions must read back bit for bit"
    );
    assert_eq!(again.corners, mesh.corners, "faces must read back");
});
