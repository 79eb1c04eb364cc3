//! The two containers of one glTF asset: a GLB file (a JSON chunk and a BIN chunk, glTF 2.0
//! §4.4), or `.gltf` JSON that names its buffer by URI.

use super::json::Document;

/// glTF's GLB header magic, `glTF` in ASCII, little-endian.
const GLB_MAGIC: u32 = 0x4654_6C67;
/// GLB chunk types: `JSON` and `BIN\0`.
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// The figure as glTF: the JSON document (its buffer's `uri` still unset) and the buffer.
pub struct GltfAsset {
    pub(super) document: Document,
    pub(super) bin: Vec<u8>,
}

impl GltfAsset {
    /// The binary buffer (already a multiple of 4 bytes long).
    pub fn bin(&self) -> &[u8] {
        &self.bin
    }

    /// The whole GLB file: 12-byte header, the JSON chunk padded with spaces to 4 bytes, the
    /// BIN chunk (glTF 2.0 §4.4).
    pub fn to_glb(&self) -> Vec<u8> {
        let mut json = serde_json::to_vec(&self.document).expect("the document serialises");
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let length = 12 + 8 + json.len() + 8 + self.bin.len();
        let mut glb = Vec::with_capacity(length);
        for word in [GLB_MAGIC, 2, length as u32, json.len() as u32, CHUNK_JSON] {
            glb.extend_from_slice(&word.to_le_bytes());
        }
        glb.extend_from_slice(&json);
        for word in [self.bin.len() as u32, CHUNK_BIN] {
            glb.extend_from_slice(&word.to_le_bytes());
        }
        glb.extend_from_slice(&self.bin);
        glb
    }

    /// The `.gltf` JSON, its buffer at the relative URI `bin_uri` (already escaped).
    pub fn to_gltf_json(&mut self, bin_uri: &str) -> Vec<u8> {
        self.document.buffers[0].uri = Some(bin_uri.to_string());
        let mut json = serde_json::to_vec_pretty(&self.document).expect("the document serialises");
        self.document.buffers[0].uri = None;
        json.push(b'\n');
        json
    }
}
