//! The per-frame vertex data the renderer draws (§6): the skinned mesh followed by the two
//! endpoints of every bone, for the rest pose or one motion frame; and the box of the skinned
//! mesh over the whole motion, which the initial camera frames.

use glam::{DMat4, DVec3};
use rayon::prelude::*;

use crate::camera::Bounds;
use crate::frame::Vertex;
use crate::scene::Scene;
use crate::skeleton::world_transforms;
use crate::skinning::SkinMethod;

/// Skins a scene's mesh and places its bones, frame by frame.
pub struct Poser<'a> {
    scene: &'a Scene,
    /// Per vertex, its bones with nonzero weight: `start[i]..start[i+1]` into `bones`.
    start: Vec<usize>,
    bones: Vec<(usize, f64)>,
}

impl<'a> Poser<'a> {
    pub fn new(scene: &'a Scene) -> Poser<'a> {
        let rig = &scene.rig;
        let mut start = Vec::with_capacity(rig.vertex_count + 1);
        let mut bones = Vec::new();
        for i in 0..rig.vertex_count {
            start.push(bones.len());
            for j in 0..rig.bone_count {
                let w = rig.weight(i, j);
                if w != 0.0 {
                    bones.push((j, w));
                }
            }
        }
        start.push(bones.len());
        Poser {
            scene,
            start,
            bones,
        }
    }

    /// Vertices per frame: V mesh vertices, then 2 per bone.
    pub fn len(&self) -> usize {
        self.scene.mesh.positions.len() + 2 * self.scene.skeleton.bones.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the figure at `frame` (`None`: rest pose) into `out` (length [`Self::len`]).
    pub fn pose_into(&self, method: SkinMethod, frame: Option<usize>, out: &mut [Vertex]) {
        let scene = self.scene;
        let world = world_transforms(&scene.bvh, frame.map(|f| scene.bvh.frame(f)));
        let v = scene.mesh.positions.len();
        let (mesh, bone_ends) = out.split_at_mut(v);
        match frame {
            None => self.rest_into(mesh),
            Some(_) => {
                let transforms = scene.skeleton.bone_transforms(&world);
                self.skin_into(method, &transforms, mesh);
            }
        }
        for (b, bone) in scene.skeleton.bones.iter().enumerate() {
            for (k, node) in [bone.parent, bone.child].into_iter().enumerate() {
                bone_ends[2 * b + k] = Vertex {
                    position: world[node].w_axis.truncate().as_vec3().to_array(),
                    normal: [0.0, 0.0, 0.0],
                };
            }
        }
    }

    /// The rest pose as read: positions and the rest normals.
    fn rest_into(&self, out: &mut [Vertex]) {
        let scene = self.scene;
        for ((vertex, p), n) in out
            .iter_mut()
            .zip(&scene.mesh.positions)
            .zip(&scene.rest_normals)
        {
            *vertex = Vertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
            };
        }
    }

    /// Linear blend skinning (§7 `b`): `v' = Σ_j W_ij M_j v`, the normal by the blended
    /// matrix's linear part, renormalised. Stand-in for `skinning::Skinning` until it lands;
    /// every method draws linear until then.
    fn skin_into(&self, _method: SkinMethod, transforms: &[DMat4], out: &mut [Vertex]) {
        let scene = self.scene;
        out.par_iter_mut().enumerate().for_each(|(i, vertex)| {
            let mut blended = DMat4::ZERO;
            for &(j, w) in &self.bones[self.start[i]..self.start[i + 1]] {
                blended += transforms[j] * w;
            }
            let p = blended.transform_point3(scene.mesh.positions[i]);
            let n = blended
                .transform_vector3(scene.rest_normals[i])
                .normalize_or_zero();
            *vertex = Vertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
            };
        });
    }

    /// The box of the skinned mesh (linear skinning) and bones in the rest pose and in every
    /// motion frame, in that order: what §6's initial camera must keep in view.
    pub fn pose_bounds(&self) -> Vec<Bounds> {
        let frames: Vec<Option<usize>> = std::iter::once(None)
            .chain((0..self.scene.bvh.frame_count).map(Some))
            .collect();
        frames
            .par_iter()
            .map(|&frame| {
                let mut out = vec![Vertex::default(); self.len()];
                self.pose_into(SkinMethod::Linear, frame, &mut out);
                Bounds::of(out.iter().map(|v| DVec3::from(v.position.map(f64::from))))
            })
            .collect()
    }
}
