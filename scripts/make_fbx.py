#!/usr/bin/env python3
"""Makes a rigged test character for the glTF/FBX mesh reader from the project's default figure,
with Blender (as a Python module): an FBX (binary) and, optionally, the same scene as glTF binary.

What it does, in an empty scene:
1. imports assets/figure.obj (Blender's OBJ importer, default axes: forward -Z, up Y, so the
   file's +Y up stays up) and assets/figure.bvh (the BVH importer's defaults, as
   scripts/blender_compare.py: global_scale 1, forward -Z, up Y, rotate_mode NATIVE, the
   scene's frame rate and length left alone); the BVH gives an armature (one bone per joint,
   21 for the figure) and an action holding the motion;
2. gives the mesh a smart UV projection (bpy.ops.uv.smart_project, the operator's defaults) and
   one material with a base colour;
3. parents the mesh to the armature with automatic weights (parent_set ARMATURE_AUTO, bone
   heat). Bone heat that leaves a vertex without weight (Blender says "Bone Heat Weighting:
   failed to find solution for one or more bones") is undone and redone with envelope weights
   (ARMATURE_ENVELOPE); the script says which one it used;
4. exports FBX binary (bpy.ops.export_scene.fbx: add_leaf_bones=False, bake_anim=False,
   mesh_smooth_type='FACE', the default axes forward -Z, up Y) with the armature in its rest
   pose, so the file holds the bind pose and no animation;
5. if a second path is given, exports the same scene as glTF binary (export_format='GLB'): the
   mesh with its UVs, material and skin, and the BVH's motion as one animation (--no-anim
   leaves it out).
It then prints what Blender sees: vertex and face counts of the mesh, the number of bones and
of vertex groups, and which weighting was used; --check re-imports each exported file into an
empty scene and prints the same counts from what came back.

Set-up (Blender 5.0.1 as a Python module, Python 3.11, ~400 MB; not part of `make test`):

    python3 -m venv VENV && VENV/bin/pip install bpy==5.0.1

Run from anywhere (the default mesh and motion are the repository's assets/):

    VENV/bin/python scripts/make_fbx.py OUT.fbx [OUT.glb] [--check] [--no-anim] \\
        [--mesh MESH.obj] [--motion MOTION.bvh] [--colour R G B]

e.g. `VENV/bin/python scripts/make_fbx.py OUT/figure-blender.fbx
OUT/figure-blender.glb --check`. Arguments after a `--` are taken as well (the
way a `blender -b -P` run passes them; not tried here, where only the module is installed).
"""

import argparse
import os
import sys

