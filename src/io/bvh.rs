//! Our own BVH (Biovision hierarchy) reader and writer.
//!
//! Tolerant where real files vary (CRLF, tabs, trailing spaces, `Frame Time: .0083333`, any
//! channel order, position channels on any joint, several ROOTs, `End Site` with or without a
//! name) and strict where a mistake would change the motion (counts, numbers, braces): every
//! error names the file and line (spec §8). Nodes are kept in depth-first order of the text,
//! which is the numbering of spec §2.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::error::Result;
use crate::io::numfmt::push_f64;
use crate::io::text::{lines, printable, read_text_file, Place};
use crate::model::motion::{Bvh, Channel, Node, NodeKind};

/// A word of the file with the line it is on.
#[derive(Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    line: usize,
}

/// The words of the hierarchy, read one after another; errors name the file and the line of
/// the word they are about.
struct Tokens<'a> {
    path: &'a Path,
    tokens: Vec<Token<'a>>,
    next: usize,
    /// The file's last line: where "file ends early" points.
    last_line: usize,
}

impl<'a> Tokens<'a> {
    /// Line `line` of this file.
    fn at(&self, line: usize) -> Place<'a> {
        Place::new(self.path, line)
    }

    fn peek(&self) -> Option<Token<'a>> {
        self.tokens.get(self.next).copied()
    }

    fn next(&mut self, expected: &str) -> Result<Token<'a>> {
        match self.tokens.get(self.next) {
            Some(token) => {
                self.next += 1;
                Ok(*token)
            }
            None => Err(self
                .at(self.last_line)
                .error(format!("file ends early: expected {expected}"))),
        }
    }

    fn expect(&mut self, word: &str) -> Result<Token<'a>> {
        let token = self.next(&format!("'{word}'"))?;
        if token.text == word {
            Ok(token)
        } else {
            Err(self.at(token.line).error(format!(
                "expected '{word}', found '{}'",
                printable(token.text)
            )))
        }
    }

    /// The next word as a number; returns it with its line.
    fn number(&mut self, what: &str) -> Result<(f64, usize)> {
        let token = self.next(what)?;
        let at = self.at(token.line);
        let value = at.number(token.text).map_err(|_| {
            at.error(format!(
                "expected {what} (a finite number), found '{}'",
                printable(token.text)
            ))
        })?;
        Ok((value, token.line))
    }
}

/// The deepest nesting of joints we accept (README "Limits"); deeper means a broken file.
const MAX_DEPTH: usize = 1000;

/// The most words we accept before MOTION (README "Limits"): a skeleton of 1000 joints has
/// about 20 000. This bounds the word list a hostile file can make us build.
const MAX_HIERARCHY_WORDS: usize = 1_000_000;

/// Reads a BVH file.
pub fn read_bvh(path: &Path) -> Result<Bvh> {
    let text = read_text_file(path)?;
    parse_bvh(path, &text)
}

/// Parses BVH text; `path` is only used in messages.
pub fn parse_bvh(path: &Path, text: &str) -> Result<Bvh> {
    // The hierarchy is read as words; the motion is read line by line, since a row is a line.
    let (mut tokens, motion_line) = hierarchy_words(path, text)?;
    expect_hierarchy(&mut tokens)?;
    let hierarchy = read_hierarchy(&mut tokens)?;
    let last_line = tokens.last_line;
    let motion_line = motion_line.unwrap_or(last_line);
    // MOTION: "Frames: N", "Frame Time: t", then N rows of channel_count numbers each.
    let mut rest = lines(text)
        .skip_while(|&(n, _)| n <= motion_line)
        .filter(|(_, line)| !line.trim().is_empty());
    let file = Place::new(path, last_line);
    let (frame_count, frame_time, time_line) = motion_header(file, &mut rest)?;
    let motion = motion_rows(file, rest, frame_count, hierarchy.channel_count, time_line)?;
    Ok(Bvh {
        nodes: hierarchy.nodes,
        channel_count: hierarchy.channel_count,
        frame_time,
        motion,
        frame_count,
    })
}

