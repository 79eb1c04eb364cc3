#!/usr/bin/env python3
"""Compares personviewer's rig of a skinned glTF character with the artist's own rig.

    python3 scripts/character_compare.py CHARACTER.glb FOREIGN.bvh [FOREIGN2.bvh ...]
                                         [--poses 8] [--seed 1] [--program PATH]

Needs numpy (no bpy), e.g. `python3 -m venv /work/venv-char && /work/venv-char/bin/pip install
numpy`, then run it with /work/venv-char/bin/python. The program defaults to
target/release/personviewer of this repository. The GLB (or a .gltf with its buffers) is read
here: JSON and BIN chunks, accessors, the node hierarchy (TRS or matrix), the first skin's
joints and inverseBindMatrices, JOINTS_n/WEIGHTS_n, the first animation (LINEAR and STEP;
CUBICSPLINE is approximated by its key values, linearly). Two parts are printed:

1. Joint placement. For each foreign BVH, `personviewer CHARACTER BVH --fit --write` fits the
   BVH into the mesh; the fitted rest skeleton (sums of OFFSETs) is read from motionout.bvh.
   In it and in the artist's skeleton (the skin's joints at rest, world origins of their nodes)
   13 joints are found by structure (`humanoid`, End Sites left out): the two lowest leaves are
   the feet, the two other leaves reaching farthest sideways the hands, the highest remaining
   leaf the head. A leg is the chain from the joint both feet hang from; its ankle is the end of
   the run of bones pointing down, the knee and hip the two distinct joints above it. An arm's
   wrist is the joint where its leaves (the fingers) meet, the elbow and shoulder (upper-arm
   joint) the two distinct joints above it. Left is the side of up x forward, forward being
   where the toes point (+Z when no toes). Names are hints only: within a chain found by
   structure, a joint whose name alone matches a role ("LeftUpLeg", "thigh", "ForeArm", ...)
   takes it. Printed: each joint's distance as a fraction of the height (the rest mesh's bounding
   box, from meshout.obj), mean and worst, and how many joints lie outside the mesh (a point is
   inside when most of 3 rays cross the surface an odd number of times).
2. Deformation. The artist's skeleton is written as a BVH (one ROOT per root joint, a JOINT per
   skin joint, OFFSET = rest position minus the parent's, an End Site continuing a leaf's bone by
   half its length) and rigged with `--write`. For P random poses (each joint turned about a
   random axis by up to 45 degrees about its rest position, seeded) and up to 30 evenly spaced
   times of the file's animation, both skinnings move the rest mesh of meshout.obj with the same
   joint motions D_j = G_j(t) G_j(rest)^-1: the artist's, v' = sum_j w_j D_j v (its weights
   normalised, as the program reads them; a vertex without weights stays), and ours (spec §3, §7
   `b`), v' = sum_b W_b D_parent(b) v with W.out's full rows. Printed: mean and max distance
   between the two as a fraction of the height, for the animation and the random poses, and how
   many rows of W.out are all zero. A first line checks this reader against the program's: the
   artist's skinning at rest against meshout.obj.
"""

import argparse
import base64
import json
import os
import re
import struct
import subprocess
import sys
import tempfile

try:
    import numpy as np
except ImportError:
    sys.exit("character_compare.py needs numpy: python3 -m venv VENV && VENV/bin/pip install numpy")

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROLES = ["left hip", "right hip", "left knee", "right knee", "left ankle", "right ankle",
         "left shoulder", "right shoulder", "left elbow", "right elbow", "left wrist",
         "right wrist", "head"]
NAME_HINTS = {"hip": r"up_?leg$|thigh|upper_?leg|femur", "knee": r"(?<!up)(?<!upper)leg$|knee|shin|calf|crus",
              "ankle": r"foot$|ankle", "shoulder": r"(?<!fore)(?<!lower)arm$|upper_?arm|humerus",
              "elbow": r"fore_?arm$|elbow|lower_?arm", "wrist": r"hand$|wrist", "head": r"head$"}


