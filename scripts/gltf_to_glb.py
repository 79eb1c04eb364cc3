#!/usr/bin/env python3
"""Repacks a glTF 2.0 .gltf whose buffers are embedded (data: URIs) or lie beside it into one
.glb, byte for byte the same data: every buffer goes, 4-byte aligned, into the GLB's BIN
chunk, each bufferView's byteOffset moves by its buffer's start, the JSON is otherwise kept.
Images given by URI stay as they are (none of the Khronos skinning samples has one).
Plain Python 3, no packages:

    python3 scripts/gltf_to_glb.py IN.gltf OUT.glb
"""

import base64
import json
import os
import struct
import sys
import urllib.parse


def read_buffer(uri, base):
    if uri.startswith("data:"):
        header, _, payload = uri.partition(",")
        if not header.endswith(";base64"):
            return urllib.parse.unquote_to_bytes(payload)
        return base64.b64decode(payload)
    with open(os.path.join(base, urllib.parse.unquote(uri)), "rb") as f:
        return f.read()


def pad(data, byte):
    return data + byte * (-len(data) % 4)


def main(src, dst):
    with open(src, encoding="utf-8") as f:
        g = json.load(f)
    base = os.path.dirname(os.path.abspath(src))
    blob, starts = b"", []
    for buffer in g.get("buffers", []):
        data = read_buffer(buffer["uri"], base)
        if len(data) < buffer["byteLength"]:
            raise SystemExit(f"buffer {buffer['uri'][:40]}: {len(data)} bytes, "
                             f"byteLength says {buffer['byteLength']}")
        starts.append(len(blob))
        blob = pad(blob + data[:buffer["byteLength"]], b"\0")
    for view in g.get("bufferViews", []):
        view["byteOffset"] = view.get("byteOffset", 0) + starts[view["buffer"]]
        view["buffer"] = 0
    if g.get("buffers"):
        g["buffers"] = [{"byteLength": len(blob)}]
    text = pad(json.dumps(g, separators=(",", ":")).encode("utf-8"), b" ")
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    if blob:
        chunks += struct.pack("<II", len(blob), 0x004E4942) + blob
    with open(dst, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2])
