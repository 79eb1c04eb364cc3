//! The rig: the attachment of spec §4 — closest bones S, closest visible bones C, heat h, the
//! graph Laplacian L of the mesh and the weights W, all in f64. In: the mesh (positions,
//! triangles, edges) and the skeleton's bones; out: a [`Rig`], which the skinning and the §5
//! writers read.
//!
//! The stages, one file each: [`attachment`] (S, C and the distances, by visibility queries
//! against the [`occlusion`] tree), [`laplacian`] (L and the mesh's connected pieces) and
//! [`solve`] (`(L + Δ(h)) W = Δ(h) C`, β = 1, for all B bones with one sparse Cholesky
//! factorisation and B solves). Pieces of the mesh from which no bone is visible take the
//! fallback of §4 (S as C, 1/d² of the closest bone as h) for the solve only. [`seams`] rigs
//! a glTF's or FBX's vertices that share a position as one point (§15). `--weights robust`
//! (§16) attaches each piece to the bones inside it ([`attachment`]), joins the borders where
//! pieces touch ([`touching`]), carries the pieces with no bone inside on the surface
//! nearest them ([`carried`]) and turns a ball round a joint with the joint ([`balls`]).

mod attachment;
mod balls;
mod carried;
pub mod exact;
mod laplacian;
pub mod occlusion;
mod seams;
mod segment;
mod solve;
mod touching;

use std::borrow::Cow;
use std::time::{Duration, Instant};

use crate::error::Error;
use crate::model::mesh::ObjMesh;
use crate::model::skeleton::Skeleton;
use attachment::{attach_all, attach_robust, far_visible, height, Attachments, SolveInput};
use solve::{solve_weights, Pattern};

pub use attachment::{BoneSets, FAR_VISIBLE, TIE_TOLERANCE, TOUCHING};
pub use segment::{closest_point_on_segment, distance};

/// Which attachment the rig computes (`--weights`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Attachment {
    /// §4 exactly: the closest bones a vertex can see past every triangle of the mesh.
    #[default]
    Visible,
    /// §16: each vertex bound to the bones inside its own piece of the mesh, visibility
    /// tested against that piece only, and a visible bone only when not more than
    /// [`FAR_VISIBLE`] of the height farther than the piece's closest and not more than twice
    /// as far (else the piece's closest bones); a piece with no bone inside is carried by the
    /// surface nearest it, and a ball round a joint turns with the joint: for characters of
    /// several pieces and layers.
    Robust,
}
pub use laplacian::{connected_components, Laplacian};
pub use seams::Seams;

/// From this many vertices on, each stage of the rig says on stderr that it has begun (§9:
/// progress for steps that take over about a second).
const PROGRESS_VERTICES: usize = 200_000;

/// Where the time of a rig went.
#[derive(Clone, Copy, Debug, Default)]
pub struct RigTimings {
    /// Distances, S, C and h (the visibility queries dominate), with [`RigTimings::graph`]
    /// beside them: the wall time until both are done.
    pub visibility: Duration,
    /// L, the mesh's pieces, and the ordering and symbolic factorisation of the system's
    /// pattern: run beside the visibility, so inside [`RigTimings::visibility`]'s wall time.
    pub graph: Duration,
    /// After the visibility: the system's values and right-hand sides, and the numeric
    /// Cholesky factorisation.
    pub factorisation: Duration,
    /// The B triangular solves, and W laid out from their solution.
    pub solves: Duration,
}

