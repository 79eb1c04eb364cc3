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
use crate::numfmt::push_f64;
use crate::text::{check_coordinate, lines, parse_finite, read_text_file};

/// One corner of a face: 0-based indices into the mesh's `v`, `vt` and `vn` lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Corner {
    pub v: u32,
    pub vt: Option<u32>,
    pub vn: Option<u32>,
}

/// A statement we keep but do not interpret (`o`, `g`, `s`, `usemtl`, `mtllib`, `l`, …), with
/// the number of faces that came before it, so the writer puts it back in place.
#[derive(Clone, Debug, PartialEq)]
pub struct Passthrough {
    pub faces_before: usize,
    pub text: String,
}

/// A mesh as read from an OBJ file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjMesh {
    /// `v` lines, in file order (vertex i is `positions[i - 1]`).
    pub positions: Vec<DVec3>,
    /// Extra numbers after x y z on a `v` line (w, or r g b colours): (vertex index, numbers).
    pub position_extras: Vec<(u32, Vec<f64>)>,
    /// `vt` lines: up to three numbers each.
    pub texcoords: Vec<Vec<f64>>,
    /// `vn` lines, in file order.
    pub normals: Vec<DVec3>,
    /// All face corners, face after face; face f is `corners[face_start[f]..face_start[f + 1]]`.
    pub corners: Vec<Corner>,
    /// Start of each face in `corners`, plus one final entry equal to `corners.len()`.
    pub face_start: Vec<u32>,
    /// Group, object, smoothing and material statements, kept for the writer.
    pub passthrough: Vec<Passthrough>,
}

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

impl ObjMesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn face_count(&self) -> usize {
        self.face_start.len().saturating_sub(1)
    }

    /// The corners of face `f` (0-based).
    pub fn face(&self, f: usize) -> &[Corner] {
        &self.corners[self.face_start[f] as usize..self.face_start[f + 1] as usize]
    }

    pub fn faces(&self) -> impl Iterator<Item = &[Corner]> + '_ {
        (0..self.face_count()).map(move |f| self.face(f))
    }

    /// Triangles (0-based vertex indices) of every face, polygons fan-triangulated from their
    /// first corner (SPEC §4).
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let mut triangles =
            Vec::with_capacity(self.corners.len().saturating_sub(2 * self.face_count()));
        triangles.extend(self.fan_triangles());
        triangles
    }

    /// [`ObjMesh::triangles`] one at a time, for a pass that needs no list of them.
    pub fn fan_triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.faces().flat_map(|face| {
            (1..face.len() - 1).map(move |k| [face[0].v, face[k].v, face[k + 1].v])
        })
    }

    /// Every mesh edge once (0-based vertex pairs, smaller index first, sorted): the sides of
    /// each face polygon. This is the adjacency A of SPEC §4 and the wire frame of §6.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        // Bucketed by the smaller end (a counting sort), then each short bucket sorted and
        // deduplicated: the same sorted list as sorting all (a, b) pairs, without the general
        // sort that was a tenth of the rig of a 100 000-vertex mesh.
        let sides = || {
            self.faces().flat_map(|face| {
                (0..face.len()).filter_map(move |k| {
                    let (a, b) = (face[k].v, face[(k + 1) % face.len()].v);
                    (a != b).then(|| [a.min(b), a.max(b)])
                })
            })
        };
        let n = self.positions.len();
        let mut bucket_start = vec![0u32; n + 1];
        for [a, _] in sides() {
            bucket_start[a as usize + 1] += 1;
        }
        for a in 0..n {
            bucket_start[a + 1] += bucket_start[a];
        }
        let mut fill = bucket_start[..n].to_vec();
        let mut larger = vec![0u32; bucket_start[n] as usize];
        for [a, b] in sides() {
            larger[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
        }
        drop(fill);
        let mut edges = Vec::with_capacity(larger.len() / 2 + 1);
        for a in 0..n {
            let bucket = &mut larger[bucket_start[a] as usize..bucket_start[a + 1] as usize];
            bucket.sort_unstable();
            let mut previous = None;
            for &b in bucket.iter() {
                if previous != Some(b) {
                    edges.push([a as u32, b]);
                    previous = Some(b);
                }
            }
        }
        edges
    }

    /// One normal per vertex, for shading and skinning: the `vn` of the first face corner that
    /// uses the vertex with a normal; otherwise the area-weighted normal of its triangles; for a
    /// vertex in no face, +Y. The result is unit length.
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let n = self.positions.len();
        let mut normals = vec![DVec3::ZERO; n];
        let mut from_file = vec![false; n];
        for c in &self.corners {
            if let Some(vn) = c.vn {
                let v = c.v as usize;
                if !from_file[v] {
                    from_file[v] = true;
                    normals[v] = self.normals[vn as usize];
                }
            }
        }
        // Usually every vertex has its `vn` and the area pass has nothing to add.
        let area_normals_needed = from_file.iter().any(|&f| !f);
        for [a, b, c] in self.fan_triangles().filter(|_| area_normals_needed) {
            let (pa, pb, pc) = (
                self.positions[a as usize],
                self.positions[b as usize],
                self.positions[c as usize],
            );
            // Twice the triangle's area along its normal: larger triangles weigh more.
            let area_normal = (pb - pa).cross(pc - pa);
            for v in [a, b, c] {
                if !from_file[v as usize] {
                    normals[v as usize] += area_normal;
                }
            }
        }
        for normal in &mut normals {
            let length = normal.length();
            *normal = if length > 0.0 && length.is_finite() {
                *normal / length
            } else {
                DVec3::Y
            };
        }
        normals
    }
}

