//! Fuzz target: the glTF reader (spec §15) on arbitrary bytes, as a `.glb` or a `.gltf`. A
//! glTF is JSON and binary offsets from anyone's exporter: whatever the bytes, the reader must
//! return a character or a typed error, never panic or read past its data; what it returns
//! must be consistent, since the rig, the export and the renderer index with it unchecked.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use personviewer::io::gltf::parse_gltf;

fuzz_target!(|data: &[u8]| {
    // Files it names are looked for beside this path: a folder with none of them.
    let Ok((mesh, character)) = parse_gltf(Path::new("/nonexistent/fuzz.glb"), data) else {
        return;
    };
    let v = mesh.positions.len() as u32;
    for c in &mesh.corners {
        assert!(c.v < v);
        assert!(c.vt.is_none_or(|t| (t as usize) < mesh.texcoords.len()));
        assert!(c.vn.is_none_or(|n| (n as usize) < mesh.normals.len()));
    }
    assert!(mesh.positions.iter().all(|p| p.is_finite()));
    let mut next_vertex = 0;
    let mut next_face = 0;
    for p in &character.primitives {
        assert_eq!(p.vertices.start, next_vertex);
        assert_eq!(p.faces.start, next_face);
        next_vertex = p.vertices.end;
        next_face = p.faces.end;
        assert!(p.material.is_none_or(|m| (m as usize) < character.materials.len()));
        for f in p.faces.start..p.faces.end {
            for c in mesh.face(f as usize) {
                assert!(p.vertices.contains(&c.v), "a face's corners lie in its primitive");
            }
        }
    }
    assert_eq!(next_vertex, v);
    assert_eq!(next_face as usize, mesh.face_count());
    for m in &character.materials {
        for t in [m.base_colour_texture, m.emissive_texture, m.metallic_roughness_texture]
            .into_iter()
            .flatten()
        {
            assert!((t.texture as usize) < character.textures.len());
        }
    }
    for t in &character.textures {
        assert!((t.image as usize) < character.images.len());
        assert!(t.sampler.is_none_or(|s| (s as usize) < character.samplers.len()));
    }
    if let Some(skeleton) = &character.skeleton {
        for (k, j) in skeleton.joints.iter().enumerate() {
            assert!(j.parent.is_none_or(|p| p < k), "parents come first");
            assert!(j.position.is_finite(), "a joint at a finite place");
        }
    }
    let _ = mesh.triangles();
    let _ = mesh.edges();
    let _ = mesh.vertex_normals();
});