# ---------------------------------------------------------------- glTF
class Gltf:
    def __init__(self, path):
        data = open(path, "rb").read()
        self.buffers = []
        if data[:4] == b"glTF":
            length, _ = struct.unpack_from("<II", data, 12)
            self.json = json.loads(data[20:20 + length])
            at = 20 + length
            if at + 8 <= len(data):
                bin_length, _ = struct.unpack_from("<II", data, at)
                self.buffers.append(data[at + 8:at + 8 + bin_length])
        else:
            self.json = json.loads(data)
        for k, b in enumerate(self.json.get("buffers", [])):
            uri = b.get("uri")
            if uri is None and k == 0 and self.buffers:
                continue
            raw = (base64.b64decode(uri.split(",", 1)[1]) if uri.startswith("data:")
                   else open(os.path.join(os.path.dirname(path), uri), "rb").read())
            self.buffers.insert(k, raw)
        self.nodes = self.json["nodes"]

    def accessor(self, i):
        a = self.json["accessors"][i]
        width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
        dtype = np.dtype({5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4",
                          5126: "<f4"}[a["componentType"]])
        if "sparse" in a:
            raise SystemExit("sparse accessors are not read by this script")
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


def quat_matrix(q):
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def trs_matrix(t, r, s):
    m = np.eye(4)
    m[:3, :3] = quat_matrix(r) * np.asarray(s, float)
    m[:3, 3] = t
    return m


def rest_trs(node):
    return {"translation": node.get("translation", [0, 0, 0]),
            "rotation": node.get("rotation", [0, 0, 0, 1]), "scale": node.get("scale", [1, 1, 1])}


def world_matrices(gl, order, parent, trs=None):
    """World transform of every scene node; `trs` overrides some nodes' TRS (an animation)."""
    world = {}
    for n in order:
        node = gl.nodes[n]
        if "matrix" in node and not (trs and n in trs):
            local = np.array(node["matrix"], float).reshape(4, 4).T
        else:
            p = dict(rest_trs(node), **(trs or {}).get(n, {}))
            local = trs_matrix(p["translation"], p["rotation"], p["scale"])
        world[n] = (world[parent[n]] if parent[n] >= 0 else np.eye(4)) @ local
    return world


def artist_rig(gl):
    """The first skin: its joints (nodes), parents (nearest joint ancestor), rest positions, and
    per vertex of the program's mesh (its order of §15) the bind position and joint weights."""
    order, parent = gl.scene_order()
    world = world_matrices(gl, order, parent)
    skin = gl.json["skins"][0]
    joints = sorted(skin["joints"], key=order.index)          # depth first, as the walk meets them
    index = {n: k for k, n in enumerate(joints)}
    parents = []
    for n in joints:
        a = parent[n]
        while a >= 0 and a not in index:
            a = parent[a]
        parents.append(index.get(a, -1))
    skin_slot = [index[n] for n in skin["joints"]]
    ibm = (gl.accessor(skin["inverseBindMatrices"]) if "inverseBindMatrices" in skin
           else np.tile(np.eye(4), (len(joints), 1, 1)))
    rest_skin = np.array([world[n] @ ibm[skin["joints"].index(n)] for n in joints])
    bind, weights, rest = [], [], []
    for n in order:
        node = gl.nodes[n]
        if "mesh" not in node:
            continue
        for prim in gl.json["meshes"][node["mesh"]]["primitives"]:
            if prim.get("mode", 4) not in (4, 5, 6):
                continue
            pos = gl.accessor(prim["attributes"]["POSITION"])
            w = np.zeros((len(pos), len(joints)))
            s = 0
            while node.get("skin") == 0 and f"JOINTS_{s}" in prim["attributes"]:
                jj = gl.accessor(prim["attributes"][f"JOINTS_{s}"]).astype(int)
                ww = gl.accessor(prim["attributes"][f"WEIGHTS_{s}"])
                for k in range(4):
                    np.add.at(w, (np.arange(len(pos)), np.array(skin_slot)[jj[:, k]]), ww[:, k])
                s += 1
            total = w.sum(1, keepdims=True)
            w = np.where(total > 0, w / np.where(total > 0, total, 1), 0)
            skinned = np.einsum("vj,jab->vab", w, rest_skin) if s else np.zeros((len(pos), 4, 4))
            m = np.where(total[:, :, None] > 0, skinned, world[n])
            rest.append(np.einsum("vab,vb->va", m, np.c_[pos, np.ones(len(pos))])[:, :3])
            bind.append(pos)
            weights.append(w)
    names = [gl.nodes[n].get("name") or f"node{n}" for n in joints]
    positions = np.array([world[n][:3, 3] for n in joints])
    return dict(nodes=joints, names=names, parents=parents, positions=positions,
                weights=np.vstack(weights), rest=np.vstack(rest), order=order, parent=parent,
                world=world)


