//! `--weights` on person-small (spec §16): §4 leaves 16 of its vertices seeing only bones far
//! from them (past 10 % of the height beyond their closest), which `visible` says on stderr,
//! naming `--weights robust`; robust weights every vertex, rows summing to 1, and does not warn.

use std::process::Command;

use crate::common::TempDir;
use crate::data::{MESH_SMALL, MOTION};

fn run(weights: &str, dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_personviewer"))
        .args([MESH_SMALL, MOTION, "--write", "--out-dir"])
        .arg(dir)
        .args(["--weights", weights])
        .output()
        .expect("runs")
}

#[test]
fn person_small_visible_warns_of_16_far_visible_vertices_and_robust_weights_every_vertex() {
    let dir = TempDir::new("course-weights-robust");
    let visible = run("visible", &dir.0);
    assert!(visible.status.success());
    let stderr = String::from_utf8_lossy(&visible.stderr);
    assert!(
        stderr.lines().any(|l| l.starts_with(
            "personviewer: warning: 16 vertices can see no bone within 10 % of the figure's height"
        ) && l
            .ends_with("--weights robust binds them to the bones near them (spec §16)")),
        "§16: the warning, with how many, naming --weights robust; stderr: {stderr}"
    );
    let robust = run("robust", &dir.0);
    assert!(robust.status.success());
    let stderr = String::from_utf8_lossy(&robust.stderr);
    assert_eq!(stderr, "", "robust: no blind piece, no warning");
    let w = std::fs::read_to_string(dir.0.join("W.out")).expect("W.out");
    for line in w.lines() {
        let values: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse().expect("a weight"))
            .collect();
        let sum: f64 = values.iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "robust: every vertex weighted, its row summing to 1: {line}"
        );
    }
}
