//! Per-frame skinning time (`Skinning::skin_into`, positions and normals, f32, all cores) for
//! meshes of about 10 000, 100 000 and 1 000 000 vertices and the three methods, each next to
//! a copy of the same number of output bytes measured in the same run (the machine's
//! streaming bandwidth for that size).
//!
//! The meshes are person-small rigged to rundive (our own rig; without `../shared/data`, the
//! default figure, benches/data), then subdivided here: every
//! triangle cut into n² by splitting each edge into n (vertices on shared edges shared), the
//! positions, normals and rows of W interpolated barycentrically at the new vertices. Skinning
//! does not look at faces, so only the vertices are made.
//!
//! `cargo bench --bench skinning [-- FRAMES [N...]]`: FRAMES motion frames spread over rundive
//! (default 40), on the meshes of edge splits N (default 2 5 17 for person-small, 1 4 13 for
//! the figure), timed one after another, methods and copies interleaved frame by frame so
//! that all see the same machine; medians reported.

use std::collections::HashMap;
use std::hint::black_box;
use std::time::Instant;

use glam::{DMat4, DVec3};
use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::skinning::Vertex;
use personviewer::skinning::{SkinMethod, Skinning};
use rayon::prelude::*;

mod data;

/// The vertex counts aimed at: edge splits 2, 5 and 17 give about 14 000, 88 000 and
/// 1 010 000 vertices from person-small.
const TARGETS: [f64; 3] = [1e4, 1e5, 1e6];

/// Warm-up calls of each kernel before timing (page faults, caches, thread pool).
const WARM_UP: usize = 3;

/// The vertices of `scene`'s mesh with every triangle split into n² (n ≥ 1).
struct Subdivided {
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    /// Dense column-major W over the new vertices.
    weights: Vec<f64>,
}

fn subdivide(scene: &Scene, n: usize) -> Subdivided {
    let v = scene.mesh.positions.len();
    let b = scene.rig.bone_count;
    // New vertices as barycentric combinations (vertex, weight) of the original ones.
    let mut recipes: Vec<[(u32, f64); 3]> = (0..v as u32)
        .map(|i| [(i, 1.0), (i, 0.0), (i, 0.0)])
        .collect();
    let mut edge_start: HashMap<(u32, u32), u32> = HashMap::new();
    let mut edge_points = |recipes: &mut Vec<[(u32, f64); 3]>, a: u32, c: u32| -> u32 {
        let key = (a.min(c), a.max(c));
        *edge_start.entry(key).or_insert_with(|| {
            let start = recipes.len() as u32;
            for t in 1..n {
                let s = t as f64 / n as f64;
                recipes.push([(key.0, 1.0 - s), (key.1, s), (key.0, 0.0)]);
            }
            start
        })
    };
    for &[a, c, d] in &scene.triangles {
        // The edges' points are made once, shared by both triangles along them.
        edge_points(&mut recipes, a, c);
        edge_points(&mut recipes, c, d);
        edge_points(&mut recipes, d, a);
        for i in 1..n {
            for j in 1..n - i {
                let k = n - i - j;
                let (fi, fj, fk) = (i as f64, j as f64, k as f64);
                let nf = n as f64;
                recipes.push([(a, fi / nf), (c, fj / nf), (d, fk / nf)]);
            }
        }
    }
    let count = recipes.len();
    let positions: Vec<DVec3> = recipes
        .par_iter()
        .map(|r| {
            r.iter()
                .map(|&(i, w)| w * scene.mesh.positions[i as usize])
                .sum()
        })
        .collect();
    let normals: Vec<DVec3> = recipes
        .par_iter()
        .map(|r| {
            r.iter()
                .map(|&(i, w)| w * scene.rest_normals[i as usize])
                .sum::<DVec3>()
                .normalize_or(DVec3::Y)
        })
        .collect();
    let mut weights = vec![0.0; count * b];
    weights
        .par_chunks_mut(count)
        .enumerate()
        .for_each(|(j, column)| {
            for (slot, r) in column.iter_mut().zip(&recipes) {
                *slot = r
                    .iter()
                    .map(|&(i, w)| w * scene.rig.weight(i as usize, j))
                    .sum();
            }
        });
    Subdivided {
        positions,
        normals,
        weights,
    }
}

fn median(samples: &mut [f64]) -> f64 {
    samples.sort_by(f64::total_cmp);
    let m = samples.len() / 2;
    if samples.len() % 2 == 1 {
        samples[m]
    } else {
        0.5 * (samples[m - 1] + samples[m])
    }
}

fn time_ms(f: impl FnOnce()) -> f64 {
    let started = Instant::now();
    f();
    started.elapsed().as_secs_f64() * 1e3
}

/// Copies `from` into `to` on all cores, in chunks as the skinning writes its output.
fn parallel_copy(from: &[Vertex], to: &mut [Vertex]) {
    to.par_chunks_mut(4096)
        .zip(from.par_chunks(4096))
        .for_each(|(t, f)| t.copy_from_slice(f));
}

