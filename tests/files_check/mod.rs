//! `--write` end to end, checked file by file (spec §5): the seven files, their formats to the
//! character, and bit-identical read-back of meshout.obj and motionout.bvh. Used by
//! `write_files.rs` on the project's own figure and by the course suite on the course meshes.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::Path;
use std::process::Command;

use crate::common::{section5_files_sorted, TempDir, SECTION5_FILES};
use personviewer::io::bvh::read_bvh;
use personviewer::io::obj::read_obj;

/// Runs `personviewer MESH MOTION --write --out-dir DIR`; returns its stdout.
pub fn write_files(mesh: &Path, motion: &Path, dir: &Path) -> String {
    let output = Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .arg(mesh)
        .arg(motion)
        .args(["--write", "--out-dir"])
        .arg(dir)
        .output()
        .expect("run personviewer");
    assert!(
        output.status.success(),
        "--write failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("utf-8 stdout")
}

/// A float as §5 prints it: the shortest text that reads back to the same f64, Rust's `{}`
/// for 0 and 1e-4 ≤ |x| < 1e16 (and `inf`), Rust's `{:e}` otherwise.
pub fn section5_text(value: f64) -> String {
    if value == 0.0 || !value.is_finite() || (1e-4..1e16).contains(&value.abs()) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// Reads `text` as a float and checks it is in §5's form.
pub fn check_float(text: &str, what: &str) -> f64 {
    let value: f64 = text
        .parse()
        .unwrap_or_else(|_| panic!("{what}: '{text}' is not a number"));
    let expected = section5_text(value);
    assert_eq!(
        expected, text,
        "{what}: '{text}' is not in §5's shortest round-trip form"
    );
    value
}

/// `--write` of `mesh` + `motion` (`vertex_count` vertices, `bone_count` bones): the seven
/// files of §5 listed in order and nothing else left, each in its format to the character,
/// and meshout.obj and motionout.bvh reading back to the input bit for bit.
pub fn check_files(mesh: &Path, motion: &Path, vertex_count: usize, bone_count: usize) {
    let mesh_name = mesh
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let temp = TempDir::new(&mesh_name);
    let dir = temp.0.clone();
    let listed = write_files(mesh, motion, &dir);
    let names = SECTION5_FILES;
    let listed: Vec<&str> = listed.lines().collect();
    let expected: Vec<String> = names
        .iter()
        .map(|n| dir.join(n).display().to_string())
        .collect();
    assert_eq!(listed, expected, "stdout lists the seven files in order");
    assert_eq!(
        temp.entries(),
        section5_files_sorted(),
        "exactly the seven files, no temporary left"
    );

    let read = |name: &str| std::fs::read_to_string(dir.join(name)).expect(name);
    for name in ["S.out", "C.out"] {
        let text = read(name);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), vertex_count, "{name}: one line per vertex");
        assert!(
            text.ends_with('\n') && !text.contains('\r'),
            "{name}: LF line ends"
        );
        for (k, line) in lines.iter().enumerate() {
            let fields: Vec<&str> = line.split(' ').collect();
            assert_eq!(
                fields[0],
                (k + 1).to_string(),
                "{name}: line {} starts with its vertex number",
                k + 1
            );
            let bones: Vec<usize> = fields[1..]
                .iter()
                .map(|b| b.parse().expect("bone number"))
                .collect();
            assert!(
                bones.windows(2).all(|w| w[0] < w[1]),
                "{name} line {}: bones ascending",
                k + 1
            );
            assert!(
                bones.iter().all(|&b| (1..=bone_count).contains(&b)),
                "{name} line {}: bones 1..={bone_count}",
                k + 1
            );
            if name == "S.out" {
                assert!(
                    !bones.is_empty(),
                    "S.out line {}: every vertex has a closest bone",
                    k + 1
                );
            }
        }
    }
    let h = read("h.out");
    for (k, line) in h.lines().enumerate() {
        let (i, value) = line.split_once(' ').expect("h.out: 'i h'");
        assert_eq!(i, (k + 1).to_string());
        let value = check_float(value, "h.out");
        assert!(value >= 0.0, "h.out line {}: h ≥ 0", k + 1);
    }
    assert_eq!(h.lines().count(), vertex_count);
    let l = read("L.out");
    assert_eq!(l.lines().count(), vertex_count);
    for (k, line) in l.lines().enumerate() {
        let mut fields = line.split(' ');
        assert_eq!(fields.next(), Some((k + 1).to_string().as_str()));
        let mut last = 0;
        for pair in fields {
            let inner = pair
                .strip_prefix('(')
                .and_then(|p| p.strip_suffix(')'))
                .unwrap_or_else(|| panic!("L.out line {}: '{pair}' is not (k,v)", k + 1));
            let (col, value) = inner.split_once(',').expect("(k,v)");
            let col: usize = col.parse().expect("column");
            assert!(col > last, "L.out line {}: columns ascending", k + 1);
            last = col;
            check_float(value, "L.out");
        }
    }
    let w = read("W.out");
    assert_eq!(w.lines().count(), vertex_count);
    for (k, line) in w.lines().enumerate() {
        let fields: Vec<&str> = line.split(' ').collect();
        assert_eq!(
            fields.len(),
            1 + bone_count,
            "W.out line {}: i and {bone_count} weights",
            k + 1
        );
        assert_eq!(fields[0], (k + 1).to_string());
        let sum: f64 = fields[1..].iter().map(|f| check_float(f, "W.out")).sum();
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "W.out line {}: weights sum to {sum}",
            k + 1
        );
    }
    // C.out lines of the blind pieces are bare, with h = 0 (§4).
    let c = read("C.out");
    for (c_line, h_line) in c.lines().zip(h.lines()) {
        if !c_line.contains(' ') {
            assert!(
                h_line.ends_with(" 0"),
                "a bare C line ({c_line}) goes with h = 0, found '{h_line}'"
            );
        }
    }

    // meshout.obj and motionout.bvh read back to the same data, bit for bit.
    let original = read_obj(mesh).expect("input");
    let written = read_obj(&dir.join("meshout.obj")).expect("meshout.obj reads");
    let bits = |m: &personviewer::model::mesh::ObjMesh| -> Vec<u64> {
        m.positions
            .iter()
            .chain(&m.normals)
            .flat_map(|p| p.to_array())
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(
        bits(&written),
        bits(&original),
        "meshout.obj positions/normals differ in some bit"
    );
    assert_eq!(
        written.corners, original.corners,
        "meshout.obj faces differ"
    );
    assert_eq!(written.face_start, original.face_start);
    let motion = read_bvh(motion).expect("input");
    let written = read_bvh(&dir.join("motionout.bvh")).expect("motionout.bvh reads");
    assert_eq!(
        written, motion,
        "motionout.bvh reads back to a different skeleton or motion"
    );
    let motion_bits: Vec<u64> = motion.motion.iter().map(|v| v.to_bits()).collect();
    let written_bits: Vec<u64> = written.motion.iter().map(|v| v.to_bits()).collect();
    assert_eq!(
        written_bits, motion_bits,
        "motion values must be bit-identical (−0 included)"
    );
    assert_eq!(written.frame_time.to_bits(), motion.frame_time.to_bits());
}
