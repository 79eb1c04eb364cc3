//! Reader benchmark (spec §15): reading a character as glTF beside reading the same mesh as
//! OBJ, and an FBX. The mesh is the default figure subdivided (each triangle into 4 and into
//! 9: about 23 000 and 51 000 vertices), written here once as OBJ (positions, normals, faces:
//! what `meshout.obj` holds) and as the GLB the program exports for it (skinned: reading it
//! skins it at rest), read in turns, medians of 21 reads each.
//!
//! `cargo bench --bench readers` (`-- --fbx FILE.fbx` times an FBX too, e.g. the subdivided
//! figure exported by Blender: `cargo bench --bench readers -- --write-obj N OUT.obj` writes
//! the figure subdivided into N² as an OBJ for scripts/make_fbx.py).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use personviewer::app::scene::{load_scene, Reporter};
use personviewer::export::gltf::build_gltf;
use personviewer::io::fbx::read_fbx;
use personviewer::io::gltf::read_gltf;
use personviewer::io::obj::{read_obj, write_obj_text};
use personviewer::model::mesh::ObjMesh;

mod data;

use data::{figure, subdivide};

const RUNS: usize = 21;

fn median(mut samples: Vec<Duration>) -> f64 {
    samples.sort();
    samples[samples.len() / 2].as_secs_f64() * 1e3
}

/// The figure subdivided into n² a triangle, with its area normals as `vn` (one a vertex).
fn figure_subdivided(n: u32) -> ObjMesh {
    let mesh = read_obj(&figure().mesh).expect("the default figure");
    let mut mesh = subdivide(&mesh, n);
    mesh.normals = mesh.vertex_normals();
    for c in &mut mesh.corners {
        c.vn = Some(c.v);
    }
    mesh
}

fn write_both(n: u32, dir: &Path) -> (PathBuf, PathBuf, usize) {
    let mesh = figure_subdivided(n);
    let obj = dir.join(format!("figure-x{}.obj", n * n));
    std::fs::write(&obj, write_obj_text(&mesh)).expect("write the OBJ");
    let scene = load_scene(&obj, &figure().motion, &Reporter { quiet: true }).expect("rig");
    let reduced = scene.reduce_influences(4);
    let asset = build_gltf(&scene.figure(&reduced), "figure", "figure").expect("glTF");
    let glb = dir.join(format!("figure-x{}.glb", n * n));
    std::fs::write(&glb, asset.to_glb()).expect("write the GLB");
    (obj, glb, mesh.vertex_count())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(k) = args.iter().position(|a| a == "--write-obj") {
        let n: u32 = args[k + 1].parse().expect("N");
        let mesh = figure_subdivided(n);
        std::fs::write(&args[k + 2], write_obj_text(&mesh)).expect("write");
        println!("{}: {} vertices", args[k + 2], mesh.vertex_count());
        return;
    }
    let dir = std::env::temp_dir().join(format!("personviewer-readers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    println!(
        "| mesh | vertices | OBJ read | GLB read (skinned at rest) | GLB / OBJ | file sizes |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    for n in [2, 3] {
        let (obj, glb, vertices) = write_both(n, &dir);
        let (mut obj_times, mut glb_times) = (Vec::new(), Vec::new());
        for run in 0..RUNS {
            // In turns, which goes first alternating: the machine is shared and noisy.
            for first in [run % 2 == 0, run % 2 == 1] {
                let started = Instant::now();
                if first {
                    std::hint::black_box(read_obj(&obj).expect("OBJ"));
                    obj_times.push(started.elapsed());
                } else {
                    std::hint::black_box(read_gltf(&glb).expect("GLB"));
                    glb_times.push(started.elapsed());
                }
            }
        }
        let (o, g) = (median(obj_times), median(glb_times));
        let size = |p: &Path| std::fs::metadata(p).map_or(0, |m| m.len()) / 1024;
        println!(
            "| figure ×{} | {vertices} | {o:.2} ms | {g:.2} ms | {:.2} | {} KiB OBJ, {} KiB GLB |",
            n * n,
            g / o,
            size(&obj),
            size(&glb)
        );
    }
    if let Some(k) = args.iter().position(|a| a == "--fbx") {
        let path = Path::new(&args[k + 1]);
        let mut times = Vec::new();
        let mut vertices = 0;
        for _ in 0..RUNS {
            let started = Instant::now();
            let (mesh, _) = read_fbx(path).expect("the FBX reads");
            times.push(started.elapsed());
            vertices = mesh.vertex_count();
        }
        println!(
            "FBX {}: {vertices} vertices read in {:.2} ms (median of {RUNS})",
            path.display(),
            median(times)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