/// The attachment of a mesh to a skeleton.
#[derive(Clone, Debug)]
pub struct Rig {
    pub vertex_count: usize,
    pub bone_count: usize,
    /// S: the closest bones of each vertex.
    pub closest: BoneSets,
    /// C: the closest visible bones of each vertex (empty when none is visible).
    pub visible: BoneSets,
    /// h_i = 1/d_i² of the closest visible bone (∞ at distance 0), 0 when none is visible.
    pub heat: Vec<f64>,
    pub laplacian: Laplacian,
    /// W, column-major: the weight of vertex i on bone j is `weights[j * vertex_count + i]`.
    pub weights: Vec<f64>,
    /// Connected pieces in which no vertex sees a bone, and their vertices (§4 fallback).
    pub fallback_components: usize,
    pub fallback_vertices: usize,
    /// Per vertex: whether it lies in one of those pieces (its row of W came from the
    /// fallback). The visibility view of §11 colours these vertices.
    pub fallback: Vec<bool>,
    /// Per vertex, for §4 (`visible`): whether its closest visible bone is farther than its
    /// closest bone by more than [`FAR_VISIBLE`] of the height (spec §16's warning); all
    /// false for `robust`, which binds such vertices to their closest bones.
    pub far_visible: Vec<bool>,
    pub timings: RigTimings,
}

impl Rig {
    /// The rig without its weights, as [`rig_beside`] hands it on.
    pub fn before_weights(&self) -> BeforeWeights<'_> {
        BeforeWeights {
            vertex_count: self.vertex_count,
            closest: &self.closest,
            visible: &self.visible,
            heat: &self.heat,
            laplacian: &self.laplacian,
        }
    }
    /// W_ij (0-based vertex and bone).
    pub fn weight(&self, vertex: usize, bone: usize) -> f64 {
        self.weights[bone * self.vertex_count + vertex]
    }

    /// Row i of W, all B bones in order.
    pub fn weight_row(&self, vertex: usize) -> Vec<f64> {
        (0..self.bone_count)
            .map(|j| self.weight(vertex, j))
            .collect()
    }
}

/// What the rig knows before its weights: S, C, h and L, all final (what the §5 files of
/// them need), handed to the work that [`rig_beside`] runs beside the factorisation.
#[derive(Clone, Copy)]
pub struct BeforeWeights<'a> {
    pub vertex_count: usize,
    /// S: the closest bones of each vertex.
    pub closest: &'a BoneSets,
    /// C: the closest visible bones of each vertex.
    pub visible: &'a BoneSets,
    /// h (as §4 and h.out have it).
    pub heat: &'a [f64],
    pub laplacian: &'a Laplacian,
}

/// Computes S, C, h, L and W for `mesh` bound to `skeleton`. `progress` gets a line for each
/// stage of a large rig (§9: progress for steps that take over about a second).
pub fn rig(
    mesh: &ObjMesh,
    skeleton: &Skeleton,
    progress: &mut dyn FnMut(&str),
) -> Result<Rig, Error> {
    rig_from_parts(
        mesh,
        None,
        None,
        skeleton,
        Attachment::Visible,
        progress,
        |_| (),
    )
    .map(|(rig, ())| rig)
}

/// [`rig_with_topology`] with the attachment of `--weights` (spec §4 or §16).
pub fn rig_with(
    mesh: &ObjMesh,
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    skeleton: &Skeleton,
    attachment: Attachment,
    progress: &mut dyn FnMut(&str),
) -> Result<Rig, Error> {
    rig_from_parts(
        mesh,
        Some(triangles),
        Some(edges),
        skeleton,
        attachment,
        progress,
        |_| (),
    )
    .map(|(rig, ())| rig)
}

