//! The textured look (issue 24): what the caller describes ([`LookDesc`]: per-vertex texture
//! coordinates, images as RGBA texels, samplers, materials and the triangle runs each is drawn
//! with, nothing of glTF) and what it becomes on the GPU ([`Looks`]): the texture coordinates
//! in a static vertex buffer (the per-frame stream stays positions and normals), the textures
//! with their mip chains and one sampler per sampler described ([`super::textures`]), a white
//! texel for the materials without a texture, one uniform block and one descriptor set per
//! material, and the runs sorted into opaque (OPAQUE, MASK) and blended (BLEND) ones.

use std::ops::Range;
use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::owned::Owned;
use super::pipelines::create_material_set_layout;
use super::resources::GpuBuffer;
use super::shader_interface::MaterialUniform;
use super::textures::{create_sampler, upload_textures, SamplerDesc, TexelImage, Texture};
use crate::error::{Error, Result};

/// How a material's alpha is used (glTF's alphaMode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Alpha {
    Opaque,
    /// Drawn where alpha ≥ the cutoff, nothing elsewhere.
    Mask(f32),
    Blend,
}

/// A material as the renderer draws it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialDesc {
    /// Linear RGBA, times the texture's texels.
    pub base_colour: [f32; 4],
    /// The base colour texture: an index into [`LookDesc::images`] and one into
    /// [`LookDesc::samplers`]; `None`: the factor alone.
    pub texture: Option<(usize, usize)>,
    pub alpha: Alpha,
    /// Drawn from both sides; otherwise back faces are culled.
    pub double_sided: bool,
}

/// A run of the figure's triangles drawn with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// Indices into the figure's triangle list.
    pub triangles: Range<u32>,
    /// Index into [`LookDesc::materials`].
    pub material: usize,
    /// The run's centre at rest (world space): blended runs are drawn farthest first.
    pub centre: [f32; 3],
}

/// Everything the textured look draws with, fixed for the renderer's life.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LookDesc {
    /// One per mesh vertex, glTF's convention (origin at the image's top left).
    pub uvs: Vec<[f32; 2]>,
    pub images: Vec<TexelImage>,
    pub samplers: Vec<SamplerDesc>,
    pub materials: Vec<MaterialDesc>,
    /// Every triangle in exactly one run.
    pub parts: Vec<Part>,
}

/// A run as recorded: its indices and its material's set and pipeline choice.
#[derive(Clone, Debug)]
pub struct DrawnPart {
    pub first_index: u32,
    pub index_count: u32,
    pub set: vk::DescriptorSet,
    pub blend: bool,
    pub double_sided: bool,
    pub centre: glam::Vec3,
}

/// The textured look on the GPU; its fields drop in the order declared: the sets with their
/// pool, the set layout, the samplers, the textures, the buffers.
pub struct Looks {
    /// The material sets are allocated from it and freed with it.
    _pool: Owned<vk::DescriptorPool>,
    _set_layout: Owned<vk::DescriptorSetLayout>,
    _samplers: Vec<Owned<vk::Sampler>>,
    _textures: Vec<Texture>,
    _materials: GpuBuffer,
    uvs: GpuBuffer,
    /// OPAQUE and MASK runs, in the order described.
    pub opaque: Vec<DrawnPart>,
    /// BLEND runs, in the order described (sorted far to near when drawn).
    pub blended: Vec<DrawnPart>,
    /// The mip levels of each texture, in the order of [`LookDesc::images`].
    pub levels: Vec<u32>,
}

