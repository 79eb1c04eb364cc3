//! The attachment of spec §4 before the solve: for every vertex its closest bones S, its
//! closest visible bones C and the distances to them (h = 1/d² of the closest visible one).
//! In: the mesh's positions and triangles, the skeleton's bones; out: [`Attachments`], and the
//! h and bones the solve uses ([`SolveInput`]: the spec's, except in the pieces that see no
//! bone).

use glam::DVec3;
use rayon::prelude::*;

use super::balls::ball_bone;
use super::carried::distance_to_nearest;
use super::occlusion::Occluders;
use super::segment::{closest_point_on_segment, distance};
use crate::model::mesh::ObjMesh;
use crate::model::skeleton::Skeleton;

/// Two distances tie when they differ by at most this fraction of the larger (§4).
pub const TIE_TOLERANCE: f64 = 1e-9;

/// A set of bones per vertex, stored flat: vertex i's bones (0-based, ascending) are
/// `bones[start[i]..start[i + 1]]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoneSets {
    pub start: Vec<u32>,
    pub bones: Vec<u32>,
}

impl BoneSets {
    pub fn row(&self, i: usize) -> &[u32] {
        &self.bones[self.start[i] as usize..self.start[i + 1] as usize]
    }

    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// True when `d` ties with `smaller` (≤ d): they differ by at most 1e-9 of the larger.
fn ties(smaller: f64, d: f64) -> bool {
    d - smaller <= TIE_TOLERANCE * d
}

/// S and C of a run of vertices in flat form, with each vertex's distance to its closest bone
/// and to its closest visible bone (None when it sees none).
pub(super) struct Attachments {
    pub closest: BoneSets,
    pub visible: BoneSets,
    pub closest_distance: Vec<f64>,
    pub visible_distance: Vec<Option<f64>>,
    /// `--weights robust`: per vertex, whether it lies on a piece with no bone inside it,
    /// whose rows of W are carried over from the surface it sits on ([`super::carried`]);
    /// empty for §4.
    pub carried: Vec<bool>,
    /// `--weights robust`: per vertex, what its h is multiplied by ([`HEAT_SCALE`] times its
    /// mean edge length squared); empty for §4.
    pub heat_scale: Vec<f64>,
    /// `--weights robust`: per vertex, the bone its piece turns with when the piece is a ball
    /// round a joint ([`super::balls`]); empty for §4.
    pub held: Vec<Option<u32>>,
}

impl Attachments {
    fn with_capacity(vertices: usize) -> Attachments {
        let sets = || BoneSets {
            start: {
                let mut start = Vec::with_capacity(vertices + 1);
                start.push(0);
                start
            },
            bones: Vec::with_capacity(vertices + vertices / 4),
        };
        Attachments {
            closest: sets(),
            visible: sets(),
            closest_distance: Vec::with_capacity(vertices),
            visible_distance: Vec::with_capacity(vertices),
            carried: Vec::new(),
            heat_scale: Vec::new(),
            held: Vec::new(),
        }
    }

