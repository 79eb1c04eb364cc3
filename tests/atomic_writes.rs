//! Writing never leaves a half-written file (SPEC §5, §8; issue 5): a write that fails halfway
//! keeps the old file intact and leaves no temporary file; a write into a missing directory,
//! or into a "directory" that is a regular file, says which file and why. (Tests run as root
//! here, where a read-only directory does not stop writes, so those two stand in for it; the
//! read-only case is checked too where the permissions hold.)

use std::io::Write as _;
use std::path::Path;
use std::process::Command;

use personviewer::export::outputs::{write_atomically, write_atomically_with, OUTPUT_FILES};

mod common;
use common::{section5_files_sorted, sorted_entries, TempDir, CORPUS};

#[test]
fn a_write_that_fails_halfway_keeps_the_old_file_and_leaves_no_temporary() {
    let dir = TempDir::new("atomic_writes-halfway");
    let path = dir.0.join("W.out");
    std::fs::write(&path, "1 0.5 0.5\n2 1 0\n").expect("write the old W.out");
    let new_text = "1 0.25 0.75\n2 0 1\n".repeat(1000);
    let err = write_atomically_with(&path, |file| {
        // Half the new contents reach the disk, then the disk is "full".
        file.write_all(&new_text.as_bytes()[..new_text.len() / 2])?;
        file.flush()?;
        Err(std::io::Error::other("No space left on device"))
    })
    .expect_err("a failing fill must make the write fail");
    assert_eq!(
        err.to_string(),
        format!("{}: cannot write: No space left on device", path.display()),
        "the error should name the file and why"
    );
    assert_eq!(
        std::fs::read_to_string(&path).expect("W.out still readable"),
        "1 0.5 0.5\n2 1 0\n",
        "the old W.out must be intact, not truncated or half-new"
    );
    assert_eq!(
        dir.entries(),
        ["W.out"],
        "no temporary file may be left behind"
    );
}

#[test]
fn a_write_that_fails_halfway_where_there_was_no_file_leaves_nothing() {
    let dir = TempDir::new("atomic_writes-nothing");
    let path = dir.0.join("S.out");
    let err = write_atomically_with(&path, |file| {
        file.write_all(b"1 1\n2 ")?;
        Err(std::io::Error::other("interrupted"))
    });
    assert!(err.is_err(), "a failing fill must make the write fail");
    assert!(
        dir.entries().is_empty(),
        "expected no S.out and no temporary, found {:?}",
        dir.entries()
    );
}

#[test]
fn a_successful_write_replaces_the_file_whole_and_leaves_no_temporary() {
    let dir = TempDir::new("atomic_writes-success");
    let path = dir.0.join("h.out");
    std::fs::write(&path, "old contents, longer than the new ones\n").expect("write old h.out");
    write_atomically(&path, b"1 4\n").expect("write h.out");
    assert_eq!(std::fs::read_to_string(&path).expect("read h.out"), "1 4\n");
    assert_eq!(
        dir.entries(),
        ["h.out"],
        "no temporary file may be left behind"
    );
}

#[test]
fn writing_into_a_missing_directory_names_the_file_and_why() {
    let dir = TempDir::new("atomic_writes-missing");
    let path = dir.0.join("no-such-dir").join("L.out");
    let err = write_atomically(&path, b"1\n").expect_err("the directory does not exist");
    assert_eq!(
        err.to_string(),
        format!(
            "{}: cannot write: directory {} does not exist",
            path.display(),
            dir.0.join("no-such-dir").display()
        )
    );
    assert!(
        dir.entries().is_empty(),
        "nothing may be created, found {:?}",
        dir.entries()
    );
}

fn run_write(cwd: &Path, out_dir: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .args(["ok.obj", "ok.bvh", "--write", "--out-dir", out_dir])
        .current_dir(cwd)
        .output()
        .expect("run personviewer")
}

