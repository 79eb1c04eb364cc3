#!/usr/bin/env python3
"""Checks personviewer's glTF export (spec §12) in Blender: exports the figure with `--gltf`
(the default 4 joints a vertex, or `--influences N`), imports the .glb with Blender's own glTF
importer (the `bpy` module, Blender as a Python package; it reads every JOINTS_n/WEIGHTS_n
set), sets frame k, reads the mesh as Blender evaluates it (armature deformation applied,
through the depsgraph), and compares it with `personviewer --pose-out --frame k --skin linear
--influences N` of the same frame (N as exported: what the program plays is what Blender
shows, within --tolerance, default 1e-4 of the height) and with the full weights (`--pose-out`
without `--influences`: reported). Besides the frames asked for it checks the frame that
`--gltf` names as the reduction's largest difference. Exits 1 when a frame is over the
tolerance. With --render it also renders one frame with Cycles on the CPU.

Blender's importer turns glTF's +Y up into Blender's +Z up: a glTF point (x, y, z) becomes
(x, -z, y); the comparison turns it back. Keys are compared where Blender put them: the frame
of key k is read from the imported action (the scene's fps is first set to 1 / Frame Time, so
they fall on whole frames, but the read-back makes that not matter).

Not part of `make test` (bpy is ~400 MB). Set-up and use, from the repository root:

    python3 -m venv /work/bpy-venv && /work/bpy-venv/bin/pip install bpy
    cargo build --release
    /work/bpy-venv/bin/python scripts/blender_gltf_check.py assets/figure.obj assets/figure.bvh \\
        --frames 0,50,100 [--influences 8] [--render-frame 50 --render /tmp/blender.png]
"""

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile

import bpy  # noqa: E402  (Blender as a module)
from mathutils import Vector  # noqa: E402


def read_obj_positions(path):
    """The `v` lines of an OBJ file, in order."""
    positions = []
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("v "):
                x, y, z = line.split()[1:4]
                positions.append((float(x), float(y), float(z)))
    return positions


