#!/usr/bin/env python3
"""Compares personviewer's rig of a skinned glTF character with the artist's own rig.

    python3 scripts/character_compare.py CHARACTER.glb [FOREIGN.bvh ...]
        [--poses 8] [--seed 1] [--program target/release/personviewer]
        [--weights visible [robust]] [--blender BPY_PYTHON [--blender-import joined|split|both]]
        [--time-runs 3] [--deforming-only] [--worst K] [--leaf-ends mesh|half]

Needs numpy, no bpy (`python3 -m venv VENV && VENV/bin/pip install numpy`; run with VENV/bin/python).
The glTF is read here: GLB chunks, accessors, node TRS/matrices, the first skin (joints,
inverseBindMatrices, JOINTS_n/WEIGHTS_n normalised as the program does), the first animation
(LINEAR, STEP; CUBICSPLINE by its key values). A first line checks the reader: the artist's
skinning at rest against the program's meshout.obj (the rest mesh, spec §15's vertex order).

1. Joint placement, per foreign BVH: `personviewer CHARACTER BVH --fit --write` (onto the
   character's own skeleton, spec §13), and the same on the character's rest mesh written as an
   OBJ (meshout.obj: the shape alone, no skeleton), the fitted rest skeleton (sums of OFFSETs)
   from motionout.bvh. `humanoid` finds 13 joints by structure, End
   Sites left out: the two lowest leaves are feet, the two other leaves reaching farthest sideways
   (on opposite sides) hands, the highest remaining leaf the head. On a leg (the chain below the
   joint both feet hang from) the ankle is the first joint under 15% of the height above the foot's
   lowest joint, knee and hip the two distinct joints above it; an arm's wrist is where its leaves
   meet (or where palms that branch there start together), elbow and shoulder (upper-arm joint)
   the two distinct joints above it. In the artist's skeleton an IK target hung from a root is
   read below the leaf its leg ends at (`ik_parents`) and the controls that hang from a root and
   move no vertex are left out (pole targets). Left is up x
   forward, forward where the toes point (+Z without toes). Names are hints: the one joint of a
   chain whose name fits a role ("UpLeg", "thigh", "ForeArm", ...) takes it. Joints are found in
   the artist's skeleton and in the foreign BVH as given (the fit keeps its nodes, spec §13), and
   read at their fitted places; roles that the fitted skeleton's own shape gives to other joints
   are listed. Printed: distances as fractions of the height (the rest mesh's bounding box), mean,
   worst, and the joints outside the mesh (most of 3 rays cross it an even number of times).
2. Deformation: the artist's skeleton as a BVH (a ROOT per root joint, a JOINT per skin joint,
   OFFSET = rest position minus the parent's, each leaf continued by an End Site at the mean of
   the rest vertices nearer to it than to any other joint, past it along its bone and on its
   own piece, where there are three, else half its bone on (`--leaf-ends half`: always half
   its bone; see mesh_ends), 1 frame of zeros), rigged with `--write`. For P random poses
   (each joint turned about its rest position by a random axis and angle up to 45 degrees,
   seeded, after its parent; but a joint hanging from a root at the end of another chain's
   leaf, an IK rig's foot at its leg's end, is turned after that leaf, where the rig's IK
   keeps it: pose_parents) and up to 30 evenly spaced times of the animation, both skinnings
   move meshout.obj's rest vertices with the same joint motions D_j = G_j(t) G_j(rest)^-1:
   the artist's v' = sum_j w_j D_j v (unweighted vertices stay), ours (spec §3, §7 `b`,
   W.out's full rows) v' = sum_b W_b D_parent(b) v. Printed: the mean and max
   distance between the two, as fractions of the height, and W.out's all-zero rows. A vertex
   without weight stays where it is, in every skinning compared (the artist's, ours, Blender's).

Options for part 2 (issue 23's table):
- `--weights MODE [MODE ...]` (visible, robust; default visible): the program's `--weights`,
  passed to every run; part 2 is done once per mode. Part 1 (placement) does not depend on the
  weights and is done with the first mode only.
- `--time-runs N` (default 3): the artist-skeleton `--write` run of each mode is run N times and
  its median wall clock (Python's time.perf_counter around the whole process: reading the
  glTF, the rig, the seven files written) is printed as the rig time.
- `--blender PYTHON`: a Python with Blender as a module (bpy). scripts/blender_auto_weights.py
  (see its docstring) imports the character into Blender, removes the artist's vertex groups,
  parents the meshes to the artist's armature with automatic weights (bone heat,
  parent_set ARMATURE_AUTO, timed alone) and maps Blender's per-vertex weights onto
  meshout.obj's vertices by position (within 1e-5 of the height; of several Blender vertices at
  one position the one of our index, else the nearest). Blender's bones are the artist's joints
  by name (the glTF importer names a bone after its node), else by head position (within 1e-4
  of the height); a bone moves with its joint, v' = sum_j w_j D_j v, and Blender's unweighted
  vertices stay. `--blender-import` (default both): `joined` merges each mesh by distance in
  Blender first (the seams the glTF splits joined, as personviewer's rig joins them); `split`
  leaves the importer's vertices as they are (its default, what a user gets from import and
  Ctrl-P); `both` measures the two.
- `--deforming-only`: the candidate bones are only the artist's deforming skeleton: the skin
  joints that carry some of the artist's weight and their ancestors. Skins exported from
  Maya or Blender list control and helper joints too (IK targets, foot-roll controls, pole
  targets, the `_end` leaves of Blender's FBX exporter) that the artist's weights never use;
  left in, the program and bone heat bind vertices to them and the random poses turn them.
  The artist's BVH then holds the deforming joints only (a joint left without children gets its
  End Site at the farthest of its leaf children left out, the `_end` null that marks where its
  bone ends, else half its parent's bone as any leaf), and in Blender the other bones get
  use_deform = False (bone heat weighs deform bones only). The artist's skinning is the same
  either way (the joints left out carry none of its weight, and none of the joints kept hangs
  below them).
`--worst K` lists, under each measure, the K vertices that move farthest from the artist's
skinning (in any frame): the rest position over the height, the artist's three heaviest joints
and ours.
At the end, a markdown row per weighting: character, vertices, weighting, animation mean / max,
random poses mean / max (fractions of the height), unweighted vertices, rig time.
"""

