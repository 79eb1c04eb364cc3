//! Skinning on the real figure: person-small rigged to rundive (SPEC §3, §7).
//!
//! `b` is checked against a plain dense reference written here (every bone, full W), the
//! render path (f32) against the f64 path for all three methods, and the rest pose against
//! the input mesh.

use std::path::Path;
use std::sync::OnceLock;

use glam::{DMat4, DVec3};
use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::skinning::Vertex;
use personviewer::skinning::{Kernels, SkinMethod, Skinning, WEIGHT_PRUNE_TOTAL};

const MESH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/person-small.obj"
);
const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/rundive.bvh");

/// Frames spread over the motion: start, run, take-off, dive, last.
const FRAMES: [usize; 5] = [0, 100, 213, 350, 426];

fn scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| {
        load_scene(
            Path::new(MESH),
            Path::new(MOTION),
            &Reporter { quiet: true },
        )
        .expect("person-small and rundive load and rig")
    })
}

fn skinning() -> &'static Skinning {
    static SKINNING: OnceLock<Skinning> = OnceLock::new();
    SKINNING.get_or_init(|| scene().skinning())
}

/// The largest extent of the rest figure's bounding box (its height, for a standing person).
fn figure_height(positions: &[DVec3]) -> f64 {
    let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &p in positions {
        min = min.min(p);
        max = max.max(p);
    }
    (max - min).max_element()
}

/// Linear blend skinning the obvious way: for every vertex, every bone, with the weights
/// `weight(i, j)`; normals through the blended linear part, renormalised.
fn reference_linear(
    scene: &Scene,
    transforms: &[DMat4],
    weight: impl Fn(usize, usize) -> f64,
) -> (Vec<DVec3>, Vec<DVec3>) {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..scene.mesh.positions.len() {
        let v = scene.mesh.positions[i];
        let n = scene.rest_normals[i];
        let mut p = DVec3::ZERO;
        let mut m = DVec3::ZERO;
        for (j, transform) in transforms.iter().enumerate() {
            let w = weight(i, j);
            p += w * transform.transform_point3(v);
            m += w * transform.transform_vector3(n);
        }
        positions.push(p);
        normals.push(m.normalize());
    }
    (positions, normals)
}

fn max_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| x.distance(*y))
        .fold(0.0, f64::max)
}

/// Row i of W as the issue allows it to be stored: the smallest weights dropped while
/// together they sum to at most `WEIGHT_PRUNE_TOTAL`, the rest renormalised.
fn pruned_row(scene: &Scene, i: usize) -> Vec<(usize, f64)> {
    let mut row: Vec<(usize, f64)> = (0..scene.rig.bone_count)
        .map(|j| (j, scene.rig.weight(i, j)))
        .collect();
    // Smallest first; of equal weights the higher bone id goes first (as the library does).
    row.sort_by(|a, b| a.1.abs().total_cmp(&b.1.abs()).then(b.0.cmp(&a.0)));
    let mut dropped = 0.0;
    let mut first_kept = 0;
    while first_kept < row.len() && dropped + row[first_kept].1.abs() <= WEIGHT_PRUNE_TOTAL {
        dropped += row[first_kept].1.abs();
        first_kept += 1;
    }
    let kept = &row[first_kept..];
    let total: f64 = kept.iter().map(|r| r.1).sum();
    kept.iter().map(|&(j, w)| (j, w / total)).collect()
}

#[test]
fn weights_are_pruned_rows_that_sum_to_one_heaviest_first() {
    let scene = scene();
    let skinning = skinning();
    let v = scene.mesh.positions.len();
    println!(
        "person-small: {} vertices, {} bones, {} weights kept of {} (mean {:.2} per vertex), {} bone sets for B",
        v,
        scene.rig.bone_count,
        skinning.influence_count(),
        v * scene.rig.bone_count,
        skinning.influence_count() as f64 / v as f64,
        skinning.spherical_set_count()
    );
    for i in 0..v {
        let row: Vec<(usize, f64)> = skinning.influences_of(i).collect();
        assert!(
            row.windows(2).all(|p| p[0].1 >= p[1].1),
            "weights of vertex {} should be stored heaviest first: {row:?}",
            i + 1
        );
        let mut stored = row.clone();
        stored.sort_by_key(|r| r.0);
        let mut expected = pruned_row(scene, i);
        expected.sort_by_key(|r| r.0);
        assert_eq!(
            stored.iter().map(|r| r.0).collect::<Vec<_>>(),
            expected.iter().map(|r| r.0).collect::<Vec<_>>(),
            "vertex {}: the kept bones should be those left after dropping the smallest weights summing to at most {WEIGHT_PRUNE_TOTAL}",
            i + 1
        );
        for (s, e) in stored.iter().zip(&expected) {
            assert!(
                (s.1 - e.1).abs() <= 1e-15,
                "vertex {}, bone {}: kept weight should be {} (renormalised), is {}",
                i + 1,
                s.0 + 1,
                e.1,
                s.1
            );
        }
    }
}

