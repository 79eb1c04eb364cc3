//! The walk over the scene: every node's world transform at rest, each mesh node's triangle
//! primitives in world space (skinned ones at the scene's rest with the file's weights), and
//! the skins' joints as the character's own skeleton.

use std::collections::HashMap;
use std::path::Path;

use ::gltf::mesh::Mode;
use glam::{DMat3, DMat4, DQuat, DVec3, DVec4};

use super::checks::{check_attribute_types, expect_type};
use crate::error::{Error, Result};
use crate::io::character::{unit, CharacterBuilder, PrimitiveData};
use crate::model::character::{OwnJoint, OwnSkeleton};
use ::gltf::accessor::{DataType, Dimensions};

/// A primitive's vertex attributes and indices as the file has them.
struct Attributes {
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    uvs: Option<Vec<[f64; 2]>>,
    indices: Vec<u32>,
}

/// One JOINTS_n/WEIGHTS_n pair of a primitive, as read.
type JointSet = (Vec<[u16; 4]>, Vec<[f32; 4]>);

/// The walk over the scene, with what it has read so far.
pub(super) struct Reader<'a> {
    pub(super) path: &'a Path,
    pub(super) base: &'a Path,
    pub(super) document: &'a ::gltf::Document,
    pub(super) buffers: &'a [Vec<u8>],
    pub(super) builder: CharacterBuilder,
    /// glTF index → the character's, for each kind, as first used.
    pub(super) materials: HashMap<usize, u32>,
    pub(super) textures: HashMap<usize, Option<u32>>,
    pub(super) samplers: HashMap<usize, u32>,
    pub(super) images: HashMap<usize, Option<u32>>,
    /// Per node: whether some vertex read so far has weight on it as a skin's joint.
    pub(super) weighted: Vec<bool>,
}

/// A node's local transform in f64 (`T · R · S`, or its matrix).
fn local_matrix(node: &::gltf::Node) -> DMat4 {
    match node.transform() {
        ::gltf::scene::Transform::Matrix { matrix } => {
            DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))
        }
        ::gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let r = rotation.map(f64::from);
            let rotation = DQuat::from_xyzw(r[0], r[1], r[2], r[3]);
            let rotation = if rotation.length() > 0.0 {
                rotation.normalize()
            } else {
                DQuat::IDENTITY
            };
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(f64::from)),
                rotation,
                DVec3::from_array(translation.map(f64::from)),
            )
        }
    }
}