    /// The attachments of consecutive runs of vertices as one.
    fn concatenate(pieces: Vec<Attachments>) -> Attachments {
        let vertices = pieces.iter().map(|p| p.closest_distance.len()).sum();
        let mut all = Attachments::with_capacity(vertices);
        for piece in pieces {
            for (sets, part) in [
                (&mut all.closest, &piece.closest),
                (&mut all.visible, &piece.visible),
            ] {
                let base = sets.bones.len() as u32;
                sets.bones.extend_from_slice(&part.bones);
                sets.start.extend(part.start[1..].iter().map(|&s| s + base));
            }
            all.closest_distance
                .extend_from_slice(&piece.closest_distance);
            all.visible_distance
                .extend_from_slice(&piece.visible_distance);
        }
        all
    }
}

/// Appends S, C and the distances of one vertex to `out`: bones in order of distance,
/// visibility tested from the nearest outwards until the first visible bone and the bones
/// tied with it are known. Only the bones `admitted` (all of them when `None`, as in §4)
/// count for C. Returns the distance of the closest admitted bone (∞ when none is).
#[allow(clippy::too_many_arguments)]
fn attach_vertex(
    vertex: u32,
    p: DVec3,
    skeleton: &Skeleton,
    occluders: &Occluders,
    admitted: Option<&[bool]>,
    order: &mut Vec<(f64, u32, DVec3)>,
    answers: &mut Vec<([u64; 3], bool)>,
    out: &mut Attachments,
) -> f64 {
    order.clear();
    answers.clear();
    for (j, bone) in skeleton.bones.iter().enumerate() {
        let q = closest_point_on_segment(p, bone.head, bone.tail);
        order.push((distance(p, q), j as u32, q));
    }
    let d_min = order.iter().map(|e| e.0).fold(f64::INFINITY, f64::min);
    let d_admitted = match admitted {
        None => d_min,
        Some(a) => order
            .iter()
            .filter(|e| a[e.1 as usize])
            .map(|e| e.0)
            .fold(f64::INFINITY, f64::min),
    };
    out.closest
        .bones
        .extend(order.iter().filter(|e| ties(d_min, e.0)).map(|e| e.1));
    out.closest.start.push(out.closest.bones.len() as u32);
    let visible_first = out.visible.bones.len();
    let mut visible_distance = None;
    // Bones nearest first, picked one at a time: most vertices see their closest bone, so a
    // full sort of all B distances would be wasted. A tested bone's distance becomes ∞.
    // The nearest untested bone, the lower-numbered one of equal distances: `order` is in
    // bone order and `<` keeps the first (distances are square roots, never NaN or −0, so
    // `<` orders them as `total_cmp` would).
    let nearest_untested = |order: &[(f64, u32, DVec3)]| {
        let mut nearest: Option<usize> = None;
        for (k, e) in order.iter().enumerate() {
            if e.0.is_finite() && nearest.is_none_or(|n| e.0 < order[n].0) {
                nearest = Some(k);
            }
        }
        nearest.map(|k| (k, order[k]))
    };
    while let Some((k, (d, j, q))) = nearest_untested(order) {
        if let Some(dv) = visible_distance {
            if !ties(dv, d) {
                break;
            }
        }
        // A bone at distance 0 is visible (§4). Bones that meet at a joint often have the
        // same closest point, the joint: the same segment, whose answer is known (a quarter
        // of person-small's queries). Compared bit for bit, so that the answer reused is the
        // one the query would give.
        if admitted.is_some_and(|a| !a[j as usize]) {
            order[k].0 = f64::INFINITY;
            continue;
        }
        let key = q.to_array().map(f64::to_bits);
        let seen = answers.iter().find(|a| a.0 == key).map(|a| a.1);
        let visible = d == 0.0
            || seen.unwrap_or_else(|| {
                let visible = !occluders.blocked(vertex, p, q);
                answers.push((key, visible));
                visible
            });
        if visible {
            out.visible.bones.push(j);
            visible_distance.get_or_insert(d);
        }
        order[k].0 = f64::INFINITY;
    }
    out.visible.bones[visible_first..].sort_unstable();
    out.visible.start.push(out.visible.bones.len() as u32);
    out.closest_distance.push(d_min);
    out.visible_distance.push(visible_distance);
    d_admitted
}

/// S, C and the distances of every vertex: the visibility queries on all cores, in runs of
/// vertices each into flat S and C (not two Vecs per vertex: a million vertices would mean two
/// million allocations).
pub(super) fn attach_all(
    mesh: &ObjMesh,
    triangles: &[[u32; 3]],
    skeleton: &Skeleton,
) -> Attachments {
    let occluders = Occluders::new(&mesh.positions, triangles);
    const RUN: usize = 512;
    let pieces: Vec<Attachments> = mesh
        .positions
        .par_chunks(RUN)
        .enumerate()
        .map(|(run, positions)| {
            let mut out = Attachments::with_capacity(positions.len());
            let mut order = Vec::with_capacity(skeleton.bones.len());
            let mut answers = Vec::with_capacity(skeleton.bones.len());
            for (k, &p) in positions.iter().enumerate() {
                let vertex = (run * RUN + k) as u32;
                attach_vertex(
                    vertex,
                    p,
                    skeleton,
                    &occluders,
                    None,
                    &mut order,
                    &mut answers,
                    &mut out,
                );
            }
            out
        })
        .collect();
    // The tree (a quarter of a GB at a million vertices) is dropped here, before the
    // factorisation's peak.
    Attachments::concatenate(pieces)
}

impl Attachments {
    /// h of §4: `1/d²` of the closest visible bone (∞ on a bone), 0 when none is visible;
    /// under robust times the vertex's [`Attachments::heat_scale`].
    pub fn heat(&self) -> Vec<f64> {
        self.visible_distance
            .iter()
            .enumerate()
            .map(|(i, a)| match a {
                Some(d) => self.heat_scale.get(i).map_or(1.0, |&s| s) / (d * d),
                None => 0.0,
            })
            .collect()
    }
}

/// The h and the bones (C) the solve uses. They are the spec's, except in a connected piece of
/// the mesh in which no vertex sees a bone: that would make the system singular, so there (for
/// the solve only; h.out and C.out keep the spec's values) S stands in for C and `1/d²` of the
/// closest bone for h (§4). Robust's carried pieces (no bone inside) are solved so too, but
/// their rows are replaced after the solve, so they are not reported as the fallback's —
/// unless every piece is carried, when nothing can carry them.
pub(super) struct SolveInput<'a> {
    attachments: &'a Attachments,
    /// Whether each vertex lies in a piece that sees no bone: S and `1/d²` in the solve.
    blind: Vec<bool>,
    /// Of those, the vertices whose rows the fallback gives (kept by the rig as
    /// [`super::Rig::fallback`]): all but the carried ones.
    pub fallback: Vec<bool>,
    /// h as the solve uses it.
    pub heat: Vec<f64>,
    /// How many pieces, and vertices in them, took the fallback.
    pub fallback_pieces: usize,
    pub fallback_vertices: usize,
}

