#!/usr/bin/env python3
"""Blender's automatic weights (bone heat) on a rigged character, on its artist's skeleton,
mapped onto personviewer's vertex order. scripts/character_compare.py --blender PYTHON runs it;
it can also run alone:

    /work/venv-bpy/bin/python scripts/blender_auto_weights.py CHARACTER.glb MESHOUT.obj OUT.npz
        [--tolerance 1e-5] [--merge] [--deform-bones NAMES.txt]

What it does, with Blender 5 as a Python module (bpy; numpy comes with it):
1. An empty scene (read_factory_settings(use_empty=True)); CHARACTER imported with Blender's
   glTF importer (import_scene.gltf, its defaults: vertices not merged, the original bind pose
   guessed) or, for .fbx, its FBX importer (import_scene.fbx, defaults). With --merge, each
   mesh is then merged by distance (Blender's "Merge by Distance", bmesh.ops.remove_doubles,
   distance 1e-6 of the mesh's extent), which joins the vertices that glTF splits at UV and
   normal seams, as personviewer's rig joins them. Without it a mesh split at every seam (a
   flat-shaded one: every triangle) is many islands to bone heat. (The importer's own
   merge_vertices option was tried first: it joins only vertices equal in every attribute,
   RiggedFigure's 370 became 320, not its 130 positions.) The armature with the
   most bones is the artist's skeleton; the mesh objects are those it deforms (an Armature
   modifier on it, or it among their parents: a mesh may hang from a bone through an empty),
   the importer's bone shapes left out.
2. The artist's weights are removed: every vertex group of those meshes, their Armature
   modifiers, and the parenting (parent_clear KEEP_TRANSFORM). The armature is set to its rest
   position (pose_position REST), its animation left alone. With --deform-bones (a file of
   bone names, one a line) the bones not named get use_deform = False: bone heat weighs
   deform bones only.
3. Automatic weights, as a user gets them from Ctrl-P "With Automatic Weights": the meshes
   selected, the armature active, bpy.ops.object.parent_set(type='ARMATURE_AUTO'); that call
   alone is timed (wall clock, time.perf_counter). Blender's messages (e.g. "Bone Heat
   Weighting: failed to find solution for one or more bones") go to its stdout/stderr.
4. The weights read back: per Blender vertex, per bone of the armature (vertex group of the
   bone's name), rows normalised as Blender's Armature modifier does (divided by their sum;
   groups that name no bone ignored). A row without weight is an unweighted vertex: Blender
   leaves it where it is.
5. Mapping onto our vertices: each vertex of MESHOUT.obj (the program's rest mesh, glTF axes
   +Y up) is matched by position to a Blender vertex, world coordinates at rest (matrix_world @
   co, taken after step 2, turned from Blender's +Z up to +Y up: (x, y, z) -> (x, z, -y)). The
   candidates are the Blender vertices within `tolerance` x the height (the rest mesh's y
   extent; default 1e-5) of ours, found with mathutils.kdtree. Of several at one position (a
   seam that both split), the one with our index is taken when it is among them (Blender's glTF
   importer keeps the accessor order when it does not merge), else the nearest. Ours without a
   candidate are counted as unmapped and get the nearest Blender vertex's weights (printed, so
   a failed mapping shows). Of ours with several candidates the largest weight difference
   between the candidates is printed (a seam where bone heat split the weights).
6. Written to OUT.npz: weights (our vertices x bones), bones (names), heads (each bone's head,
   +Y up), seconds (parent_set), and the mapping's counts; a summary line on stdout, prefixed
   with "blender_auto_weights:".
"""

import argparse
import contextlib
import os
import sys
import time

import bpy  # Blender as a module (before bmesh and mathutils, which it provides)
import bmesh
import numpy as np
from mathutils import kdtree


def read_obj_vertices(path):
    out = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                out.append([float(x) for x in line.split()[1:4]])
    return np.array(out)