def animation_frames(gl, count=30):
    """Up to `count` evenly spaced times of the first animation: per time, node -> TRS."""
    anims = gl.json.get("animations", [])
    if not anims:
        return []
    channels = []
    for c in anims[0]["channels"]:
        sampler = anims[0]["samplers"][c["sampler"]]
        if c["target"].get("node") is None or c["target"]["path"] == "weights":
            continue
        times = gl.accessor(sampler["input"])[:, 0]
        values = gl.accessor(sampler["output"])
        mode = sampler.get("interpolation", "LINEAR")
        if mode == "CUBICSPLINE":
            values = values[1::3]
        channels.append((c["target"]["node"], c["target"]["path"], times, values, mode))
    keys = np.unique(np.concatenate([c[2] for c in channels]))
    frames = []
    for t in np.linspace(keys[0], keys[-1], min(count, len(keys))):
        trs = {}
        for node, path, times, values, mode in channels:
            k = int(np.clip(np.searchsorted(times, t, "right") - 1, 0, len(times) - 1))
            a, b = values[k], values[min(k + 1, len(times) - 1)]
            u = 0.0 if mode == "STEP" or k + 1 >= len(times) else (t - times[k]) / (times[k + 1] - times[k])
            if path == "rotation":
                b = -b if np.dot(a, b) < 0 else b
                theta = np.arccos(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))
                value = (a if theta < 1e-9 else
                         (np.sin((1 - u) * theta) * a + np.sin(u * theta) * b) / np.sin(theta))
            else:
                value = (1 - u) * a + u * b
            trs.setdefault(node, {})[path] = value
        frames.append(trs)
    return frames


# ---------------------------------------------------------------- the program's files
def run_program(program, mesh, bvh, out, *extra):
    """Runs personviewer --write into `out`; None on success, else its error line."""
    r = subprocess.run([program, mesh, bvh, "--write", "--out-dir", out, "--quiet", *extra],
                       capture_output=True, text=True)
    if r.returncode == 0:
        return None
    lines = (r.stderr or r.stdout).strip().splitlines()
    return f"exit {r.returncode}: " + (lines[-1] if lines else "(no message)")


def read_obj(path):
    vertices, triangles = [], []
    for line in open(path):
        f = line.split()
        if f and f[0] == "v":
            vertices.append([float(x) for x in f[1:4]])
        elif f and f[0] == "f":
            corners = [int(c.split("/")[0]) - 1 for c in f[1:]]
            triangles += [[corners[0], corners[k], corners[k + 1]] for k in range(1, len(corners) - 1)]
    return np.array(vertices), np.array(triangles)


def read_bvh(path):
    """Rest skeleton of a BVH: names, parents, End Site flags, world positions (sums of OFFSETs)."""
    names, parents, ends, positions, stack, pending = [], [], [], [], [], None
    tokens = open(path).read().split("MOTION")[0].split()
    k = 0
    while k < len(tokens):
        t = tokens[k]
        if t in ("ROOT", "JOINT") or t == "End":
            pending = (tokens[k + 1] if t != "End" else names[stack[-1]] + "_end", t == "End")
            k += 1
        elif t == "{":
            names.append(pending[0])
            ends.append(pending[1])
            parents.append(stack[-1] if stack else -1)
            stack.append(len(names) - 1)
            positions.append(np.zeros(3))
        elif t == "}":
            stack.pop()
        elif t == "OFFSET":
            me = stack[-1]
            offset = np.array([float(x) for x in tokens[k + 1:k + 4]])
            positions[me] = offset + (positions[parents[me]] if parents[me] >= 0 else 0)
            k += 3
        k += 1
    return names, parents, ends, np.array(positions)