import bpy  # Blender as a module

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def empty_scene():
    """A fresh, empty scene (no default cube, camera or light)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)


def import_obj(path):
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path, forward_axis="NEGATIVE_Z", up_axis="Y")
    meshes = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
    if len(meshes) != 1:
        raise SystemExit(f"{path}: expected one mesh object, Blender made {len(meshes)}")
    return meshes[0]


def import_bvh(path):
    before = set(bpy.data.objects)
    bpy.ops.import_anim.bvh(
        filepath=path,
        global_scale=1.0,
        axis_forward="-Z",
        axis_up="Y",
        rotate_mode="NATIVE",
        update_scene_fps=False,
        update_scene_duration=False,
    )
    armatures = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise SystemExit(f"{path}: expected one armature, Blender made {len(armatures)}")
    return armatures[0]


def select_only(objects, active):
    if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.object.select_all(action="DESELECT")
    for o in objects:
        o.select_set(True)
    bpy.context.view_layer.objects.active = active


def smart_uv(mesh):
    select_only([mesh], mesh)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    result = bpy.ops.uv.smart_project()
    bpy.ops.object.mode_set(mode="OBJECT")
    if result != {"FINISHED"} or not mesh.data.uv_layers:
        raise SystemExit(f"smart_project returned {result}, {len(mesh.data.uv_layers)} UV layers")


def add_material(mesh, colour):
    material = bpy.data.materials.new("figure")
    rgba = (*colour, 1.0)
    material.diffuse_color = rgba  # the viewport colour, and FBX's when there are no nodes
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True  # always on (and deprecated) from Blender 5.0
    bsdf = next((n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is None:
        raise SystemExit("the new material has no Principled BSDF node")
    bsdf.inputs["Base Color"].default_value = rgba
    bsdf.inputs["Roughness"].default_value = 0.6
    mesh.data.materials.clear()
    mesh.data.materials.append(material)
    return material


def unweighted(mesh):
    """The number of vertices whose weights add up to 0."""
    return sum(1 for v in mesh.data.vertices if sum(g.weight for g in v.groups) <= 0.0)


def unparent(mesh):
    """Undoes a parent_set: the modifier, the vertex groups and the parent, keeping the
    mesh where it is."""
    for m in [m for m in mesh.modifiers if m.type == "ARMATURE"]:
        mesh.modifiers.remove(m)
    mesh.vertex_groups.clear()
    world = mesh.matrix_world.copy()
    mesh.parent = None
    mesh.matrix_world = world


def parent_with_weights(mesh, armature):
    """parent_set ARMATURE_AUTO, or ARMATURE_ENVELOPE where bone heat leaves vertices
    without weight; returns (the type used, the unweighted vertices bone heat left)."""
    armature.data.pose_position = "REST"
    select_only([mesh, armature], armature)
    result = bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    missed = unweighted(mesh) if result == {"FINISHED"} else len(mesh.data.vertices)
    if result == {"FINISHED"} and missed == 0:
        return "ARMATURE_AUTO", 0
    print(f"bone heat failed ({result}, {missed} vertices without weight): "
          f"using ARMATURE_ENVELOPE instead", file=sys.stderr)
    unparent(mesh)
    select_only([mesh, armature], armature)
    result = bpy.ops.object.parent_set(type="ARMATURE_ENVELOPE")
    if result != {"FINISHED"}:
        raise SystemExit(f"parent_set(ARMATURE_ENVELOPE) returned {result}")
    return "ARMATURE_ENVELOPE", missed


def describe(label, scene_objects):
    armatures = [o for o in scene_objects if o.type == "ARMATURE"]
    # The glTF importer adds a bone-display shape (an Icosphere) that is not in the file.
    shapes = {b.custom_shape for a in armatures for b in a.pose.bones}
    meshes = [o for o in scene_objects if o.type == "MESH" and o not in shapes]
    armatures = [o for o in scene_objects if o.type == "ARMATURE"]
    for o in meshes:
        d = o.data
        print(f"{label}: mesh {o.name!r}: {len(d.vertices)} vertices, {len(d.polygons)} faces, "
              f"{len(d.loops)} corners, {len(d.uv_layers)} UV layers, "
              f"{len(d.materials)} materials, {len(o.vertex_groups)} vertex groups, "
              f"{unweighted(o)} unweighted vertices, parent "
              f"{o.parent.name if o.parent else None!r}")
    for o in armatures:
        anim = o.animation_data.action.name if o.animation_data and o.animation_data.action else None
        print(f"{label}: armature {o.name!r}: {len(o.data.bones)} bones, action {anim!r}")
    print(f"{label}: {len(bpy.data.actions)} actions")


def check(path):
    empty_scene()
    if path.lower().endswith(".fbx"):
        bpy.ops.import_scene.fbx(filepath=path)
    else:
        bpy.ops.import_scene.gltf(filepath=path)
    describe(f"re-imported {os.path.basename(path)}", list(bpy.context.scene.objects))


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("fbx", help="the FBX to write")
    parser.add_argument("glb", nargs="?", help="the glTF binary to write (optional)")
    parser.add_argument("--mesh", default=os.path.join(ROOT, "assets/figure.obj"))
    parser.add_argument("--motion", default=os.path.join(ROOT, "assets/figure.bvh"))
    parser.add_argument("--colour", nargs=3, type=float, default=(0.8, 0.55, 0.4),
                        metavar=("R", "G", "B"), help="base colour, linear 0..1")
    parser.add_argument("--no-anim", action="store_true", help="no animation in the GLB")
    parser.add_argument("--check", action="store_true",
                        help="re-import what was written and print its counts")
    args = parser.parse_args(argv)
    fbx = os.path.abspath(args.fbx)
    glb = os.path.abspath(args.glb) if args.glb else None

    empty_scene()
    mesh = import_obj(args.mesh)
    armature = import_bvh(args.motion)
    mesh.name = mesh.data.name = "figure"
    armature.name = "skeleton"
    smart_uv(mesh)
    add_material(mesh, args.colour)
    used, missed = parent_with_weights(mesh, armature)
    print(f"Blender {bpy.app.version_string}: weights by {used}"
          + (f" (bone heat left {missed} vertices without weight)" if missed else ""))
    describe("scene", list(bpy.context.scene.objects))

    # FBX: the bind pose only (bake_anim=False), the armature in its rest pose.
    armature.data.pose_position = "REST"
    select_only([mesh, armature], armature)
    result = bpy.ops.export_scene.fbx(
        filepath=fbx,
        use_selection=False,
        add_leaf_bones=False,
        bake_anim=False,
        mesh_smooth_type="FACE",
        axis_forward="-Z",
        axis_up="Y",
    )
    if result != {"FINISHED"}:
        raise SystemExit(f"export_scene.fbx returned {result}")
    print(f"wrote {fbx} ({os.path.getsize(fbx)} bytes)")

    if glb:
        armature.data.pose_position = "POSE"
        bpy.context.scene.frame_set(bpy.context.scene.frame_start)
        result = bpy.ops.export_scene.gltf(
            filepath=glb,
            export_format="GLB",
            use_selection=False,
            export_materials="EXPORT",
            export_skins=True,
            export_animations=not args.no_anim,
        )
        if result != {"FINISHED"}:
            raise SystemExit(f"export_scene.gltf returned {result}")
        print(f"wrote {glb} ({os.path.getsize(glb)} bytes)")

    if args.check:
        check(fbx)
        if glb:
            check(glb)


if __name__ == "__main__":
    main()
