//! A character's looks for the renderer (issue 24): its materials, textures, samplers and
//! images (spec §15, as `model::character` carries them) turned into the renderer's
//! [`LookDesc`], glTF's numbers into the renderer's own terms, the images decoded
//! ([`crate::io::image`]). Only the base colour (factor and texture) and the alpha mode and
//! double-sidedness are drawn; the other PBR slots travel to the export untouched. An image
//! that cannot be decoded is left out of the look with a line on stderr (the file was read and
//! its rig is good; the material keeps its factor).

use rayon::prelude::*;

use crate::app::scene::{Reporter, Scene};
use crate::io::image::decode;
use crate::model::character::{self, AlphaMode, Character, CLAMP_TO_EDGE, MIRRORED_REPEAT};
use crate::render::looks::{Alpha, LookDesc, MaterialDesc, Part};
use crate::render::textures::{Filter, SamplerDesc, TexelImage, Wrap};

/// The textured look of `scene`: `None` for a mesh without materials (an OBJ, or a glTF or
/// FBX that has none), which is drawn plain.
pub fn look_of(scene: &Scene, reporter: &Reporter) -> Option<LookDesc> {
    let character = scene.character.as_ref()?;
    if character.materials.is_empty() {
        return None;
    }
    let decoded: Vec<Option<TexelImage>> = character
        .images
        .par_iter()
        .map(|image| {
            decode(image).map(|p| TexelImage {
                width: p.width,
                height: p.height,
                rgba: p.rgba,
            })
        })
        .collect::<Vec<_>>()
        .into_iter()
        .enumerate()
        .map(|(k, result)| match result {
            Ok(texels) => Some(texels),
            Err(why) => {
                let name = &character.images[k].name;
                reporter.say(&format!(
                    "left out of the textured look: image {k} {name:?} ({why})"
                ));
                None
            }
        })
        .collect();
    // The images that decoded, renumbered.
    let mut image_index = Vec::with_capacity(decoded.len());
    let mut images = Vec::new();
    for texels in decoded {
        image_index.push(texels.map(|t| {
            images.push(t);
            images.len() - 1
        }));
    }
    let mut samplers: Vec<SamplerDesc> = character.samplers.iter().map(sampler).collect();
    let default_sampler = samplers.len();
    samplers.push(SamplerDesc::default());
    let texture_of = |material: &character::Material| {
        let t = character
            .textures
            .get(material.base_colour_texture?.texture as usize)?;
        let image = (*image_index.get(t.image as usize)?)?;
        let sampler = t.sampler.map_or(default_sampler, |s| s as usize);
        Some((image, sampler.min(default_sampler)))
    };
    let mut materials: Vec<MaterialDesc> = character
        .materials
        .iter()
        .map(|m| material(m, texture_of(m)))
        .collect();
    // glTF's default material, for the primitives that name none.
    let default_material = materials.len();
    materials.push(material(&character::Material::default(), None));
    let parts = parts(scene, character, default_material);
    if let Some(line) = nothing_drawn(character, &materials, &parts) {
        reporter.say(&line);
    }
    Some(LookDesc {
        uvs: vertex_uvs(scene),
        images,
        samplers,
        materials,
        parts,
    })
}

/// Whether a material draws no fragment at all: under MASK a base colour alpha below the
/// cutoff (a texel's alpha, at most 1, only lowers it), under BLEND an alpha of 0.
fn draws_nothing(m: &MaterialDesc) -> bool {
    let alpha = m.base_colour[3];
    match m.alpha {
        Alpha::Opaque => false,
        Alpha::Mask(cutoff) => alpha < cutoff,
        Alpha::Blend => alpha <= 0.0,
    }
}

/// The warning when the textured look draws nothing of some of the character's primitives
/// (a file whose materials are wholly transparent: an FBX's transparency read as alpha 0 by
/// a converter, say), so that an empty picture is explained and `--look plain` named.
fn nothing_drawn(
    character: &Character,
    materials: &[MaterialDesc],
    parts: &[Part],
) -> Option<String> {
    let hidden: Vec<&Part> = parts
        .iter()
        .filter(|p| draws_nothing(&materials[p.material]))
        .collect();
    if hidden.is_empty() {
        return None;
    }
    let mut used: Vec<usize> = hidden.iter().map(|p| p.material).collect();
    used.sort_unstable();
    used.dedup();
    let name = |k: usize| match character.materials.get(k).map(|m| m.name.as_str()) {
        Some(name) if !name.is_empty() => format!("{name:?}"),
        _ => format!("material {k}"),
    };
    let mut names: Vec<String> = used.iter().take(3).map(|&k| name(k)).collect();
    if used.len() > 3 {
        names.push(format!("{} more", used.len() - 3));
    }
    Some(format!(
        "warning: the textured look draws nothing of {} of the {} primitives: the base colour alpha of their material{} ({}) is below the MASK cutoff, or 0 under BLEND; --look plain (key M in the window) draws them",
        hidden.len(),
        parts.len(),
        if used.len() == 1 { "" } else { "s" },
        names.join(", ")
    ))
}

