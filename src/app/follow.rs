//! The camera that follows the figure (spec §6, last bullet; key `f`): the initial view's
//! direction and distance, translated with the root's horizontal motion (horizontal: at right
//! angles to the figure's up), so that a figure running across a long motion stays in the
//! middle of the picture (the root where the middle of the initial picture is seen,
//! `Camera::view_centre`) and keeps its size.
//!
//! Smoothing: the root's horizontal position is averaged over a window of motion frames
//! centred on the frame shown, [`WINDOW_SECONDS`] wide (shortened symmetrically near the ends
//! of the clip). A centred average has no lag — at a steady speed it is the root's own
//! position — and takes out the side-to-side sway of the strides, which would shake the
//! picture. It depends only on the frame shown, so a paused frame always gets the same view.

use glam::DVec3;

use crate::model::motion::Bvh;
use crate::model::skeleton::world_transforms;

/// The width of the centred average, in seconds of motion: a stride or two.
pub const WINDOW_SECONDS: f64 = 1.0;

/// The translation of the followed camera for every frame.
#[derive(Clone, Debug)]
pub struct FollowPath {
    /// Per motion frame, the camera's translation from the initial camera.
    frames: Vec<DVec3>,
    /// The same for the rest pose.
    rest: DVec3,
}

/// The part of `p` at right angles to `up` (a unit vector).
fn horizontal(p: DVec3, up: DVec3) -> DVec3 {
    p - up * p.dot(up)
}

impl FollowPath {
    /// The path that keeps the root of `bvh`'s first skeleton where `target` is seen,
    /// horizontally (the viewer gives the point in the middle of the initial picture, at the
    /// depth of the middle of the whole motion); `up` is the figure's up (a unit vector).
    pub fn new(bvh: &Bvh, up: DVec3, target: DVec3) -> FollowPath {
        let root = |values: Option<&[f64]>| -> DVec3 {
            world_transforms(bvh, values)
                .first()
                .map_or(DVec3::ZERO, |m| m.w_axis.truncate())
        };
        let offset = |p: DVec3| horizontal(p - target, up);
        let positions: Vec<DVec3> = (0..bvh.frame_count)
            .map(|f| offset(root(Some(bvh.frame(f)))))
            .collect();
        let half = if bvh.frame_time.is_finite() && bvh.frame_time > 0.0 {
            (WINDOW_SECONDS * 0.5 / bvh.frame_time).round() as usize
        } else {
            0
        };
        FollowPath {
            frames: centred_average(&positions, half),
            rest: offset(root(None)),
        }
    }

    /// How far the followed camera stands from the initial one at `frame` (`None`: rest pose).
    pub fn offset(&self, frame: Option<usize>) -> DVec3 {
        match frame {
            Some(f) => self.frames.get(f).copied().unwrap_or(self.rest),
            None => self.rest,
        }
    }
}

