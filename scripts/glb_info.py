#!/usr/bin/env python3
"""Prints what a glTF 2.0 file holds, one line of JSON per file: size, meshes, primitives,
vertices (the POSITION accessors' counts, summed over primitives), materials, images,
textures, skins and their joints, animations (with channel counts), whether a skinned
primitive has JOINTS_0/WEIGHTS_0, the generator and the extensions used.

Reads a .glb (the JSON chunk: its length at byte 12, its text from byte 20) or a .gltf (the
whole file is JSON). Plain Python 3, no packages:

    python3 scripts/glb_info.py FILE.glb [FILE.gltf ...]
"""

import json
import os
import struct
import sys


def gltf_json(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] == b"glTF":
        magic, version, length = struct.unpack_from("<4sII", data, 0)
        chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
        if chunk_type != 0x4E4F534A:  # 'JSON'
            raise ValueError(f"{path}: first chunk is not JSON")
        return version, json.loads(data[20:20 + chunk_length].decode("utf-8"))
    if path.lower().endswith(".gltf"):
        return 2, json.loads(data.decode("utf-8"))
    raise ValueError(f"{path}: not glTF (starts with {data[:4]!r}; a Git LFS pointer?)")


def info(path):
    version, g = gltf_json(path)
    accessors = g.get("accessors", [])
    meshes = g.get("meshes", [])
    primitives = [p for m in meshes for p in m.get("primitives", [])]
    skinned_nodes = [n for n in g.get("nodes", []) if "skin" in n and "mesh" in n]
    skinned_meshes = {n["mesh"] for n in skinned_nodes}
    skinned_prims = [p for i, m in enumerate(meshes) if i in skinned_meshes
                     for p in m.get("primitives", [])]
    return {
        "file": os.path.basename(path),
        "bytes": os.path.getsize(path),
        "container_version": version,
        "generator": g.get("asset", {}).get("generator"),
        "meshes": len(meshes),
        "primitives": len(primitives),
        "vertices": sum(accessors[p["attributes"]["POSITION"]]["count"] for p in primitives
                        if "POSITION" in p.get("attributes", {})),
        "triangles": sum(accessors[p["indices"] if "indices" in p
                                   else p["attributes"]["POSITION"]]["count"] // 3
                         for p in primitives if p.get("mode", 4) == 4),
        "materials": len(g.get("materials", [])),
        "images": len(g.get("images", [])),
        "textures": len(g.get("textures", [])),
        "nodes": len(g.get("nodes", [])),
        "skins": len(g.get("skins", [])),
        "joints": [len(s.get("joints", [])) for s in g.get("skins", [])],
        "skinned_mesh_nodes": len(skinned_nodes),
        "skinned_primitives_with_joints_weights": sum(
            1 for p in skinned_prims
            if {"JOINTS_0", "WEIGHTS_0"} <= set(p.get("attributes", {}))),
        "morph_targets": sum(len(p.get("targets", [])) for p in primitives),
        "animations": [
            {"name": a.get("name"), "channels": len(a.get("channels", []))}
            for a in g.get("animations", [])
        ],
        "extensionsUsed": g.get("extensionsUsed", []),
        "extensionsRequired": g.get("extensionsRequired", []),
    }


def main():
    status = 0
    for path in sys.argv[1:]:
        try:
            print(json.dumps(info(path)))
        except (OSError, ValueError, KeyError, IndexError) as e:
            print(json.dumps({"file": path, "error": str(e)}))
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