impl<'a> SolveInput<'a> {
    /// `heat` is h of §4 ([`Attachments::heat`]); `component` the piece of each vertex.
    pub fn new(attachments: &'a Attachments, heat: &[f64], component: &[u32]) -> SolveInput<'a> {
        let component_count = component.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
        let mut piece_sees = vec![false; component_count];
        for (i, a) in attachments.visible_distance.iter().enumerate() {
            if a.is_some() {
                piece_sees[component[i] as usize] = true;
            }
        }
        let blind: Vec<bool> = component.iter().map(|&c| !piece_sees[c as usize]).collect();
        let mut heat = heat.to_vec();
        for (i, _) in blind.iter().enumerate().filter(|(_, &b)| b) {
            let d = attachments.closest_distance[i];
            heat[i] = 1.0 / (d * d);
        }
        let carried = &attachments.carried;
        let carrying = carried.contains(&true) && carried.contains(&false);
        let fallback: Vec<bool> = (0..blind.len())
            .map(|i| blind[i] && !(carrying && carried[i]))
            .collect();
        let mut fallback_piece = vec![false; component_count];
        for (i, _) in fallback.iter().enumerate().filter(|(_, &f)| f) {
            fallback_piece[component[i] as usize] = true;
        }
        SolveInput {
            attachments,
            blind,
            fallback_vertices: fallback.iter().filter(|&&f| f).count(),
            fallback,
            heat,
            fallback_pieces: fallback_piece.iter().filter(|&&f| f).count(),
        }
    }

    /// The bones vertex `i` is bound to in the solve: C, or S in a blind piece.
    pub fn bones(&self, i: usize) -> &[u32] {
        if self.blind[i] {
            self.attachments.closest.row(i)
        } else {
            self.attachments.visible.row(i)
        }
    }
}

/// Robust's h is this many times (edge length / d)² (see [`heat_scale`]): measured on the
/// rigged characters of docs/weights-measured.md, 5 to 20 all beat 1/d² in units and 10
/// is the middle (CesiumMan's worst 5.4 % → 4.5 % of the height, the mannequin's 7.1 % →
/// 2.7 %).
pub const HEAT_SCALE: f64 = 10.0;

/// What a visible bone must not be farther than, beyond the closest bone, for `--weights
/// robust` (spec §16) to bind a vertex to it, as a fraction of the figure's height; also the
/// gap from which `visible` warns.
pub const FAR_VISIBLE: f64 = 0.1;

/// How near another piece's border a piece's open border must come, as a fraction of the
/// figure's height, to be joined to it in `--weights robust`'s mesh graph (spec §16: the
/// weights are continuous where pieces touch): 3 %, a few edges of a character's mesh.
pub const TOUCHING: f64 = 0.03;

/// The figure's height for [`FAR_VISIBLE`]: the largest side of the mesh's bounding box.
pub fn height(positions: &[DVec3]) -> f64 {
    let (min, max) = positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    (max - min).max_element().max(0.0)
}

/// S, C and the distances for `--weights robust` (spec §16). Each vertex takes its bones
/// from the bones of its own piece (the connected piece of the mesh it lies on, `component`):
///
/// - a piece's bones are those that pass inside it ([`bones_inside`]): the fingers of a hand
///   that hangs beside a shin are not the shin's, nor is the shoulder under a robot's head
///   the head's, however near they are;
/// - visibility is tested against the vertex's piece's triangles only, so another piece — a
///   boot over a foot, a jacket over an arm, the body round a joint's sphere — hides nothing;
/// - a visible bone counts only when it is at most `cap` farther than the piece's closest
///   bone and at most twice as far, else the vertex is bound to its closest bones of the
///   piece (as C, h = 1/d² of the closest). (The cap alone lets a piece hidden in one knee
///   take the other leg, 2.1 units away, when its own knee's bones are behind it: within 10 %
///   of a 16.5-unit figure's height of the closest bone at 0.3; twice the closest distance
///   does not.)
///
/// A piece with no bone inside it (an eye, a bolt, a button, a cap over a joint) is marked
/// `carried`: after the solve its rows are carried over from the surface it sits on; for the
/// solve it is one of §4's blind pieces (no C). But one that comes nearer to a bone than to
/// any piece with bones takes every bone as its own ([`adopt_far_pieces`]). One occlusion tree
/// for each piece, over that piece's vertices alone.
pub(super) fn attach_robust(
    mesh: &ObjMesh,
    triangles: &[[u32; 3]],
    skeleton: &Skeleton,
    component: &[u32],
    cap: f64,
) -> Attachments {
    let pieces = component.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut vertices: Vec<Vec<u32>> = vec![Vec::new(); pieces];
    for (v, &c) in component.iter().enumerate() {
        vertices[c as usize].push(v as u32);
    }
    let mut piece_triangles: Vec<Vec<[u32; 3]>> = vec![Vec::new(); pieces];
    for t in triangles {
        piece_triangles[component[t[0] as usize] as usize].push(*t);
    }
    let mut shapes: Vec<PieceShape> = vertices
        .into_par_iter()
        .zip(piece_triangles.into_par_iter())
        .map(|(vertices, triangles)| {
            let positions: Vec<DVec3> = vertices
                .iter()
                .map(|&v| mesh.positions[v as usize])
                .collect();
            // Local numbers: a vertex's index in `vertices` (ascending, so a binary search).
            let local_triangles: Vec<[u32; 3]> = triangles
                .iter()
                .map(|t| t.map(|v| vertices.binary_search(&v).expect("in its piece") as u32))
                .collect();
            let inside = bones_inside(&positions, &local_triangles, skeleton);
            PieceShape {
                vertices,
                positions,
                triangles: local_triangles,
                inside,
            }
        })
        .collect();
    adopt_far_pieces(mesh, skeleton, &mut shapes);
    let per_piece: Vec<(Vec<u32>, Attachments)> = shapes
        .into_par_iter()
        .map(|shape| {
            let PieceShape {
                vertices,
                positions,
                triangles: local_triangles,
                inside,
            } = shape;
            let boned = inside.contains(&true);
            let held = ball_bone(&positions, &local_triangles, skeleton, mesh.vertex_count());
            let occluders = Occluders::new(&positions, &local_triangles);
            let mut out = Attachments::with_capacity(positions.len());
            out.carried = vec![!boned; positions.len()];
            out.held = vec![held; positions.len()];
            let mut order = Vec::with_capacity(skeleton.bones.len());
            let mut answers = Vec::with_capacity(skeleton.bones.len());
            for (k, &p) in positions.iter().enumerate() {
                // Only the piece's own bones are tried for C: on a carried piece none, so no
                // visibility query at all.
                let d = attach_vertex(
                    k as u32,
                    p,
                    skeleton,
                    &occluders,
                    Some(&inside),
                    &mut order,
                    &mut answers,
                    &mut out,
                );
                // C: the visible bones of the piece within the caps of its closest bone, else
                // the piece's closest bones.
                let near = out.visible_distance[k].is_some_and(|dv| dv - d <= cap.min(d));
                if boned && !near {
                    let row = out.visible.start[k] as usize;
                    out.visible.bones.truncate(row);
                    out.visible.bones.extend(
                        skeleton
                            .bones
                            .iter()
                            .enumerate()
                            .filter(|&(j, b)| {
                                inside[j]
                                    && ties(
                                        d,
                                        distance(p, closest_point_on_segment(p, b.head, b.tail)),
                                    )
                            })
                            .map(|(j, _)| j as u32),
                    );
                    out.visible.start[k + 1] = out.visible.bones.len() as u32;
                    out.visible_distance[k] = Some(d);
                }
            }
            (vertices, out)
        })
        .collect();
    // Back into the mesh's order.
    let mut row_of = vec![(0usize, 0usize); mesh.vertex_count()];
    for (piece, (vertices, _)) in per_piece.iter().enumerate() {
        for (k, &v) in vertices.iter().enumerate() {
            row_of[v as usize] = (piece, k);
        }
    }
    let mut all = Attachments::with_capacity(mesh.vertex_count());
    all.carried = Vec::with_capacity(mesh.vertex_count());
    all.held = Vec::with_capacity(mesh.vertex_count());
    all.heat_scale = heat_scale(&mesh.positions, triangles);
    for &(piece, k) in &row_of {
        let a = &per_piece[piece].1;
        for (sets, part) in [
            (&mut all.closest, &a.closest),
            (&mut all.visible, &a.visible),
        ] {
            sets.bones.extend_from_slice(part.row(k));
            sets.start.push(sets.bones.len() as u32);
        }
        all.closest_distance.push(a.closest_distance[k]);
        all.visible_distance.push(a.visible_distance[k]);
        all.carried.push(a.carried[k]);
        all.held.push(a.held[k]);
    }
    all
}

/// One piece of the mesh for [`attach_robust`]: its vertices (ascending), their positions, its
/// triangles in those local numbers, and which bones are its own.
struct PieceShape {
    vertices: Vec<u32>,
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    inside: Vec<bool>,
}

/// A piece with no bone inside that comes nearer to a bone than to every vertex of the pieces
/// with bones takes every bone as its own instead of being carried: it sits on the skeleton,
/// not on a surface. (The vertices stand for the surface, as they do for the carry itself.) A
/// robot's armour of small plates round each bone (BrainStem's: 147 of its 359 pieces without
/// a bone inside) has no boned surface near a plate, and carried by the nearest one a plate
/// behind the elbow followed the fingers half an arm away; a ball round a joint that the
/// joint's bones pierce is bound to those bones. An eye, a bolt or a cap inside a limb lies
/// nearer to the skin round it than to any bone, and is carried.
fn adopt_far_pieces(mesh: &ObjMesh, skeleton: &Skeleton, shapes: &mut [PieceShape]) {
    let boned: Vec<bool> = shapes.iter().map(|s| s.inside.contains(&true)).collect();
    if !boned.contains(&false) {
        return;
    }
    let mut source = vec![false; mesh.vertex_count()];
    for (shape, _) in shapes.iter().zip(&boned).filter(|(_, &b)| b) {
        for &v in &shape.vertices {
            source[v as usize] = true;
        }
    }
    // One search over the vertices of every piece without bones, then each piece's nearest.
    let boneless: Vec<usize> = (0..shapes.len()).filter(|&k| !boned[k]).collect();
    let queries: Vec<DVec3> = boneless
        .iter()
        .flat_map(|&k| shapes[k].positions.iter().copied())
        .collect();
    let mut to_surface = distance_to_nearest(&mesh.positions, &source, &queries).into_iter();
    for k in boneless {
        let shape = &mut shapes[k];
        let surface = to_surface
            .by_ref()
            .take(shape.positions.len())
            .fold(f64::INFINITY, f64::min);
        let bone = shape
            .positions
            .iter()
            .flat_map(|&p| {
                skeleton
                    .bones
                    .iter()
                    .map(move |b| distance(p, closest_point_on_segment(p, b.head, b.tail)))
            })
            .fold(f64::INFINITY, f64::min);
        if bone < surface {
            shape.inside = vec![true; skeleton.bones.len()];
        }
    }
}

/// What robust multiplies h by: [`HEAT_SCALE`] times the square of the mean length of the
/// edges of the vertex's triangles (1 for a vertex in none). §4's h = 1/d² has the units of
/// 1/length², L none, so §4's weights depend on the mesh's unit and resolution: a character in
/// metres (d about 0.05) is bound almost to one bone a vertex, the same one in centimetres
/// blurred across the body. e²/d² is the same in any unit and at any resolution, as the
/// area-normalised Laplacian of Baran and Popović's bone heat makes it (the combinatorial L is
/// about 1.5 e² times that Laplacian on an even mesh).
fn heat_scale(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut sum = vec![0.0; positions.len()];
    let mut count = vec![0u32; positions.len()];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let length = positions[a].distance(positions[b]);
            for v in [a, b] {
                sum[v] += length;
                count[v] += 1;
            }
        }
    }
    sum.iter()
        .zip(&count)
        .map(|(&s, &n)| {
            let e = s / f64::from(n.max(1));
            if n > 0 && e > 0.0 {
                HEAT_SCALE * e * e
            } else {
                1.0
            }
        })
        .collect()
}

