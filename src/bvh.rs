//! Our own BVH (Biovision hierarchy) reader and writer.
//!
//! Tolerant where real files vary (CRLF, tabs, trailing spaces, `Frame Time: .0083333`, any
//! channel order, position channels on any joint, several ROOTs, `End Site` with or without a
//! name) and strict where a mistake would change the motion (counts, numbers, braces): every
//! error names the file and line (SPEC §8). Nodes are kept in depth-first order of the text,
//! which is the numbering of SPEC §2.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::numfmt::push_f64;
use crate::text::{check_coordinate, lines, parse_finite, printable, read_text_file};

/// A channel of a node: a translation or a rotation (degrees) about one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    fn from_name(name: &str) -> Option<Channel> {
        const ALL: [Channel; 6] = [
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            Channel::Xrotation,
            Channel::Yrotation,
            Channel::Zrotation,
        ];
        ALL.into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name))
    }

    /// The axis (0 = x, 1 = y, 2 = z).
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    Root,
    Joint,
    EndSite,
}

/// A ROOT, JOINT or End Site.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub kind: NodeKind,
    /// The joint's name; for an End Site the name written after `End Site`, often empty.
    pub name: String,
    /// Index of the parent node; `None` for a ROOT.
    pub parent: Option<usize>,
    pub offset: DVec3,
    pub channels: Vec<Channel>,
    /// Index of this node's first channel in a motion row.
    pub first_channel: usize,
    /// The line of the file the node starts on (for messages about it).
    pub line: usize,
}

/// A skeleton and its motion as read from a BVH file.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Every node in depth-first order of the text (SPEC §2).
    pub nodes: Vec<Node>,
    /// Number of values in one motion row (sum of all nodes' channels).
    pub channel_count: usize,
    pub frame_time: f64,
    /// `frame_count × channel_count` values, frame after frame.
    pub motion: Vec<f64>,
    pub frame_count: usize,
}

impl Bvh {
    /// The channel values of frame `f` (0-based).
    pub fn frame(&self, f: usize) -> &[f64] {
        &self.motion[f * self.channel_count..(f + 1) * self.channel_count]
    }

    /// An error unless `frame` (0-based) is one of the motion's frames; the one message for
    /// `--frame`, `--frames` and `--pose-out`.
    pub fn check_frame(&self, frame: usize) -> Result<()> {
        if frame < self.frame_count {
            Ok(())
        } else {
            Err(Error::Usage(format!(
                "frame {frame} is beyond the motion, which has frames 0 to {} ({} frames)",
                self.frame_count.saturating_sub(1),
                self.frame_count
            )))
        }
    }

    /// Children of each node, in order.
    pub fn children(&self) -> Vec<Vec<usize>> {
        let mut children = vec![Vec::new(); self.nodes.len()];
        for (i, node) in self.nodes.iter().enumerate() {
            if let Some(p) = node.parent {
                children[p].push(i);
            }
        }
        children
    }
}

/// A word of the file with the line it is on.
#[derive(Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    line: usize,
}

struct Tokens<'a> {
    path: &'a Path,
    tokens: Vec<Token<'a>>,
    next: usize,
    last_line: usize,
}

