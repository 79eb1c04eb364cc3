//! Fitting a skeleton that was not made for the mesh (spec §13): the BVH's skeleton placed
//! inside the mesh and its motion moved onto the new rest pose, before the rig. The stages, each
//! a module:
//!
//! 1. [`interior`] on a [`grid`], its [`distance`] field and its [`medial`] tree: the mesh's
//!    shape;
//! 2. [`body`]: the tree as one path from each extremity to the body's middle, and cuts across it;
//! 3. [`chains`]: the skeleton's extremities and chains; [`names`] only hint at left and right;
//! 4. [`matching`] and [`person`]: which extremity of each is which (two feet, two hands, a
//!    head), which way each faces, left and right;
//! 5. [`placement`]: where each joint goes in the mesh; [`refine`]: every joint inside and
//!    centred;
//! 6. [`embed`]: the fitted rest pose as the motion can drive it, one correction per joint;
//! 7. [`retarget`] with [`euler`]: the motion moved onto it.
//!
//! A character with its own skeleton (a glTF skin, FBX deformers) has the BVH's joints pinned to
//! the artist's where the two correspond ([`own`]); only the rest is placed from the shape.
//!
//! docs/fitting.md explains the method and its limits.

pub mod body;
pub mod chains;
pub mod distance;
pub mod embed;
pub mod euler;
pub mod grid;
pub mod interior;
pub mod matching;
pub mod medial;
pub mod names;
pub mod own;
pub mod person;
pub mod placement;
pub mod refine;
pub mod retarget;

use glam::{DQuat, DVec3};

use crate::model::character::OwnSkeleton;
use crate::model::mesh::ObjMesh;
use crate::model::motion::Bvh;
use body::{mesh_limbs, vertical_extent};
use chains::{path_length, SourceSkeleton};
use distance::DistanceField;
use interior::{interior, Interior};
use matching::turn_between;
use medial::medial_tree;
use person::{mesh_person, skeleton_person};
use placement::{place, Scene};

/// Cells of the grid along the mesh's longest side: a finger of a person 1.8 tall in T-pose is
/// about one cell thick, an arm four.
pub const GRID_CELLS: usize = 160;

/// Why a skeleton could not be fitted into a mesh: the mesh's fault or the skeleton's.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    /// The mesh has no inside, or no person's shape.
    Mesh(String),
    /// The skeleton has no person's shape.
    Skeleton(String),
}

/// A fitted skeleton and what was found on the way.
#[derive(Clone, Debug)]
pub struct Fitted {
    /// The same nodes, order, names and channels as the source; new offsets; the motion
    /// retargeted.
    pub bvh: Bvh,
    /// The turn about the vertical that faces the skeleton the way the mesh faces.
    pub turn: DQuat,
    /// Fitted over source leg length: the scale of the root's translation.
    pub translation_scale: f64,
    /// The mesh has no head (an open neck): the skeleton's head stands above it, outside.
    pub open_neck: bool,
    /// A pair of fitted limbs whose lengths differ as no person's do: what they are (the mesh's
    /// shape was not read as a person's, and the motion will tear it).
    pub lopsided: Option<String>,
    /// The fitted spine is far from upright: how far (the mesh, or its own skeleton, is not a
    /// person standing, +Y up: a quadruped).
    pub leaning: Option<String>,
}

/// A fitted spine (the pelvis to the head's first joint) leaning more than this many degrees
/// from +Y: no person standing. The characters and course meshes measured, with both
/// skeletons, lean 12° at most (RobotExpressive; most under 7°); the Fox, a quadruped, 41°
/// from its shape alone and 74° onto its own skeleton. (A figure tilted by 25° still fits as a
/// person, 26°; by 35° it is not read as a person at all.)
const LEANING: f64 = 30.0;

/// How far the fitted spine leans, said, when it leans more than [`LEANING`].
fn leaning(person: &person::SkeletonPerson, positions: &[DVec3]) -> Option<String> {
    let top = *person.neck.last().unwrap_or(&person.chest);
    let spine = positions[top] - positions[person.pelvis];
    let degrees = spine.angle_between(DVec3::Y).to_degrees();
    (degrees > LEANING).then(|| {
        format!(
            "the fitted spine leans {degrees:.0}° from +Y up, where a person standing leans a few: the character is not a person standing upright, and the motion will not play on it as on one; see the bones in the viewer (spec §13)"
        )
    })
}

/// Fitted legs, or arms, one of which is more than this many times as long as the other: a
/// person's are alike (the fits of every character and course mesh measured are within 1.1;
/// RobotExpressive, whose hanging arms are not read, has one arm of no length).
const LOPSIDED: f64 = 1.5;