/// Reads an OBJ file.
pub fn read_obj(path: &Path) -> Result<ObjMesh> {
    let text = read_text_file(path)?;
    parse_obj(path, &text)
}

/// Parses OBJ text; `path` is only used in error messages.
pub fn parse_obj(path: &Path, text: &str) -> Result<ObjMesh> {
    let mut mesh = ObjMesh::default();
    mesh.face_start.push(0);
    // Positive indices may refer to vertices defined later in the file; they are checked once
    // the counts are known. (face number, line) of each face, for those messages.
    let mut face_lines: Vec<usize> = Vec::new();
    // The last line that is not blank: where a message about the whole file points.
    let mut last_line = 0;
    for (line_no, line) in lines(text) {
        if !line.trim().is_empty() {
            last_line = line_no;
        }
        let content = match line.find('#') {
            Some(cut) => &line[..cut],
            None => line,
        };
        let mut fields = content.split_ascii_whitespace();
        let Some(keyword) = fields.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let xyz = parse_numbers::<3>(path, line_no, &mut fields, "v", "x y z")?;
                for value in xyz {
                    check_coordinate(path, line_no, "a vertex coordinate", value)?;
                }
                let extra = rest_numbers(path, line_no, fields, "v")?;
                if extra.len() > 4 {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!(
                            "a 'v' line has 3, 4 or 6 numbers, found {}",
                            3 + extra.len()
                        ),
                    ));
                }
                if !extra.is_empty() {
                    mesh.position_extras
                        .push((mesh.positions.len() as u32, extra));
                }
                mesh.positions.push(DVec3::from_array(xyz));
                check_count(path, line_no, mesh.positions.len(), "vertices")?;
            }
            "vn" => {
                let xyz = parse_numbers::<3>(path, line_no, &mut fields, "vn", "x y z")?;
                let extra = fields.count();
                if extra > 0 {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!(
                            "a 'vn' line needs exactly 3 numbers (x y z), found {}",
                            3 + extra
                        ),
                    ));
                }
                mesh.normals.push(DVec3::from_array(xyz));
                check_count(path, line_no, mesh.normals.len(), "normals")?;
            }
            "vt" => {
                let uvw = rest_numbers(path, line_no, fields, "vt")?;
                if uvw.is_empty() || uvw.len() > 3 {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!("a 'vt' line has 1 to 3 numbers, found {}", uvw.len()),
                    ));
                }
                mesh.texcoords.push(uvw);
                check_count(path, line_no, mesh.texcoords.len(), "texture coordinates")?;
            }
            "f" => {
                let start = mesh.corners.len();
                for field in fields {
                    let corner = parse_corner(path, line_no, field, &mesh)?;
                    mesh.corners.push(corner);
                }
                let count = mesh.corners.len() - start;
                if count < 3 {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!("a face needs at least 3 corners, found {count}"),
                    ));
                }
                check_count(path, line_no, mesh.corners.len(), "face corners")?;
                mesh.face_start.push(mesh.corners.len() as u32);
                face_lines.push(line_no);
            }
            _ if PASSTHROUGH_KEYWORDS.contains(&keyword) => {
                mesh.passthrough.push(Passthrough {
                    faces_before: mesh.face_count(),
                    text: content
                        .split_ascii_whitespace()
                        .collect::<Vec<_>>()
                        .join(" "),
                });
            }
            _ => {
                // The commonest mistake: the two files given the other way round.
                let hint = if keyword == "HIERARCHY" {
                    " (a BVH file: the mesh comes first, personviewer MESH.obj MOTION.bvh)"
                } else {
                    ""
                };
                return Err(Error::parse(
                    path,
                    line_no,
                    format!(
                        "expected an OBJ statement (v, vn, vt, f, g, o, …), found '{}'{hint}",
                        shorten(keyword)
                    ),
                ));
            }
        }
    }

    // Forward references: now that every list is complete, every index must name an entry.
    for (f, &line_no) in face_lines.iter().enumerate() {
        for c in mesh.face(f) {
            check_index(
                path,
                line_no,
                c.v,
                mesh.positions.len(),
                ("vertex", "vertices"),
            )?;
            if let Some(vt) = c.vt {
                check_index(
                    path,
                    line_no,
                    vt,
                    mesh.texcoords.len(),
                    ("texture coordinate", "texture coordinates"),
                )?;
            }
            if let Some(vn) = c.vn {
                check_index(path, line_no, vn, mesh.normals.len(), ("normal", "normals"))?;
            }
        }
    }
    if text.trim().is_empty() {
        return Err(Error::parse(
            path,
            1,
            "expected an OBJ mesh, found an empty file",
        ));
    }
    if mesh.positions.is_empty() {
        return Err(Error::parse(
            path,
            last_line.max(1),
            "expected a mesh, found no vertices ('v' lines)",
        ));
    }
    if mesh.face_count() == 0 {
        return Err(Error::parse(
            path,
            last_line.max(1),
            "expected a mesh, found no faces ('f' lines)",
        ));
    }
    Ok(mesh)
}

