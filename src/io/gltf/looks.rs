//! A glTF's materials, textures, samplers and images, each numbered by the character as first
//! read (every one of the file, in its order: `Reader::read_looks`).

use std::borrow::Cow;

use super::buffers::read_uri;
use super::scene::Reader;
use crate::error::Result;
use crate::model::character::{AlphaMode, Image, Material, Sampler, Texture, TextureRef};

impl Reader<'_> {
    /// Every image, sampler, texture and material of the file, in its order (so a character
    /// keeps as many as the file has, used or not, each at its own index).
    pub(super) fn read_looks(&mut self) -> Result<()> {
        let document = self.document;
        for image in document.images() {
            self.image(image)?;
        }
        for sampler in document.samplers() {
            if let Some(index) = sampler.index() {
                self.sampler(&sampler, index);
            }
        }
        for texture in document.textures() {
            self.texture_at(texture, 0, "texture")?;
        }
        for material in document.materials() {
            if let Some(index) = material.index() {
                self.material(index)?;
            }
        }
        Ok(())
    }

    pub(super) fn material(&mut self, index: usize) -> Result<u32> {
        if let Some(&m) = self.materials.get(&index) {
            return Ok(m);
        }
        let material = self
            .document
            .materials()
            .nth(index)
            .expect("validated index");
        let pbr = material.pbr_metallic_roughness();
        let base_colour_texture =
            self.texture_info(pbr.base_color_texture(), "baseColorTexture")?;
        let metallic_roughness_texture =
            self.texture_info(pbr.metallic_roughness_texture(), "metallicRoughnessTexture")?;
        let normal_texture = match material.normal_texture() {
            Some(t) => self
                .texture_at(t.texture(), t.tex_coord(), "normalTexture")?
                .map(|r| (r, f64::from(t.scale()))),
            None => None,
        };
        let occlusion_texture = match material.occlusion_texture() {
            Some(t) => self
                .texture_at(t.texture(), t.tex_coord(), "occlusionTexture")?
                .map(|r| (r, f64::from(t.strength()))),
            None => None,
        };
        let emissive_texture = self.texture_info(material.emissive_texture(), "emissiveTexture")?;
        let alpha_mode = match material.alpha_mode() {
            ::gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            ::gltf::material::AlphaMode::Mask => {
                AlphaMode::Mask(f64::from(material.alpha_cutoff().unwrap_or(0.5)))
            }
            ::gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        if let Some(extensions) = material.extensions() {
            for name in extensions.keys() {
                self.builder.character.dropped.push(format!(
                    "material {index}: the extension {name} (the export carries PBR metallic-roughness only)"
                ));
            }
        }
        let m = Material {
            name: material.name().unwrap_or("").to_string(),
            base_colour: pbr.base_color_factor().map(f64::from),
            base_colour_texture,
            metallic: f64::from(pbr.metallic_factor()),
            roughness: f64::from(pbr.roughness_factor()),
            metallic_roughness_texture,
            normal_texture,
            occlusion_texture,
            emissive: material.emissive_factor().map(f64::from),
            emissive_texture,
            alpha_mode,
            double_sided: material.double_sided(),
        };
        let materials = &mut self.builder.character.materials;
        materials.push(m);
        let id = materials.len() as u32 - 1;
        self.materials.insert(index, id);
        Ok(id)
    }

    fn texture_info(
        &mut self,
        info: Option<::gltf::texture::Info>,
        slot: &str,
    ) -> Result<Option<TextureRef>> {
        match info {
            Some(info) => {
                if info.extension_value("KHR_texture_transform").is_some() {
                    self.builder.character.dropped.push(format!(
                        "{slot}: KHR_texture_transform (the texture is kept, its transform is not)"
                    ));
                }
                self.texture_at(info.texture(), info.tex_coord(), slot)
            }
            None => Ok(None),
        }
    }

    /// A texture as the character numbers it; `None` (with a line on what was dropped) when
    /// it uses another UV set than TEXCOORD_0 or its image cannot be had.
    fn texture_at(
        &mut self,
        texture: ::gltf::Texture,
        tex_coord: u32,
        slot: &str,
    ) -> Result<Option<TextureRef>> {
        if tex_coord != 0 {
            self.builder.character.dropped.push(format!(
                "{slot} of texture {}: it uses TEXCOORD_{tex_coord}; only TEXCOORD_0 is read",
                texture.index()
            ));
            return Ok(None);
        }
        if let Some(&t) = self.textures.get(&texture.index()) {
            return Ok(t.map(|texture| TextureRef { texture }));
        }
        let image = self.image(texture.source())?;
        let sampler = texture
            .sampler()
            .index()
            .map(|s| self.sampler(&texture.sampler(), s));
        let id = image.map(|image| {
            let textures = &mut self.builder.character.textures;
            textures.push(Texture { image, sampler });
            textures.len() as u32 - 1
        });
        self.textures.insert(texture.index(), id);
        Ok(id.map(|texture| TextureRef { texture }))
    }

    fn sampler(&mut self, sampler: &::gltf::texture::Sampler, index: usize) -> u32 {
        if let Some(&s) = self.samplers.get(&index) {
            return s;
        }
        let samplers = &mut self.builder.character.samplers;
        samplers.push(Sampler {
            mag_filter: sampler.mag_filter().map(|f| f.as_gl_enum()),
            min_filter: sampler.min_filter().map(|f| f.as_gl_enum()),
            wrap_s: sampler.wrap_s().as_gl_enum(),
            wrap_t: sampler.wrap_t().as_gl_enum(),
        });
        let id = samplers.len() as u32 - 1;
        self.samplers.insert(index, id);
        id
    }

    /// An image's bytes (PNG or JPEG); one that cannot be read or is of another format is
    /// dropped with a line on stderr, not an error: the mesh and the rig do not need it.
    fn image(&mut self, image: ::gltf::Image) -> Result<Option<u32>> {
        if let Some(&i) = self.images.get(&image.index()) {
            return Ok(i);
        }
        let what = format!("image {}", image.index());
        let read: std::result::Result<(Cow<[u8]>, Option<String>), String> = match image.source() {
            ::gltf::image::Source::View { view, mime_type } => {
                let buffer = &self.buffers[view.buffer().index()];
                Ok((
                    Cow::Borrowed(&buffer[view.offset()..view.offset() + view.length()]),
                    Some(mime_type.to_string()),
                ))
            }
            ::gltf::image::Source::Uri { uri, mime_type } => {
                match read_uri(uri, self.base, self.path, &what) {
                    Ok((bytes, stated)) => {
                        Ok((Cow::Owned(bytes), stated.or(mime_type.map(str::to_string))))
                    }
                    Err(e) => Err(e.to_string()),
                }
            }
        };
        let id = match read {
            Ok((bytes, _)) => match Image::sniff(&bytes) {
                Some(mime) => {
                    let images = &mut self.builder.character.images;
                    images.push(Image {
                        name: image.name().unwrap_or("").to_string(),
                        mime_type: mime.to_string(),
                        bytes: bytes.into_owned(),
                    });
                    Some(images.len() as u32 - 1)
                }
                None => {
                    self.builder
                        .character
                        .dropped
                        .push(format!("{what}: neither PNG nor JPEG"));
                    None
                }
            },
            Err(message) => {
                self.builder.character.dropped.push(message);
                None
            }
        };
        self.images.insert(image.index(), id);
        Ok(id)
    }
}
