//! What is checked before the gltf crate reads (spec §15, §8): the GLB's lengths, the
//! POSITION accessors its validation reads before checking them, every view and accessor
//! inside its data, and the types of the attributes that are read.

use std::path::Path;

use ::gltf::accessor::{DataType, Dimensions};

use crate::error::{Error, Result};

/// Every primitive's POSITION names an accessor: the gltf crate's validation reads that
/// accessor's bounds before it checks the index (and would panic on one out of range).
pub(super) fn check_position_accessors(
    json: &::gltf::json::Root,
) -> std::result::Result<(), String> {
    use ::gltf::json::validation::Checked;
    let count = json.accessors.len();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive
                .attributes
                .get(&Checked::Valid(::gltf::json::mesh::Semantic::Positions));
            if let Some(index) = position.filter(|i| i.value() >= count) {
                return Err(format!(
                    "inconsistent glTF: meshes[{m}].primitives[{p}].attributes.POSITION: accessor {} of {count}",
                    index.value()
                ));
            }
        }
    }
    Ok(())
}

/// Every image names its bytes as glTF asks (a bufferView with a mimeType, or a uri): the
/// gltf crate takes both for granted (and would panic on an image without them).
pub(super) fn check_images(json: &::gltf::json::Root) -> std::result::Result<(), String> {
    for (i, image) in json.images.iter().enumerate() {
        match (&image.buffer_view, &image.uri, &image.mime_type) {
            (Some(_), _, None) => {
                return Err(format!(
                    "inconsistent glTF: images[{i}] has a bufferView but no mimeType"
                ))
            }
            (None, None, _) => {
                return Err(format!(
                    "inconsistent glTF: images[{i}] has neither a bufferView nor a uri"
                ))
            }
            _ => {}
        }
    }
    Ok(())
}

/// How far a node matrix's last row may be from 0 0 0 1 (float noise of an exporter).
const LAST_ROW_TOLERANCE: f32 = 1e-6;

/// Every node matrix is an affine transform, its last row 0 0 0 1: glTF asks for a matrix that
/// is a translation, a rotation and a scale (the validator's NODE_MATRIX_NON_TRS), and one with
/// another last row is a projection, which would fling the nodes below it and the vertices
/// they skin across the number range.
pub(super) fn check_node_matrices(json: &::gltf::json::Root) -> std::result::Result<(), String> {
    for (n, node) in json.nodes.iter().enumerate() {
        let Some(m) = node.matrix else { continue };
        // Column-major: the last row is elements 3, 7, 11 and 15.
        let last = [m[3], m[7], m[11], m[15]];
        let off = last
            .iter()
            .zip([0.0, 0.0, 0.0, 1.0])
            .any(|(&x, want)| (x - want).abs() > LAST_ROW_TOLERANCE);
        if off {
            return Err(format!(
                "inconsistent glTF: nodes[{n}].matrix has the last row {} {} {} {}, where a translation, rotation and scale has 0 0 0 1",
                last[0], last[1], last[2], last[3]
            ));
        }
    }
    Ok(())
}

/// A GLB's header and chunk lengths against the file's (glTF 2.0 §4.4), so that a truncated
/// file is said to be one.
pub(super) fn check_glb_lengths(bytes: &[u8]) -> std::result::Result<(), String> {
    let word = |at: usize| -> Option<usize> {
        bytes
            .get(at..at + 4)
            .map(|w| u32::from_le_bytes(w.try_into().expect("four bytes")) as usize)
    };
    let total = word(8).ok_or("a GLB header of 12 bytes, found fewer (truncated)")?;
    if total < 12 {
        return Err(format!(
            "the GLB header says the file has {total} bytes, fewer than the header's own 12"
        ));
    }
    if total > bytes.len() {
        return Err(format!(
            "the GLB header says {total} bytes, but the file has {} (truncated)",
            bytes.len()
        ));
    }
    let mut at = 12;
    while at < total {
        let (true, Some(length)) = (at + 8 <= total, word(at)) else {
            return Err(format!(
                "a chunk header at byte {at} runs past the end of the GLB"
            ));
        };
        if length > total - at - 8 {
            return Err(format!(
                "the GLB chunk at byte {at} says {length} bytes, but only {} follow (truncated)",
                total - at - 8
            ));
        }
        at += 8 + length;
    }
    Ok(())
}