impl Reader<'_> {
    pub(super) fn error(&self, message: String) -> Error {
        Error::input(self.path, message)
    }

    pub(super) fn read_scene(&mut self) -> Result<()> {
        let document = self.document;
        let scene = document
            .default_scene()
            .or_else(|| document.scenes().next())
            .ok_or_else(|| self.error("expected a scene, found none".into()))?;
        // World transforms of every node of the scene at rest, and the walk's order.
        let mut world: Vec<Option<DMat4>> = vec![None; document.nodes().len()];
        let mut order = Vec::new();
        let mut stack: Vec<(::gltf::Node, DMat4)> = scene
            .nodes()
            .map(|n| (n, DMat4::IDENTITY))
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        while let Some((node, parent)) = stack.pop() {
            if world[node.index()].is_some() {
                return Err(self.error(format!(
                    "node {} is reached twice in the scene's hierarchy (a node may have one parent)",
                    node.index()
                )));
            }
            let matrix = parent * local_matrix(&node);
            world[node.index()] = Some(matrix);
            order.push(node.index());
            let children: Vec<::gltf::Node> = node.children().collect();
            for child in children.into_iter().rev() {
                stack.push((child, matrix));
            }
        }
        let mut meshes = 0;
        for &n in &order {
            let node = document.nodes().nth(n).expect("indices from the walk");
            let Some(mesh) = node.mesh() else { continue };
            let before = self.builder.character.primitives.len();
            self.read_mesh(&node, &mesh, &world)?;
            if self.builder.character.primitives.len() > before {
                meshes += 1;
            }
        }
        self.builder.character.mesh_count = meshes;
        let skeleton = own_skeleton(document, &self.weighted, &order, &world);
        self.builder.set_skeleton(skeleton);
        Ok(())
    }

    fn read_mesh(
        &mut self,
        node: &::gltf::Node,
        mesh: &::gltf::Mesh,
        world: &[Option<DMat4>],
    ) -> Result<()> {
        let node_world = world[node.index()].expect("the node is in the scene");
        // A skinned mesh: each joint's jointWorld · inverseBind (its node's transform is not
        // used, as glTF says).
        let skin = match node.skin() {
            Some(skin) => Some((
                self.skin_matrices(&skin, world)?,
                skin.joints().map(|j| j.index()).collect::<Vec<usize>>(),
            )),
            None => None,
        };
        for primitive in mesh.primitives() {
            let triangles_mode = matches!(
                primitive.mode(),
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            );
            if !triangles_mode {
                self.builder.character.dropped.push(format!(
                    "mesh {} primitive {}: {:?}, not triangles",
                    mesh.index(),
                    primitive.index(),
                    primitive.mode()
                ));
                continue;
            }
            let skin = skin.as_ref().map(|(m, n)| (m.as_slice(), n.as_slice()));
            let data = self.read_primitive(node, mesh, &primitive, node_world, skin)?;
            self.builder.push(data);
        }
        Ok(())
    }

    fn skin_matrices(&self, skin: &::gltf::Skin, world: &[Option<DMat4>]) -> Result<Vec<DMat4>> {
        let buffers = self.buffers;
        if let Some(accessor) = skin.inverse_bind_matrices() {
            let what = format!("skin {} inverseBindMatrices", skin.index());
            expect_type(&accessor, &what, Dimensions::Mat4, &[DataType::F32], false)
                .map_err(|m| self.error(m))?;
        }
        let reader = skin.reader(|b| Some(&buffers[b.index()][..]));
        let inverse: Vec<DMat4> = match reader.read_inverse_bind_matrices() {
            Some(matrices) => matrices
                .map(|m| DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from))))
                .collect(),
            None => vec![DMat4::IDENTITY; skin.joints().len()],
        };
        if inverse.len() < skin.joints().len() {
            return Err(self.error(format!(
                "skin {}: {} inverse bind matrices for {} joints",
                skin.index(),
                inverse.len(),
                skin.joints().len()
            )));
        }
        skin.joints()
            .zip(inverse)
            .map(|(joint, inverse)| {
                let joint_world = world[joint.index()].ok_or_else(|| {
                    self.error(format!(
                        "skin {}: its joint node {} is not in the scene",
                        skin.index(),
                        joint.index()
                    ))
                })?;
                Ok(joint_world * inverse)
            })
            .collect()
    }

    fn read_primitive(
        &mut self,
        node: &::gltf::Node,
        mesh: &::gltf::Mesh,
        primitive: &::gltf::Primitive,
        node_world: DMat4,
        skin: Option<(&[DMat4], &[usize])>,
    ) -> Result<PrimitiveData> {
        let buffers = self.buffers;
        let which = format!("mesh {} primitive {}", mesh.index(), primitive.index());
        let reader = primitive.reader(|b| Some(&buffers[b.index()][..]));
        let Attributes {
            positions,
            normals,
            uvs,
            indices,
        } = self.attributes(primitive, &which)?;
        let count = positions.len();
        let mut triangles = assemble(&indices, primitive.mode());
        // The transform of each vertex at rest, and its normals' (inverse transpose).
        let (positions, normals) = match skin {
            Some((joints, joint_nodes)) => {
                let mut sets = Vec::new();
                for set in 0.. {
                    let (Some(j), Some(w)) = (reader.read_joints(set), reader.read_weights(set))
                    else {
                        break;
                    };
                    sets.push((j.into_u16().collect(), w.into_f32().collect()));
                }
                let blend = self.vertex_blends(sets, joints.len(), count, &which)?;
                for &(slot, weight) in blend.iter().flatten() {
                    if weight > 0.0 {
                        self.weighted[joint_nodes[usize::from(slot)]] = true;
                    }
                }
                skinned(positions, normals, joints, &blend, node_world)
            }
            None => {
                if node_world.determinant() < 0.0 {
                    for t in &mut triangles {
                        t.swap(1, 2);
                    }
                }
                transformed(positions, normals, node_world)
            }
        };
        if !positions.iter().all(|p| p.is_finite()) {
            return Err(self.error(format!("{which}: a position is not finite at rest")));
        }
        let material = match primitive.material().index() {
            Some(m) => Some(self.material(m)?),
            None => None,
        };
        let name = match (node.name(), mesh.name()) {
            (_, Some(name)) | (Some(name), None) => name.to_string(),
            (None, None) => format!("mesh{}", mesh.index()),
        };
        Ok(PrimitiveData {
            name,
            positions,
            normals,
            uvs,
            triangles,
            material,
        })
    }

    /// A primitive's positions, normals, `TEXCOORD_0` and indices (its vertices in order where
    /// it has none), each checked: of the types glTF allows, as many as the positions, every
    /// index inside them.
    fn attributes(&self, primitive: &::gltf::Primitive, which: &str) -> Result<Attributes> {
        check_attribute_types(primitive, which).map_err(|m| self.error(m))?;
        let buffers = self.buffers;
        let reader = primitive.reader(|b| Some(&buffers[b.index()][..]));
        let positions: Vec<DVec3> = reader
            .read_positions()
            .ok_or_else(|| self.error(format!("{which} has no POSITION")))?
            .map(|p| DVec3::from_array(p.map(f64::from)))
            .collect();
        let count = positions.len();
        let same_count = |what: &str, n: usize| -> Result<()> {
            if n == count {
                Ok(())
            } else {
                Err(self.error(format!(
                    "{which}: {what} has {n} elements for {count} positions"
                )))
            }
        };
        let normals: Option<Vec<DVec3>> = reader
            .read_normals()
            .map(|n| n.map(|n| DVec3::from_array(n.map(f64::from))).collect());
        if let Some(n) = &normals {
            same_count("NORMAL", n.len())?;
        }
        let uvs: Option<Vec<[f64; 2]>> = reader
            .read_tex_coords(0)
            .map(|t| t.into_f32().map(|t| t.map(f64::from)).collect());
        if let Some(t) = &uvs {
            same_count("TEXCOORD_0", t.len())?;
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(indices) => indices.into_u32().collect(),
            None => (0..count as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= count) {
            return Err(self.error(format!(
                "{which}: index {bad} is out of range of its {count} vertices"
            )));
        }
        Ok(Attributes {
            positions,
            normals,
            uvs,
            indices,
        })
    }

    /// Each vertex's joints and weights from its JOINTS_n/WEIGHTS_n sets (as read), checked
    /// against the skin's joints.
    fn vertex_blends(
        &self,
        sets: Vec<JointSet>,
        joints: usize,
        count: usize,
        which: &str,
    ) -> Result<Vec<Vec<(u16, f64)>>> {
        let mut blend = vec![Vec::new(); count];
        for (set, (j, w)) in sets.iter().enumerate() {
            if j.len() != count || w.len() != count {
                return Err(self.error(format!(
                    "{which}: JOINTS_{set}/WEIGHTS_{set} have {}/{} elements for {count} positions",
                    j.len(),
                    w.len()
                )));
            }
            for (v, (j, w)) in j.iter().zip(w).enumerate() {
                for k in 0..4 {
                    if w[k] != 0.0 {
                        if usize::from(j[k]) >= joints {
                            return Err(self.error(format!(
                                "{which}: vertex {v} names joint {} of a skin of {joints}",
                                j[k]
                            )));
                        }
                        blend[v].push((j[k], f64::from(w[k])));
                    }
                }
            }
        }
        Ok(blend)
    }
}

