//! Bad input never panics (spec §8): every case of the corpus in `tests/corpus/` runs
//! the real binary with `--write --out-dir <fresh empty directory>` and must exit with status 2,
//! print exactly one line on stderr — the one `tests/corpus/cases.txt` expects — and leave the
//! output directory empty. The binary runs with the corpus directory as its current directory
//! and relative file names, so the messages are stable.
//!
//! Cases that cannot be files in the repository (a sparse 1 GiB file, a file past the size
//! limit, an unreadable file, a skeleton nested too deep) are built here in temporary
//! directories.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{section5_files_sorted, TempDir, CORPUS};

/// Runs the binary in `cwd` with `args` plus `--write --out-dir OUT` (OUT a fresh directory),
/// and returns its output and the names of whatever it left in OUT.
fn run_with_write(cwd: &Path, args: &[&str], shell_prefix: Option<&str>) -> (Output, Vec<String>) {
    let (output, out_dir) = write_into(cwd, args, shell_prefix);
    (output, out_dir.entries())
}

/// [`run_with_write`], returning OUT itself.
fn write_into(cwd: &Path, args: &[&str], shell_prefix: Option<&str>) -> (Output, TempDir) {
    let out_dir = TempDir::new("bad_input-out");
    let binary = env!("CARGO_BIN_EXE_personviewer");
    let output = match shell_prefix {
        // `ulimit` needs a shell; the binary is exec'd so the limit applies to it alone.
        Some(prefix) => {
            let mut script = format!("{prefix}; exec \"$0\"");
            for k in 0..args.len() + 3 {
                script.push_str(&format!(" \"${}\"", k + 1));
            }
            Command::new("sh")
                .arg("-c")
                .arg(script)
                .arg(binary)
                .args(args)
                .arg("--write")
                .arg("--out-dir")
                .arg(&out_dir.0)
                .current_dir(cwd)
                .output()
        }
        None => Command::new(binary)
            .args(args)
            .arg("--write")
            .arg("--out-dir")
            .arg(&out_dir.0)
            .current_dir(cwd)
            .output(),
    }
    .expect("run personviewer");
    (output, out_dir)
}

/// What is wrong with one failing run, or `None` when it behaved: status 2, exactly the
/// expected line on stderr, no panic, nothing written.
fn check_failure(
    args: &[&str],
    output: &Output,
    left: &[String],
    expected: &str,
) -> Option<String> {
    let stderr = String::from_utf8_lossy(&output.stderr);
    let mut problems = Vec::new();
    if output.status.code() != Some(2) {
        problems.push(format!(
            "exit status {:?}, expected 2",
            output.status.code()
        ));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        problems.push("it panicked".to_string());
    }
    if stderr != format!("{expected}\n") {
        problems.push(format!(
            "stderr was {stderr:?}, expected exactly {expected:?} and a newline"
        ));
    }
    if !left.is_empty() {
        problems.push(format!(
            "it left {left:?} in the output directory, expected nothing"
        ));
    }
    if problems.is_empty() {
        None
    } else {
        Some(format!(
            "personviewer {}: {}",
            args.join(" "),
            problems.join("; ")
        ))
    }
}

/// The cases of `cases.txt`: `MESH MOTION => expected line`, `#` comments, blank lines.
fn corpus_cases() -> Vec<(Vec<String>, String)> {
    let table =
        std::fs::read_to_string(Path::new(CORPUS).join("cases.txt")).expect("read cases.txt");
    table
        .lines()
        .filter(|line| !line.trim().is_empty() && !line.starts_with('#'))
        .map(|line| {
            let (args, expected) = line
                .split_once(" => ")
                .unwrap_or_else(|| panic!("cases.txt: expected 'ARGS => LINE', found {line:?}"));
            (
                args.split_whitespace().map(str::to_string).collect(),
                expected.to_string(),
            )
        })
        .collect()
}

#[test]
fn every_corpus_case_exits_2_with_its_one_line_and_writes_nothing() {
    let cases = corpus_cases();
    assert!(
        cases.len() >= 40,
        "the corpus should hold at least 40 cases, found {}",
        cases.len()
    );
    let mut failures = Vec::new();
    for (args, expected) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        for file in &args {
            // A case must name real corpus files, except the ones about missing paths.
            let exists = Path::new(CORPUS).join(file).exists();
            let meant_missing = file.starts_with("missing") || file.contains(".obj/");
            assert!(
                exists || meant_missing,
                "cases.txt names {file}, which is not in tests/corpus"
            );
        }
        let (output, left) = run_with_write(Path::new(CORPUS), &args, None);
        failures.extend(check_failure(&args, &output, &left, expected));
    }
    assert!(
        failures.is_empty(),
        "{} of {} corpus cases misbehaved:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn every_corpus_file_is_used_by_a_case() {
    let cases = corpus_cases();
    let used: Vec<&str> = cases
        .iter()
        .flat_map(|(args, _)| args.iter().map(String::as_str))
        .collect();
    let mut unused = Vec::new();
    for sub in ["obj", "bvh", "gltf", "fbx"] {
        for entry in std::fs::read_dir(Path::new(CORPUS).join(sub)).expect("read corpus dir") {
            let name = format!(
                "{sub}/{}",
                entry.expect("entry").file_name().to_string_lossy()
            );
            // outside-mesh.bvh is the warning case below, ok.glb, ok.gltf and ok.fbx the
            // valid characters the cases vary, not failures.
            let valid = [
                "bvh/outside-mesh.bvh",
                "gltf/ok.glb",
                "gltf/ok.gltf",
                "fbx/ok.fbx",
            ];
            if !used.contains(&name.as_str()) && !valid.contains(&name.as_str()) {
                unused.push(name);
            }
        }
    }
    assert!(
        unused.is_empty(),
        "corpus files with no line in cases.txt: {unused:?}"
    );
}

