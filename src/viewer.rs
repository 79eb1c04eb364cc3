//! The viewer window (SPEC §6).

use std::process::ExitCode;

use crate::cli::Config;
use crate::error::{Error, Result};
use crate::scene::Scene;

pub fn run_viewer(_config: &Config, _scene: &Scene) -> Result<ExitCode> {
    Err(Error::Usage("the window is not built yet".into()))
}
