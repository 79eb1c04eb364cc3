//! The weight and visibility views of spec §11: which view colours the figure, the bone the
//! weight view shows, and the static per-vertex colours of each view — what the renderer's
//! colour buffer ([`VertexColour`], a second vertex binding beside the skinned vertices) holds.
//! They are made when the view or the selected bone changes, never per frame. Vulkan-free.
//!
//! - Weight view: the weight of the selected bone, 0 → 1 on viridis ([`viridis`]), from the
//!   rows of W **as the skinning keeps them** ([`Skinning::influences_of`]: each row's smallest
//!   weights pruned, the rest renormalised to sum 1), so the colours show the weights that move
//!   the vertices. The selected bone is drawn over the figure in [`SELECTED_BONE`].
//! - Visibility view: vertices of the pieces that took the §4 fallback in [`FALLBACK_PIECE`],
//!   the other vertices with h = 0 (they see no bone) in [`SEES_NO_BONE`], those whose closest
//!   visible bone is farther than their closest bone by more than 10 % of the height (the
//!   vertices `--weights visible` warns of, [`Rig::far_visible`]) in [`SEES_ONLY_FAR_BONES`],
//!   the rest in [`SEES_A_BONE`].

use std::path::Path;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::motion::Bvh;
use crate::model::skeleton::Skeleton;
use crate::render::pass::Highlight;
use crate::render::shader_interface::{VertexColour, WHITE};
use crate::rig::Rig;
use crate::skinning::Skinning;

/// What `--show` asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Show {
    /// The figure as §6 draws it (white, or grey when lit).
    #[default]
    Figure,
    /// The weight view.
    Weights,
    /// The visibility view.
    Visibility,
}

/// `--bone`: a bone number as §2 counts them (1..B), or the name of the bone's child node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BoneChoice {
    Number(usize),
    Name(String),
}

impl BoneChoice {
    /// A whole number is a bone number, anything else a name.
    pub fn parse(text: &str) -> BoneChoice {
        match text.parse::<usize>() {
            Ok(n) => BoneChoice::Number(n),
            Err(_) => BoneChoice::Name(text.to_string()),
        }
    }

    fn text(&self) -> String {
        match self {
            BoneChoice::Number(n) => n.to_string(),
            BoneChoice::Name(name) => name.clone(),
        }
    }
}

/// How the figure is coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    Figure,
    /// By the weights of `bone` (0-based).
    Weights {
        bone: usize,
    },
    Visibility,
}

impl View {
    /// The bone drawn over the figure: the selected bone of the weight view.
    pub fn highlight(self) -> Option<Highlight> {
        match self {
            View::Weights { bone } => Some(Highlight {
                bone,
                colour: SELECTED_BONE,
            }),
            View::Figure | View::Visibility => None,
        }
    }

    /// The view `show` asks for, with `bone` (0-based) for the weight view.
    pub fn of(show: Show, bone: usize) -> View {
        match show {
            Show::Figure => View::Figure,
            Show::Weights => View::Weights { bone },
            Show::Visibility => View::Visibility,
        }
    }
}

/// The selected bone of the weight view: pure red, a hue viridis never takes (and exact in 8
/// bits), drawn over the figure with no depth test.
pub const SELECTED_BONE: [f32; 4] = [1.0, 0.0, 0.0, 1.0];

/// Visibility view: a vertex that sees no bone (h = 0) in a piece where other vertices do
/// (Okabe–Ito orange: told apart from the blue below by every kind of colour vision).
pub const SEES_NO_BONE: [u8; 3] = [230, 159, 0];
/// Visibility view: a vertex of a piece that took the §4 fallback (Okabe–Ito sky blue).
pub const FALLBACK_PIECE: [u8; 3] = [86, 180, 233];
/// Visibility view: a vertex that sees a bone, but none within 10 % of the height beyond its
/// closest bone (spec §16: §4 binds it to a bone far from it; `--weights robust` would not).
/// Okabe–Ito reddish purple: its hue (about 327°) is far from the orange's (41°) and the sky
/// blue's (202°), and from grey.
pub const SEES_ONLY_FAR_BONES: [u8; 3] = [204, 121, 167];
/// Visibility view: every other vertex (it sees a bone).
pub const SEES_A_BONE: [u8; 3] = [150, 150, 150];

