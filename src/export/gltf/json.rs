//! The JSON document: the glTF 2.0 objects the export writes, with the schema's field names,
//! serialised by `serde_json`.
//!
//! Plain structs rather than `gltf-json`'s model: the file uses a fixed handful of glTF
//! objects, and structs with the spec's field names say what is written more directly than a
//! general model of every glTF object, with its `Index<T>`/`Checked<T>` wrappers and its
//! proc-macro crate, would.

use std::collections::BTreeMap;

use serde::Serialize;

/// bufferView targets.
pub const ARRAY_BUFFER: u32 = 34962;
pub const ELEMENT_ARRAY_BUFFER: u32 = 34963;
/// primitive modes.
pub const MODE_POINTS: u32 = 0;
pub const MODE_TRIANGLES: u32 = 4;

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Document {
    pub asset: Asset,
    pub scene: usize,
    pub scenes: Vec<SceneJson>,
    pub nodes: Vec<NodeJson>,
    pub meshes: Vec<MeshJson>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub materials: Vec<MaterialJson>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub textures: Vec<TextureJson>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub images: Vec<ImageJson>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub samplers: Vec<SamplerJson>,
    pub skins: Vec<SkinJson>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub animations: Vec<AnimationJson>,
    pub accessors: Vec<Accessor>,
    pub buffer_views: Vec<BufferView>,
    pub buffers: Vec<Buffer>,
}

#[derive(Serialize)]
pub struct Asset {
    pub version: &'static str,
    pub generator: String,
}

#[derive(Serialize)]
pub struct SceneJson {
    pub name: String,
    pub nodes: Vec<usize>,
}

#[derive(Serialize)]
pub struct NodeJson {
    pub name: String,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub children: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub translation: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skin: Option<usize>,
}

#[derive(Serialize)]
pub struct MeshJson {
    pub name: String,
    pub primitives: Vec<Primitive>,
}

#[derive(Serialize)]
pub struct Primitive {
    pub attributes: BTreeMap<String, usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub indices: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<usize>,
    pub mode: u32,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct MaterialJson {
    #[serde(skip_serializing_if = "String::is_empty")]
    pub name: String,
    pub pbr_metallic_roughness: PbrJson,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_texture: Option<ScaledTextureJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion_texture: Option<StrengthTextureJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emissive_texture: Option<TextureInfoJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emissive_factor: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_mode: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_cutoff: Option<f64>,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub double_sided: bool,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct PbrJson {
    pub base_color_factor: [f64; 4],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_color_texture: Option<TextureInfoJson>,
    pub metallic_factor: f64,
    pub roughness_factor: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metallic_roughness_texture: Option<TextureInfoJson>,
}

#[derive(Serialize)]
pub struct TextureInfoJson {
    pub index: usize,
}

#[derive(Serialize)]
pub struct ScaledTextureJson {
    pub index: usize,
    pub scale: f64,
}

#[derive(Serialize)]
pub struct StrengthTextureJson {
    pub index: usize,
    pub strength: f64,
}

#[derive(Serialize)]
pub struct TextureJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampler: Option<usize>,
    pub source: usize,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ImageJson {
    #[serde(skip_serializing_if = "String::is_empty")]
    pub name: String,
    pub buffer_view: usize,
    pub mime_type: String,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SamplerJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mag_filter: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_filter: Option<u32>,
    pub wrap_s: u32,
    pub wrap_t: u32,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SkinJson {
    pub name: String,
    pub inverse_bind_matrices: usize,
    pub skeleton: usize,
    pub joints: Vec<usize>,
}

#[derive(Serialize)]
pub struct AnimationJson {
    pub name: String,
    pub channels: Vec<AnimationChannel>,
    pub samplers: Vec<Sampler>,
}

#[derive(Serialize)]
pub struct AnimationChannel {
    pub sampler: usize,
    pub target: Target,
}

#[derive(Serialize)]
pub struct Target {
    pub node: usize,
    pub path: &'static str,
}

#[derive(Serialize)]
pub struct Sampler {
    pub input: usize,
    pub output: usize,
    pub interpolation: &'static str,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Accessor {
    pub buffer_view: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub byte_offset: Option<usize>,
    pub component_type: u32,
    pub count: usize,
    #[serde(rename = "type")]
    pub kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<Vec<f64>>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct BufferView {
    pub buffer: usize,
    pub byte_offset: usize,
    pub byte_length: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub byte_stride: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<u32>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Buffer {
    pub byte_length: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uri: Option<String>,
}