/// Triangles from a primitive's indices in its mode (lists, strips, fans).
fn assemble(indices: &[u32], mode: Mode) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (2..indices.len())
            .map(|k| {
                if k % 2 == 0 {
                    [indices[k - 2], indices[k - 1], indices[k]]
                } else {
                    [indices[k - 1], indices[k - 2], indices[k]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .map(|k| [indices[0], indices[k - 1], indices[k]])
            .collect(),
        _ => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
    }
}

/// Positions and normals through one matrix (normals by its inverse transpose).
fn transformed(
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    matrix: DMat4,
) -> (Vec<DVec3>, Option<Vec<DVec3>>) {
    if matrix == DMat4::IDENTITY {
        return (
            positions,
            normals.map(|n| n.into_iter().map(unit).collect()),
        );
    }
    let normal_matrix = DMat3::from_mat4(matrix).inverse().transpose();
    let positions = positions
        .into_iter()
        .map(|p| matrix.transform_point3(p))
        .collect();
    let normals = normals.map(|n| n.into_iter().map(|n| unit(normal_matrix * n)).collect());
    (positions, normals)
}

/// Positions and normals skinned at rest: each vertex through the blend of its joints'
/// matrices (weights as the file has them, divided by their sum); a vertex with no weight
/// stays under its node's transform.
fn skinned(
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    joints: &[DMat4],
    blend: &[Vec<(u16, f64)>],
    node_world: DMat4,
) -> (Vec<DVec3>, Option<Vec<DVec3>>) {
    let matrix_of = |v: usize| -> DMat4 {
        let total: f64 = blend[v].iter().map(|&(_, w)| w).sum();
        if total.is_nan() || total <= 0.0 {
            return node_world;
        }
        let mut m = [DVec4::ZERO; 4];
        for &(j, w) in &blend[v] {
            let joint = joints[usize::from(j)];
            for (c, column) in m.iter_mut().enumerate() {
                *column += joint.col(c) * (w / total);
            }
        }
        DMat4::from_cols(m[0], m[1], m[2], m[3])
    };
    let mut out_positions = Vec::with_capacity(positions.len());
    let mut out_normals = normals.as_ref().map(|n| Vec::with_capacity(n.len()));
    for (v, p) in positions.into_iter().enumerate() {
        let m = matrix_of(v);
        out_positions.push(m.transform_point3(p));
        if let (Some(out), Some(normals)) = (&mut out_normals, &normals) {
            let normal_matrix = DMat3::from_mat4(m).inverse().transpose();
            out.push(unit(normal_matrix * normals[v]));
        }
    }
    (out_positions, out_normals)
}

/// The joints of the skins that the scene's meshes use, as one skeleton: each joint's parent
/// its nearest ancestor among them, its position its world origin at rest, `weighted` as the
/// primitives' JOINTS/WEIGHTS said while they were read, or when a mesh node without a skin
/// hangs below it with no joint between (the mesh moves with it: RobotExpressive's head, limbs
/// and feet are such nodes, and read as unweighted its shins were no more than End Sites).
/// What is left out (a joint whose world origin overflows: scales of 1e300 nested) as an error.
fn own_skeleton(
    document: &::gltf::Document,
    weighted: &[bool],
    order: &[usize],
    world: &[Option<DMat4>],
) -> std::result::Result<Option<OwnSkeleton>, String> {
    let mut is_joint = vec![false; document.nodes().len()];
    for &n in order {
        let node = document.nodes().nth(n).expect("indices from the walk");
        if let (Some(skin), Some(_)) = (node.skin(), node.mesh()) {
            for joint in skin.joints() {
                is_joint[joint.index()] = true;
            }
        }
    }
    let mut parent_of = vec![None; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            parent_of[child.index()] = Some(node.index());
        }
    }
    let joint_above = |n: usize| {
        let mut ancestor = parent_of[n];
        while let Some(a) = ancestor.filter(|&a| !is_joint[a]) {
            ancestor = parent_of[a];
        }
        ancestor
    };
    let mut moves_mesh = weighted.to_vec();
    for &n in order {
        let node = document.nodes().nth(n).expect("indices from the walk");
        if let (Some(_), None, Some(a)) = (node.mesh(), node.skin(), joint_above(n)) {
            moves_mesh[a] = true;
        }
    }
    let mut number = HashMap::new();
    let mut joints = Vec::new();
    for &n in order.iter().filter(|&&n| is_joint[n]) {
        let node = document.nodes().nth(n).expect("indices from the walk");
        let ancestor = joint_above(n);
        let name = node
            .name()
            .map_or_else(|| format!("node{n}"), str::to_string);
        let position = world[n]
            .expect("the node is in the scene")
            .transform_point3(DVec3::ZERO);
        if !position.is_finite() {
            return Err(format!(
                "its own skeleton: joint {name:?}'s position at rest is not finite"
            ));
        }
        number.insert(n, joints.len());
        joints.push(OwnJoint {
            name,
            parent: ancestor.and_then(|a| number.get(&a).copied()),
            position,
            weighted: moves_mesh[n],
        });
    }
    Ok((!joints.is_empty()).then_some(OwnSkeleton { joints }))
}
