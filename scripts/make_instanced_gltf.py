"""Makes tests/data/models/grove_gn.glb: a grove planted by Blender's geometry nodes (points
distributed on a 60 m plane, a tree instanced on each with a random turn and scale), exported
by Blender's own glTF exporter with its GPU-instances option (EXT_mesh_gpu_instancing), and
grove_gn.json: where Blender itself puts every instance (its evaluated depsgraph), for
tests/export's inventory test.

    pip install bpy==4.2.0 && python3 scripts/make_instanced_gltf.py tests/data/models/grove_gn
"""
import bpy, json, math, sys
bpy.ops.wm.read_factory_settings(use_empty=True)
# A small "tree": a cone on a cylinder.
bpy.ops.mesh.primitive_cone_add(radius1=1.5, depth=4.0, location=(0, 0, 3.0))
crown = bpy.context.object
bpy.ops.mesh.primitive_cylinder_add(radius=0.15, depth=1.2, location=(0, 0, 0.6))
trunk = bpy.context.object
bpy.ops.object.select_all(action="DESELECT")
crown.select_set(True); trunk.select_set(True)
bpy.context.view_layer.objects.active = crown
bpy.ops.object.join()
tree = bpy.context.object
tree.name = "oak"; tree.data.name = "oak"
# Move the origin to the base.
bpy.context.scene.cursor.location = (0, 0, 0)
bpy.ops.object.origin_set(type="ORIGIN_CURSOR")
tree.location = (0, 0, -50)  # out of the way; only instances are exported
# A plane scattered with instances of the tree by geometry nodes.
bpy.ops.mesh.primitive_plane_add(size=60, location=(0, 0, 0))
ground = bpy.context.object
ground.name = "grove"
mod = ground.modifiers.new("scatter", "NODES")
tree_ng = bpy.data.node_groups.new("scatter", "GeometryNodeTree")
mod.node_group = tree_ng
tree_ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
tree_ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
n = tree_ng.nodes
gi, go = n.new("NodeGroupInput"), n.new("NodeGroupOutput")
dist = n.new("GeometryNodeDistributePointsOnFaces"); dist.inputs["Density"].default_value = 0.02; dist.inputs["Seed"].default_value = 3
obj = n.new("GeometryNodeObjectInfo"); obj.inputs["Object"].default_value = tree
inst = n.new("GeometryNodeInstanceOnPoints")
rot = n.new("FunctionNodeRandomValue"); rot.data_type = "FLOAT_VECTOR"
rot.inputs["Min"].default_value = (0, 0, 0); rot.inputs["Max"].default_value = (0, 0, 6.28)
sc = n.new("FunctionNodeRandomValue"); sc.data_type = "FLOAT"
sc.inputs[2].default_value = 0.7; sc.inputs[3].default_value = 1.3
L = tree_ng.links
L.new(gi.outputs[0], dist.inputs["Mesh"])
L.new(dist.outputs["Points"], inst.inputs["Points"])
L.new(obj.outputs["Geometry"], inst.inputs["Instance"])
L.new(rot.outputs[0], inst.inputs["Rotation"])
L.new(sc.outputs[1], inst.inputs["Scale"])
L.new(inst.outputs[0], go.inputs[0])
obj.transform_space = "ORIGINAL"
bpy.context.view_layer.update()
# What Blender itself places: the evaluated instances' world matrices.
dg = bpy.context.evaluated_depsgraph_get()
rows = []
for i in dg.object_instances:
    if i.is_instance and i.parent is not None and i.parent.name == "grove":
        m = i.matrix_world
        loc, q, s = m.decompose()
        rows.append({"location": list(loc), "yaw_deg": math.degrees(q.to_euler().z), "scale": list(s)})
out = sys.argv[-1]
bpy.ops.object.select_all(action="DESELECT")
ground.select_set(True)
bpy.ops.export_scene.gltf(filepath=out + ".glb", export_format="GLB", export_gn_mesh=True, export_gpu_instances=True, use_selection=True)
json.dump({"blender": bpy.app.version_string, "instances": rows}, open(out + ".json", "w"), indent=1)
print("instances", len(rows))
