//! Checks of the weight and visibility pictures of spec §11, shared by the default figure's
//! tests (`tests/weights_view.rs`) and the course data's (`tests/course/weights.rs`): what a
//! vertex should look like is worked out here from the rig and the geometry, and compared with
//! the pixels where the vertex lands, projected with the camera `--render` uses.
//!
//! The parent module must also hold `picture` (tests/picture/mod.rs).
#![allow(dead_code)] // each test file uses its own subset

use std::path::Path;

use glam::{DVec2, DVec3, Vec4};
use personviewer::app::camera::Camera;
use personviewer::app::colour_bar::ColourBar;
use personviewer::app::colouring::{viridis, FALLBACK_PIECE, SEES_NO_BONE, SEES_ONLY_FAR_BONES};
use personviewer::app::headless::initial_camera;
use personviewer::app::pose::Poser;
use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::rig::closest_point_on_segment;

use super::picture::{run_ok, Picture};

/// Reads and rigs a figure in this process, as the program does.
pub fn load(mesh: &str, motion: &str) -> Scene {
    load_scene(
        Path::new(mesh),
        Path::new(motion),
        &Reporter { quiet: true },
    )
    .unwrap_or_else(|e| panic!("{mesh} and {motion} should load: {e}"))
}

/// Runs `--render` (with `--validate`, which must report nothing) and reads the picture.
pub fn render(mesh: &str, motion: &str, file: &Path, extra: &[&str]) -> Picture {
    let file_text = file.to_str().expect("UTF-8 scratch path");
    let mut args = vec![mesh, motion, "--render", file_text, "--validate", "--quiet"];
    args.extend(extra);
    run_ok(&args);
    Picture::read(file)
}

/// The rest pose seen by `--render`'s camera in a picture of `size`.
pub struct Projection {
    pub camera: Camera,
    pub size: (u32, u32),
    matrix: glam::Mat4,
}

impl Projection {
    pub fn of(scene: &Scene, size: (u32, u32)) -> Projection {
        let camera = initial_camera(scene, &Poser::new(scene), size);
        Projection {
            camera,
            size,
            // The very matrix the shaders get (f32).
            matrix: camera.view_projection(size.0, size.1),
        }
    }

