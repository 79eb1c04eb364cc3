//! A character's images decoded for the textured look (issue 24, spec §15): PNG with the png
//! crate, JPEG with zune-jpeg, each to 8-bit RGBA rows, top row first. The model keeps the
//! file's bytes (the export gives them back as they were); only the display decodes them.

use std::io::Cursor;

use crate::model::character::Image;

/// The largest side an image may have: 8 192 pixels (256 MiB of RGBA), past what any
/// character texture needs and within every Vulkan device's maxImageDimension2D for
/// lavapipe and desktop GPUs alike (16 384 or more); the decoders refuse to allocate beyond.
pub const MAX_SIDE: u32 = 8192;

/// Decoded pixels: `width × height` RGBA texels, rows top first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pixels {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// The image's pixels, or why they cannot be had (a sentence for a "left out" line).
pub fn decode(image: &Image) -> Result<Pixels, String> {
    match Image::sniff(&image.bytes) {
        Some("image/png") => decode_png(&image.bytes),
        Some("image/jpeg") => decode_jpeg(&image.bytes),
        _ => Err("neither PNG nor JPEG".into()),
    }
}

fn decode_png(bytes: &[u8]) -> Result<Pixels, String> {
    let limits = png::Limits {
        bytes: (MAX_SIDE as usize).pow(2) * 8,
    };
    let mut decoder = png::Decoder::new_with_limits(Cursor::new(bytes), limits);
    // Palette and low bit depths expanded, 16 bits cut to 8: always 8-bit channels.
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| format!("PNG: {e}"))?;
    let (width, height) = {
        let info = reader.info();
        (info.width, info.height)
    };
    check_size(width, height)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "PNG: too large".to_string())?;
    let mut buffer = vec![0; size];
    let frame = reader
        .next_frame(&mut buffer)
        .map_err(|e| format!("PNG: {e}"))?;
    let channels = match frame.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err("PNG: palette not expanded".into()),
    };
    let rows = buffer[..frame.buffer_size()]
        .chunks_exact(frame.line_size)
        .take(height as usize);
    let mut rgba = Vec::with_capacity(width as usize * height as usize * 4);
    for row in rows {
        for texel in row[..width as usize * channels].chunks_exact(channels) {
            rgba.extend_from_slice(&match *texel {
                [g] => [g, g, g, 255],
                [g, a] => [g, g, g, a],
                [r, g, b] => [r, g, b, 255],
                [r, g, b, a] => [r, g, b, a],
                _ => unreachable!("chunks of 1 to 4 channels"),
            });
        }
    }
    Ok(Pixels {
        width,
        height,
        rgba,
    })
}

fn decode_jpeg(bytes: &[u8]) -> Result<Pixels, String> {
    use zune_jpeg::zune_core::bytestream::ZCursor;
    use zune_jpeg::zune_core::colorspace::ColorSpace;
    use zune_jpeg::zune_core::options::DecoderOptions;
    let options = DecoderOptions::default()
        .set_max_width(MAX_SIDE as usize)
        .set_max_height(MAX_SIDE as usize)
        .jpeg_set_out_colorspace(ColorSpace::RGBA);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    let rgba = decoder.decode().map_err(|e| format!("JPEG: {e:?}"))?;
    let info = decoder
        .info()
        .ok_or_else(|| "JPEG: no header".to_string())?;
    let (width, height) = (u32::from(info.width), u32::from(info.height));
    check_size(width, height)?;
    if rgba.len() != width as usize * height as usize * 4 {
        return Err("JPEG: fewer pixels than its size".into());
    }
    Ok(Pixels {
        width,
        height,
        rgba,
    })
}

fn check_size(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 {
        Err("an image of no pixels".into())
    } else if width > MAX_SIDE || height > MAX_SIDE {
        Err(format!(
            "{width}×{height} pixels, over the {MAX_SIDE} a side the viewer takes"
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_of(width: u32, height: u32, colour: png::ColorType, data: &[u8]) -> Image {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, width, height);
            encoder.set_color(colour);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().unwrap();
            writer.write_image_data(data).unwrap();
        }
        Image {
            name: "test".into(),
            mime_type: "image/png".into(),
            bytes,
        }
    }

    #[test]
    fn png_of_every_colour_type_becomes_rgba_rows_top_first() {
        let rgb = png_of(2, 1, png::ColorType::Rgb, &[255, 0, 0, 0, 0, 255]);
        assert_eq!(decode(&rgb).unwrap().rgba, [255, 0, 0, 255, 0, 0, 255, 255]);
        let grey = png_of(1, 2, png::ColorType::GrayscaleAlpha, &[10, 20, 30, 40]);
        let pixels = decode(&grey).unwrap();
        assert_eq!((pixels.width, pixels.height), (1, 2));
        assert_eq!(pixels.rgba, [10, 10, 10, 20, 30, 30, 30, 40]);
    }

    #[test]
    fn broken_images_are_refused_with_a_reason() {
        let mut truncated = png_of(4, 4, png::ColorType::Rgba, &[7; 64]);
        truncated.bytes.truncate(40);
        assert!(decode(&truncated).unwrap_err().starts_with("PNG"));
        let jpeg = Image {
            name: "j".into(),
            mime_type: "image/jpeg".into(),
            bytes: vec![0xff, 0xd8, 0xff, 0xe0, 0, 2],
        };
        assert!(decode(&jpeg).unwrap_err().starts_with("JPEG"));
    }
}
