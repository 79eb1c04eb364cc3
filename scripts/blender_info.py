#!/usr/bin/env python3
"""What Blender sees in a character file: imports each FBX (binary, 7.1 or later; Blender reads
no ASCII FBX), glTF (.glb/.gltf) or OBJ into an empty scene and prints one line of JSON: its
mesh objects (vertices, faces, UV layers, vertex groups, whether an Armature modifier or parent
skins it), materials, images, armatures and their bones, and actions (name, frame range).

Blender 5.0.1 as a Python module (see scripts/make_fbx.py for the set-up):

    /work/venv-bpy/bin/python scripts/blender_info.py FILE.fbx [FILE.glb ...]
"""

import contextlib
import json
import os
import sys

import bpy  # Blender as a module


def load(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    ext = os.path.splitext(path)[1].lower()
    # Blender's importers print a lot: keep stdout for the JSON lines.
    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        if ext == ".fbx":
            result = bpy.ops.import_scene.fbx(filepath=path)
        elif ext in (".glb", ".gltf"):
            result = bpy.ops.import_scene.gltf(filepath=path)
        elif ext == ".obj":
            result = bpy.ops.wm.obj_import(filepath=path)
        else:
            raise ValueError(f"{path}: not .fbx, .glb, .gltf or .obj")
    if result != {"FINISHED"}:
        raise ValueError(f"{path}: import returned {result}")


def info(path):
    load(path)
    objects = list(bpy.context.scene.objects)
    # The glTF importer adds a bone-display shape (an Icosphere) that is not in the file.
    shapes = {b.custom_shape for a in objects if a.type == "ARMATURE" for b in a.pose.bones}
    meshes = [o for o in objects if o.type == "MESH" and o not in shapes]
    armatures = [o for o in objects if o.type == "ARMATURE"]

    def skinned(o):
        return any(m.type == "ARMATURE" and m.object for m in o.modifiers) and bool(o.vertex_groups)

    return {
        "file": os.path.basename(path),
        "bytes": os.path.getsize(path),
        "mesh_objects": len(meshes),
        "vertices": sum(len(o.data.vertices) for o in meshes),
        "faces": sum(len(o.data.polygons) for o in meshes),
        "triangles": sum(sum(len(p.vertices) - 2 for p in o.data.polygons) for o in meshes),
        "skinned_mesh_objects": sum(1 for o in meshes if skinned(o)),
        "uv_layers": sorted({len(o.data.uv_layers) for o in meshes}),
        "materials": len({m.name for o in meshes for m in o.data.materials if m}),
        "images": len([i for i in bpy.data.images if i.users and i.type == "IMAGE"]),
        "armatures": [{"name": a.name, "bones": len(a.data.bones)} for a in armatures],
        "actions": [{"name": a.name, "frames": [round(f, 2) for f in a.frame_range]}
                    for a in bpy.data.actions],
        "meshes": [{"name": o.name, "vertices": len(o.data.vertices),
                    "vertex_groups": len(o.vertex_groups), "skinned": skinned(o)}
                   for o in meshes][:12],
    }


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    status = 0
    for path in argv:
        try:
            print(json.dumps(info(os.path.abspath(path))), flush=True)
        except (OSError, ValueError, RuntimeError) as e:
            print(json.dumps({"file": path, "error": str(e)}), flush=True)
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