def write_artist_bvh(path, rig, height):
    """The artist's skeleton as a BVH; returns, per bone in §2's order, the joint it moves with."""
    names, parents, pos = rig["names"], rig["parents"], rig["positions"]
    children = [[c for c in range(len(names)) if parents[c] == j] for j in range(len(names))]
    seen, lines, bone_joint = {}, [], []

    def unique(name):
        name = re.sub(r"\s+", "_", name)
        seen[name] = seen.get(name, 0) + 1
        return name if seen[name] == 1 else f"{name}_{seen[name]}"

    def node(j, depth):
        tab, p = "\t" * depth, parents[j]
        offset = pos[j] - pos[p] if p >= 0 else pos[j]
        lines.append(f"{tab}{'JOINT' if p >= 0 else 'ROOT'} {unique(names[j])}")
        lines.append(f"{tab}{{\n{tab}\tOFFSET {float(offset[0])!r} {float(offset[1])!r} {float(offset[2])!r}")
        lines.append(f"{tab}\tCHANNELS " + ("6 Xposition Yposition Zposition " if p < 0 else "3 ")
                     + "Zrotation Xrotation Yrotation")
        if p >= 0:
            bone_joint.append(p)
        for c in children[j]:
            node(c, depth + 1)
        if not children[j]:
            d = pos[j] - pos[p] if p >= 0 else np.array([0.0, 0.2 * height, 0.0])
            end = 0.5 * d if np.linalg.norm(d) > 0 else np.array([0.0, 0.05 * height, 0.0])
            lines.append(f"{tab}\tEnd Site\n{tab}\t{{\n{tab}\t\tOFFSET {float(end[0])!r} {float(end[1])!r} {float(end[2])!r}\n{tab}\t}}")
            bone_joint.append(j)
        lines.append(f"{tab}}}")

    roots = [j for j in range(len(names)) if parents[j] < 0]
    for r in roots:
        node(r, 0)
    channels = 3 * len(names) + 3 * len(roots)
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.0333333", " ".join(["0"] * channels)]
    open(path, "w").write("HIERARCHY\n" + "\n".join(lines) + "\n")
    return np.array(bone_joint)


# ---------------------------------------------------------------- part 1: joint placement
def humanoid(names, parents, pos, height, forward=None):
    """The 13 joints of ROLES (node indices) found by structure, names as hints; and forward."""
    n = len(names)
    kids = [[c for c in range(n) if parents[c] == j] for j in range(n)]
    leaves = [j for j in range(n) if not kids[j]]
    path = lambda j: path(parents[j]) + [j] if j >= 0 else []
    flat = lambda v: np.array([v[0], 0.0, v[2]])

    def lca(nodes):
        paths = [path(j) for j in nodes]
        common = [a for a in paths[0] if all(a in p for p in paths)]
        return common[-1]

    def below(j):
        return {j}.union(*[below(c) for c in kids[j]])

    def hint(chain, role, picked):
        found = [j for j in chain if re.search(NAME_HINTS[role], names[j].split(":")[-1].lower())]
        return found[0] if len(found) == 1 else picked

    def two_above(chain, j):
        """The two joints above j on its chain at distinct places."""
        above, at = [], pos[j]
        for a in reversed(chain[:chain.index(j)]):
            if np.linalg.norm(pos[a] - at) > 1e-4 * height:
                above.append(a)
                at = pos[a]
        return (above + [chain[0]] * 2)[:2]

    foot1 = min(leaves, key=lambda j: pos[j][1])
    foot2 = min((j for j in leaves if np.linalg.norm(flat(pos[j] - pos[foot1])) > 0.05 * height),
                key=lambda j: pos[j][1])
    legs_top = lca([foot1, foot2])
    limbs, taken, toes = [], set(), []
    for foot in (foot1, foot2):
        chain = path(foot)[path(foot).index(legs_top):]
        ankle, seen_down = foot, False
        for a, b in zip(chain, chain[1:]):
            d = pos[b] - pos[a]
            if np.linalg.norm(d) < 1e-6 * height:
                continue
            if abs(d[1]) > np.linalg.norm(flat(d)):
                seen_down = True
            elif seen_down:
                ankle = a
                break
        ankle = hint(chain[1:], "ankle", ankle)
        knee, hip = two_above(chain, ankle)
        limbs.append(dict(hip=hint(chain[1:], "hip", hip), knee=hint(chain[1:], "knee", knee), ankle=ankle))
        taken |= below(chain[1])
        if foot != ankle:
            toes.append(flat(pos[foot] - pos[ankle]))
    centre = flat(pos[legs_top])
    rest = [j for j in leaves if j not in taken]
    hand1 = max(rest, key=lambda j: np.linalg.norm(flat(pos[j]) - centre))
    hand2 = max((j for j in rest if np.dot(flat(pos[j]) - centre, flat(pos[hand1]) - centre) < 0),
                key=lambda j: np.linalg.norm(flat(pos[j]) - centre))
    arms_top = lca([hand1, hand2])
    arms = []
    for hand in (hand1, hand2):
        chain = path(hand)[path(hand).index(arms_top):]
        arm = below(chain[1])
        wrist = hint(chain[1:], "wrist", lca([j for j in leaves if j in arm]))
        elbow, shoulder = two_above(chain, wrist)
        arms.append(dict(shoulder=hint(chain[1:], "shoulder", shoulder),
                         elbow=hint(chain[1:], "elbow", elbow), wrist=wrist))
        taken |= arm
    rest = [j for j in leaves if j not in taken]
    top = max(rest, key=lambda j: pos[j][1])
    head = lca([j for j in rest if np.linalg.norm(pos[j] - pos[top]) < 0.15 * height])
    head = hint(path(top), "head", head)
    if forward is None and toes:
        forward = np.mean(toes, axis=0)
    forward = forward / np.linalg.norm(forward) if forward is not None and np.linalg.norm(forward) > 0 else np.array([0.0, 0, 1])
    left = np.cross([0.0, 1.0, 0.0], forward)
    found = {"head": head}
    for pair, part in ((limbs, "hip"), (arms, "shoulder")):
        pair = sorted(pair, key=lambda l: -np.dot(pos[l[part]] - centre, left))
        for side, limb in zip(("left", "right"), pair):
            found.update({f"{side} {k}": v for k, v in limb.items()})
    return found, forward