import argparse
import base64
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time

try:
    import numpy as np
except ImportError:
    sys.exit("character_compare.py needs numpy: python3 -m venv VENV && VENV/bin/pip install numpy")

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROLES = [f"{side} {joint}" for joint in ("hip", "knee", "ankle", "shoulder", "elbow", "wrist")
         for side in ("left", "right")] + ["head"]
NAME_HINTS = {"hip": r"up_?leg$|thigh|upper_?leg|femur", "knee": r"(?<!up)(?<!upper)leg$|knee|shin|calf",
              "ankle": r"foot$|ankle", "shoulder": r"(?<!fore)(?<!lower)arm$|upper_?arm|humerus",
              "elbow": r"fore_?arm$|elbow|lower_?arm", "wrist": r"hand$|wrist", "head": r"head$"}


# ---------------------------------------------------------------- glTF
class Gltf:
    def __init__(self, path):
        data = open(path, "rb").read()
        self.buffers = []
        if data[:4] == b"glTF":
            length = struct.unpack_from("<I", data, 12)[0]
            self.json = json.loads(data[20:20 + length])
            if 28 + length <= len(data):
                size = struct.unpack_from("<I", data, 20 + length)[0]
                self.buffers.append(data[28 + length:28 + length + size])
        else:
            self.json = json.loads(data)
        for k, b in enumerate(self.json.get("buffers", [])):
            if "uri" in b:
                uri = b["uri"]
                self.buffers.insert(k, base64.b64decode(uri.split(",", 1)[1]) if uri.startswith("data:")
                                    else open(os.path.join(os.path.dirname(path), uri), "rb").read())
        self.nodes = self.json["nodes"]

    def accessor(self, i):
        a = self.json["accessors"][i]
        width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
        dtype = np.dtype({5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4",
                          5126: "<f4"}[a["componentType"]])
        if "sparse" in a:
            sys.exit("sparse accessors are not read by this script")
        if "bufferView" not in a:
            return np.zeros((a["count"], width))
        view = self.json["bufferViews"][a["bufferView"]]
        stride = view.get("byteStride") or width * dtype.itemsize
        out = np.ndarray((a["count"], width), dtype, self.buffers[view.get("buffer", 0)],
                         view.get("byteOffset", 0) + a.get("byteOffset", 0),
                         (stride, dtype.itemsize)).astype(float)
        if a.get("normalized") and dtype.kind in "iu":
            out = np.maximum(out / np.iinfo(dtype).max, -1.0)
        return out.reshape(-1, 4, 4).transpose(0, 2, 1) if width == 16 else out

    def scene_order(self):
        """Nodes of the default scene depth first (the program's walk), and each node's parent."""
        scene = self.json["scenes"][self.json.get("scene", 0)]
        order, parent, stack = [], {}, [(n, -1) for n in reversed(scene["nodes"])]
        while stack:
            n, p = stack.pop()
            order.append(n)
            parent[n] = p
            stack += [(c, n) for c in reversed(self.nodes[n].get("children", []))]
        return order, parent

    def world(self, order, parent, trs=None):
        """World transform of every scene node; `trs` (node -> path -> value) overrides TRS."""
        world = {}
        for n in order:
            node, over = self.nodes[n], (trs or {}).get(n, {})
            if "matrix" in node and not over:
                local = np.array(node["matrix"], float).reshape(4, 4).T
            else:
                x, y, z, w = over.get("rotation", node.get("rotation", [0, 0, 0, 1]))
                x, y, z, w = np.array([x, y, z, w]) / np.linalg.norm([x, y, z, w])
                local = np.eye(4)
                local[:3, :3] = np.array([
                    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]) \
                    * np.asarray(over.get("scale", node.get("scale", [1, 1, 1])), float)
                local[:3, 3] = over.get("translation", node.get("translation", [0, 0, 0]))
            world[n] = (world[parent[n]] if parent[n] >= 0 else np.eye(4)) @ local
        return world