    /// Where `p` lands in the picture, in pixels (x right, y down; pixel (i, j) covers
    /// i..i+1, j..j+1), or `None` behind the eye.
    pub fn project(&self, p: DVec3) -> Option<DVec2> {
        let clip = self.matrix * Vec4::new(p.x as f32, p.y as f32, p.z as f32, 1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let (x, y) = (f64::from(clip.x / clip.w), f64::from(clip.y / clip.w));
        Some(DVec2::new(
            (x + 1.0) * 0.5 * f64::from(self.size.0),
            (y + 1.0) * 0.5 * f64::from(self.size.1),
        ))
    }

    /// The pixel `p` lands in, if inside the picture.
    pub fn pixel_of(&self, p: DVec3) -> Option<(usize, usize)> {
        let q = self.project(p)?;
        let inside = q.x >= 0.0
            && q.y >= 0.0
            && q.x < f64::from(self.size.0)
            && q.y < f64::from(self.size.1);
        inside.then_some((q.x as usize, q.y as usize))
    }

    /// Whether mesh vertex `vertex` of the rest pose is in sight of the eye: no triangle that
    /// does not contain it crosses the segment from the eye to it (a little short of it).
    pub fn sees(&self, scene: &Scene, vertex: usize) -> bool {
        let eye = self.camera.eye;
        let p = scene.mesh.positions[vertex];
        scene.triangles.iter().all(|t| {
            t.contains(&(vertex as u32)) || {
                let [a, b, c] = t.map(|k| scene.mesh.positions[k as usize]);
                !segment_hits_triangle(eye, p, a, b, c)
            }
        })
    }
}

/// Möller–Trumbore: the segment from `from` to `to` crosses triangle abc before the last
/// 0.1% of its length.
fn segment_hits_triangle(from: DVec3, to: DVec3, a: DVec3, b: DVec3, c: DVec3) -> bool {
    let direction = to - from;
    let (e1, e2) = (b - a, c - a);
    let h = direction.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-14 {
        return false;
    }
    let s = from - a;
    let u = s.dot(h) / det;
    let q = s.cross(e1);
    let v = direction.dot(q) / det;
    let t = e2.dot(q) / det;
    (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && t > 1e-9 && t < 0.999
}

/// The distance from `p` to the segment `a`–`b` in the picture.
pub fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// The distance from `p` to the triangle abc in the picture (0 inside).
pub fn distance_to_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let side = |u: DVec2, v: DVec2| (v - u).perp_dot(p - u);
    let (d1, d2, d3) = (side(a, b), side(b, c), side(c, a));
    let inside = (d1 >= 0.0 && d2 >= 0.0 && d3 >= 0.0) || (d1 <= 0.0 && d2 <= 0.0 && d3 <= 0.0);
    if inside {
        0.0
    } else {
        distance_to_segment(p, a, b)
            .min(distance_to_segment(p, b, c))
            .min(distance_to_segment(p, c, a))
    }
}

/// The 0-based bone that starts at the node named `parent` (the forearm starts at the elbow,
/// the node LeftForeArm; `--bone` names a bone by the node it ends at, LeftHand).
pub fn bone_from(scene: &Scene, parent: &str) -> usize {
    let starts: Vec<usize> = (0..scene.skeleton.bones.len())
        .filter(|&b| scene.bvh.nodes[scene.skeleton.bones[b].parent].name == parent)
        .collect();
    assert_eq!(
        starts.len(),
        1,
        "expected one bone from the node {parent}, found bones {starts:?}"
    );
    starts[0]
}

/// The name `--bone` takes for `bone`: the node it ends at.
pub fn bone_name(scene: &Scene, bone: usize) -> String {
    scene.bvh.nodes[scene.skeleton.bones[bone].child]
        .name
        .clone()
}

/// Vertices that lie along the middle of `bone`, by geometry alone: `bone` is their one
/// closest bone (S), and their closest point on it is in its middle half.
pub fn vertices_along(scene: &Scene, bone: usize) -> Vec<usize> {
    let b = scene.skeleton.bones[bone];
    let length2 = (b.tail - b.head).length_squared();
    (0..scene.mesh.positions.len())
        .filter(|&i| scene.rig.closest.row(i) == [bone as u32])
        .filter(|&i| {
            let q = closest_point_on_segment(scene.mesh.positions[i], b.head, b.tail);
            let t = (q - b.head).dot(b.tail - b.head) / length2;
            (0.25..=0.75).contains(&t)
        })
        .collect()
}

/// The weight a lit or flat pixel of the weight view shows: the point of the ramp whose
/// colour points the same way (lighting scales a colour, it does not turn it), or `None` for a
/// pixel too dark to tell.
pub fn ramp_value(pixel: [u8; 3]) -> Option<f64> {
    let brightest = pixel.iter().copied().max().unwrap_or(0);
    if brightest < 20 {
        return None;
    }
    let unit = |c: [u8; 3]| {
        let v = DVec3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]));
        v / v.length()
    };
    let seen = unit(pixel);
    (0..=1000)
        .map(|k| f64::from(k) / 1000.0)
        .map(|t| (t, seen.dot(unit(viridis(t)))))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(t, _)| t)
}

/// What the pixels of the weight picture show at the vertices in `vertices` that the eye
/// sees, away from the selected bone's line drawn over them (three pixels wide) and from the
/// colour bar: each vertex's weight (the skinning's) and the weight its pixel shows.
pub fn weights_seen(
    scene: &Scene,
    projection: &Projection,
    picture: &Picture,
    selected: usize,
    vertices: &[usize],
) -> Vec<(usize, f64, f64)> {
    let poser = Poser::new(scene);
    let skinning = poser.skinning();
    let bone = scene.skeleton.bones[selected];
    let line = (
        projection
            .project(bone.head)
            .expect("the bone is in front of the eye"),
        projection
            .project(bone.tail)
            .expect("the bone is in front of the eye"),
    );
    let bar = ColourBar::layout(projection.size).map(|b| b.extent);
    let mut seen = Vec::new();
    for &i in vertices {
        let p = scene.mesh.positions[i];
        let Some((x, y)) = projection.pixel_of(p) else {
            continue;
        };
        let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        let near_line = distance_to_segment(centre, line.0, line.1) < 2.5;
        let in_bar = bar.is_some_and(|(x0, y0, x1, y1)| x >= x0 && x < x1 && y >= y0 && y < y1);
        if near_line || in_bar || !projection.sees(scene, i) {
            continue;
        }
        let Some(shown) = ramp_value(picture.pixel(x, y)) else {
            continue;
        };
        let weight = skinning
            .influences_of(i)
            .find(|&(b, _)| b == selected)
            .map_or(0.0, |(_, w)| w);
        seen.push((i, weight, shown));
    }
    seen
}

