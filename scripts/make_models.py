"""Makes the third-party test models of tests/data/models/ with Blender's own glTF exporter:

    blender -b --factory-startup --python scripts/make_models.py

(Debian: apt-get install blender). Then scripts/make_models.sh derives the quantized, WebP,
meshopt and Draco variants with gltf-transform and checks every file with the Khronos
validator. CI does not need Blender: the results are committed.

- flower.glb: a node hierarchy (a rotated, scaled parent empty; stem, leaves and petals as
  children with their own TRS, placed in their parent's frame), a leaf material named in German ("Blatt", opaque and
  double-sided, which no name rule recognises), petals named "blue", a camera and a light.
- card.glb: a grass card with an alpha-BLENDed texture (as foliage exporters write them),
  its UVs through a Mapping node (exported as KHR_texture_transform).
"""
import math
import os

import bpy

OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests/data/models")
os.makedirs(OUT, exist_ok=True)


def clear():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def material(name, color, double_sided, blend=None, image=None, mapping=None):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    m.use_backface_culling = not double_sided
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = color
    if image is not None:
        tex = m.node_tree.nodes.new("ShaderNodeTexImage")
        tex.image = image
        m.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
        m.node_tree.links.new(tex.outputs["Alpha"], bsdf.inputs["Alpha"])
        if mapping is not None:
            uv = m.node_tree.nodes.new("ShaderNodeTexCoord")
            mp = m.node_tree.nodes.new("ShaderNodeMapping")
            mp.inputs["Location"].default_value = (mapping[0], mapping[1], 0)
            mp.inputs["Scale"].default_value = (mapping[2], mapping[3], 1)
            m.node_tree.links.new(uv.outputs["UV"], mp.inputs["Vector"])
            m.node_tree.links.new(mp.outputs["Vector"], tex.inputs["Vector"])
    if blend:
        m.blend_method = blend
    return m


def leaf_image(name, size=64):
    """A leaf-shaped alpha mask: an ellipse, green, transparent outside."""
    img = bpy.data.images.new(name, size, size, alpha=True)
    px = []
    for y in range(size):
        for x in range(size):
            u, v = (x + 0.5) / size * 2 - 1, (y + 0.5) / size * 2 - 1
            inside = (u / 0.45) ** 2 + v ** 2 <= 1.0
            g = 0.35 + 0.4 * (1 - abs(u))
            px += [0.15, g, 0.1, 1.0 if inside else 0.0]
    img.pixels = px
    img.file_format = "PNG"
    img.pack()
    return img


def export(name, **kw):
    bpy.ops.export_scene.gltf(filepath=os.path.join(OUT, name), export_format="GLB", **kw)
    print("wrote", name)


def flower():
    clear()
    scene = bpy.context.scene
    root = bpy.data.objects.new("flower", None)
    scene.collection.objects.link(root)
    root.rotation_euler = (0, 0, math.radians(30))
    root.scale = (1.5, 1.5, 1.5)
    stem_mat = material("stem", (0.2, 0.45, 0.15, 1), False)
    leaf_mat = material("Blatt", (0.15, 0.55, 0.12, 1), True)
    petal_mat = material("blue", (0.2, 0.3, 0.9, 1), True)
    bpy.ops.mesh.primitive_cylinder_add(vertices=8, radius=0.01, depth=0.5, location=(0, 0, 0.25))
    stem = bpy.context.object
    stem.name = "Stengel"
    stem.data.materials.append(stem_mat)
    stem.parent = root
    for k in range(3):
        bpy.ops.mesh.primitive_plane_add(size=0.12, location=(0.05, 0, -0.15 + 0.1 * k))
        leaf = bpy.context.object
        leaf.name = f"Blatt.{k}"
        leaf.rotation_euler = (math.radians(60), 0, math.radians(120 * k))
        leaf.scale = (1.0, 0.4, 1.0)
        leaf.data.materials.append(leaf_mat)
        leaf.parent = stem
    for k in range(5):
        bpy.ops.mesh.primitive_plane_add(size=0.05, location=(0.025 * math.cos(k * 1.2566), 0.025 * math.sin(k * 1.2566), 0.25))
        p = bpy.context.object
        p.name = f"Bluete.{k}"
        p.rotation_euler = (math.radians(20), 0, k * 1.2566)
        p.data.materials.append(petal_mat)
        p.parent = stem
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    cam.location = (1, -1, 0.5)
    scene.collection.objects.link(cam)
    light = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    scene.collection.objects.link(light)
    export("flower.glb", export_cameras=True, export_lights=True, export_apply=False)
    # Blender's own world-space bounds of the meshes, in glTF axes (x, z, −y), for the tests.
    import json
    lo, hi = [1e9] * 3, [-1e9] * 3
    bpy.context.view_layer.update()
    for o in scene.objects:
        if o.type != "MESH":
            continue
        for v in o.data.vertices:
            w = o.matrix_world @ v.co
            g = (w.x, w.z, -w.y)
            lo = [min(a, b) for a, b in zip(lo, g)]
            hi = [max(a, b) for a, b in zip(hi, g)]
    with open(os.path.join(OUT, "flower.bounds.json"), "w") as f:
        json.dump({"min": lo, "max": hi}, f)


def card():
    clear()
    img = leaf_image("grass")
    mat = material("grass card", (1, 1, 1, 1), True, blend="BLEND", image=img, mapping=(0.0, 0.0, 1.0, 1.0))
    mat_mapped = material("grass card tiled", (1, 1, 1, 1), True, blend="BLEND", image=img, mapping=(0.25, 0.5, 2.0, 2.0))
    for i, m in enumerate([mat, mat_mapped]):
        bpy.ops.mesh.primitive_plane_add(size=0.4, location=(i * 0.5, 0, 0.2), rotation=(math.radians(90), 0, 0))
        o = bpy.context.object
        o.data.materials.append(m)
    export("card.glb")


flower()
card()
