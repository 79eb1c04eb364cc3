#!/usr/bin/env python3
"""Structured mutations of real glTF characters, run through the whole program (spec §8, §15).

The cargo-fuzz targets (docs/fuzzing.md) throw bytes at the readers; this throws *valid-looking*
files at every stage after them: each case takes one of the given GLBs, changes one to three
things in its JSON or its binary chunk (a node's scale, rotation, translation or matrix, an
extra child, a skin's joints, an accessor's count, type, component type or offset, a primitive's
mode or attributes, bytes and floats of the binary, a material's texture, an image's MIME type,
an animation's target, a bufferView's length or stride, the scene's nodes, the primitives, a
required extension) and runs `personviewer FILE.glb MOTION.bvh` with --write, --gltf,
--pose-out or --render, with or without --fit and --weights robust. A case fails when the
program exits with anything but 0 or 2, leaves an output behind after exit 2, writes a number
that is not finite into a text output (W.out, the OBJs, the BVH; h.out's `inf` is §5's) after
exit 0, or runs past --timeout seconds. Failing cases are kept under --keep; the others are
deleted.

    python3 scripts/mutate_gltf.py --program target/release/personviewer \\
        --motion assets/figure.bvh --cases 150 --seed 1 CHARACTER.glb ...

Standard library only. Exit status 1 when a case failed.
"""
import argparse
import json
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile


def read_glb(path):
    data = open(path, "rb").read()
    if data[:4] != b"glTF":
        sys.exit(f"{path}: not a GLB")
    length = struct.unpack_from("<I", data, 12)[0]
    document = json.loads(data[20:20 + length])
    at = 20 + length
    binary = b""
    if at < len(data):
        size = struct.unpack_from("<I", data, at)[0]
        binary = data[at + 8:at + 8 + size]
    return document, bytearray(binary)


def write_glb(path, document, binary):
    # NaN and infinity are written as JSON cannot hold them: the reader must refuse the file.
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    blob = bytes(binary) + b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + (8 + len(blob) if blob else 0)
    out = b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(text)) + b"JSON" + text
    if blob:
        out += struct.pack("<I", len(blob)) + b"BIN\0" + blob
    open(path, "wb").write(out)


WILD = [0.0, -0.0, 1e30, -1e30, 1e-30, 1e308, -1.0, 3.0, float("nan"), float("inf")]


def primitives(doc):
    return [p for m in doc.get("meshes", []) for p in m["primitives"]]


