"""Operators: import and export of scene files, groups, and which tree the scene renders.

Every operator reports a failure as one line (self.report({'ERROR'}, ...)) and returns
CANCELLED; none lets an exception reach Blender.
"""
import os

import bpy
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..sdf_nodes import Graph, SceneError
from . import convert, ids, images, scene_settings
from .console import log_once


def _one_line(text):
    return " ".join(str(text).split())


def _summary(what, messages):
    first = _one_line(messages[0])
    more = f" (and {len(messages) - 1} more; see the console)" if len(messages) > 1 else ""
    return f"{what}: {first}{more}"


def _editor_tree(context):
    space = context.space_data
    if space is not None and getattr(space, "tree_type", None) == ids.TREE and space.edit_tree is not None:
        return space.edit_tree
    return None


class SDF_OT_import_scene(bpy.types.Operator, ImportHelper):
    """Build an SDF node tree from a scene file (.json)"""
    bl_idname = "sdf.import_scene"
    bl_label = "Import SDF Scene (.json)"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})
    use_as_scene_tree: bpy.props.BoolProperty(
        name="Render This Tree", default=True, description="Make the imported tree the one the scene renders")
    use_render_settings: bpy.props.BoolProperty(
        name="Render Settings", default=True, description="Take the file's render section into the scene settings")

    def execute(self, context):
        try:
            graph = Graph.load(self.filepath)
        except SceneError as e:
            self.report({"ERROR"}, _one_line(e))
            return {"CANCELLED"}
        try:
            name = os.path.splitext(os.path.basename(self.filepath))[0] or "SDF Scene"
            tree, messages = convert.graph_to_tree(graph, name=name)
            render = graph.sections.get("render")
            if self.use_render_settings and isinstance(render, dict):
                messages += scene_settings.apply_render_section(context.scene, render)
            if self.use_as_scene_tree:
                context.scene.sdf_raymarch.tree = tree
            space = context.space_data
            if space is not None and getattr(space, "tree_type", None) == ids.TREE:
                space.node_tree = tree
            messages += [str(p) for p in graph.validate()]
        except Exception as e:
            log_once("importing a scene file")
            self.report({"ERROR"}, _one_line(f"Could not import {self.filepath}: {type(e).__name__}: {e}"))
            return {"CANCELLED"}
        for m in messages:
            print(f"SDF Raymarch import {self.filepath}: {m}")
        if messages:
            self.report({"WARNING"}, _summary(f"Imported '{tree.name}' with {len(messages)} problem(s)", messages))
        else:
            self.report({"INFO"}, f"Imported '{tree.name}' ({len(graph.nodes)} nodes)")
        return {"FINISHED"}


class SDF_OT_export_scene(bpy.types.Operator, ExportHelper):
    """Write the SDF tree (the node editor's, else the scene's) as a scene file (.json), packed images beside it"""
    bl_idname = "sdf.export_scene"
    bl_label = "Export SDF Scene (.json)"

    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})
    use_render_settings: bpy.props.BoolProperty(
        name="Render Settings", default=True, description="Write the scene's render section")
    use_camera: bpy.props.BoolProperty(
        name="Camera", default=True, description="Write the scene camera as the camera section")
    tree_name: bpy.props.StringProperty(
        name="Tree", default="", options={"HIDDEN", "SKIP_SAVE"},
        description="Name of the SDF tree to export (default: the node editor's, else the scene's)")

    def _tree(self, context):
        if self.tree_name:
            return bpy.data.node_groups.get(self.tree_name)
        return _editor_tree(context) or context.scene.sdf_raymarch.tree

    def invoke(self, context, event):
        tree = self._tree(context)
        if tree is not None and not self.filepath:
            folder = os.path.dirname(bpy.data.filepath) if bpy.data.filepath else ""
            self.filepath = os.path.join(folder, bpy.path.clean_name(tree.name) + self.filename_ext)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        tree = self._tree(context)
        if tree is None or tree.bl_idname != ids.TREE:
            self.report({"ERROR"}, "No SDF tree to export: open one in the node editor or choose the "
                                   "scene's tree in Render Properties > SDF Raymarch")
            return {"CANCELLED"}
        try:
            graph, node_map = convert.tree_to_graph(tree)
            # Image paths relative to the file; packed, generated and edited images written beside it.
            image_messages = images.export_paths(graph, node_map, self.filepath)
            if self.use_render_settings:
                graph.sections["render"] = scene_settings.render_section(context.scene, context.view_layer)
            if self.use_camera:
                camera = scene_settings.camera_section(context.scene)
                if camera:
                    graph.sections["camera"] = camera
            problems = image_messages + [str(p) for p in graph.validate()]
            graph.save(self.filepath)
        except OSError as e:
            self.report({"ERROR"}, _one_line(f"Could not write {self.filepath}: {e.strerror or e}"))
            return {"CANCELLED"}
        except Exception as e:
            log_once("exporting a scene file")
            self.report({"ERROR"}, _one_line(f"Could not export '{tree.name}': {type(e).__name__}: {e}"))
            return {"CANCELLED"}
        if problems:
            self.report({"WARNING"}, _summary(f"Exported '{tree.name}', which has {len(problems)} problem(s)", problems))
        else:
            self.report({"INFO"}, f"Exported '{tree.name}' to {self.filepath}")
        return {"FINISHED"}