/// How many of the 9 points along a bone must lie inside a piece for the bone to be the
/// piece's: a third of it. A bone that only touches a piece at one end (an IK rig's bone from
/// the root on the floor to a foot, which runs through the air between the feet) is not the
/// foot's: on Quaternius' Male_Casual one point let it take the heels (40 % of the height in
/// random poses), three do not (24 %).
const INSIDE_POINTS: usize = 3;

/// Which bones pass inside the piece of `triangles`: those with [`INSIDE_POINTS`] of 9 points
/// along the bone (its ends included) that one of three rays from them, along +x, +y and +z,
/// finds inside — crossing the piece's surface an odd number of times. On a closed piece the
/// three agree; an open one (a jacket's sleeve, a head with an open neck) encloses a bone
/// where its surface lies round it on some side. (Rays, not exact predicates: which piece a
/// bone belongs to, not §4's visibility.)
fn bones_inside(positions: &[DVec3], triangles: &[[u32; 3]], skeleton: &Skeleton) -> Vec<bool> {
    let (min, max) = triangles.iter().flatten().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &v| (lo.min(positions[v as usize]), hi.max(positions[v as usize])),
    );
    // Off the round numbers meshes are made of, so that no ray runs along an edge.
    let nudge = (max - min) * DVec3::new(1.37e-7, 2.91e-7, 4.19e-7);
    let corners: Vec<[DVec3; 3]> = triangles
        .iter()
        .map(|t| t.map(|v| positions[v as usize]))
        .collect();
    let boxes: Vec<(DVec3, DVec3)> = corners
        .iter()
        .map(|&[a, b, c]| (a.min(b).min(c), a.max(b).max(c)))
        .collect();
    skeleton
        .bones
        .iter()
        .map(|bone| {
            let inside = |s: usize| {
                let x = bone.head.lerp(bone.tail, s as f64 / 8.0) + nudge;
                x.cmpge(min).all()
                    && x.cmple(max).all()
                    && (0..3).any(|axis| crossings(&corners, &boxes, x, axis) % 2 == 1)
            };
            // Counted until the answer is known either way, the middle of the bone first.
            let (mut found, mut left) = (0, 9);
            for s in [4, 2, 6, 1, 3, 5, 7, 0, 8] {
                left -= 1;
                found += usize::from(inside(s));
                if found >= INSIDE_POINTS || found + left < INSIDE_POINTS {
                    break;
                }
            }
            found >= INSIDE_POINTS
        })
        .collect()
}

