//! Our own Wavefront OBJ reader and writer.
//!
//! SPEC §2 forbids any renumbering: vertex i of the program is the i-th `v` line of the file,
//! unreferenced vertices stay, and nothing is merged or split. (That is why `tobj` is only a
//! test-time cross-check: it renumbers positions by first use in a face.) Faces keep their index
//! structure (`a`, `a/b`, `a//c`, `a/b/c`) so that `meshout.obj` reads back bit for bit (§5).
//! Numbers are f64; errors name the file and line (§8).

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::io::numfmt::{push_f64, push_spaced_f64s};
use crate::io::text::{lines, read_text_file, Place};
use crate::model::mesh::{Corner, ObjMesh, Passthrough};

/// Keywords that carry no geometry we use but are valid OBJ; kept verbatim.
const PASSTHROUGH_KEYWORDS: &[&str] = &[
    "o",
    "g",
    "s",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "vp",
    "mg",
    "lod",
    "bevel",
    "c_interp",
    "d_interp",
    "shadow_obj",
    "trace_obj",
];

/// Reads an OBJ file.
pub fn read_obj(path: &Path) -> Result<ObjMesh> {
    let text = read_text_file(path)?;
    parse_obj(path, &text)
}

/// Parses OBJ text; `path` is only used in error messages.
pub fn parse_obj(path: &Path, text: &str) -> Result<ObjMesh> {
    let mut reader = ObjReader::default();
    for (line_no, line) in lines(text) {
        reader.statement(Place::new(path, line_no), line)?;
    }
    reader.finish(path, text)
}

/// The mesh read so far, and what the checks at the end of the file need.
struct ObjReader {
    mesh: ObjMesh,
    /// The line of each face: positive indices may refer to vertices defined later in the
    /// file, so they are checked once the counts are known, with messages at these lines.
    face_lines: Vec<usize>,
    /// The last line that is not blank: where a message about the whole file points.
    last_line: usize,
}

impl Default for ObjReader {
    fn default() -> ObjReader {
        let mut mesh = ObjMesh::default();
        mesh.face_start.push(0);
        ObjReader {
            mesh,
            face_lines: Vec::new(),
            last_line: 0,
        }
    }
}

impl ObjReader {
    /// One line of the file.
    fn statement(&mut self, at: Place, line: &str) -> Result<()> {
        if !line.trim().is_empty() {
            self.last_line = at.line;
        }
        let content = match line.find('#') {
            Some(cut) => &line[..cut],
            None => line,
        };
        let mut fields = content.split_ascii_whitespace();
        let Some(keyword) = fields.next() else {
            return Ok(());
        };
        match keyword {
            "v" => self.vertex(at, fields),
            "vn" => self.normal(at, fields),
            "vt" => self.texcoord(at, fields),
            "f" => self.face(at, fields),
            _ if PASSTHROUGH_KEYWORDS.contains(&keyword) => {
                self.mesh.passthrough.push(Passthrough {
                    faces_before: self.mesh.face_count(),
                    text: content
                        .split_ascii_whitespace()
                        .collect::<Vec<_>>()
                        .join(" "),
                });
                Ok(())
            }
            _ => Err(unknown_statement(at, keyword)),
        }
    }

