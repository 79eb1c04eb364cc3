//! Rig benchmark: `--write` end to end (parse, rig, write) on the course meshes, and
//! the rig alone on person-small subdivided to about 100 000 and 1 000 000 vertices, with the
//! split between visibility, factorisation and solves. Medians of several runs. Without
//! `../shared/data` it runs on the default figure instead (benches/data), and says so.
//!
//! `cargo bench --bench rig` (add `-- --quick` to skip the million-vertex mesh, `--large-only`
//! to skip the `--write` rows, `--end-to-end` for those rows alone, `--digest` to print a
//! hash of every bit of the large rigs instead of timing them, `--gltf` for the glTF export
//! rows alone: person-small beside its rig, and person-small ×289, a million vertices;
//! `--visibility` for the visibility queries alone, one thread, every vertex against every
//! bone: `--visibility --once` makes one pass, for `valgrind --tool=callgrind`;
//! `--write-subdivided MESH.obj N OUT.obj` writes MESH with every triangle split into N² as an
//! OBJ, to time `--write` on; `--split MESH.obj MOTION.bvh [RUNS]` the `--write` row, with its
//! split and the graph's time beside the visibility, for any mesh, e.g. the subdivided figures
//! of scripts/blender_compare.py); `--fit` the fitting of spec §13 beside the rig, on the main
//! input and on it subdivided to either side of 100 000 vertices; `--robust` `--weights robust`
//! beside §4, the rig alone, on the main input, on the character of pieces of
//! `personviewer::figure::pieces` and on both subdivided to either side of 100 000 vertices).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::DVec3;
use personviewer::app::influences::write_figure;
use personviewer::app::scene::{load_scene, write_scene_files, Reporter, Scene};
use personviewer::export::gltf::build_gltf;
use personviewer::export::outputs::write_outputs;
use personviewer::io::bvh::read_bvh;
use personviewer::io::obj::read_obj;
use personviewer::model::mesh::ObjMesh;
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::occlusion::{Occluders, TestCounts};
use personviewer::rig::{closest_point_on_segment, rig, rig_beside_with, Attachment, Rig};

mod data;

use data::{end_to_end_inputs, main_input, splits_around, splits_for, subdivide, Input};

