//! Our own Wavefront OBJ reader and writer.
//!
//! spec §2 forbids any renumbering: vertex i of the program is the i-th `v` line of the file,
//! unreferenced vertices stay, and nothing is merged or split. (That is why `tobj` is only a
//! test-time cross-check: it renumbers positions by first use in a face.) Faces keep their index
//! structure (`a`, `a/b`, `a//c`, `a/b/c`) so that `meshout.obj` reads back bit for bit (§5).
//! Numbers are f64; errors name the file and line (§8).

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;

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
    // Four pieces a thread: the face lines cost more per byte than the vertex lines, and a
    // piece of each on its own core would leave one core waiting.
    let pieces = (4 * rayon::current_num_threads()).min(text.len() / PIECE_MIN_BYTES);
    if let Some(reader) = parse_in_pieces(path, text, pieces) {
        return reader.finish(path);
    }
    parse_line_by_line(path, text)
}

/// [`parse_obj`] in one piece, line after line.
fn parse_line_by_line(path: &Path, text: &str) -> Result<ObjMesh> {
    let mut reader = ObjReader::default();
    for (line_no, line) in lines(text) {
        reader.statement(Place::new(path, line_no), line)?;
    }
    reader.finish(path)
}

/// Below this many bytes a file is parsed in one piece (person-small is 466 KB).
const PIECE_MIN_BYTES: usize = 1 << 20;

/// The file parsed in `pieces` pieces (as many as there are threads, for a large file), each
/// on its own, split at line ends, and joined: what reading it line by line gives. None for
/// fewer than 2 pieces, or when a piece fails or needs what came before it (a relative
/// index, a negative one, counts from the file's start): then the caller reads it line by
/// line, which gives the error (the first in the file) or the mesh exactly as before.
fn parse_in_pieces(path: &Path, text: &str, pieces: usize) -> Option<ObjReader> {
    if pieces < 2 {
        return None;
    }
    // Piece k starts after the first line end at or after k/pieces of the way.
    let bytes = text.as_bytes();
    let mut starts = vec![0usize];
    for k in 1..pieces {
        let from = (k * text.len() / pieces).max(*starts.last().expect("the first piece"));
        let Some(at) = bytes[from..].iter().position(|&b| b == b'\n') else {
            break;
        };
        starts.push(from + at + 1);
    }
    // Each piece numbers its own lines from 1 and says how many line ends it holds; the
    // line numbers are moved past the pieces before it when they are joined.
    let readers: Vec<Option<(ObjReader, usize)>> = (0..starts.len())
        .into_par_iter()
        .map(|k| {
            let end = starts.get(k + 1).copied().unwrap_or(text.len());
            let mut reader = ObjReader {
                relative_indices: k == 0,
                ..Default::default()
            };
            let mut lines_read = 0;
            for (line_no, line) in lines(&text[starts[k]..end]) {
                reader.statement(Place::new(path, line_no), line).ok()?;
                lines_read = line_no;
            }
            // `lines` gives one line more than there are line ends.
            Some((reader, lines_read - 1))
        })
        .collect();
    let mut before = 0;
    let readers: Vec<ObjReader> = readers
        .into_iter()
        .collect::<Option<Vec<_>>>()?
        .into_iter()
        .map(|(mut reader, line_ends)| {
            reader.face_lines.iter_mut().for_each(|l| *l += before);
            if reader.last_line > 0 {
                reader.last_line += before;
            }
            before += line_ends;
            reader
        })
        .collect();
    let mut all = ObjReader::with_capacity_for(&readers);
    for piece in readers {
        all.append(piece);
    }
    // The counts each piece checked were its own.
    let mesh = &all.mesh;
    if [
        mesh.positions.len(),
        mesh.normals.len(),
        mesh.texcoords.len(),
        mesh.corners.len(),
    ]
    .iter()
    .any(|&count| count > MAX_COUNT)
    {
        return None;
    }
    Some(all)
}

/// The mesh read so far, and what the checks at the end of the file need.
struct ObjReader {
    mesh: ObjMesh,
    /// The line of each face: positive indices may refer to vertices defined later in the
    /// file, so they are checked once the counts are known, with messages at these lines.
    face_lines: Vec<usize>,
    /// The last line that is not blank: where a message about the whole file points.
    last_line: usize,
    /// Whether relative (negative) indices can be resolved: everything before this line has
    /// been read by this reader (false for the later pieces of [`parse_in_pieces`], where a
    /// negative index is an error that sends the file to be read line by line).
    relative_indices: bool,
}