def up_y(v):
    """Blender's +Z up to glTF's +Y up."""
    v = np.asarray(v, float)
    return np.stack([v[..., 0], v[..., 2], -v[..., 1]], -1)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("character")
    ap.add_argument("meshout")
    ap.add_argument("out")
    ap.add_argument("--tolerance", type=float, default=1e-5)
    ap.add_argument("--merge", action="store_true", help="merge each mesh by distance first")
    ap.add_argument("--deform-bones", help="a file of the bones to deform with, one a line")
    args = ap.parse_args(argv)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    path = os.path.abspath(args.character)
    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        if path.lower().endswith(".fbx"):
            result = bpy.ops.import_scene.fbx(filepath=path)
        else:
            result = bpy.ops.import_scene.gltf(filepath=path)
    if result != {"FINISHED"}:
        sys.exit(f"{path}: import returned {result}")
    objects = list(bpy.context.scene.objects)
    armatures = [o for o in objects if o.type == "ARMATURE"]
    if not armatures:
        sys.exit(f"{path}: no armature")
    arm = max(armatures, key=lambda a: len(a.data.bones))
    shapes = {b.custom_shape for a in armatures for b in a.pose.bones}
    def below(o, a):
        """Whether `a` is among `o`'s parents (a mesh under an empty that hangs from a bone)."""
        while o.parent is not None:
            if o.parent == a:
                return True
            o = o.parent
        return False

    meshes = [o for o in objects if o.type == "MESH" and o not in shapes and (
        below(o, arm) or any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers))]
    if not meshes:
        sys.exit(f"{path}: no mesh deformed by {arm.name}")

    # 2. the artist's weights out
    bpy.ops.object.select_all(action="DESELECT")
    for o in meshes:
        o.select_set(True)
    bpy.context.view_layer.objects.active = meshes[0]
    bpy.ops.object.parent_clear(type="CLEAR_KEEP_TRANSFORM")
    for o in meshes:
        o.vertex_groups.clear()
        for m in [m for m in o.modifiers if m.type == "ARMATURE"]:
            o.modifiers.remove(m)
    arm.data.pose_position = "REST"
    if args.deform_bones:
        named = set(open(args.deform_bones).read().splitlines())
        missing = named - {b.name for b in arm.data.bones}
        if missing:
            sys.exit(f"--deform-bones names bones the armature lacks: {sorted(missing)}")
        for b in arm.data.bones:
            b.use_deform = b.name in named
    for o in meshes if args.merge else []:
        bm = bmesh.new()
        bm.from_mesh(o.data)
        co = np.array([v.co for v in bm.verts]).reshape(-1, 3)
        bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=1e-6 * max(np.ptp(co, 0).max(), 1e-30))
        bm.to_mesh(o.data)
        bm.free()
        o.data.update()
    bpy.context.view_layer.update()
    # Blender's vertices at rest, +Y up, before parenting
    theirs, owner = [], []
    for k, o in enumerate(meshes):
        mw = np.array(o.matrix_world)
        co = np.array([v.co for v in o.data.vertices]).reshape(-1, 3)
        theirs.append(co @ mw[:3, :3].T + mw[:3, 3])
        owner += [(k, i) for i in range(len(co))]
    theirs = up_y(np.vstack(theirs))

    # 3. automatic weights
    bpy.ops.object.select_all(action="DESELECT")
    for o in meshes:
        o.select_set(True)
    arm.select_set(True)
    bpy.context.view_layer.objects.active = arm
    started = time.perf_counter()
    result = bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    seconds = time.perf_counter() - started
    if result != {"FINISHED"}:
        sys.exit(f"parent_set returned {result}")

    # 4. the weights, per Blender vertex
    bones = [b.name for b in arm.data.bones]
    column = {name: j for j, name in enumerate(bones)}
    w = np.zeros((len(theirs), len(bones)))
    row = 0
    for o in meshes:
        group_col = {g.index: column.get(g.name) for g in o.vertex_groups}
        for v in o.data.vertices:
            for g in v.groups:
                j = group_col.get(g.group)
                if j is not None and g.weight > 0:
                    w[row, j] += g.weight
            row += 1
    total = w.sum(1, keepdims=True)
    w = w / np.where(total > 0, total, 1)

    # 5. onto our vertices
    ours = read_obj_vertices(args.meshout)
    height = np.ptp(ours[:, 1])
    tol = args.tolerance * height
    tree = kdtree.KDTree(len(theirs))
    for i, p in enumerate(theirs):
        tree.insert(p, i)
    tree.balance()
    pick = np.zeros(len(ours), int)
    by_index = nearest = unmapped = several = 0
    spread, worst_unmapped = 0.0, 0.0
    for i, p in enumerate(ours):
        found = tree.find_range(p, tol)
        if not found:
            _, j, d = tree.find(p)
            pick[i] = j
            unmapped += 1
            worst_unmapped = max(worst_unmapped, d / height)
            continue
        idx = [j for _, j, _ in found]
        if len(idx) > 1:
            several += 1
            spread = max(spread, np.abs(w[idx] - w[idx[0]]).max())
        if i in idx:
            pick[i] = i
            by_index += 1
        else:
            pick[i] = min(found, key=lambda f: f[2])[1]
            nearest += 1
    weights = w[pick]
    mw = np.array(arm.matrix_world)
    heads = up_y([(mw @ np.r_[b.head_local, 1.0])[:3] for b in arm.data.bones]) if bones \
        else np.zeros((0, 3))
    np.savez(args.out, weights=weights, bones=np.array(bones), heads=heads, seconds=seconds,
             blender_vertices=len(theirs), by_index=by_index, nearest=nearest, unmapped=unmapped,
             several=several, spread=spread, worst_unmapped=worst_unmapped,
             blender_unweighted=int((total[:, 0] == 0).sum()))
    print(f"blender_auto_weights: {len(meshes)} mesh objects, {len(theirs)} Blender vertices, "
          f"{len(bones)} bones ({sum(b.use_deform for b in arm.data.bones)} deforming); "
          f"parent_set ARMATURE_AUTO {seconds:.3f} s; unweighted Blender vertices "
          f"{int((total[:, 0] == 0).sum())}; our {len(ours)} vertices mapped: {by_index} at our "
          f"index, {nearest} to the nearest of the candidates, {unmapped} unmapped (worst "
          f"{worst_unmapped:.2e} of the height); {several} with several candidates (largest "
          f"weight difference among them {spread:.3g})", flush=True)


if __name__ == "__main__":
    main()
