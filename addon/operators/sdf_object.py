"""Add > SDF Object, and what makes or changes SDF objects (addon/sdf_objects.py): a tree given
to the active object, a scene-level tree of add-on 0.1.0 turned into an object."""
import bpy

from .. import ids, sdf_objects
from ..node_tree import tree_ops
from ..registration import registration


def new_tree(name="SDF Object"):
    """A tree holding a sphere of radius 1 linked to its output: what a new SDF object shows."""
    from ..node_tree import events
    with events.batch():
        tree = bpy.data.node_groups.new(name, ids.TREE)
        ball = tree.nodes.new(ids.node_idname("sphere"))
        ball.name = "Sphere"
        ball.sdf_radius = 1.0  # as big as Blender's UV sphere
        ball.location = (-220.0, 0.0)
        out = tree.nodes.new(ids.OUTPUT)
        tree.links.new(ball.outputs[0], out.inputs[0])
        ball.select = out.select = False
    return tree


def make_active(context, obj):
    view_layer = getattr(context, "view_layer", None)
    if view_layer is None:
        return
    try:
        for o in view_layer.objects.selected:
            o.select_set(False, view_layer=view_layer)
        obj.select_set(True, view_layer=view_layer)
        view_layer.objects.active = obj
    except RuntimeError:  # the object is not in that view layer
        pass


class SDF_OT_add_object(bpy.types.Operator):
    """Add an SDF object: an empty carrying an SDF tree (a new sphere tree, or the one named)"""
    bl_idname = "sdf.add_object"
    bl_label = "SDF Object"
    bl_options = {"REGISTER", "UNDO"}

    tree_name: bpy.props.StringProperty(
        name="Tree", default="", options={"SKIP_SAVE"},
        description="The SDF tree the object carries (empty: a new tree with a sphere)")
    location: bpy.props.FloatVectorProperty(name="Location", subtype="TRANSLATION", options={"SKIP_SAVE"})

    def invoke(self, context, event):
        if not self.properties.is_property_set("location"):
            self.location = context.scene.cursor.location
        return self.execute(context)

    def execute(self, context):
        tree = bpy.data.node_groups.get(self.tree_name) if self.tree_name else None
        if self.tree_name and (tree is None or tree.bl_idname != ids.TREE):
            self.report({"ERROR"}, f"SDF Raymarch: no SDF tree called '{self.tree_name}'")
            return {"CANCELLED"}
        if tree is None:
            tree = new_tree()
        collection = getattr(context, "collection", None) or context.scene.collection
        obj = sdf_objects.new_sdf_object(context.scene, tree, name=sdf_objects.OBJECT_NAME if not self.tree_name else tree.name,
                                         collection=collection, location=tuple(self.location))
        make_active(context, obj)
        tree_ops.show_tree(context, tree)
        return {"FINISHED"}


class SDF_OT_new_object_tree(bpy.types.Operator):
    """Give the active object a new SDF tree (a sphere)"""
    bl_idname = "sdf.new_object_tree"
    bl_label = "New SDF Tree"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "EMPTY"

    def execute(self, context):
        obj = context.active_object
        obj.sdf_raymarch.tree = new_tree(obj.name)
        sdf_objects.fit_display(obj)
        tree_ops.show_tree(context, obj.sdf_raymarch.tree)
        return {"FINISHED"}


class SDF_OT_scene_tree_to_object(bpy.types.Operator):
    """Turn the scene's tree (add-on 0.1.0) into an SDF object at the origin, as opening the file does"""
    bl_idname = "sdf.scene_tree_to_object"
    bl_label = "Make SDF Object"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.scene is not None and context.scene.sdf_raymarch.tree is not None

    def execute(self, context):
        obj = sdf_objects.version_scene_tree(context.scene)
        if obj is not None:
            make_active(context, obj)
        return {"FINISHED"}


def draw_add_menu(self, context):
    self.layout.operator(SDF_OT_add_object.bl_idname, icon="META_BALL")


CLASSES = (SDF_OT_add_object, SDF_OT_new_object_tree, SDF_OT_scene_tree_to_object)
register, unregister = registration(CLASSES, menus=[("VIEW3D_MT_add", draw_add_menu)])
