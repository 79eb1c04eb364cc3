#!/usr/bin/env python3
"""Speed against what a user would pick instead: Blender's automatic weights (bone
heat, `parent_set(type='ARMATURE_AUTO')`) against personviewer's whole `--write` on the same
meshes, timed side by side in one run, interleaved, several repetitions.

1. The meshes are made here from the project's default figure (assets/figure.obj): Blender's
   simple subdivision (a Subdivision Surface modifier of type SIMPLE, one level, applied) once
   (34 310 vertices) and again on the result (137 234 vertices), each exported as OBJ with
   normals (no UVs, no materials). Both tools read these same files.
2. Each repetition times, for each mesh, in turns (which tool goes first alternates):
   - ours: the whole process `personviewer MESH.obj MOTION.bvh --write --quiet --out-dir DIR`
     (read, rig, all seven §5 files written), wall time from Python around `subprocess.run`;
   - Blender's: a fresh empty scene, the OBJ and the BVH imported with bpy, both selected (the
     armature active), and `bpy.ops.object.parent_set(type='ARMATURE_AUTO')` timed alone.
3. It prints the medians, the ratio Blender / ours, and checks that Blender's weights really
   got assigned: every bone got a vertex group and how many vertices carry a weight above 0.

Import settings: OBJ with Blender's defaults (forward -Z, up Y: the file's +Y up becomes
Blender's +Z up, unit scale); BVH with `global_scale=1.0, axis_forward='-Z', axis_up='Y'` (the
importer's defaults, the same axis conversion as the OBJ), `rotate_mode='NATIVE'`, the scene's
frame rate and length left alone. The armature then lands inside the mesh at the same scale
(the default figure's Hips at height 9 of its 16.5). Bone heat uses the armature's rest pose
(the BVH's OFFSETs); Blender makes one bone per joint (21 for the figure), personviewer one
per parent-child pair (25, spec §2).

`--pair MESH.obj MOTION.bvh` (repeatable) adds other meshes to the check of Blender's weights
(parent_set once each, untimed in the table): the course meshes, where bone heat fails.

Set-up (Blender 5.0.1 as a Python module, ~400 MB; not part of `make test`):

    python3 -m venv /work/venv-bpy && /work/venv-bpy/bin/pip install bpy==5.0.1
    cargo build --release --locked
    /work/venv-bpy/bin/python scripts/blender_compare.py [--runs 5] [--work-dir DIR] \\
        [--program [NAME=]PATH ...] [--pair ../shared/data/person-small.obj ../shared/data/rundive.bvh]

Several --program (e.g. before=/tmp/old/personviewer after=target/release/personviewer) are
timed in the same turns, each into its own output folder under the work folder; the ratio is
given for each.
"""

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import bpy  # Blender as a module


def quiet_blender():
    """A fresh, empty scene (no default cube, camera or light)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)


def import_obj(path):
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path, forward_axis="NEGATIVE_Z", up_axis="Y")
    meshes = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
    if len(meshes) != 1:
        raise SystemExit(f"{path}: expected one mesh object, Blender made {len(meshes)}")
    return meshes[0]


def import_bvh(path):
    before = set(bpy.data.objects)
    bpy.ops.import_anim.bvh(
        filepath=path,
        global_scale=1.0,
        axis_forward="-Z",
        axis_up="Y",
        rotate_mode="NATIVE",
        update_scene_fps=False,
        update_scene_duration=False,
    )
    armatures = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise SystemExit(f"{path}: expected one armature, Blender made {len(armatures)}")
    return armatures[0]


def make_subdivided(source, out_dir, levels):
    """Blender's simple subdivision of `source`, applied once per level, each result exported
    as OBJ with normals; returns [(path, vertex count)] for levels 1..levels."""
    quiet_blender()
    mesh = import_obj(source)
    bpy.context.view_layer.objects.active = mesh
    made = []
    stem = os.path.splitext(os.path.basename(source))[0]
    for level in range(1, levels + 1):
        modifier = mesh.modifiers.new("simple", "SUBSURF")
        modifier.subdivision_type = "SIMPLE"
        modifier.levels = 1
        modifier.render_levels = 1
        bpy.ops.object.modifier_apply(modifier=modifier.name)
        path = os.path.join(out_dir, f"{stem}-simple{level}.obj")
        bpy.ops.object.select_all(action="DESELECT")
        mesh.select_set(True)
        bpy.ops.wm.obj_export(
            filepath=path,
            export_selected_objects=True,
            export_normals=True,
            export_uv=False,
            export_materials=False,
            forward_axis="NEGATIVE_Z",
            up_axis="Y",
        )
        made.append((path, len(mesh.data.vertices)))
    return made


def blender_auto_weights(mesh_path, motion_path):
    """Imports both files into an empty scene and runs parent_set(ARMATURE_AUTO); returns the
    seconds parent_set took, the number of bones, of vertex groups, of vertices with a weight
    above 0 and of vertices."""
    quiet_blender()
    mesh = import_obj(mesh_path)
    armature = import_bvh(motion_path)
    bpy.ops.object.select_all(action="DESELECT")
    mesh.select_set(True)
    armature.select_set(True)
    bpy.context.view_layer.objects.active = armature
    started = time.perf_counter()
    result = bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    seconds = time.perf_counter() - started
    if result != {"FINISHED"}:
        raise SystemExit(f"parent_set on {mesh_path} returned {result}")
    weighted = sum(1 for v in mesh.data.vertices if any(g.weight > 0 for g in v.groups))
    return seconds, len(armature.data.bones), len(mesh.vertex_groups), weighted, len(mesh.data.vertices)


# Our process is started and timed by a small helper process (a plain Python, started before
# Blender loads a mesh), not by this process, which holds Blender and its meshes.
TIMER = """
import subprocess, sys, time
for line in sys.stdin:
    args = line.rstrip("\\n").split("\\t")
    started = time.perf_counter()
    done = subprocess.run(args, capture_output=True, text=True)
    seconds = time.perf_counter() - started
    print(f"{done.returncode}\\t{seconds}\\t{done.stderr.strip()!r}", flush=True)
