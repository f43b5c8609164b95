"""The SDF socket: the one thing that flows along links in an SDF tree, a distance field.

It carries no value of its own (an unconnected SDF input is a problem the validator names, not a
default shape), so it only draws its name. The interface class lets a tree's group interface
hold SDF sockets, which is how a Group node's inputs are declared.
"""
import bpy

from .. import ids

COLOR = (0.95, 0.55, 0.15, 1.0)  # orange: apart from Blender's grey float, yellow colour, teal geometry


class SdfSocket(bpy.types.NodeSocket):
    """A signed distance field"""
    bl_idname = ids.SOCKET
    bl_label = "SDF"

    def draw(self, context, layout, node, text):
        layout.label(text=text)

    @classmethod
    def draw_color_simple(cls):
        return COLOR


class SdfInterfaceSocket(bpy.types.NodeTreeInterfaceSocket):
    """An SDF socket in a group interface (one input of the Group nodes that use the tree)"""
    bl_idname = ids.INTERFACE_SOCKET
    bl_socket_idname = ids.SOCKET

    def draw(self, context, layout):
        layout.label(text="A shape given by the Group node", icon="INFO")


CLASSES = (SdfSocket, SdfInterfaceSocket)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