#[test]
fn skeleton_outside_the_mesh_is_a_warning_and_the_files_are_still_written() {
    let (output, left) =
        run_with_write(Path::new(CORPUS), &["ok.obj", "bvh/outside-mesh.bvh"], None);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(0),
        "a skeleton outside the mesh should only warn; stderr: {stderr}"
    );
    assert_eq!(
        stderr,
        "personviewer: warning: bvh/outside-mesh.bvh: 2 of the skeleton's 2 joints lie outside the mesh, \
         so the weights will mean little; --fit places the skeleton inside the mesh (spec §13)\n",
        "expected exactly the warning line on stderr"
    );
    assert_eq!(
        left,
        section5_files_sorted(),
        "expected the seven §5 files and nothing else"
    );
}

/// `mesh ok.bvh --write` in the corpus, which must exit 0 with §5's files and, for a
/// character, §15's one report line (nothing for the OBJ); the folder it wrote.
fn write_valid(mesh: &str) -> TempDir {
    let (output, out_dir) = write_into(Path::new(CORPUS), &[mesh, "ok.bvh"], None);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{mesh} is valid; stderr: {stderr}"
    );
    let report = match mesh {
        "ok.obj" => String::new(),
        _ => format!(
            "personviewer: {mesh}: 1 mesh, 8 vertices, 0 materials, 0 images, no skeleton of its own\n"
        ),
    };
    assert_eq!(stderr, report, "§15: the one report line");
    assert_eq!(out_dir.entries(), section5_files_sorted());
    out_dir
}

#[test]
fn the_corpus_characters_that_the_cases_vary_are_valid_and_rig_as_the_obj() {
    let obj_w = std::fs::read_to_string(write_valid("ok.obj").0.join("W.out")).expect("W.out");
    for mesh in ["gltf/ok.glb", "gltf/ok.gltf"] {
        let w = std::fs::read_to_string(write_valid(mesh).0.join("W.out")).expect("W.out");
        assert_eq!(w, obj_w, "{mesh}: the same box as ok.obj, the same weights");
    }
}

/// Each vertex of `dir`'s meshout.obj with its row of W.out, as text.
fn weights_by_position(dir: &Path) -> Vec<(String, Vec<f64>)> {
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).expect(name);
    let positions: Vec<String> = read("meshout.obj")
        .lines()
        .filter_map(|l| l.strip_prefix("v ").map(str::to_string))
        .collect();
    let rows: Vec<Vec<f64>> = read("W.out")
        .lines()
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|w| w.parse().expect("a weight"))
                .collect()
        })
        .collect();
    assert_eq!(positions.len(), rows.len(), "a row of W.out a vertex");
    let mut pairs: Vec<_> = positions.into_iter().zip(rows).collect();
    pairs.sort_by(|a, b| a.0.cmp(&b.0));
    pairs
}

#[test]
fn the_corpus_fbx_box_is_valid_and_rigs_as_the_obj() {
    // position-nan.fbx is this file with one coordinate NaN (scripts/make_corpus_fbx.py).
    let (fbx_dir, obj_dir) = (write_valid("fbx/ok.fbx"), write_valid("ok.obj"));
    // The FBX reader numbers vertices as its polygons first name them (§15), so the rows are
    // compared vertex by vertex at the same position; the sums of L then run in another order.
    let (fbx, obj) = (
        weights_by_position(&fbx_dir.0),
        weights_by_position(&obj_dir.0),
    );
    assert_eq!(
        fbx.iter().map(|p| &p.0).collect::<Vec<_>>(),
        obj.iter().map(|p| &p.0).collect::<Vec<_>>(),
        "the FBX box has ok.obj's eight corners, in metres"
    );
    for ((at, a), (_, b)) in fbx.iter().zip(&obj) {
        let off = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            off < 1e-12,
            "vertex at {at}: FBX weights {a:?}, OBJ's {b:?}"
        );
    }
}

