//! The rig of a mesh large enough for the supernodal factorisation (rig/solve.rs: from 16 384
//! unknowns on), checked against the system it solves (spec §4): every row of W sums to 1,
//! and W satisfies (L + Δ(h)) W = Δ(h) C for every vertex off the bones, also when vertices
//! lie on a bone (h = ∞: their rows are fixed and the pattern is redone without them).

mod limb;

use limb::{cylinder, limb_bvh};
use personviewer::io::bvh::parse_bvh;
use personviewer::io::obj::parse_obj;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::{rig, Rig};
use std::path::Path;

fn rig_of(text: &str) -> Rig {
    let mesh = parse_obj(Path::new("cylinder.obj"), text).expect("the cylinder reads");
    let bvh = parse_bvh(Path::new("limb.bvh"), &limb_bvh(&["0 0 0 0 0 0 0 0 0"]))
        .expect("the limb reads");
    rig(&mesh, &Skeleton::new(&bvh), &mut |_| {}).expect("the cylinder rigs")
}

/// Rows sum to 1, and the residual of the system (with C as §4's, every vertex seeing a
/// bone here) is at rounding level on every row off the bones.
fn check_solution(rig: &Rig, label: &str) {
    let n = rig.vertex_count;
    assert!(
        n >= 16_384,
        "{label}: expected a mesh on the supernodal path, got {n} vertices"
    );
    let mut fixed = 0;
    for i in 0..n {
        let row = rig.weight_row(i);
        let sum: f64 = row.iter().sum();
        assert!(
            (sum - 1.0).abs() <= 1e-9,
            "{label}: W row {} sums to {sum}, expected 1 within 1e-9",
            i + 1
        );
        let h = rig.heat[i];
        if h.is_infinite() {
            fixed += 1;
            continue;
        }
        let bones = rig.visible.row(i);
        assert!(!bones.is_empty(), "{label}: vertex {} sees no bone", i + 1);
        for j in 0..rig.bone_count {
            let lw: f64 = rig
                .laplacian
                .row(i)
                .map(|(k, l)| l * rig.weight(k as usize, j))
                .sum();
            let c = if bones.contains(&(j as u32)) {
                1.0 / bones.len() as f64
            } else {
                0.0
            };
            let residual = lw + h * rig.weight(i, j) - h * c;
            let scale = 8.0 + h;
            assert!(
                residual.abs() <= 1e-10 * scale,
                "{label}: row {} bone {}: (L + Δh)W − ΔhC = {residual:e}, expected rounding level",
                i + 1,
                j + 1
            );
        }
    }
    println!("{label}: {n} vertices, {fixed} on a bone");
}

#[test]
fn a_large_rig_solves_its_system() {
    check_solution(&rig_of(&cylinder(130, 128, &[])), "cylinder");
}

#[test]
fn a_large_rig_with_vertices_on_a_bone_solves_its_system() {
    let on_bone = [128 * 20 + 5, 128 * 64 + 77, 128 * 100 + 3];
    let rig = rig_of(&cylinder(130, 128, &on_bone));
    for &v in &on_bone {
        assert!(
            rig.heat[v].is_infinite(),
            "vertex {} lies on a bone: expected h = inf, got {}",
            v + 1,
            rig.heat[v]
        );
    }
    check_solution(&rig, "cylinder with 3 vertices on a bone");
}