/// Which pair of `limbs` (name, [left, right] chains from top to end) lies at `positions` with
/// one more than [`LOPSIDED`] times the other's length, said with both lengths as shares of
/// `height`.
fn lopsided(limbs: &[(&str, [Vec<usize>; 2])], positions: &[DVec3], height: f64) -> Option<String> {
    limbs.iter().find_map(|(name, sides)| {
        let [left, right] = sides.each_ref().map(|path| path_length(path, positions));
        let (short, long) = (left.min(right), left.max(right));
        (long > LOPSIDED * short).then(|| {
            format!(
                "the fitted left {name} is {:.1} % of the mesh's height long and the right {:.1} % (a person's are alike): the mesh's shape was not read as a person standing with its limbs apart, and the motion will tear it; see the bones in the viewer (spec §13)",
                100.0 * left / height,
                100.0 * right / height
            )
        })
    })
}

/// The mesh's shape as the fitting sees it.
pub struct MeshShape {
    /// The mesh's vertices and triangles, for cuts finer than the grid.
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    pub interior: Interior,
    pub field: DistanceField,
    pub limbs: Vec<body::MeshLimb>,
    pub low: f64,
    pub high: f64,
}

/// The interior, distance field and limbs of `mesh` on a grid of `cells` along its longest side.
pub fn mesh_shape(mesh: &ObjMesh, cells: usize) -> Result<MeshShape, FitError> {
    let triangles = mesh.triangles();
    let interior =
        interior(&mesh.positions, &triangles, cells).map_err(|e| FitError::Mesh(e.to_string()))?;
    let field = DistanceField::new(&interior);
    let tree = medial_tree(&interior, &field);
    let (low, high) = vertical_extent(&interior);
    let limbs = mesh_limbs(&tree, high - low, interior.grid.cell);
    Ok(MeshShape {
        positions: mesh.positions.clone(),
        triangles,
        interior,
        field,
        limbs,
        low,
        high,
    })
}

/// `bvh`'s skeleton fitted into `mesh` and its motion retargeted (spec §13).
pub fn fit(mesh: &ObjMesh, bvh: &Bvh) -> Result<Fitted, FitError> {
    let shape = mesh_shape(mesh, GRID_CELLS)?;
    fit_into(&shape, bvh)
}

/// [`fit`] for a character with its own skeleton: the BVH's joints pinned to the artist's
/// where the two correspond, the rest from the shape (spec §13). A character's skeleton that
/// is not a person's (no two legs, two arms and a head) is left aside: the fit is the shape's.
pub fn fit_to_own(mesh: &ObjMesh, bvh: &Bvh, own: &OwnSkeleton) -> Result<Fitted, FitError> {
    let shape = mesh_shape(mesh, GRID_CELLS)?;
    let own_bvh = own::own_bvh(own);
    let own_source = SourceSkeleton::with_height(&own_bvh, shape.high - shape.low);
    let Ok(own_person) = skeleton_person(&own_source, &own_bvh) else {
        return fit_into(&shape, bvh);
    };
    fit_or_stand_in_head(&shape, bvh, Some((&own_source, &own_person)))
}

/// [`fit`] into a shape already found.
pub fn fit_into(shape: &MeshShape, bvh: &Bvh) -> Result<Fitted, FitError> {
    fit_or_stand_in_head(shape, bvh, None)
}

/// [`fit_pinned`]; and where the mesh is a body without a head (four extremities: two legs, two
/// arms and an open neck, a head kept as another file), again with a head that stands in for
/// the one it lacks: a straight path down to the root of the medial tree from the top of the
/// character's own head (the highest node of its head's extremity), or, from the shape alone,
/// from the body's top straight above the root (the placement carries the skeleton's head on
/// up, above the open neck, as far as its proportions reach).
fn fit_or_stand_in_head(
    shape: &MeshShape,
    bvh: &Bvh,
    own: Option<(&SourceSkeleton, &person::SkeletonPerson)>,
) -> Result<Fitted, FitError> {
    match fit_pinned(shape, &shape.limbs, bvh, own, false) {
        Err(FitError::Mesh(why))
            if person::extremities(&shape.limbs, shape.high - shape.low).len() == 4 =>
        {
            let root = shape.limbs.first().and_then(|l| l.points.last()).copied();
            let top = match own {
                Some((skeleton, person)) => person
                    .head
                    .iter()
                    .map(|&n| skeleton.rest[n])
                    .max_by(|a, b| a.y.total_cmp(&b.y)),
                None => root.map(|r| DVec3::new(r.x, shape.high, r.z)),
            };
            let (Some(root), Some(top)) = (root, top) else {
                return Err(FitError::Mesh(why));
            };
            let mut limbs = shape.limbs.clone();
            limbs.push(straight_limb(top, root, shape.interior.grid.cell));
            fit_pinned(shape, &limbs, bvh, own, true).map_err(|_| FitError::Mesh(why))
        }
        fitted => fitted,
    }
}

