//! The rigged, animated figure as glTF 2.0 (SPEC §12): `--gltf FILE.glb|FILE.gltf` and the
//! viewer's key `g`. What comes in is a [`RiggedFigure`] (mesh, skeleton, motion, W); what goes out is
//! one GLB file (JSON chunk + one BIN chunk) or a `.gltf` JSON file with its `.bin` beside it.
//!
//! - Nodes: glTF node n is BVH node n of §2 (End Sites too, named `NAME_end`), its OFFSET as
//!   `translation`; the mesh node comes after them, a root of its own, as glTF asks of a skinned
//!   mesh (its parents' transforms would not move it). Several BVH ROOTs hang under one more node
//!   without a transform, the common root glTF requires of a skin's joints.
//! - Mesh: one primitive, the triangles of §4 (fans from each polygon's first corner), glTF
//!   vertex k = OBJ vertex k + 1, positions and rest normals in f32, `TEXCOORD_0` (v flipped,
//!   glTF's origin is the top left) only when every vertex has exactly one texture coordinate.
//! - Skin: the joints are the nodes at the parent end of a bone; bone b (p → c) moves rigidly
//!   with p (§3), so its weight goes to joint p and the weights of bones sharing a parent add up.
//!   glTF's joint matrix `G_p(t) · IBM_p` with `IBM_p = G_p(rest)⁻¹` is then exactly §3's
//!   `M_b(t)`, and glTF's skinning is §7's linear blend. Each vertex keeps at most
//!   [`MAX_JOINTS_PER_VERTEX`] joints (see [`joint_weights`]).
//! - Animation: one, a `rotation` channel per node with rotation channels (the quaternions of
//!   the channels multiplied in listed order, §3, kept on one side of the sphere from frame to
//!   frame so LINEAR's slerp takes the short way) and a `translation` channel (OFFSET + position
//!   channels) per node with position channels, keys at `k × Frame Time`.
//!
//! JSON is written by `serde_json` from the small types below rather than `gltf-json`'s: the
//! file uses a fixed handful of glTF objects, and plain structs with the spec's field names say
//! what is written more directly than a general model of every glTF object, with its
//! `Index<T>`/`Checked<T>` wrappers and its proc-macro crate, would.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::export::outputs::{write_atomically, write_atomically_together};
use crate::model::mesh::ObjMesh;
use crate::model::motion::{Bvh, Channel, NodeKind};
use crate::model::skeleton::Skeleton;
use crate::rig::Rig;

/// What the export reads: the model as read, its rig, and what was derived from them once for
/// drawing (the rest normals, the fan triangles of §4).
#[derive(Clone, Copy)]
pub struct RiggedFigure<'a> {
    pub mesh: &'a ObjMesh,
    pub bvh: &'a Bvh,
    pub skeleton: &'a Skeleton,
    pub rig: &'a Rig,
    /// One unit normal per vertex in the rest pose.
    pub rest_normals: &'a [DVec3],
    /// Fan-triangulated faces (0-based vertex indices).
    pub triangles: &'a [[u32; 3]],
}

/// A vertex keeps at most this many joints (SPEC §12): sets of four, `JOINTS_0`/`WEIGHTS_0`,
/// then `JOINTS_1`/`WEIGHTS_1` when any vertex needs more than four. Blender reads every set
/// (scripts/blender_gltf_check.py; with 12 it reads `JOINTS_2` as well); some engines read only
/// the first (three.js's loader, for one). On person-tiny eight is not enough for §12's 1e-3
/// of the height (docs/gltf.md): twelve would be.
pub const MAX_JOINTS_PER_VERTEX: usize = 8;

/// A vertex drops its smallest joint weights as long as together they sum to at most this,
/// then is renormalised (SPEC §12). Heat-diffusion weights never reach zero, and a joint that
/// carries 1e-5 of a vertex only costs a slot.
pub const JOINT_WEIGHT_PRUNE_TOTAL: f64 = 1e-4;

