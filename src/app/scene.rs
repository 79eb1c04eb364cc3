//! Loading: the mesh and the motion read, checked against each other, and rigged. Everything
//! the viewer, the offscreen renderer and the writers need, Vulkan-free.

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::error::{Error, Result};
use crate::export::gltf::RiggedFigure;
use crate::export::outputs::{fill_mesh_file, fill_motion_file, fill_rig_files, finish_files};
use crate::fit::FitError;
use crate::io::bvh::read_bvh;
use crate::io::read_mesh;
use crate::model::character::Character;
use crate::model::mesh::ObjMesh;
use crate::model::motion::{Bvh, NodeKind};
use crate::model::skeleton::Skeleton;
use crate::rig::{rig_beside_with, rig_with, Attachment, Rig, Seams, FAR_VISIBLE};
use crate::skinning::influences::{reduce, Reduced, Reduction};
use crate::skinning::Skinning;

/// A rigged figure.
pub struct Scene {
    pub mesh: ObjMesh,
    /// What a glTF or FBX carries beyond the mesh (spec §15); `None` for an OBJ.
    pub character: Option<Character>,
    pub bvh: Bvh,
    pub skeleton: Skeleton,
    pub rig: Rig,
    /// One unit normal per vertex in the rest pose (see [`ObjMesh::vertex_normals`]).
    pub rest_normals: Vec<DVec3>,
    /// Fan-triangulated faces (0-based vertex indices).
    pub triangles: Vec<[u32; 3]>,
    /// Every mesh edge once.
    pub edges: Vec<[u32; 2]>,
    /// `--influences N` (§12): the rig's weights reduced to N joints a vertex, as the glTF
    /// export writes them, played in place of the full W; `None` plays the full W.
    pub played_influences: Option<Reduced>,
}

impl Scene {
    /// The figure as the glTF export reads it, with the joints and weights it writes.
    pub fn figure<'a>(&'a self, influences: &'a Reduced) -> RiggedFigure<'a> {
        RiggedFigure {
            mesh: &self.mesh,
            character: self.character.as_ref(),
            bvh: &self.bvh,
            skeleton: &self.skeleton,
            rest_normals: &self.rest_normals,
            triangles: &self.triangles,
            influences,
        }
    }

    /// The skinning of this figure: its rest positions and normals bound by the rig's W, or by
    /// the reduced weights of `--influences`.
    pub fn skinning(&self) -> Skinning {
        match &self.played_influences {
            None => Skinning::new(&self.mesh.positions, &self.rest_normals, &self.rig),
            Some(reduced) => {
                let bones = self.rig.bone_count;
                let weights = reduced.bone_weights(&self.rig.weights, bones);
                Skinning::from_weights(&self.mesh.positions, &self.rest_normals, &weights, bones)
            }
        }
    }

    /// The rig's weights reduced to `per_vertex` joints a vertex over this motion (§12).
    pub fn reduce_influences(&self, per_vertex: usize) -> Reduced {
        reduce(
            &self.rig,
            &self.skeleton,
            &self.bvh,
            &self.mesh.positions,
            Reduction::new(per_vertex),
        )
    }

    /// `--influences N`: from here on the scene plays the weights reduced to N joints a vertex.
    pub fn play_influences(&mut self, per_vertex: usize) {
        self.played_influences = Some(self.reduce_influences(per_vertex));
    }
}

/// Messages that are not errors: warnings and progress, on stderr unless `--quiet`.
pub struct Reporter {
    pub quiet: bool,
}

impl Reporter {
    pub fn say(&self, message: &str) {
        if !self.quiet {
            eprintln!("personviewer: {message}");
        }
    }
}

/// How a scene is made beyond its two files: `--fit` and `--weights`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Making {
    /// Fit the BVH's skeleton into the mesh first (spec §13).
    pub fit: bool,
    /// The attachment: §4 (`visible`) or §16 (`robust`).
    pub weights: Attachment,
}

/// Reads and checks both files, then rigs the mesh.
pub fn load_scene(mesh_path: &Path, motion_path: &Path, reporter: &Reporter) -> Result<Scene> {
    load_scene_checked(
        mesh_path,
        motion_path,
        reporter,
        &|_| Ok(()),
        Making::default(),
    )
}

