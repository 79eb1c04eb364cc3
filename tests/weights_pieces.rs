//! `--weights visible` and `robust` (spec §16) on a character of pieces and layers made from
//! the default figure (`personviewer::figure::pieces`): a closed sphere hidden inside each knee
//! and elbow (beside the bone, not round it), two eyes half sunk into the head and a jacket
//! over the torso and upper arms, written as one OBJ of 12 pieces and rigged as a user rigs it
//! (`--write`, W.out read back). The truth it is measured against: the body's own weights (the
//! default figure alone, `assets/figure.obj`, rigged the same way) for the body, and for a piece's
//! vertex the row of the body vertex nearest to it — a rigger weights a kneecap as the skin
//! round it. Posed by the figure's march (linear blend skinning, every weight), the
//! deformation against that truth is a fraction of the height. Under `robust` every hidden
//! piece follows its own limb and the body keeps its own weights; under `visible` (§4) the
//! joint caps see only bones down the limb's inside — the hips', the foot's, the hand's — and
//! they hide the joint's bones from the skin in front of them, so caps and skin tear when the
//! limb bends: why `robust` exists.

mod common;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::TempDir;
use glam::DVec3;
use personviewer::figure::pieces::{character, PieceVertices, Pieces};
use personviewer::io::obj::{read_obj, write_obj_text};
use personviewer::model::motion::Bvh;
use personviewer::model::skeleton::Skeleton;

const BINARY: &str = env!("CARGO_BIN_EXE_personviewer");
const FIGURE_BVH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");
/// Frames of the march: a whole step cycle (each knee lifted to 90°, each elbow bent to 85°).
const FRAMES: [usize; 8] = [0, 30, 60, 90, 120, 150, 180, 210];

/// The character written as an OBJ in `dir`.
fn write_character(dir: &Path) -> (PathBuf, PieceVertices, Bvh) {
    let (mesh, bvh, pieces) = character(Pieces::ALL);
    let path = dir.join("pieces.obj");
    std::fs::write(&path, write_obj_text(&mesh)).expect("write the character");
    (path, pieces, bvh)
}

/// `--write` with `--weights weights`: W.out's rows, and stderr.
fn weights(mesh: &Path, weights: &str, dir: &Path) -> (Vec<Vec<f64>>, String) {
    let out = dir.join(format!("write-{weights}"));
    std::fs::create_dir_all(&out).expect("the output folder");
    let output = Command::new(BINARY)
        .arg(mesh)
        .arg(FIGURE_BVH)
        .args(["--write", "--weights", weights, "--out-dir"])
        .arg(&out)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{weights}: {stderr}");
    let w = std::fs::read_to_string(out.join("W.out")).expect("W.out");
    let rows = w
        .lines()
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|x| x.parse().expect("a weight"))
                .collect()
        })
        .collect();
    (rows, stderr)
}

/// The bones (0-based) that start or end at the node named `joint`.
fn bones_at(bvh: &Bvh, skeleton: &Skeleton, joints: &[&str]) -> Vec<usize> {
    let named = |node: usize| joints.contains(&bvh.nodes[node].name.as_str());
    (0..skeleton.bones.len())
        .filter(|&j| named(skeleton.bones[j].parent) || named(skeleton.bones[j].child))
        .collect()
}

fn dominant(row: &[f64]) -> usize {
    (0..row.len())
        .max_by(|&a, &b| row[a].total_cmp(&row[b]))
        .expect("a bone")
}

/// Per vertex of `piece`, the body's vertex nearest to it in the rest pose.
fn nearest_body(rest: &[DVec3], body: &Range<usize>, piece: &Range<usize>) -> Vec<usize> {
    piece
        .clone()
        .map(|v| {
            body.clone()
                .min_by(|&a, &b| {
                    rest[a]
                        .distance_squared(rest[v])
                        .total_cmp(&rest[b].distance_squared(rest[v]))
                })
                .expect("the body has vertices")
        })
        .collect()
}

/// `p` posed by linear blend skinning with the weights `row` and the bone transforms `bones`.
fn blend(row: &[f64], bones: &[glam::DMat4], p: DVec3) -> DVec3 {
    row.iter()
        .zip(bones)
        .filter(|(&w, _)| w != 0.0)
        .map(|(&w, m)| w * m.transform_point3(p))
        .sum()
}