def mutate(r, doc, binary):
    """One change to `doc` or `binary`, named; None when the chosen kind does not apply."""
    nodes, accessors, views = doc.get("nodes", []), doc.get("accessors", []), doc.get("bufferViews", [])
    kind = r.randrange(22)
    if kind == 0 and nodes:
        r.choice(nodes)["scale"] = [r.choice(WILD) if r.random() < 0.5 else 0.0 for _ in range(3)]
        return "node scale"
    if kind == 1 and nodes:
        r.choice(nodes)["rotation"] = [r.choice([0.0, 2.0, -1.0, 1e20]) for _ in range(4)]
        return "node rotation"
    if kind == 2 and nodes:
        r.choice(nodes)["translation"] = [r.choice(WILD) for _ in range(3)]
        return "node translation"
    if kind == 3 and nodes:
        node = r.choice(nodes)
        for key in ("rotation", "scale", "translation"):
            node.pop(key, None)
        node["matrix"] = [r.choice([0.0, 1.0, 2.0, -1.0, 1e30]) for _ in range(16)]
        return "node matrix"
    if kind == 4 and len(nodes) > 2:
        a, b = r.sample(range(len(nodes)), 2)
        nodes[a].setdefault("children", []).append(b)
        return "extra child"
    if kind == 5 and doc.get("skins"):
        skin = r.choice(doc["skins"])
        change = r.randrange(4)
        if change == 0:
            r.shuffle(skin["joints"])
        elif change == 1:
            skin["joints"].append(skin["joints"][0])
        elif change == 2:
            skin["joints"].append(len(nodes) + 5)
        else:
            skin.pop("inverseBindMatrices", None)
        return ["skin joints shuffled", "skin joint repeated", "skin joint missing",
                "skin without inverse bind matrices"][change]
    if kind == 6 and accessors:
        a = r.choice(accessors)
        a["count"] = max(0, a["count"] + r.choice([-1, 1, 1000000, -a["count"], 7]))
        return "accessor count"
    if kind == 7 and accessors:
        r.choice(accessors)["componentType"] = r.choice([5120, 5121, 5122, 5123, 5125, 5126, 9999])
        return "accessor componentType"
    if kind == 8 and accessors:
        r.choice(accessors)["byteOffset"] = r.choice([1, 2, 3, 4, 1 << 30])
        return "accessor byteOffset"
    if kind == 9 and accessors:
        r.choice(accessors)["type"] = r.choice(["SCALAR", "VEC2", "VEC3", "VEC4", "MAT4", "MAT2", "BOGUS"])
        return "accessor type"
    if kind == 10 and primitives(doc):
        r.choice(primitives(doc))["mode"] = r.choice([0, 1, 2, 3, 5, 6, 7])
        return "primitive mode"
    if kind == 11 and primitives(doc):
        primitive = r.choice(primitives(doc))
        key = r.choice(list(primitive["attributes"]) + ["indices"])
        if key == "indices":
            primitive.pop("indices", None)
        else:
            primitive["attributes"].pop(key)
        return f"primitive without {key}"
    if kind == 12 and binary:
        for _ in range(r.choice([1, 10, 100])):
            binary[r.randrange(len(binary))] = r.randrange(256)
        return "binary bytes"
    if kind == 13 and len(binary) >= 4:
        for _ in range(r.choice([1, 5])):
            at = r.randrange(len(binary) // 4) * 4
            struct.pack_into("<f", binary, at, r.choice([float("nan"), float("inf"), 3e38, -3e38, 0.0]))
        return "binary floats"
    if kind == 14 and doc.get("materials"):
        pbr = r.choice(doc["materials"]).setdefault("pbrMetallicRoughness", {})
        pbr["baseColorTexture"] = {"index": r.choice([99, -1, 0])}
        return "material texture index"
    if kind == 15 and doc.get("images"):
        r.choice(doc["images"])["mimeType"] = r.choice(["image/gif", "text/plain", "image/png"])
        return "image MIME type"
    if kind == 16 and doc.get("animations"):
        channel = r.choice(r.choice(doc["animations"])["channels"])
        channel["target"]["node"] = r.choice([len(nodes) + 3, 0])
        return "animation target"
    if kind == 17 and views:
        view = r.choice(views)
        view["byteLength"] = r.choice([0, 1, view["byteLength"] * 2, 1 << 31])
        return "bufferView length"
    if kind == 18 and views:
        r.choice(views)["byteStride"] = r.choice([1, 3, 4, 255, 256])
        return "bufferView stride"
    if kind == 19 and doc.get("scenes"):
        doc["scene"] = r.choice([5, 0])
        doc["scenes"][0]["nodes"] = r.choice([[], [len(nodes)], doc["scenes"][0].get("nodes", [])[:1]])
        return "scene nodes"
    if kind == 20 and doc.get("meshes"):
        mesh = r.choice(doc["meshes"])
        mesh["primitives"] = mesh["primitives"] * r.choice([0, 2])
        return "primitives none or twice"
    if kind == 21:
        doc["extensionsRequired"] = [r.choice(["KHR_draco_mesh_compression", "KHR_materials_variants", "BOGUS"])]
        doc["extensionsUsed"] = doc["extensionsRequired"]
        return "extension required"
    return None


def not_finite(path):
    """Whether a text output holds a number that is not finite (but h.out's `inf`: spec §5 writes
    it for a vertex on a bone, h = 1/d² with d = 0)."""
    allowed = {"inf"} if os.path.basename(path) == "h.out" else set()
    with open(path, errors="replace") as f:
        return any(word.lower().lstrip("+") in ("nan", "-nan", "inf", "-inf", "infinity", "-infinity")
                   and word not in allowed for line in f for word in line.split())


def arguments(inputs):
    """The command line both mutators share; `inputs` names the character files."""
    ap = argparse.ArgumentParser(description=sys.modules["__main__"].__doc__.split("\n")[0])
    ap.add_argument(inputs, nargs="+")
    ap.add_argument("--program", default="target/release/personviewer")
    ap.add_argument("--motion", action="append", help="BVH files to play (default: assets/figure.bvh)")
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--keep", default=None, help="folder for failing cases (default: a temporary one, printed)")
    return ap.parse_args()


def run_cases(args, files, make_case, suffix):
    """Run args.cases mutated cases through the program; `make_case(r, source, path)` writes one
    case of the file `source` to `path` and returns what it changed. Exits 1 when a case failed."""
    motions = args.motion or ["assets/figure.bvh"]
    r = random.Random(args.seed)
    keep = args.keep or tempfile.mkdtemp(prefix=f"mutate_{suffix}-")
    failures, statuses = 0, {}
    for case in range(args.cases):
        source = r.choice(files)
        folder = os.path.join(keep, str(case))
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(os.path.join(folder, "out"))
        path = os.path.join(folder, f"in.{suffix}")
        changes = make_case(r, source, path)
        command = [args.program, path, r.choice(motions)]
        if r.random() < 0.5:
            command.append("--fit")
        if r.random() < 0.5:
            command += ["--weights", "robust"]
        action = r.choice(["write", "gltf", "pose", "render"])
        out = os.path.join(folder, "out")
        command += {
            "write": ["--write", "--out-dir", out],
            "gltf": ["--gltf", os.path.join(out, "out.glb")],
            "pose": ["--pose-out", os.path.join(out, "posed.obj"), "--frame", "3"],
            "render": ["--render", os.path.join(out, "picture.png"), "--size", "64x64", "--samples", "1"],
        }[action]
        try:
            ran = subprocess.run(command, capture_output=True, text=True, timeout=args.timeout)
        except subprocess.TimeoutExpired:
            failures += 1
            print(f"case {case}: ran past {args.timeout:g} s ({', '.join(changes)}): {' '.join(command)}")
            continue
        statuses[ran.returncode] = statuses.get(ran.returncode, 0) + 1
        left = os.listdir(out)
        bad = [name for name in left if name.endswith((".out", ".obj", ".bvh")) and not_finite(os.path.join(out, name))]
        why = None
        if ran.returncode not in (0, 2) or (ran.returncode == 2 and left):
            why = f"exit {ran.returncode}" + (f", left {', '.join(left)}" if ran.returncode == 2 and left else "")
        elif ran.returncode == 0 and bad:
            why = f"exit 0 but a number that is not finite in {', '.join(bad)}"
        if why:
            failures += 1
            print(f"case {case}: {why} ({', '.join(changes)}): {' '.join(command)}")
            for line in ran.stderr.splitlines()[-4:]:
                print(f"    {line}")
            continue
        shutil.rmtree(folder)
    shown = ", ".join(f"exit {k}: {v}" for k, v in sorted(statuses.items()))
    print(f"{args.cases} cases from {len(files)} file(s), seed {args.seed}: {failures} failed ({shown})"
          + (f"; kept in {keep}" if failures else ""))
    if not failures and not args.keep:
        shutil.rmtree(keep, ignore_errors=True)
    sys.exit(1 if failures else 0)


def main():
    args = arguments("glb")
    sources = {path: read_glb(path) for path in args.glb}

    def make_case(r, source, path):
        doc, binary = json.loads(json.dumps(sources[source][0])), bytearray(sources[source][1])
        changes = [m for m in (mutate(r, doc, binary) for _ in range(r.choice([1, 1, 2, 3]))) if m]
        write_glb(path, doc, binary)
        return changes

    run_cases(args, args.glb, make_case, "glb")


if __name__ == "__main__":
    main()
