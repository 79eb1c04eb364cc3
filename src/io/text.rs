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
        |e: std::io::Error| Error::input(path, format!("cannot read: {}", describe_io(&e)));
    let metadata = std::fs::metadata(path).map_err(cannot_read)?;
    if metadata.is_dir() {
        return Err(Error::input(path, "is a directory, expected a file"));
    }
    let too_big = |size: u64| {
        Error::input(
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
        // `read_to_end` reads straight into the spare capacity: no zeros written first (a
        // last 1 MiB piece of zeros for the read that finds the end would be most of the
        // page faults of reading a small file).
        let got = (&mut reader)
            .take(READ_CHUNK_BYTES as u64)
            .read_to_end(&mut bytes)
            .map_err(cannot_read)?;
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
    // Every chunk was searched for a NUL as it came in.
    utf8_text(path, bytes)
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
    utf8_text(path, bytes)
}

/// `bytes`, which hold no NUL, as a String, or the line of the first byte that is not UTF-8.
fn utf8_text(path: &Path, bytes: Vec<u8>) -> Result<String> {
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
/// "Limits"). The rig squares distances (h = 1/d², spec §4): past about 1e154 they overflow
/// to infinity, h becomes 0 everywhere and W silently 0. 1e100 leaves room for sums of
/// offsets down a deep skeleton.
pub const MAX_COORDINATE: f64 = 1e100;

/// Where a reader is: the file and the line. A reader carries one of these and makes its
/// errors from it (`FILE:LINE: message`, spec §8), instead of passing the path into every
/// helper.
#[derive(Clone, Copy, Debug)]
pub struct Place<'a> {
    pub path: &'a Path,
    pub line: usize,
}

impl<'a> Place<'a> {
    pub fn new(path: &'a Path, line: usize) -> Place<'a> {
        Place { path, line }
    }

    /// The same file at another line.
    pub fn at(self, line: usize) -> Place<'a> {
        Place { line, ..self }
    }

    /// An error at this place.
    pub fn error(self, message: impl Into<String>) -> Error {
        Error::parse(self.path, self.line, message)
    }

    /// A finite decimal number; `nan`, `inf` and anything that is not a number are errors.
    pub fn number(self, field: &str) -> Result<f64> {
        if let Some(value) = parse_short_decimal(field.as_bytes()) {
            return Ok(value);
        }
        match field.parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(value),
            Ok(_) => Err(self.error(format!(
                "expected a finite number, found '{}'",
                printable(field)
            ))),
            Err(_) => Err(self.error(format!("expected a number, found '{}'", printable(field)))),
        }
    }

    /// `value` (a coordinate, `what` in the message) if its magnitude is at most
    /// [`MAX_COORDINATE`].
    pub fn coordinate(self, what: &str, value: f64) -> Result<f64> {
        if value.abs() <= MAX_COORDINATE {
            Ok(value)
        } else {
            Err(self.error(format!(
                "expected {what} within ±{MAX_COORDINATE:e} (distances are squared in f64), found {value:e}"
            )))
        }
    }
}

/// `[+-]digits[.digits]` with a significand below 2^53 and at most 22 digits after the
/// point, the form of nearly every number in a mesh or motion file: exactly what
/// `str::parse::<f64>` gives, faster. The significand and 10^k are both exact in f64, so
/// their quotient, rounded once, is the correctly rounded value of the decimal (Clinger's
/// fast path), which is what `str::parse` returns too. Anything else (exponents, long
/// significands, `inf`, errors) is None and goes to `str::parse`.
fn parse_short_decimal(text: &[u8]) -> Option<f64> {
    const POWERS: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    let (negative, digits) = match text.first()? {
        b'-' => (true, &text[1..]),
        b'+' => (false, &text[1..]),
        _ => (false, text),
    };
    let mut significand = 0u64;
    let mut count = 0;
    let mut after_point = None;
    for (k, &c) in digits.iter().enumerate() {
        match c {
            b'0'..=b'9' => {
                // 19 digits cannot overflow u64; more are left to str::parse.
                count += 1;
                if count > 19 {
                    return None;
                }
                significand = significand * 10 + u64::from(c - b'0');
            }
            b'.' if after_point.is_none() && k > 0 => after_point = Some(k + 1),
            _ => return None,
        }
    }
    let scale = match after_point {
        // Digits on both sides of the point: `1.` and `.5` go to str::parse.
        Some(first) if first < digits.len() => digits.len() - first,
        Some(_) => return None,
        None if count > 0 => 0,
        None => return None,
    };
    if significand > 1 << 53 || scale >= POWERS.len() {
        return None;
    }
    let value = significand as f64 / POWERS[scale];
    Some(if negative { -value } else { value })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Our fast path, where it answers, must be `str::parse` bit for bit.
    fn same_as_std(text: &str) {
        if let Some(ours) = parse_short_decimal(text.as_bytes()) {
            let std: f64 = text.parse().unwrap_or_else(|_| {
                panic!("'{text}' accepted by the fast path, not by str::parse")
            });
            assert_eq!(
                ours.to_bits(),
                std.to_bits(),
                "'{text}': {ours} against {std}"
            );
        }
    }

    #[test]
    fn short_decimals_read_as_str_parse_reads_them() {
        for text in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.000",
            "1",
            "-1",
            "+1.5",
            "0.1",
            "0.385287",
            "6.349597",
            "-3.140541",
            "9007199254740992",
            "9007199254740993",
            "900719925474099.3",
            "0.0000000000000000000001",
            "0.00000000000000000000001",
            "1234567890123456789",
            "12345678901234567890",
            "1.",
            ".5",
            "-.5",
            "1e5",
            "1.5e-3",
            "inf",
            "nan",
            "-",
            "+",
            "",
            "1.2.3",
            "1-2",
            "0x10",
            " 1",
            "1 ",
        ] {
            same_as_std(text);
        }
        assert_eq!(parse_short_decimal(b"0.385287"), Some(0.385287));
        assert_eq!(
            parse_short_decimal(b"1e5"),
            None,
            "exponents go to str::parse"
        );
    }

    #[test]
    fn random_short_decimals_read_as_str_parse_reads_them() {
        // Up to 20 digits with the point anywhere, both signs: the fast path's limits
        // (2^53, 22 digits after the point, 19 digits) crossed from both sides.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut answered = 0;
        for _ in 0..300_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let length = 1 + (state % 20) as usize;
            let mut text = String::new();
            match (state >> 8) % 3 {
                0 => text.push('-'),
                1 => text.push('+'),
                _ => {}
            }
            let mut digits = state >> 16;
            for _ in 0..length {
                text.push(char::from(b'0' + (digits % 10) as u8));
                digits = (digits / 10) ^ digits.rotate_left(7);
            }
            let point = (state >> 40) as usize % (length + 1);
            if point > 0 && point < length {
                let at = text.len() - point;
                text.insert(at, '.');
            }
            same_as_std(&text);
            answered += usize::from(parse_short_decimal(text.as_bytes()).is_some());
        }
        assert!(
            answered > 100_000,
            "the fast path answered only {answered} of 300 000"
        );
    }
}