/// Each value averaged with its `half` neighbours on either side, fewer near the ends (as many
/// on each side), so that a steady ramp is left as it is.
fn centred_average(values: &[DVec3], half: usize) -> Vec<DVec3> {
    let mut sums = Vec::with_capacity(values.len() + 1);
    sums.push(DVec3::ZERO);
    for &v in values {
        let last = *sums.last().expect("starts with zero");
        sums.push(last + v);
    }
    (0..values.len())
        .map(|i| {
            let reach = half.min(i).min(values.len() - 1 - i);
            let (from, to) = (i - reach, i + reach + 1);
            (sums[to] - sums[from]) / (to - from) as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::camera::{Bounds, Camera};
    use std::path::Path;

    /// A root walking diagonally, 1 along x and 0.5 along z a frame, for 40 frames.
    fn diagonal_walk() -> Bvh {
        let mut text = String::from(
            "HIERARCHY\nROOT Hips\n{\nOFFSET 0 8 0\nCHANNELS 3 Xposition Yposition Zposition\n\
             End Site\n{\nOFFSET 0 7 0\n}\n}\nMOTION\nFrames: 40\nFrame Time: 0.1\n",
        );
        for f in 0..40 {
            text.push_str(&format!("{f} 0 {}\n", f as f64 * 0.5));
        }
        crate::io::bvh::parse_bvh(Path::new("diagonal.bvh"), &text).expect("a valid walk")
    }

    fn root_at(bvh: &Bvh, frame: usize) -> DVec3 {
        world_transforms(bvh, Some(bvh.frame(frame)))[0]
            .w_axis
            .truncate()
    }

    /// Where `p` is drawn: x and y from -1 to 1 across the picture.
    fn in_picture(camera: &Camera, p: DVec3) -> DVec3 {
        let clip = camera.view_projection(800, 600).as_dmat4() * p.extend(1.0);
        (clip / clip.w).truncate()
    }

    #[test]
    fn the_followed_root_is_in_the_middle_of_the_picture_when_the_framing_offsets_the_eye() {
        let bvh = diagonal_walk();
        // The figure 3 wide and 15 tall round its root at every frame, framed as §6 frames it.
        let poses: Vec<Bounds> = (0..40)
            .map(|f| {
                let root = root_at(&bvh, f);
                Bounds {
                    min: root + DVec3::new(-1.5, -8.0, -1.0),
                    max: root + DVec3::new(1.5, 7.0, 1.0),
                }
            })
            .collect();
        let camera = Camera::framing(&poses, DVec3::Y, 800.0 / 600.0);
        let target = in_picture(&camera, camera.target);
        assert!(
            target.x.abs() > 0.02,
            "the diagonal path makes the framing offset the eye sideways (else this test shows \
             nothing): the target is drawn at x = {}",
            target.x
        );
        let path = FollowPath::new(&bvh, DVec3::Y, camera.view_centre());
        for f in 0..40 {
            let followed = camera.shifted(path.offset(Some(f)));
            let root = in_picture(&followed, root_at(&bvh, f));
            assert!(
                root.x.abs() < 1e-4,
                "frame {f}: following, the root is drawn in the middle of the picture, at x = {}",
                root.x
            );
        }
    }

    /// A root that moves 1 along x per frame while swaying ±0.5 along z every other frame,
    /// and bobbing along y (the up).
    fn swaying_walk() -> Bvh {
        let mut text = String::from(
            "HIERARCHY\nROOT Hips\n{\nOFFSET 0 2 0\nCHANNELS 3 Xposition Yposition Zposition\n\
             End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 40\nFrame Time: 0.1\n",
        );
        for f in 0..40 {
            let sway = if f % 2 == 0 { 0.5 } else { -0.5 };
            let bob = if f % 2 == 0 { 0.3 } else { 0.0 };
            text.push_str(&format!("{f} {bob} {sway}\n"));
        }
        crate::io::bvh::parse_bvh(Path::new("walk.bvh"), &text).expect("a valid walk")
    }

    #[test]
    fn the_camera_moves_with_the_root_across_but_not_with_its_sway_or_bob() {
        let bvh = swaying_walk();
        let path = FollowPath::new(&bvh, DVec3::Y, DVec3::new(20.0, 5.0, 0.0));
        // 0.1 s a frame: a window of 1 s is 5 frames either side.
        for f in 5..35 {
            let offset = path.offset(Some(f));
            assert!(
                (offset.x - (f as f64 - 20.0)).abs() < 1e-12,
                "frame {f}: the camera is as far along x as the root is from the target, got {offset}"
            );
            assert!(
                offset.z.abs() <= 0.5 / 11.0 + 1e-12,
                "frame {f}: the sway of ±0.5 is averaged out, got {offset}"
            );
            assert_eq!(offset.y, 0.0, "frame {f}: nothing moves along the up");
        }
        // Near the ends the window shrinks on both sides alike: a ramp stays a ramp.
        assert!((path.offset(Some(0)).x + 20.0).abs() < 1e-12);
        assert!((path.offset(Some(39)).x - 19.0).abs() < 1e-12);
        assert_eq!(
            path.offset(None),
            DVec3::new(-20.0, 0.0, 0.0),
            "rest pose: root at x = 0"
        );
    }
}
