//! One error type for the library parts: every failure a user can cause names the file and,
//! for parse errors, the line (SPEC §8). `main` prints it as `personviewer: {error}`.

use std::fmt;
use std::path::{Path, PathBuf};

/// What went wrong, with where it went wrong.
#[derive(Debug)]
pub enum Error {
    /// A file's contents are malformed: `FILE:LINE: message`.
    Parse {
        file: PathBuf,
        line: usize,
        message: String,
    },
    /// A file could not be opened, read or written: `FILE: message`.
    Io { file: PathBuf, message: String },
    /// Anything else the user can fix (bad option, no Vulkan device, …).
    Usage(String),
}

impl Error {
    pub fn parse(file: &Path, line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            file: file.to_path_buf(),
            line,
            message: message.into(),
        }
    }

    pub fn io(file: &Path, err: &std::io::Error) -> Self {
        Error::Io {
            file: file.to_path_buf(),
            message: describe_io(err),
        }
    }

    pub fn io_msg(file: &Path, message: impl Into<String>) -> Self {
        Error::Io {
            file: file.to_path_buf(),
            message: message.into(),
        }
    }
}

/// `std::io::Error`'s text without the trailing "(os error N)".
pub fn describe_io(err: &std::io::Error) -> String {
    let text = err.to_string();
    match text.find(" (os error") {
        Some(cut) => text[..cut].to_string(),
        None => text,
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parse {
                file,
                line,
                message,
            } => write!(f, "{}:{}: {}", file.display(), line, message),
            Error::Io { file, message } => write!(f, "{}: {}", file.display(), message),
            Error::Usage(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;