/// [`load_scene`] with `check` run on the motion as soon as both files are read, before
/// anything else: a request the motion cannot serve (a frame past its end) is refused at
/// once, not after a rig that takes seconds on a large mesh. With `fit` (`--fit`) the skeleton
/// is fitted into the mesh and its motion retargeted before the rig (spec §13).
pub fn load_scene_checked(
    mesh_path: &Path,
    motion_path: &Path,
    reporter: &Reporter,
    check: &dyn Fn(&Bvh) -> Result<()>,
    making: Making,
) -> Result<Scene> {
    let fit = making.fit;
    // Both files at once, on both cores; a bad mesh is still reported before a bad motion.
    let (mesh, bvh) = rayon::join(|| read_mesh(mesh_path), || read_bvh(motion_path));
    let ((mesh, character), bvh) = (mesh?, bvh?);
    report_character(mesh_path, &mesh, character.as_ref(), reporter);
    check(&bvh)?;
    let bvh = if fit {
        fitted_motion(
            &mesh,
            own_skeleton(character.as_ref()),
            &bvh,
            mesh_path,
            motion_path,
            reporter,
        )?
    } else {
        bvh
    };
    let triangles = mesh.triangles();
    let skeleton = checked_skeleton(&mesh, &triangles, &bvh, motion_path, reporter, !fit)?;
    let edges = mesh.edges();
    let mut progress = |line: &str| reporter.say(line);
    let rig = match seams_of(&mesh, character.as_ref(), making.weights) {
        Some(seams) => seams.rig(&mesh, &skeleton, making.weights, &mut progress),
        None => rig_with(
            &mesh,
            &triangles,
            &edges,
            &skeleton,
            making.weights,
            &mut progress,
        ),
    }
    .map_err(naming_mesh(mesh_path))?;
    report_fallback(&rig, reporter);
    report_far_visible(&rig, reporter);
    let rest_normals = mesh.vertex_normals();
    Ok(Scene {
        mesh,
        character,
        bvh,
        skeleton,
        rig,
        rest_normals,
        triangles,
        edges,
        played_influences: None,
    })
}

/// `--write`: what [`load_scene`] does, and the seven §5 files written into `dir`; returns
/// their paths in order. Each file is laid out as soon as what it needs is known, on a core
/// that would otherwise wait: motionout.bvh while the mesh is still being read, meshout.obj
/// beside the rig. They are renamed over their targets in order at the end, after the rig,
/// so a bad input or a failed rig leaves `dir` as it was, as before (spec §5, §8). With `fit`,
/// motionout.bvh holds the fitted skeleton and the retargeted motion (spec §13), laid out once
/// the fitting is done.
pub fn write_scene_files(
    mesh_path: &Path,
    motion_path: &Path,
    dir: &Path,
    reporter: &Reporter,
    making: Making,
) -> Result<Vec<PathBuf>> {
    let fit = making.fit;
    let (mesh, motion) = rayon::join(
        || read_mesh(mesh_path),
        || {
            read_bvh(motion_path).map(|bvh| {
                let file = (!fit).then(|| fill_motion_file(dir, &bvh));
                (bvh, file)
            })
        },
    );
    let ((mesh, character), (bvh, motion_file)) = (mesh?, motion?);
    report_character(mesh_path, &mesh, character.as_ref(), reporter);
    let (bvh, motion_file) = match motion_file {
        Some(file) => (bvh, file),
        None => {
            let fitted = fitted_motion(
                &mesh,
                own_skeleton(character.as_ref()),
                &bvh,
                mesh_path,
                motion_path,
                reporter,
            )?;
            let file = fill_motion_file(dir, &fitted);
            (fitted, file)
        }
    };
    let skeleton = checked_skeleton(&mesh, &mesh.triangles(), &bvh, motion_path, reporter, !fit)?;
    // S, C, h and L are laid out beside the factorisation, W after the solves.
    let seams = seams_of(&mesh, character.as_ref(), making.weights);
    let (rigged, mesh_file) = rayon::join(
        || {
            let mut progress = |line: &str| reporter.say(line);
            let beside = |before: crate::rig::BeforeWeights<'_>| fill_rig_files(dir, &before);
            match &seams {
                Some(seams) => {
                    seams.rig_beside(&mesh, &skeleton, making.weights, &mut progress, beside)
                }
                None => rig_beside_with(&mesh, &skeleton, making.weights, &mut progress, beside),
            }
        },
        || fill_mesh_file(dir, &mesh),
    );
    let (rig, rig_files) = rigged.map_err(naming_mesh(mesh_path))?;
    report_fallback(&rig, reporter);
    report_far_visible(&rig, reporter);
    finish_files(dir, mesh_file, motion_file, rig_files, &rig)
}