/// How far the ball of `vertices` is from keeping its shape over [`FRAMES`] under the weights
/// `rows`: the largest change of a vertex's distance from the ball's centre (the mean of its
/// vertices), as a fraction of the height. 0 when it moves rigidly.
fn squash(
    rest: &[DVec3],
    poses: &[Vec<glam::DMat4>],
    rows: &[Vec<f64>],
    vertices: Range<usize>,
    height: f64,
) -> f64 {
    let centre = |points: &[DVec3]| points.iter().sum::<DVec3>() / points.len() as f64;
    let at_rest = &rest[vertices.clone()];
    let rest_centre = centre(at_rest);
    let mut worst = 0.0f64;
    for bones in poses {
        let posed: Vec<DVec3> = vertices
            .clone()
            .map(|v| blend(&rows[v], bones, rest[v]))
            .collect();
        let posed_centre = centre(&posed);
        for (p, r) in posed.iter().zip(at_rest) {
            let change = (p.distance(posed_centre) - r.distance(rest_centre)).abs();
            worst = worst.max(change / height);
        }
    }
    worst
}

/// The largest deformation of `vertices` under the weights `rows` against the weights
/// `truth`, over [`FRAMES`], as a fraction of the height.
fn deformation(
    rest: &[DVec3],
    poses: &[Vec<glam::DMat4>],
    rows: &[Vec<f64>],
    truth: &[Vec<f64>],
    vertices: Range<usize>,
    height: f64,
) -> f64 {
    let mut worst = 0.0f64;
    for bones in poses {
        for v in vertices.clone() {
            let apart = blend(&rows[v], bones, rest[v]).distance(blend(&truth[v], bones, rest[v]));
            worst = worst.max(apart / height);
        }
    }
    worst
}

