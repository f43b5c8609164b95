"""SDF Raymarch: the checkout itself is the Blender extension (see blender_manifest.toml).

Blender imports this file as `bl_ext.<repo>.sdf_raymarch`; everything that touches bpy lives in
addon/. Tests and the command lines import sdf_nodes and glsl directly and never load this file.
"""


def register():
    from . import addon
    addon.register()


def unregister():
    from . import addon
    addon.unregister()
