//! A character of pieces and layers made from the default figure (spec §16), for the tests and
//! pictures of `--weights robust` that must run with nothing beside the repository: the body,
//! then (as pieces of their own, each a separate connected part of the mesh)
//!
//! - **joint balls and caps**, hidden by the body: a small closed sphere round each knee and
//!   elbow joint (the joint's bones run through it), and beside it a cap, a sphere in front of
//!   the knee (like a kneecap) and behind the elbow. The ball hides the joint's bones from the
//!   cap, and the cap's own surface hides the rest of the limb near it, so §4 binds the cap to
//!   the bones it sees down the limb's inside — the hips' and the foot's from the knee, the
//!   hand's and the shoulder's from the elbow — and the cap tears when the limb bends, as a
//!   robot's joint spheres do;
//! - **eyes**: two spheres half sunk into the front of the head;
//! - **a jacket**: the body's surface over the torso and the upper arms, moved out along its
//!   normals, an open shell (no bone can be seen from it past the body: §4's fallback piece).
//!
//! [`character`] says which vertices are which piece.

use std::ops::Range;

use glam::DVec3;

use super::generate;
use crate::model::mesh::{Corner, ObjMesh};
use crate::model::motion::Bvh;
use crate::model::skeleton::Skeleton;

/// Which pieces [`character`] adds to the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pieces {
    pub joint_caps: bool,
    pub eyes: bool,
    pub jacket: bool,
}

impl Pieces {
    /// Every piece.
    pub const ALL: Pieces = Pieces {
        joint_caps: true,
        eyes: true,
        jacket: true,
    };
}

/// The vertices (0-based, ranges of the mesh) of each piece added to the figure; a range is
/// empty when the piece was not asked for.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PieceVertices {
    /// The figure's own skin: the first vertices, as [`generate`] makes them.
    pub body: Range<usize>,
    /// Left knee, right knee, left elbow, right elbow: the balls round the joints.
    pub balls: [Range<usize>; 4],
    /// In the same order: the caps beside them.
    pub caps: [Range<usize>; 4],
    /// Left eye, right eye.
    pub eyes: [Range<usize>; 2],
    pub jacket: Range<usize>,
}

/// Rings of latitude (poles excluded) and points on each of a piece's sphere.
const RINGS: usize = 11;
const SEGMENTS: usize = 16;
/// Vertices of one sphere of [`add_sphere`].
pub const SPHERE_VERTICES: usize = RINGS * SEGMENTS + 2;
/// How far the jacket stands off the body, along the body's normals (units; the figure is
/// about 16.5 tall).
pub const JACKET_GAP: f64 = 0.08;

