//! The per-frame vertex data the renderer draws (§6): the skinned mesh followed by the two
//! endpoints of every bone, for the rest pose or one motion frame; and the box of the skinned
//! mesh over the whole motion, which the initial camera frames.

use rayon::prelude::*;

use crate::camera::Bounds;
use crate::frame::Vertex;
use crate::scene::Scene;
use crate::skeleton::world_transforms;
use crate::skinning::{SkinMethod, Skinning};

/// Skins a scene's mesh and places its bones, frame by frame.
pub struct Poser<'a> {
    scene: &'a Scene,
    skinning: Skinning,
}

impl<'a> Poser<'a> {
    pub fn new(scene: &'a Scene) -> Poser<'a> {
        Poser {
            scene,
            skinning: Skinning::new(scene),
        }
    }

    /// Vertices per frame: V mesh vertices, then 2 per bone.
    pub fn len(&self) -> usize {
        self.scene.mesh.positions.len() + 2 * self.scene.skeleton.bones.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the figure at `frame` (`None`: rest pose) into `out` (length [`Self::len`]):
    /// the skinned mesh, then the parent and child node positions of every bone.
    pub fn pose_into(&self, method: SkinMethod, frame: Option<usize>, out: &mut [Vertex]) {
        let scene = self.scene;
        let world = world_transforms(&scene.bvh, frame.map(|f| scene.bvh.frame(f)));
        let v = scene.mesh.positions.len();
        let (mesh, bone_ends) = out.split_at_mut(v);
        match frame {
            None => self.rest_into(mesh),
            Some(_) => {
                let transforms = scene.skeleton.bone_transforms(&world);
                self.skinning.skin_into(method, &transforms, mesh);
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

    /// The rest pose exactly as read (every skinning method leaves it unchanged, §3).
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

    /// The box of the linearly skinned mesh (f64) and the bones in the rest pose and in
    /// every motion frame, in that order: what §6's initial camera must keep in view.
    pub fn pose_bounds(&self) -> Vec<Bounds> {
        let scene = self.scene;
        let frames: Vec<Option<usize>> = std::iter::once(None)
            .chain((0..scene.bvh.frame_count).map(Some))
            .collect();
        frames
            .par_iter()
            .map(|&frame| {
                let world = world_transforms(&scene.bvh, frame.map(|f| scene.bvh.frame(f)));
                let nodes = Bounds::of(world.iter().map(|m| m.w_axis.truncate()));
                let mesh = match frame {
                    None => Bounds::of(scene.mesh.positions.iter().copied()),
                    Some(_) => {
                        let transforms = scene.skeleton.bone_transforms(&world);
                        Bounds::of(
                            self.skinning
                                .skin_positions_f64(SkinMethod::Linear, &transforms),
                        )
                    }
                };
                mesh.union(nodes)
            })
            .collect()
    }
}
