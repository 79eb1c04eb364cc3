#!/usr/bin/env python3
"""Structured mutations of real binary FBX characters, run through the whole program (spec §8, §15).

The byte changes of docs/fuzzing.md mostly make files that ufbx refuses ("Bad DEFLATE data"):
its arrays are compressed, so a flipped byte rarely reaches a reader past ufbx. This reads the
binary FBX's node tree (header, node records, typed properties, zlib arrays), changes one to
three things in it, writes it back and runs `personviewer CASE.fbx MOTION.bvh` with --write,
--gltf, --pose-out or --render, with or without --fit and --weights robust. The changes: an
element of a numeric array (a vertex, a polygon index, a cluster's index or weight, a bind
matrix, a key time or value, a UV, a normal) set to NaN, an infinity, a huge or tiny number,
zero, -1 or past the end; an array cut short, emptied or doubled; a Properties70 number (a
node's translation, rotation, scaling, pivots, the unit scale) set likewise; a connection
removed, duplicated, turned round or pointed at an object that is not there; an object removed
or duplicated. A case fails as in mutate_gltf.py: an exit status but 0 or 2, an output left
after exit 2, a number that is not finite in a text output after exit 0 (W.out, the OBJs, the
BVH; h.out's `inf` is §5's), or a run past --timeout seconds. Failing cases are kept under
--keep; the others are deleted.

    python3 scripts/mutate_fbx.py --program target/release/personviewer \\
        --motion assets/figure.bvh --cases 150 --seed 1 CHARACTER.fbx ...

Standard library only (and mutate_gltf.py beside it, which runs the cases). Exit status 1 when
a case failed.
"""
import copy
import struct
import sys
import zlib

from mutate_gltf import arguments, run_cases

MAGIC = b"Kaydara FBX Binary  \x00"
SCALARS = {"Y": "<h", "C": "<B", "I": "<i", "F": "<f", "D": "<d", "L": "<q"}
ARRAYS = {"f": "f", "d": "d", "l": "q", "i": "i", "b": "B"}


class Node:
    def __init__(self, name, props, children, sentinel):
        self.name, self.props, self.children, self.sentinel = name, props, children, sentinel


def read_fbx(path):
    """(version, top-level nodes, footer bytes) of a binary FBX; properties as [type, value]."""
    data = open(path, "rb").read()
    if not data.startswith(MAGIC):
        sys.exit(f"{path}: not a binary FBX (an ASCII FBX is not mutated)")
    version = struct.unpack_from("<I", data, 23)[0]
    wide = version >= 7500
    head = "<QQQB" if wide else "<IIIB"
    head_len = struct.calcsize(head)

    def prop(at):
        t = chr(data[at])
        at += 1
        if t in SCALARS:
            (v,) = struct.unpack_from(SCALARS[t], data, at)
            return [t, v], at + struct.calcsize(SCALARS[t])
        if t in ARRAYS:
            count, encoding, length = struct.unpack_from("<III", data, at)
            raw = data[at + 12: at + 12 + length]
            if encoding == 1:
                raw = zlib.decompress(raw)
            return [t, list(struct.unpack(f"<{count}{ARRAYS[t]}", raw[: count * struct.calcsize(ARRAYS[t])]))], at + 12 + length
        if t in "SR":
            (length,) = struct.unpack_from("<I", data, at)
            return [t, data[at + 4: at + 4 + length]], at + 4 + length
        sys.exit(f"{path}: property type {t!r} at byte {at - 1}, which FBX does not have")

    def nodes(at, end):
        out = []
        while at < end:
            end_offset, count, _, name_len = struct.unpack_from(head, data, at)
            if end_offset == 0:
                return out, at + head_len + name_len
            name = data[at + head_len: at + head_len + name_len].decode("latin-1")
            at += head_len + name_len
            props = []
            for _ in range(count):
                p, at = prop(at)
                props.append(p)
            children, sentinel = [], False
            if at < end_offset:
                children, at = nodes(at, end_offset)
                sentinel = True
            out.append(Node(name, props, children, sentinel))
            at = end_offset
        return out, at

    top, at = nodes(27, len(data))
    return version, top, data[at:]


def write_fbx(path, version, top, footer):
    wide = version >= 7500
    head = "<QQQB" if wide else "<IIIB"
    null = b"\0" * struct.calcsize(head)
    out = bytearray(MAGIC + b"\x1a\x00" + struct.pack("<I", version))

    def prop(t, v):
        if t in SCALARS:
            return t.encode() + struct.pack(SCALARS[t], v)
        if t in ARRAYS:
            raw = struct.pack(f"<{len(v)}{ARRAYS[t]}", *v)
            encoding, raw = (1, zlib.compress(raw)) if len(raw) > 64 else (0, raw)
            return t.encode() + struct.pack("<III", len(v), encoding, len(raw)) + raw
        return t.encode() + struct.pack("<I", len(v)) + v

    def node(n):
        start = len(out)
        name = n.name.encode("latin-1")
        props = b"".join(prop(t, v) for t, v in n.props)
        out.extend(struct.pack(head, 0, len(n.props), len(props), len(name)) + name + props)
        for c in n.children:
            node(c)
        if n.sentinel or n.children:
            out.extend(null)
        struct.pack_into("<Q" if wide else "<I", out, start, len(out))

    for n in top:
        node(n)
    out.extend(null)
    out.extend(footer)
    open(path, "wb").write(out)


