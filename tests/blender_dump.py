"""Run by Blender's Python (bpy): import a USD file and dump what Blender made of it.

    python blender_dump.py FILE.usd OUT.json FRAME
"""
import json
import sys

import bpy

path, out, frame = sys.argv[-3], sys.argv[-2], int(sys.argv[-1])
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.usd_import(filepath=path, import_skeletons=True)
scene = bpy.context.scene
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
    objects[obj.name] = entry
with open(out, "w") as stream:
    json.dump({"objects": objects}, stream)
