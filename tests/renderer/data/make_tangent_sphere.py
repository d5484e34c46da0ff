# Writes tests/renderer/data/tangent_sphere.gltf, the reference for the tangent test
# (tests/renderer/gltf_test.cpp, "GltfTangents"): a smooth UV sphere whose −X half has its UVs
# mirrored (u → 1 − u), so half of its tangent frames are right-handed and half left-handed,
# with a normal map and the TANGENT attribute as Blender's glTF exporter writes it (MikkTSpace
# in Blender's UV space, converted to glTF's convention). Blender is not needed to run the
# tests, only to remake the file:
#
#   blender --background --factory-startup --python tests/renderer/data/make_tangent_sphere.py -- \
#       tests/renderer/data/tangent_sphere.gltf
#
# (Debian's blender 3.4.1 made the committed file.)
import sys

import bpy

out = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)

bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=1.0)
sphere = bpy.context.active_object
sphere.name = "tangent_sphere"
bpy.ops.object.shade_smooth()
uv = sphere.data.uv_layers.active.data
for poly in sphere.data.polygons:
    if poly.center.x < 0.0:
        for loop in poly.loop_indices:
            u, v = uv[loop].uv
            uv[loop].uv = (1.0 - u, v)

# A flat 4×4 normal map: the glTF loader computes tangents only for normal-mapped primitives.
image = bpy.data.images.new("flat_normal", 4, 4, alpha=False)
image.pixels = [0.5, 0.5, 1.0, 1.0] * 16
image.colorspace_settings.name = "Non-Color"
image.pack()
material = bpy.data.materials.new("normal_mapped")
material.use_nodes = True
nodes = material.node_tree.nodes
texture = nodes.new("ShaderNodeTexImage")
texture.image = image
normal_map = nodes.new("ShaderNodeNormalMap")
material.node_tree.links.new(texture.outputs["Color"], normal_map.inputs["Color"])
material.node_tree.links.new(normal_map.outputs["Normal"], nodes["Principled BSDF"].inputs["Normal"])
sphere.data.materials.append(material)

bpy.ops.export_scene.gltf(filepath=out, export_format="GLTF_EMBEDDED", export_tangents=True, export_normals=True,
                          export_texcoords=True, export_materials="EXPORT", export_yup=True, export_animations=False,
                          export_cameras=False, export_lights=False)