impl Looks {
    /// `desc` on the GPU, for a figure of `slice_len` vertices a slice (mesh then bones: the
    /// bones' texture coordinates are zero and never sampled).
    pub fn new(device: &Arc<Device>, desc: &LookDesc, slice_len: usize) -> Result<Looks> {
        check(desc, slice_len);
        let mut uv_data = desc.uvs.clone();
        uv_data.resize(slice_len, [0.0, 0.0]);
        let uvs = GpuBuffer::with_bytes(
            device,
            "texture coordinates",
            bytemuck::cast_slice(&uv_data),
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        // Image k of the description is texture k; the white texel closes the list.
        let mut images = desc.images.clone();
        images.push(TexelImage {
            width: 1,
            height: 1,
            rgba: vec![255; 4],
        });
        let textures = upload_textures(device, &images)?;
        let mut sampler_descs = desc.samplers.clone();
        sampler_descs.push(SamplerDesc::default());
        let samplers = sampler_descs
            .iter()
            .map(|s| create_sampler(device, s))
            .collect::<Result<Vec<_>>>()?;
        let align = uniform_alignment(device);
        let uniforms: Vec<u8> = desc
            .materials
            .iter()
            .flat_map(|m| {
                let mut block = bytemuck::bytes_of(&material_uniform(m)).to_vec();
                block.resize(align, 0);
                block
            })
            .collect();
        let materials = GpuBuffer::with_bytes(
            device,
            "material uniforms",
            &uniforms,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        )?;
        let set_layout = create_material_set_layout(device)?;
        let count = desc.materials.len().max(1) as u32;
        let pool = create_pool(device, count)?;
        let layouts = vec![set_layout.handle(); desc.materials.len()];
        let sets = if layouts.is_empty() {
            Vec::new()
        } else {
            let info = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(pool.handle())
                .set_layouts(&layouts);
            // SAFETY: plain Vulkan call; the sets are freed with the pool.
            unsafe { device.raw.allocate_descriptor_sets(&info) }
                .map_err(Error::vulkan("allocating descriptor sets"))?
        };
        let (white, default_sampler) = (textures.len() - 1, samplers.len() - 1);
        for (k, (material, &set)) in desc.materials.iter().zip(&sets).enumerate() {
            let (image, sampler) = material.texture.unwrap_or((white, default_sampler));
            let image_info = [vk::DescriptorImageInfo {
                sampler: samplers[sampler].handle(),
                image_view: textures[image].view(),
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let buffer_info = [vk::DescriptorBufferInfo {
                buffer: materials.handle(),
                offset: (k * align) as u64,
                range: std::mem::size_of::<MaterialUniform>() as u64,
            }];
            let writes = [
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&image_info),
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(1)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .buffer_info(&buffer_info),
            ];
            // SAFETY: plain Vulkan call; nothing uses the sets yet.
            unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        }
        let (mut opaque, mut blended) = (Vec::new(), Vec::new());
        for part in &desc.parts {
            let material = &desc.materials[part.material];
            let blend = material.alpha == Alpha::Blend;
            let drawn = DrawnPart {
                first_index: part.triangles.start * 3,
                index_count: (part.triangles.end - part.triangles.start) * 3,
                set: sets[part.material],
                blend,
                double_sided: material.double_sided,
                centre: glam::Vec3::from(part.centre),
            };
            if blend { &mut blended } else { &mut opaque }.push(drawn);
        }
        Ok(Looks {
            _pool: pool,
            _set_layout: set_layout,
            _samplers: samplers,
            levels: textures.iter().map(Texture::levels).collect(),
            _textures: textures,
            _materials: materials,
            uvs,
            opaque,
            blended,
        })
    }

    /// The static texture coordinates (vertex binding 2).
    pub fn uv_buffer(&self) -> vk::Buffer {
        self.uvs.handle()
    }

    /// The blended runs, farthest from `eye` first (by their rest centres).
    pub fn blended_far_to_near(&self, eye: glam::Vec3) -> Vec<&DrawnPart> {
        let mut parts: Vec<&DrawnPart> = self.blended.iter().collect();
        parts.sort_by(|a, b| {
            let (da, db) = (
                a.centre.distance_squared(eye),
                b.centre.distance_squared(eye),
            );
            db.total_cmp(&da)
        });
        parts
    }
}

/// A description that cannot be drawn is a bug of its maker (the app builds it from a
/// checked model), like a colour list of the wrong length for `set_colours`.
fn check(desc: &LookDesc, slice_len: usize) {
    assert!(
        desc.uvs.len() <= slice_len,
        "at most one texture coordinate per vertex"
    );
    for m in &desc.materials {
        if let Some((image, sampler)) = m.texture {
            assert!(
                image < desc.images.len() && sampler < desc.samplers.len(),
                "a material names an image and a sampler of the description"
            );
        }
    }
    for image in &desc.images {
        assert_eq!(
            image.rgba.len(),
            image.width as usize * image.height as usize * 4,
            "an image's texels fill its size"
        );
    }
    assert!(
        desc.parts.iter().all(|p| p.material < desc.materials.len()),
        "a run names a material of the description"
    );
}

fn material_uniform(m: &MaterialDesc) -> MaterialUniform {
    let (cutoff, blend) = match m.alpha {
        Alpha::Opaque => (-1.0, 0.0),
        Alpha::Mask(cutoff) => (cutoff, 0.0),
        Alpha::Blend => (-1.0, 1.0),
    };
    MaterialUniform {
        base_colour: m.base_colour,
        alpha: [cutoff, blend, 0.0, 0.0],
    }
}

/// The stride of the material blocks: their size rounded up to the device's
/// minUniformBufferOffsetAlignment.
fn uniform_alignment(device: &Device) -> usize {
    // SAFETY: plain Vulkan query.
    let limits = unsafe {
        device
            .core
            .instance()
            .get_physical_device_properties(device.physical_device)
    }
    .limits;
    let size = std::mem::size_of::<MaterialUniform>();
    let align = (limits.min_uniform_buffer_offset_alignment as usize).max(1);
    size.div_ceil(align) * align
}

/// A pool for `count` material sets.
fn create_pool(device: &Arc<Device>, count: u32) -> Result<Owned<vk::DescriptorPool>> {
    let sizes = [
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: count,
        },
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::UNIFORM_BUFFER,
            descriptor_count: count,
        },
    ];
    let info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(count)
        .pool_sizes(&sizes);
    // SAFETY: plain Vulkan call, made from `device`.
    unsafe {
        Owned::create(device, "creating a descriptor pool", |raw| {
            raw.create_descriptor_pool(&info, None)
        })
    }
}