/// The 0-based bone `choice` names in the skeleton of `bvh` (read from `motion_path`), or the
/// one-line error for a number outside 1..B or a name no bone's child node has. Needs only
/// the motion file, so it is checked before the rig.
pub fn resolve_bone(choice: &BoneChoice, bvh: &Bvh, motion_path: &Path) -> Result<usize> {
    let skeleton = Skeleton::new(bvh);
    let count = skeleton.bones.len();
    let file = motion_path.display();
    match choice {
        BoneChoice::Number(n) if (1..=count).contains(n) => Ok(n - 1),
        BoneChoice::Number(n) => Err(Error::Usage(format!(
            "--bone {n}: the skeleton of {file} has {count} bone{}, numbered 1 to {count} (spec §2)",
            if count == 1 { "" } else { "s" }
        ))),
        BoneChoice::Name(name) => {
            let child_name = |b: usize| bvh.nodes[skeleton.bones[b].child].name.as_str();
            let matches: Vec<usize> = (0..count).filter(|&b| child_name(b) == name).collect();
            match matches.as_slice() {
                [bone] => Ok(*bone),
                [] => {
                    let hint = (0..count)
                        .find(|&b| child_name(b).eq_ignore_ascii_case(name))
                        .map(|b| format!("; did you mean '{}'?", child_name(b)))
                        .unwrap_or_default();
                    Err(Error::Usage(format!(
                        "--bone {}: no bone of the skeleton of {file} ends at a node named '{name}' \
                         (give a joint's name or a bone number 1 to {count}){hint}",
                        choice.text()
                    )))
                }
                several => {
                    let numbers: Vec<String> = several.iter().map(|b| (b + 1).to_string()).collect();
                    Err(Error::Usage(format!(
                        "--bone {name}: {} bones of {file} end at a node named '{name}' (bones {}); give the number",
                        several.len(),
                        numbers.join(", ")
                    )))
                }
            }
        }
    }
}

/// A node's name for people: an End Site's is often empty.
fn node_name(bvh: &Bvh, node: usize) -> &str {
    let name = bvh.nodes[node].name.as_str();
    if name.is_empty() {
        "End Site"
    } else {
        name
    }
}

/// `LeftArm→LeftForeArm`: the parent and child node of bone `bone` (0-based).
pub fn bone_label(bvh: &Bvh, skeleton: &Skeleton, bone: usize) -> String {
    let b = &skeleton.bones[bone];
    format!("{}→{}", node_name(bvh, b.parent), node_name(bvh, b.child))
}

/// Viridis (van der Walt & Smith, matplotlib's default colour map; the data is CC0) at 33
/// evenly spaced points of its 256 entries, 8-bit sRGB. Interpolated linearly between them it
/// stays within 1.7/255 of the full table.
const VIRIDIS: [[u8; 3]; 33] = [
    [68, 1, 84],
    [71, 13, 96],
    [72, 24, 106],
    [72, 35, 116],
    [71, 45, 123],
    [69, 55, 129],
    [66, 64, 134],
    [62, 73, 137],
    [59, 82, 139],
    [55, 91, 141],
    [51, 99, 141],
    [47, 107, 142],
    [44, 114, 142],
    [41, 122, 142],
    [38, 130, 142],
    [35, 137, 142],
    [33, 145, 140],
    [31, 151, 139],
    [31, 159, 136],
    [33, 166, 133],
    [39, 173, 129],
    [49, 181, 123],
    [61, 188, 116],
    [76, 194, 108],
    [92, 200, 99],
    [110, 206, 88],
    [129, 211, 77],
    [149, 216, 64],
    [170, 220, 50],
    [192, 223, 37],
    [213, 226, 26],
    [234, 229, 26],
    [253, 231, 37],
];

/// The weight ramp of the weight view: `t` (clamped to 0..1) on viridis, 8-bit sRGB. The
/// pictures are written as they are drawn (UNORM targets, no sRGB conversion), so these are
/// the bytes a weight-0 or weight-1 pixel of the wire frame has.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let k = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    std::array::from_fn(|c| {
        (f64::from(a[c]) + (f64::from(b[c]) - f64::from(a[c])) * f).round() as u8
    })
}

fn opaque([r, g, b]: [u8; 3]) -> VertexColour {
    [r, g, b, 255]
}

/// How many vertices the visibility view colours: those with h = 0, and of them those in the
/// pieces that took the §4 fallback, and how many pieces those are; and those that see only
/// bones far from them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VisibilityCounts {
    pub sees_no_bone: usize,
    pub fallback_vertices: usize,
    pub fallback_pieces: usize,
    pub sees_only_far_bones: usize,
}

impl VisibilityCounts {
    pub fn of(rig: &Rig) -> VisibilityCounts {
        VisibilityCounts {
            sees_no_bone: rig.heat.iter().filter(|&&h| h == 0.0).count(),
            fallback_vertices: rig.fallback_vertices,
            fallback_pieces: rig.fallback_components,
            sees_only_far_bones: rig.far_visible.iter().filter(|&&f| f).count(),
        }
    }