/// The default figure with `pieces`, its motion, and which vertices each piece has.
pub fn character(pieces: Pieces) -> (ObjMesh, Bvh, PieceVertices) {
    let (mut mesh, bvh) = generate();
    let body = mesh.positions.clone();
    let normals = mesh.normals.clone();
    let triangles = mesh.triangles();
    let rest = Skeleton::new(&bvh).rest_positions();
    let at = |name: &str| {
        let node = bvh
            .nodes
            .iter()
            .position(|n| n.name == name)
            .unwrap_or_else(|| panic!("the default figure has a node {name}"));
        rest[node]
    };
    // The limb's radius at a joint: the distance from it to the nearest point of the skin.
    let radius_at = |p: DVec3| {
        body.iter()
            .map(|q| q.distance(p))
            .fold(f64::INFINITY, f64::min)
    };
    let mut out = PieceVertices {
        body: 0..body.len(),
        ..Default::default()
    };
    if pieces.joint_caps {
        let joints = [
            ("LeftLeg", DVec3::Z),
            ("RightLeg", DVec3::Z),
            ("LeftForeArm", -DVec3::Z),
            ("RightForeArm", -DVec3::Z),
        ];
        for (k, (name, side)) in joints.into_iter().enumerate() {
            let joint = at(name);
            let r = radius_at(joint);
            // The ball to 0.3 r from the joint; the cap from 0.4 r to 0.84 r off the bone's
            // line: inside the limb, clear of the ball.
            out.balls[k] = add_sphere(&mut mesh, joint, 0.3 * r);
            out.caps[k] = add_sphere(&mut mesh, joint + 0.62 * r * side, 0.22 * r);
        }
    }
    if pieces.eyes {
        let (neck, top) = (at("Head"), at("Head") + DVec3::new(0.0, 2.2, 0.0));
        let y = neck.y + 0.5 * (top.y - neck.y);
        for (k, x) in [0.3, -0.3].into_iter().enumerate() {
            // The front of the head there: the skin's largest z near (x, y).
            let front = body
                .iter()
                .filter(|p| (p.x - x).abs() < 0.2 && (p.y - y).abs() < 0.2)
                .map(|p| p.z)
                .fold(f64::NEG_INFINITY, f64::max);
            out.eyes[k] = add_sphere(&mut mesh, DVec3::new(x, y, front - 0.06), 0.16);
        }
    }
    if pieces.jacket {
        // The torso from the waist up and the upper arms, to a little short of the elbows.
        let waist = at("Spine").y;
        let shoulder = at("LeftArm");
        let top = shoulder.y + 0.5 * radius_at(shoulder);
        let sleeve = at("LeftForeArm").x - 0.6;
        let inside = |p: DVec3| p.y >= waist && p.y <= top && p.x.abs() <= sleeve;
        let chosen: Vec<&[u32; 3]> = triangles
            .iter()
            .filter(|t| t.iter().all(|&v| inside(body[v as usize])))
            .collect();
        let first = mesh.positions.len();
        let mut number = vec![u32::MAX; body.len()];
        for t in chosen {
            let corners = t.map(|v| {
                let v = v as usize;
                if number[v] == u32::MAX {
                    number[v] = mesh.positions.len() as u32;
                    mesh.positions.push(body[v] + JACKET_GAP * normals[v]);
                    mesh.normals.push(normals[v]);
                }
                number[v]
            });
            push_face(&mut mesh, &corners);
        }
        out.jacket = first..mesh.positions.len();
    }
    (mesh, bvh, out)
}

/// A closed sphere of [`SPHERE_VERTICES`] vertices (poles and rings), triangles
/// counter-clockwise seen from outside, normals outward; returns its vertices.
pub fn add_sphere(mesh: &mut ObjMesh, centre: DVec3, radius: f64) -> Range<usize> {
    let first = mesh.positions.len() as u32;
    let mut push = |n: DVec3| {
        mesh.positions.push(centre + radius * n);
        mesh.normals.push(n);
    };
    push(DVec3::Y);
    for ring in 1..=RINGS {
        let polar = std::f64::consts::PI * ring as f64 / (RINGS + 1) as f64;
        for s in 0..SEGMENTS {
            let azimuth = std::f64::consts::TAU * s as f64 / SEGMENTS as f64;
            push(DVec3::new(
                polar.sin() * azimuth.cos(),
                polar.cos(),
                -polar.sin() * azimuth.sin(),
            ));
        }
    }
    push(-DVec3::Y);
    let ring_point = |ring: usize, s: usize| first + 1 + (ring * SEGMENTS + s % SEGMENTS) as u32;
    let bottom = first + SPHERE_VERTICES as u32 - 1;
    for s in 0..SEGMENTS {
        push_face(mesh, &[first, ring_point(0, s), ring_point(0, s + 1)]);
        for ring in 0..RINGS - 1 {
            let (a, b) = (ring_point(ring, s), ring_point(ring, s + 1));
            let (c, d) = (ring_point(ring + 1, s), ring_point(ring + 1, s + 1));
            push_face(mesh, &[a, c, d]);
            push_face(mesh, &[a, d, b]);
        }
        push_face(
            mesh,
            &[
                ring_point(RINGS - 1, s),
                bottom,
                ring_point(RINGS - 1, s + 1),
            ],
        );
    }
    first as usize..mesh.positions.len()
}

/// A face whose corners use vertex k and normal k (one normal per vertex, as the figure has).
fn push_face(mesh: &mut ObjMesh, vertices: &[u32]) {
    for &v in vertices {
        mesh.corners.push(Corner {
            v,
            vt: None,
            vn: Some(v),
        });
    }
    mesh.face_start.push(mesh.corners.len() as u32);
}
