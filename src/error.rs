//! One error type for the library parts. Each variant is a kind of failure a caller can tell
//! apart (and a test can match on); every one is printed as the single line of spec §8 by
//! `main`, as `personviewer: {error}`.

use std::fmt;
use std::path::{Path, PathBuf};

use ash::vk;

/// What went wrong, with where it went wrong.
#[derive(Debug)]
pub enum Error {
    /// An input file's contents are malformed: `FILE:LINE: message`.
    Parse {
        file: PathBuf,
        line: usize,
        message: String,
    },
    /// An input file could not be opened or read, or is unusable as a whole (an empty mesh, a
    /// skeleton that cannot be fitted into the mesh): `FILE: message`.
    Input { file: PathBuf, message: String },
    /// An output file could not be written (or would break a limit of its format):
    /// `FILE: message`. Nothing half-written is left behind.
    Output { file: PathBuf, message: String },
    /// The command line asks for something the program does not do.
    Usage(String),
    /// There is no Vulkan device (or loader, or layer) to draw with; the message names the
    /// package that provides one.
    NoDevice(String),
    /// A Vulkan call failed: what was being done, and Vulkan's result.
    Vulkan {
        action: &'static str,
        result: vk::Result,
    },
    /// GPU memory could not be had for what was being made.
    Allocation { what: String, message: String },
    /// The window system failed (no window, no handle, the event loop).
    Window(String),
    /// The weights of spec §4 cannot be solved for this mesh and skeleton.
    Rig(String),
}

impl Error {
    pub fn parse(file: &Path, line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            file: file.to_path_buf(),
            line,
            message: message.into(),
        }
    }

    /// An input file that cannot be opened or read.
    pub fn io(file: &Path, err: &std::io::Error) -> Self {
        Error::Input {
            file: file.to_path_buf(),
            message: describe_io(err),
        }
    }

    /// An input file that is unusable as a whole.
    pub fn input(file: &Path, message: impl Into<String>) -> Self {
        Error::Input {
            file: file.to_path_buf(),
            message: message.into(),
        }
    }

    /// An output file that cannot be written.
    pub fn output(file: &Path, message: impl Into<String>) -> Self {
        Error::Output {
            file: file.to_path_buf(),
            message: message.into(),
        }
    }

    /// An output file whose writing failed with an I/O error: `cannot write: why`.
    pub fn output_io(file: &Path, err: &std::io::Error) -> Self {
        Error::output(file, format!("cannot write: {}", describe_io(err)))
    }

    /// Which Vulkan call failed, for `map_err`: `.map_err(Error::vulkan("creating the device"))`.
    pub fn vulkan(action: &'static str) -> impl FnOnce(vk::Result) -> Error {
        move |result| Error::Vulkan { action, result }
    }
}

/// A Vulkan result without the action is still better than a panic; `Error::vulkan` names it.
impl From<vk::Result> for Error {
    fn from(result: vk::Result) -> Self {
        Error::Vulkan {
            action: "a Vulkan call",
            result,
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
            Error::Input { file, message } | Error::Output { file, message } => {
                write!(f, "{}: {}", file.display(), message)
            }
            Error::Usage(message)
            | Error::NoDevice(message)
            | Error::Window(message)
            | Error::Rig(message) => f.write_str(message),
            Error::Vulkan { action, result } => write!(f, "Vulkan: {action} failed: {result}"),
            Error::Allocation { what, message } => {
                write!(f, "Vulkan: allocating {what} failed: {message}")
            }
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;
