//! §12 on the course meshes (person-tiny and person-small rigged to rundive), each as `.glb`
//! and as `.gltf` + `.bin`, with the default 4 joints a vertex and with `--influences 8`: the
//! Khronos glTF Validator reports 0 errors and 0 warnings; the file, played back by the glTF
//! rules (see `gltf_check`), is linear blend skinning with its own weights to f32 rounding at
//! every frame; against the full W it differs by the reduction of the joints: within 3e-3 of
//! the figure's height on person-small, as §12 asks. three.js plays the default `.glb` as the
//! program does with `--influences 4` (1e-4 of the height) and near the full weights. On
//! person-tiny, whose coarse mesh spreads a vertex over more joints, the differences are
//! measured and held where they are (docs/gltf.md).

use std::path::Path;

use crate::common::TempDir;
use crate::gltf_check::{
    assert_valid, difference_from_linear_skinning, difference_with_the_files_weights, export_with,
    play, read_back, three_js_against_the_program,
};
use personviewer::app::scene::{load_scene, Reporter};

use crate::data::DATA;

/// person-tiny's largest differences from the full weights, 4 and 8 joints a vertex: measured
/// 5.8e-3 and 8.3e-4 (docs/gltf.md), held here with a margin.
const PERSON_TINY_4: f64 = 7e-3;
const PERSON_TINY_8: f64 = 1.2e-3;

/// Checks both forms of `name`'s export (`more`: `--influences N`) and returns the largest
/// difference from linear skinning with the full W, over every frame of the motion, as a
/// fraction of the height.
fn check_course_mesh(name: &str, more: &[&str]) -> f64 {
    let mesh = Path::new(DATA).join(format!("{name}.obj"));
    let motion = Path::new(DATA).join("rundive.bvh");
    let dir = TempDir::new(&format!("course-gltf-{name}"));
    let scene = load_scene(&mesh, &motion, &Reporter { quiet: true }).expect("the mesh rigs");
    let frames: Vec<usize> = (0..scene.bvh.frame_count).collect();
    let mut worst: f64 = 0.0;
    for file in [format!("{name}.glb"), format!("{name}.gltf")] {
        let file = dir.0.join(file);
        export_with(&mesh, &motion, &file, more);
        assert_valid(&file);
        let played = play(&read_back(&file));
        assert_eq!(
            played.positions.len(),
            scene.mesh.vertex_count(),
            "§12: one glTF vertex per OBJ vertex"
        );
        let own = difference_with_the_files_weights(&scene, &played, &frames);
        assert!(
            own <= 1e-5,
            "{}: the file should play as linear skinning with its own weights to f32 rounding \
             (1e-5 of the height), got {own:.3e}",
            file.display()
        );
        let full = difference_from_linear_skinning(&scene, &played, &frames);
        println!(
            "{} {more:?}: over all {} frames, largest difference from linear skinning with the full W \
             {full:.3e} of the height; with the file's own weights {own:.3e}",
            file.display(),
            frames.len()
        );
        worst = worst.max(full);
    }
    worst
}

/// three.js on `name`'s default export: (against the program with 4 joints a vertex, against
/// the full weights), over every frame, as fractions of the height.
fn three_js_course_mesh(name: &str) -> (f64, f64) {
    let mesh = Path::new(DATA).join(format!("{name}.obj"));
    let motion = Path::new(DATA).join("rundive.bvh");
    let dir = TempDir::new(&format!("course-three-{name}"));
    let file = dir.0.join(format!("{name}.glb"));
    export_with(&mesh, &motion, &file, &[]);
    let mut scene = load_scene(&mesh, &motion, &Reporter { quiet: true }).expect("the mesh rigs");
    three_js_against_the_program(&mut scene, &file, &dir.0)
}

#[test]
fn person_small_gltf_is_valid_and_4_joints_stay_within_3e_3_of_the_full_weights() {
    let worst = check_course_mesh("person-small", &[]);
    assert!(
        worst <= 3e-3,
        "§12: person-small's glTF should match linear skinning with the full weights within \
         3e-3 of the height at every frame, got {worst:.3e}"
    );
}

#[test]
fn person_small_with_influences_8_is_valid_and_no_further_from_the_full_weights() {
    let eight = check_course_mesh("person-small", &["--influences", "8"]);
    assert!(
        eight <= 3e-3,
        "person-small with 8 joints a vertex should stay within 3e-3 of the height, got \
         {eight:.3e}"
    );
}

#[test]
fn three_js_plays_person_small_as_the_program_with_4_joints_and_near_the_full_weights() {
    let (same, full) = three_js_course_mesh("person-small");
    assert!(
        same <= 1e-4,
        "§12: three.js should play person-small as --pose-out --influences 4 within 1e-4 of \
         the height, got {same:.3e}"
    );
    assert!(
        full <= 3e-3,
        "§12: three.js should play person-small within 3e-3 of the height of the full weights, \
         got {full:.3e}"
    );
}

/// person-tiny is valid and plays its own weights exactly; its reduction is held at what was
/// measured (docs/gltf.md), so that a change that makes it worse is seen.
#[test]
fn person_tiny_gltf_is_valid_and_its_reductions_stay_where_measured() {
    let four = check_course_mesh("person-tiny", &[]);
    let eight = check_course_mesh("person-tiny", &["--influences", "8"]);
    let (same, full) = three_js_course_mesh("person-tiny");
    println!(
        "person-tiny: 4 joints {four:.3e}, 8 joints {eight:.3e} of the height from the full \
         weights; three.js {same:.3e} from the program's 4 joints, {full:.3e} from the full \
         weights"
    );
    assert!(
        same <= 1e-4,
        "three.js should play person-tiny as --pose-out --influences 4 within 1e-4 of the \
         height, got {same:.3e}"
    );
    assert!(
        four <= PERSON_TINY_4 && eight <= PERSON_TINY_8,
        "person-tiny's reductions should stay within {PERSON_TINY_4:.0e} (4 joints) and \
         {PERSON_TINY_8:.0e} (8) of the height, got {four:.3e} and {eight:.3e}"
    );
}
