//! A character's textures on the GPU (issue 24): each image uploaded once through a staging
//! buffer into a device-local `R8G8B8A8_SRGB` image with its whole mip chain, the levels made
//! by blits on the GPU (each from the one above, linear filter; a blit of sRGB filters in
//! linear light), left in SHADER_READ_ONLY_OPTIMAL; and the samplers, one per glTF sampler.
//! One command buffer uploads every image; the call waits for it, so the staging memory goes
//! before the first frame.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::device::Device;
use super::frames::Frame;
use super::owned::Owned;
use super::resources::{GpuBuffer, GpuImage, ImageDesc};
use crate::error::{Error, Result};

/// What the textures are sampled as: sRGB texels, decoded to linear light by the sampler.
pub const TEXTURE_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// One image's texels: `width × height` RGBA, rows top first (glTF's UV origin).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TexelImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// A texture's filters (glTF's NEAREST and LINEAR).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    Linear,
}

/// A texture's wrap mode along one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// A sampler as glTF describes one: magnification and minification filters, the filter
/// between mip levels (`None`: level 0 only), and the wrap modes along u and v.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerDesc {
    pub mag: Filter,
    pub min: Filter,
    pub mipmap: Option<Filter>,
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
}

impl Default for SamplerDesc {
    /// A texture without a sampler (glTF leaves the filters to the viewer): trilinear,
    /// repeating.
    fn default() -> Self {
        SamplerDesc {
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmap: Some(Filter::Linear),
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
        }
    }
}

/// An image with its mip chain and a view of every level.
pub struct Texture {
    image: GpuImage,
    levels: u32,
}

impl Texture {
    pub fn view(&self) -> vk::ImageView {
        self.image.view()
    }

    /// How many mip levels it has (1 + ⌊log₂ of its longer side⌋, or 1 when the device cannot
    /// blit the format).
    pub fn levels(&self) -> u32 {
        self.levels
    }
}

/// Whether the device can make mip levels of [`TEXTURE_FORMAT`] by linear blits.
fn can_blit_mips(device: &Device) -> bool {
    // SAFETY: plain Vulkan query.
    let features = unsafe {
        device
            .core
            .instance()
            .get_physical_device_format_properties(device.physical_device, TEXTURE_FORMAT)
    }
    .optimal_tiling_features;
    features.contains(
        vk::FormatFeatureFlags::BLIT_SRC
            | vk::FormatFeatureFlags::BLIT_DST
            | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR,
    )
}

fn full_range(levels: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: levels,
        base_array_layer: 0,
        layer_count: 1,
    }
}

fn level_layers(level: u32) -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: level,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A device-local image of `texels`' size with `levels` mip levels, uninitialised.
fn create_texture(device: &Arc<Device>, texels: &TexelImage, levels: u32) -> Result<Texture> {
    let image = GpuImage::new(
        device,
        &ImageDesc {
            name: "texture",
            extent: vk::Extent2D {
                width: texels.width,
                height: texels.height,
            },
            format: TEXTURE_FORMAT,
            samples: vk::SampleCountFlags::TYPE_1,
            usage: vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
            mip_levels: levels,
        },
    )?;
    Ok(Texture { image, levels })
}