/// [`rig_beside`] with the attachment of `--weights` (spec §4 or §16).
pub fn rig_beside_with<R: Send>(
    mesh: &ObjMesh,
    skeleton: &Skeleton,
    attachment: Attachment,
    progress: &mut dyn FnMut(&str),
    beside: impl FnOnce(BeforeWeights<'_>) -> R + Send,
) -> Result<(Rig, R), Error> {
    rig_from_parts(mesh, None, None, skeleton, attachment, progress, beside)
}

/// [`rig`], with `beside` run on S, C, h and L as soon as they are known, on a core that the
/// numeric factorisation (one core) would leave idle: `--write` lays out S.out, C.out, h.out
/// and L.out there. Its result comes back with the rig; when the rig fails after it ran, the
/// result is dropped.
pub fn rig_beside<R: Send>(
    mesh: &ObjMesh,
    skeleton: &Skeleton,
    progress: &mut dyn FnMut(&str),
    beside: impl FnOnce(BeforeWeights<'_>) -> R + Send,
) -> Result<(Rig, R), Error> {
    rig_beside_with(mesh, skeleton, Attachment::Visible, progress, beside)
}

/// [`rig`] with the mesh's `triangles()` and `edges()` already made (the scene keeps them for
/// drawing, so they are built once).
pub fn rig_with_topology(
    mesh: &ObjMesh,
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    skeleton: &Skeleton,
    progress: &mut dyn FnMut(&str),
) -> Result<Rig, Error> {
    rig_with(
        mesh,
        triangles,
        edges,
        skeleton,
        Attachment::Visible,
        progress,
    )
}

/// The mesh graph's part of the rig: L, each vertex's piece and the system's pattern with its
/// ordering and symbolic factorisation, and the time they took.
struct MeshGraph {
    laplacian: Laplacian,
    component: Vec<u32>,
    pattern: Pattern,
    time: Duration,
}

impl MeshGraph {
    fn new(vertex_count: usize, edges: &[[u32; 2]]) -> MeshGraph {
        let started = Instant::now();
        let component = connected_components(vertex_count, edges);
        MeshGraph::with_pieces(vertex_count, edges, component, started)
    }

    /// [`MeshGraph::new`] with each vertex's piece already known.
    fn with_pieces(
        vertex_count: usize,
        edges: &[[u32; 2]],
        component: Vec<u32>,
        started: Instant,
    ) -> MeshGraph {
        let laplacian = Laplacian::from_edges(vertex_count, edges);
        let pattern = Pattern::of_every_vertex(&laplacian);
        MeshGraph {
            laplacian,
            component,
            pattern,
            time: started.elapsed(),
        }
    }
}

/// The visibility (both cores) and everything that depends only on the mesh graph — L, its
/// pieces, and faer's fill-reducing ordering and symbolic Cholesky factorisation of the
/// system's pattern (single-threaded) — at once: the symbolic part fills the second core
/// while the first one's share of the queries would otherwise wait on it later. Also the
/// time the two took together.
fn attach_and_order(
    mesh: &ObjMesh,
    triangles: Option<&[[u32; 3]]>,
    edges: Option<&[[u32; 2]]>,
    skeleton: &Skeleton,
    attachment: Attachment,
    height: f64,
) -> (Attachments, MeshGraph, Duration) {
    let started = Instant::now();
    if attachment == Attachment::Robust {
        // The pieces first (a union–find over the edges): the visibility of §16 is tested
        // within each; L and the system's ordering are made beside it, as for §4.
        let triangles = triangles.map_or_else(|| Cow::Owned(mesh.triangles()), Cow::Borrowed);
        let edges = edges.map_or_else(|| Cow::Owned(mesh.edges()), Cow::Borrowed);
        let graph_started = Instant::now();
        let component = connected_components(mesh.vertex_count(), &edges);
        let cap = FAR_VISIBLE * height;
        let (attachments, graph) = rayon::join(
            || attach_robust(mesh, &triangles, skeleton, &component, cap),
            || {
                // L runs on across the borders where pieces touch (the pieces themselves,
                // for visibility and the blind-piece rule, stay as the mesh has them).
                let reach = TOUCHING * height;
                let touching =
                    touching::touching_edges(&mesh.positions, &triangles, &component, reach);
                MeshGraph::with_pieces(
                    mesh.vertex_count(),
                    &touching::merged(&edges, &touching),
                    component.clone(),
                    graph_started,
                )
            },
        );
        return (attachments, graph, started.elapsed());
    }
    let (attachments, graph) = rayon::join(
        || {
            let triangles = triangles.map_or_else(|| Cow::Owned(mesh.triangles()), Cow::Borrowed);
            attach_all(mesh, &triangles, skeleton)
        },
        || {
            let edges = edges.map_or_else(|| Cow::Owned(mesh.edges()), Cow::Borrowed);
            MeshGraph::new(mesh.vertex_count(), &edges)
        },
    );
    (attachments, graph, started.elapsed())
}

/// [`rig`], with the triangles and edges made here (each on the side of the rig that needs
/// it, so the edges are sorted beside the visibility) unless they are given.
fn rig_from_parts<R: Send>(
    mesh: &ObjMesh,
    triangles: Option<&[[u32; 3]]>,
    edges: Option<&[[u32; 2]]>,
    skeleton: &Skeleton,
    attachment: Attachment,
    progress: &mut dyn FnMut(&str),
    beside: impl FnOnce(BeforeWeights<'_>) -> R + Send,
) -> Result<(Rig, R), Error> {
    let vertex_count = mesh.vertex_count();
    let bone_count = skeleton.bones.len();
    if bone_count == 0 {
        return Err(Error::Rig(
            "the skeleton has no bones: the weights of spec §4 need at least one".into(),
        ));
    }
    let large = vertex_count >= PROGRESS_VERTICES;
    if large {
        progress(&format!(
            "rigging {vertex_count} vertices to {bone_count} bones: visibility and ordering…"
        ));
    }
    let height = height(&mesh.positions);
    let (attachments, graph, visibility) =
        attach_and_order(mesh, triangles, edges, skeleton, attachment, height);
    // Robust binds such vertices to the bones of their own piece: nothing to warn of.
    let far_visible = match attachment {
        Attachment::Visible => far_visible(&attachments, height),
        Attachment::Robust => vec![false; vertex_count],
    };
    let heat = attachments.heat();
    let started = Instant::now();
    if large {
        progress("rigging: factorising the system…");
    }
    let before_weights = BeforeWeights {
        vertex_count,
        closest: &attachments.closest,
        visible: &attachments.visible,
        heat: &heat,
        laplacian: &graph.laplacian,
    };
    // `beside` is spawned first, so the other core takes it up while this one factorises
    // (the right-hand sides, the other half of the factorisation's join, are small); either
    // core takes the solves' blocks as it comes free.
    let mut beside_result = None;
    let (solved, input) = rayon::in_place_scope(|scope| {
        scope.spawn(|_| beside_result = Some(beside(before_weights)));
        let input = SolveInput::new(&attachments, &heat, &graph.component);
        let solved = solve_weights(
            &graph.laplacian,
            &input,
            graph.pattern,
            bone_count,
            started,
            progress,
            large,
        );
        (solved, input)
    });
    let mut solved = solved?;
    let beside_result = beside_result.expect("the scope waited for `beside`");
    // Robust's balls round a joint turn with the joint (§16), and its pieces with no bone
    // inside are carried by the surface they sit on, not weighted by §4's fallback. A ball
    // carries nothing (a cap beside a knee's ball follows the skin round it), unless there is
    // nothing else to carry (timed with the solves: it lays out W too).
    let carrying = Instant::now();
    balls::hold(&mut solved.weights, &attachments.held);
    let held: Vec<bool> = attachments.held.iter().map(Option::is_some).collect();
    let carried: Vec<bool> = (attachments.carried.iter().zip(&held))
        .map(|(&c, &h)| c && !h)
        .collect();
    let others = (carried.iter().zip(&held)).any(|(&c, &h)| !c && !h);
    carried::carry(
        &mut solved.weights,
        &mesh.positions,
        &carried,
        if others { &held } else { &[] },
        &graph.component,
        height,
    );
    solved.solves += carrying.elapsed();
    let SolveInput {
        fallback,
        fallback_pieces,
        fallback_vertices,
        ..
    } = input;
    let rig = Rig {
        vertex_count,
        bone_count,
        closest: attachments.closest,
        visible: attachments.visible,
        heat,
        laplacian: graph.laplacian,
        weights: solved.weights,
        fallback_components: fallback_pieces,
        fallback_vertices,
        fallback,
        far_visible,
        timings: RigTimings {
            visibility,
            graph: graph.time,
            factorisation: solved.factorisation,
            solves: solved.solves,
        },
    };
    Ok((rig, beside_result))
}