    /// `v x y z [w | r g b]`.
    fn vertex<'t>(&mut self, at: Place, mut fields: impl Iterator<Item = &'t str>) -> Result<()> {
        let xyz = parse_numbers::<3>(at, &mut fields, "v", "x y z")?;
        for value in xyz {
            at.coordinate("a vertex coordinate", value)?;
        }
        let extra = rest_numbers(at, fields, "v")?;
        if extra.len() > 4 {
            return Err(at.error(format!(
                "a 'v' line has 3, 4 or 6 numbers, found {}",
                3 + extra.len()
            )));
        }
        let mesh = &mut self.mesh;
        if !extra.is_empty() {
            mesh.position_extras
                .push((mesh.positions.len() as u32, extra));
        }
        mesh.positions.push(DVec3::from_array(xyz));
        check_count(at, mesh.positions.len(), "vertices")
    }

    /// `vn x y z`.
    fn normal<'t>(&mut self, at: Place, mut fields: impl Iterator<Item = &'t str>) -> Result<()> {
        let xyz = parse_numbers::<3>(at, &mut fields, "vn", "x y z")?;
        let extra = fields.count();
        if extra > 0 {
            return Err(at.error(format!(
                "a 'vn' line needs exactly 3 numbers (x y z), found {}",
                3 + extra
            )));
        }
        self.mesh.normals.push(DVec3::from_array(xyz));
        check_count(at, self.mesh.normals.len(), "normals")
    }

    /// `vt u [v [w]]`.
    fn texcoord<'t>(&mut self, at: Place, fields: impl Iterator<Item = &'t str>) -> Result<()> {
        let uvw = rest_numbers(at, fields, "vt")?;
        if uvw.is_empty() || uvw.len() > 3 {
            return Err(at.error(format!(
                "a 'vt' line has 1 to 3 numbers, found {}",
                uvw.len()
            )));
        }
        self.mesh.texcoords.push(uvw);
        check_count(at, self.mesh.texcoords.len(), "texture coordinates")
    }

    /// `f c1 c2 c3 …`, at least 3 corners.
    fn face<'t>(&mut self, at: Place, fields: impl Iterator<Item = &'t str>) -> Result<()> {
        let start = self.mesh.corners.len();
        for field in fields {
            let corner = parse_corner(at, field, &self.mesh)?;
            self.mesh.corners.push(corner);
        }
        let count = self.mesh.corners.len() - start;
        if count < 3 {
            return Err(at.error(format!("a face needs at least 3 corners, found {count}")));
        }
        check_count(at, self.mesh.corners.len(), "face corners")?;
        self.mesh.face_start.push(self.mesh.corners.len() as u32);
        self.face_lines.push(at.line);
        Ok(())
    }

    /// The checks that need the whole file: every face index names an entry (forward
    /// references), and there is a mesh at all.
    fn finish(self, path: &Path, text: &str) -> Result<ObjMesh> {
        let mesh = self.mesh;
        for (f, &line_no) in self.face_lines.iter().enumerate() {
            let at = Place::new(path, line_no);
            for c in mesh.face(f) {
                check_index(at, c.v, mesh.positions.len(), ("vertex", "vertices"))?;
                if let Some(vt) = c.vt {
                    check_index(
                        at,
                        vt,
                        mesh.texcoords.len(),
                        ("texture coordinate", "texture coordinates"),
                    )?;
                }
                if let Some(vn) = c.vn {
                    check_index(at, vn, mesh.normals.len(), ("normal", "normals"))?;
                }
            }
        }
        let end = Place::new(path, self.last_line.max(1));
        if text.trim().is_empty() {
            return Err(end.at(1).error("expected an OBJ mesh, found an empty file"));
        }
        if mesh.positions.is_empty() {
            return Err(end.error("expected a mesh, found no vertices ('v' lines)"));
        }
        if mesh.face_count() == 0 {
            return Err(end.error("expected a mesh, found no faces ('f' lines)"));
        }
        Ok(mesh)
    }
}

/// A line that starts with a word OBJ does not have.
fn unknown_statement(at: Place, keyword: &str) -> Error {
    // The commonest mistake: the two files given the other way round.
    let hint = if keyword == "HIERARCHY" {
        " (a BVH file: the mesh comes first, personviewer MESH.obj MOTION.bvh)"
    } else {
        ""
    };
    at.error(format!(
        "expected an OBJ statement (v, vn, vt, f, g, o, …), found '{}'{hint}",
        shorten(keyword)
    ))
}

/// Indices are stored as u32 (GPU index buffers are u32 as well).
fn check_count(at: Place, count: usize, what: &str) -> Result<()> {
    if count > u32::MAX as usize / 2 {
        Err(at.error(format!("too many {what} (at most {})", u32::MAX / 2)))
    } else {
        Ok(())
    }
}