/// The words of the file up to and including `MOTION`, and the line of `MOTION` (None when
/// the file has none).
fn hierarchy_words<'a>(path: &'a Path, text: &'a str) -> Result<(Tokens<'a>, Option<usize>)> {
    let mut tokens = Vec::new();
    let mut motion_line = None;
    let mut last_line = 1;
    // Lines are walked twice rather than collected: a file of a billion empty lines must not
    // make us allocate for a billion (line, &str) pairs (README "Limits").
    for (line_no, line) in lines(text) {
        last_line = line_no;
        let at = Place::new(path, line_no);
        let mut words = line.split_ascii_whitespace().peekable();
        if words.peek() == Some(&"MOTION") {
            tokens.push(Token {
                text: "MOTION",
                line: line_no,
            });
            motion_line = Some(line_no);
            if let Some(extra) = words.nth(1) {
                return Err(at.error(format!(
                    "expected nothing after 'MOTION', found '{}'",
                    printable(extra)
                )));
            }
            break;
        }
        for word in words {
            if tokens.len() == MAX_HIERARCHY_WORDS {
                return Err(at.error(format!(
                    "expected 'MOTION' within the first {MAX_HIERARCHY_WORDS} words of the hierarchy, found more words"
                )));
            }
            tokens.push(Token {
                text: word,
                line: line_no,
            });
        }
    }
    let tokens = Tokens {
        path,
        tokens,
        next: 0,
        last_line,
    };
    Ok((tokens, motion_line))
}

/// The first word, `HIERARCHY`.
fn expect_hierarchy(tokens: &mut Tokens) -> Result<()> {
    match tokens.peek() {
        None => Err(tokens
            .at(1)
            .error("expected 'HIERARCHY', found an empty file")),
        Some(first) if first.text != "HIERARCHY" => {
            // The commonest mistake: the two files given the other way round.
            let looks_like_obj = first.text.starts_with('#')
                || ["v", "vn", "vt", "f", "o", "g", "s", "mtllib", "usemtl"].contains(&first.text);
            let hint = if looks_like_obj {
                " (this looks like an OBJ mesh: the motion comes second, personviewer MESH.obj MOTION.bvh)"
            } else {
                ""
            };
            Err(tokens.at(first.line).error(format!(
                "expected 'HIERARCHY' (a BVH file), found '{}'{hint}",
                printable(first.text)
            )))
        }
        Some(_) => {
            tokens.next += 1;
            Ok(())
        }
    }
}

/// The nodes read so far, in depth-first order of the text (spec §2), and how many channels
/// they have together (the length of a motion row).
#[derive(Default)]
struct Hierarchy {
    nodes: Vec<Node>,
    channel_count: usize,
}

/// The ROOTs and everything under them, up to `MOTION`.
fn read_hierarchy(tokens: &mut Tokens) -> Result<Hierarchy> {
    let mut hierarchy = Hierarchy::default();
    loop {
        let token = tokens.next("'ROOT' or 'MOTION'")?;
        let at = tokens.at(token.line);
        match token.text {
            "ROOT" => hierarchy.node(tokens, NodeKind::Root, token.line, None, 0)?,
            "MOTION" => break,
            "}" => {
                return Err(at.error(
                    "expected 'ROOT' or 'MOTION', found '}' with no node open (unbalanced braces)",
                ))
            }
            other => {
                return Err(at.error(format!(
                    "expected 'ROOT' or 'MOTION', found '{}'",
                    printable(other)
                )))
            }
        }
    }
    if hierarchy.nodes.is_empty() {
        // At the line of the MOTION just read.
        let motion = tokens.tokens[tokens.next - 1];
        return Err(tokens
            .at(motion.line)
            .error("expected a ROOT before MOTION, found none"));
    }
    Ok(hierarchy)
}

/// Which of a node's once-only statements its body has had so far.
#[derive(Default)]
struct Seen {
    offset: bool,
    channels: bool,
}

