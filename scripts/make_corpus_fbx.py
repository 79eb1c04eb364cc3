#!/usr/bin/env python3
"""Writes the bad-input corpus's FBX box (tests/corpus/fbx/): ok.obj's closed box as a minimal
binary FBX 7.4 (a header, metres and +Y up in GlobalSettings, one mesh model, no skeleton),
with scripts/mutate_fbx.py's writer.

    python3 scripts/make_corpus_fbx.py tests/corpus/fbx/ok.fbx
    python3 scripts/make_corpus_fbx.py tests/corpus/fbx/position-nan.fbx --position-nan

--position-nan makes the second vertex's y NaN, as ufbx reads it and passes it on. Standard
library only.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mutate_fbx import Node, write_fbx  # noqa: E402

BOX = [-0.5, -0.5, -0.5, 0.5, -0.5, -0.5, 0.5, 2.5, -0.5, -0.5, 2.5, -0.5,
       -0.5, -0.5, 0.5, 0.5, -0.5, 0.5, 0.5, 2.5, 0.5, -0.5, 2.5, 0.5]
FACES = [[1, 4, 3], [1, 3, 2], [5, 6, 7], [5, 7, 8], [1, 2, 6], [1, 6, 5],
         [4, 8, 7], [4, 7, 3], [1, 5, 8], [1, 8, 4], [2, 3, 7], [2, 7, 6]]


def text(s):
    return ["S", s.encode()]


def leaf(name, *props):
    return Node(name, list(props), [], False)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--position-nan", action="store_true")
    args = ap.parse_args()
    vertices = list(BOX)
    if args.position_nan:
        vertices[4] = float("nan")
    # FBX ends each polygon with its last index complemented.
    polygons = [i for a, b, c in FACES for i in (a - 1, b - 1, -c)]
    geometry = Node("Geometry", [["L", 100], text("box\x00\x01Geometry"), text("Mesh")],
                    [leaf("Vertices", ["d", vertices]), leaf("PolygonVertexIndex", ["i", polygons])], True)
    model = Node("Model", [["L", 200], text("box\x00\x01Model"), text("Mesh")], [leaf("Version", ["I", 232])], True)
    settings = Node("Properties70", [], [
        leaf("P", text("UnitScaleFactor"), text("double"), text("Number"), text(""), ["D", 100.0]),
        leaf("P", text("UpAxis"), text("int"), text("Integer"), text(""), ["I", 1])], True)
    top = [
        Node("FBXHeaderExtension", [], [leaf("FBXHeaderVersion", ["I", 1003]), leaf("FBXVersion", ["I", 7400])], True),
        Node("GlobalSettings", [], [leaf("Version", ["I", 1000]), settings], True),
        Node("Objects", [], [geometry, model], True),
        Node("Connections", [], [leaf("C", text("OO"), ["L", 100], ["L", 200]),
                                 leaf("C", text("OO"), ["L", 200], ["L", 0])], True),
    ]
    write_fbx(args.out, 7400, top, b"")


if __name__ == "__main__":
    main()