/// Copies `from` into `to` on all cores in 96 KiB pieces.
fn parallel_copy_bytes(from: &[u8], to: &mut [u8]) {
    to.par_chunks_mut(96 << 10)
        .zip(from.par_chunks(96 << 10))
        .for_each(|(t, f)| t.copy_from_slice(f));
}

fn main() {
    // Numbers after the bench name: FRAMES, then optionally the edge splits to run.
    let numbers: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let frame_count = numbers.first().copied().unwrap_or(40).max(1);
    println!("{}", data::describe());
    let input = data::main_input();
    let scene = load_scene(&input.mesh, &input.motion, &Reporter { quiet: true })
        .expect("the mesh and motion load and rig");
    let subdivisions: Vec<usize> = if numbers.len() > 1 {
        numbers[1..].iter().map(|&n| n.max(1)).collect()
    } else {
        let v = scene.mesh.vertex_count();
        TARGETS
            .map(|target| data::splits_for(v, target) as usize)
            .to_vec()
    };
    let frames: Vec<usize> = (0..frame_count)
        .map(|k| k * scene.bvh.frame_count / frame_count)
        .collect();
    let transforms: Vec<Vec<DMat4>> = frames
        .iter()
        .map(|&f| scene.skeleton.bone_transforms_at(&scene.bvh, Some(f)))
        .collect();
    println!(
        "skinning bench: {} ({} vertices) subdivided, {}, {} frames per kernel, {} threads",
        input.name,
        scene.mesh.positions.len(),
        input.motion_name,
        frame_count,
        rayon::current_num_threads()
    );
    println!();
    println!("| vertices | weights/vertex | B sets | kernels | copy 1 thread | copy all threads | copy of b's bytes | b | B | D | b / copy | b / copy of b's bytes | B / b | D / b |");
    println!("| ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for n in subdivisions {
        let mesh = subdivide(&scene, n);
        let skinning = Skinning::from_weights(
            &mesh.positions,
            &mesh.normals,
            &mesh.weights,
            scene.rig.bone_count,
        );
        drop(mesh.weights);
        let v = skinning.vertex_count();
        let source: Vec<Vertex> = mesh
            .positions
            .iter()
            .zip(&mesh.normals)
            .map(|(p, n)| Vertex {
                position: p.as_vec3().into(),
                normal: n.as_vec3().into(),
            })
            .collect();
        let mut out = vec![Vertex::default(); v];
        let kernels = skinning.kernels_available();
        // The bytes `b` moves per frame on the fastest kernels (reads and writes), and a copy
        // that moves as many: half of them read, half written.
        let linear_bytes = skinning.streamed_bytes(SkinMethod::Linear);
        let traffic_source = vec![1u8; linear_bytes / 2];
        let mut traffic_target = vec![0u8; linear_bytes / 2];
        for _ in 0..WARM_UP {
            out.copy_from_slice(&source);
            parallel_copy(&source, &mut out);
            parallel_copy_bytes(&traffic_source, &mut traffic_target);
            for &k in &kernels {
                for method in SkinMethod::ALL {
                    skinning.skin_into_with(k, method, &transforms[0], &mut out);
                }
            }
        }
        // Samples: copy 1 thread, copy all threads, traffic copy, then kernels × methods,
        // interleaved frame by frame.
        let mut samples: Vec<Vec<f64>> = vec![Vec::new(); 3 + 3 * kernels.len()];
        for t in &transforms {
            samples[0].push(time_ms(|| out.copy_from_slice(black_box(&source))));
            black_box(&out);
            samples[1].push(time_ms(|| parallel_copy(black_box(&source), &mut out)));
            black_box(&out);
            samples[2].push(time_ms(|| {
                parallel_copy_bytes(black_box(&traffic_source), &mut traffic_target)
            }));
            black_box(&traffic_target);
            for (kk, &k) in kernels.iter().enumerate() {
                for (m, method) in SkinMethod::ALL.into_iter().enumerate() {
                    samples[3 + 3 * kk + m]
                        .push(time_ms(|| skinning.skin_into_with(k, method, t, &mut out)));
                    black_box(&out);
                }
            }
        }
        let medians: Vec<f64> = samples.iter_mut().map(|s| median(s)).collect();
        let (copy1, copy, traffic) = (medians[0], medians[1], medians[2]);
        for (kk, &k) in kernels.iter().enumerate().rev() {
            let [linear, spherical, dual] = [0, 1, 2].map(|m| medians[3 + 3 * kk + m]);
            println!(
                "| {} | {:.2} | {} | {:?} | {:.3} ms | {:.3} ms | {:.3} ms ({:.1} B/vertex) | {:.3} ms | {:.3} ms | {:.3} ms | {:.2} | {:.2} | {:.2} | {:.2} |",
                v,
                skinning.influence_count() as f64 / v as f64,
                skinning.spherical_set_count(),
                k,
                copy1,
                copy,
                traffic,
                linear_bytes as f64 / v as f64,
                linear,
                spherical,
                dual,
                linear / copy,
                linear / traffic,
                spherical / linear,
                dual / linear
            );
        }
    }
    println!();
    println!(
        "medians over {frame_count} frames; copy = {} bytes per vertex (one output Vertex) read and written",
        std::mem::size_of::<Vertex>()
    );
}