impl<'a> Tokens<'a> {
    fn peek(&self) -> Option<Token<'a>> {
        self.tokens.get(self.next).copied()
    }

    fn next(&mut self, expected: &str) -> Result<Token<'a>> {
        match self.tokens.get(self.next) {
            Some(token) => {
                self.next += 1;
                Ok(*token)
            }
            None => Err(Error::parse(
                self.path,
                self.last_line,
                format!("file ends early: expected {expected}"),
            )),
        }
    }

    fn expect(&mut self, word: &str) -> Result<Token<'a>> {
        let token = self.next(&format!("'{word}'"))?;
        if token.text == word {
            Ok(token)
        } else {
            Err(Error::parse(
                self.path,
                token.line,
                format!("expected '{word}', found '{}'", printable(token.text)),
            ))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64> {
        let token = self.next(what)?;
        parse_finite(self.path, token.line, token.text).map_err(|_| {
            Error::parse(
                self.path,
                token.line,
                format!(
                    "expected {what} (a finite number), found '{}'",
                    printable(token.text)
                ),
            )
        })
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
    let mut tokens = Vec::new();
    let mut motion_line = None;
    let mut last_line = 1;
    // Lines are walked twice rather than collected: a file of a billion empty lines must not
    // make us allocate for a billion (line, &str) pairs (README "Limits").
    for (line_no, line) in lines(text) {
        last_line = line_no;
        let mut words = line.split_ascii_whitespace().peekable();
        if words.peek() == Some(&"MOTION") {
            tokens.push(Token {
                text: "MOTION",
                line: line_no,
            });
            motion_line = Some(line_no);
            if let Some(extra) = words.nth(1) {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!(
                        "expected nothing after 'MOTION', found '{}'",
                        printable(extra)
                    ),
                ));
            }
            break;
        }
        for word in words {
            if tokens.len() == MAX_HIERARCHY_WORDS {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!("expected 'MOTION' within the first {MAX_HIERARCHY_WORDS} words of the hierarchy, found more words"),
                ));
            }
            tokens.push(Token {
                text: word,
                line: line_no,
            });
        }
    }
    let mut tokens = Tokens {
        path,
        tokens,
        next: 0,
        last_line,
    };

    match tokens.peek() {
        None => {
            return Err(Error::parse(
                path,
                1,
                "expected 'HIERARCHY', found an empty file",
            ))
        }
        Some(first) if first.text != "HIERARCHY" => {
            // The commonest mistake: the two files given the other way round.
            let looks_like_obj = first.text.starts_with('#')
                || ["v", "vn", "vt", "f", "o", "g", "s", "mtllib", "usemtl"].contains(&first.text);
            let hint = if looks_like_obj {
                " (this looks like an OBJ mesh: the motion comes second, personviewer MESH.obj MOTION.bvh)"
            } else {
                ""
            };
            return Err(Error::parse(
                path,
                first.line,
                format!(
                    "expected 'HIERARCHY' (a BVH file), found '{}'{hint}",
                    printable(first.text)
                ),
            ));
        }
        Some(_) => {
            tokens.next += 1;
        }
    }

    let mut nodes = Vec::new();
    let mut channel_count = 0;
    loop {
        let token = tokens.next("'ROOT' or 'MOTION'")?;
        match token.text {
            "ROOT" => parse_node(
                &mut tokens,
                NodeKind::Root,
                token.line,
                None,
                0,
                &mut nodes,
                &mut channel_count,
            )?,
            "MOTION" => break,
            "}" => {
                return Err(Error::parse(
                    path,
                    token.line,
                    "expected 'ROOT' or 'MOTION', found '}' with no node open (unbalanced braces)",
                ))
            }
            other => {
                return Err(Error::parse(
                    path,
                    token.line,
                    format!("expected 'ROOT' or 'MOTION', found '{}'", printable(other)),
                ))
            }
        }
    }
    if nodes.is_empty() {
        return Err(Error::parse(
            path,
            motion_line.unwrap_or(last_line),
            "expected a ROOT before MOTION, found none",
        ));
    }
    let motion_line = motion_line.unwrap_or(last_line);

    // MOTION: "Frames: N", "Frame Time: t", then N rows of channel_count numbers each.
    let mut rest = lines(text)
        .skip_while(|&(n, _)| n <= motion_line)
        .filter(|(_, line)| !line.trim().is_empty());
    let (frames_line_no, frames_line) = rest
        .next()
        .ok_or_else(|| Error::parse(path, last_line, "file ends early: expected 'Frames: N'"))?;
    let frame_count = parse_header(path, frames_line_no, frames_line, "Frames:")?;
    let frame_count: usize = match frame_count.parse::<u64>() {
        Ok(n) if n <= usize::MAX as u64 => n as usize,
        _ => {
            return Err(Error::parse(
                path,
                frames_line_no,
                format!(
                    "expected a frame count (a whole number ≥ 0), found '{}'",
                    printable(frame_count)
                ),
            ))
        }
    };
    let (time_line_no, time_line) = rest.next().ok_or_else(|| {
        Error::parse(
            path,
            frames_line_no,
            "file ends early: expected 'Frame Time: t'",
        )
    })?;
    let time = parse_header(path, time_line_no, time_line, "Frame Time:")?;
    let frame_time = parse_finite(path, time_line_no, time).map_err(|_| {
        Error::parse(
            path,
            time_line_no,
            format!(
                "expected a frame time (a finite number of seconds > 0), found '{}'",
                printable(time)
            ),
        )
    })?;
    if frame_time <= 0.0 {
        return Err(Error::parse(
            path,
            time_line_no,
            format!("expected a frame time > 0, found {frame_time}"),
        ));
    }

    // No reservation from the header: a file claiming 4 000 000 000 frames must not allocate
    // for them before its rows are found missing; the vector grows with the rows really there.
    let mut motion = Vec::new();
    let mut rows = 0usize;
    let mut row_values = Vec::with_capacity(channel_count);
    let mut last_row_line = time_line_no;
    for (line_no, line) in rest {
        if rows == frame_count {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "the header says {}, but more motion rows follow",
                    frames_text(frame_count)
                ),
            ));
        }
        row_values.clear();
        for field in line.split_ascii_whitespace() {
            let value = parse_finite(path, line_no, field).map_err(|_| {
                Error::parse(
                    path,
                    line_no,
                    format!(
                        "expected a motion value (a finite number), found '{}'",
                        printable(field)
                    ),
                )
            })?;
            row_values.push(value);
        }
        if row_values.len() != channel_count {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "a motion row needs {channel_count} values (one per channel), found {}",
                    row_values.len()
                ),
            ));
        }
        motion.extend_from_slice(&row_values);
        rows += 1;
        last_row_line = line_no;
    }
    if rows < frame_count {
        return Err(Error::parse(
            path,
            last_row_line.max(last_line.saturating_sub(1)).max(1),
            format!(
                "the header says {}, but the file ends after {rows}",
                frames_text(frame_count)
            ),
        ));
    }

    Ok(Bvh {
        nodes,
        channel_count,
        frame_time,
        motion,
        frame_count,
    })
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
fn parse_header<'a>(path: &Path, line_no: usize, line: &'a str, label: &str) -> Result<&'a str> {
    let words: Vec<&str> = line.split_ascii_whitespace().collect();
    let label_words: Vec<&str> = label.split(' ').collect();
    let found_label = words.len() > label_words.len()
        && words[..label_words.len()]
            .iter()
            .zip(&label_words)
            .all(|(a, b)| a.eq_ignore_ascii_case(b));
    if !found_label || words.len() != label_words.len() + 1 {
        return Err(Error::parse(
            path,
            line_no,
            format!(
                "expected '{label} …' with one value, found '{}'",
                printable(line.trim())
            ),
        ));
    }
    Ok(words[label_words.len()])
}

