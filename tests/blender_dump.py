"""Run by Blender's Python (bpy): import a USD file and dump what Blender made of it.

    python blender_dump.py FILE.usd OUT.json FRAME [--automatic-weights]

With ``--automatic-weights``, every skinned mesh is first weighted again by Blender's own
Automatic Weights (bone heat) on the imported armature, and its vertex groups are dumped
(``weights``: per vertex, ``[[group, weight], ...]``) with the time that took.
"""
import json
import sys
import time

import bpy

path, out, frame = sys.argv[1], sys.argv[2], int(sys.argv[3])
automatic = "--automatic-weights" in sys.argv[4:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.usd_import(filepath=path, import_skeletons=True)
scene = bpy.context.scene
timings = {}
if automatic:
    for obj in list(scene.objects):
        armatures = [m.object for m in obj.modifiers if m.type == "ARMATURE" and m.object]
        if obj.type != "MESH" or not armatures:
            continue
        obj.vertex_groups.clear()
        for modifier in list(obj.modifiers):
            obj.modifiers.remove(modifier)
        bpy.ops.object.select_all(action="DESELECT")
        obj.select_set(True)
        armatures[0].select_set(True)
        bpy.context.view_layer.objects.active = armatures[0]
        start = time.perf_counter()
        bpy.ops.object.parent_set(type="ARMATURE_AUTO")
        timings[obj.name] = time.perf_counter() - start
scene.frame_set(frame)
depsgraph = bpy.context.evaluated_depsgraph_get()
objects = {}
for obj in scene.objects:
    entry = {"type": obj.type}
    if obj.type == "ARMATURE":
        entry["bones"] = [bone.name for bone in obj.data.bones]
        entry["action"] = bool(obj.animation_data and obj.animation_data.action)
    if obj.type == "MESH":
        entry["modifiers"] = [[m.type, m.object.name if getattr(m, "object", None) else None]
                              for m in obj.modifiers]
        entry["groups"] = [group.name for group in obj.vertex_groups]
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        entry["points"] = [list(evaluated.matrix_world @ v.co) for v in mesh.vertices]
        evaluated.to_mesh_clear()
        if obj.name in timings:
            names = entry["groups"]
            entry["weights"] = [[[names[g.group], g.weight] for g in v.groups]
                                for v in obj.data.vertices]
            entry["automatic_seconds"] = timings[obj.name]
    objects[obj.name] = entry
with open(out, "w") as stream:
    json.dump({"objects": objects}, stream)