class SDF_OT_use_tree(bpy.types.Operator):
    """Make the tree in this editor the one the scene renders"""
    bl_idname = "sdf.use_tree"
    bl_label = "Render This Tree"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _editor_tree(context) is not None

    def execute(self, context):
        context.scene.sdf_raymarch.tree = _editor_tree(context)
        return {"FINISHED"}


class SDF_OT_edit_group(bpy.types.Operator):
    """Edit the tree of the Group node (or go back up out of a group)"""
    bl_idname = "sdf.edit_group"
    bl_label = "Edit Group"

    node_name: bpy.props.StringProperty(options={"HIDDEN", "SKIP_SAVE"})

    @classmethod
    def poll(cls, context):
        return _editor_tree(context) is not None

    def execute(self, context):
        space = context.space_data
        tree = space.edit_tree
        node = tree.nodes.get(self.node_name) if self.node_name else tree.nodes.active
        if node is not None and node.bl_idname == ids.GROUP and node.node_tree is not None:
            space.path.append(node.node_tree, node=node)
            return {"FINISHED"}
        if len(space.path) > 1:
            space.path.pop()
            return {"FINISHED"}
        return {"PASS_THROUGH"}


class SDF_OT_group_input_add(bpy.types.Operator):
    """Add an SDF input to this tree's group interface (a socket on every Group node using it)"""
    bl_idname = "sdf.group_input_add"
    bl_label = "Add Group Input"
    bl_options = {"REGISTER", "UNDO"}

    name: bpy.props.StringProperty(name="Name", default="Shape")

    @classmethod
    def poll(cls, context):
        return _editor_tree(context) is not None

    def execute(self, context):
        tree = _editor_tree(context)
        taken = {item.name for item in tree.interface.items_tree}
        name, n = self.name or "Shape", 2
        while name in taken:
            name, n = f"{self.name or 'Shape'} {n}", n + 1
        tree.interface.new_socket(name, in_out="INPUT", socket_type=ids.SOCKET)
        return {"FINISHED"}


def draw_import(self, context):
    self.layout.operator(SDF_OT_import_scene.bl_idname, text="SDF Scene (.json)")


def draw_export(self, context):
    self.layout.operator(SDF_OT_export_scene.bl_idname, text="SDF Scene (.json)")


CLASSES = (SDF_OT_import_scene, SDF_OT_export_scene, SDF_OT_use_tree, SDF_OT_edit_group,
           SDF_OT_group_input_add)

_keymap_items = []


def register_menus_and_keys():
    bpy.types.TOPBAR_MT_file_import.append(draw_import)
    bpy.types.TOPBAR_MT_file_export.append(draw_export)
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is not None:  # None when Blender runs without a window manager's key configs
        km = kc.keymaps.new(name="Node Editor", space_type="NODE_EDITOR")
        # Tab enters an SDF Group as it enters Blender's own groups; elsewhere the operator
        # passes the key through to Blender's.
        kmi = km.keymap_items.new(SDF_OT_edit_group.bl_idname, "TAB", "PRESS")
        _keymap_items.append((km, kmi))


def unregister_menus_and_keys():
    bpy.types.TOPBAR_MT_file_import.remove(draw_import)
    bpy.types.TOPBAR_MT_file_export.remove(draw_export)
    for km, kmi in _keymap_items:
        try:
            km.keymap_items.remove(kmi)
        except (ReferenceError, RuntimeError):
            pass
    _keymap_items.clear()
