//! `--write` end to end on the course data (spec §5): the seven files of person-tiny and
//! person-small (1030 and 3561 vertices, 37 bones) in their formats to the character, and the
//! first line of person-tiny's h.out, which §5 quotes. tests/write_files.rs checks the same on
//! the project's own figure.

use std::path::Path;

use crate::common::TempDir;
use crate::data::{data, MESH_TINY, MOTION};
use crate::files_check::{check_files, write_files};

#[test]
fn person_tiny_files_follow_section_5() {
    check_files(&data("person-tiny.obj"), Path::new(MOTION), 1030, 37);
}

#[test]
fn person_small_files_follow_section_5() {
    check_files(&data("person-small.obj"), Path::new(MOTION), 3561, 37);
}

#[test]
fn h_out_starts_with_the_values_the_spec_shows() {
    // spec §5 quotes 5.841255391913258: person-tiny's first vertex.
    let dir = TempDir::new("h-example");
    write_files(Path::new(MESH_TINY), Path::new(MOTION), &dir.0);
    let h = std::fs::read_to_string(dir.0.join("h.out")).unwrap();
    assert_eq!(h.lines().next(), Some("1 5.841255391913258"));
}