#[test]
fn under_robust_the_hidden_pieces_follow_their_own_limb_and_under_visible_the_caps_tear() {
    let dir = TempDir::new("weights-pieces");
    let (mesh, pieces, bvh) = write_character(&dir.0);
    let skeleton = Skeleton::new(&bvh);
    let rest = read_obj(&mesh).expect("the character reads").positions;
    let (min, max) = rest.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let height = (max - min).max_element();
    let (robust, robust_stderr) = weights(&mesh, "robust", &dir.0);
    let (visible, visible_stderr) = weights(&mesh, "visible", &dir.0);
    let figure = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj"));
    // Each mode against the body alone rigged the same way (robust's h is scaled by the
    // edge lengths, so its body's rows are not §4's).
    let (body_alone, _) = weights(figure, "visible", &dir.0.join("figure"));
    let (body_alone_robust, _) = weights(figure, "robust", &dir.0.join("figure-robust"));
    assert_eq!(robust.len(), rest.len(), "a W row a vertex");
    assert_eq!(
        body_alone.len(),
        pieces.body.len(),
        "the body is the figure"
    );
    for (v, row) in robust.iter().enumerate() {
        let sum: f64 = row.iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "robust: vertex {} weighted, its row summing to 1, not {sum}",
            v + 1
        );
    }
    assert!(
        !robust_stderr.contains("warning"),
        "robust warns of nothing: {robust_stderr}"
    );
    assert!(
        visible_stderr.contains("--weights robust binds them to the bones near them"),
        "visible warns of the caps' far bones, naming --weights robust: {visible_stderr}"
    );
    // The truth: the body's own rows, and for a piece's vertex its nearest body vertex's.
    let mut all: Vec<&Range<usize>> = (pieces.balls.iter().chain(&pieces.caps))
        .chain(&pieces.eyes)
        .chain([&pieces.jacket])
        .collect();
    all.sort_by_key(|r| r.start);
    let nearest: Vec<usize> = all
        .iter()
        .flat_map(|piece| nearest_body(&rest, &pieces.body, piece))
        .collect();
    let truth_of = |body: &[Vec<f64>]| {
        let mut truth = body.to_vec();
        truth.extend(nearest.iter().map(|&b| body[b].clone()));
        assert_eq!(
            truth.len(),
            rest.len(),
            "the pieces follow the body in order"
        );
        truth
    };
    let (truth_visible, truth_robust) = (truth_of(&body_alone), truth_of(&body_alone_robust));
    let poses: Vec<Vec<glam::DMat4>> = FRAMES
        .iter()
        .map(|&f| skeleton.bone_transforms_at(&bvh, Some(f)))
        .collect();
    let worst = |rows: &[Vec<f64>], truth: &[Vec<f64>], vertices: &Range<usize>| {
        deformation(&rest, &poses, rows, truth, vertices.clone(), height)
    };

    let body = (
        worst(&robust, &truth_robust, &pieces.body),
        worst(&visible, &truth_visible, &pieces.body),
    );
    println!(
        "body: {} vertices; worst deformation against its own weights: visible {:.2} %, robust {:.2} % of the height",
        pieces.body.len(),
        100.0 * body.1,
        100.0 * body.0
    );
    assert!(
        body.0 < 1e-9,
        "robust: no other piece changes the body's weights ({:.2e} of the height)",
        body.0
    );
    // What each piece must follow: its own limb's bones.
    let torso = [
        "Spine",
        "Chest",
        "Neck",
        "LeftShoulder",
        "RightShoulder",
        "LeftArm",
        "RightArm",
    ];
    let knee = |side: &str| bones_at(&bvh, &skeleton, &[&format!("{side}Leg")]);
    let elbow = |side: &str| bones_at(&bvh, &skeleton, &[&format!("{side}ForeArm")]);
    let limbs: [(&str, Vec<usize>, &Range<usize>); 11] = [
        ("left knee ball", knee("Left"), &pieces.balls[0]),
        ("right knee ball", knee("Right"), &pieces.balls[1]),
        ("left elbow ball", elbow("Left"), &pieces.balls[2]),
        ("right elbow ball", elbow("Right"), &pieces.balls[3]),
        ("left knee cap", knee("Left"), &pieces.caps[0]),
        ("right knee cap", knee("Right"), &pieces.caps[1]),
        ("left elbow cap", elbow("Left"), &pieces.caps[2]),
        ("right elbow cap", elbow("Right"), &pieces.caps[3]),
        (
            "left eye",
            bones_at(&bvh, &skeleton, &["Head"]),
            &pieces.eyes[0],
        ),
        (
            "right eye",
            bones_at(&bvh, &skeleton, &["Head"]),
            &pieces.eyes[1],
        ),
        ("jacket", bones_at(&bvh, &skeleton, &torso), &pieces.jacket),
    ];
    for (what, own, piece) in &limbs {
        let piece: &Range<usize> = piece;
        assert!(piece.len() > 100, "{what}: the piece is there");
        let off = |rows: &[Vec<f64>]| {
            piece
                .clone()
                .filter(|&v| !own.contains(&dominant(&rows[v])))
                .count()
        };
        let (robust_worst, visible_worst) = (
            worst(&robust, &truth_robust, piece),
            worst(&visible, &truth_visible, piece),
        );
        println!(
            "{what}: {} vertices; dominant bone off its limb: visible {}, robust {}; \
             worst deformation: visible {:.2} %, robust {:.2} % of the height",
            piece.len(),
            off(&visible),
            off(&robust),
            100.0 * visible_worst,
            100.0 * robust_worst
        );
        assert_eq!(
            off(&robust),
            0,
            "robust: every vertex of the {what} has its dominant bone among its own limb's {own:?}"
        );
        assert!(
            robust_worst <= 0.05,
            "robust: the {what} moves with the body round it (worst {:.2} % of the height; §16: at most 5 %)",
            100.0 * robust_worst
        );
        if what.contains("ball") {
            // A ball round a joint turns with the joint (§16): it keeps its shape, where
            // weights blended across it squash it when the joint bends.
            let (robust_squash, visible_squash) = (
                squash(&rest, &poses, &robust, piece.clone(), height),
                squash(&rest, &poses, &visible, piece.clone(), height),
            );
            println!(
                "{what}: its shape changes by up to {:.2e} (visible) and {:.2e} (robust) of the height",
                visible_squash, robust_squash
            );
            assert!(
                robust_squash < 1e-9,
                "robust: the {what} keeps its shape as the joint bends ({robust_squash:.2e} of the height)"
            );
            assert!(
                visible_squash > 1e-3,
                "visible (§4): the {what}'s weights blend across it and it squashes ({visible_squash:.2e})"
            );
        }
        if what.contains("cap") {
            assert!(
                off(&visible) > 20,
                "visible (§4): the {what}'s vertices that see only bones far down the limb follow them"
            );
            assert!(
                visible_worst > 0.1 && visible_worst > 4.0 * robust_worst,
                "visible (§4): the {what} tears when the limb bends (worst {:.2} % of the height, robust {:.2} %)",
                100.0 * visible_worst,
                100.0 * robust_worst
            );
        }
    }
}

#[test]
fn make_figure_pieces_writes_the_character_of_12_separate_pieces() {
    let dir = TempDir::new("weights-pieces-make-figure");
    let output = Command::new(env!("CARGO_BIN_EXE_make-figure"))
        .arg("--pieces")
        .arg(&dir.0)
        .output()
        .expect("runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let path = dir.0.join("figure-pieces.obj");
    assert_eq!(
        String::from_utf8_lossy(&output.stdout).trim_end(),
        path.display().to_string(),
        "it says what it wrote"
    );
    let (mesh, _, pieces) = character(Pieces::ALL);
    let written = std::fs::read_to_string(&path).expect("the file is there");
    assert_eq!(
        written,
        write_obj_text(&mesh),
        "the character of the docs' pictures"
    );
    let component = personviewer::rig::connected_components(mesh.vertex_count(), &mesh.edges());
    let count = component.iter().map(|&c| c as usize + 1).max();
    assert_eq!(
        count,
        Some(12),
        "body, 4 balls, 4 caps, 2 eyes and a jacket"
    );
    assert_eq!(
        pieces.jacket.end,
        mesh.vertex_count(),
        "the jacket comes last"
    );
}
