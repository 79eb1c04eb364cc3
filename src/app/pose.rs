//! The per-frame vertex data the renderer draws (§6): the skinned mesh followed by the two
//! endpoints of every bone, for the rest pose or one motion frame; and the box of the skinned
//! mesh over the whole motion or over the frames drawn, which the cameras of §6 and §14 frame.

use std::borrow::Cow;

use glam::{DMat4, DVec3};
use rayon::prelude::*;

use crate::app::camera::Bounds;
use crate::app::scene::Scene;
use crate::model::skeleton::world_transforms;
use crate::skinning::Vertex;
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
            skinning: scene.skinning(),
        }
    }

    /// The skinning the poses are made with (its pruned rows of W colour the weight view).
    pub fn skinning(&self) -> &Skinning {
        &self.skinning
    }

    /// Writes the figure at `frame` (`None`: rest pose) into `out` (V mesh vertices, then 2 per bone):
    /// the skinned mesh, then the parent and child node positions of every bone.
    pub fn pose_into(&self, method: SkinMethod, frame: Option<usize>, out: &mut [Vertex]) {
        let scene = self.scene;
        let world = self.world(frame);
        let v = scene.mesh.positions.len();
        let (mesh, bone_ends) = out.split_at_mut(v);
        match frame {
            // The rest pose exactly as read (every skinning method leaves it unchanged, §3).
            None => mesh.copy_from_slice(self.skinning.rest_vertices()),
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

    /// World transforms of the nodes at `frame`; the rest pose's are the skeleton's own.
    fn world(&self, frame: Option<usize>) -> Cow<'a, [DMat4]> {
        let scene = self.scene;
        match frame {
            None => Cow::Borrowed(&scene.skeleton.rest_world),
            Some(f) => Cow::Owned(world_transforms(&scene.bvh, Some(scene.bvh.frame(f)))),
        }
    }

    /// The box of the linearly skinned mesh (f64) and the bones in the rest pose and in
    /// every motion frame, in that order: what §6's initial camera must keep in view.
    pub fn pose_bounds(&self) -> Vec<Bounds> {
        let frames: Vec<Option<usize>> = std::iter::once(None)
            .chain((0..self.scene.bvh.frame_count).map(Some))
            .collect();
        frames
            .par_iter()
            .map(|&frame| Bounds::of(self.points_at(SkinMethod::Linear, frame)))
            .collect()
    }

    /// The mesh skinned by `method` (f64) at `frame` (`None`: the rest pose, the mesh as
    /// read), then the skeleton's nodes: the points a camera keeps in view.
    pub fn points_at(&self, method: SkinMethod, frame: Option<usize>) -> Vec<DVec3> {
        let scene = self.scene;
        let world = self.world(frame);
        let mut points = match frame {
            None => scene.mesh.positions.clone(),
            Some(_) => {
                let transforms = scene.skeleton.bone_transforms(&world);
                self.skinning.skin_positions_f64(method, &transforms)
            }
        };
        points.extend(world.iter().map(|m| m.w_axis.truncate()));
        points
    }
}