def artist_rig(gl):
    """The skins' joints (all skins' together, scene order), parents (nearest joint ancestor),
    rest positions and rest world transforms; per vertex of the program's mesh its weights and
    rest position. A skinned primitive's weights are its JOINTS_n/WEIGHTS_n through its node's
    skin; a mesh node that is not skinned but hangs below a joint moves rigidly with the
    nearest joint above it (weight 1, as every glTF viewer moves it); any other stays."""
    order, parent = gl.scene_order()
    world = gl.world(order, parent)
    skins = gl.json["skins"]
    joints = sorted({n for skin in skins for n in skin["joints"]}, key=order.index)
    index = {n: k for k, n in enumerate(joints)}
    parents = []
    for n in joints:
        a = parent[n]
        while a >= 0 and a not in index:
            a = parent[a]
        parents.append(index.get(a, -1))
    slots, rest_skins = [], []
    for skin in skins:
        slot = np.array([index[n] for n in skin["joints"]])
        ibm = (gl.accessor(skin["inverseBindMatrices"]) if "inverseBindMatrices" in skin
               else np.tile(np.eye(4), (len(skin["joints"]), 1, 1)))
        rest_skin = np.tile(np.eye(4), (len(joints), 1, 1))
        rest_skin[slot] = [world[n] @ m for n, m in zip(skin["joints"], ibm)]
        slots.append(slot)
        rest_skins.append(rest_skin)
    weights, rest, triangles, offset = [], [], [], 0
    for n in (n for n in order if "mesh" in gl.nodes[n]):
        k_skin = gl.nodes[n].get("skin")
        holder = parent[n]
        while holder >= 0 and holder not in index:
            holder = parent[holder]
        for prim in gl.json["meshes"][gl.nodes[n]["mesh"]]["primitives"]:
            if prim.get("mode", 4) not in (4, 5, 6):       # the program reads triangles only
                continue
            pos = gl.accessor(prim["attributes"]["POSITION"])
            w, s = np.zeros((len(pos), len(joints))), 0
            while k_skin is not None and f"JOINTS_{s}" in prim["attributes"]:
                jj = gl.accessor(prim["attributes"][f"JOINTS_{s}"]).astype(int)
                ww = gl.accessor(prim["attributes"][f"WEIGHTS_{s}"])
                for k in range(4):
                    np.add.at(w, (np.arange(len(pos)), slots[k_skin][jj[:, k]]), ww[:, k])
                s += 1
            total = w.sum(1, keepdims=True)
            w = w / np.where(total > 0, total, 1)
            if k_skin is not None:
                m = np.where(total[:, :, None] > 0, np.einsum("vj,jab->vab", w, rest_skins[k_skin]),
                             world[n])
            else:
                m = np.tile(world[n], (len(pos), 1, 1))
                if holder >= 0:
                    w[:, index[holder]] = 1.0
            rest.append(np.einsum("vab,vb->va", m, np.c_[pos, np.ones(len(pos))])[:, :3])
            weights.append(w)
            corners = (gl.accessor(prim["indices"]).astype(int).reshape(-1) if "indices" in prim
                       else np.arange(len(pos)))
            mode = prim.get("mode", 4)
            if mode == 4:
                tris = corners[:len(corners) // 3 * 3].reshape(-1, 3)
            elif mode == 5:
                tris = np.array([corners[[k, k + 1, k + 2]] if k % 2 == 0 else corners[[k + 1, k, k + 2]]
                                 for k in range(len(corners) - 2)]).reshape(-1, 3)
            else:
                tris = np.array([corners[[0, k, k + 1]] for k in range(1, len(corners) - 1)]).reshape(-1, 3)
            triangles.append(tris + offset)
            offset += len(pos)
    return dict(nodes=joints, names=[gl.nodes[n].get("name") or f"node{n}" for n in joints],
                parents=parents, positions=np.array([world[n][:3, 3] for n in joints]),
                weights=np.vstack(weights), rest=np.vstack(rest), order=order, parent=parent,
                triangles=np.vstack(triangles) if triangles else np.zeros((0, 3), int),
                rest_world=[world[n] for n in joints])


def animation_frames(gl, count=30, times=None):
    """The first animation at `times` (default: up to `count` evenly spaced): node -> path -> value."""
    anim = (gl.json.get("animations") or [None])[0]
    channels = []
    for c in anim["channels"] if anim else []:
        sampler = anim["samplers"][c["sampler"]]
        if c["target"].get("node") is not None and c["target"]["path"] != "weights":
            values = gl.accessor(sampler["output"])
            mode = sampler.get("interpolation", "LINEAR")
            keys = gl.accessor(sampler["input"])[:, 0]
            channels.append((c["target"]["node"], c["target"]["path"], keys,
                             values[1::3] if mode == "CUBICSPLINE" else values, mode))
    if not channels:
        return []
    if times is None:
        every = np.unique(np.concatenate([c[2] for c in channels]))
        times = np.linspace(every[0], every[-1], min(count, len(every)))
    frames = []
    for t in times:
        trs = {}
        for node, path, keys, values, mode in channels:
            k = int(np.clip(np.searchsorted(keys, t, "right") - 1, 0, len(keys) - 1))
            a, b = values[k], values[min(k + 1, len(keys) - 1)]
            last = mode == "STEP" or k + 1 >= len(keys) or t < keys[0]
            u = 0.0 if last else (t - keys[k]) / (keys[k + 1] - keys[k])
            if path == "rotation":                                  # slerp, the short way
                a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
                b = -b if np.dot(a, b) < 0 else b
                theta = np.arccos(np.clip(np.dot(a, b), -1, 1))
                value = a if theta < 1e-9 else \
                    (np.sin((1 - u) * theta) * a + np.sin(u * theta) * b) / np.sin(theta)
            else:
                value = (1 - u) * a + u * b
            trs.setdefault(node, {})[path] = value
        frames.append(trs)
    return frames


# ---------------------------------------------------------------- the program and its files
def run_program(program, mesh, bvh, out, *extra, timing=None):
    """personviewer MESH BVH --write --out-dir OUT --quiet: None, or its exit status and error line.
    `timing` (a list) gets the run's wall clock in seconds appended."""
    started = time.perf_counter()
    r = subprocess.run([program, mesh, bvh, "--write", "--out-dir", out, "--quiet", *extra],
                       capture_output=True, text=True)
    if timing is not None:
        timing.append(time.perf_counter() - started)
    lines = (r.stderr or r.stdout).strip().splitlines()
    if r.returncode == 0:
        return None
    return f"exit {r.returncode}: {lines[-1] if lines else '(no message)'}"


def read_obj(path):
    vertices, triangles = [], []
    for line in open(path):
        f = line.split()
        if f and f[0] == "v":
            vertices.append([float(x) for x in f[1:4]])
        elif f and f[0] == "f":
            c = [int(corner.split("/")[0]) - 1 for corner in f[1:]]
            triangles += [[c[0], c[k], c[k + 1]] for k in range(1, len(c) - 1)]
    return np.array(vertices), np.array(triangles)


def read_bvh(path):
    """A BVH's joints at rest, End Sites left out: names, parents, positions (sums of OFFSETs)."""
    names, parents, ends, pos, stack, pending = [], [], [], [], [], None
    tokens = open(path).read().split("MOTION")[0].split()
    for k, t in enumerate(tokens):
        if t in ("ROOT", "JOINT", "End"):
            pending = (tokens[k + 1], t == "End")
        elif t == "{":
            names.append(pending[0])
            ends.append(pending[1])
            parents.append(stack[-1] if stack else -1)
            stack.append(len(names) - 1)
            pos.append(np.zeros(3))
        elif t == "}":
            stack.pop()
        elif t == "OFFSET":
            me = stack[-1]
            offset = np.array([float(x) for x in tokens[k + 1:k + 4]])
            pos[me] = offset + (pos[parents[me]] if parents[me] >= 0 else 0)
    keep = [j for j in range(len(names)) if not ends[j]]
    renumber = {j: k for k, j in enumerate(keep)}
    return [names[j] for j in keep], [renumber.get(parents[j], -1) for j in keep], np.array(pos)[keep]


def mesh_ends(pos, parents, rest, triangles):
    """End Sites of the leaf joints where the mesh they move lies (`--leaf-ends mesh`): a leaf's
    End Site at the mean of the rest vertices nearer to it than to any other joint, past it
    along its bone (its parent's side left out) and on the piece of the mesh nearest it, where
    there are at least 3; a leaf joint of a skin marks where its part of the mesh starts (a
    toe, a head, a hand), and the bone to its End Site is the one that moves with it (spec
    §3). Only its own piece: the robot's finger hangs beside its shin, and the shin's vertices
    nearer the fingertip than the knee took the finger's bone into the shin."""
    near = np.argmin(((rest[:, None, :] - pos[None, :, :]) ** 2).sum(2), axis=1)
    piece = np.full(len(rest), -1)
    if len(triangles):
        piece[triangles.reshape(-1)] = np.repeat(pieces(rest, triangles), 3)
    ends = {}
    for j, p in enumerate(parents):
        if p < 0 or any(q == j for q in parents):
            continue
        own = piece[np.argmin(((rest - pos[j]) ** 2).sum(1))]
        mine = rest[(near == j) & (piece == own)]
        mine = mine[(mine - pos[j]) @ (pos[j] - pos[p]) > 0]
        if len(mine) >= 3:
            ends[j] = mine.mean(0)
    return ends


def write_artist_bvh(path, rig, height, ends=None, leaf_ends="mesh"):
    """The artist's skeleton as a BVH; returns, per bone in §2's order, the joint it moves with.
    `ends` (joint -> position) places the End Site of those leaves; the other leaves' by
    `leaf_ends`: `mesh` (mesh_ends) or `half` (half their bone on along it)."""
    names, parents, pos = rig["names"], rig["parents"], rig["positions"]
    kids = [[c for c in range(len(names)) if parents[c] == j] for j in range(len(names))]
    if leaf_ends == "mesh":
        ends = {**mesh_ends(pos, parents, rig["rest"], rig["triangles"]), **(ends or {})}
    seen, lines, bone_joint = {}, ["HIERARCHY"], []
    xyz = lambda v: " ".join(repr(float(x)) for x in v)

    def node(j, tab):
        p = parents[j]
        name = re.sub(r"\s+", "_", names[j])
        seen[name] = seen.get(name, 0) + 1
        channels = "3" if p >= 0 else "6 Xposition Yposition Zposition"
        kind, suffix = ("JOINT" if p >= 0 else "ROOT"), ("" if seen[name] == 1 else seen[name])
        lines.extend([f"{tab}{kind} {name}{suffix}",
                      f"{tab}{{", f"{tab}\tOFFSET {xyz(pos[j] - pos[p] if p >= 0 else pos[j])}",
                      f"{tab}\tCHANNELS {channels} Zrotation Xrotation Yrotation"])
        bone_joint.extend([p] if p >= 0 else [])
        for c in kids[j]:
            node(c, tab + "\t")
        if not kids[j]:
            d = 0.5 * (pos[j] - pos[p]) if p >= 0 else np.zeros(3)
            d = ends[j] - pos[j] if ends and j in ends else d
            d = d if np.linalg.norm(d) > 0 else np.array([0, 0.05 * height, 0])
            lines.extend([f"{tab}\tEnd Site", f"{tab}\t{{", f"{tab}\t\tOFFSET {xyz(d)}", f"{tab}\t}}"])
            bone_joint.append(j)
        lines.append(f"{tab}}}")

    roots = [j for j in range(len(names)) if parents[j] < 0]
    for r in roots:
        node(r, "")
    zeros = " ".join(["0"] * (3 * len(names) + 3 * len(roots)))
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.0333333", zeros]
    open(path, "w").write("\n".join(lines) + "\n")
    return np.array(bone_joint)


# ---------------------------------------------------------------- part 1: joint placement
def humanoid(names, parents, pos, height, keep=None):
    """Node index of each of ROLES, found by structure with names as hints (see the top); with
    `keep`, only those joints (a rig without its controls) count as its tree's leaves and
    branches."""
    keep = set(range(len(names))) if keep is None else set(keep)
    kids = [[c for c in range(len(names)) if parents[c] == j and c in keep]
            for j in range(len(names))]
    leaves = [j for j in range(len(names)) if not kids[j] and j in keep]
    path = lambda j: path(parents[j]) + [j] if j >= 0 else []
    flat = lambda v: np.array([v[0], 0.0, v[2]])
    below = lambda j: {j}.union(*[below(c) for c in kids[j]])
    lca = lambda nodes: [a for a in path(nodes[0]) if all(a in path(j) for j in nodes)][-1]

    def hint(chain, role, picked):
        found = [j for j in chain if re.search(NAME_HINTS[role], names[j].split(":")[-1].lower())]
        return found[0] if len(found) == 1 else picked

    def two_above(chain, j):
        above, at = [], pos[j]
        for a in reversed(chain[:chain.index(j)]):
            if np.linalg.norm(pos[a] - at) > 1e-4 * height:
                above.append(a)
                at = pos[a]
        return (above + [chain[0]] * 2)[:2]

    foot = min(leaves, key=lambda j: pos[j][1])
    feet = [foot, min((j for j in leaves if np.linalg.norm(flat(pos[j] - pos[foot])) > 0.05 * height),
                      key=lambda j: pos[j][1])]
    legs_top, legs, arms, taken, toes = lca(feet), [], [], set(), []
    for foot in feet:
        chain = path(foot)[path(foot).index(legs_top):]
        ground = min(pos[j][1] for j in chain)
        low = next(j for j in chain[1:] if pos[j][1] - ground < 0.15 * height)
        ankle = hint(chain[1:], "ankle", low)
        knee, hip = two_above(chain, ankle)
        legs.append(dict(hip=hint(chain[1:], "hip", hip), knee=hint(chain[1:], "knee", knee),
                         ankle=ankle))
        taken |= below(chain[1])
        toes += [flat(pos[foot] - pos[ankle])] if foot != ankle else []
    centre = flat(pos[legs_top])
    reach = lambda j: np.linalg.norm(flat(pos[j]) - centre)
    rest = [j for j in leaves if j not in taken]
    hand = max(rest, key=reach)
    across = [j for j in rest if np.dot(flat(pos[j]) - centre, flat(pos[hand]) - centre) < 0]
    hands = [hand, max(across, key=reach)]
    for hand in hands:
        chain = path(hand)[path(hand).index(lca(hands)):]
        arm = below(chain[1])
        meet = lca([j for j in leaves if j in arm])
        # Palms that branch from the forearm's joint and start together at the wrist, a thumb
        # beside them (the robot's): the wrist is where they start.
        step = next((c for c in kids[meet] if c in chain), None)
        if step is not None and np.linalg.norm(pos[step] - pos[meet]) > 1e-4 * height and any(
                c != step and np.linalg.norm(pos[c] - pos[step]) < 1e-4 * height for c in kids[meet]):
            meet = step
        wrist = hint(chain[1:], "wrist", meet)
        elbow, shoulder = two_above(chain, wrist)
        arms.append(dict(shoulder=hint(chain[1:], "shoulder", shoulder),
                         elbow=hint(chain[1:], "elbow", elbow), wrist=wrist))
        taken |= arm
    rest = [j for j in leaves if j not in taken]
    top = max(rest, key=lambda j: pos[j][1])
    near = [j for j in rest if np.linalg.norm(pos[j] - pos[top]) < 0.15 * height]
    found = {"head": hint(path(top), "head", lca(near))}
    forward = np.mean(toes, axis=0) if toes else np.array([0.0, 0.0, 1.0])
    left = np.cross([0.0, 1.0, 0.0], forward / np.linalg.norm(forward))
    for pair, part in ((legs, "hip"), (arms, "shoulder")):
        pair = sorted(pair, key=lambda limb: -np.dot(pos[limb[part]] - centre, left))
        for side, limb in zip(("left", "right"), pair):
            found.update({f"{side} {k}": v for k, v in limb.items()})
    return found


def ik_parents(parents, pos, height, along_bone=True):
    """The artist's parents with each IK target re-hung where the rig's solver keeps it: a joint
    that hangs from a root and lies where a leaf of another chain ends (within 0.5 % of the
    height: Quaternius' `Foot.L` at `LowerLeg.L_end`) or, with `along_bone`, on that leaf's
    bone carried on (within 20 degrees, at most twice the bone's length on: RobotExpressive's
    `FootL` below its `LowerLegL`, where its leg's chain stops) hangs from that leaf, the
    nearest such leaf first."""
    kids = [[c for c in range(len(parents)) if parents[c] == j] for j in range(len(parents))]
    chain = lambda j: {j} | (chain(parents[j]) if parents[j] >= 0 else set())
    out = list(parents)
    for j, p in enumerate(parents):
        if p < 0 or parents[p] >= 0:
            continue
        found = []
        for k in range(len(parents)):
            if kids[k] or k in chain(j) or j in chain(k):
                continue
            to = pos[j] - pos[k]
            if np.linalg.norm(to) < 0.005 * height:
                found.append((0, np.linalg.norm(to), k))
            elif along_bone and parents[k] >= 0:
                bone = pos[k] - pos[parents[k]]
                length = np.linalg.norm(bone)
                along = to @ bone / length if length > 0 else 0.0
                off = np.linalg.norm(to - along * bone / length) if length > 0 else np.inf
                if 0 < along <= 2 * length and off <= along * np.tan(np.radians(20)):
                    found.append((1, off, k))
        if found:
            out[j] = min(found)[2]
    return out


def pieces(vertices, triangles):
    """The connected pieces of the mesh (vertices at one position joined, as the rig joins
    seams): a piece number per triangle."""
    _, same = np.unique(vertices, axis=0, return_inverse=True)
    parent = np.arange(same.max() + 1)

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for t in same.reshape(-1)[triangles]:
        a, b, c = root(t[0]), root(t[1]), root(t[2])
        parent[b] = a
        parent[root(c)] = a
    return np.array([root(same.reshape(-1)[t[0]]) for t in triangles])


def outside(points, vertices, triangles):
    """Which points lie outside the mesh: outside every one of its pieces (a joint inside a
    robot's sphere that sits inside its body's shell is inside), a point outside a piece when
    most of 3 rays cross that piece's surface an even number of times."""
    piece = pieces(vertices, triangles)
    inside = np.zeros(len(points), bool)
    for k in np.unique(piece):
        tris = triangles[piece == k]
        a, b, c = (vertices[tris[:, j]] for j in range(3))
        e1, e2 = b - a, c - a
        votes = np.zeros(len(points), int)
        for d in np.array([[0.31, 0.93, 0.17], [-0.72, 0.11, 0.68], [0.23, -0.57, -0.79]]):
            # Moller-Trumbore, every point against every triangle of the piece
            h = np.cross(d, e2)
            det = np.einsum("tk,tk->t", e1, h)
            det = np.where(np.abs(det) < 1e-300, np.nan, det)
            s = points[:, None, :] - a[None]
            q = np.cross(s, e1[None])
            u, v = np.einsum("ptk,tk->pt", s, h) / det, np.einsum("k,ptk->pt", d, q) / det
            hits = (u >= 0) & (v >= 0) & (u + v <= 1) & (np.einsum("tk,ptk->pt", e2, q) / det > 0)
            votes += hits.sum(1) % 2 == 1
        inside |= votes >= 2
    return ~inside


def joint_placement(args, rig, rest, triangles, height, fits):
    """Part 1; `fits` holds, per foreign BVH, its --fit run's folder and error (None when it ran)."""
    # The IK targets where the solver keeps them, and without the controls that hang from a
    # root and move no vertex (the robot's knee pole targets, which read as hands).
    parents = ik_parents(rig["parents"], rig["positions"], height)
    moves = set(deforming_joints(dict(rig, parents=parents)))
    roots = {j for j, p in enumerate(parents) if p < 0}
    below = lambda j: {j}.union(*[below(c) for c, q in enumerate(parents) if q == j])
    controls = set().union(*[below(j) for j, p in enumerate(parents) if p in roots and j not in moves])
    artist = humanoid(rig["names"], parents, rig["positions"], height,
                      keep=[j for j in range(len(parents)) if j not in controls])
    out13 = outside(rig["positions"][[artist[r] for r in ROLES]], rest, triangles)
    print(f"artist's 13 joints outside the mesh: {out13.sum()} "
          f"({', '.join(np.array(ROLES)[out13]) or 'none'})")
    for (bvh, mesh), (out, error) in zip(fit_runs(args), fits):
        print(f"\n-- {os.path.basename(bvh)}: personviewer {mesh} {bvh} --fit --write")
        if error:
            print(f"   the program failed: {error}")
            continue
        names, parents, pos = read_bvh(os.path.join(out, "motionout.bvh"))
        source = read_bvh(bvh)
        if source[0] != names:
            print(f"   motionout.bvh does not have the joints of {bvh}")
            continue
        fitted = humanoid(*source, np.ptp(source[2][:, 1]))
        try:
            own = humanoid(names, parents, pos, height)
        except (ValueError, StopIteration):
            own = {}
        print(f"   {'joint':<15} {'fitted joint':<22} {'artist joint':<26} distance/height")
        dist = [np.linalg.norm(pos[fitted[r]] - rig["positions"][artist[r]]) / height for r in ROLES]
        for role, d in zip(ROLES, dist):
            print(f"   {role:<15} {names[fitted[role]]:<22} {rig['names'][artist[role]]:<26} {d:.4f}")
        print(f"   mean {np.mean(dist):.4f}, worst {max(dist):.4f} ({ROLES[int(np.argmax(dist))]})")
        other = [f"{r}: {names[own[r]] if r in own else '?'}" for r in ROLES if own.get(r) != fitted[r]]
        print(f"   the fitted skeleton's own shape gives {'; '.join(other) or 'the same joints'}")
        out_all = outside(pos, rest, triangles)
        print(f"   fitted joints outside the mesh: {out_all.sum()} of {len(names)} "
              f"({', '.join(np.array(names)[out_all]) or 'none'}); "
              f"of the 13: {out_all[[fitted[r] for r in ROLES]].sum()}")


def fit_runs(args):
    """The --fit runs of part 1: each foreign BVH onto the character (its own skeleton), then
    onto its rest mesh as an OBJ (the shape alone)."""
    return [(bvh, args.character) for bvh in args.bvh] + [(bvh, "meshout.obj (the shape alone)")
                                                         for bvh in args.bvh]


# ---------------------------------------------------------------- part 2: deformation
def pose_parents(parents, pos, height):
    """The joint each joint is posed from in the random poses: its parent, but for a joint that
    hangs from a root and sits where a leaf of another chain ends (within 0.5 % of the height):
    that leaf (`ik_parents` without its second rule, as the poses were measured). An IK rig's
    foot hangs from the root on the floor, and its IK solver keeps it at the end of its leg
    (Quaternius' `Foot.L` at `LowerLeg.L_end`); posed from the root, every random pose would
    tear the artist's own foot from the leg, by up to the leg's length."""
    return ik_parents(parents, pos, height, along_bone=False)


def random_pose(parents, pos, rng):
    """D_j of every joint turned about its rest position by a random axis and angle up to 45
    degrees, after the joint it is posed from (`parents`, from pose_parents). The turns are
    drawn in joint order whatever that order."""
    turns = []
    for j in range(len(parents)):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = np.radians(rng.uniform(0, 45))
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        turn = np.eye(4)
        turn[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        turn[:3, 3] = pos[j] - turn[:3, :3] @ pos[j]
        turns.append(turn)
    motions = [None] * len(parents)

    def posed(j):
        if motions[j] is None:
            p = parents[j]
            motions[j] = (posed(p) if p >= 0 else np.eye(4)) @ turns[j]
        return motions[j]
    return np.array([posed(j) for j in range(len(parents))])


def skin(weights, motions, rest):
    """Linear blend skinning: v' = sum_j weights[v, j] motions[j] v."""
    moved = np.einsum("jab,vb->jva", motions[:, :3, :3], rest) + motions[:, None, :3, 3]
    return np.einsum("vj,jva->va", weights, moved)


def measure(args, gl, rig, rest, height, weights):
    """Deformation of `weights` (vertices x the artist's joints; a zero row stays) against the
    artist's: per animation frame and per random pose, each vertex's distance / height."""
    stay = ~rig["weights"].any(1)
    still = ~weights.any(1)

    def compare(motions):
        artist = np.where(stay[:, None], rest, skin(rig["weights"], motions, rest))
        return np.linalg.norm(artist - np.where(still[:, None], rest, skin(weights, motions, rest)),
                              axis=1) / height

    inverse = [np.linalg.inv(m) for m in rig["rest_world"]]
    anim = [compare(np.array([world[n] @ i for n, i in zip(rig["nodes"], inverse)]))
            for world in (gl.world(rig["order"], rig["parent"], trs) for trs in animation_frames(gl))]
    rng = np.random.default_rng(args.seed)
    posed_from = pose_parents(rig["parents"], rig["positions"], height)
    poses = [compare(random_pose(posed_from, rig["positions"], rng)) for _ in range(args.poses)]
    result = {}
    for key, what, d in (("anim", f"animation ({len(anim)} frames)", anim),
                         ("poses", f"random poses ({len(poses)})", poses)):
        d = np.array(d)
        if len(d) and args.worst:
            top = np.argsort(d.max(0))[::-1][:args.worst]
            for v in top:
                def joints(row):
                    order = np.argsort(row)[::-1][:3]
                    return ", ".join(f"{rig['names'][j]} {row[j]:.2f}" for j in order if row[j] > 0.005)
                print(f"      vertex {v} at {np.round(rest[v] / height, 3)} off {d[:, v].max():.4f}: "
                      f"artist {joints(rig['weights'][v])}; ours {joints(weights[v])}")
        result[key] = (d.mean(), d.max()) if len(d) else None
        print(f"   {what:<24} " + (f"mean {d.mean():.5f}  max {d.max():.5f}  (worst frame's mean "
                                    f"{d.mean(1).max():.5f}) of the height" if len(d) else "none"))
    return result


def deformation(args, gl, rig, rest, height, out, error, bone_joint, mode, seconds):
    """Part 2, from the program's run on the artist's skeleton in `out`."""
    print(f"\n-- deformation, --weights {mode}: personviewer {args.character} {out}/artist.bvh --write "
          f"--weights {mode} (the artist's skeleton: {len(rig['names'])} joints, {len(bone_joint)} "
          f"bones); rig time (whole --write, median of {len(seconds)}) {np.median(seconds):.3f} s")
    if error:
        print(f"   the program failed: {error}")
        return None
    w = np.loadtxt(os.path.join(out, "W.out"), ndmin=2)[:, 1:]
    ours = np.zeros((len(w), len(rig["names"])))
    np.add.at(ours.T, bone_joint, w.T)                      # bone p -> c moves with joint p
    unweighted = int((~w.any(1)).sum())
    print(f"   W.out: {len(w)} rows of {w.shape[1]} bones; all-zero rows (unweighted): "
          f"{unweighted}; vertices the artist leaves unweighted: {int((~rig['weights'].any(1)).sum())}")
    return dict(label=mode, unweighted=unweighted, seconds=float(np.median(seconds)),
                **measure(args, gl, rig, rest, height, ours))


def blender(args, gl, rig, rest, height, rest_obj, tmp, how):
    """Part 2 for Blender's automatic weights (scripts/blender_auto_weights.py)."""
    out = os.path.join(tmp, f"blender-{how}.npz")
    cmd = [args.blender, os.path.join(REPO, "scripts", "blender_auto_weights.py"), args.character,
           rest_obj, out] + (["--merge"] if how == "joined" else [])
    if args.deforming_only:
        keep = os.path.join(tmp, "deform-bones.txt")
        open(keep, "w").write("".join(rig["names"][j] + "\n" for j in deforming_joints(rig)))
        cmd += ["--deform-bones", keep]
    print(f"\n-- deformation, Blender's automatic weights ({how}): {' '.join(cmd)}")
    r = subprocess.run(cmd, capture_output=True, text=True)
    said = [line for line in (r.stdout + r.stderr).splitlines()
            if line.startswith("blender_auto_weights:") or re.search(r"heat|fail|error", line, re.I)]
    for line in said:
        print(f"   {line}")
    if r.returncode != 0 or not os.path.exists(out):
        print(f"   Blender failed (exit {r.returncode}): {(r.stderr or r.stdout).strip()[-400:]}")
        return None
    b = np.load(out)
    column = {name: j for j, name in enumerate(rig["names"])}
    weights = np.zeros((len(rest), len(rig["names"])))
    by_position = []
    for k, (name, head) in enumerate(zip(b["bones"], b["heads"])):
        j = column.get(str(name))
        if j is None:
            d = np.linalg.norm(rig["positions"] - head, axis=1)
            j = int(np.argmin(d)) if d.min() < 1e-4 * height else None
            by_position.append(f"{name}->{rig['names'][j] if j is not None else '?'}")
        if j is None:
            print(f"   Blender's bone {name} is no joint of the artist's: its weights left out")
            continue
        weights[:, j] += b["weights"][:, k]
    if by_position:
        print(f"   bones matched by head position: {', '.join(by_position)}")
    unweighted = int((~weights.any(1)).sum())
    print(f"   our vertices without Blender's weight (they stay): {unweighted}; Blender's unweighted "
          f"vertices: {int(b['blender_unweighted'])} of {int(b['blender_vertices'])}; our vertices "
          f"unmapped: {int(b['unmapped'])}")
    return dict(label=f"Blender, {how}", unweighted=unweighted, seconds=float(b["seconds"]),
                unmapped=int(b["unmapped"]), **measure(args, gl, rig, rest, height, weights))


def deforming_joints(rig):
    """The joints carrying some of the artist's weight and their ancestors, in rig order."""
    keep = set()
    for j in np.where(rig["weights"].any(0))[0]:
        while j >= 0 and j not in keep:
            keep.add(int(j))
            j = rig["parents"][j]
    return sorted(keep)


def deforming_rig(rig):
    """`rig` with only deforming_joints(rig) (names, parents renumbered, positions), the kept
    joints' original indices, and the End Sites (new index -> position) of the kept joints that
    lose all their children: at the farthest of their children that are leaves (the `_end` null
    of an FBX exporter marks where the bone ends), else none (half the parent's bone, as any leaf)."""
    keep = deforming_joints(rig)
    renumber = {j: k for k, j in enumerate(keep)}
    parents, pos = rig["parents"], rig["positions"]
    kids = [[c for c in range(len(parents)) if parents[c] == j] for j in range(len(parents))]
    ends = {}
    for j in keep:
        if kids[j] and not any(c in renumber for c in kids[j]):
            leaves = [c for c in kids[j] if not kids[c] and np.linalg.norm(pos[c] - pos[j]) > 0]
            if leaves:
                ends[renumber[j]] = pos[max(leaves, key=lambda c: np.linalg.norm(pos[c] - pos[j]))]
    return dict(names=[rig["names"][j] for j in keep],
                parents=[renumber[parents[j]] if parents[j] >= 0 else -1 for j in keep],
                positions=pos[keep]), np.array(keep), ends


def table(args, vertices, rows):
    print("\n| character | vertices | weights | animation mean | animation max | random poses mean "
          "| random poses max | unweighted | rig time (s) |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    pair = lambda v: ("–", "–") if v is None else (f"{v[0]:.5f}", f"{v[1]:.5f}")
    for r in rows:
        if r is None:
            continue
        print(f"| {os.path.basename(args.character)} | {vertices} | {r['label']} | "
              f"{' | '.join(pair(r['anim']))} | {' | '.join(pair(r['poses']))} | {r['unweighted']} | "
              f"{r['seconds']:.3f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("character")
    ap.add_argument("bvh", nargs="*")
    ap.add_argument("--poses", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--program", default=os.path.join(REPO, "target", "release", "personviewer"))
    ap.add_argument("--weights", nargs="+", choices=["visible", "robust"], default=["visible"])
    ap.add_argument("--time-runs", type=int, default=3)
    ap.add_argument("--blender", metavar="PYTHON")
    ap.add_argument("--blender-import", choices=["joined", "split", "both"], default="both")
    ap.add_argument("--deforming-only", action="store_true")
    ap.add_argument("--worst", type=int, default=0, metavar="K")
    ap.add_argument("--leaf-ends", choices=["mesh", "half"], default="mesh")
    args = ap.parse_args()
    first = ["--weights", args.weights[0]]
    gl = Gltf(args.character)
    rig = artist_rig(gl)
    built = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(os.path.getmtime(args.program)))
    with tempfile.TemporaryDirectory() as tmp:
        artist_dir = tempfile.mkdtemp(dir=tmp)
        bvh = os.path.join(artist_dir, "artist.bvh")
        if args.deforming_only:
            sub, keep, ends = deforming_rig(rig)
            bone_joint = keep[write_artist_bvh(bvh, {**sub, "rest": rig["rest"], "triangles": rig["triangles"]}, np.ptp(rig["rest"][:, 1]),
                                                ends, args.leaf_ends)]
            print(f"deforming skeleton only: {len(keep)} of the {len(rig['names'])} skin joints "
                  f"(left out: {', '.join(n for j, n in enumerate(rig['names']) if j not in keep) or 'none'})")
        else:
            bone_joint = write_artist_bvh(bvh, rig, np.ptp(rig["rest"][:, 1]), None, args.leaf_ends)
        artist = {}
        for k, mode in enumerate(args.weights):
            out = artist_dir if k == 0 else tempfile.mkdtemp(dir=tmp)
            if k:
                shutil.copy(bvh, out)
            seconds = []
            error = run_program(args.program, args.character, os.path.join(out, "artist.bvh"), out,
                                "--weights", mode, timing=seconds)
            for _ in range(args.time_runs - 1 if error is None else 0):
                run_program(args.program, args.character, os.path.join(out, "artist.bvh"), out,
                            "--weights", mode, timing=seconds)
            artist[mode] = (out, error, seconds)
        artist_error = artist[args.weights[0]][1]
        fits = []
        for foreign in args.bvh:
            out = tempfile.mkdtemp(dir=tmp)
            fits.append((out, run_program(args.program, args.character, foreign, out, "--fit", *first)))
        ran = [d for d, e in [(artist_dir, artist_error)] + fits if e is None]
        if not ran:
            sys.exit(f"{args.character}: the program failed on every run ({artist_error})")
        rest_obj = os.path.join(ran[0], "meshout.obj")
        for foreign in args.bvh:
            out = tempfile.mkdtemp(dir=tmp)
            fits.append((out, run_program(args.program, rest_obj, foreign, out, "--fit", *first)))
        rest, triangles = read_obj(rest_obj)
        height = np.ptp(rest[:, 1])
        print(f"== {args.character}: {len(rest)} vertices, {len(triangles)} triangles, height "
              f"{height:.4g}, {len(rig['names'])} skin joints; {args.program} (built {built})")
        if len(rest) != len(rig["rest"]):
            sys.exit(f"meshout.obj has {len(rest)} vertices, the glTF {len(rig['rest'])}")
        print(f"reader check: the artist's skinning at rest against meshout.obj, max "
              f"{np.abs(rig['rest'] - rest).max() / height:.2e} of the height")
        if args.bvh:
            joint_placement(args, rig, rest, triangles, height, fits)
        rows = [deformation(args, gl, rig, rest, height, out, error, bone_joint, mode, seconds)
                for mode, (out, error, seconds) in artist.items()]
        if args.blender:
            for how in (["joined", "split"] if args.blender_import == "both" else [args.blender_import]):
                rows.append(blender(args, gl, rig, rest, height, rest_obj, tmp, how))
        table(args, len(rest), rows)


if __name__ == "__main__":
    main()