/// A character's own skeleton, which `--fit` places the BVH's joints on (spec §13).
fn own_skeleton(character: Option<&Character>) -> Option<&crate::model::character::OwnSkeleton> {
    character.and_then(|c| c.skeleton.as_ref())
}

/// The points at which a glTF's or FBX's vertices are joined for the rig (spec §15), and any
/// mesh's for `--weights robust` (§16: one position, one row of weights, whatever the format);
/// an OBJ's §4 rig is computed as written.
fn seams_of(mesh: &ObjMesh, character: Option<&Character>, weights: Attachment) -> Option<Seams> {
    let join = character.is_some() || weights == Attachment::Robust;
    join.then(|| Seams::of(&mesh.positions)).flatten()
}

/// The lines of spec §15 on a character read: what it holds, and what the reader left out.
fn report_character(
    mesh_path: &Path,
    mesh: &ObjMesh,
    character: Option<&Character>,
    reporter: &Reporter,
) {
    let Some(character) = character else { return };
    reporter.say(&character_summary(mesh_path, mesh, character));
    for dropped in &character.dropped {
        reporter.say(&format!("{}: left out: {dropped}", mesh_path.display()));
    }
}

/// "hero.glb: 2 meshes, 28 374 vertices, its own skeleton of 65 joints".
pub fn character_summary(mesh_path: &Path, mesh: &ObjMesh, character: &Character) -> String {
    let plural = |n: usize, one: &str, many: &str| {
        format!("{} {}", grouped(n), if n == 1 { one } else { many })
    };
    let mut line = format!(
        "{}: {}, {}, {}, {}",
        mesh_path.display(),
        plural(character.mesh_count, "mesh", "meshes"),
        plural(mesh.vertex_count(), "vertex", "vertices"),
        plural(character.materials.len(), "material", "materials"),
        plural(character.images.len(), "image", "images"),
    );
    match &character.skeleton {
        Some(own) => line.push_str(&format!(
            ", its own skeleton of {}",
            plural(own.joints.len(), "joint", "joints")
        )),
        None => line.push_str(", no skeleton of its own"),
    }
    line
}

/// A count with thin groups of three digits, as §15's report writes it ("28 374").
fn grouped(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// `bvh` fitted into `mesh` (spec §13); a line on the reporter when it takes over a second.
/// A mesh with no inside or no person's shape is the mesh file's error, a skeleton with no
/// person's shape the motion file's.
fn fitted_motion(
    mesh: &ObjMesh,
    own: Option<&crate::model::character::OwnSkeleton>,
    bvh: &Bvh,
    mesh_path: &Path,
    motion_path: &Path,
    reporter: &Reporter,
) -> Result<Bvh> {
    let (done, wait) = std::sync::mpsc::channel::<()>();
    let fitted = std::thread::scope(|scope| {
        scope.spawn(move || {
            let second = std::time::Duration::from_secs(1);
            if wait.recv_timeout(second) == Err(std::sync::mpsc::RecvTimeoutError::Timeout) {
                reporter.say("fitting the skeleton into the mesh (spec §13)");
            }
        });
        let fitted = match own {
            Some(own) => crate::fit::fit_to_own(mesh, bvh, own),
            None => crate::fit::fit(mesh, bvh),
        };
        drop(done);
        fitted
    });
    match fitted {
        Ok(fitted) => {
            if fitted.open_neck {
                reporter.say(&format!(
                    "{}: the mesh has no head (an open neck); the skeleton's head is placed above it (spec §13)",
                    mesh_path.display()
                ));
            }
            for what in fitted.lopsided.iter().chain(&fitted.leaning) {
                reporter.say(&format!("warning: {}: {what}", mesh_path.display()));
            }
            Ok(fitted.bvh)
        }
        Err(FitError::Mesh(message)) => Err(Error::input(mesh_path, message)),
        Err(FitError::Skeleton(message)) => Err(Error::input(motion_path, message)),
    }
}

/// The skeleton of `bvh`, which must have a bone; with `warn` (a skeleton the program did not
/// fit itself), a warning when it lies outside the mesh.
fn checked_skeleton(
    mesh: &ObjMesh,
    triangles: &[[u32; 3]],
    bvh: &Bvh,
    motion_path: &Path,
    reporter: &Reporter,
    warn: bool,
) -> Result<Skeleton> {
    let skeleton = Skeleton::new(bvh);
    if skeleton.bones.is_empty() {
        let line = bvh.nodes.first().map_or(1, |n| n.line);
        return Err(Error::parse(
            motion_path,
            line,
            "expected a skeleton with at least one bone, found a single node",
        ));
    }
    if let Some(warning) = warn
        .then(|| skeleton_outside_mesh(mesh, triangles, bvh, &skeleton))
        .flatten()
    {
        reporter.say(&format!("warning: {}: {warning}", motion_path.display()));
    }
    Ok(skeleton)
}

/// A rig that cannot be solved, said of the mesh file it was solved for (spec §8's one line
/// names the file); other errors as they are.
fn naming_mesh(mesh_path: &Path) -> impl Fn(Error) -> Error + '_ {
    move |error| match error {
        Error::Rig(message) => Error::Rig(format!("{}: {message}", mesh_path.display())),
        other => other,
    }
}