/// glTF's GLB header magic, `glTF` in ASCII, little-endian.
const GLB_MAGIC: u32 = 0x4654_6C67;
/// GLB chunk types: `JSON` and `BIN\0`.
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;
/// bufferView targets.
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
/// accessor component types.
const UNSIGNED_BYTE: u32 = 5121;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;
const FLOAT: u32 = 5126;
/// primitive modes.
const MODE_POINTS: u32 = 0;
const MODE_TRIANGLES: u32 = 4;

/// The two file forms of §12, told apart by the file name's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GltfForm {
    /// `.glb`: one binary file.
    Binary,
    /// `.gltf`: JSON, with its buffer in `FILE.bin` beside it.
    Json,
}

impl GltfForm {
    /// The form a file name asks for (`.glb` or `.gltf`, any case); None for any other.
    pub fn of(path: &Path) -> Option<GltfForm> {
        let extension = path.extension().map(|e| e.to_string_lossy().to_lowercase());
        match extension.as_deref() {
            Some("glb") => Some(GltfForm::Binary),
            Some("gltf") => Some(GltfForm::Json),
            _ => None,
        }
    }
}

/// A vertex's joints and weights as the file stores them: `slots` per vertex (4 or 8), the
/// heaviest first, unused slots joint 0 with weight 0; each vertex's f32 weights sum to 1 to
/// within f32 rounding of the heaviest.
#[derive(Clone, Debug, PartialEq)]
pub struct JointWeights {
    pub slots: usize,
    /// `slots` joint indices per vertex (indices into the skin's joint list).
    pub joints: Vec<u16>,
    pub weights: Vec<f32>,
}

/// The skin's joints: the nodes that are the parent end of a bone, in node order, and the
/// joint of every bone (its parent's).
#[derive(Clone, Debug, PartialEq)]
pub struct Joints {
    pub nodes: Vec<usize>,
    pub of_bone: Vec<u16>,
}

impl Joints {
    pub fn new(figure: &RiggedFigure) -> Result<Joints> {
        let bones = &figure.skeleton.bones;
        let mut is_joint = vec![false; figure.bvh.nodes.len()];
        for bone in bones {
            is_joint[bone.parent] = true;
        }
        let nodes: Vec<usize> = (0..is_joint.len()).filter(|&n| is_joint[n]).collect();
        if nodes.len() > usize::from(u16::MAX) + 1 {
            return Err(Error::Usage(format!(
                "glTF: the skeleton has {} joints; a glTF skin holds at most 65536",
                nodes.len()
            )));
        }
        let mut joint_of_node = vec![0u16; is_joint.len()];
        for (joint, &node) in nodes.iter().enumerate() {
            joint_of_node[node] = joint as u16;
        }
        let of_bone = bones
            .iter()
            .map(|bone| joint_of_node[bone.parent])
            .collect();
        Ok(Joints { nodes, of_bone })
    }
}

