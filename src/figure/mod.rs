//! The default figure (spec §10): a humanoid skeleton with a marching motion, and one
//! closed mesh around it, both made here so that the README's run command needs nothing from
//! `../shared/data`.
//!
//! - Skeleton: ROOT `Hips` (6 channels) with two legs (hip, knee, ankle, toe, End Site), a
//!   spine (spine, chest, neck, head, End Site) and two arms (collar, shoulder, elbow, wrist,
//!   End Site), standing along +Y in a T-pose, facing +Z, about 16.5 units tall (the course
//!   data is about 15). Every joint rotates `Zrotation Yrotation Xrotation`, as the course data
//!   does (spec §3: R = Rz·Ry·Rx).
//! - Motion: four seconds at 120 frames per second of marching in place: knees lifted to 90°,
//!   arms swinging against the legs with elbows bending to 85°, forearms twisting ±90° about
//!   their own axis and the spine twisting ±90° (split between spine and chest) with the head
//!   turning back. Every channel is a sum of sinusoids whose periods divide the clip, so the
//!   last frame runs smoothly into the first.
//! - Mesh: the zero set of an implicit function — a smooth union of round cones around the
//!   bones, an ellipsoid head, a flattened torso — polygonised with surface nets on a regular
//!   grid (one vertex per cell the surface crosses, pulled onto the surface along the gradient;
//!   one quad per grid edge the surface crosses, split along its shorter diagonal). That gives
//!   one closed, consistently oriented, manifold component without the slivers of marching
//!   cubes. Normals are the normalised gradient of the implicit function.
//!
//! Everything is deterministic: no randomness, no parallel reductions, and numbers are rounded
//! to a few decimals before they are written (1e-5 units for positions, 1e-6 for normals, 1e-4
//! degrees for channels), which also keeps the files small.

mod body;
pub mod pieces;
mod skeleton;
mod surface_nets;
pub mod variants;

use crate::model::mesh::ObjMesh;
use crate::model::motion::Bvh;

/// BVH frame time: 120 frames per second, written as the course data writes it.
pub const FRAME_TIME: f64 = 0.0083333;
/// Frames in the clip: four seconds at 120 fps.
pub const FRAME_COUNT: usize = 480;
/// Edge length of the polygonisation grid. With the limb radii below (the thinnest part, the
/// flattened hand, is 0.42 thick) it resolves every part with at least two cells across, and
/// gives about 5 000 vertices.
pub const GRID_STEP: f64 = 0.2;
/// The generated mesh and motion: the figure without any of the variants' additions.
pub fn generate() -> (ObjMesh, Bvh) {
    variants::figure(variants::Variant::default())
}

/// The motion and the polygonised surface, before its quads are split.
fn generate_surface() -> (Bvh, surface_nets::QuadMesh) {
    let (mut bvh, joints) = skeleton::skeleton();
    skeleton::fill_motion(&mut bvh, &joints);
    let body = body::Body::new(&bvh, &joints);
    let surface = surface_nets::surface_nets(&body);
    (bvh, surface)
}
