//! Shared pieces of the two text readers: reading a whole file with a size limit and a clear
//! message for every way it can fail, splitting lines (LF or CRLF), and strict numbers.

use std::path::Path;

use crate::error::{describe_io, Error, Result};

/// The largest input file we read (README "Limits"). Both readers hold the file in memory once,
/// so this bounds what a file can make us allocate before its contents are checked.
pub const MAX_FILE_BYTES: u64 = 2 << 30;

/// How much is read at a time; each piece is checked for NUL bytes as it arrives, so binary
/// garbage (or a sparse 1 GiB file of zeros) is rejected after one piece, not after all of it.
const READ_CHUNK_BYTES: usize = 1 << 20;

/// Reads a whole text file: it must exist, be a regular file, be at most [`MAX_FILE_BYTES`],
/// and be UTF-8 without NUL bytes (binary garbage is reported at the line it starts on).
pub fn read_text_file(path: &Path) -> Result<String> {
    use std::io::Read as _;
    let cannot_read =
        |e: std::io::Error| Error::io_msg(path, format!("cannot read: {}", describe_io(&e)));
    let metadata = std::fs::metadata(path).map_err(cannot_read)?;
    if metadata.is_dir() {
        return Err(Error::io_msg(path, "is a directory, expected a file"));
    }
    let too_big = |size: u64| {
        Error::io_msg(
            path,
            format!("file is {size} bytes, more than the limit of {MAX_FILE_BYTES} bytes"),
        )
    };
    if metadata.len() > MAX_FILE_BYTES {
        return Err(too_big(metadata.len()));
    }
    let file = std::fs::File::open(path).map_err(cannot_read)?;
    // `take` enforces the limit even where the size on record is wrong (pipes, /proc files).
    let mut reader = file.take(MAX_FILE_BYTES + 1);
    // Sized from the file's length, up to 64 MiB, so that a small file is read without a
    // reallocation; a large one grows as its pieces arrive and are checked (a sparse file of
    // zeros claiming a GiB must not get a GiB before its first piece is found to be binary).
    let expected = metadata.len() as usize;
    let mut bytes = Vec::with_capacity(expected.min(64 << 20) + 1);
    loop {
        let start = bytes.len();
        let piece = if start < expected {
            READ_CHUNK_BYTES.min(expected - start + 1)
        } else {
            READ_CHUNK_BYTES
        };
        bytes.resize(start + piece, 0);
        let got = loop {
            match reader.read(&mut bytes[start..]) {
                Ok(n) => break n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(cannot_read(e)),
            }
        };
        bytes.truncate(start + got);
        if got == 0 {
            break;
        }
        if bytes[start..].contains(&0) {
            // Not text: stop reading; `text_from_bytes` names the line of the first NUL.
            return text_from_bytes(path, bytes);
        }
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(too_big(bytes.len() as u64));
        }
    }
    text_from_bytes(path, bytes)
}

/// Checks that `bytes` are text and makes a String of them.
pub fn text_from_bytes(path: &Path, bytes: Vec<u8>) -> Result<String> {
    if let Some(nul) = bytes.iter().position(|&b| b == 0) {
        let line = 1 + bytes[..nul].iter().filter(|&&b| b == b'\n').count();
        return Err(Error::parse(
            path,
            line,
            "expected text, found binary data (a NUL byte)",
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let bad = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..bad].iter().filter(|&&b| b == b'\n').count();
        Error::parse(path, line, "expected text, found bytes that are not UTF-8")
    })
}

/// The lines of `text` with their 1-based numbers, a trailing `\r` removed.
pub fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split('\n')
        .enumerate()
        .map(|(k, line)| (k + 1, line.strip_suffix('\r').unwrap_or(line)))
}

/// The largest coordinate magnitude accepted for mesh vertices and skeleton offsets (README
/// "Limits"). The rig squares distances (h = 1/d², SPEC §4): past about 1e154 they overflow
/// to infinity, h becomes 0 everywhere and W silently 0. 1e100 leaves room for sums of
/// offsets down a deep skeleton.
pub const MAX_COORDINATE: f64 = 1e100;

/// `value` (a coordinate read on `line`) if its magnitude is at most [`MAX_COORDINATE`].
pub fn check_coordinate(path: &Path, line: usize, what: &str, value: f64) -> Result<f64> {
    if value.abs() <= MAX_COORDINATE {
        Ok(value)
    } else {
        Err(Error::parse(
            path,
            line,
            format!("expected {what} within ±{MAX_COORDINATE:e} (distances are squared in f64), found {value:e}"),
        ))
    }
}

/// A finite decimal number; `nan`, `inf` and anything that is not a number are errors.
pub fn parse_finite(path: &Path, line: usize, field: &str) -> Result<f64> {
    match field.parse::<f64>() {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err(Error::parse(
            path,
            line,
            format!("expected a finite number, found '{}'", printable(field)),
        )),
        Err(_) => Err(Error::parse(
            path,
            line,
            format!("expected a number, found '{}'", printable(field)),
        )),
    }
}

/// A field as it may appear in a one-line message: at most 32 characters, no control codes.
pub fn printable(field: &str) -> String {
    let mut out: String = field
        .chars()
        .take(32)
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    if field.chars().count() > 32 {
        out.push('…');
    }
    out
}