/// Each vertex's weights per joint (W summed over the bones of each joint), cut as §12 says:
/// heaviest first, the smallest dropped while together they stay within
/// [`JOINT_WEIGHT_PRUNE_TOTAL`], at most [`MAX_JOINTS_PER_VERTEX`] kept, renormalised to sum 1.
/// Weights ≤ 0 are dropped first (glTF has no negative weights; the rig's are ≥ 0 but for
/// rounding). The sum is made 1 in f32 as stored: the heaviest weight is 1 minus the others'
/// f32 values. A vertex with no positive weight (not possible from the rig, whose rows sum to
/// 1) goes with the parent joint of its closest bone.
pub fn joint_weights(figure: &RiggedFigure, joints: &Joints) -> JointWeights {
    const K: usize = MAX_JOINTS_PER_VERTEX;
    // Vertices per task: W's columns are read a chunk at a time, and person-small's 3561
    // vertices are four tasks for the two cores.
    const CHUNK: usize = 1024;
    let rig = &figure.rig;
    let (v, b) = (rig.vertex_count, rig.bone_count);
    let joint_count = joints.nodes.len();
    let mut kept_joints = vec![[0u16; K]; v];
    let mut kept_weights = vec![[0f32; K]; v];
    let most = kept_joints
        .par_chunks_mut(CHUNK)
        .zip(kept_weights.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(chunk, (out_joints, out_weights))| {
            let (first, len) = (chunk * CHUNK, out_joints.len());
            // The chunk's joint sums, joint after joint: each bone's column of W (column-major)
            // is added to its joint's row in one contiguous pass.
            let mut sums = vec![0f64; joint_count * len];
            for j in 0..b {
                let column = &rig.weights[j * v + first..j * v + first + len];
                let joint = usize::from(joints.of_bone[j]);
                for (sum, &w) in sums[joint * len..(joint + 1) * len].iter_mut().zip(column) {
                    *sum += w;
                }
            }
            let mut row: Vec<(u16, f64)> = Vec::with_capacity(joint_count);
            let mut most = 0;
            for (k, (slot_joints, slot_weights)) in out_joints
                .iter_mut()
                .zip(out_weights.iter_mut())
                .enumerate()
            {
                row.clear();
                row.extend((0..joint_count).filter_map(|joint| {
                    let w = sums[joint * len + k];
                    (w > 0.0).then_some((joint as u16, w))
                }));
                let kept = cut_row(&mut row);
                if kept == 0 {
                    let closest = rig
                        .closest
                        .row(first + k)
                        .first()
                        .map_or(0, |&b| b as usize);
                    row.clear();
                    row.push((joints.of_bone.get(closest).copied().unwrap_or(0), 1.0));
                }
                let row = &row[..kept.max(1)];
                let total: f64 = row.iter().map(|&(_, w)| w).sum();
                let mut rest = 0.0;
                for (slot, &(joint, w)) in row.iter().enumerate().skip(1) {
                    let w = (w / total) as f32;
                    slot_joints[slot] = joint;
                    slot_weights[slot] = w;
                    rest += f64::from(w);
                }
                slot_joints[0] = row[0].0;
                slot_weights[0] = (1.0 - rest) as f32;
                most = most.max(row.len());
            }
            most
        })
        .max()
        .unwrap_or(0);
    // Whole sets of four: 4 when no vertex needs more, else 8.
    let slots = most.div_ceil(4).max(1) * 4;
    let (mut joints_out, mut weights_out) =
        (Vec::with_capacity(v * slots), Vec::with_capacity(v * slots));
    for (j, w) in kept_joints.iter().zip(&kept_weights) {
        joints_out.extend_from_slice(&j[..slots]);
        weights_out.extend_from_slice(&w[..slots]);
    }
    JointWeights {
        slots,
        joints: joints_out,
        weights: weights_out,
    }
}

/// Orders the first entries of `row` (joint, weight > 0) heaviest first (ties by joint) and
/// returns how many of them are kept: the smallest dropped while together they stay within
/// [`JOINT_WEIGHT_PRUNE_TOTAL`] (never the last one), then at most [`MAX_JOINTS_PER_VERTEX`].
/// Only the heaviest eight need an order: when the rest sum to more than the allowance, the
/// dropping stops among them and the cut keeps the eight; otherwise all of them go and the
/// dropping goes on among the eight.
fn cut_row(row: &mut [(u16, f64)]) -> usize {
    const K: usize = MAX_JOINTS_PER_VERTEX;
    let heavier = |a: &(u16, f64), b: &(u16, f64)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0));
    let mut dropped = 0.0;
    if row.len() > K {
        row.select_nth_unstable_by(K - 1, heavier);
        dropped = row[K..].iter().map(|&(_, w)| w).sum();
        if dropped > JOINT_WEIGHT_PRUNE_TOTAL {
            row[..K].sort_unstable_by(heavier);
            return K;
        }
    }
    let top = row.len().min(K);
    row[..top].sort_unstable_by(heavier);
    let mut kept = top;
    while kept > 1 && dropped + row[kept - 1].1 <= JOINT_WEIGHT_PRUNE_TOTAL {
        dropped += row[kept - 1].1;
        kept -= 1;
    }
    kept
}

