"""The Blender layer: everything that imports bpy lives under this package."""


def register():
    pass


def unregister():
    pass
