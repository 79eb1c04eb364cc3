//! The default figure as real files differ from it, for the tests that must pass with nothing
//! beside the repository (spec §10): a piece of the mesh that sees no bone, a vertex on a
//! bone, polygons, texture coordinates and several groups in the mesh; CRLF line ends and
//! each `vn` before its `v` in the text. The course files have all of these; these variants
//! let the main suite test each property on the project's own data.

use glam::DVec3;

use super::generate_surface;
use crate::io::bvh::write_bvh_text;
use crate::io::obj::write_obj_text;
use crate::model::mesh::{Corner, ObjMesh, Passthrough};
use crate::model::motion::Bvh;
use crate::model::skeleton::Skeleton;

/// What the variant adds to the default figure. `Variant::default()` is the figure itself.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Variant {
    /// A closed cube beside the feet, outside the body: no bone is visible from it (the bones
    /// are inside the closed body), so it takes the fallback of spec §4. It is the last
    /// [`BLIND_CUBE_VERTICES`] vertices.
    pub blind_piece: bool,
    /// A small triangle inside the chest whose first corner is the chest joint itself: on two
    /// bones at distance 0 (h = ∞, its W row exactly its C row). It is the last 3 vertices
    /// (after the cube, if any).
    pub vertex_on_bone: bool,
    /// The surface's quads kept as 4-corner faces instead of split into triangles.
    pub polygons: bool,
    /// One `vt` per vertex (a cylindrical map about the figure's up), faces `v/vt/vn`.
    pub texcoords: bool,
    /// `o`, `g`, `s` and `usemtl` statements between the faces.
    pub groups: bool,
}

/// Vertices of the cube of [`Variant::blind_piece`].
pub const BLIND_CUBE_VERTICES: usize = 8;

/// How the text of a mesh is laid out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TextStyle {
    /// `\r\n` line ends.
    pub crlf: bool,
    /// Each vertex's `vn` line just before its `v` line (as in the course's person-tiny), not
    /// all the normals after all the vertices.
    pub normals_first: bool,
}

/// The default figure's mesh with `variant`'s additions, and its motion.
pub fn figure(variant: Variant) -> (ObjMesh, Bvh) {
    let (bvh, surface) = generate_surface();
    let mut mesh = if variant.polygons {
        surface.polygons()
    } else {
        surface.triangulated()
    };
    if variant.blind_piece {
        add_blind_cube(&mut mesh);
    }
    if variant.vertex_on_bone {
        let chest = Skeleton::new(&bvh).rest_positions()[node(&bvh, "Chest")];
        add_triangle(
            &mut mesh,
            [chest, chest + 0.1 * DVec3::X, chest + 0.1 * DVec3::Y],
        );
    }
    if variant.texcoords {
        add_texcoords(&mut mesh);
    }
    if variant.groups {
        add_groups(&mut mesh);
    }
    (mesh, bvh)
}

/// The default figure with its head in a closed box deeper than the torso, on the figure's
/// thin neck — as game characters have a disc or a box for a head: the body's deepest point is
/// then in the head, not in the torso (spec §13's fitting must still find the head). The box
/// is the last [`HEAD_BOX_VERTICES`] vertices; the ellipsoid head stays inside it.
pub fn box_head_figure() -> (ObjMesh, Bvh) {
    let (mut mesh, bvh) = figure(Variant::default());
    let head = Skeleton::new(&bvh).rest_positions()[node(&bvh, "Head")];
    add_box(
        &mut mesh,
        head + DVec3::new(0.0, 1.05, 0.1),
        DVec3::new(1.5, 1.35, 1.5),
    );
    (mesh, bvh)
}

/// Vertices of the box of [`box_head_figure`].
pub const HEAD_BOX_VERTICES: usize = 8;

/// The index of the node named `name`.
fn node(bvh: &Bvh, name: &str) -> usize {
    bvh.nodes
        .iter()
        .position(|n| n.name == name)
        .unwrap_or_else(|| panic!("the default figure has a node {name}"))
}

/// The OBJ text of `mesh` laid out as `style` says (the same statements as `meshout.obj`).
pub fn obj_text(mesh: &ObjMesh, style: TextStyle) -> String {
    let text = write_obj_text(mesh);
    let text = if style.normals_first {
        normals_first(&text)
    } else {
        text
    };
    if style.crlf {
        text.replace('\n', "\r\n")
    } else {
        text
    }
}