/// Every view inside its buffer and every accessor inside its view, so that no read of the
/// gltf crate's can go past the data; sparse accessors are refused (none of what is read here
/// uses them in the characters this reads).
pub(super) fn check_accessors(
    document: &::gltf::Document,
    buffers: &[Vec<u8>],
    path: &Path,
) -> Result<()> {
    let bad = |message: String| Err(Error::input(path, message));
    for view in document.views() {
        let end = view.offset().checked_add(view.length());
        let available = buffers[view.buffer().index()].len();
        if end.is_none_or(|end| end > available) {
            return bad(format!(
                "bufferView {} runs past the end of buffer {} ({} + {} bytes of {})",
                view.index(),
                view.buffer().index(),
                view.offset(),
                view.length(),
                available
            ));
        }
    }
    for accessor in document.accessors() {
        if accessor.sparse().is_some() {
            return bad(format!(
                "accessor {} is sparse, which personviewer does not read",
                accessor.index()
            ));
        }
        if accessor.count() == 0 {
            return bad(format!("accessor {} has count 0", accessor.index()));
        }
        let Some(view) = accessor.view() else {
            return bad(format!(
                "accessor {} has no bufferView (all zeros), which personviewer does not read",
                accessor.index()
            ));
        };
        let size = accessor.size();
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return bad(format!(
                "accessor {}: its bufferView's byteStride {stride} is below its element's {size} bytes",
                accessor.index()
            ));
        }
        let end = (accessor.count() - 1)
            .checked_mul(stride)
            .and_then(|s| s.checked_add(size))
            .and_then(|s| s.checked_add(accessor.offset()));
        if end.is_none_or(|end| end > view.length()) {
            return bad(format!(
                "accessor {} runs past the end of bufferView {} ({} elements of {} bytes from byte {}, in {})",
                accessor.index(),
                view.index(),
                accessor.count(),
                stride,
                accessor.offset(),
                view.length()
            ));
        }
    }
    Ok(())
}

/// Each attribute the reader reads is of a type glTF allows for it (the gltf crate's readers
/// take the type for granted: a SCALAR u16 read as POSITION would be read as garbage).
pub(super) fn check_attribute_types(
    primitive: &::gltf::Primitive,
    which: &str,
) -> std::result::Result<(), String> {
    use ::gltf::Semantic;
    use DataType::{F32, U16, U32, U8};
    for (semantic, accessor) in primitive.attributes() {
        let what = format!("{which}: {semantic:?}");
        match semantic {
            Semantic::Positions | Semantic::Normals => {
                expect_type(&accessor, &what, Dimensions::Vec3, &[F32], false)?
            }
            Semantic::TexCoords(_) => {
                expect_type(&accessor, &what, Dimensions::Vec2, &[F32, U8, U16], true)?
            }
            Semantic::Joints(_) => {
                expect_type(&accessor, &what, Dimensions::Vec4, &[U8, U16], false)?
            }
            Semantic::Weights(_) => {
                expect_type(&accessor, &what, Dimensions::Vec4, &[F32, U8, U16], true)?
            }
            _ => {}
        }
    }
    if let Some(indices) = primitive.indices() {
        expect_type(
            &indices,
            &format!("{which}: indices"),
            Dimensions::Scalar,
            &[U8, U16, U32],
            false,
        )?;
    }
    Ok(())
}

/// `accessor` has the dimensions and one of the component types given (integer types
/// normalised where `normalised_ints`, as glTF asks of UVs and weights stored as integers).
pub(super) fn expect_type(
    accessor: &::gltf::Accessor,
    what: &str,
    dimensions: Dimensions,
    types: &[DataType],
    normalised_ints: bool,
) -> std::result::Result<(), String> {
    let data_type = accessor.data_type();
    let normalised_right = !normalised_ints || data_type == DataType::F32 || accessor.normalized();
    if accessor.dimensions() != dimensions || !types.contains(&data_type) || !normalised_right {
        return Err(format!(
            "{what} is accessor {} of {:?} {:?}{}, expected {dimensions:?} of {}",
            accessor.index(),
            accessor.dimensions(),
            data_type,
            if accessor.normalized() {
                " (normalized)"
            } else {
                ""
            },
            types
                .iter()
                .map(|t| format!("{t:?}"))
                .collect::<Vec<_>>()
                .join(" or ")
        ));
    }
    Ok(())
}
