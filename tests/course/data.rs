//! Where the course files are: `../shared/data` beside the repository (spec §10).

use std::path::PathBuf;

/// The folder of the course files.
pub const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data");
pub const MESH_TINY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/person-tiny.obj"
);
pub const MESH_SMALL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/person-small.obj"
);
pub const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/rundive.bvh");

/// The course file `name`.
pub fn data(name: &str) -> PathBuf {
    PathBuf::from(DATA).join(name)
}