/// The BVH text of the figure's motion, CRLF when asked.
pub fn bvh_text(bvh: &Bvh, crlf: bool) -> String {
    let text = write_bvh_text(bvh);
    if crlf {
        text.replace('\n', "\r\n")
    } else {
        text
    }
}

/// Every `vn` line moved to just before the `v` line of the same number (the mesh has one
/// normal per vertex); the rest stays in order.
fn normals_first(text: &str) -> String {
    let normals: Vec<&str> = text.lines().filter(|l| l.starts_with("vn ")).collect();
    let mut next_normal = normals.iter();
    let mut out = String::with_capacity(text.len());
    for line in text.lines().filter(|l| !l.starts_with("vn ")) {
        if line.starts_with("v ") {
            if let Some(normal) = next_normal.next() {
                out.push_str(normal);
                out.push('\n');
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    for normal in next_normal {
        out.push_str(normal);
        out.push('\n');
    }
    out
}

/// A closed cube of side 0.6 beside the right foot, outside the body, outward normals.
fn add_blind_cube(mesh: &mut ObjMesh) {
    let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &p in &mesh.positions {
        min = min.min(p);
        max = max.max(p);
    }
    let (half, centre) = (0.3, DVec3::new(max.x + 1.0, min.y + 0.3, 0.0));
    add_box(mesh, centre, DVec3::splat(half));
}

/// A closed box round `centre`, `half` its half sides along x, y, z, outward normals,
/// appended to `mesh` as a piece of its own (the tests add such pieces to figures too).
pub fn add_box(mesh: &mut ObjMesh, centre: DVec3, half: DVec3) {
    let first = mesh.positions.len() as u32;
    for k in 0..8 {
        let corner = DVec3::new(
            if k & 1 == 0 { -1.0 } else { 1.0 },
            if k & 2 == 0 { -1.0 } else { 1.0 },
            if k & 4 == 0 { -1.0 } else { 1.0 },
        );
        mesh.positions.push(centre + half * corner);
        mesh.normals.push(corner / 3f64.sqrt());
    }
    // Two triangles per side, counter-clockwise seen from outside.
    const SIDES: [[u32; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    for [a, b, c, d] in SIDES {
        for triangle in [[a, b, c], [a, c, d]] {
            push_face(mesh, triangle.map(|k| first + k).to_vec());
        }
    }
}

/// A triangle of three new vertices, its normals along the triangle's normal.
fn add_triangle(mesh: &mut ObjMesh, corners: [DVec3; 3]) {
    let normal = (corners[1] - corners[0])
        .cross(corners[2] - corners[0])
        .normalize();
    let first = mesh.positions.len() as u32;
    for p in corners {
        mesh.positions.push(p);
        mesh.normals.push(normal);
    }
    push_face(mesh, vec![first, first + 1, first + 2]);
}

/// A face whose corners use vertex k and normal k (the figure's one normal per vertex).
fn push_face(mesh: &mut ObjMesh, vertices: Vec<u32>) {
    for v in vertices {
        mesh.corners.push(Corner {
            v,
            vt: None,
            vn: Some(v),
        });
    }
    mesh.face_start.push(mesh.corners.len() as u32);
}

/// One `vt` per vertex, u round the figure's up (+Y), v up its height, to 5 decimals.
fn add_texcoords(mesh: &mut ObjMesh) {
    let (low, high) = mesh
        .positions
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.y), h.max(p.y))
        });
    let round = |x: f64| (x * 1e5).round() / 1e5;
    mesh.texcoords = mesh
        .positions
        .iter()
        .map(|p| {
            let u = 0.5 + p.x.atan2(p.z) / std::f64::consts::TAU;
            vec![round(u), round((p.y - low) / (high - low))]
        })
        .collect();
    for corner in &mut mesh.corners {
        corner.vt = Some(corner.v);
    }
}

/// An object name, a material, smoothing and a new group every 2000 faces.
fn add_groups(mesh: &mut ObjMesh) {
    let statement = |faces_before: usize, text: &str| Passthrough {
        faces_before,
        text: text.to_string(),
    };
    mesh.passthrough.push(statement(0, "o figure"));
    mesh.passthrough.push(statement(0, "usemtl skin"));
    mesh.passthrough.push(statement(0, "s 1"));
    for (k, faces_before) in (0..mesh.face_count()).step_by(2000).enumerate() {
        mesh.passthrough
            .push(statement(faces_before, &format!("g part{k}")));
    }
}