/// The rotation of a node's rotation channels for one motion row: the axis rotations
/// multiplied in listed order (§3); `None` for a node without rotation channels.
fn node_rotation(channels: &[Channel], values: &[f64]) -> Option<DQuat> {
    let mut rotation = None;
    for (&channel, &degrees) in channels.iter().zip(values) {
        let radians = degrees.to_radians();
        let q = match channel {
            Channel::Xrotation => DQuat::from_rotation_x(radians),
            Channel::Yrotation => DQuat::from_rotation_y(radians),
            Channel::Zrotation => DQuat::from_rotation_z(radians),
            _ => continue,
        };
        rotation = Some(rotation.unwrap_or(DQuat::IDENTITY) * q);
    }
    rotation
}

/// The node's translation for one motion row: OFFSET plus its position channels (§3).
fn node_translation(offset: DVec3, channels: &[Channel], values: &[f64]) -> DVec3 {
    let mut translation = offset;
    for (&channel, &value) in channels.iter().zip(values) {
        if !channel.is_rotation() {
            translation[channel.axis()] += value;
        }
    }
    translation
}

/// The glTF names of the BVH nodes: joints as in the file, an End Site `NAME_end` after its
/// parent (§12).
pub fn node_names(bvh: &Bvh) -> Vec<String> {
    bvh.nodes
        .iter()
        .map(|node| match (node.kind, node.parent) {
            (NodeKind::EndSite, Some(p)) => format!("{}_end", bvh.nodes[p].name),
            _ => node.name.clone(),
        })
        .collect()
}

// ---- the JSON document (glTF 2.0 schema names) ----

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Document {
    asset: Asset,
    scene: usize,
    scenes: Vec<SceneJson>,
    nodes: Vec<NodeJson>,
    meshes: Vec<MeshJson>,
    skins: Vec<SkinJson>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    animations: Vec<AnimationJson>,
    accessors: Vec<Accessor>,
    buffer_views: Vec<BufferView>,
    buffers: Vec<Buffer>,
}

#[derive(Serialize)]
struct Asset {
    version: &'static str,
    generator: String,
}

#[derive(Serialize)]
struct SceneJson {
    name: String,
    nodes: Vec<usize>,
}

#[derive(Serialize)]
struct NodeJson {
    name: String,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    children: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    translation: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mesh: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    skin: Option<usize>,
}

#[derive(Serialize)]
struct MeshJson {
    name: String,
    primitives: Vec<Primitive>,
}