def outside(points, vertices, triangles):
    """Which points lie outside the mesh: most of 3 rays cross its surface an even number of times."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    e1, e2 = b - a, c - a
    votes = np.zeros(len(points), int)
    for d in np.array([[0.31, 0.93, 0.17], [-0.72, 0.11, 0.68], [0.23, -0.57, -0.79]]):
        h = np.cross(d, e2)
        det = np.einsum("tk,tk->t", e1, h)
        det = np.where(np.abs(det) < 1e-300, np.nan, det)
        s = points[:, None, :] - a[None]
        u = np.einsum("ptk,tk->pt", s, h) / det
        q = np.cross(s, e1[None])
        v = np.einsum("k,ptk->pt", d, q) / det
        t = np.einsum("tk,ptk->pt", e2, q) / det
        hits = (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        votes += hits.sum(1) % 2 == 0
    return votes >= 2


def joint_placement(args, rig, rest, triangles, height, fits):
    """Part 1: `fits` holds, per foreign BVH, its --fit run's folder and error (None when it ran)."""
    artist, forward = humanoid(rig["names"], rig["parents"], rig["positions"], height)
    art_out = outside(rig["positions"][[artist[r] for r in ROLES]], rest, triangles)
    print(f"artist's 13 joints outside the mesh: {art_out.sum()} "
          f"({', '.join(r for r, o in zip(ROLES, art_out) if o) or 'none'})")
    for bvh, (out, error) in zip(args.bvh, fits):
        print(f"\n-- {os.path.basename(bvh)}: personviewer {args.character} {bvh} --fit --write")
        if error:
            print(f"   the program failed: {error}")
            continue
        names, parents, ends, pos = read_bvh(os.path.join(out, "motionout.bvh"))
        keep = [j for j in range(len(names)) if not ends[j]]
        renumber = {j: k for k, j in enumerate(keep)}
        jnames, pos = [names[j] for j in keep], pos[keep]
        fitted, _ = humanoid(jnames, [renumber.get(parents[j], -1) for j in keep], pos, height)
        print(f"   {'joint':<15} {'fitted joint':<22} {'artist joint':<26} distance/height")
        dist = []
        for role in ROLES:
            dist.append(np.linalg.norm(pos[fitted[role]] - rig["positions"][artist[role]]) / height)
            print(f"   {role:<15} {jnames[fitted[role]]:<22} {rig['names'][artist[role]]:<26} {dist[-1]:.4f}")
        print(f"   mean {np.mean(dist):.4f}, worst {max(dist):.4f} ({ROLES[int(np.argmax(dist))]})")
        out_all = outside(pos, rest, triangles)
        print(f"   fitted joints outside the mesh: {out_all.sum()} of {len(keep)} "
              f"({', '.join(n for n, o in zip(jnames, out_all) if o) or 'none'}); "
              f"of the 13: {out_all[[fitted[r] for r in ROLES]].sum()}")