/// How many triangles (their `corners`, and `boxes` round them) the ray from `x` along +axis
/// crosses.
fn crossings(corners: &[[DVec3; 3]], boxes: &[(DVec3, DVec3)], x: DVec3, axis: usize) -> usize {
    let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
    corners
        .iter()
        .zip(boxes)
        .filter(|&(&[a, b, c], &(lo, hi))| {
            if hi[axis] < x[axis] || x[u] < lo[u] || x[u] > hi[u] || x[w] < lo[w] || x[w] > hi[w] {
                return false;
            }
            // Where (x_u, x_w) lies in the triangle's shadow on the u–w plane.
            let edge =
                |p: DVec3, q: DVec3| (q[u] - p[u]) * (x[w] - p[w]) - (q[w] - p[w]) * (x[u] - p[u]);
            let (e0, e1, e2) = (edge(a, b), edge(b, c), edge(c, a));
            let inside = (e0 > 0.0 && e1 > 0.0 && e2 > 0.0) || (e0 < 0.0 && e1 < 0.0 && e2 < 0.0);
            if !inside {
                return false;
            }
            // The plane's point above (x_u, x_w), ahead of x along the axis.
            let n = (b - a).cross(c - a);
            n[axis] != 0.0 && {
                let t = (n.dot(a) - n[u] * x[u] - n[w] * x[w]) / n[axis];
                t > x[axis]
            }
        })
        .count()
}

/// The vertices of §4 whose closest visible bone is farther than their closest bone by more
/// than [`FAR_VISIBLE`] of the height (spec §16's warning), as a flag a vertex.
pub(super) fn far_visible(attachments: &Attachments, height: f64) -> Vec<bool> {
    attachments
        .visible_distance
        .iter()
        .zip(&attachments.closest_distance)
        .map(|(dv, &d)| dv.is_some_and(|dv| dv - d > FAR_VISIBLE * height))
        .collect()
}