fn median(mut samples: Vec<Duration>) -> Duration {
    samples.sort();
    samples[samples.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// `--write` in-process, two ways, runs interleaved: as the program does it
/// (`write_scene_files`: the files laid out beside the reading and the rig), which gives the
/// total; and in steps (`load_scene`, then `write_outputs`), which gives the split.
fn end_to_end(input: &Input, runs: usize) {
    end_to_end_of(&input.mesh, &input.motion, runs);
}

/// [`end_to_end`] on any mesh and motion (`--split MESH.obj MOTION.bvh [RUNS]`).
fn end_to_end_of(mesh: &Path, motion: &Path, runs: usize) {
    let mesh_name = mesh
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    // The system's temporary directory (here ext4 on disk), or $PERSONVIEWER_BENCH_OUT (e.g.
    // /dev/shm, where the process timings of BENCHMARKS.md write).
    let base =
        std::env::var_os("PERSONVIEWER_BENCH_OUT").map_or_else(std::env::temp_dir, PathBuf::from);
    let dir = base.join(format!("personviewer-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut pipelined = Vec::new();
    let mut total = Vec::new();
    let mut parse = Vec::new();
    let mut rigging = Vec::new();
    let mut write = Vec::new();
    let mut split = [Vec::new(), Vec::new(), Vec::new()];
    let mut last: Option<Rig> = None;
    let quiet = Reporter { quiet: true };
    let mut graph = Vec::new();
    for _ in 0..runs {
        let t0 = Instant::now();
        write_scene_files(mesh, motion, &dir, &quiet, Default::default()).expect("write");
        pipelined.push(t0.elapsed());

        let t0 = Instant::now();
        let scene = load_scene(mesh, motion, &quiet).expect("scene");
        let t2 = Instant::now();
        write_outputs(&dir, &scene.mesh, &scene.bvh, &scene.rig).expect("write");
        let t3 = Instant::now();
        let r = scene.rig;
        let rig_time = r.timings.visibility + r.timings.factorisation + r.timings.solves;
        parse.push((t2 - t0).saturating_sub(rig_time));
        rigging.push(rig_time);
        write.push(t3 - t2);
        total.push(t3 - t0);
        split[0].push(r.timings.visibility);
        split[1].push(r.timings.factorisation);
        split[2].push(r.timings.solves);
        graph.push(r.timings.graph);
        last = Some(r);
    }
    let r = last.expect("at least one run");
    let [visibility, factorisation, solves] = split;
    if std::env::args().any(|a| a == "--split") {
        println!(
            "(graph, beside the visibility: {:.1} ms)",
            ms(median(graph))
        );
    }
    println!(
        "| --write {mesh_name} ({} vertices) | {runs} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
        r.vertex_count,
        ms(median(pipelined)),
        ms(median(total)),
        ms(median(parse)),
        ms(median(rigging)),
        ms(median(visibility)),
        ms(median(factorisation)),
        ms(median(solves)),
        ms(median(write)),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Times the rig alone on each mesh, `runs` times, the meshes taking turns run by run (so a
/// drift of the machine's speed reaches all of them alike); prints one row per mesh and
/// returns the median totals in ms.
fn rig_alone(meshes: &[(&ObjMesh, &str)], skeleton: &Skeleton, runs: usize) -> Vec<f64> {
    // Per mesh: total, visibility, graph, factorisation, solves.
    let mut samples: Vec<[Vec<Duration>; 5]> = meshes.iter().map(|_| Default::default()).collect();
    for _ in 0..runs {
        for ((mesh, _), s) in meshes.iter().zip(&mut samples) {
            let t0 = Instant::now();
            let r = rig(mesh, skeleton, &mut |_| {}).expect("rig");
            s[0].push(t0.elapsed());
            s[1].push(r.timings.visibility);
            s[2].push(r.timings.graph);
            s[3].push(r.timings.factorisation);
            s[4].push(r.timings.solves);
        }
    }
    let mut totals = Vec::new();
    for ((mesh, label), s) in meshes.iter().zip(samples) {
        let [total, visibility, graph, factorisation, solves] = s.map(|v| ms(median(v)));
        println!(
            "| rig {label} ({} vertices, {} triangles) | {runs} | {total:.1} | {visibility:.1} | {graph:.1} | {factorisation:.1} | {solves:.1} | {:.0} |",
            mesh.vertex_count(),
            mesh.face_count(),
            peak_rss_mib(),
        );
        totals.push(total);
    }
    totals
}

/// FNV-1a over every bit the rig hands on (S, C, h, L, W), to show that a faster build gives
/// the same rig on the large meshes, where the §5 files are too big to keep for `cmp`.
fn rig_digest(r: &Rig) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |x: u64| {
        for byte in x.to_le_bytes() {
            hash = (hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for sets in [&r.closest, &r.visible] {
        sets.start
            .iter()
            .chain(&sets.bones)
            .for_each(|&x| eat(x as u64));
    }
    r.heat.iter().for_each(|x| eat(x.to_bits()));
    r.laplacian.row_start.iter().for_each(|&x| eat(x as u64));
    r.laplacian.columns.iter().for_each(|&x| eat(x as u64));
    r.laplacian.values.iter().for_each(|x| eat(x.to_bits()));
    r.weights.iter().for_each(|x| eat(x.to_bits()));
    hash
}

/// The glTF export (spec §12) of `scene`, `runs` times: the whole `--gltf FILE.glb` write
/// (the weights reduced to 4 joints a vertex and their largest difference found, document and
/// buffer built, GLB laid out, written atomically), its split, and the `.gltf` + `.bin` pair;
/// `rig_ms` (the rig's own median, timed beside it) for the ratio.
fn gltf_rows(scene: &Scene, label: &str, motion_name: &str, runs: usize, rig_ms: Option<f64>) {
    let base =
        std::env::var_os("PERSONVIEWER_BENCH_OUT").map_or_else(std::env::temp_dir, PathBuf::from);
    let dir = base.join(format!("personviewer-bench-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (glb, gltf) = (dir.join("figure.glb"), dir.join("figure.gltf"));
    let motion_file = format!("{motion_name}.bvh");
    let (mesh_path, motion_path) = (Path::new("figure.obj"), Path::new(&motion_file));
    let mut samples: [Vec<Duration>; 5] = Default::default();
    let mut bytes = 0;
    let write = |file: &Path| {
        write_figure(file, scene, 4, mesh_path, motion_path).expect("write the glTF");
    };
    for _ in 0..runs {
        let t0 = Instant::now();
        write(&glb);
        samples[0].push(t0.elapsed());
        let t0 = Instant::now();
        let reduced = scene.reduce_influences(4);
        samples[4].push(t0.elapsed());
        let t0 = Instant::now();
        let asset = build_gltf(&scene.figure(&reduced), "figure", motion_name).expect("build");
        let t1 = Instant::now();
        let laid_out = asset.to_glb();
        samples[1].push(t1 - t0);
        samples[2].push(t1.elapsed());
        bytes = laid_out.len();
        drop((asset, laid_out));
        let t0 = Instant::now();
        write(&gltf);
        samples[3].push(t0.elapsed());
    }
    let [total, build, layout, pair, reduction] = samples.map(|v| ms(median(v)));
    let ratio = rig_ms.map_or(String::new(), |r| {
        format!("{:.1} % of the rig's {r:.1}", 100.0 * total / r)
    });
    println!(
        "| glTF {label} ({} vertices) | {runs} | {total:.1} | {reduction:.1} | {build:.1} | {layout:.1} | {pair:.1} | {:.1} | {ratio} |",
        scene.mesh.vertex_count(),
        bytes as f64 / (1 << 20) as f64,
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// person-small (or the figure) loaded and rigged, with the rig's median time over `runs`
/// (rigs interleaved with nothing else: the export rows run after).
fn gltf_bench(quick: bool) {
    let quiet = Reporter { quiet: true };
    let input = main_input();
    let scene = load_scene(&input.mesh, &input.motion, &quiet).expect("scene");
    let rigs: Vec<Duration> = (0..21)
        .map(|_| {
            let t0 = Instant::now();
            rig(&scene.mesh, &scene.skeleton, &mut |_| {}).expect("rig");
            t0.elapsed()
        })
        .collect();
    println!("| what | runs | median ms --gltf FILE.glb | 4 joints a vertex ms | build ms | GLB layout ms | .gltf + .bin ms | GLB MiB | beside the rig |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    gltf_rows(
        &scene,
        input.name,
        input.motion_name,
        21,
        Some(ms(median(rigs))),
    );
    if quick {
        return;
    }
    let n = splits_for(scene.mesh.vertex_count(), 1e6);
    let large = subdivide(&scene.mesh, n);
    let rigged = rig(&large, &scene.skeleton, &mut |_| {}).expect("rig");
    let large_scene = Scene {
        rest_normals: large.vertex_normals(),
        triangles: large.triangles(),
        edges: large.edges(),
        mesh: large,
        character: None,
        bvh: scene.bvh.clone(),
        skeleton: scene.skeleton.clone(),
        rig: rigged,
        played_influences: None,
    };
    let label = format!("{} ×{}", input.name, n * n);
    gltf_rows(&large_scene, &label, input.motion_name, 5, None);
}

/// The visibility queries alone on one thread: every vertex of `mesh` against every bone at a
/// distance above 0 (a superset of the rig's queries, which stop at the first visible bone),
/// `runs` passes; prints the tree's build time, the median pass and the blocked count.
fn visibility_alone(mesh: &ObjMesh, label: &str, skeleton: &Skeleton, runs: usize) {
    let triangles = mesh.triangles();
    let t0 = Instant::now();
    let occluders = Occluders::new(&mesh.positions, &triangles);
    let build = t0.elapsed();
    let queries: Vec<(u32, DVec3, DVec3)> = mesh
        .positions
        .iter()
        .enumerate()
        .flat_map(|(i, &p)| {
            skeleton.bones.iter().filter_map(move |bone| {
                let q = closest_point_on_segment(p, bone.head, bone.tail);
                (p != q).then_some((i as u32, p, q))
            })
        })
        .collect();
    let mut passes = Vec::new();
    let mut blocked = 0;
    for _ in 0..runs {
        let t0 = Instant::now();
        blocked = queries
            .iter()
            .filter(|&&(i, p, q)| occluders.blocked(i, p, q))
            .count();
        passes.push(t0.elapsed());
    }
    let pass = median(passes);
    // One more pass, counting how the triangle tests were decided (outside the timings).
    let mut counts = TestCounts::default();
    for &(i, p, q) in &queries {
        occluders.blocked_counted(i, p, q, &mut counts);
    }
    println!(
        "{label}: {} triangle tests, {} decided by the exact predicates ({:.4}%), {:.1} tests per query",
        counts.tests,
        counts.exact,
        100.0 * counts.exact as f64 / counts.tests as f64,
        counts.tests as f64 / queries.len() as f64,
    );
    println!(
        "| visibility {label} ({} triangles) | {runs} | {:.1} | {} | {blocked} | {:.1} | {:.0} |",
        triangles.len(),
        ms(build),
        queries.len(),
        ms(pass),
        pass.as_secs_f64() * 1e9 / queries.len() as f64,
    );
}

/// `--fit` (spec §13): the fitting of the motion's skeleton into the mesh, beside the rig of
/// the same mesh, on the main input and on it subdivided to either side of 100 000 vertices.
/// The skeleton is the input's own, scaled 100× and turned to face +X, so that nothing is where
/// the mesh's joints are.
fn fit_bench(input: &Input) {
    let mesh = read_obj(&input.mesh).expect("the mesh reads");
    let mut bvh = read_bvh(&input.motion).expect("the motion reads");
    let turn = glam::DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
    for node in &mut bvh.nodes {
        node.offset = turn * (100.0 * node.offset);
    }
    let (lo, hi) = splits_around(mesh.vertex_count(), 1e5);
    let meshes = [
        (mesh.clone(), input.name.to_string()),
        (subdivide(&mesh, lo), format!("{} ×{}", input.name, lo * lo)),
        (subdivide(&mesh, hi), format!("{} ×{}", input.name, hi * hi)),
    ];
    let skeleton = Skeleton::new(&read_bvh(&input.motion).expect("the motion reads"));
    println!("| what | runs | median fit ms | (shape: inside, distance, medial tree) | median rig ms of the same mesh |");
    println!("| --- | --- | --- | --- | --- |");
    for (mesh, label) in &meshes {
        let runs = 9;
        let (mut fits, mut shapes, mut rigs) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..runs {
            let t0 = Instant::now();
            let shape = personviewer::fit::mesh_shape(mesh, personviewer::fit::GRID_CELLS)
                .expect("the mesh has an inside");
            shapes.push(t0.elapsed());
            personviewer::fit::fit_into(&shape, &bvh).expect("the skeleton fits");
            fits.push(t0.elapsed());
            let t1 = Instant::now();
            rig(mesh, &skeleton, &mut |_| {}).expect("rig");
            rigs.push(t1.elapsed());
        }
        println!(
            "| fit {label} ({} vertices) | {runs} | {:.1} | {:.1} | {:.1} |",
            mesh.vertex_count(),
            ms(median(fits)),
            ms(median(shapes)),
            ms(median(rigs)),
        );
    }
}

/// `--weights robust` beside §4 (`visible`): the rig alone, as `--write` runs it (the mesh's
/// triangles and edges made inside), the two taking turns run by run; per mesh the medians and
/// the median of the runs' ratios, and robust's split. Returns the median totals (visible,
/// robust) in ms.
fn robust_beside_visible(
    mesh: &ObjMesh,
    skeleton: &Skeleton,
    label: &str,
    runs: usize,
) -> (f64, f64) {
    let time = |attachment| {
        let t0 = Instant::now();
        let (r, ()) =
            rig_beside_with(mesh, skeleton, attachment, &mut |_| {}, |_| ()).expect("rig");
        (t0.elapsed(), r)
    };
    let (mut visible, mut robust, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    let mut split: [Vec<Duration>; 3] = Default::default();
    for _ in 0..runs {
        let (v, _) = time(Attachment::Visible);
        let (r, rig) = time(Attachment::Robust);
        ratios.push(r.as_secs_f64() / v.as_secs_f64());
        visible.push(v);
        robust.push(r);
        split[0].push(rig.timings.visibility);
        split[1].push(rig.timings.factorisation);
        split[2].push(rig.timings.solves);
    }
    ratios.sort_by(f64::total_cmp);
    let (v, r) = (ms(median(visible)), ms(median(robust)));
    let [visibility, factorisation, solves] = split.map(|s| ms(median(s)));
    println!(
        "| {label} ({} vertices) | {runs} | {v:.1} | {r:.1} | {:.2} | {visibility:.1} | {factorisation:.1} | {solves:.1} |",
        mesh.vertex_count(),
        ratios[ratios.len() / 2],
    );
    (v, r)
}

/// `--robust`: [`robust_beside_visible`] on the main input and the character of pieces, and on
/// each subdivided to either side of 100 000 vertices, with both read off the line at 100 000.
fn robust_bench(small: &ObjMesh, skeleton: &Skeleton, name: &str) {
    use personviewer::figure::pieces::{character, Pieces};
    let (pieces, pieces_bvh, _) = character(Pieces::ALL);
    let pieces_skeleton = Skeleton::new(&pieces_bvh);
    println!("| mesh | runs | §4 (visible) median ms | robust median ms | robust / §4 (median of the runs' ratios) | robust: visibility ms | factorisation ms | solves ms |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut lines = Vec::new();
    for (mesh, skeleton, label) in [
        (small, skeleton, name.to_string()),
        (&pieces, &pieces_skeleton, "figure of pieces".to_string()),
    ] {
        robust_beside_visible(mesh, skeleton, &label, 15);
        let (lo, hi) = splits_around(mesh.vertex_count(), 1e5);
        let (a, b) = (subdivide(mesh, lo), subdivide(mesh, hi));
        let ta = robust_beside_visible(&a, skeleton, &format!("{label} ×{}", lo * lo), 7);
        let tb = robust_beside_visible(&b, skeleton, &format!("{label} ×{}", hi * hi), 7);
        let (va, vb) = (a.vertex_count() as f64, b.vertex_count() as f64);
        let at = |x: f64, y: f64| x + (100_000.0 - va) / (vb - va) * (y - x);
        lines.push(format!(
            "{label}: 100 000 vertices, on the line between ×{} and ×{}: §4 {:.1} ms, robust {:.1} ms",
            lo * lo,
            hi * hi,
            at(ta.0, tb.0),
            at(ta.1, tb.1)
        ));
    }
    println!();
    for line in lines {
        println!("{line}");
    }
}

fn main() {
    if !std::env::args().any(|a| a == "--write-subdivided") {
        println!("{}", data::describe());
    }
    let input = main_input();
    let name = input.name;
    let load = || {
        let mesh = read_obj(&input.mesh).expect("the mesh reads");
        let skeleton = Skeleton::new(&read_bvh(&input.motion).expect("the motion reads"));
        (mesh, skeleton)
    };
    if std::env::args().any(|a| a == "--gltf") {
        gltf_bench(std::env::args().any(|a| a == "--quick"));
        return;
    }
    let args: Vec<String> = std::env::args().collect();
    if let Some(at) = args.iter().position(|a| a == "--write-subdivided") {
        let [mesh, n, out] = [1, 2, 3].map(|k| {
            args.get(at + k)
                .unwrap_or_else(|| panic!("--write-subdivided MESH.obj N OUT.obj"))
        });
        let mesh = read_obj(Path::new(mesh)).expect("the mesh reads");
        let n: u32 = n.parse().expect("N is a whole number");
        let fine = subdivide(&mesh, n);
        std::fs::write(out, personviewer::io::obj::write_obj_text(&fine)).expect("write OUT.obj");
        println!(
            "{out}: {} vertices, {} triangles",
            fine.vertex_count(),
            fine.face_count()
        );
        return;
    }
    if let Some(at) = args.iter().position(|a| a == "--split") {
        let [mesh, motion] = [1, 2].map(|k| {
            args.get(at + k)
                .unwrap_or_else(|| panic!("--split MESH.obj MOTION.bvh [RUNS]"))
        });
        let runs = args
            .get(at + 3)
            .map_or(5, |r| r.parse().expect("RUNS is a whole number"));
        println!("| what | runs | median ms as --write does it | in steps: total ms | parse ms (load minus rig) | rig ms | (visibility | factorisation | solves) | write ms |");
        println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        end_to_end_of(Path::new(mesh), Path::new(motion), runs);
        return;
    }
    if std::env::args().any(|a| a == "--fit") {
        fit_bench(&input);
        return;
    }
    if std::env::args().any(|a| a == "--robust") {
        let (small, skeleton) = load();
        robust_bench(&small, &skeleton, name);
        return;
    }
    if std::env::args().any(|a| a == "--visibility") {
        let runs = if std::env::args().any(|a| a == "--once") {
            1
        } else {
            7
        };
        let (small, skeleton) = load();
        println!("| what | runs | tree build ms | queries | blocked | median pass ms (one thread) | ns per query |");
        println!("| --- | --- | --- | --- | --- | --- | --- |");
        visibility_alone(&small, name, &skeleton, runs);
        visibility_alone(
            &subdivide(&small, 3),
            &format!("{name} ×9"),
            &skeleton,
            runs,
        );
        return;
    }
    let quick = std::env::args().any(|a| a == "--quick");
    let large_only = std::env::args().any(|a| a == "--large-only");
    if std::env::args().any(|a| a == "--end-to-end") {
        // Only the two `--write` rows (seconds, not minutes, for comparing two versions).
        println!("| what | runs | median ms as --write does it | in steps: total ms | parse ms (load minus rig) | rig ms | (visibility | factorisation | solves) | write ms |");
        println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        for input in end_to_end_inputs() {
            end_to_end(&input, 21);
        }
        return;
    }
    if std::env::args().any(|a| a == "--digest") {
        // `cargo bench --bench rig -- --digest`: the digest of the ×25 rig (and ×289 unless
        // --quick), to compare two versions bit for bit (×16 and ×169 of the figure).
        let (small, skeleton) = load();
        let v = small.vertex_count();
        let (n_100k, n_1m) = (splits_around(v, 1e5).0, splits_for(v, 1e6));
        let factors: &[u32] = if quick { &[n_100k] } else { &[n_100k, n_1m] };
        for &n in factors {
            let r = rig(&subdivide(&small, n), &skeleton, &mut |_| {}).expect("rig");
            println!(
                "×{}: {:016x} (peak RSS so far {:.0} MiB)",
                n * n,
                rig_digest(&r),
                peak_rss_mib()
            );
        }
        return;
    }
    if !large_only {
        println!("| what | runs | median ms as --write does it | in steps: total ms | parse ms (load minus rig) | rig ms | (visibility | factorisation | solves) | write ms |");
        println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        for input in end_to_end_inputs() {
            end_to_end(&input, 21);
        }
        println!();
    }
    let (small, skeleton) = load();
    println!("| what | runs | median total ms | visibility ms | (graph ms, beside it) | factorisation ms | solves ms | peak RSS MiB so far |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    // n = 5 and n = 6 bracket 100 000 vertices (87 765 and 126 316 from person-small; 4 and
    // 5 from the figure); no whole n lands on it, so it is read off the line between the two,
    // timed in the same runs.
    let (lo, hi) = splits_around(small.vertex_count(), 1e5);
    let (x25, x36) = (subdivide(&small, lo), subdivide(&small, hi));
    let (label_lo, label_hi) = (
        format!("{name} ×{}", lo * lo),
        format!("{name} ×{}", hi * hi),
    );
    let totals = rig_alone(&[(&x25, &label_lo), (&x36, &label_hi)], &skeleton, 9);
    let (v25, v36) = (x25.vertex_count() as f64, x36.vertex_count() as f64);
    let at_100k = totals[0] + (100_000.0 - v25) / (v36 - v25) * (totals[1] - totals[0]);
    drop((x25, x36));
    if !quick {
        let n = splits_for(small.vertex_count(), 1e6);
        rig_alone(
            &[(&subdivide(&small, n), &format!("{name} ×{}", n * n))],
            &skeleton,
            3,
        );
    }
    println!();
    println!(
        "100 000 vertices, on the line between ×{} and ×{} (same runs): {at_100k:.1} ms",
        lo * lo,
        hi * hi
    );
    println!();
    gltf_bench(quick);
}