/// The straight path from `top` down to `root`, a point a `cell`.
fn straight_limb(top: DVec3, root: DVec3, cell: f64) -> body::MeshLimb {
    let steps = (top.distance(root) / cell).ceil().max(1.0) as usize;
    let points: Vec<DVec3> = (0..=steps)
        .map(|k| top.lerp(root, k as f64 / steps as f64))
        .collect();
    let arc = points
        .iter()
        .scan((0.0, top), |(length, last), &p| {
            *length += p.distance(*last);
            *last = p;
            Some(*length)
        })
        .collect();
    body::MeshLimb { points, arc }
}

/// [`fit_into`], with the joints that correspond to a character's own skeleton (`own`, in the
/// mesh's frame) pinned to it.
fn fit_pinned(
    shape: &MeshShape,
    limbs: &[body::MeshLimb],
    bvh: &Bvh,
    own: Option<(&SourceSkeleton, &person::SkeletonPerson)>,
    open_neck: bool,
) -> Result<Fitted, FitError> {
    let cell = shape.interior.grid.cell;
    let mesh = mesh_person(limbs, shape.low, shape.high, cell).map_err(FitError::Mesh)?;
    let mut source = SourceSkeleton::new(bvh);
    if source.height.is_nan() || source.height <= 0.0 {
        return Err(FitError::Skeleton(
            "the skeleton's rest pose has no height to fit into the mesh".to_string(),
        ));
    }
    let mut person = skeleton_person(&source, bvh).map_err(FitError::Skeleton)?;
    let turn = turn_between(person.forward, mesh.forward);
    for p in &mut source.rest {
        *p = turn * *p;
    }
    person.forward = mesh.forward;
    let scene = Scene {
        source: &source,
        person: &person,
        limbs,
        mesh: &mesh,
        positions: &shape.positions,
        triangles: &shape.triangles,
        interior: &shape.interior,
        field: &shape.field,
        low: shape.low,
        high: shape.high,
        open_neck,
    };
    let placement = place(&scene);
    let mut embedding = refine::refine(&scene, bvh, placement.targets);
    if let Some((own_source, own_person)) = own {
        let pins = own::pins(&source, &person, own_source, own_person);
        embedding = pinned(bvh, &source, &embedding.positions, &pins);
    }
    let legs = person
        .legs
        .each_ref()
        .map(|l| source.path_down(l.hip, l.ankle).expect("hip above ankle"));
    let arms = person.arms.each_ref().map(|a| {
        source
            .path_down(a.shoulder, a.wrist)
            .expect("shoulder above wrist")
    });
    let both_legs =
        |positions: &[DVec3]| -> f64 { legs.iter().map(|l| path_length(l, positions)).sum() };
    let source_leg = both_legs(&source.rest);
    let translation_scale = if source_leg > 0.0 {
        both_legs(&embedding.positions) / source_leg
    } else {
        placement.torso_scale
    };
    let lopsided = lopsided(
        &[("leg", legs), ("arm", arms)],
        &embedding.positions,
        shape.high - shape.low,
    );
    let leaning = leaning(&person, &embedding.positions);
    let bvh = retarget::retarget(bvh, &embedding, turn, translation_scale);
    Ok(Fitted {
        bvh,
        turn,
        translation_scale,
        open_neck,
        lopsided,
        leaning,
    })
}

/// The rest pose with the pinned joints at their pins: every other joint moved with the pinned
/// joint it hangs from, the corrections made again for those places, and the pins put back
/// where a joint of several children cannot point them all.
fn pinned(
    bvh: &Bvh,
    source: &SourceSkeleton,
    positions: &[DVec3],
    pins: &[Option<DVec3>],
) -> embed::Embedding {
    let mut moved = positions.to_vec();
    let mut shift = vec![DVec3::ZERO; positions.len()];
    for (n, node) in bvh.nodes.iter().enumerate() {
        shift[n] = match pins[n] {
            Some(pin) => pin - positions[n],
            None => node.parent.map_or(DVec3::ZERO, |p| shift[p]),
        };
        moved[n] = positions[n] + shift[n];
    }
    let mut embedding = embed::embed(bvh, source, &moved);
    let mut error = vec![DVec3::ZERO; positions.len()];
    for (n, node) in bvh.nodes.iter().enumerate() {
        error[n] = match pins[n] {
            Some(pin) => pin - embedding.positions[n],
            None => node.parent.map_or(DVec3::ZERO, |p| error[p]),
        };
        embedding.positions[n] += error[n];
    }
    embedding
}