#[test]
fn linear_agrees_with_a_dense_reference_at_several_frames() {
    let scene = scene();
    let skinning = skinning();
    let height = figure_height(&scene.mesh.positions);
    let v = scene.mesh.positions.len();
    let b = scene.rig.bone_count;
    let mut pruned = vec![0.0; v * b];
    for i in 0..v {
        for (j, w) in pruned_row(scene, i) {
            pruned[i * b + j] = w;
        }
    }
    for frame in FRAMES {
        let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
        let (positions, normals) = skinning.skin_f64(SkinMethod::Linear, &transforms);

        // The arithmetic: the same (pruned) weights give the same figure to 1e-9.
        let (same_w, same_w_normals) =
            reference_linear(scene, &transforms, |i, j| pruned[i * b + j]);
        let position_error = max_distance(&positions, &same_w);
        let normal_error = max_distance(&normals, &same_w_normals);
        assert!(
            position_error <= 1e-9 && normal_error <= 1e-9,
            "frame {frame}: b should match the dense reference with the pruned W to 1e-9, differs by {position_error:e} (positions) and {normal_error:e} (normals)"
        );

        // The pruning: within 1e-6 of the figure's height of the full-W result.
        let (full_w, _) = reference_linear(scene, &transforms, |i, j| scene.rig.weight(i, j));
        let pruning_error = max_distance(&positions, &full_w);
        println!(
            "frame {frame}: |b − dense(pruned W)| = {position_error:.2e}, |b − dense(full W)| = {pruning_error:.2e} = {:.2e} × height",
            pruning_error / height
        );
        assert!(
            pruning_error <= 1e-6 * height,
            "frame {frame}: pruning W (dropped total ≤ {WEIGHT_PRUNE_TOTAL}) should move no vertex more than 1e-6 × height ({:e}) from the full-W result, moved one by {pruning_error:e}",
            1e-6 * height
        );
    }
}

#[test]
fn rest_pose_gives_the_input_mesh_back_under_all_three() {
    let scene = scene();
    let skinning = skinning();
    let identities = scene.skeleton.bone_transforms_at(&scene.bvh, None);
    for method in SkinMethod::ALL {
        let (positions, normals) = skinning.skin_f64(method, &identities);
        let position_error = max_distance(&positions, &scene.mesh.positions);
        let normal_error = max_distance(&normals, &scene.rest_normals);
        assert!(
            position_error <= 1e-12 && normal_error <= 1e-12,
            "{}: the rest pose should give the input mesh back to 1e-12, differs by {position_error:e} (positions) and {normal_error:e} (normals)",
            method.name()
        );
    }
}

#[test]
fn render_path_agrees_with_the_f64_path_for_all_three() {
    let scene = scene();
    let skinning = skinning();
    let height = figure_height(&scene.mesh.positions);
    let mut out = vec![Vertex::default(); scene.mesh.positions.len()];
    // Where the CPU has them, the vector kernels must be among those compared (and be what
    // `skin_into` uses): otherwise this test would check the portable ones alone.
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
        assert_eq!(
            skinning.kernels_available(),
            [Kernels::Portable, Kernels::Avx2],
            "person-small's rows all quantise, so the AVX2 kernels should be available"
        );
    }
    for frame in FRAMES {
        let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
        for method in SkinMethod::ALL {
            let (positions, normals) = skinning.skin_f64(method, &transforms);
            for kernels in skinning.kernels_available() {
                let path = format!("{kernels:?}");
                out.fill(Vertex::default());
                skinning.skin_into_with(kernels, method, &transforms, &mut out);
                let mut position_error: f64 = 0.0;
                let mut normal_error: f64 = 0.0;
                let mut unit_error: f64 = 0.0;
                for (i, vertex) in out.iter().enumerate() {
                    let p = DVec3::from(vertex.position.map(f64::from));
                    let n = DVec3::from(vertex.normal.map(f64::from));
                    position_error = position_error.max(p.distance(positions[i]));
                    normal_error = normal_error.max(n.distance(normals[i]));
                    unit_error = unit_error.max((n.length() - 1.0).abs());
                }
                // f32 carries about 7 digits: 1e-5 of the height is a generous bound on its
                // rounding, and far below any real difference between methods or frames.
                assert!(
                position_error <= 1e-5 * height && normal_error <= 1e-4 && unit_error <= 1e-5,
                "frame {frame}, {} ({path} kernel): the f32 render path should match the f64 path (positions within {:e}, normals within 1e-4 and unit), differs by {position_error:e}, {normal_error:e}, |n|−1 up to {unit_error:e}",
                method.name(),
                1e-5 * height
            );
            }
        }
    }
}

#[test]
fn the_three_methods_differ_only_where_bones_blend() {
    // Where a vertex's weight sits on one bone the three deformations coincide; they differ
    // at joints. A mix-up of bones or transforms between the methods would show everywhere.
    let scene = scene();
    let skinning = skinning();
    let height = figure_height(&scene.mesh.positions);
    let transforms = scene.skeleton.bone_transforms_at(&scene.bvh, Some(213));
    let (linear, _) = skinning.skin_f64(SkinMethod::Linear, &transforms);
    let mut rigid_vertices = 0;
    for method in [SkinMethod::Spherical, SkinMethod::DualQuaternion] {
        let (other, _) = skinning.skin_f64(method, &transforms);
        let mut largest: f64 = 0.0;
        for i in 0..linear.len() {
            let heaviest = skinning.influences_of(i).next().map_or(0.0, |(_, w)| w);
            let difference = linear[i].distance(other[i]);
            largest = largest.max(difference);
            if heaviest > 0.999_999 {
                rigid_vertices += 1;
                assert!(
                    difference <= 1e-5 * height,
                    "vertex {} is weighted to one bone, so {} should put it where b does; differs by {difference:e}",
                    i + 1,
                    method.name()
                );
            }
        }
        println!(
            "frame 213: largest |{} − linear| = {largest:.4}",
            method.name()
        );
        assert!(
            largest > 1e-3 * height,
            "{} should differ from b somewhere at the joints of frame 213, differs by at most {largest:e}",
            method.name()
        );
    }
    assert!(
        rigid_vertices > 0,
        "person-small should have vertices weighted to one bone"
    );
}
