//! The document as a whole: the nodes (glTF node n is BVH node n of §2), the scene, and the
//! mesh, skin and animation put together over one buffer.

use super::animation::animation;
use super::buffer::BufferBuilder;
use super::container::GltfAsset;
use super::json::{Asset, Buffer, Document, MeshJson, NodeJson, SceneJson, SkinJson};
use super::looks::looks;
use super::mesh::mesh_primitives;
use super::skin::{push_inverse_bind_matrices, skin_joints};
use super::RiggedFigure;
use crate::model::motion::{Bvh, NodeKind};

/// A figure that glTF cannot hold, by a limit of the format; [`super::write_gltf`] reports it
/// as an error of the file it was to write.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Limit(pub String);

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Limit {}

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

/// The nodes of the file and which of them the scene and the skin start from.
struct Nodes {
    nodes: Vec<NodeJson>,
    /// The mesh's node.
    mesh: usize,
    /// The one ROOT, or the node above several.
    skeleton_root: usize,
}

/// Nodes 0..N: the skeleton, each with its OFFSET as `translation`; N: the mesh, a root of
/// its own, as glTF asks of a skinned mesh (its parents' transforms would not move it);
/// N + 1 for several ROOTs: the common root without a transform that glTF requires of a
/// skin's joints.
fn scene_nodes(bvh: &Bvh, mesh_name: &str) -> Nodes {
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
    let mesh = nodes.len();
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
            children: roots,
            translation: None,
            mesh: None,
            skin: None,
        });
        nodes.len() - 1
    };
    Nodes {
        nodes,
        mesh,
        skeleton_root,
    }
}

/// The figure as glTF 2.0 (the module docs say what it holds). `mesh_name` names the
/// scene, the mesh and its node; `animation_name` the animation (the BVH file's stem).
pub fn build_gltf(
    figure: &RiggedFigure,
    mesh_name: &str,
    animation_name: &str,
) -> Result<GltfAsset, Limit> {
    let joints = skin_joints(figure)?;
    let mut buffer = BufferBuilder::default();
    let nodes = scene_nodes(figure.bvh, mesh_name);
    let primitives = mesh_primitives(figure, joints, &mut buffer);
    let inverse_bind_matrices = push_inverse_bind_matrices(figure, joints, &mut buffer);
    let animations = animation(figure.bvh, animation_name, &mut buffer)?;
    let looks = looks(figure.character, &mut buffer);
    if buffer.bin.len() > u32::MAX as usize - (1 << 24) {
        return Err(Limit(format!(
            "the mesh needs {} bytes of buffer; a GLB holds at most 4 GiB",
            buffer.bin.len()
        )));
    }
    let document = Document {
        asset: Asset {
            version: "2.0",
            generator: format!("personviewer {}", env!("CARGO_PKG_VERSION")),
        },
        scene: 0,
        scenes: vec![SceneJson {
            name: mesh_name.to_string(),
            nodes: vec![nodes.skeleton_root, nodes.mesh],
        }],
        nodes: nodes.nodes,
        meshes: vec![MeshJson {
            name: mesh_name.to_string(),
            primitives,
        }],
        materials: looks.materials,
        textures: looks.textures,
        images: looks.images,
        samplers: looks.samplers,
        skins: vec![SkinJson {
            name: "skeleton".into(),
            inverse_bind_matrices,
            skeleton: nodes.skeleton_root,
            joints: joints.to_vec(),
        }],
        animations,
        accessors: buffer.accessors,
        buffer_views: buffer.views,
        buffers: vec![Buffer {
            byte_length: buffer.bin.len(),
            uri: None,
        }],
    };
    Ok(GltfAsset {
        document,
        bin: buffer.bin,
    })
}