/// A ROOT, JOINT or End Site after its keyword: name, `{`, OFFSET, CHANNELS, children, `}`.
fn parse_node(
    tokens: &mut Tokens<'_>,
    kind: NodeKind,
    line: usize,
    parent: Option<usize>,
    depth: usize,
    nodes: &mut Vec<Node>,
    channel_count: &mut usize,
) -> Result<()> {
    let path = tokens.path;
    if depth > MAX_DEPTH {
        return Err(Error::parse(
            path,
            line,
            format!("joints nested more than {MAX_DEPTH} deep"),
        ));
    }
    // The name: the words after the keyword on its line, up to a '{'.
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
        return Err(Error::parse(
            path,
            line,
            format!("expected a name after '{keyword}', found none"),
        ));
    }
    tokens.expect("{")?;
    let index = nodes.len();
    nodes.push(Node {
        kind,
        name,
        parent,
        offset: DVec3::ZERO,
        channels: Vec::new(),
        first_channel: *channel_count,
        line,
    });

    let mut seen_offset = false;
    let mut seen_channels = false;
    loop {
        let token = tokens.next("'}'")?;
        match token.text {
            "OFFSET" => {
                if seen_offset {
                    return Err(Error::parse(
                        path,
                        token.line,
                        "expected one OFFSET per node, found a second",
                    ));
                }
                seen_offset = true;
                let mut xyz = [0.0; 3];
                for (value, what) in xyz.iter_mut().zip(["OFFSET x", "OFFSET y", "OFFSET z"]) {
                    *value = tokens.number(what)?;
                    let line = tokens.tokens[tokens.next - 1].line;
                    check_coordinate(path, line, "an OFFSET", *value)?;
                }
                let [x, y, z] = xyz;
                nodes[index].offset = DVec3::new(x, y, z);
            }
            "CHANNELS" => {
                if seen_channels {
                    return Err(Error::parse(
                        path,
                        token.line,
                        "expected one CHANNELS per node, found a second",
                    ));
                }
                seen_channels = true;
                let count_token = tokens.next("a channel count")?;
                let count: usize = match count_token.text.parse::<usize>() {
                    Ok(n) if n <= 6 => n,
                    _ => {
                        return Err(Error::parse(
                            path,
                            count_token.line,
                            format!(
                                "expected a channel count from 0 to 6, found '{}'",
                                printable(count_token.text)
                            ),
                        ))
                    }
                };
                let mut channels = Vec::with_capacity(count);
                for _ in 0..count {
                    let Some(token) = tokens.peek() else {
                        return Err(Error::parse(
                            path,
                            tokens.last_line,
                            format!("file ends early: expected {count} channel names"),
                        ));
                    };
                    let Some(channel) = Channel::from_name(token.text) else {
                        // On the CHANNELS line an unknown word is a misspelt channel; on a
                        // later line the names ran out before the count.
                        let message = if token.line == count_token.line {
                            format!(
                                "expected a channel name (Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation), found '{}'",
                                printable(token.text)
                            )
                        } else {
                            format!(
                                "CHANNELS {count} needs {count} channel names, found {} (then '{}' on line {})",
                                channels.len(),
                                printable(token.text),
                                token.line
                            )
                        };
                        let line = if token.line == count_token.line {
                            token.line
                        } else {
                            count_token.line
                        };
                        return Err(Error::parse(path, line, message));
                    };
                    if channels.contains(&channel) {
                        return Err(Error::parse(
                            path,
                            token.line,
                            format!(
                                "expected each channel at most once, found {} twice",
                                channel.name()
                            ),
                        ));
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
                        return Err(Error::parse(
                            path,
                            token.line,
                            format!(
                                "CHANNELS {count} needs {count} channel names, found {}",
                                count + more
                            ),
                        ));
                    }
                }
                *channel_count += channels.len();
                nodes[index].channels = channels;
            }
            "JOINT" if kind != NodeKind::EndSite => {
                parse_node(
                    tokens,
                    NodeKind::Joint,
                    token.line,
                    Some(index),
                    depth + 1,
                    nodes,
                    channel_count,
                )?;
            }
            "End" if kind != NodeKind::EndSite => {
                let site = tokens.next("'Site'")?;
                if site.text != "Site" {
                    return Err(Error::parse(
                        path,
                        site.line,
                        format!("expected 'End Site', found 'End {}'", printable(site.text)),
                    ));
                }
                parse_node(
                    tokens,
                    NodeKind::EndSite,
                    token.line,
                    Some(index),
                    depth + 1,
                    nodes,
                    channel_count,
                )?;
            }
            "}" => break,
            "MOTION" => {
                return Err(Error::parse(
                    path,
                    token.line,
                    "expected '}' to close the hierarchy, found 'MOTION' (unbalanced braces)",
                ))
            }
            other => {
                let expected = if kind == NodeKind::EndSite {
                    "OFFSET or '}'"
                } else {
                    "OFFSET, CHANNELS, JOINT, End Site or '}'"
                };
                return Err(Error::parse(
                    path,
                    token.line,
                    format!("expected {expected}, found '{}'", printable(other)),
                ));
            }
        }
    }
    if !seen_offset {
        let node = &nodes[index];
        let what = match node.kind {
            NodeKind::Root => format!("ROOT '{}'", printable(&node.name)),
            NodeKind::Joint => format!("JOINT '{}'", printable(&node.name)),
            NodeKind::EndSite => "End Site".to_string(),
        };
        return Err(Error::parse(
            path,
            line,
            format!("expected an OFFSET in {what}, found none before its '}}'"),
        ));
    }
    Ok(())
}

/// Writes the skeleton and whole motion as BVH text (tabs, LF), every number as SPEC §5 writes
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
