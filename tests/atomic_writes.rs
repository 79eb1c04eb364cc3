//! Writing never leaves a half-written file (spec §5, §8): a write that fails halfway keeps the
//! old file intact and leaves no temporary file; a write into a missing directory, into a
//! "directory" that is a regular file, into a full file system or into a read-only directory
//! says which file and why, exits with status 2 and leaves what was there as it was.
//!
//! The README has the tests run as root, where directory permissions do not stop writes: the
//! read-only directory is then written to by the program run as an unprivileged user
//! (`setpriv`), and the full file system is a small tmpfs mounted for the test (or, where
//! mounting is not allowed, `/dev/full` standing in for the files being written).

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
fn every_action_checks_its_directory_before_reading_or_rigging() {
    // The mesh named is not there: the directory's line comes first, so a mistyped --out-dir
    // or output path is said at once and not after a rig of seconds.
    let dir = TempDir::new("atomic_writes-cli-dir-first");
    std::fs::copy(Path::new(CORPUS).join("ok.bvh"), dir.0.join("ok.bvh")).expect("copy ok.bvh");
    for (action, written) in [
        (vec!["--write", "--out-dir", "gone"], "gone/meshout.obj"),
        (
            vec!["--render", "gone/f{}.png", "--frames", "0:1:1"],
            "gone/f{}.png",
        ),
        (
            vec!["--pose-out", "gone/p.obj", "--frame", "0"],
            "gone/p.obj",
        ),
        (vec!["--gltf", "gone/a.glb"], "gone/a.glb"),
    ] {
        let output = Command::new(env!("CARGO_BIN_EXE_personviewer"))
            .args(["absent.obj", "ok.bvh"])
            .args(&action)
            .current_dir(&dir.0)
            .output()
            .expect("run personviewer");
        assert_eq!(output.status.code(), Some(2), "{action:?}: exit status 2");
        assert_eq!(
            String::from_utf8_lossy(&output.stderr),
            format!("personviewer: {written}: cannot write: directory gone does not exist\n"),
            "{action:?}: the directory is named before the mesh is read"
        );
    }
    // A pattern with `{}` in its directory names a directory per frame: those are looked at
    // as each picture is written, so the mesh is read (and here found missing) first.
    let output = Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .args(["absent.obj", "ok.bvh", "--render", "gone{}/f.png"])
        .args(["--frames", "0:1:1"])
        .current_dir(&dir.0)
        .output()
        .expect("run personviewer");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.code() == Some(2) && stderr.starts_with("personviewer: absent.obj: "),
        "a directory per frame is not looked at before the read: {stderr}"
    );
    assert_eq!(dir.entries(), ["ok.bvh"], "nothing may be created");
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

/// A tmpfs of `kib` KiB mounted on a fresh directory, unmounted (and the directory removed)
/// when dropped. Mounting fails, with mount's message, where it is not allowed (not root, or
/// no CAP_SYS_ADMIN).
struct Tmpfs(TempDir);

impl Tmpfs {
    fn mount(name: &str, kib: u32) -> Result<Tmpfs, String> {
        let dir = TempDir::new(name);
        let output = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(&dir.0)
            .output()
            .map_err(|e| format!("mount does not run: {e}"))?;
        if output.status.success() {
            Ok(Tmpfs(dir))
        } else {
            Err(String::from_utf8_lossy(&output.stderr).trim().to_string())
        }
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0 .0).status();
    }
}

/// Fills the file system of `dir` to the last byte with one file, `dir/filler`.
fn fill_up(dir: &Path) {
    let mut filler = std::fs::File::create(dir.join("filler")).expect("create the filler");
    let block = vec![0x55u8; 4096];
    loop {
        if let Err(e) = filler.write_all(&block) {
            assert_eq!(
                e.raw_os_error(),
                Some(libc::ENOSPC),
                "filling the file system should end in ENOSPC, found {e}"
            );
            return;
        }
    }
}

/// The seven §5 files in `dir`, name and contents.
fn section5_contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    common::SECTION5_FILES
        .iter()
        .map(|name| {
            let bytes = std::fs::read(dir.join(name))
                .unwrap_or_else(|e| panic!("{name} in {}: {e}", dir.display()));
            (name.to_string(), bytes)
        })
        .collect()
}