# ---------------------------------------------------------------- part 2: deformation
def random_pose(parents, pos, rng):
    """D_j for every joint turned about its rest position by a random axis, angle up to 45 degrees."""
    motions = []
    for j, p in enumerate(parents):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = np.radians(rng.uniform(0, 45))
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        turn = np.eye(4)
        turn[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        turn[:3, 3] = pos[j] - turn[:3, :3] @ pos[j]
        motions.append((motions[p] if p >= 0 else np.eye(4)) @ turn)   # parents come first
    return np.array(motions)


def skin(weights, motions, rest):
    moved = np.einsum("jab,vb->jva", motions[:, :3, :3], rest) + motions[:, None, :3, 3]
    return np.einsum("vj,jva->va", weights, moved)


def deformation(args, gl, rig, rest, height, out, error, bone_joint):
    """Part 2: the artist's rig against ours from the artist's skeleton (its run in `out`)."""
    print(f"\n-- deformation: personviewer {args.character} {os.path.join(out, 'artist.bvh')} --write "
          f"(the artist's skeleton: {len(rig['names'])} joints, {len(bone_joint)} bones)")
    if error:
        print(f"   the program failed: {error}")
        return
    w = np.loadtxt(os.path.join(out, "W.out"), ndmin=2)[:, 1:]
    ours = np.zeros((len(w), len(rig["names"])))
    for b, j in enumerate(bone_joint):
        ours[:, j] += w[:, b]
    stay = ~rig["weights"].any(1)
    print(f"   W.out: {len(w)} rows of {w.shape[1]} bones; all-zero rows (unweighted): "
          f"{int((~w.any(1)).sum())}; vertices the artist leaves unweighted: {int(stay.sum())}")

    def compare(motions):
        artist = skin(rig["weights"], motions, rest)
        artist[stay] = rest[stay]
        return np.linalg.norm(artist - skin(ours, motions, rest), axis=1) / height

    rest_inverse = [np.linalg.inv(rig["world"][n]) for n in rig["nodes"]]
    anim = []
    for trs in animation_frames(gl):
        world = world_matrices(gl, rig["order"], rig["parent"], trs)
        anim.append(compare(np.array([world[n] @ inv for n, inv in zip(rig["nodes"], rest_inverse)])))
    rng = np.random.default_rng(args.seed)
    poses = [compare(random_pose(rig["parents"], rig["positions"], rng)) for _ in range(args.poses)]
    for what, d in ((f"animation ({len(anim)} frames)", anim), (f"random poses ({len(poses)})", poses)):
        if d:
            d = np.array(d)
            print(f"   {what:<24} mean {d.mean():.5f}  max {d.max():.5f}  "
                  f"(worst frame's mean {d.mean(1).max():.5f}) of the height")
        else:
            print(f"   {what:<24} none")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("character")
    ap.add_argument("bvh", nargs="+")
    ap.add_argument("--poses", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--program", default=os.path.join(REPO, "target", "release", "personviewer"))
    args = ap.parse_args()
    gl = Gltf(args.character)
    rig = artist_rig(gl)
    with tempfile.TemporaryDirectory() as tmp:
        artist_dir = tempfile.mkdtemp(dir=tmp)
        bvh = os.path.join(artist_dir, "artist.bvh")
        bone_joint = write_artist_bvh(bvh, rig, np.ptp(rig["rest"][:, 1]))
        artist_error = run_program(args.program, args.character, bvh, artist_dir)
        fits = []
        for foreign in args.bvh:
            out = tempfile.mkdtemp(dir=tmp)
            fits.append((out, run_program(args.program, args.character, foreign, out, "--fit")))
        ran = [d for d, e in [(artist_dir, artist_error)] + fits if e is None]
        if not ran:
            sys.exit(f"{args.character}: the program failed on every run: {artist_error}")
        rest, triangles = read_obj(os.path.join(ran[0], "meshout.obj"))
        height = np.ptp(rest[:, 1])
        print(f"== {args.character}: {len(rest)} vertices, {len(triangles)} triangles, height "
              f"{height:.4g}; {len(rig['names'])} skin joints")
        if len(rest) != len(rig["rest"]):
            sys.exit(f"meshout.obj has {len(rest)} vertices, the glTF {len(rig['rest'])}")
        print(f"reader check: artist's skinning at rest vs meshout.obj, max "
              f"{np.abs(rig['rest'] - rest).max() / height:.2e} of the height")
        joint_placement(args, rig, rest, triangles, height, fits)
        deformation(args, gl, rig, rest, height, artist_dir, artist_error, bone_joint)


if __name__ == "__main__":
    main()
