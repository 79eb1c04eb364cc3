//! What the benches run on: the course files person-small.obj and rundive.bvh when
//! `../shared/data` holds them (the numbers in BENCHMARKS.md were made on them), otherwise the
//! project's default figure (`assets/`), so that `cargo bench` runs on a fresh clone with
//! nothing beside it (spec §10). Each bench says which it used.
#![allow(dead_code)] // each bench uses its own subset

use std::path::{Path, PathBuf};

/// The course files' folder, beside the repository.
const COURSE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data");
const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// A mesh and its motion, with the names the benches print.
pub struct Input {
    pub mesh: PathBuf,
    pub motion: PathBuf,
    /// `person-small`, `person-tiny` or `figure`.
    pub name: &'static str,
    /// `rundive` or `figure`.
    pub motion_name: &'static str,
}

/// Whether `../shared/data` holds the course files the benches use.
pub fn course_data() -> bool {
    ["person-tiny.obj", "person-small.obj", "rundive.bvh"]
        .iter()
        .all(|f| Path::new(COURSE).join(f).is_file())
}

fn course(name: &'static str) -> Input {
    Input {
        mesh: Path::new(COURSE).join(format!("{name}.obj")),
        motion: Path::new(COURSE).join("rundive.bvh"),
        name,
        motion_name: "rundive",
    }
}

pub fn figure() -> Input {
    Input {
        mesh: Path::new(ASSETS).join("figure.obj"),
        motion: Path::new(ASSETS).join("figure.bvh"),
        name: "figure",
        motion_name: "figure",
    }
}

/// The main input: person-small + rundive, or the default figure.
pub fn main_input() -> Input {
    if course_data() {
        course("person-small")
    } else {
        figure()
    }
}

/// The inputs of the `--write` rows: person-tiny and person-small, or the default figure.
pub fn end_to_end_inputs() -> Vec<Input> {
    if course_data() {
        vec![course("person-tiny"), course("person-small")]
    } else {
        vec![figure()]
    }
}

/// One line saying what the bench runs on.
pub fn describe() -> String {
    if course_data() {
        format!(
            "input: the course files in {COURSE} (person-small.obj, person-tiny.obj, rundive.bvh)"
        )
    } else {
        format!(
            "input: the default figure, {ASSETS}/figure.obj + figure.bvh ({COURSE} has no course \
             files; the numbers in BENCHMARKS.md are on person-small + rundive)"
        )
    }
}

/// The edge splits n that give about `target` vertices from a closed mesh of `vertices`
/// (splitting every edge into n makes about n² times as many): 17 for a million from
/// person-small's 3561, 13 from the figure's 5720.
pub fn splits_for(vertices: usize, target: f64) -> u32 {
    ((target / vertices as f64).sqrt().round() as u32).max(1)
}

/// The two edge splits whose meshes bracket `target` vertices: 5 and 6 for 100 000 from
/// person-small, 4 and 5 from the figure.
pub fn splits_around(vertices: usize, target: f64) -> (u32, u32) {
    let low = ((target / vertices as f64).sqrt().floor() as u32).max(1);
    (low, low + 1)
}