#[derive(Serialize)]
struct Primitive {
    attributes: BTreeMap<String, usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    indices: Option<usize>,
    mode: u32,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct SkinJson {
    name: String,
    inverse_bind_matrices: usize,
    skeleton: usize,
    joints: Vec<usize>,
}

#[derive(Serialize)]
struct AnimationJson {
    name: String,
    channels: Vec<AnimationChannel>,
    samplers: Vec<Sampler>,
}

#[derive(Serialize)]
struct AnimationChannel {
    sampler: usize,
    target: Target,
}

#[derive(Serialize)]
struct Target {
    node: usize,
    path: &'static str,
}

#[derive(Serialize)]
struct Sampler {
    input: usize,
    output: usize,
    interpolation: &'static str,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Accessor {
    buffer_view: usize,
    component_type: u32,
    count: usize,
    #[serde(rename = "type")]
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    min: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max: Option<Vec<f64>>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct BufferView {
    buffer: usize,
    byte_offset: usize,
    byte_length: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    target: Option<u32>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Buffer {
    byte_length: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    uri: Option<String>,
}

/// The binary buffer and the accessors over it, one bufferView each, every view starting on
/// a 4-byte boundary (which serves every component size here: f32, u32, u16, u8, and the
/// 4-byte alignment glTF asks of vertex attributes and matrices).
#[derive(Default)]
struct BufferBuilder {
    bin: Vec<u8>,
    accessors: Vec<Accessor>,
    views: Vec<BufferView>,
}

/// A number that can go into the buffer, little-endian as glTF stores it.
trait Component: Copy {
    const TYPE: u32;
    fn put(self, out: &mut Vec<u8>);
}

impl Component for f32 {
    const TYPE: u32 = FLOAT;
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}
impl Component for u32 {
    const TYPE: u32 = UNSIGNED_INT;
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}
impl Component for u16 {
    const TYPE: u32 = UNSIGNED_SHORT;
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}
impl Component for u8 {
    const TYPE: u32 = UNSIGNED_BYTE;
    fn put(self, out: &mut Vec<u8>) {
        out.push(self);
    }
}

/// The accessor type for `n` components per element.
fn element_type(n: usize) -> &'static str {
    match n {
        1 => "SCALAR",
        2 => "VEC2",
        3 => "VEC3",
        4 => "VEC4",
        _ => "MAT4",
    }
}

impl BufferBuilder {
    /// Appends `values` (`width` components per element) as a new bufferView and accessor;
    /// returns the accessor's index. `bounds`: write min/max (required for POSITION and for
    /// animation inputs), taken from the values as stored.
    fn push<T: Component + Into<f64>>(
        &mut self,
        values: &[T],
        width: usize,
        target: Option<u32>,
        bounds: bool,
    ) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let start = self.bin.len();
        self.bin.reserve(std::mem::size_of_val(values));
        for &x in values {
            x.put(&mut self.bin);
        }
        let (min, max) = if bounds {
            let mut min = vec![f64::INFINITY; width];
            let mut max = vec![f64::NEG_INFINITY; width];
            for element in values.chunks_exact(width) {
                for (c, &x) in element.iter().enumerate() {
                    let x: f64 = x.into();
                    min[c] = min[c].min(x);
                    max[c] = max[c].max(x);
                }
            }
            (Some(min), Some(max))
        } else {
            (None, None)
        };
        self.views.push(BufferView {
            buffer: 0,
            byte_offset: start,
            byte_length: self.bin.len() - start,
            target,
        });
        self.accessors.push(Accessor {
            buffer_view: self.views.len() - 1,
            component_type: T::TYPE,
            count: values.len() / width,
            kind: element_type(width),
            min,
            max,
        });
        self.accessors.len() - 1
    }
}

/// The figure as glTF: the JSON document (its buffer's `uri` still unset) and the buffer.
pub struct GltfAsset {
    document: Document,
    bin: Vec<u8>,
}

impl GltfAsset {
    /// The binary buffer (already a multiple of 4 bytes long).
    pub fn bin(&self) -> &[u8] {
        &self.bin
    }

    /// The whole GLB file: 12-byte header, the JSON chunk padded with spaces to 4 bytes, the
    /// BIN chunk (glTF 2.0 §4.4).
    pub fn to_glb(&self) -> Vec<u8> {
        let mut json = serde_json::to_vec(&self.document).expect("the document serialises");
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let length = 12 + 8 + json.len() + 8 + self.bin.len();
        let mut glb = Vec::with_capacity(length);
        for word in [GLB_MAGIC, 2, length as u32, json.len() as u32, CHUNK_JSON] {
            glb.extend_from_slice(&word.to_le_bytes());
        }
        glb.extend_from_slice(&json);
        for word in [self.bin.len() as u32, CHUNK_BIN] {
            glb.extend_from_slice(&word.to_le_bytes());
        }
        glb.extend_from_slice(&self.bin);
        glb
    }

