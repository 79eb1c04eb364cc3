//! `make-figure [DIR]`: writes the default figure (`figure.obj`, `figure.bvh`) into DIR
//! (default `assets`), the files the README's run command shows (spec §10). The figure is made
//! by [`personviewer::figure::generate`]; `tests/default_figure.rs` checks that the committed
//! files are exactly what it makes, so rerun this after changing it.

use std::path::PathBuf;
use std::process::ExitCode;

use personviewer::error::Error;
use personviewer::export::outputs::write_atomically;
use personviewer::figure::generate;
use personviewer::io::bvh::write_bvh_text;
use personviewer::io::obj::write_obj_text;

const USAGE: &str = "usage: make-figure [DIR]: writes the default figure, DIR/figure.obj and \
    DIR/figure.bvh (DIR defaults to 'assets')";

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
        [flag] if flag.starts_with('-') => {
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