def frame_time_of(bvh_path):
    with open(bvh_path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.strip().lower().startswith("frame time:"):
                return float(line.split(":", 1)[1])
    raise SystemExit(f"{bvh_path}: no 'Frame Time:' line")


def figure_height(positions):
    return max(max(p[c] for p in positions) - min(p[c] for p in positions) for c in range(3))


def run(program, *args, quiet=True):
    result = subprocess.run([program, *args, *(["--quiet"] if quiet else [])],
                            capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"{program} {' '.join(args)} failed: {result.stderr.strip()}")
    return result.stdout


def largest_difference(ours, theirs):
    """(distance, 0-based vertex) of the largest distance between two position lists."""
    return max((math.dist(a, b), i) for i, (a, b) in enumerate(zip(ours, theirs)))


def posed(program, mesh, motion, work, frame, influences):
    """`--pose-out --frame FRAME --skin linear [--influences N]`'s positions."""
    tag = f"n{influences}" if influences else "full"
    pose = os.path.join(work, f"pose-{frame}-{tag}.obj")
    more = ["--influences", str(influences)] if influences else []
    run(program, mesh, motion, "--pose-out", pose, "--frame", str(frame), "--skin", "linear", *more)
    return read_obj_positions(pose)


def import_glb(path, frame_time):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    fps = max(1, round(1.0 / frame_time))
    scene.render.fps = fps
    scene.render.fps_base = fps * frame_time  # fps / fps_base = 1 / Frame Time
    bpy.ops.import_scene.gltf(filepath=path)
    # The skinned mesh (Blender also makes a bone-shape sphere, in no scene collection's use).
    meshes = [o for o in scene.objects
              if o.type == "MESH" and any(m.type == "ARMATURE" for m in o.modifiers)]
    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    if len(meshes) != 1 or len(armatures) != 1:
        raise SystemExit(f"expected one mesh and one armature, found {len(meshes)} and {len(armatures)}")
    return scene, meshes[0], armatures[0]


def key_frames(armature):
    """The Blender frame of each key of the imported animation, in key order."""
    action = armature.animation_data.action if armature.animation_data else None
    if action is None:
        raise SystemExit("the armature has no animation")
    curves = []
    # Blender 5 keeps f-curves in layered actions (layers → strips → channel bags).
    for layer in getattr(action, "layers", []):
        for strip in layer.strips:
            for bag in strip.channelbags:
                curves.extend(bag.fcurves)
    if not curves:
        curves = list(action.fcurves)
    longest = max(curves, key=lambda c: len(c.keyframe_points))
    return [k.co.x for k in longest.keyframe_points]


def evaluated_positions(scene, mesh_object, frame):
    whole = math.floor(frame)
    scene.frame_set(whole, subframe=frame - whole)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = mesh_object.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    world = evaluated.matrix_world
    # Blender (X, Y, Z) = glTF (x, -z, y): back to glTF's (and the OBJ's) axes.
    positions = []
    for v in mesh.vertices:
        p = world @ v.co
        positions.append((p.x, p.z, -p.y))
    evaluated.to_mesh_clear()
    return positions


def render(scene, mesh_object, frame, out_path, size, view_degrees):
    whole = math.floor(frame)
    scene.frame_set(whole, subframe=frame - whole)
    # A level camera looking at the posed figure's box from the horizontal direction
    # view_degrees (about glTF's +Y up, from +Z towards +X; Blender's (sin, -cos, 0)), far
    # enough that the box's bounding sphere fits; a sun from the camera's side; a dark world.
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = mesh_object.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    points = [evaluated.matrix_world @ v.co for v in mesh.vertices]
    evaluated.to_mesh_clear()
    low = Vector([min(p[c] for p in points) for c in range(3)])
    high = Vector([max(p[c] for p in points) for c in range(3)])
    centre, extent = (low + high) / 2, high - low
    camera_data = bpy.data.cameras.new("camera")
    camera_data.lens = 50
    camera = bpy.data.objects.new("camera", camera_data)
    scene.collection.objects.link(camera)
    angle = math.radians(view_degrees)
    direction = Vector((math.sin(angle), -math.cos(angle), 0))
    half_view = math.atan(camera_data.sensor_width / (2 * camera_data.lens))
    distance = 1.1 * (extent.length / 2) / math.sin(half_view)
    camera.location = centre + direction * distance
    camera.rotation_euler = (math.pi / 2, 0, angle)
    scene.camera = camera
    sun_data = bpy.data.lights.new("sun", type="SUN")
    sun_data.energy = 3
    sun = bpy.data.objects.new("sun", sun_data)
    sun.rotation_euler = (math.radians(70), 0, angle - math.radians(20))
    scene.collection.objects.link(sun)
    world = bpy.data.worlds.new("world")
    world.color = (0.02, 0.02, 0.02)
    scene.world = world
    material = bpy.data.materials.new("white")
    material.diffuse_color = (0.8, 0.8, 0.8, 1)
    mesh_object.data.materials.clear()
    mesh_object.data.materials.append(material)
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 16
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.filepath = out_path
    bpy.ops.render.render(write_still=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("mesh")
    parser.add_argument("motion")
    parser.add_argument("--frames", default="0", help="comma-separated 0-based motion frames")
    parser.add_argument("--influences", type=int, default=4,
                        help="joints a vertex to export and to compare with (1 to 8; default 4, "
                             "the export's own default)")
    parser.add_argument("--program", default="./target/release/personviewer")
    parser.add_argument("--tolerance", type=float, default=1e-4, help="of the figure's height")
    parser.add_argument("--render", help="PNG of the imported figure at --render-frame")
    parser.add_argument("--render-frame", type=int, default=0)
    parser.add_argument("--size", default="400x300")
    parser.add_argument("--view-degrees", type=float, default=0.0,
                        help="where the camera stands: degrees about the up axis from glTF's +Z "
                             "(the front) towards +X")
    parser.add_argument("--work", help="folder for the exported files (default: a temporary one)")
    args = parser.parse_args()

    work = args.work or tempfile.mkdtemp(prefix="blender-gltf-")
    os.makedirs(work, exist_ok=True)
    stem = os.path.splitext(os.path.basename(args.mesh))[0]
    glb = os.path.join(work, f"{stem}.glb")
    printed = run(args.program, args.mesh, args.motion, "--gltf", glb,
                  "--influences", str(args.influences), quiet=False)
    said = printed.strip().splitlines()[-1]
    print(f"personviewer --gltf: {said}")
    frames = [int(f) for f in args.frames.split(",")]
    worst_frame = re.search(r"frame (\d+)", said)
    if worst_frame and int(worst_frame.group(1)) not in frames:
        frames.append(int(worst_frame.group(1)))
    frame_time = frame_time_of(args.motion)
    # The rest mesh as the program reads it (any mesh of spec §1 and §15: OBJ, glTF, FBX).
    rest_dir = os.path.join(work, "rest")
    os.makedirs(rest_dir, exist_ok=True)
    run(args.program, args.mesh, args.motion, "--write", "--out-dir", rest_dir)
    height = figure_height(read_obj_positions(os.path.join(rest_dir, "meshout.obj")))
    scene, mesh_object, armature = import_glb(glb, frame_time)
    keys = key_frames(armature)
    print(f"{glb}: imported by Blender {bpy.app.version_string}; fps {scene.render.fps}/"
          f"{scene.render.fps_base:.6f}; keys at frames {keys[0]:g}, {keys[1] if len(keys) > 1 else keys[0]:g}, …")

    failed = False
    largest_same = largest_full = 0.0
    for frame in frames:
        same = posed(args.program, args.mesh, args.motion, work, frame, args.influences)
        full = posed(args.program, args.mesh, args.motion, work, frame, None)
        blender = evaluated_positions(scene, mesh_object, keys[frame])
        if len(blender) != len(same):
            print(f"frame {frame}: Blender's mesh has {len(blender)} vertices, the OBJ {len(same)}")
            failed = True
            continue
        worst, at = largest_difference(same, blender)
        worst_full, at_full = largest_difference(full, blender)
        largest_same = max(largest_same, worst / height)
        largest_full = max(largest_full, worst_full / height)
        ok = worst <= args.tolerance * height
        failed |= not ok
        print(f"frame {frame} (Blender frame {keys[frame]:g}): against --influences "
              f"{args.influences} {worst / height:.3e} of the height {height:.4g} (vertex {at + 1})"
              f"{'' if ok else f'  OVER {args.tolerance:g}'}; against the full weights "
              f"{worst_full / height:.3e} (vertex {at_full + 1})")
    print(f"largest over the frames: against --influences {args.influences} {largest_same:.3e}, "
          f"against the full weights {largest_full:.3e} of the height")
    if args.render:
        w, h = (int(x) for x in args.size.lower().split("x"))
        render(scene, mesh_object, keys[args.render_frame], os.path.abspath(args.render), (w, h), args.view_degrees)
        print(f"rendered frame {args.render_frame} to {args.render}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