#[test]
fn writing_into_a_full_file_system_exits_2_and_leaves_the_earlier_files_whole() {
    let dir = TempDir::new("atomic_writes-full");
    for name in ["ok.obj", "ok.bvh"] {
        std::fs::copy(Path::new(CORPUS).join(name), dir.0.join(name)).expect("copy corpus file");
    }
    let disk = match Tmpfs::mount("atomic_writes-full-tmpfs", 256) {
        Ok(disk) => disk,
        Err(why) => {
            eprintln!(
                "cannot mount a tmpfs ({why}): writing into /dev/full stands in for a full disk"
            );
            return writing_into_dev_full_fails_and_leaves_the_earlier_files_whole(&dir);
        }
    };
    let out = disk.0 .0.to_str().expect("a UTF-8 path");
    // The files of a first --write, then the disk filled: the second --write finds no room.
    let first = run_write(&dir.0, out);
    assert!(
        first.status.success(),
        "--write into the empty tmpfs: {}",
        String::from_utf8_lossy(&first.stderr)
    );
    let earlier = section5_contents(&disk.0 .0);
    fill_up(&disk.0 .0);
    let output = run_write(&dir.0, out);
    assert_eq!(
        output.status.code(),
        Some(2),
        "a write into a full file system exits with status 2; stderr: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&output.stderr),
        format!("personviewer: {out}/meshout.obj: cannot write: No space left on device\n"),
        "one line naming the first file and why"
    );
    assert!(output.stdout.is_empty(), "nothing is listed as written");
    let mut expected = common::section5_files_sorted();
    expected.push("filler".to_string());
    expected.sort();
    assert_eq!(
        disk.0.entries(),
        expected,
        "the earlier files and the filler, no temporary"
    );
    assert!(
        section5_contents(&disk.0 .0) == earlier,
        "every file of the first --write is as it was"
    );
}

/// Where no tmpfs can be mounted: each file's temporary is made a link to /dev/full (the
/// program names its temporaries `.NAME.PID.tmp`, and here it runs in this process), so that
/// every write fails as on a full disk.
fn writing_into_dev_full_fails_and_leaves_the_earlier_files_whole(dir: &TempDir) {
    use personviewer::app::scene::{load_scene, Reporter};
    use personviewer::export::outputs::write_outputs;
    let scene = load_scene(
        &dir.0.join("ok.obj"),
        &dir.0.join("ok.bvh"),
        &Reporter { quiet: true },
    )
    .expect("the corpus pair rigs");
    let out = dir.0.join("out");
    std::fs::create_dir(&out).expect("make the output directory");
    write_outputs(&out, &scene.mesh, &scene.bvh, &scene.rig).expect("a first write");
    let earlier = section5_contents(&out);
    for name in OUTPUT_FILES {
        let temporary = out.join(format!(".{name}.{}.tmp", std::process::id()));
        std::os::unix::fs::symlink("/dev/full", temporary).expect("link to /dev/full");
    }
    let err = write_outputs(&out, &scene.mesh, &scene.bvh, &scene.rig)
        .expect_err("writes into /dev/full fail");
    assert_eq!(
        err.to_string(),
        format!(
            "{}: cannot write: No space left on device",
            out.join("meshout.obj").display()
        ),
        "the error names the first file and why"
    );
    assert_eq!(
        sorted_entries(&out),
        section5_files_sorted(),
        "the earlier files, no temporary"
    );
    assert!(
        section5_contents(&out) == earlier,
        "every file of the first write is as it was"
    );
}

#[test]
fn writing_into_a_read_only_directory_exits_2_naming_the_file() {
    use std::os::unix::fs::PermissionsExt as _;
    // In the system's temporary directory, which every user can reach, with a copy of the
    // program: run as `nobody` (below), it must be able to get at both.
    let dir = std::env::temp_dir().join(format!("personviewer-readonly-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir(&dir).expect("make a temporary directory");
    let _cleanup = TempDir(dir.clone());
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).expect("chmod 755");
    let program = dir.join("personviewer");
    std::fs::copy(env!("CARGO_BIN_EXE_personviewer"), &program).expect("copy the program");
    for name in ["ok.obj", "ok.bvh"] {
        std::fs::copy(Path::new(CORPUS).join(name), dir.join(name)).expect("copy corpus file");
        std::fs::set_permissions(dir.join(name), std::fs::Permissions::from_mode(0o644))
            .expect("chmod 644");
    }
    let locked = dir.join("locked");
    std::fs::create_dir(&locked).expect("make the directory");
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).expect("chmod 555");
    // SAFETY: geteuid has no preconditions and only reads the process's credentials.
    let mut command = if unsafe { libc::geteuid() } == 0 {
        // Root writes into any directory: the program runs as the unprivileged user `nobody`.
        let mut as_nobody = Command::new("setpriv");
        as_nobody.args(["--reuid=65534", "--regid=65534", "--clear-groups"]);
        as_nobody.arg(&program);
        as_nobody
    } else {
        Command::new(&program)
    };
    let output = command
        .args(["ok.obj", "ok.bvh", "--write", "--out-dir", "locked"])
        .current_dir(&dir)
        .output()
        .expect("run personviewer");
    assert!(
        sorted_entries(&locked).is_empty(),
        "nothing may be created in the read-only directory"
    );
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    assert_eq!(
        output.status.code(),
        Some(2),
        "a write into a read-only directory exits with status 2; stderr: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&output.stderr),
        "personviewer: locked/meshout.obj: cannot write: Permission denied\n"
    );
}