/// The forearm checks of §11 on one figure: pictures of the rest pose for the left and the
/// right forearm; on the bone's own forearm the pixels are near the top of the ramp, on the
/// other near the bottom, and each agrees with its vertex's weight. Drawn solid (lit) with one
/// sample per pixel at `size`.
pub fn check_forearm_pictures(mesh: &str, motion: &str, dir: &Path, size: (u32, u32)) {
    let scene = load(mesh, motion);
    let size_text = format!("{}x{}", size.0, size.1);
    let projection = Projection::of(&scene, size);
    let left = bone_from(&scene, "LeftForeArm");
    let right = bone_from(&scene, "RightForeArm");
    for (own, other, side) in [(left, right, "left"), (right, left, "right")] {
        let name = bone_name(&scene, own);
        let file = dir.join(format!("weights-{side}-forearm.png"));
        let picture = render(
            mesh,
            motion,
            &file,
            &[
                "--show",
                "weights",
                "--bone",
                &name,
                "--size",
                &size_text,
                "--samples",
                "1",
            ],
        );
        let on_own = weights_seen(
            &scene,
            &projection,
            &picture,
            own,
            &vertices_along(&scene, own),
        );
        let on_other = weights_seen(
            &scene,
            &projection,
            &picture,
            own,
            &vertices_along(&scene, other),
        );
        let what = format!("{mesh}, --bone {name} ({side} forearm), {}", file.display());
        assert!(
            on_own.len() >= 6 && on_other.len() >= 6,
            "{what}: expected at least 6 forearm vertices in sight on each side, found {} and {}",
            on_own.len(),
            on_other.len()
        );
        for &(i, _, shown) in &on_own {
            assert!(
                shown >= 0.75,
                "{what}: vertex {} on the bone's own forearm should be near the top of the ramp, shows {shown:.2}",
                i + 1
            );
        }
        for &(i, _, shown) in &on_other {
            assert!(
                shown <= 0.1,
                "{what}: vertex {} on the other forearm should be near the bottom of the ramp, shows {shown:.2}",
                i + 1
            );
        }
        for &(i, weight, shown) in on_own.iter().chain(&on_other) {
            assert!(
                (weight - shown).abs() <= 0.12,
                "{what}: vertex {} has the weight {weight:.3}, its pixel shows {shown:.3}",
                i + 1
            );
        }
    }
}

/// The class a vertex has in the visibility view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    SeesABone,
    SeesNoBone,
    Fallback,
    /// Sees a bone, but none within 10 % of the height beyond its closest (spec §16).
    SeesOnlyFarBones,
}

/// The classes the visibility view gives a colour of their own.
pub const COLOURED: [Class; 3] = [Class::SeesNoBone, Class::Fallback, Class::SeesOnlyFarBones];

pub fn class_of(scene: &Scene, i: usize) -> Class {
    if scene.rig.fallback[i] {
        Class::Fallback
    } else if scene.rig.heat[i] == 0.0 {
        Class::SeesNoBone
    } else if scene.rig.far_visible[i] {
        Class::SeesOnlyFarBones
    } else {
        Class::SeesABone
    }
}

/// The hue of a colour, in degrees (0..360).
fn hue([r, g, b]: [u8; 3]) -> f64 {
    let [r, g, b] = [r, g, b].map(f64::from);
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    let d = max - min;
    if d == 0.0 {
        return 0.0;
    }
    let h = if max == r {
        (g - b) / d
    } else if max == g {
        2.0 + (b - r) / d
    } else {
        4.0 + (r - g) / d
    };
    (h * 60.0).rem_euclid(360.0)
}