impl Hierarchy {
    /// A ROOT, JOINT or End Site after its keyword (on `line`): name, `{`, OFFSET, CHANNELS,
    /// children, `}`.
    fn node(
        &mut self,
        tokens: &mut Tokens,
        kind: NodeKind,
        line: usize,
        parent: Option<usize>,
        depth: usize,
    ) -> Result<()> {
        let at = tokens.at(line);
        if depth > MAX_DEPTH {
            return Err(at.error(format!("joints nested more than {MAX_DEPTH} deep")));
        }
        let name = node_name(tokens, kind, line)?;
        tokens.expect("{")?;
        let index = self.nodes.len();
        self.nodes.push(Node {
            kind,
            name,
            parent,
            offset: DVec3::ZERO,
            channels: Vec::new(),
            first_channel: self.channel_count,
            line,
        });
        let mut seen = Seen::default();
        while self.body_item(tokens, index, depth, &mut seen)? {}
        if !seen.offset {
            let node = &self.nodes[index];
            let what = match node.kind {
                NodeKind::Root => format!("ROOT '{}'", printable(&node.name)),
                NodeKind::Joint => format!("JOINT '{}'", printable(&node.name)),
                NodeKind::EndSite => "End Site".to_string(),
            };
            return Err(at.error(format!(
                "expected an OFFSET in {what}, found none before its '}}'"
            )));
        }
        Ok(())
    }

    /// One statement of the body of node `index` (at `depth`): OFFSET, CHANNELS, a child
    /// node, or the closing `}`, for which it returns false.
    fn body_item(
        &mut self,
        tokens: &mut Tokens,
        index: usize,
        depth: usize,
        seen: &mut Seen,
    ) -> Result<bool> {
        let kind = self.nodes[index].kind;
        let token = tokens.next("'}'")?;
        let here = tokens.at(token.line);
        match token.text {
            "OFFSET" => {
                if seen.offset {
                    return Err(here.error("expected one OFFSET per node, found a second"));
                }
                seen.offset = true;
                self.nodes[index].offset = offset(tokens)?;
            }
            "CHANNELS" => {
                if seen.channels {
                    return Err(here.error("expected one CHANNELS per node, found a second"));
                }
                seen.channels = true;
                let channels = channels(tokens)?;
                self.channel_count += channels.len();
                self.nodes[index].channels = channels;
            }
            "JOINT" if kind != NodeKind::EndSite => {
                self.node(tokens, NodeKind::Joint, token.line, Some(index), depth + 1)?;
            }
            "End" if kind != NodeKind::EndSite => {
                let site = tokens.next("'Site'")?;
                if site.text != "Site" {
                    return Err(tokens.at(site.line).error(format!(
                        "expected 'End Site', found 'End {}'",
                        printable(site.text)
                    )));
                }
                self.node(
                    tokens,
                    NodeKind::EndSite,
                    token.line,
                    Some(index),
                    depth + 1,
                )?;
            }
            "}" => return Ok(false),
            "MOTION" => {
                return Err(here.error(
                    "expected '}' to close the hierarchy, found 'MOTION' (unbalanced braces)",
                ))
            }
            other => {
                let expected = if kind == NodeKind::EndSite {
                    "OFFSET or '}'"
                } else {
                    "OFFSET, CHANNELS, JOINT, End Site or '}'"
                };
                return Err(
                    here.error(format!("expected {expected}, found '{}'", printable(other)))
                );
            }
        }
        Ok(true)
    }
}

/// The name of a node: the words after its keyword on its line, up to a '{' (an End Site's
/// may be empty).
fn node_name(tokens: &mut Tokens, kind: NodeKind, line: usize) -> Result<String> {
    let mut name_words = Vec::new();
    while let Some(token) = tokens.peek() {
        if token.line != line || token.text == "{" {
            break;
        }
        name_words.push(token.text);
        tokens.next += 1;
    }
    let name = name_words.join(" ");
    if name.is_empty() && kind != NodeKind::EndSite {
        let keyword = if kind == NodeKind::Root {
            "ROOT"
        } else {
            "JOINT"
        };
        return Err(tokens
            .at(line)
            .error(format!("expected a name after '{keyword}', found none")));
    }
    Ok(name)
}

/// The three numbers after `OFFSET`.
fn offset(tokens: &mut Tokens) -> Result<DVec3> {
    let mut xyz = [0.0; 3];
    for (value, what) in xyz.iter_mut().zip(["OFFSET x", "OFFSET y", "OFFSET z"]) {
        let (number, line) = tokens.number(what)?;
        *value = tokens.at(line).coordinate("an OFFSET", number)?;
    }
    Ok(DVec3::from_array(xyz))
}

