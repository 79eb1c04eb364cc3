//! A character's looks given back (spec §15): its materials, textures, samplers and images as
//! it was read, the images embedded in the buffer (one bufferView each, so a `.glb` carries
//! them inside and a `.gltf` in its `.bin`).

use super::buffer::BufferBuilder;
use super::json::{
    ImageJson, MaterialJson, PbrJson, SamplerJson, ScaledTextureJson, StrengthTextureJson,
    TextureInfoJson, TextureJson,
};
use crate::model::character::{AlphaMode, Character, TextureRef};

/// The JSON arrays of a character's looks.
#[derive(Default)]
pub struct Looks {
    pub materials: Vec<MaterialJson>,
    pub textures: Vec<TextureJson>,
    pub images: Vec<ImageJson>,
    pub samplers: Vec<SamplerJson>,
}

/// The looks of `character` (none for an OBJ), its images appended to `buffer`.
pub fn looks(character: Option<&Character>, buffer: &mut BufferBuilder) -> Looks {
    let Some(character) = character else {
        return Looks::default();
    };
    let info = |t: Option<TextureRef>| {
        t.map(|t| TextureInfoJson {
            index: t.texture as usize,
        })
    };
    let materials = character
        .materials
        .iter()
        .map(|m| MaterialJson {
            name: m.name.clone(),
            pbr_metallic_roughness: PbrJson {
                base_color_factor: m.base_colour,
                base_color_texture: info(m.base_colour_texture),
                metallic_factor: m.metallic,
                roughness_factor: m.roughness,
                metallic_roughness_texture: info(m.metallic_roughness_texture),
            },
            normal_texture: m.normal_texture.map(|(t, scale)| ScaledTextureJson {
                index: t.texture as usize,
                scale,
            }),
            occlusion_texture: m
                .occlusion_texture
                .map(|(t, strength)| StrengthTextureJson {
                    index: t.texture as usize,
                    strength,
                }),
            emissive_texture: info(m.emissive_texture),
            emissive_factor: (m.emissive != [0.0; 3]).then_some(m.emissive),
            alpha_mode: match m.alpha_mode {
                AlphaMode::Opaque => None,
                AlphaMode::Mask(_) => Some("MASK"),
                AlphaMode::Blend => Some("BLEND"),
            },
            alpha_cutoff: match m.alpha_mode {
                AlphaMode::Mask(cutoff) => Some(cutoff),
                _ => None,
            },
            double_sided: m.double_sided,
        })
        .collect();
    let textures = character
        .textures
        .iter()
        .map(|t| TextureJson {
            sampler: t.sampler.map(|s| s as usize),
            source: t.image as usize,
        })
        .collect();
    let images = character
        .images
        .iter()
        .map(|image| ImageJson {
            name: image.name.clone(),
            buffer_view: buffer.push_bytes(&image.bytes),
            mime_type: image.mime_type.clone(),
        })
        .collect();
    let samplers = character
        .samplers
        .iter()
        .map(|s| SamplerJson {
            mag_filter: s.mag_filter,
            min_filter: s.min_filter,
            wrap_s: s.wrap_s,
            wrap_t: s.wrap_t,
        })
        .collect();
    Looks {
        materials,
        textures,
        images,
        samplers,
    }
}