/// The class a pixel's colour says (grey and black: [`Class::SeesABone`]; a grey is exact
/// within rounding). Lighting scales a colour, dark or bright, and interpolation towards grey
/// keeps its hue: the class whose colour's hue is nearest (orange 41°, sky blue 202°, reddish
/// purple 327°).
pub fn class_shown(pixel: [u8; 3]) -> Class {
    let [r, g, b] = pixel.map(i32::from);
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    if max - min < 4 || f64::from(max - min) < 0.15 * f64::from(max) {
        return Class::SeesABone;
    }
    let h = hue(pixel);
    let apart = |c: [u8; 3]| {
        let d = (h - hue(c)).abs();
        d.min(360.0 - d)
    };
    [
        (Class::SeesNoBone, SEES_NO_BONE),
        (Class::Fallback, FALLBACK_PIECE),
        (Class::SeesOnlyFarBones, SEES_ONLY_FAR_BONES),
    ]
    .into_iter()
    .min_by(|a, b| apart(a.1).total_cmp(&apart(b.1)))
    .map_or(Class::SeesABone, |(class, _)| class)
}

/// What one visibility picture showed of one class: how many of its vertices are in sight,
/// and which of those show the class's colour within a pixel.
#[derive(Clone, Debug)]
pub struct Seen {
    pub mode: &'static str,
    pub class: Class,
    pub in_sight: usize,
    pub shown: Vec<usize>,
}