/// The count and names after `CHANNELS`: 0 to 6 channels, each at most once, all on the line
/// of the count.
fn channels(tokens: &mut Tokens) -> Result<Vec<Channel>> {
    let count_token = tokens.next("a channel count")?;
    let count_at = tokens.at(count_token.line);
    let count: usize = match count_token.text.parse::<usize>() {
        Ok(n) if n <= 6 => n,
        _ => {
            return Err(count_at.error(format!(
                "expected a channel count from 0 to 6, found '{}'",
                printable(count_token.text)
            )))
        }
    };
    let mut channels = Vec::with_capacity(count);
    for _ in 0..count {
        let Some(token) = tokens.peek() else {
            return Err(tokens
                .at(tokens.last_line)
                .error(format!("file ends early: expected {count} channel names")));
        };
        let Some(channel) = Channel::from_name(token.text) else {
            // On the CHANNELS line an unknown word is a misspelt channel; on a later line the
            // names ran out before the count.
            return Err(if token.line == count_token.line {
                tokens.at(token.line).error(format!(
                    "expected a channel name (Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation), found '{}'",
                    printable(token.text)
                ))
            } else {
                count_at.error(format!(
                    "CHANNELS {count} needs {count} channel names, found {} (then '{}' on line {})",
                    channels.len(),
                    printable(token.text),
                    token.line
                ))
            });
        };
        if channels.contains(&channel) {
            return Err(tokens.at(token.line).error(format!(
                "expected each channel at most once, found {} twice",
                channel.name()
            )));
        }
        channels.push(channel);
        tokens.next += 1;
    }
    if let Some(token) = tokens.peek() {
        if token.line == count_token.line && Channel::from_name(token.text).is_some() {
            let more = tokens.tokens[tokens.next..]
                .iter()
                .take_while(|t| t.line == count_token.line)
                .count();
            return Err(tokens.at(token.line).error(format!(
                "CHANNELS {count} needs {count} channel names, found {}",
                count + more
            )));
        }
    }
    Ok(channels)
}

/// `Frames: N` and `Frame Time: t` from the first lines of `rest`: the frame count, the frame
/// time, and the line of the frame time. `file` is the file at its last line.
fn motion_header<'a>(
    file: Place,
    rest: &mut impl Iterator<Item = (usize, &'a str)>,
) -> Result<(usize, f64, usize)> {
    let (frames_line_no, frames_line) = rest
        .next()
        .ok_or_else(|| file.error("file ends early: expected 'Frames: N'"))?;
    let frames_at = file.at(frames_line_no);
    let frame_count = header_value(frames_at, frames_line, "Frames:")?;
    let frame_count: usize = match frame_count.parse::<u64>() {
        Ok(n) if n <= usize::MAX as u64 => n as usize,
        _ => {
            return Err(frames_at.error(format!(
                "expected a frame count (a whole number ≥ 0), found '{}'",
                printable(frame_count)
            )))
        }
    };
    let (time_line_no, time_line) = rest
        .next()
        .ok_or_else(|| frames_at.error("file ends early: expected 'Frame Time: t'"))?;
    let time_at = file.at(time_line_no);
    let time = header_value(time_at, time_line, "Frame Time:")?;
    let frame_time = time_at.number(time).map_err(|_| {
        time_at.error(format!(
            "expected a frame time (a finite number of seconds > 0), found '{}'",
            printable(time)
        ))
    })?;
    if frame_time <= 0.0 {
        return Err(time_at.error(format!("expected a frame time > 0, found {frame_time}")));
    }
    Ok((frame_count, frame_time, time_line_no))
}

/// The motion rows after the header: exactly `frame_count` lines of `channel_count` numbers,
/// frame after frame. `file` is the file at its last line; `time_line` the header's last.
fn motion_rows<'a>(
    file: Place,
    rest: impl Iterator<Item = (usize, &'a str)>,
    frame_count: usize,
    channel_count: usize,
    time_line: usize,
) -> Result<Vec<f64>> {
    // No reservation from the header: a file claiming 4 000 000 000 frames must not allocate
    // for them before its rows are found missing; the vector grows with the rows really there.
    let mut motion = Vec::new();
    let mut rows = 0usize;
    let mut row_values = Vec::with_capacity(channel_count);
    let mut last_row_line = time_line;
    for (line_no, line) in rest {
        let at = file.at(line_no);
        if rows == frame_count {
            return Err(at.error(format!(
                "the header says {}, but more motion rows follow",
                frames_text(frame_count)
            )));
        }
        row_values.clear();
        for field in line.split_ascii_whitespace() {
            let value = at.number(field).map_err(|_| {
                at.error(format!(
                    "expected a motion value (a finite number), found '{}'",
                    printable(field)
                ))
            })?;
            row_values.push(value);
        }
        if row_values.len() != channel_count {
            return Err(at.error(format!(
                "a motion row needs {channel_count} values (one per channel), found {}",
                row_values.len()
            )));
        }
        motion.extend_from_slice(&row_values);
        rows += 1;
        last_row_line = line_no;
    }
    if rows < frame_count {
        return Err(file
            .at(last_row_line.max(file.line.saturating_sub(1)).max(1))
            .error(format!(
                "the header says {}, but the file ends after {rows}",
                frames_text(frame_count)
            )));
    }
    Ok(motion)
}