    /// What the title says: `27 see no bone, 6 of them in 2 blind pieces`, and when there are
    /// any, `; 16 see only far bones`.
    pub fn describe(&self) -> String {
        let pieces = self.fallback_pieces;
        let far = match self.sees_only_far_bones {
            0 => String::new(),
            n => format!("; {n} see only far bones"),
        };
        format!(
            "visibility: {} see no bone, {} of them in {pieces} blind piece{}{far}",
            self.sees_no_bone,
            self.fallback_vertices,
            if pieces == 1 { "" } else { "s" }
        )
    }
}

/// The colour buffer of `view` for a figure rigged by `rig` and skinned by `skinning`: one
/// colour per mesh vertex, then two per bone (white: the bones' lines are drawn as usual),
/// `rig.vertex_count + 2 * rig.bone_count` in all.
pub fn vertex_colours(rig: &Rig, skinning: &Skinning, view: View) -> Vec<VertexColour> {
    let v = rig.vertex_count;
    let mut colours = vec![WHITE; v + 2 * rig.bone_count];
    let mesh = &mut colours[..v];
    match view {
        View::Figure => {}
        View::Weights { bone } => {
            mesh.par_iter_mut().enumerate().for_each(|(i, colour)| {
                let w = skinning
                    .influences_of(i)
                    .find(|&(b, _)| b == bone)
                    .map_or(0.0, |(_, w)| w);
                *colour = opaque(viridis(w));
            });
        }
        View::Visibility => {
            mesh.par_iter_mut().enumerate().for_each(|(i, colour)| {
                *colour = opaque(if rig.fallback[i] {
                    FALLBACK_PIECE
                } else if rig.heat[i] == 0.0 {
                    SEES_NO_BONE
                } else if rig.far_visible[i] {
                    SEES_ONLY_FAR_BONES
                } else {
                    SEES_A_BONE
                });
            });
        }
    }
    colours
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_runs_from_dark_purple_to_yellow_through_its_table() {
        assert_eq!(viridis(0.0), [68, 1, 84], "0 is viridis' first entry");
        assert_eq!(viridis(1.0), [253, 231, 37], "1 is viridis' last entry");
        assert_eq!(
            viridis(0.5),
            [33, 145, 140],
            "0.5 is the table's middle entry"
        );
        assert_eq!(viridis(-3.0), viridis(0.0), "below 0 is clamped");
        assert_eq!(viridis(7.0), viridis(1.0), "above 1 is clamped");
        // Perceptually ordered: the lightness (here the plain sum of the channels) grows.
        let mut last = 0u32;
        for k in 0..=64 {
            let c = viridis(f64::from(k) / 64.0);
            let sum: u32 = c.iter().map(|&x| u32::from(x)).sum();
            assert!(sum + 2 >= last, "viridis grows lighter: step {k} is {c:?}");
            last = sum;
        }
    }

    #[test]
    fn a_bone_number_or_a_child_name_selects_a_bone_and_anything_else_is_refused() {
        let bvh = crate::io::bvh::parse_bvh(
            Path::new("two.bvh"),
            "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 0\nJOINT Spine\n{\nOFFSET 0 1 0\n\
             CHANNELS 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n",
        )
        .expect("a two-bone skeleton");
        let path = Path::new("two.bvh");
        let skeleton = Skeleton::new(&bvh);
        assert_eq!(
            resolve_bone(&BoneChoice::parse("1"), &bvh, path).ok(),
            Some(0)
        );
        assert_eq!(
            resolve_bone(&BoneChoice::parse("2"), &bvh, path).ok(),
            Some(1)
        );
        assert_eq!(
            resolve_bone(&BoneChoice::parse("Spine"), &bvh, path).ok(),
            Some(0)
        );
        assert_eq!(bone_label(&bvh, &skeleton, 0), "Hips→Spine");
        assert_eq!(bone_label(&bvh, &skeleton, 1), "Spine→End Site");
        for (text, expected) in [
            (
                "0",
                "--bone 0: the skeleton of two.bvh has 2 bones, numbered 1 to 2",
            ),
            (
                "3",
                "--bone 3: the skeleton of two.bvh has 2 bones, numbered 1 to 2",
            ),
            (
                "spine",
                "no bone of the skeleton of two.bvh ends at a node named 'spine'",
            ),
            ("spine", "did you mean 'Spine'?"),
            ("Hips", "ends at a node named 'Hips'"),
        ] {
            let err = resolve_bone(&BoneChoice::parse(text), &bvh, path)
                .expect_err(&format!("--bone {text} should be refused"));
            let message = err.to_string();
            assert!(
                message.contains(expected) && !message.contains('\n'),
                "--bone {text}: expected one line with '{expected}', got: {message}"
            );
        }
    }
}