/// The visibility checks of §11 on `scene` (read from `mesh` and `motion`), in the solid and
/// the wire picture of the rest pose: every coloured pixel lies on (within 1.5 pixels of) a
/// triangle — an edge, in the wire frame — that has a vertex of that colour's class, and in
/// the solid picture every such vertex in sight (nothing in front of it) shows its colour (or,
/// beside a vertex of another coloured class, the blend of the two).
/// Returns what each picture showed of each class, for the caller's own checks (in the wire
/// frame lines nearer the eye may cover a vertex).
pub fn check_visibility_pictures(
    scene: &Scene,
    mesh: &str,
    motion: &str,
    dir: &Path,
    size: (u32, u32),
) -> Vec<Seen> {
    let v = scene.mesh.positions.len();
    let classes: Vec<Class> = (0..v).map(|i| class_of(scene, i)).collect();
    let coloured_vertices = classes.iter().filter(|&&c| c != Class::SeesABone).count();
    let projection = Projection::of(scene, size);
    let projected: Vec<Option<DVec2>> = scene
        .mesh
        .positions
        .iter()
        .map(|&p| projection.project(p))
        .collect();
    // The triangles of each vertex, and (worked out once, when first asked) whether the eye
    // sees each vertex.
    let mut incident: Vec<Vec<usize>> = vec![Vec::new(); v];
    for (t, triangle) in scene.triangles.iter().enumerate() {
        for &k in triangle {
            incident[k as usize].push(t);
        }
    }
    let in_sight_cache: Vec<std::cell::Cell<Option<bool>>> = vec![Default::default(); v];
    let sees = |k: usize| match in_sight_cache[k].get() {
        Some(answer) => answer,
        None => {
            let answer = projection.sees(scene, k);
            in_sight_cache[k].set(Some(answer));
            answer
        }
    };
    let size_text = format!("{}x{}", size.0, size.1);
    let mut seen = Vec::new();
    for mode in ["solid", "wire"] {
        let file = dir.join(format!("visibility-{mode}.png"));
        let picture = render(
            mesh,
            motion,
            &file,
            &[
                "--show",
                "visibility",
                "--mode",
                mode,
                "--size",
                &size_text,
                "--samples",
                "1",
            ],
        );
        let what = format!(
            "{mesh}, --show visibility --mode {mode}, {}",
            file.display()
        );
        // The shapes that may carry each class's colour: triangles (solid) or edges (wire)
        // with a vertex of that class, in the picture.
        let shapes: Vec<(Class, Vec<DVec2>)> = if mode == "solid" {
            scene
                .triangles
                .iter()
                .flat_map(|t| {
                    let corners: Option<Vec<DVec2>> =
                        t.iter().map(|&k| projected[k as usize]).collect();
                    let corners = corners.unwrap_or_default();
                    let mut found = Vec::new();
                    for class in COLOURED {
                        if t.iter().any(|&k| classes[k as usize] == class) && corners.len() == 3 {
                            found.push((class, corners.clone()));
                        }
                    }
                    found
                })
                .collect()
        } else {
            scene
                .edges
                .iter()
                .flat_map(|e| {
                    let ends: Option<Vec<DVec2>> =
                        e.iter().map(|&k| projected[k as usize]).collect();
                    let ends = ends.unwrap_or_default();
                    let mut found = Vec::new();
                    for class in COLOURED {
                        if e.iter().any(|&k| classes[k as usize] == class) && ends.len() == 2 {
                            found.push((class, ends.clone()));
                        }
                    }
                    found
                })
                .collect()
        };
        let near_a_shape = |class: Class, p: DVec2| {
            shapes
                .iter()
                .filter(|(c, _)| *c == class)
                .any(|(_, s)| match s.as_slice() {
                    [a, b, c] => distance_to_triangle(p, *a, *b, *c) <= 1.5,
                    [a, b] => distance_to_segment(p, *a, *b) <= 1.5,
                    _ => false,
                })
        };
        let mut coloured = 0;
        for y in 0..picture.height {
            for x in 0..picture.width {
                let class = class_shown(picture.pixel(x, y));
                if class == Class::SeesABone {
                    continue;
                }
                coloured += 1;
                let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                assert!(
                    near_a_shape(class, centre),
                    "{what}: pixel ({x},{y}) is {:?}, the colour of {class:?}, but no {} with such a vertex is there",
                    picture.pixel(x, y),
                    if mode == "solid" { "triangle" } else { "edge" }
                );
            }
        }
        // Every vertex of a coloured class that the eye sees shows its class: in the solid
        // picture, next to the vertex inside one of its triangles that is in sight; in the
        // wire frame, within a pixel of the vertex (lines nearer the eye may cover it: the
        // caller says how many must show).
        for class in COLOURED {
            let mut in_sight = 0;
            let mut shown = Vec::new();
            // (vertex number, pixel, its colour) of those that do not show it.
            let mut missing = Vec::new();
            for i in (0..v).filter(|&i| classes[i] == class) {
                let Some((x, y)) = projection.pixel_of(scene.mesh.positions[i]) else {
                    continue;
                };
                if mode == "solid" {
                    // The pixel nearest the vertex (within 3 pixels) whose centre lies at least
                    // 0.75 pixels inside one of the vertex's triangles that is in sight as a
                    // whole (a sliver seen edge-on may have none), so that its colour is
                    // mostly the vertex's own.
                    let q = projected[i].expect("projected above");
                    let triangles: Vec<[DVec2; 3]> = incident[i]
                        .iter()
                        .filter_map(|&t| {
                            let corners = scene.triangles[t].map(|k| k as usize);
                            if !corners.iter().all(|&k| sees(k)) {
                                return None;
                            }
                            match corners.map(|k| projected[k]) {
                                [Some(a), Some(b), Some(c)] => Some([a, b, c]),
                                _ => None,
                            }
                        })
                        .collect();
                    let well_inside = |centre: DVec2| {
                        triangles.iter().any(|&[a, b, c]| {
                            distance_to_triangle(centre, a, b, c) == 0.0
                                && distance_to_segment(centre, a, b)
                                    .min(distance_to_segment(centre, b, c))
                                    .min(distance_to_segment(centre, c, a))
                                    >= 0.75
                        })
                    };
                    let inner = (-3..=3)
                        .flat_map(|dy| (-3..=3).map(move |dx| (x as i64 + dx, y as i64 + dy)))
                        .filter(|&(px, py)| {
                            px >= 0
                                && py >= 0
                                && (px as usize) < picture.width
                                && (py as usize) < picture.height
                        })
                        .map(|(px, py)| (px as usize, py as usize))
                        .filter(|&(px, py)| {
                            let centre = DVec2::new(px as f64 + 0.5, py as f64 + 0.5);
                            centre.distance(q) <= 3.0 && well_inside(centre)
                        })
                        .min_by(|a, b| {
                            let d = |p: &(usize, usize)| {
                                DVec2::new(p.0 as f64 + 0.5, p.1 as f64 + 0.5).distance(q)
                            };
                            d(a).total_cmp(&d(b))
                        });
                    let Some((px, py)) = inner else {
                        continue;
                    };
                    in_sight += 1;
                    // A pixel inside a triangle blends its corners' colours: where another
                    // corner has another class's colour (orange beside reddish purple), the
                    // blend may read as that class.
                    let pixel_class = class_shown(picture.pixel(px, py));
                    let blended = pixel_class != Class::SeesABone
                        && incident[i].iter().any(|&t| {
                            scene.triangles[t]
                                .iter()
                                .any(|&k| classes[k as usize] == pixel_class)
                        });
                    if pixel_class == class || blended {
                        shown.push(i);
                    } else {
                        missing.push((i + 1, (px, py), picture.pixel(px, py)));
                    }
                    continue;
                }
                in_sight += 1;
                let mut around =
                    (x.saturating_sub(1)..=(x + 1).min(picture.width - 1)).flat_map(|px| {
                        (y.saturating_sub(1)..=(y + 1).min(picture.height - 1))
                            .map(move |py| (px, py))
                    });
                if around.any(|(px, py)| class_shown(picture.pixel(px, py)) == class) {
                    shown.push(i);
                }
            }
            if mode == "solid" {
                assert_eq!(
                    shown.len(),
                    in_sight,
                    "{what}: every {class:?} vertex in sight shows its colour ({}); these do not \
                     (vertex, pixel, colour): {missing:?}",
                    describe_colour(class)
                );
            }
            seen.push(Seen {
                mode,
                class,
                in_sight,
                shown,
            });
        }
        assert!(
            coloured > 0 || coloured_vertices == 0,
            "{what}: {coloured_vertices} vertices see no bone, but no pixel is coloured"
        );
    }
    seen
}

