//! What a character file (glTF, FBX: spec §15) carries beyond the mesh: its primitives (each a
//! run of vertices and faces of the [`crate::model::mesh::ObjMesh`], with its material), the
//! materials, textures, samplers and images, and the file's own skeleton. The readers of
//! `crate::io` fill it; the export gives it back, the display draws it. An OBJ has none.

use std::ops::Range;

use glam::DVec3;

/// The format a character was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CharacterFormat {
    Gltf,
    Fbx,
}

/// Everything of a character file that is not positions, normals, UVs and faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Character {
    pub format: CharacterFormat,
    /// Meshes of the file that gave at least one primitive (for the report of §15).
    pub mesh_count: usize,
    /// In vertex order (§15's numbering): their vertex and face ranges follow one another and
    /// cover the mesh.
    pub primitives: Vec<Primitive>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub samplers: Vec<Sampler>,
    pub images: Vec<Image>,
    /// The file's own skeleton (a glTF skin, FBX deformers), at the rest the mesh was read in.
    pub skeleton: Option<OwnSkeleton>,
    /// What the reader left out, one line each, said on stderr (`--quiet` aside).
    pub dropped: Vec<String>,
}

/// One primitive: a run of the mesh's vertices and of its faces (every face's corners lie in
/// its vertices), drawn with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// The mesh (and node) it came from, for the export's names.
    pub name: String,
    pub vertices: Range<u32>,
    pub faces: Range<u32>,
    /// Index into [`Character::materials`]; `None`: glTF's default material.
    pub material: Option<u32>,
}

/// A texture as a material uses it (always through `TEXCOORD_0`: other sets are dropped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`Character::textures`].
    pub texture: u32,
}

/// How a material's alpha is used (glTF's `alphaMode`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    Opaque,
    /// Opaque where alpha ≥ the cutoff, invisible elsewhere.
    Mask(f64),
    Blend,
}

/// A PBR metallic-roughness material, as glTF 2.0 has it.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear RGBA.
    pub base_colour: [f64; 4],
    pub base_colour_texture: Option<TextureRef>,
    pub metallic: f64,
    pub roughness: f64,
    pub metallic_roughness_texture: Option<TextureRef>,
    /// With its scale.
    pub normal_texture: Option<(TextureRef, f64)>,
    /// With its strength.
    pub occlusion_texture: Option<(TextureRef, f64)>,
    pub emissive: [f64; 3],
    pub emissive_texture: Option<TextureRef>,
    pub alpha_mode: AlphaMode,
    pub double_sided: bool,
}

impl Default for Material {
    /// glTF's default material: white, fully metallic and rough, opaque, one-sided.
    fn default() -> Self {
        Material {
            name: String::new(),
            base_colour: [1.0; 4],
            base_colour_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            occlusion_texture: None,
            emissive: [0.0; 3],
            emissive_texture: None,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
        }
    }
}

/// An image with its sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texture {
    /// Index into [`Character::images`].
    pub image: u32,
    /// Index into [`Character::samplers`]; `None`: repeat, the viewer's choice of filters.
    pub sampler: Option<u32>,
}

/// Filters and wrap modes, as glTF's numbers (9728 NEAREST, 9729 LINEAR, 9984…9987 the
/// mipmapped ones; 33071 CLAMP_TO_EDGE, 33648 MIRRORED_REPEAT, 10497 REPEAT).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampler {
    pub mag_filter: Option<u32>,
    pub min_filter: Option<u32>,
    pub wrap_s: u32,
    pub wrap_t: u32,
}

pub const REPEAT: u32 = 10497;
pub const CLAMP_TO_EDGE: u32 = 33071;
pub const MIRRORED_REPEAT: u32 = 33648;

/// An image file's bytes as the character holds them (PNG or JPEG, not decoded).
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub name: String,
    /// `image/png` or `image/jpeg`.
    pub mime_type: String,
    pub bytes: Vec<u8>,
}

impl Image {
    /// The MIME type of an image's bytes, by their signature.
    pub fn sniff(bytes: &[u8]) -> Option<&'static str> {
        if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            Some("image/png")
        } else if bytes.starts_with(&[0xff, 0xd8, 0xff]) {
            Some("image/jpeg")
        } else {
            None
        }
    }
}

/// The skeleton a character file carries: its joints at the rest the mesh was read in.
#[derive(Clone, Debug, PartialEq)]
pub struct OwnSkeleton {
    pub joints: Vec<OwnJoint>,
}

/// One joint of a character's own skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct OwnJoint {
    pub name: String,
    /// Index of the nearest ancestor that is a joint too.
    pub parent: Option<usize>,
    /// Its origin in world space at rest (metres, +Y up: the mesh's frame).
    pub position: DVec3,
    /// Whether it moves some of the mesh: the file's skin gives it weight on some vertex, or (glTF)
    /// a mesh node without a skin hangs below it. Exporters add leaf joints that carry none, only
    /// to say where a bone ends (Mixamo's `HeadTop_End`, Blender's `_end`).
    pub weighted: bool,
}