/// "face refers to vertex 9, but the file has 8 vertices".
fn check_index(at: Place, index: u32, count: usize, (one, many): (&str, &str)) -> Result<()> {
    if (index as usize) < count {
        Ok(())
    } else {
        Err(at.error(format!(
            "face refers to {one} {}, but the file has {count} {}",
            index as u64 + 1,
            if count == 1 { one } else { many }
        )))
    }
}

/// A field as a message quotes it: at most 24 characters, no control codes.
fn shorten(text: &str) -> String {
    let mut out: String = text.chars().take(24).collect();
    if out.len() < text.len() {
        out.push('…');
    }
    out.chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect()
}

/// The N numbers a statement needs (`names` in the message when they are missing).
fn parse_numbers<'a, const N: usize>(
    at: Place,
    fields: &mut impl Iterator<Item = &'a str>,
    keyword: &str,
    names: &str,
) -> Result<[f64; N]> {
    let mut values = [0.0; N];
    for (k, value) in values.iter_mut().enumerate() {
        let Some(field) = fields.next() else {
            return Err(at.error(format!(
                "a '{keyword}' line needs {N} numbers ({names}), found {k}"
            )));
        };
        *value = at.number(field)?;
    }
    Ok(values)
}

/// The remaining numbers of a statement, at most 8.
fn rest_numbers<'a>(
    at: Place,
    fields: impl Iterator<Item = &'a str>,
    keyword: &str,
) -> Result<Vec<f64>> {
    let mut values = Vec::new();
    for field in fields {
        values.push(at.number(field)?);
        if values.len() > 8 {
            return Err(at.error(format!("too many numbers on a '{keyword}' line")));
        }
    }
    Ok(values)
}

/// One face corner: `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based or negative (relative to the
/// entries read so far).
fn parse_corner(at: Place, field: &str, mesh: &ObjMesh) -> Result<Corner> {
    let mut parts = field.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next();
    let vn = parts.next();
    if parts.next().is_some() {
        return Err(at.error(format!(
            "expected a face corner v, v/vt, v//vn or v/vt/vn, found '{}'",
            shorten(field)
        )));
    }
    let index = |text: &str, count: usize, what: &str| resolve_index(at, text, count, what, field);
    let v = index(v, mesh.positions.len(), "vertex")?;
    let vt = match vt {
        None | Some("") => None,
        Some(text) => Some(index(text, mesh.texcoords.len(), "texture coordinate")?),
    };
    let vn = match vn {
        None => None,
        Some(text) => Some(index(text, mesh.normals.len(), "normal")?),
    };
    Ok(Corner { v, vt, vn })
}

/// A 1-based or negative (relative) index of a corner into a list of `count_so_far` entries,
/// as a 0-based index.
fn resolve_index(
    at: Place,
    text: &str,
    count_so_far: usize,
    what: &str,
    field: &str,
) -> Result<u32> {
    let Ok(index) = text.parse::<i64>() else {
        let digits = text.strip_prefix('-').unwrap_or(text);
        if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(at.error(format!("{what} index {} is out of range", shorten(text))));
        }
        return Err(at.error(format!(
            "expected a {what} index (a whole number), found '{}'",
            shorten(field)
        )));
    };
    if index == 0 {
        return Err(at.error(format!(
            "{what} index 0 in '{}': OBJ indices start at 1",
            shorten(field)
        )));
    }
    if index < 0 {
        let back = index.unsigned_abs();
        if back as usize > count_so_far {
            return Err(at.error(format!(
                "relative {what} index {index} reaches before the first {what} ({count_so_far} read so far)"
            )));
        }
        return Ok((count_so_far - back as usize) as u32);
    }
    if index > u32::MAX as i64 / 2 {
        return Err(at.error(format!("{what} index {index} is out of range")));
    }
    Ok((index - 1) as u32)
}

/// Writes the mesh as OBJ text: every `v`, `vt`, `vn` in order, then the faces with their
/// statements between them, indices absolute and 1-based, numbers as SPEC §5 writes floats
/// ([`push_f64`]: shortest round-trip text, plain or exponent form).
pub fn write_obj_text(mesh: &ObjMesh) -> String {
    write_obj_text_with(mesh, &mesh.positions, &mesh.normals)
}

