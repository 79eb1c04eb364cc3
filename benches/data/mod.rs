//! What the benches run on: the course files person-small.obj and rundive.bvh when
//! `../shared/data` holds them (the numbers in BENCHMARKS.md were made on them), otherwise the
//! project's default figure (`assets/`), so that `cargo bench` runs on a fresh clone with
//! nothing beside it (spec §10). Each bench says which it used.
#![allow(dead_code)] // each bench uses its own subset

use std::path::{Path, PathBuf};

use glam::DVec3;
use personviewer::model::mesh::{Corner, ObjMesh};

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

/// Splits every triangle into n² by dividing each edge into n parts; points on an edge are
/// shared by the triangles on both sides, so the pieces of the mesh stay the same.
pub fn subdivide(mesh: &ObjMesh, n: u32) -> ObjMesh {
    let mut positions = mesh.positions.clone();
    let mut edge_points: std::collections::HashMap<(u32, u32), u32> = Default::default();
    let mut corners = Vec::new();
    let mut face_start = vec![0u32];
    for [a, b, c] in mesh.triangles() {
        let corner = [a, b, c].map(|v| positions[v as usize]);
        // Grid point (i, j) of the triangle: barycentric (n − i − j, i, j)/n.
        let mut point = |i: u32, j: u32, positions: &mut Vec<DVec3>| -> u32 {
            let k = n - i - j;
            let mut on_edge = |u: u32, v: u32, t: u32, positions: &mut Vec<DVec3>| -> u32 {
                // t steps from u towards v; key the edge by its ordered ends.
                let (lo, hi, step) = if u < v { (u, v, t) } else { (v, u, n - t) };
                let key = (lo, hi);
                let base = *edge_points.entry(key).or_insert_with(|| {
                    let first = positions.len() as u32;
                    let (pl, ph) = (positions[lo as usize], positions[hi as usize]);
                    for s in 1..n {
                        positions.push(pl + (ph - pl) * (s as f64 / n as f64));
                    }
                    first
                });
                base + step - 1
            };
            match (i, j, k) {
                (0, 0, _) => a,
                (_, 0, 0) => b,
                (0, _, 0) => c,
                (_, 0, _) => on_edge(a, b, i, positions),
                (0, _, _) => on_edge(a, c, j, positions),
                (_, _, 0) => on_edge(b, c, j, positions),
                _ => {
                    positions.push(
                        (corner[0] * k as f64 + corner[1] * i as f64 + corner[2] * j as f64)
                            / n as f64,
                    );
                    positions.len() as u32 - 1
                }
            }
        };
        let mut grid = vec![vec![0u32; (n + 1) as usize]; (n + 1) as usize];
        for i in 0..=n {
            for j in 0..=n - i {
                grid[i as usize][j as usize] = point(i, j, &mut positions);
            }
        }
        let mut push = |t: [u32; 3]| {
            for v in t {
                corners.push(Corner {
                    v,
                    vt: None,
                    vn: None,
                });
            }
            face_start.push(corners.len() as u32);
        };
        for i in 0..n as usize {
            for j in 0..n as usize - i {
                push([grid[i][j], grid[i + 1][j], grid[i][j + 1]]);
                if i + j + 1 < n as usize {
                    push([grid[i + 1][j], grid[i + 1][j + 1], grid[i][j + 1]]);
                }
            }
        }
    }
    ObjMesh {
        positions,
        corners,
        face_start,
        ..Default::default()
    }
}
