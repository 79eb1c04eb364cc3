//! The bytes of a glTF's buffers and images: the GLB's BIN chunk, `data:` URIs (base64), or
//! files beside the glTF.

use std::path::{Path, PathBuf};

use base64::Engine;

use crate::error::{Error, Result};

/// Every buffer's bytes: the GLB's BIN chunk, a data URI or a file beside the glTF, each at
/// least as long as its `byteLength`.
pub(super) fn load_buffers(
    document: &::gltf::Document,
    mut blob: Option<Vec<u8>>,
    base: &Path,
    path: &Path,
) -> Result<Vec<Vec<u8>>> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let data = match buffer.source() {
            ::gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                Error::input(
                    path,
                    format!(
                        "buffer {} has no uri, so it is the GLB's BIN chunk, but the file has none",
                        buffer.index()
                    ),
                )
            })?,
            ::gltf::buffer::Source::Uri(uri) => {
                read_uri(uri, base, path, &format!("buffer {}", buffer.index()))?.0
            }
        };
        if data.len() < buffer.length() {
            return Err(Error::input(
                path,
                format!(
                    "buffer {} holds {} bytes, but its byteLength says {} (truncated?)",
                    buffer.index(),
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// The bytes a URI names — a `data:` URI's, or a file's beside the glTF — and the MIME type a
/// data URI states.
pub(super) fn read_uri(
    uri: &str,
    base: &Path,
    path: &Path,
    what: &str,
) -> Result<(Vec<u8>, Option<String>)> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, data) = rest
            .split_once(',')
            .ok_or_else(|| Error::input(path, format!("{what}: a data URI without a comma")))?;
        let Some(mime) = header.strip_suffix(";base64") else {
            return Err(Error::input(
                path,
                format!("{what}: expected a base64 data URI, found \"data:{header},…\""),
            ));
        };
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(data.trim_end())
            .map_err(|e| Error::input(path, format!("{what}: its data URI is not base64: {e}")))?;
        return Ok((bytes, Some(mime.to_string())));
    }
    if uri.contains("://") {
        return Err(Error::input(
            path,
            format!("{what}: the URI {uri} is not a file beside the glTF"),
        ));
    }
    let file = base.join(percent_decoded(uri));
    let bytes = std::fs::read(&file).map_err(|e| {
        Error::input(
            path,
            format!(
                "{what}: cannot read {}: {}",
                file.display(),
                crate::error::describe_io(&e)
            ),
        )
    })?;
    Ok((bytes, None))
}

/// A relative URI's path with its `%XX` escapes decoded.
pub(super) fn percent_decoded(uri: &str) -> PathBuf {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}