def walk(nodes, parent=None):
    for n in nodes:
        yield n, parent
        yield from walk(n.children, n)


SHAPE_ARRAYS = {"Vertices", "PolygonVertexIndex", "Indexes", "Weights", "Transform", "TransformLink",
                "Matrix", "UV", "UVIndex", "Normals", "NormalsIndex", "Materials", "KeyTime", "KeyValueFloat"}
FLOATS = [float("nan"), float("inf"), float("-inf"), 1e30, -1e30, 1e-300, 0.0, -1.0, 1e9, 3.4e38]
INTS = [-1, -2**31, 2**31 - 1, 0, 1, 2**20, -2]


def extreme(r, t, v, length=None):
    if t in "FDfd":
        value = r.choice(FLOATS)
        if t in "Ff" and abs(value) > 3.4e38 and value == value and abs(value) != float("inf"):
            value = 3.0e38
        return value
    if t in "Ll" and r.random() < 0.3:
        return r.choice([-(2**63), 2**63 - 1, 2**40])
    if t in "Cb":
        return r.choice([0, 1, 255])
    if t == "Y":
        return r.choice([-32768, 32767, 0, -1])
    choice = r.choice(INTS + ([length, length * 2] if length else []))
    return max(-(2**31), min(2**31 - 1, choice))


def mutate(r, top):
    """One change to the tree; a few words saying what, or None when nothing fitted."""
    everything = list(walk(top))
    kind = r.choice(["array", "array", "array", "shape", "property", "property", "connection", "object"])
    if kind in ("array", "shape"):
        arrays = [(n, k) for n, _ in everything for k, (t, v) in enumerate(n.props) if t in ARRAYS and v]
        if not arrays:
            return None
        # The arrays that reach the program past ufbx, three times in four.
        shape = [(n, k) for n, k in arrays if n.name in SHAPE_ARRAYS]
        if shape and r.random() < 0.75:
            arrays = shape
        n, k = r.choice(arrays)
        t, v = n.props[k]
        if kind == "array":
            for _ in range(r.choice([1, 1, 3, 10])):
                i = r.randrange(len(v))
                v[i] = extreme(r, t, v[i], len(v))
            return f"{n.name}[{k}] elements"
        how = r.choice(["cut", "empty", "double", "one"])
        n.props[k][1] = {"cut": v[: r.randrange(len(v))], "empty": [], "double": v + v, "one": v[:1]}[how]
        return f"{n.name}[{k}] {how}"
    if kind == "property":
        ps = [n for n, parent in everything if n.name == "P" and any(t in "DFIL" for t, _ in n.props)]
        if not ps:
            return None
        n = r.choice(ps)
        slots = [k for k, (t, _) in enumerate(n.props) if t in "DFIL"]
        k = r.choice(slots)
        n.props[k][1] = extreme(r, n.props[k][0], n.props[k][1])
        label = n.props[0][1].decode("latin-1", "replace") if n.props and n.props[0][0] == "S" else "?"
        return f"P {label}"
    if kind == "connection":
        conns = [n for n in top if n.name == "Connections"]
        if not conns or not conns[0].children:
            return None
        cs = conns[0].children
        i = r.randrange(len(cs))
        how = r.choice(["remove", "duplicate", "reverse", "dangling"])
        if how == "remove":
            cs.pop(i)
        elif how == "duplicate":
            cs.insert(i, copy.deepcopy(cs[i]))
        else:
            ids = [k for k, (t, _) in enumerate(cs[i].props) if t == "L"]
            if len(ids) < 2:
                return None
            if how == "reverse":
                a, b = ids[0], ids[1]
                cs[i].props[a][1], cs[i].props[b][1] = cs[i].props[b][1], cs[i].props[a][1]
            else:
                cs[i].props[r.choice(ids)][1] = r.choice([0, 1, 2**62, -5])
        return f"connection {how}"
    objects = [n for n in top if n.name == "Objects"]
    if not objects or not objects[0].children:
        return None
    os_ = objects[0].children
    i = r.randrange(len(os_))
    how = r.choice(["remove", "duplicate"])
    label = os_[i].name
    if how == "remove":
        os_.pop(i)
    else:
        os_.insert(i, copy.deepcopy(os_[i]))
    return f"object {label} {how}"


def main():
    args = arguments("fbx")
    sources = {path: read_fbx(path) for path in args.fbx}

    def make_case(r, source, path):
        version, top, footer = sources[source]
        top = copy.deepcopy(top)
        changes = [m for m in (mutate(r, top) for _ in range(r.choice([1, 1, 2, 3]))) if m]
        write_fbx(path, version, top, footer)
        return changes

    run_cases(args, args.fbx, make_case, "fbx")


if __name__ == "__main__":
    main()
