"""Opens a `sylva scene export` GLB in Blender's own glTF importer and checks it against
`sylva scene dump`: every plant is an object of its species' mesh (instances kept), standing
where the dump puts it (within 1 mm, after the asset's origin), turned as the dump says (its
yaw within 0.01°), as tall as the dump says (its highest part's top over its base, within 5 %:
a shaped plant's crown is a part of its own).

    pip install bpy==4.2.0   # Blender 4.2 LTS as a Python module (or run inside `blender -b --python`)
    sylva scene export --scene S --out x.glb && sylva scene dump --scene S --json x.json
    python3 scripts/check_export_blender.py x.glb x.json
"""
import collections
import json
import math
import os
import re
import sys

import bpy
import mathutils

glb, dump_file = sys.argv[-2], sys.argv[-1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=glb)
dump = json.load(open(dump_file))
ox, oy = dump["origin"]

# Blender turns glTF's y-up into z-up: (x, y, z)_gltf = (east, up, south) -> (east, north, up).
# A shaped species comes as several nodes: the bole (the plant), `<species> crown` and
# `<species> axis` (marked extras.sylva = "crown"); each plant's top is the highest of its parts.
objects = collections.defaultdict(list)
crowns = collections.defaultdict(dict)
for o in bpy.context.scene.objects:
    if o.type != "MESH" or o.name == "terrain":
        continue
    # An instanced node comes in as an empty named after it (the species) holding one object
    # per instance; a plain node as an object named after it. Blender numbers repeats (`.001`).
    named = o.parent if o.parent is not None and o.parent.type == "EMPTY" else o
    name = re.sub(r"\.\d{3,}$", "", named.name)
    loc = o.matrix_world.translation
    # glTF's rotation about +y (east toward north) is Blender's about +z.
    yaw = math.degrees(o.matrix_world.to_euler("XYZ").z)
    top = max((o.matrix_world @ mathutils.Vector(c)).z for c in o.bound_box)
    part = next((p for p in (" crown", " axis") if name.endswith(p)), None)
    if part:
        at = (round(loc.x, 2), round(loc.y, 2))
        own = crowns[name[: -len(part)]]
        own[at] = max(own.get(at, top), top)
    else:
        objects[name].append([loc.x + ox, loc.y + oy, loc.z, top, (round(loc.x, 2), round(loc.y, 2)), yaw])

plants = collections.defaultdict(list)
for p in dump["plants"]:
    plants[p["species"]].append(p)

report = {"plants": len(dump["plants"]), "objects": sum(len(v) for v in objects.values()), "species": {}}
failures = []
for name, want in plants.items():
    got = objects.get(name, [])
    if len(got) != len(want):
        failures.append(f"{name}: {len(got)} objects for {len(want)} plants")
        continue
    key = lambda v: (round(v[0], 2), round(v[1], 2))
    got.sort(key=key)
    want.sort(key=lambda p: (round(p["position"][0], 2), round(p["position"][1], 2)))
    worst, height_error, worst_yaw = 0.0, 0.0, 0.0
    for g, w in zip(got, want):
        d = sum((a - b) ** 2 for a, b in zip(g[:3], w["position"])) ** 0.5
        worst = max(worst, d)
        turn = (g[5] - w["yaw_deg"]) % 360.0
        worst_yaw = max(worst_yaw, min(turn, 360.0 - turn))
        top = max(g[3], crowns.get(name, {}).get(g[4], g[3]))
        if w["height"] > 0:
            height_error = max(height_error, abs((top - g[2]) - w["height"]) / w["height"])
    report["species"][name] = {
        "objects": len(got),
        "split": name in crowns,
        "worst_mm": worst * 1000.0,
        "worst_yaw_deg": worst_yaw,
        "worst_height_error": height_error,
    }
    if worst > 1e-3:
        failures.append(f"{name}: a plant {worst * 1000:.2f} mm from the dump")
    if worst_yaw > 0.01:
        failures.append(f"{name}: a plant turned {worst_yaw:.4f}° off the dump's yaw")
    if height_error > 0.05:
        failures.append(f"{name}: a plant's height {height_error:.1%} off the dump's")
report["failures"] = failures
print(json.dumps(report, indent=1), flush=True)
# bpy as a module can crash while tearing down; the verdict is already printed.
os._exit(1 if failures else 0)