/// As [`write_obj_text`], with other positions and normals in place of the mesh's own (used
/// for the skinned mesh of `--pose-out`).
pub fn write_obj_text_with(mesh: &ObjMesh, positions: &[DVec3], normals: &[DVec3]) -> String {
    let mut out =
        String::with_capacity(64 * (positions.len() + normals.len()) + 24 * mesh.corners.len());
    out.push_str("# written by personviewer\n");
    let mut extras = mesh.position_extras.iter().peekable();
    for (i, p) in positions.iter().enumerate() {
        out.push('v');
        push_spaced_f64s(&mut out, [p.x, p.y, p.z].into_iter());
        if let Some((_, extra)) = extras.next_if(|(index, _)| *index as usize == i) {
            for &value in extra {
                out.push(' ');
                push_f64(&mut out, value);
            }
        }
        out.push('\n');
    }
    for uvw in &mesh.texcoords {
        out.push_str("vt");
        for &value in uvw {
            out.push(' ');
            push_f64(&mut out, value);
        }
        out.push('\n');
    }
    for n in normals {
        out.push_str("vn");
        push_spaced_f64s(&mut out, [n.x, n.y, n.z].into_iter());
        out.push('\n');
    }
    let mut statements = mesh.passthrough.iter().peekable();
    for f in 0..=mesh.face_count() {
        while let Some(statement) = statements.next_if(|s| s.faces_before <= f) {
            out.push_str(&statement.text);
            out.push('\n');
        }
        if f == mesh.face_count() {
            break;
        }
        out.push('f');
        // itoa, not `write!`: core::fmt was half of this function's work.
        let mut number = itoa::Buffer::new();
        for c in mesh.face(f) {
            out.push(' ');
            out.push_str(number.format(c.v + 1));
            match (c.vt, c.vn) {
                (None, None) => {}
                (Some(vt), None) => {
                    out.push('/');
                    out.push_str(number.format(vt + 1));
                }
                (None, Some(vn)) => {
                    out.push_str("//");
                    out.push_str(number.format(vn + 1));
                }
                (Some(vt), Some(vn)) => {
                    out.push('/');
                    out.push_str(number.format(vt + 1));
                    out.push('/');
                    out.push_str(number.format(vn + 1));
                }
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edges as the plain definition gives them: every polygon side, sorted, deduplicated.
    fn edges_by_sorting(mesh: &ObjMesh) -> Vec<[u32; 2]> {
        let mut edges: Vec<[u32; 2]> = mesh
            .faces()
            .flat_map(|face| {
                (0..face.len()).filter_map(move |k| {
                    let (a, b) = (face[k].v, face[(k + 1) % face.len()].v);
                    (a != b).then(|| [a.min(b), a.max(b)])
                })
            })
            .collect();
        edges.sort_unstable();
        edges.dedup();
        edges
    }

    #[test]
    fn edges_are_every_polygon_side_once_sorted() {
        // Quads, a pentagon, a triangle with a repeated corner (no edge from a vertex to
        // itself), sides shared in both directions, and a vertex in no face.
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 3 3\nv 5 5 5\n\
                    f 1 2 3 4\nf 2 5 6 3\nf 6 5 2 1 4\nf 3 3 6\nf 4 1 2\n";
        let mesh = parse_obj(Path::new("edges.obj"), text).expect("valid OBJ");
        let edges = mesh.edges();
        assert_eq!(
            edges,
            edges_by_sorting(&mesh),
            "edges differ from sorting all sides"
        );
        assert!(
            edges.contains(&[0, 3]) && edges.contains(&[2, 5]) && !edges.contains(&[2, 2]),
            "expected the sides 1-4 and 3-6 and no 3-3 loop, got {edges:?}"
        );
    }

    #[test]
    fn edges_of_person_small_are_every_side_once_sorted() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/data/person-small.obj"
        );
        let mesh = read_obj(Path::new(path)).expect("person-small.obj");
        let edges = mesh.edges();
        assert_eq!(
            edges,
            edges_by_sorting(&mesh),
            "edges of person-small differ from sorting all sides"
        );
    }
}