#[test]
fn a_sparse_1_gib_file_is_rejected_at_line_1_without_reading_it_all() {
    let dir = TempDir::new("bad_input-sparse");
    let file = std::fs::File::create(dir.0.join("big.obj")).expect("create big.obj");
    // All NUL bytes and no disk blocks: a 1 GiB hole.
    file.set_len(1 << 30).expect("make big.obj 1 GiB long");
    drop(file);
    std::fs::copy(Path::new(CORPUS).join("ok.bvh"), dir.0.join("ok.bvh")).expect("copy ok.bvh");
    // 256 MiB of address space: reading the whole GiB first would fail to allocate and abort.
    let args = ["big.obj", "ok.bvh"];
    let (output, left) = run_with_write(&dir.0, &args, Some("ulimit -v 262144"));
    let expected = "personviewer: big.obj:1: expected text, found binary data (a NUL byte)";
    if let Some(problem) = check_failure(&args, &output, &left, expected) {
        panic!("{problem}");
    }
}

#[test]
fn a_file_over_the_size_limit_is_refused_before_reading() {
    let dir = TempDir::new("bad_input-limit");
    let size = personviewer::io::text::MAX_FILE_BYTES + 1;
    let file = std::fs::File::create(dir.0.join("huge.bvh")).expect("create huge.bvh");
    file.set_len(size).expect("make huge.bvh sparse");
    drop(file);
    std::fs::copy(Path::new(CORPUS).join("ok.obj"), dir.0.join("ok.obj")).expect("copy ok.obj");
    let args = ["ok.obj", "huge.bvh"];
    let (output, left) = run_with_write(&dir.0, &args, Some("ulimit -v 262144"));
    let expected = format!(
        "personviewer: huge.bvh: file is {size} bytes, more than the limit of {} bytes",
        personviewer::io::text::MAX_FILE_BYTES
    );
    if let Some(problem) = check_failure(&args, &output, &left, &expected) {
        panic!("{problem}");
    }
}

#[test]
fn four_billion_frames_with_one_row_allocates_nothing_for_them() {
    // Reserving for 4e9 rows of 9 values would be 288 GB; under 256 MiB of address space the
    // program must still get to its message.
    let args = ["ok.obj", "bvh/frames-huge.bvh"];
    let (output, left) = run_with_write(Path::new(CORPUS), &args, Some("ulimit -v 262144"));
    let expected = "personviewer: bvh/frames-huge.bvh:19: the header says 4000000000 frames, but the file ends after 1";
    if let Some(problem) = check_failure(&args, &output, &left, expected) {
        panic!("{problem}");
    }
}

#[test]
fn a_skeleton_nested_deeper_than_the_limit_is_an_error_not_a_stack_overflow() {
    let dir = TempDir::new("bad_input-deep");
    let depth = 5000;
    let mut text = String::from("HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\n");
    for k in 1..depth {
        text.push_str(&format!("JOINT j{k}\n{{\nOFFSET 0 0 0\n"));
    }
    text.push_str(&"}\n".repeat(depth));
    text.push_str("MOTION\nFrames: 0\nFrame Time: 0.01\n");
    std::fs::write(dir.0.join("deep.bvh"), text).expect("write deep.bvh");
    std::fs::copy(Path::new(CORPUS).join("ok.obj"), dir.0.join("ok.obj")).expect("copy ok.obj");
    let args = ["ok.obj", "deep.bvh"];
    let (output, left) = run_with_write(&dir.0, &args, None);
    // JOINT j1001 starts on line 2 + 3 · 1001.
    let expected = "personviewer: deep.bvh:3005: joints nested more than 1000 deep";
    if let Some(problem) = check_failure(&args, &output, &left, expected) {
        panic!("{problem}");
    }
}

#[test]
fn an_unreadable_file_says_why() {
    // /proc/self/mem exists and opens, but reading at offset 0 (unmapped) fails with EIO: an
    // unreadable file even for root, for whom chmod 000 changes nothing.
    let args = ["/proc/self/mem", "ok.bvh"];
    let (output, left) = run_with_write(Path::new(CORPUS), &args, None);
    let expected = "personviewer: /proc/self/mem: cannot read: Input/output error";
    if let Some(problem) = check_failure(&args, &output, &left, expected) {
        panic!("{problem}");
    }

    // chmod 000, where it works (not as root).
    let dir = TempDir::new("bad_input-unreadable");
    let locked = dir.0.join("locked.obj");
    std::fs::copy(Path::new(CORPUS).join("ok.obj"), &locked).expect("copy ok.obj");
    std::fs::copy(Path::new(CORPUS).join("ok.bvh"), dir.0.join("ok.bvh")).expect("copy ok.bvh");
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).expect("chmod 000");
    if std::fs::read(&locked).is_ok() {
        eprintln!("running as root: chmod 000 does not stop reading; checked /proc/self/mem only");
        return;
    }
    let args = ["locked.obj", "ok.bvh"];
    let (output, left) = run_with_write(&dir.0, &args, None);
    let expected = "personviewer: locked.obj: cannot read: Permission denied";
    if let Some(problem) = check_failure(&args, &output, &left, expected) {
        panic!("{problem}");
    }
}