impl Default for ObjReader {
    fn default() -> ObjReader {
        let mut mesh = ObjMesh::default();
        mesh.face_start.push(0);
        ObjReader {
            mesh,
            face_lines: Vec::new(),
            last_line: 0,
            relative_indices: true,
        }
    }
}

impl ObjReader {
    /// An empty reader with room for what all of `pieces` read (so that appending them
    /// copies each once).
    fn with_capacity_for(pieces: &[ObjReader]) -> ObjReader {
        let total = |count: &dyn Fn(&ObjReader) -> usize| pieces.iter().map(count).sum::<usize>();
        let mut reader = ObjReader::default();
        let mesh = &mut reader.mesh;
        mesh.positions.reserve(total(&|r| r.mesh.positions.len()));
        mesh.normals.reserve(total(&|r| r.mesh.normals.len()));
        mesh.texcoords.reserve(total(&|r| r.mesh.texcoords.len()));
        mesh.corners.reserve(total(&|r| r.mesh.corners.len()));
        mesh.face_start.reserve(total(&|r| r.mesh.face_count()));
        reader.face_lines.reserve(total(&|r| r.face_lines.len()));
        reader
    }

    /// The statements of `later`, a reader of the lines that follow this one's, appended:
    /// its vertex numbers, corner and face counts moved past this one's. (Face corners hold
    /// absolute indices, which need no change.)
    fn append(&mut self, later: ObjReader) {
        let (mesh, more) = (&mut self.mesh, later.mesh);
        let (vertices, corners, faces) = (
            mesh.positions.len() as u32,
            mesh.corners.len() as u32,
            mesh.face_count(),
        );
        mesh.positions.extend_from_slice(&more.positions);
        mesh.position_extras.extend(
            more.position_extras
                .into_iter()
                .map(|(v, extra)| (v + vertices, extra)),
        );
        mesh.texcoords.extend(more.texcoords);
        mesh.normals.extend_from_slice(&more.normals);
        mesh.corners.extend_from_slice(&more.corners);
        mesh.face_start
            .extend(more.face_start[1..].iter().map(|&s| s + corners));
        mesh.passthrough
            .extend(more.passthrough.into_iter().map(|mut p| {
                p.faces_before += faces;
                p
            }));
        self.face_lines.extend_from_slice(&later.face_lines);
        self.last_line = self.last_line.max(later.last_line);
    }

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
            let corner = parse_corner(at, field, &self.mesh, self.relative_indices)?;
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
    fn finish(self, path: &Path) -> Result<ObjMesh> {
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
        if self.last_line == 0 {
            // Not one statement: nothing but blank lines.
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

/// The most entries of each kind a mesh may have: indices are stored as u32 (GPU index
/// buffers are u32 as well), and relative ones are resolved with room to spare.
const MAX_COUNT: usize = u32::MAX as usize / 2;

fn check_count(at: Place, count: usize, what: &str) -> Result<()> {
    if count > MAX_COUNT {
        Err(at.error(format!("too many {what} (at most {MAX_COUNT})")))
    } else {
        Ok(())
    }
}

/// "face refers to vertex 9, but the file has 8 vertices".
#[inline]
fn check_index(at: Place, index: u32, count: usize, (one, many): (&str, &str)) -> Result<()> {
    if (index as usize) < count {
        Ok(())
    } else {
        Err(index_error(at, index, count, one, many))
    }
}

#[cold]
fn index_error(at: Place, index: u32, count: usize, one: &str, many: &str) -> Error {
    at.error(format!(
        "face refers to {one} {}, but the file has {count} {}",
        index as u64 + 1,
        if count == 1 { one } else { many }
    ))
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
/// `relative`: whether relative indices can be resolved here (see `ObjReader`); when not, one
/// is an error that sends the file to be read line by line.
fn parse_corner(at: Place, field: &str, mesh: &ObjMesh, relative: bool) -> Result<Corner> {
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
    let index = |text: &str, count: usize, what: &str| {
        resolve_index(at, text, relative.then_some(count), what, field)
    };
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
/// as a 0-based index (`count_so_far` None: not known here, and a relative index is an error).
fn resolve_index(
    at: Place,
    text: &str,
    count_so_far: Option<usize>,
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
        let Some(count_so_far) = count_so_far else {
            return Err(at.error("a relative index, to be read with the lines before it"));
        };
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
/// statements between them, indices absolute and 1-based, numbers as spec §5 writes floats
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

    /// An OBJ text of every kind of statement, spread over many lines: `v` with and
    /// without extras (w, colours), `vt`, `vn`, faces of every index form, CRLF line ends,
    /// comments, blank lines and kept statements (o, g, s, usemtl) between the faces.
    fn varied_obj(rows: usize) -> String {
        let mut text = String::from("# varied\r\nmtllib a.mtl\n");
        for i in 0..rows {
            let x = i as f64 * 0.37;
            match i % 5 {
                0 => text.push_str(&format!("v {x} {} {} 0.5\n", -x, x * 1e-6)),
                1 => text.push_str(&format!("v {x} {} {} 1 0.25 0\r\n", x + 1.0, x)),
                _ => text.push_str(&format!("v {x} {} {}\n", x * 2.0, -x)),
            }
            text.push_str(&format!(
                "vt {} {}\nvn 0 {} 1\n",
                x.fract(),
                1.0 - x.fract(),
                x
            ));
        }
        for i in 0..rows - 3 {
            if i % 97 == 0 {
                text.push_str(&format!("g part{i}\n\no o{i}\ns {}\nusemtl m\n", i % 2));
            }
            let (a, b, c, d) = (i + 1, i + 2, i + 3, i + 4);
            match i % 4 {
                0 => text.push_str(&format!("f {a} {b} {c}\n")),
                1 => text.push_str(&format!("f {a}/{a} {b}/{b} {c}/{c} {d}/{d}\r\n")),
                2 => text.push_str(&format!("f {a}//{a} {b}//{b} {c}//{c}  # tri\n")),
                _ => text.push_str(&format!("f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}\n")),
            }
        }
        text
    }

    fn parse_in(pieces: usize, text: &str) -> Result<ObjMesh> {
        let path = Path::new("pieces.obj");
        match parse_in_pieces(path, text, pieces) {
            Some(reader) => reader.finish(path),
            None => parse_line_by_line(path, text),
        }
    }

    #[test]
    fn a_file_read_in_pieces_is_the_file_read_line_by_line() {
        let text = varied_obj(20_000);
        let whole = parse_line_by_line(Path::new("pieces.obj"), &text).expect("the text reads");
        for pieces in [2, 3, 7] {
            assert!(
                parse_in_pieces(Path::new("pieces.obj"), &text, pieces).is_some(),
                "{pieces} pieces: expected the pieces path to be taken"
            );
            let mesh = parse_in(pieces, &text).expect("the text reads in pieces");
            assert!(
                mesh == whole,
                "{pieces} pieces: expected the mesh read line by line"
            );
        }
    }

    #[test]
    fn errors_and_relative_indices_in_a_later_piece_come_out_as_line_by_line() {
        let text = varied_obj(20_000);
        let half = text.len() * 3 / 4;
        let line_end = half + text[half..].find('\n').expect("a line end") + 1;
        let with = |insert: &str| format!("{}{insert}{}", &text[..line_end], &text[line_end..]);
        for insert in [
            "f -1 -2 -3\n",
            "f 1 2 99999999\n",
            "v 1 2 three\n",
            "vt 1 2 3 4\n",
            "x unknown\n",
            "f 1 2\n",
        ] {
            let changed = with(insert);
            let expected = parse_line_by_line(Path::new("pieces.obj"), &changed);
            // Only the index past the end waits for the whole file: the other pieces fail,
            // or take a relative index, and the file is read line by line.
            assert_eq!(
                parse_in_pieces(Path::new("pieces.obj"), &changed, 2).is_some(),
                insert == "f 1 2 99999999\n",
                "'{insert}': read in pieces or not"
            );
            let got = parse_in(2, &changed);
            match (&expected, &got) {
                (Ok(a), Ok(b)) => assert!(a == b, "'{insert}': expected the same mesh"),
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "'{insert}'"),
                _ => panic!("'{insert}': line by line {expected:?}, in pieces {got:?}"),
            }
        }
    }
}
