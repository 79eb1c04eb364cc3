//! `make-figure [DIR]`: writes the default figure (`figure.obj`, `figure.bvh`) into DIR
//! (default `assets`), the files the README's run command shows (spec §10). The figure is made
//! by [`personviewer::figure::generate`]; `tests/default_figure.rs` checks that the committed
//! files are exactly what it makes, so rerun this after changing it.
//!
//! `make-figure --pieces DIR` writes `DIR/figure-pieces.obj` instead: the figure with hidden
//! joint balls and caps, eyes and a jacket as pieces of their own
//! ([`personviewer::figure::pieces`]; it moves with `assets/figure.bvh`), the character of
//! `docs/weights.md`'s pictures.

use std::path::PathBuf;
use std::process::ExitCode;

use personviewer::error::Error;
use personviewer::export::outputs::write_atomically;
use personviewer::figure::generate;
use personviewer::figure::pieces::{character, Pieces};
use personviewer::io::bvh::write_bvh_text;
use personviewer::io::obj::write_obj_text;

const USAGE: &str = "usage: make-figure [DIR]: writes the default figure, DIR/figure.obj and \
    DIR/figure.bvh (DIR defaults to 'assets'); make-figure --pieces DIR: writes \
    DIR/figure-pieces.obj, the figure with hidden joint pieces, eyes and a jacket";

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("make-figure: {err}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<ExitCode, Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = match args.as_slice() {
        [] => PathBuf::from("assets"),
        [flag] if flag == "--help" || flag == "-h" => {
            println!("{USAGE}");
            return Ok(ExitCode::SUCCESS);
        }
        [flag, dir] if flag == "--pieces" => {
            let (mesh, _, _) = character(Pieces::ALL);
            let path = PathBuf::from(dir).join("figure-pieces.obj");
            write_atomically(&path, write_obj_text(&mesh).as_bytes())?;
            println!("{}", path.display());
            return Ok(ExitCode::SUCCESS);
        }
        [flag] if flag == "--pieces" => {
            return Err(Error::Usage(format!("--pieces needs a DIR ({USAGE})")));
        }
        [flag, ..] if flag.starts_with('-') => {
            return Err(Error::Usage(format!("unknown option '{flag}' ({USAGE})")));
        }
        [dir] => PathBuf::from(dir),
        _ => return Err(Error::Usage(format!("expected at most one DIR ({USAGE})"))),
    };
    let (mesh, bvh) = generate();
    for (name, text) in [
        ("figure.obj", write_obj_text(&mesh)),
        ("figure.bvh", write_bvh_text(&bvh)),
    ] {
        let path = dir.join(name);
        write_atomically(&path, text.as_bytes())?;
        println!("{}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
