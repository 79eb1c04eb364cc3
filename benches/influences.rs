//! The reduction to N joints a vertex of the glTF export (spec §12, `skinning::influences`):
//! how close it stays to the full weights, and what it costs.
//!
//! For each mesh (the default figure; person-tiny and person-small with rundive when
//! `../shared/data` has them) and N = 4 and 8, over every frame of the motion, the largest
//! distance (fraction of the figure's height) between linear blend skinning with the full
//! weights and with:
//! - the N heaviest joints renormalised (what a reader that drops the rest plays),
//! - the reduction with its settings (what `--gltf --influences N` writes),
//! - the reduction fitted on the first half of the frames only, measured on the second half
//!   (a motion it was not fitted on), beside the N heaviest on that half.
//!
//! Then the reduction's time (median of `RUNS`) beside the rig's on the main input.
//!
//! `cargo bench --bench influences [-- --sweep]`: `--sweep` also tries other regularisations
//! (μ) and subset limits and prints the same table for each.

use std::time::{Duration, Instant};

use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::model::motion::Bvh;
use personviewer::rig::rig;
use personviewer::skinning::influences::{figure_height, reduce, Reduced, Reduction};
use personviewer::skinning::{SkinMethod, Skinning};

mod data;

const RUNS: usize = 11;

/// The first `frames` frames of `bvh`.
fn first_frames(bvh: &Bvh, frames: usize) -> Bvh {
    let mut part = bvh.clone();
    part.frame_count = frames;
    part.motion.truncate(frames * bvh.channel_count);
    part
}

/// The largest distance over `frames` between `a` and `b` skinned linearly, over the height.
fn largest(scene: &Scene, a: &Skinning, b: &Skinning, frames: std::ops::Range<usize>) -> f64 {
    let height = figure_height(&scene.mesh.positions);
    let mut worst: f64 = 0.0;
    for f in frames {
        let bones = scene.skeleton.bone_transforms_at(&scene.bvh, Some(f));
        let pa = a.skin_positions_f64(SkinMethod::Linear, &bones);
        let pb = b.skin_positions_f64(SkinMethod::Linear, &bones);
        for (p, q) in pa.iter().zip(&pb) {
            worst = worst.max(p.distance(*q) / height);
        }
    }
    worst
}

/// W with each vertex's N heaviest joints renormalised, as dense bone weights (a joint's
/// weight on its first bone).
fn heaviest(scene: &Scene, n: usize) -> Skinning {
    let (v, b) = (scene.rig.vertex_count, scene.rig.bone_count);
    let bones = &scene.skeleton.bones;
    let mut weights = vec![0.0; v * b];
    for i in 0..v {
        let mut joints: Vec<(usize, f64, usize)> = Vec::new();
        for (j, bone) in bones.iter().enumerate() {
            let w = scene.rig.weights[j * v + i];
            match joints.iter_mut().find(|e| e.0 == bone.parent) {
                Some(e) => e.1 += w,
                None => joints.push((bone.parent, w, j)),
            }
        }
        joints.sort_by(|x, y| y.1.total_cmp(&x.1));
        joints.truncate(n);
        let total: f64 = joints.iter().map(|e| e.1).sum();
        for &(_, w, first) in &joints {
            weights[first * v + i] = w / total;
        }
    }
    Skinning::from_weights(&scene.mesh.positions, &scene.rest_normals, &weights, b)
}

fn played(scene: &Scene, reduced: &Reduced) -> Skinning {
    let b = scene.rig.bone_count;
    let weights = reduced.bone_weights(&scene.rig.weights, b);
    Skinning::from_weights(&scene.mesh.positions, &scene.rest_normals, &weights, b)
}

fn quality(scene: &Scene, name: &str, settings: &[Reduction]) {
    let full = scene.skinning();
    let frames = scene.bvh.frame_count;
    let half = frames / 2;
    let fitted_half = first_frames(&scene.bvh, half);
    for &reduction in settings {
        let n = reduction.per_vertex;
        let top = heaviest(scene, n);
        let t0 = Instant::now();
        let reduced = reduce(
            &scene.rig,
            &scene.skeleton,
            &scene.bvh,
            &scene.mesh.positions,
            reduction,
        );
        let took = t0.elapsed();
        let ours = played(scene, &reduced);
        let half_reduced = reduce(
            &scene.rig,
            &scene.skeleton,
            &fitted_half,
            &scene.mesh.positions,
            reduction,
        );
        let half_ours = played(scene, &half_reduced);
        println!(
            "| {name} | {n} | {:.0e} | {} | {:.0e} | {:.2e} | {:.2e} (reported {:.2e}, vertex {}, frame {:?}) | {:.2e} | {:.2e} | {:.1} |",
            reduction.regularisation,
            reduction.candidates,
            reduction.good_enough,
            largest(scene, &full, &top, 0..frames),
            largest(scene, &full, &ours, 0..frames),
            reduced.difference.of_height(),
            reduced.difference.vertex + 1,
            reduced.difference.frame,
            largest(scene, &full, &top, half..frames),
            largest(scene, &full, &half_ours, half..frames),
            took.as_secs_f64() * 1e3,
        );
    }
}

fn median(mut samples: Vec<Duration>) -> f64 {
    samples.sort();
    samples[samples.len() / 2].as_secs_f64() * 1e3
}

fn speed(scene: &Scene, name: &str) {
    for n in [4, 8] {
        let mut rigs = Vec::new();
        let mut reductions = Vec::new();
        for _ in 0..RUNS {
            let t0 = Instant::now();
            rig(&scene.mesh, &scene.skeleton, &mut |_| {}).expect("rig");
            rigs.push(t0.elapsed());
            let t0 = Instant::now();
            std::hint::black_box(scene.reduce_influences(n));
            reductions.push(t0.elapsed());
        }
        println!(
            "| {name} ({} vertices) | {n} | {RUNS} | {:.2} | {:.2} |",
            scene.mesh.vertex_count(),
            median(reductions),
            median(rigs)
        );
    }
}

fn main() {
    let sweep = std::env::args().any(|a| a == "--sweep");
    println!("{}", data::describe());
    let quiet = Reporter { quiet: true };
    let mut inputs = vec![data::figure()];
    if data::course_data() {
        inputs.extend(data::end_to_end_inputs());
    }
    let mut settings: Vec<Reduction> = vec![Reduction::new(4), Reduction::new(8)];
    if sweep {
        settings.clear();
        for n in [4, 8] {
            for mu in [0.0, 1e-7, 1e-6, 1e-5] {
                for candidates in [6, 9, 12, 16] {
                    settings.push(Reduction {
                        regularisation: mu,
                        candidates,
                        ..Reduction::new(n)
                    });
                }
            }
        }
    }
    println!("| mesh | N | μ | candidates | good enough | N heaviest, all frames | reduced, all frames | N heaviest, 2nd half | fitted on the 1st half, 2nd half | ms |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut scenes = Vec::new();
    for input in &inputs {
        let scene = load_scene(&input.mesh, &input.motion, &quiet).expect("scene");
        if std::env::var_os("ONLY").is_none_or(|o| o == input.name) {
            quality(&scene, input.name, &settings);
        }
        scenes.push((scene, input.name));
    }
    println!();
    println!("| mesh | N | runs | reduction median ms | rig median ms |");
    println!("| --- | --- | --- | --- | --- |");
    for (scene, name) in &scenes {
        speed(scene, name);
    }
}