    /// The `.gltf` JSON, its buffer at the relative URI `bin_uri` (already escaped).
    pub fn to_gltf_json(&mut self, bin_uri: &str) -> Vec<u8> {
        self.document.buffers[0].uri = Some(bin_uri.to_string());
        let mut json = serde_json::to_vec_pretty(&self.document).expect("the document serialises");
        self.document.buffers[0].uri = None;
        json.push(b'\n');
        json
    }
}

/// The figure as glTF 2.0 (the module docs say what it holds). `mesh_name` names the
/// scene, the mesh and its node; `animation_name` the animation (the BVH file's stem).
pub fn build_gltf(
    figure: &RiggedFigure,
    mesh_name: &str,
    animation_name: &str,
) -> Result<GltfAsset> {
    let bvh = &figure.bvh;
    let joints = Joints::new(figure)?;
    let mut buffer = BufferBuilder::default();

    // Nodes 0..N: the skeleton; N: the mesh; N + 1: the common root of several ROOTs.
    let names = node_names(bvh);
    let children = bvh.children();
    let mut nodes: Vec<NodeJson> = bvh
        .nodes
        .iter()
        .zip(names)
        .zip(children)
        .map(|((node, name), children)| NodeJson {
            name,
            children,
            translation: Some(node.offset.to_array()),
            mesh: None,
            skin: None,
        })
        .collect();
    let roots: Vec<usize> = (0..bvh.nodes.len())
        .filter(|&n| bvh.nodes[n].parent.is_none())
        .collect();
    let mesh_node = nodes.len();
    nodes.push(NodeJson {
        name: mesh_name.to_string(),
        children: Vec::new(),
        translation: None,
        mesh: Some(0),
        skin: Some(0),
    });
    let skeleton_root = if roots.len() == 1 {
        roots[0]
    } else {
        nodes.push(NodeJson {
            name: "skeleton".into(),
            children: roots.clone(),
            translation: None,
            mesh: None,
            skin: None,
        });
        nodes.len() - 1
    };

    let primitive = mesh_primitive(figure, &joints, &mut buffer);

    // Inverse bind matrices: G_p(rest)⁻¹, a translation (the rest pose has no rotation), in
    // column-major order.
    let mut inverse_bind = Vec::with_capacity(16 * joints.nodes.len());
    for &node in &joints.nodes {
        let matrix = figure.skeleton.rest_world_inverse[node];
        inverse_bind.extend(matrix.to_cols_array().iter().map(|&x| x as f32));
    }
    let inverse_bind_matrices = buffer.push(&inverse_bind, 16, None, false);

    let animations = animation(bvh, animation_name, &mut buffer)?;

    let document = Document {
        asset: Asset {
            version: "2.0",
            generator: format!("personviewer {}", env!("CARGO_PKG_VERSION")),
        },
        scene: 0,
        scenes: vec![SceneJson {
            name: mesh_name.to_string(),
            nodes: vec![skeleton_root, mesh_node],
        }],
        nodes,
        meshes: vec![MeshJson {
            name: mesh_name.to_string(),
            primitives: vec![primitive],
        }],
        skins: vec![SkinJson {
            name: "skeleton".into(),
            inverse_bind_matrices,
            skeleton: skeleton_root,
            joints: joints.nodes.clone(),
        }],
        animations,
        accessors: buffer.accessors,
        buffer_views: buffer.views,
        buffers: vec![Buffer {
            byte_length: buffer.bin.len(),
            uri: None,
        }],
    };
    if buffer.bin.len() > u32::MAX as usize - (1 << 24) {
        return Err(Error::Usage(format!(
            "glTF: the mesh needs {} bytes of buffer; a GLB holds at most 4 GiB",
            buffer.bin.len()
        )));
    }
    Ok(GltfAsset {
        document,
        bin: buffer.bin,
    })
}

/// The mesh's one primitive: positions, normals, texture coordinates where every vertex has
/// exactly one, joints and weights, and the triangles.
fn mesh_primitive(figure: &RiggedFigure, joints: &Joints, buffer: &mut BufferBuilder) -> Primitive {
    let mesh = &figure.mesh;
    let mut attributes = BTreeMap::new();
    let positions: Vec<f32> = mesh
        .positions
        .par_iter()
        .flat_map_iter(|p| p.as_vec3().to_array())
        .collect();
    attributes.insert(
        "POSITION".into(),
        buffer.push(&positions, 3, Some(ARRAY_BUFFER), true),
    );
    drop(positions);
    // Unit length in f32 as stored: the f64 unit normal rounded, then normalised again.
    let normals: Vec<f32> = figure
        .rest_normals
        .par_iter()
        .flat_map_iter(|n| n.as_vec3().normalize_or(glam::Vec3::Y).to_array())
        .collect();
    attributes.insert(
        "NORMAL".into(),
        buffer.push(&normals, 3, Some(ARRAY_BUFFER), false),
    );
    drop(normals);
    if let Some(texcoords) = vertex_texcoords(figure) {
        attributes.insert(
            "TEXCOORD_0".into(),
            buffer.push(&texcoords, 2, Some(ARRAY_BUFFER), false),
        );
    }
    let weights = joint_weights(figure, joints);
    let slots = weights.slots;
    for set in 0..slots / 4 {
        let columns = |v: usize| set * 4 + v * slots..set * 4 + v * slots + 4;
        let count = mesh.vertex_count();
        let joint_values: Vec<u16> = (0..count)
            .flat_map(|v| weights.joints[columns(v)].iter().copied())
            .collect();
        let joint_accessor = if joints.nodes.len() <= 256 {
            let bytes: Vec<u8> = joint_values.iter().map(|&j| j as u8).collect();
            buffer.push(&bytes, 4, Some(ARRAY_BUFFER), false)
        } else {
            buffer.push(&joint_values, 4, Some(ARRAY_BUFFER), false)
        };
        let weight_values: Vec<f32> = (0..count)
            .flat_map(|v| weights.weights[columns(v)].iter().copied())
            .collect();
        let weight_accessor = buffer.push(&weight_values, 4, Some(ARRAY_BUFFER), false);
        attributes.insert(format!("JOINTS_{set}"), joint_accessor);
        attributes.insert(format!("WEIGHTS_{set}"), weight_accessor);
    }
    // Indices in u16 where every index fits below 65535 (the value glTF reserves for a strip
    // restart), otherwise u32. A mesh without faces is its points.
    let (indices, mode) = if figure.triangles.is_empty() {
        (None, MODE_POINTS)
    } else if mesh.vertex_count() <= usize::from(u16::MAX) {
        let indices: Vec<u16> = figure
            .triangles
            .iter()
            .flatten()
            .map(|&i| i as u16)
            .collect();
        (
            Some(buffer.push(&indices, 1, Some(ELEMENT_ARRAY_BUFFER), false)),
            MODE_TRIANGLES,
        )
    } else {
        let indices: &[u32] = figure.triangles.as_flattened();
        (
            Some(buffer.push(indices, 1, Some(ELEMENT_ARRAY_BUFFER), false)),
            MODE_TRIANGLES,
        )
    };
    Primitive {
        attributes,
        indices,
        mode,
    }
}

/// `(u, 1 − v)` per vertex when every vertex is used by face corners with one and the same
/// texture coordinate (glTF has one per vertex, and §12 allows no split); `None` otherwise.
fn vertex_texcoords(figure: &RiggedFigure) -> Option<Vec<f32>> {
    let mesh = &figure.mesh;
    if mesh.texcoords.is_empty() {
        return None;
    }
    let mut uv: Vec<Option<[f64; 2]>> = vec![None; mesh.vertex_count()];
    for corner in &mesh.corners {
        let vt = corner.vt?;
        let t = &mesh.texcoords[vt as usize];
        let value = [
            t.first().copied().unwrap_or(0.0),
            t.get(1).copied().unwrap_or(0.0),
        ];
        match &uv[corner.v as usize] {
            None => uv[corner.v as usize] = Some(value),
            Some(seen) if *seen == value => {}
            Some(_) => return None,
        }
    }
    let mut texcoords = Vec::with_capacity(2 * uv.len());
    for value in uv {
        let [u, v] = value?;
        texcoords.extend([u as f32, (1.0 - v) as f32]);
    }
    Some(texcoords)
}

/// The motion as one animation (none for a motion without frames or a skeleton without
/// channels).
fn animation(bvh: &Bvh, name: &str, buffer: &mut BufferBuilder) -> Result<Vec<AnimationJson>> {
    let animated = bvh.nodes.iter().any(|n| !n.channels.is_empty());
    if bvh.frame_count == 0 || !animated {
        return Ok(Vec::new());
    }
    let times: Vec<f32> = (0..bvh.frame_count)
        .map(|k| (k as f64 * bvh.frame_time) as f32)
        .collect();
    if times.windows(2).any(|t| t[1] <= t[0]) {
        return Err(Error::Usage(format!(
            "glTF: a Frame Time of {} s over {} frames gives key times that f32 cannot tell apart",
            bvh.frame_time, bvh.frame_count
        )));
    }
    let input = buffer.push(&times, 1, None, true);
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    let mut add = |node: usize, path: &'static str, accessor: usize| {
        samplers.push(Sampler {
            input,
            output: accessor,
            interpolation: "LINEAR",
        });
        channels.push(AnimationChannel {
            sampler: samplers.len() - 1,
            target: Target { node, path },
        });
    };
    // The keys of every node at once (on all cores), then into the buffer in node order.
    let keys: Vec<_> = bvh
        .nodes
        .par_iter()
        .map(|node| {
            let values = |f: usize| &bvh.frame(f)[node.first_channel..][..node.channels.len()];
            let rotations = node.channels.iter().any(|c| c.is_rotation()).then(|| {
                let mut rotations = Vec::with_capacity(4 * bvh.frame_count);
                let mut previous = DQuat::IDENTITY;
                for f in 0..bvh.frame_count {
                    let mut q = node_rotation(&node.channels, values(f))
                        .unwrap_or(DQuat::IDENTITY)
                        .normalize();
                    // q and −q are the same rotation; the one nearer the last key keeps
                    // slerp between keys on the short arc.
                    if q.dot(previous) < 0.0 {
                        q = -q;
                    }
                    previous = q;
                    rotations.extend(q.to_array().map(|x| x as f32));
                }
                rotations
            });
            let translations = node.channels.iter().any(|c| !c.is_rotation()).then(|| {
                let mut translations = Vec::with_capacity(3 * bvh.frame_count);
                for f in 0..bvh.frame_count {
                    let t = node_translation(node.offset, &node.channels, values(f));
                    translations.extend(t.to_array().map(|x| x as f32));
                }
                translations
            });
            (rotations, translations)
        })
        .collect();
    for (n, (rotations, translations)) in keys.iter().enumerate() {
        if let Some(rotations) = rotations {
            let accessor = buffer.push(rotations, 4, None, false);
            add(n, "rotation", accessor);
        }
        if let Some(translations) = translations {
            let accessor = buffer.push(translations, 3, None, false);
            add(n, "translation", accessor);
        }
    }
    Ok(vec![AnimationJson {
        name: name.to_string(),
        channels,
        samplers,
    }])
}

