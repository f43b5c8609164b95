"""Blender objects as inputs: the Object Transform node places a shape where an object is.

It converts to the catalogue's `transform` node with the object's world location, Euler XYZ
rotation and scale, so a shape follows an empty moved with the gizmo, parented or animated.
"""
import bpy

from .. import ids
from . import events, properties
from .base import SdfNode

TYPE = "transform"  # the catalogue node this one becomes
INPUT_IDENTIFIER = "shape"


def transform_params(obj):
    """The `transform` params that put a shape where `obj` is (from matrix_world)."""
    loc, rot, scale = obj.matrix_world.decompose()
    euler = rot.to_euler("XYZ")
    return {"location": [properties.f32(x) for x in loc],
            "rotation": [properties.f32(x) for x in euler],
            "scale": [properties.f32(x) for x in scale]}


class SdfObjectTransformNode(SdfNode, bpy.types.Node):
    """Moves, rotates and scales the shape as an object (an empty, say) is placed"""
    bl_idname = ids.OBJECT_TRANSFORM
    bl_label = "Object Transform"
    bl_icon = "OBJECT_DATA"
    bl_width_default = 170
    sdf_category = ids.INPUT_CATEGORY

    object: bpy.props.PointerProperty(name="Object", type=bpy.types.Object, update=events.node_changed,
                                      description="The shape follows this object's world transform")

    def init(self, context):
        self.inputs.new(ids.SOCKET, "Shape", identifier=INPUT_IDENTIFIER)
        self.outputs.new(ids.SOCKET, "SDF", identifier="sdf")
        self.apply_tint()

    def draw_label(self):
        return self.object.name if self.object else "Object Transform"

    def draw_buttons(self, context, layout):
        self.draw_problems(layout)
        layout.prop(self, "object", text="")

    def draw_buttons_ext(self, context, layout):
        self.draw_all_problems(layout)
        layout.prop(self, "object")
        if self.object is not None:
            p = transform_params(self.object)
            col = layout.column(align=True)
            for k in ("location", "rotation", "scale"):
                col.label(text=f"{k.title()}: " + ", ".join(f"{v:.3g}" for v in p[k]))


CLASSES = (SdfObjectTransformNode,)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