#[test]
fn write_into_a_missing_or_non_directory_out_dir_exits_2_naming_the_file() {
    for (out_dir, expected) in [
        (
            "out/nested",
            "personviewer: out/nested/meshout.obj: cannot write: directory out/nested does not exist\n",
        ),
        (
            "ok.obj",
            "personviewer: ok.obj/meshout.obj: cannot write: ok.obj is not a directory\n",
        ),
    ] {
        let dir = TempDir::new("atomic_writes-cli-bad-dir");
        for name in ["ok.obj", "ok.bvh"] {
            std::fs::copy(Path::new(CORPUS).join(name), dir.0.join(name))
                .expect("copy corpus file");
        }
        let output = run_write(&dir.0, out_dir);
        assert_eq!(
            output.status.code(),
            Some(2),
            "--out-dir {out_dir}: a failed write exits with status 2"
        );
        assert_eq!(String::from_utf8_lossy(&output.stderr), expected);
        assert_eq!(
            dir.entries(),
            ["ok.bvh", "ok.obj"],
            "--out-dir {out_dir}: nothing may be created"
        );
    }
}

#[test]
fn a_failure_midway_through_the_seven_files_leaves_the_rest_untouched() {
    // S.out is a directory: renaming a file over it fails (EISDIR), as a file the user cannot
    // replace would. The two files before it are complete, S.out is as it was, nothing after
    // it is written, and no temporary file is left.
    let dir = TempDir::new("atomic_writes-cli-midway");
    for name in ["ok.obj", "ok.bvh"] {
        std::fs::copy(Path::new(CORPUS).join(name), dir.0.join(name)).expect("copy corpus file");
    }
    std::fs::create_dir_all(dir.0.join("out/S.out")).expect("make S.out a directory");
    // Old versions of the files after S.out: they must come through untouched.
    let later = ["C.out", "h.out", "L.out", "W.out"];
    for name in later {
        std::fs::write(dir.0.join("out").join(name), format!("old {name}\n")).expect("old file");
    }
    let output = run_write(&dir.0, "out");
    assert_eq!(
        output.status.code(),
        Some(2),
        "a failed write exits with status 2"
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.starts_with("personviewer: out/S.out: cannot write: ")
            && stderr.lines().count() == 1,
        "expected one line naming out/S.out, found {stderr:?}"
    );
    assert_eq!(
        sorted_entries(&dir.0.join("out")),
        section5_files_sorted(),
        "the files before S.out written, the old ones after it still there, no temporary"
    );
    for name in later {
        assert_eq!(
            std::fs::read_to_string(dir.0.join("out").join(name)).expect("old file"),
            format!("old {name}\n"),
            "{name} comes after the failing S.out and must be as it was"
        );
    }
    assert!(
        std::fs::read_dir(dir.0.join("out/S.out"))
            .expect("S.out is still a directory")
            .next()
            .is_none(),
        "S.out is as it was: an empty directory"
    );
    assert_eq!(OUTPUT_FILES[..3], ["meshout.obj", "motionout.bvh", "S.out"]);
    // The ones written are whole: they read back.
    personviewer::io::obj::read_obj(&dir.0.join("out/meshout.obj"))
        .expect("meshout.obj is complete");
    personviewer::io::bvh::read_bvh(&dir.0.join("out/motionout.bvh"))
        .expect("motionout.bvh is complete");
}

#[test]
fn writing_into_a_read_only_directory_fails_where_permissions_hold() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = TempDir::new("atomic_writes-readonly");
    let locked = dir.0.join("locked");
    std::fs::create_dir(&locked).expect("make the directory");
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).expect("chmod 555");
    let probe = locked.join("probe");
    if std::fs::write(&probe, b"").is_ok() {
        // Root ignores directory permissions; the two tests above cover the message.
        eprintln!("running as root: a read-only directory does not stop writes; not checked");
        let _ = std::fs::remove_file(&probe);
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        return;
    }
    let path = locked.join("W.out");
    let err = write_atomically(&path, b"1 1\n").expect_err("the directory is read-only");
    assert_eq!(
        err.to_string(),
        format!("{}: cannot write: Permission denied", path.display())
    );
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).expect("chmod");
}