fn material(m: &character::Material, texture: Option<(usize, usize)>) -> MaterialDesc {
    let [r, g, b, a] = m.base_colour;
    MaterialDesc {
        base_colour: [r as f32, g as f32, b as f32, a as f32],
        texture,
        alpha: match m.alpha_mode {
            AlphaMode::Opaque => Alpha::Opaque,
            AlphaMode::Mask(cutoff) => Alpha::Mask(cutoff as f32),
            AlphaMode::Blend => Alpha::Blend,
        },
        double_sided: m.double_sided,
    }
}

/// glTF's sampler numbers as the renderer's: a missing filter is the viewer's choice
/// (linear, and linear between mip levels).
fn sampler(s: &character::Sampler) -> SamplerDesc {
    const NEAREST: u32 = 9728;
    const NEAREST_MIPMAP_NEAREST: u32 = 9984;
    const LINEAR_MIPMAP_NEAREST: u32 = 9985;
    const NEAREST_MIPMAP_LINEAR: u32 = 9986;
    let wrap = |w: u32| match w {
        CLAMP_TO_EDGE => Wrap::ClampToEdge,
        MIRRORED_REPEAT => Wrap::MirroredRepeat,
        _ => Wrap::Repeat,
    };
    let (min, mipmap) = match s.min_filter {
        Some(NEAREST) => (Filter::Nearest, None),
        Some(NEAREST_MIPMAP_NEAREST) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(LINEAR_MIPMAP_NEAREST) => (Filter::Linear, Some(Filter::Nearest)),
        Some(NEAREST_MIPMAP_LINEAR) => (Filter::Nearest, Some(Filter::Linear)),
        // 9729 LINEAR: no mipmapping.
        Some(9729) => (Filter::Linear, None),
        _ => (Filter::Linear, Some(Filter::Linear)),
    };
    SamplerDesc {
        mag: if s.mag_filter == Some(NEAREST) {
            Filter::Nearest
        } else {
            Filter::Linear
        },
        min,
        mipmap,
        wrap_u: wrap(s.wrap_s),
        wrap_v: wrap(s.wrap_t),
    }
}

/// Each vertex's texture coordinate in glTF's convention (v down from the top), from the
/// first face corner that uses it; (0, 0) for a vertex with none. A character's corners give
/// every vertex one coordinate (spec §15's numbering splits them at UV seams).
fn vertex_uvs(scene: &Scene) -> Vec<[f32; 2]> {
    let mesh = &scene.mesh;
    let mut uvs = vec![[0.0f32; 2]; mesh.vertex_count()];
    let mut seen = vec![false; mesh.vertex_count()];
    for corner in &mesh.corners {
        let (v, Some(vt)) = (corner.v as usize, corner.vt) else {
            continue;
        };
        if !seen[v] {
            seen[v] = true;
            let t = &mesh.texcoords[vt as usize];
            let (u, w) = (
                t.first().copied().unwrap_or(0.0),
                t.get(1).copied().unwrap_or(0.0),
            );
            uvs[v] = [u as f32, (1.0 - w) as f32];
        }
    }
    uvs
}

/// The character's primitives as runs of the triangle list (a character's faces are
/// triangles, so a primitive's face range is its triangle range), each with its material and
/// its centre at rest.
fn parts(scene: &Scene, character: &Character, default_material: usize) -> Vec<Part> {
    character
        .primitives
        .iter()
        .map(|p| {
            let positions =
                &scene.mesh.positions[p.vertices.start as usize..p.vertices.end as usize];
            let sum = positions.iter().fold(glam::DVec3::ZERO, |s, &q| s + q);
            let centre = sum / positions.len().max(1) as f64;
            Part {
                triangles: p.faces.clone(),
                material: p.material.map_or(default_material, |m| m as usize),
                centre: centre.as_vec3().to_array(),
            }
        })
        .collect()
}
