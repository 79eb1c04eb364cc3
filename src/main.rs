//! `personviewer MESH.obj MOTION.bvh [options]`: see `--help` and the README. Everything is
//! in the library; this prints its error as the one line of spec §8, exit status 2.

use std::process::ExitCode;

fn main() -> ExitCode {
    match personviewer::app::run(std::env::args().skip(1)) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("personviewer: {err}");
            ExitCode::from(2)
        }
    }
}