/// The mip levels a `width × height` image has down to 1×1.
pub fn mip_levels(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Every image of `images` as a texture with its mip chain, uploaded and ready to sample
/// (the call waits for the upload).
pub fn upload_textures(device: &Arc<Device>, images: &[TexelImage]) -> Result<Vec<Texture>> {
    if images.is_empty() {
        return Ok(Vec::new());
    }
    let mipmapped = can_blit_mips(device);
    let total: usize = images.iter().map(|i| i.rgba.len()).sum();
    let mut staging = GpuBuffer::new(
        device,
        "texture staging",
        total as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::CpuToGpu,
    )?;
    let mut offsets = Vec::with_capacity(images.len());
    let mut at = 0;
    for image in images {
        staging.mapped_mut()[at..at + image.rgba.len()].copy_from_slice(&image.rgba);
        offsets.push(at as u64);
        at += image.rgba.len();
    }
    let textures = images
        .iter()
        .map(|i| {
            let levels = if mipmapped {
                mip_levels(i.width, i.height)
            } else {
                1
            };
            create_texture(device, i, levels)
        })
        .collect::<Result<Vec<_>>>()?;
    submit_once(device, |cb| {
        for ((texture, image), &offset) in textures.iter().zip(images).zip(&offsets) {
            // SAFETY: `cb` is recording; the image and the staging buffer live until the
            // submission has completed (submit_once waits).
            unsafe { cmd_upload(device, cb, texture, image, staging.handle(), offset) };
        }
    })?;
    Ok(textures)
}

/// Records one image's upload: level 0 from the staging buffer, each further level blitted
/// from the one above, every level left ready for the fragment shader.
unsafe fn cmd_upload(
    device: &Device,
    cb: vk::CommandBuffer,
    texture: &Texture,
    texels: &TexelImage,
    staging: vk::Buffer,
    offset: u64,
) {
    let raw = &device.raw;
    let image = texture.image.image();
    let barrier = |levels: std::ops::Range<u32>,
                   (old, new): (vk::ImageLayout, vk::ImageLayout),
                   (src, dst): (vk::AccessFlags, vk::AccessFlags)| {
        vk::ImageMemoryBarrier::default()
            .old_layout(old)
            .new_layout(new)
            .src_access_mask(src)
            .dst_access_mask(dst)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(image)
            .subresource_range(vk::ImageSubresourceRange {
                base_mip_level: levels.start,
                level_count: levels.end - levels.start,
                ..full_range(1)
            })
    };
    let transfer = vk::PipelineStageFlags::TRANSFER;
    let levels = texture.levels;
    // SAFETY: plain Vulkan recording calls; the caller guarantees `cb` is recording.
    unsafe {
        let to_dst = barrier(
            0..levels,
            (
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            ),
            (vk::AccessFlags::empty(), vk::AccessFlags::TRANSFER_WRITE),
        );
        let top = vk::PipelineStageFlags::TOP_OF_PIPE;
        raw.cmd_pipeline_barrier(cb, top, transfer, Default::default(), &[], &[], &[to_dst]);
        let region = vk::BufferImageCopy::default()
            .buffer_offset(offset)
            .image_subresource(level_layers(0))
            .image_extent(vk::Extent3D {
                width: texels.width,
                height: texels.height,
                depth: 1,
            });
        raw.cmd_copy_buffer_to_image(
            cb,
            staging,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        );
        let size = |level: u32| {
            (
                (texels.width >> level).max(1) as i32,
                (texels.height >> level).max(1) as i32,
            )
        };
        for level in 1..levels {
            // The level above, written, becomes the blit's source.
            let to_src = barrier(
                level - 1..level,
                (
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ),
                (
                    vk::AccessFlags::TRANSFER_WRITE,
                    vk::AccessFlags::TRANSFER_READ,
                ),
            );
            raw.cmd_pipeline_barrier(
                cb,
                transfer,
                transfer,
                Default::default(),
                &[],
                &[],
                &[to_src],
            );
            let ((sw, sh), (dw, dh)) = (size(level - 1), size(level));
            let blit = vk::ImageBlit::default()
                .src_subresource(level_layers(level - 1))
                .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: sw, y: sh, z: 1 }])
                .dst_subresource(level_layers(level))
                .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: dw, y: dh, z: 1 }]);
            raw.cmd_blit_image(
                cb,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[blit],
                vk::Filter::LINEAR,
            );
        }
        // Every level but the last was a blit source; the last was only written.
        let read = (vk::AccessFlags::TRANSFER_READ, vk::AccessFlags::SHADER_READ);
        let written = (
            vk::AccessFlags::TRANSFER_WRITE,
            vk::AccessFlags::SHADER_READ,
        );
        let ready = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        let mut barriers = vec![barrier(
            levels - 1..levels,
            (vk::ImageLayout::TRANSFER_DST_OPTIMAL, ready),
            written,
        )];
        if levels > 1 {
            barriers.push(barrier(
                0..levels - 1,
                (vk::ImageLayout::TRANSFER_SRC_OPTIMAL, ready),
                read,
            ));
        }
        let fragment = vk::PipelineStageFlags::FRAGMENT_SHADER;
        raw.cmd_pipeline_barrier(
            cb,
            transfer,
            fragment,
            Default::default(),
            &[],
            &[],
            &barriers,
        );
    }
}

/// Records `record` into a command buffer of its own (a [`Frame`]'s: its pool, buffer and
/// fence), submits it and waits for it.
fn submit_once(device: &Arc<Device>, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
    let frame = Frame::new(device)?;
    let (cb, fence) = (frame.command_buffer, frame.fence.handle());
    let begin =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    let cbs = [cb];
    let submit = [vk::SubmitInfo::default().command_buffers(&cbs)];
    // SAFETY: plain Vulkan calls on the frame's objects; it drops after the wait, when the
    // submission is done. Its fence is made signalled: reset before the submission.
    unsafe {
        let raw = &device.raw;
        raw.begin_command_buffer(cb, &begin)
            .map_err(Error::vulkan("beginning a command buffer"))?;
        record(cb);
        raw.end_command_buffer(cb)
            .map_err(Error::vulkan("ending a command buffer"))?;
        raw.reset_fences(&[fence])
            .map_err(Error::vulkan("resetting a fence"))?;
        raw.queue_submit(device.queue, &submit, fence)
            .map_err(Error::vulkan("submitting the texture upload"))?;
        raw.wait_for_fences(&[fence], true, u64::MAX)
            .map_err(Error::vulkan("waiting for the texture upload"))
    }
}

/// The Vulkan sampler for `desc`; mip levels up to the longest chain any texture has.
pub fn create_sampler(device: &Arc<Device>, desc: &SamplerDesc) -> Result<Owned<vk::Sampler>> {
    let filter = |f: Filter| match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    // No mipmapping: level 0 only (maxLod 0.25, the way OpenGL's non-mipmapped minification
    // is emulated in Vulkan); otherwise every level.
    let (mipmap_mode, max_lod) = match desc.mipmap {
        None => (vk::SamplerMipmapMode::NEAREST, 0.25),
        Some(Filter::Nearest) => (vk::SamplerMipmapMode::NEAREST, vk::LOD_CLAMP_NONE),
        Some(Filter::Linear) => (vk::SamplerMipmapMode::LINEAR, vk::LOD_CLAMP_NONE),
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter(desc.mag))
        .min_filter(filter(desc.min))
        .mipmap_mode(mipmap_mode)
        .address_mode_u(wrap(desc.wrap_u))
        .address_mode_v(wrap(desc.wrap_v))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .min_lod(0.0)
        .max_lod(max_lod);
    // SAFETY: plain Vulkan call, made from `device`.
    unsafe {
        Owned::create(device, "creating a sampler", |raw| {
            raw.create_sampler(&info, None)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::mip_levels;

    #[test]
    fn the_mip_chain_goes_down_to_one_texel() {
        assert_eq!(mip_levels(1, 1), 1);
        assert_eq!(mip_levels(2, 1), 2);
        assert_eq!(mip_levels(256, 64), 9);
        assert_eq!(mip_levels(300, 5), 9);
    }
}