/// A file name as a relative URI reference: every byte outside RFC 3986's unreserved set
/// percent-encoded.
fn uri_of_file_name(name: &std::ffi::OsStr) -> String {
    #[cfg(unix)]
    let bytes = std::os::unix::ffi::OsStrExt::as_bytes(name).to_vec();
    #[cfg(not(unix))]
    let bytes = name.to_string_lossy().into_owned().into_bytes();
    let mut uri = String::new();
    for &byte in &bytes {
        if byte.is_ascii_alphanumeric() || b"-._~".contains(&byte) {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

/// The stem of a file name, for the names inside the file.
fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "figure".into(), |s| s.to_string_lossy().into_owned())
}

/// `--gltf FILE`: writes the figure to `file` (`.glb`), or to `file` (`.gltf`) and the `.bin`
/// beside it, atomically (both or neither); returns the paths written. The mesh and the
/// animation are named after the stems of `mesh_path` and `motion_path`.
pub fn write_gltf(
    file: &Path,
    figure: &RiggedFigure,
    mesh_path: &Path,
    motion_path: &Path,
) -> Result<Vec<PathBuf>> {
    let form = GltfForm::of(file)
        .ok_or_else(|| Error::output(file, "a glTF file name ends in .glb or .gltf"))?;
    let mut asset = build_gltf(figure, &stem(mesh_path), &stem(motion_path))?;
    match form {
        GltfForm::Binary => {
            write_atomically(file, &asset.to_glb())?;
            Ok(vec![file.to_path_buf()])
        }
        GltfForm::Json => {
            let bin_path = file.with_extension("bin");
            let bin_name = bin_path.file_name().unwrap_or_default();
            let json = asset.to_gltf_json(&uri_of_file_name(bin_name));
            write_atomically_together(&[(&bin_path, asset.bin()), (file, &json)])?;
            Ok(vec![bin_path, file.to_path_buf()])
        }
    }
}

/// Where the viewer's `g` writes: `MESH.glb` in `out_dir`, MESH the mesh file's stem.
pub fn viewer_gltf_path(out_dir: &Path, mesh_path: &Path) -> PathBuf {
    out_dir.join(format!("{}.glb", stem(mesh_path)))
}