fn describe_colour(class: Class) -> String {
    match class {
        Class::SeesNoBone => format!("orange {SEES_NO_BONE:?}"),
        Class::Fallback => format!("sky blue {FALLBACK_PIECE:?}"),
        Class::SeesOnlyFarBones => format!("reddish purple {SEES_ONLY_FAR_BONES:?}"),
        Class::SeesABone => "grey".into(),
    }
}

/// A closed box of 8 vertices (each with its own normal, pointing out of the corner) centred
/// at `centre` with half sizes `half`, as OBJ lines after `before` vertices and normals.
pub fn box_obj(centre: [f64; 3], half: [f64; 3], before: usize) -> String {
    let mut text = String::new();
    for k in 0..8 {
        let sign = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
        let s = [sign(1), sign(2), sign(4)];
        text.push_str(&format!(
            "v {} {} {}\n",
            centre[0] + s[0] * half[0],
            centre[1] + s[1] * half[1],
            centre[2] + s[2] * half[2]
        ));
        let n = 1.0 / 3f64.sqrt();
        text.push_str(&format!("vn {} {} {}\n", s[0] * n, s[1] * n, s[2] * n));
    }
    // Corner k has x from bit 1, y from bit 2, z from bit 4; two triangles per side, outward.
    let faces = [
        [0, 2, 3],
        [0, 3, 1], // z−
        [4, 5, 7],
        [4, 7, 6], // z+
        [0, 1, 5],
        [0, 5, 4], // y−
        [2, 6, 7],
        [2, 7, 3], // y+
        [0, 4, 6],
        [0, 6, 2], // x−
        [1, 3, 7],
        [1, 7, 5], // x+
    ];
    for f in faces {
        let [a, b, c] = f.map(|k| k + before + 1);
        text.push_str(&format!("f {a}//{a} {b}//{b} {c}//{c}\n"));
    }
    text
}

/// The default figure with two boxes in front of it: one that floats outside the body (the
/// closed body hides every bone from it: a piece that takes the §4 fallback) and one that
/// sticks half out of the belly (its corners outside the body see no bone, those inside do).
pub fn figure_with_boxes(dir: &Path) -> String {
    let figure = std::fs::read_to_string(super::picture::FIGURE_MESH)
        .expect("the default figure is readable");
    let before = figure.lines().filter(|l| l.starts_with("v ")).count();
    assert_eq!(
        before,
        figure.lines().filter(|l| l.starts_with("vn ")).count(),
        "the default figure has one normal per vertex, numbered alike"
    );
    // The chest's front is at z ≈ 1.08 at y = 11.5, the belly's at z ≈ 1.01 at y = 9.5.
    let blind = box_obj([0.0, 11.5, 2.2], [0.3, 0.3, 0.3], before);
    let half_out = box_obj([0.0, 9.5, 1.0], [0.3, 0.3, 0.45], before + 8);
    let path = dir.join("figure-with-boxes.obj");
    std::fs::write(&path, format!("{figure}{blind}{half_out}")).expect("write the test mesh");
    path.to_str().expect("UTF-8 scratch path").to_string()
}
