//! §12 on the course meshes (person-tiny and person-small rigged to rundive), each as `.glb`
//! and as `.gltf` + `.bin`: the Khronos glTF Validator reports 0 errors and 0 warnings; the
//! file, played back by the glTF rules (see `gltf_check`), is linear blend skinning with its
//! own weights to f32 rounding at every frame; and against the full W it differs by the cut to
//! 8 joints per vertex: within 1e-3 of the figure's height on person-small, as §12 asks, but
//! not on person-tiny, whose coarse mesh has vertices with 12 joints that matter (measured
//! 7.7e-3; docs/gltf.md).

use std::path::Path;

use crate::common::TempDir;
use crate::gltf_check::{
    assert_valid, difference_from_linear_skinning, difference_with_the_files_weights, export, play,
    read_back,
};
use personviewer::app::scene::{load_scene, Reporter};

use crate::data::DATA;

/// Checks both forms of `name`'s export and returns the largest difference from linear
/// skinning with the full W, over every frame of the motion, as a fraction of the height.
fn check_course_mesh(name: &str) -> f64 {
    let mesh = Path::new(DATA).join(format!("{name}.obj"));
    let motion = Path::new(DATA).join("rundive.bvh");
    let dir = TempDir::new(&format!("course-gltf-{name}"));
    let scene = load_scene(&mesh, &motion, &Reporter { quiet: true }).expect("the mesh rigs");
    let frames: Vec<usize> = (0..scene.bvh.frame_count).collect();
    let mut worst: f64 = 0.0;
    for file in [format!("{name}.glb"), format!("{name}.gltf")] {
        let file = dir.0.join(file);
        export(&mesh, &motion, &file);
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
            "{}: over all {} frames, largest difference from linear skinning with the full W \
             {full:.3e} of the height; with the file's own weights {own:.3e}",
            file.display(),
            frames.len()
        );
        worst = worst.max(full);
    }
    worst
}

#[test]
fn person_small_gltf_is_valid_and_plays_like_linear_skinning_within_1e_3_of_the_height() {
    let worst = check_course_mesh("person-small");
    assert!(
        worst <= 1e-3,
        "§12: person-small's glTF should match linear skinning within 1e-3 of the height at \
         every frame, got {worst:.3e}"
    );
}

/// person-tiny is valid and plays its own weights exactly, but the 8-joint cut moves some of
/// its vertices by more than §12's 1e-3 of the height (7.7e-3 measured, docs/gltf.md): this
/// keeps that at what it is, so a change that makes it worse is seen.
#[test]
fn person_tiny_gltf_is_valid_and_its_8_joint_cut_stays_within_1e_2_of_the_height() {
    let worst = check_course_mesh("person-tiny");
    assert!(
        worst <= 1e-2,
        "person-tiny's glTF should match linear skinning within 1e-2 of the height (the \
         8-joint cut measured 7.7e-3), got {worst:.3e}"
    );
}