"""
timer = None


def ours(program, mesh_path, motion_path, out_dir):
    """The wall time of `program MESH MOTION --write --quiet --out-dir DIR`, in seconds."""
    # Let Blender's worker threads go to sleep first (they spin a while after an operator).
    time.sleep(SETTLE_SECONDS)
    args = [program, mesh_path, motion_path, "--write", "--quiet", "--out-dir", out_dir]
    timer.stdin.write("\t".join(args) + "\n")
    timer.stdin.flush()
    status, seconds, stderr = timer.stdout.readline().rstrip("\n").split("\t", 2)
    if status != "0":
        raise SystemExit(f"{program} failed on {mesh_path}: {stderr}")
    return float(seconds)


SETTLE_SECONDS = 0.5


def load_average():
    try:
        with open("/proc/loadavg", encoding="ascii") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "?"


def main():
    global timer
    timer = subprocess.Popen([sys.executable, "-c", TIMER], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--program", action="append", metavar="[NAME=]PATH",
                        help="personviewer to time (repeatable, each timed in the same turns; "
                             "default target/release/personviewer)")
    parser.add_argument("--mesh", default=os.path.join(root, "assets/figure.obj"))
    parser.add_argument("--motion", default=os.path.join(root, "assets/figure.bvh"))
    parser.add_argument("--runs", type=int, default=5, help="repetitions per mesh (default 5)")
    parser.add_argument("--levels", type=int, default=2, help="subdivisions (default 2)")
    parser.add_argument("--work-dir", help="where the meshes go (default: a temporary directory)")
    parser.add_argument("--out-root", help="where our --out-dir folders go (default: the work folder)")
    parser.add_argument("--pair", nargs=2, action="append", default=[], metavar=("MESH", "MOTION"),
                        help="also check Blender's weights on this mesh and motion (repeatable)")
    args = parser.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else None)
    programs = []
    for given in args.program or [os.path.join(root, "target/release/personviewer")]:
        name, _, path = given.rpartition("=") if "=" in given else ("", "", given)
        if not os.access(path, os.X_OK):
            raise SystemExit(f"{path}: not built (cargo build --release --locked)")
        programs.append((name or os.path.basename(path), path))

    work = args.work_dir or tempfile.mkdtemp(prefix="personviewer-blender-")
    os.makedirs(work, exist_ok=True)
    print(f"# {time.strftime('%Y-%m-%d %H:%M:%S %Z')}, Blender {bpy.app.version_string}, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {load_average()}")
    meshes = make_subdivided(args.mesh, work, args.levels)
    for path, count in meshes:
        print(f"# {os.path.basename(path)}: {count} vertices (Blender's simple subdivision)")

    names = [name for name, _ in programs]
    times = {path: {who: [] for who in names + ["blender"]} for path, _ in meshes}
    checks = {}
    for run in range(args.runs):
        for path, _ in meshes:
            stem = os.path.splitext(os.path.basename(path))[0]
            # Alternate which goes first, so a drift of the machine reaches all alike.
            order = names + ["blender"] if run % 2 == 0 else ["blender"] + names[::-1]
            for who in order:
                if who == "blender":
                    seconds, bones, groups, weighted, vertices = blender_auto_weights(path, args.motion)
                    times[path]["blender"].append(seconds)
                    checks[path] = (bones, groups, weighted, vertices)
                else:
                    out_dir = os.path.join(args.out_root or work, f"out-{stem}-{names.index(who)}")
                    os.makedirs(out_dir, exist_ok=True)
                    program = dict(programs)[who]
                    times[path][who].append(ours(program, path, args.motion, out_dir))
            t = times[path]
            ours_now = ", ".join(f"{who} {t[who][-1]:.3f} s" for who in names)
            print(f"#   run {run + 1} {stem}: {ours_now}, Blender {t['blender'][-1]:.3f} s "
                  f"(load {load_average()})", flush=True)

    print()
    print("| mesh | vertices | runs | Blender: `parent_set` ARMATURE_AUTO (median s) | ours | `--write`, whole process (median s) | Blender / ours | Blender's weights |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for path, count in meshes:
        b = statistics.median(times[path]["blender"])
        bones, groups, weighted, vertices = checks[path]
        for who in names:
            o = statistics.median(times[path][who])
            print(f"| {os.path.basename(path)} | {count} | {args.runs} | {b:.3f} "
                  f"(min {min(times[path]['blender']):.3f}) | {who} | {o:.3f} (min {min(times[path][who]):.3f}) "
                  f"| **{b / o:.1f}×** | {groups} groups for {bones} bones, {weighted} of {vertices} vertices weighted |")
    for mesh_path, motion_path in args.pair:
        seconds, bones, groups, weighted, vertices = blender_auto_weights(mesh_path, motion_path)
        print(f"\n{os.path.basename(mesh_path)} + {os.path.basename(motion_path)}: parent_set {seconds:.3f} s, "
              f"{groups} groups for {bones} bones, {weighted} of {vertices} vertices weighted")
    print(f"\n# load at the end {load_average()}; files in {work}")
    if not args.work_dir:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