/// The stderr line of §4 for pieces of the mesh that see no bone.
fn report_fallback(rig: &Rig, reporter: &Reporter) {
    if rig.fallback_components > 0 {
        reporter.say(&format!(
            "{} piece{} of the mesh ({} vertices) see{} no bone; {} weighted by the closest bones instead (spec §4)",
            rig.fallback_components,
            if rig.fallback_components == 1 { "" } else { "s" },
            rig.fallback_vertices,
            if rig.fallback_components == 1 { "s" } else { "" },
            if rig.fallback_components == 1 { "it is" } else { "they are" },
        ));
    }
}

/// The warning of spec §16 for §4's weights: vertices whose closest visible bone is much
/// farther than their closest bone (a piece hidden inside another sees its bones only across
/// the body), and the option that binds them to the bones near them.
fn report_far_visible(rig: &Rig, reporter: &Reporter) {
    let far = rig.far_visible.iter().filter(|&&f| f).count();
    if far > 0 {
        reporter.say(&format!(
            "warning: {far} vert{} can see no bone within {:.0} % of the figure's height of {} closest bone (a piece hidden by another?), so {} follow{} a bone farther away; --weights robust binds them to the bones near them (spec §16)",
            if far == 1 { "ex" } else { "ices" },
            100.0 * FAR_VISIBLE,
            if far == 1 { "its" } else { "their" },
            if far == 1 { "it" } else { "they" },
            if far == 1 { "s" } else { "" },
        ));
    }
}

/// A warning when most joints of the rest pose (End Sites not counted) lie outside the mesh:
/// the skeleton was not made for the mesh, the weights will mean little, and `--fit` would
/// place it inside (§8, §13). Inside is the fitting's interior on a coarse grid of
/// [`WARNING_CELLS`]; a mesh with no inside there is judged by its bounding box.
fn skeleton_outside_mesh(
    mesh: &ObjMesh,
    triangles: &[[u32; 3]],
    bvh: &Bvh,
    skeleton: &Skeleton,
) -> Option<String> {
    let rest = skeleton.rest_positions();
    let joints: Vec<DVec3> = bvh
        .nodes
        .iter()
        .zip(&rest)
        .filter(|(n, _)| n.kind != NodeKind::EndSite)
        .map(|(_, &p)| p)
        .collect();
    let outside = match crate::fit::interior::interior(&mesh.positions, triangles, WARNING_CELLS) {
        Ok(inside) => {
            let field = crate::fit::distance::DistanceField::new(&inside);
            joints.iter().filter(|&&p| field.sample(p) <= 0.0).count()
        }
        Err(_) => {
            let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &p in &mesh.positions {
                min = min.min(p);
                max = max.max(p);
            }
            let in_box = |p: &&DVec3| p.cmpge(min).all() && p.cmple(max).all();
            joints.len() - joints.iter().filter(in_box).count()
        }
    };
    (2 * outside > joints.len()).then(|| {
        format!(
            "{outside} of the skeleton's {} joints lie outside the mesh, so the weights will mean little; --fit places the skeleton inside the mesh (spec §13)",
            joints.len()
        )
    })
}

/// Cells along the longest side of the grid the warning of [`skeleton_outside_mesh`] sees the
/// mesh through: coarse, as it only counts joints.
const WARNING_CELLS: usize = 48;