/// "1 frame", "3 frames".
fn frames_text(count: usize) -> String {
    if count == 1 {
        "1 frame".to_string()
    } else {
        format!("{count} frames")
    }
}

/// `Frames: 427` → "427"; the label's words may be separated by any blanks.
fn header_value<'a>(at: Place, line: &'a str, label: &str) -> Result<&'a str> {
    let words: Vec<&str> = line.split_ascii_whitespace().collect();
    let label_words: Vec<&str> = label.split(' ').collect();
    let found_label = words.len() > label_words.len()
        && words[..label_words.len()]
            .iter()
            .zip(&label_words)
            .all(|(a, b)| a.eq_ignore_ascii_case(b));
    if !found_label || words.len() != label_words.len() + 1 {
        return Err(at.error(format!(
            "expected '{label} …' with one value, found '{}'",
            printable(line.trim())
        )));
    }
    Ok(words[label_words.len()])
}

/// Writes the skeleton and whole motion as BVH text (tabs, LF), every number as spec §5 writes
/// floats ([`push_f64`]: shortest round-trip text, plain or exponent form), so that reading it
/// back gives the same values bit for bit.
pub fn write_bvh_text(bvh: &Bvh) -> String {
    let mut out = String::with_capacity(64 * bvh.nodes.len() + 12 * bvh.motion.len());
    out.push_str("HIERARCHY\n");
    let children = bvh.children();
    for (i, node) in bvh.nodes.iter().enumerate() {
        if node.parent.is_none() {
            write_node(&mut out, bvh, &children, i, 0);
        }
    }
    out.push_str("MOTION\n");
    let _ = writeln!(out, "Frames: {}", bvh.frame_count);
    out.push_str("Frame Time: ");
    push_f64(&mut out, bvh.frame_time);
    out.push('\n');
    for f in 0..bvh.frame_count {
        let row = bvh.frame(f);
        for (k, &value) in row.iter().enumerate() {
            if k > 0 {
                out.push(' ');
            }
            push_f64(&mut out, value);
        }
        out.push('\n');
    }
    out
}

fn write_node(out: &mut String, bvh: &Bvh, children: &[Vec<usize>], i: usize, depth: usize) {
    let node = &bvh.nodes[i];
    let indent = "\t".repeat(depth);
    match node.kind {
        NodeKind::Root => {
            let _ = writeln!(out, "{indent}ROOT {}", node.name);
        }
        NodeKind::Joint => {
            let _ = writeln!(out, "{indent}JOINT {}", node.name);
        }
        NodeKind::EndSite if node.name.is_empty() => {
            let _ = writeln!(out, "{indent}End Site");
        }
        NodeKind::EndSite => {
            let _ = writeln!(out, "{indent}End Site {}", node.name);
        }
    }
    let _ = writeln!(out, "{indent}{{");
    let _ = write!(out, "{indent}\tOFFSET");
    for value in [node.offset.x, node.offset.y, node.offset.z] {
        out.push(' ');
        push_f64(out, value);
    }
    out.push('\n');
    if !node.channels.is_empty() {
        let _ = write!(out, "{indent}\tCHANNELS {}", node.channels.len());
        for c in &node.channels {
            let _ = write!(out, " {}", c.name());
        }
        out.push('\n');
    }
    for &child in &children[i] {
        write_node(out, bvh, children, child, depth + 1);
    }
    let _ = writeln!(out, "{indent}}}");
}
