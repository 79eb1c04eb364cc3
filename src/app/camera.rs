//! The viewer's camera (spec §6): the initial framing over the whole motion, the camera keys
//! in the camera's own frame, and mouse orbit and zoom. Vulkan-free: it hands the renderer a
//! view-projection matrix.
//!
//! Convention: the camera looks down its own −z with +y up and +x to the right, so `→`
//! (+0.1 along camera x) moves the figure left in the picture, `↑` (+0.1 along y) moves it
//! down, and `i` (−0.1 along z, i.e. forward) makes it larger.

use glam::{DMat4, DQuat, DVec3, Mat4};

/// Vertical field of view of the initial framing (spec §6): narrow, so that the perspective
/// stays mild.
pub const FIELD_OF_VIEW_Y_DEGREES: f64 = 40.0;

/// Room left around the figure's box, as a fraction of the picture's half-size.
const MARGIN: f64 = 1.06;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: DVec3,
    pub max: DVec3,
}

impl Bounds {
    pub const EMPTY: Bounds = Bounds {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    pub fn include(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(self, other: Bounds) -> Bounds {
        Bounds {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    pub fn of(points: impl IntoIterator<Item = DVec3>) -> Bounds {
        let mut b = Bounds::EMPTY;
        for p in points {
            b.include(p);
        }
        b
    }

    pub fn centre(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            DVec3::new(a.x, a.y, a.z),
            DVec3::new(b.x, a.y, a.z),
            DVec3::new(a.x, b.y, a.z),
            DVec3::new(b.x, b.y, a.z),
            DVec3::new(a.x, a.y, b.z),
            DVec3::new(b.x, a.y, b.z),
            DVec3::new(a.x, b.y, b.z),
            DVec3::new(b.x, b.y, b.z),
        ]
    }
}

/// The figure's up direction in the rest pose (§6), as a coordinate axis: the axis closest
/// to the skeleton's root→head direction when a node is named like a head; otherwise the
/// longest axis of the rest-pose mesh's box, pointing from the root towards the mean of the
/// skeleton's nodes. For `../shared/data` this is +Y.
pub fn figure_up(rest_mesh: &[DVec3], rest_nodes: &[DVec3], node_names: &[&str]) -> DVec3 {
    let root = rest_nodes.first().copied().unwrap_or(DVec3::ZERO);
    let head = node_names
        .iter()
        .position(|n| n.to_ascii_lowercase().contains("head"))
        .map(|k| rest_nodes[k] - root);
    let direction = match head {
        Some(d) if d.length() > 0.0 => d,
        _ => {
            let size = Bounds::of(rest_mesh.iter().copied()).size();
            let axis = size.max_position();
            let mean = rest_nodes.iter().copied().sum::<DVec3>() / rest_nodes.len().max(1) as f64;
            let sign = if (mean - root)[axis] < 0.0 { -1.0 } else { 1.0 };
            let mut d = DVec3::ZERO;
            d[axis] = sign;
            d
        }
    };
    let axis = direction.abs().max_position();
    let mut up = DVec3::ZERO;
    up[axis] = direction[axis].signum();
    up
}

/// A perspective camera: where it is, how it is turned, and what it orbits about.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    /// Camera frame → world (columns: camera x, y, z in world coordinates).
    pub orientation: DQuat,
    /// The point mouse drags orbit about: the centre of the figure's box.
    pub target: DVec3,
    /// The figure's up direction; horizontal drags orbit about it.
    pub up: DVec3,
    /// Vertical field of view (radians) at `framed_aspect`.
    pub fov_y: f64,
    /// Width / height of the picture the framing was computed for; a narrower picture widens
    /// the vertical field of view so that nothing framed is lost (§6 resize).
    pub framed_aspect: f64,
    pub near: f64,
    pub far: f64,
}

impl Camera {
    /// The initial camera of §6: up = `up`, looking from the horizontal side that shows the
    /// figure largest, placed so that every pose's box (`poses`: the figure's box in the rest
    /// pose and in each frame) fits a picture of `aspect` with a small margin.
    ///
    /// "Largest" is the worst case over the poses of the larger side of the pose's box in the
    /// picture: the box of the whole motion alone, or a mean, would favour looking along the
    /// direction of travel, where the figure is huge near the camera and a speck far away.
    /// Fitting each pose's box rather than one box round the whole motion leaves out the
    /// empty corners of a diagonal path, and the eye is offset sideways so the margins are
    /// equal (the frustum is as tight as the poses allow).
    pub fn framing(poses: &[Bounds], up: DVec3, aspect: f64) -> Camera {
        let bounds = poses.iter().copied().fold(Bounds::EMPTY, Bounds::union);
        let corners: Vec<DVec3> = poses.iter().flat_map(|p| p.corners()).collect();
        best_side(up, EXACT_TIE, |back| {
            let camera = Camera::fitted(&bounds, &corners, up, back, aspect);
            let smallest = poses
                .iter()
                .map(|pose| camera.projected_extent(pose, aspect))
                .fold(f64::INFINITY, f64::min);
            (smallest, camera)
        })
    }

    /// The camera of the poses drawn (§14): §6's rules with the figure's own points in
    /// place of its boxes, `poses` the points of each pose (all of them, or their
    /// [`Camera::extreme_points`]). The points fit the picture but for the margin from every
    /// side, so the longer side of the figure in the picture is the same from each: "largest"
    /// is the area of its box in the picture (of the smallest pose), which puts a standing
    /// figure face on rather than in profile.
    pub fn framing_points(poses: &[Vec<DVec3>], up: DVec3, aspect: f64) -> Camera {
        let points = poses.concat();
        let bounds = Bounds::of(points.iter().copied());
        best_side(up, NEAR_TIE, |back| {
            let camera = Camera::fitted(&bounds, &points, up, back, aspect);
            let smallest = poses
                .iter()
                .map(|pose| camera.projected_area(pose, aspect))
                .fold(f64::INFINITY, f64::min);
            (smallest, camera)
        })
    }

    /// The camera looking from `back` (its z) with up `up` placed so that every one of
    /// `points` fits a picture of `aspect` with the margin, as close as that allows, the
    /// margins equal; `bounds` (round `points`) gives its target and depth range.
    fn fitted(bounds: &Bounds, points: &[DVec3], up: DVec3, back: DVec3, aspect: f64) -> Camera {
        let (tan_x, tan_y) = tangents(aspect);
        let centre = bounds.centre();
        let radius = (bounds.size().length() * 0.5).max(1e-6);
        let right = up.cross(back);
        let orientation = DQuat::from_mat3(&glam::DMat3::from_cols(right, up, back));
        // A point at (x, y, z) in this frame, relative to the centre, is in view from an eye
        // at (cx, cy, d) when |x − cx| ≤ tan_x (d − z), and likewise for y: the least d is
        // (A + B) / 2tan with cx = (A − B) / 2, A = max(tan·z + x), B = max(tan·z − x).
        let mut reach = [f64::NEG_INFINITY; 4];
        for &point in points {
            let p = point - centre;
            let (x, y, z) = (p.dot(right), p.dot(up), p.dot(back));
            reach[0] = reach[0].max(tan_x * z + x);
            reach[1] = reach[1].max(tan_x * z - x);
            reach[2] = reach[2].max(tan_y * z + y);
            reach[3] = reach[3].max(tan_y * z - y);
        }
        let (cx, cy) = ((reach[0] - reach[1]) * 0.5, (reach[2] - reach[3]) * 0.5);
        let distance = ((reach[0] + reach[1]) / (2.0 * tan_x))
            .max((reach[2] + reach[3]) / (2.0 * tan_y))
            .max(radius * 1e-3);
        Camera {
            eye: centre + right * cx + up * cy + back * distance,
            orientation,
            target: centre,
            up,
            fov_y: FIELD_OF_VIEW_Y_DEGREES.to_radians(),
            framed_aspect: aspect,
            near: radius * 0.01,
            far: (distance + 2.0 * radius) * 20.0,
        }
    }

    /// Of `points`, the few that [`Camera::framing_points`]' fit depends on for a picture of
    /// `aspect` with up `up`: for every side it may look from, the farthest point across each
    /// side of the frustum. The fit on them is the fit on all of `points`, so that many poses
    /// of a large mesh can be framed without keeping every vertex of each.
    pub fn extreme_points(points: &[DVec3], up: DVec3, aspect: f64) -> Vec<DVec3> {
        let (tan_x, tan_y) = tangents(aspect);
        candidate_sides(up)
            .into_iter()
            .flat_map(|back| reach_axes(up, back, tan_x, tan_y))
            .filter_map(|axis| {
                points
                    .iter()
                    .copied()
                    .max_by(|a, b| a.dot(axis).total_cmp(&b.dot(axis)))
            })
            .collect()
    }

    /// The larger side of the 2D box of `bounds`' projected corners, in picture heights.
    pub fn projected_extent(&self, bounds: &Bounds, aspect: f64) -> f64 {
        let size = self
            .projected_box(bounds.corners().into_iter(), aspect)
            .size();
        (size.x * aspect).max(size.y) * 0.5
    }

    /// The area of the 2D box of `points` projected, in picture heights squared.
    pub fn projected_area(&self, points: &[DVec3], aspect: f64) -> f64 {
        let size = self.projected_box(points.iter().copied(), aspect).size();
        (size.x * aspect * 0.5) * (size.y * 0.5)
    }

    /// The box of `points` in normalised device coordinates.
    fn projected_box(&self, points: impl Iterator<Item = DVec3>, aspect: f64) -> Bounds {
        let m = self.view_projection_f64(aspect);
        Bounds::of(points.map(|c| {
            let clip = m * c.extend(1.0);
            (clip / clip.w).truncate()
        }))
    }

    /// The point seen in the middle of the picture at the target's depth: the target moved by
    /// the sideways offset that `framing` gives the eye for equal margins (the target itself
    /// when there is none).
    pub fn view_centre(&self) -> DVec3 {
        let forward = self.orientation * DVec3::NEG_Z;
        self.eye + forward * (self.target - self.eye).dot(forward)
    }

    /// World → camera.
    pub fn view(&self) -> DMat4 {
        (DMat4::from_translation(self.eye) * DMat4::from_quat(self.orientation)).inverse()
    }

    /// Vulkan clip space (depth 0..1, y down) for a picture of `aspect`, keeping the framed
    /// region whole: a wider picture keeps the vertical field of view, a narrower one keeps
    /// the horizontal one.
    pub fn projection(&self, aspect: f64) -> DMat4 {
        let tan_y = (self.fov_y * 0.5).tan();
        let tan_y = if aspect >= self.framed_aspect {
            tan_y
        } else {
            tan_y * self.framed_aspect / aspect
        };
        let mut p = DMat4::perspective_rh(2.0 * tan_y.atan(), aspect, self.near, self.far);
        // Vulkan's framebuffer y points down; glam's clip space has it up.
        p.y_axis.y = -p.y_axis.y;
        p
    }

    fn view_projection_f64(&self, aspect: f64) -> DMat4 {
        self.projection(aspect) * self.view()
    }

    /// The matrix the shaders get (§6 MVP; the model transform is the identity because the
    /// skinning writes world positions).
    pub fn view_projection(&self, width: u32, height: u32) -> Mat4 {
        let aspect = f64::from(width.max(1)) / f64::from(height.max(1));
        self.view_projection_f64(aspect).as_mat4()
    }

    /// §6 camera translation keys: `local` in camera coordinates (±0.1 on one axis).
    pub fn translate(&mut self, local: DVec3) {
        self.eye += self.orientation * local;
    }

    /// §6 camera rotation keys: `degrees` counter-clockwise (right-hand rule) about the
    /// camera's own `local_axis`, turning the camera where it stands.
    pub fn rotate(&mut self, local_axis: DVec3, degrees: f64) {
        let turn = DQuat::from_axis_angle(local_axis, degrees.to_radians());
        self.orientation = (self.orientation * turn).normalize();
    }

    /// Mouse drag: orbit the eye about `target`, `yaw` about the figure's up and `pitch`
    /// about the camera's x (radians), as 3D viewers do.
    pub fn orbit(&mut self, yaw: f64, pitch: f64) {
        let right = self.orientation * DVec3::X;
        let turn = DQuat::from_axis_angle(self.up, yaw) * DQuat::from_axis_angle(right, pitch);
        self.eye = self.target + turn * (self.eye - self.target);
        self.orientation = (turn * self.orientation).normalize();
    }

    /// The same camera moved by `by` in world space (eye and target alike): the followed
    /// camera of §6 is the user's camera shifted with the figure.
    pub fn shifted(&self, by: DVec3) -> Camera {
        Camera {
            eye: self.eye + by,
            target: self.target + by,
            ..*self
        }
    }

    /// Mouse wheel: move towards the target (positive steps) or away, by 10% a step.
    pub fn zoom(&mut self, steps: f64) {
        let offset = self.eye - self.target;
        self.eye = self.target + offset * 0.9f64.powf(steps);
    }
}

/// How much larger a later side must show the figure to be chosen over an earlier one, for
/// the initial camera: only a mirror-image tie (equal but for rounding) keeps the first.
const EXACT_TIE: f64 = 1e-6;
/// The same for the camera of a pose, measured by area: the front and the back of a figure,
/// or two nearby sides, differ only by perspective, so a side must show it 5% larger to win,
/// and near ties go to the earlier side (the coordinate axes first, +Z first, the side a BVH
/// figure conventionally faces).
const NEAR_TIE: f64 = 0.05;

/// Of the cameras `camera_from` gives for each candidate side, with how large it shows the
/// figure, the one that shows it largest: larger by the relative margin `tie` than every
/// side before it.
fn best_side(up: DVec3, tie: f64, camera_from: impl Fn(DVec3) -> (f64, Camera)) -> Camera {
    let mut best: Option<(f64, Camera)> = None;
    for back in candidate_sides(up) {
        let (size, camera) = camera_from(back);
        if best.as_ref().is_none_or(|(s, _)| size > *s * (1.0 + tie)) {
            best = Some((size, camera));
        }
    }
    best.expect("candidate directions").1
}

/// The tangents of the half fields of view, across and up, inside which the framing fits the
/// figure: the margin taken off the field of view.
fn tangents(aspect: f64) -> (f64, f64) {
    let tan_y = (FIELD_OF_VIEW_Y_DEGREES.to_radians() * 0.5).tan() / MARGIN;
    (tan_y * aspect, tan_y)
}

/// The directions the framing may look from (its camera z, "back"): horizontal, every 22.5°,
/// the coordinate axes first so that ties go to them: for +Y up the first is +Z, the side a
/// BVH figure conventionally faces.
fn candidate_sides(up: DVec3) -> Vec<DVec3> {
    let (a, b) = horizontal_axes(up);
    let mut sides: Vec<DVec3> = vec![a, -a, b, -b];
    for k in 0..16 {
        let angle = f64::from(k) * std::f64::consts::PI / 8.0;
        if k % 4 != 0 {
            sides.push(a * angle.cos() + b * angle.sin());
        }
    }
    sides
}

/// For a camera looking from `back` with up `up`: the directions along which a point's reach
/// past each side of the frustum grows (right, left, top, bottom), as `tan·z ± x` and
/// `tan·z ± y` in the camera's frame.
fn reach_axes(up: DVec3, back: DVec3, tan_x: f64, tan_y: f64) -> [DVec3; 4] {
    let right = up.cross(back);
    [
        back * tan_x + right,
        back * tan_x - right,
        back * tan_y + up,
        back * tan_y - up,
    ]
}

/// Two unit coordinate axes perpendicular to the coordinate axis `up`, right-handed with it
/// (for +Y: +Z then +X).
fn horizontal_axes(up: DVec3) -> (DVec3, DVec3) {
    let axis = up.abs().max_position();
    let a = DVec3::AXES[(axis + 2) % 3];
    let b = DVec3::AXES[(axis + 1) % 3];
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn picture_point(camera: &Camera, p: DVec3, aspect: f64) -> DVec3 {
        let clip = camera.projection(aspect) * camera.view() * p.extend(1.0);
        (clip / clip.w).truncate()
    }

    /// A figure 15 tall travelling 60 along x: seen from the side, inside the picture.
    #[test]
    fn framing_fits_a_travelling_figure_seen_from_the_side() {
        // The figure (3 wide, 15 tall) at the start, middle and end of its run along x.
        let poses: Vec<Bounds> = [0.0, 27.5, 55.0]
            .iter()
            .map(|&x| Bounds {
                min: DVec3::new(x - 1.5, -8.0, -1.0),
                max: DVec3::new(x + 1.5, 7.0, 2.0),
            })
            .collect();
        let bounds = poses.iter().copied().fold(Bounds::EMPTY, Bounds::union);
        let camera = Camera::framing(&poses, DVec3::Y, 4.0 / 3.0);
        let forward = camera.orientation * -DVec3::Z;
        assert!(
            forward.dot(DVec3::Z).abs() > 0.999,
            "a figure travelling along x is seen largest looking along z, got {forward}"
        );
        for corner in bounds.corners() {
            let p = picture_point(&camera, corner, 4.0 / 3.0);
            assert!(
                p.x.abs() < 1.0 && p.y.abs() < 1.0 && (0.0..1.0).contains(&p.z),
                "corner {corner} should be inside the view, is at {p}"
            );
        }
        // The up of the picture is the figure's up (Vulkan y points down).
        let top = picture_point(&camera, bounds.centre() + DVec3::Y, 4.0 / 3.0);
        let mid = picture_point(&camera, bounds.centre(), 4.0 / 3.0);
        assert!(top.y < mid.y, "+Y should be drawn above the centre");
    }

    /// §14's camera of one pose: framed on the figure's points (here a cloud 6 wide, 16
    /// tall, 2 deep) it spans the picture but for the margin on its longer axis, every point
    /// in view, face on; framed on the few extreme points it is the same camera.
    #[test]
    fn framing_on_points_fills_the_picture_and_needs_only_the_extreme_points() {
        let points: Vec<DVec3> = (0..2000)
            .map(|k| {
                let (t, u) = (f64::from(k) * 0.37, f64::from(k) * 0.011);
                DVec3::new(3.0 * t.cos() * u.sin(), 8.0 * u.cos(), t.sin() * u.sin())
            })
            .collect();
        let aspect = 4.0 / 3.0;
        let camera = Camera::framing_points(std::slice::from_ref(&points), DVec3::Y, aspect);
        let seen = Bounds::of(points.iter().map(|&p| picture_point(&camera, p, aspect)));
        assert!(
            seen.min.x >= -1.0 && seen.max.x <= 1.0 && seen.min.y >= -1.0 && seen.max.y <= 1.0,
            "every point is in view, the picture spans {seen:?}"
        );
        let span = (seen.size().x.max(seen.size().y)) * 0.5;
        assert!(
            (span - 1.0 / MARGIN).abs() < 1e-9,
            "the cloud spans {span} of the picture on its longer axis, 1/{MARGIN} expected"
        );
        let forward = camera.orientation * -DVec3::Z;
        assert!(
            forward.dot(DVec3::Z).abs() > 0.999,
            "the cloud is seen face on (its width of 6, not its depth of 2), looking along \
             {forward}"
        );
        let extremes = Camera::extreme_points(&points, DVec3::Y, aspect);
        assert!(
            extremes.len() <= 4 * 16,
            "4 points a side, got {}",
            extremes.len()
        );
        let few = Camera::framing_points(&[extremes], DVec3::Y, aspect);
        assert!(
            (few.eye - camera.eye).length() < 1e-9 && few.orientation == camera.orientation,
            "framed on the extreme points: {few:?}, on all: {camera:?}"
        );
    }

    #[test]
    fn keys_move_the_figure_as_the_spec_says() {
        let bounds = Bounds {
            min: DVec3::new(-1.0, -2.0, -0.5),
            max: DVec3::new(1.0, 2.0, 0.5),
        };
        let start = Camera::framing(&[bounds], DVec3::Y, 1.0);
        let centre = picture_point(&start, bounds.centre(), 1.0);
        let mut right = start;
        right.translate(DVec3::X * 0.1);
        assert!(
            picture_point(&right, bounds.centre(), 1.0).x < centre.x,
            "→ moves the figure left"
        );
        let mut up = start;
        up.translate(DVec3::Y * 0.1);
        // Vulkan y grows downwards: "down in the picture" is a larger y.
        assert!(
            picture_point(&up, bounds.centre(), 1.0).y > centre.y,
            "↑ moves the figure down"
        );
        let mut closer = start;
        closer.translate(DVec3::Z * -0.1);
        let top = |c: &Camera| picture_point(c, DVec3::new(0.0, 2.0, 0.0), 1.0).y;
        assert!(top(&closer) < top(&start), "i makes the figure larger");
        let mut turned = start;
        turned.rotate(DVec3::Y, 10.0);
        let forward = turned.orientation * -DVec3::Z;
        assert!(
            (forward.dot(start.orientation * -DVec3::Z) - 10f64.to_radians().cos()).abs() < 1e-9,
            "A turns the view by 10°"
        );
    }

    #[test]
    fn up_follows_the_head() {
        let nodes = [
            DVec3::ZERO,
            DVec3::new(0.0, 0.0, 3.0),
            DVec3::new(0.0, 0.0, -2.0),
        ];
        let up = figure_up(
            &[DVec3::ZERO, DVec3::ONE],
            &nodes,
            &["Hips", "Head", "Foot"],
        );
        assert_eq!(up, DVec3::Z, "root→head points along +Z");
    }
}