/// Indices are stored as u32 (GPU index buffers are u32 as well).
fn check_count(path: &Path, line: usize, count: usize, what: &str) -> Result<()> {
    if count > u32::MAX as usize / 2 {
        Err(Error::parse(
            path,
            line,
            format!("too many {what} (at most {})", u32::MAX / 2),
        ))
    } else {
        Ok(())
    }
}

fn check_index(
    path: &Path,
    line: usize,
    index: u32,
    count: usize,
    (one, many): (&str, &str),
) -> Result<()> {
    if (index as usize) < count {
        Ok(())
    } else {
        Err(Error::parse(
            path,
            line,
            format!(
                "face refers to {one} {}, but the file has {count} {}",
                index as u64 + 1,
                if count == 1 { one } else { many }
            ),
        ))
    }
}

/// "1 vertex", "8 vertices", "3 normals".
fn shorten(text: &str) -> String {
    let mut out: String = text.chars().take(24).collect();
    if out.len() < text.len() {
        out.push('…');
    }
    out.chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect()
}

fn parse_numbers<'a, const N: usize>(
    path: &Path,
    line: usize,
    fields: &mut impl Iterator<Item = &'a str>,
    keyword: &str,
    names: &str,
) -> Result<[f64; N]> {
    let mut values = [0.0; N];
    for (k, value) in values.iter_mut().enumerate() {
        let Some(field) = fields.next() else {
            return Err(Error::parse(
                path,
                line,
                format!("a '{keyword}' line needs {N} numbers ({names}), found {k}"),
            ));
        };
        *value = parse_finite(path, line, field)?;
    }
    Ok(values)
}

fn rest_numbers<'a>(
    path: &Path,
    line: usize,
    fields: impl Iterator<Item = &'a str>,
    keyword: &str,
) -> Result<Vec<f64>> {
    let mut values = Vec::new();
    for field in fields {
        values.push(parse_finite(path, line, field)?);
        if values.len() > 8 {
            return Err(Error::parse(
                path,
                line,
                format!("too many numbers on a '{keyword}' line"),
            ));
        }
    }
    Ok(values)
}

/// One face corner: `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based or negative (relative to the
/// entries read so far).
fn parse_corner(path: &Path, line: usize, field: &str, mesh: &ObjMesh) -> Result<Corner> {
    let mut parts = field.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next();
    let vn = parts.next();
    if parts.next().is_some() {
        return Err(Error::parse(
            path,
            line,
            format!(
                "expected a face corner v, v/vt, v//vn or v/vt/vn, found '{}'",
                shorten(field)
            ),
        ));
    }
    let v = resolve_index(path, line, v, mesh.positions.len(), "vertex", field)?;
    let vt = match vt {
        None | Some("") => None,
        Some(text) => Some(resolve_index(
            path,
            line,
            text,
            mesh.texcoords.len(),
            "texture coordinate",
            field,
        )?),
    };
    let vn = match vn {
        None => None,
        Some(text) => Some(resolve_index(
            path,
            line,
            text,
            mesh.normals.len(),
            "normal",
            field,
        )?),
    };
    Ok(Corner { v, vt, vn })
}

fn resolve_index(
    path: &Path,
    line: usize,
    text: &str,
    count_so_far: usize,
    what: &str,
    field: &str,
) -> Result<u32> {
    let Ok(index) = text.parse::<i64>() else {
        let digits = text.strip_prefix('-').unwrap_or(text);
        if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(Error::parse(
                path,
                line,
                format!("{what} index {} is out of range", shorten(text)),
            ));
        }
        return Err(Error::parse(
            path,
            line,
            format!(
                "expected a {what} index (a whole number), found '{}'",
                shorten(field)
            ),
        ));
    };
    if index == 0 {
        return Err(Error::parse(
            path,
            line,
            format!(
                "{what} index 0 in '{}': OBJ indices start at 1",
                shorten(field)
            ),
        ));
    }
    if index < 0 {
        let back = index.unsigned_abs();
        if back as usize > count_so_far {
            return Err(Error::parse(
                path,
                line,
                format!(
                    "relative {what} index {index} reaches before the first {what} ({count_so_far} read so far)"
                ),
            ));
        }
        return Ok((count_so_far - back as usize) as u32);
    }
    if index > u32::MAX as i64 / 2 {
        return Err(Error::parse(
            path,
            line,
            format!("{what} index {index} is out of range"),
        ));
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
        for value in [p.x, p.y, p.z] {
            out.push(' ');
            push_f64(&mut out, value);
        }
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
        for value in [n.x, n.y, n.z] {
            out.push(' ');
            push_f64(&mut out, value);
        }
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
