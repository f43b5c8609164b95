"""The Blender layer: everything that imports bpy lives under this package.

register() registers, in this order: the SDF socket, the tree type, the node classes (generated
from the catalogue, then Output, Group, Group Input, Object Transform), the Add menus, the scene
settings (scene.sdf_raymarch), the panels, the operators with their File menu entries and key,
and the app handlers. unregister() takes all of it away in reverse, so register, unregister,
register works (and leaves nothing behind).

Entry points for the render engine are gathered in addon/api.py.
"""
import bpy

from . import (bake, compat, demo_scene, diagnostics, engine, events, export_glsl, groups, handlers, menus,
               nodes, objects, operators, output, panels, preview, scene_settings, shutdown, sockets, tree)
from .console import reset as reset_console

_classes = []
_settings_class = None
# Modules with their own register()/unregister(): the exit hook (shutdown.py: unregisters at
# Python's exit where Blender would not), the render engine (final render and viewport), demo
# scenes, GLSL export, node preview, mesh bake.
_MODULES = (shutdown, engine, demo_scene, export_glsl, preview, bake)
_registered_modules = []


def _register_class(cls):
    bpy.utils.register_class(cls)
    _classes.append(cls)


def register():
    global _settings_class
    if _classes:  # registered already: start clean
        unregister()
    try:
        for cls in sockets.CLASSES + tree.CLASSES:
            _register_class(cls)
        for cls in nodes.make_classes() + output.CLASSES + groups.CLASSES + objects.CLASSES:
            _register_class(cls)
        for cls in menus.make_classes():
            _register_class(cls)
        menus.register_menu()
        _settings_class = scene_settings.make_settings_class()
        _register_class(_settings_class)
        bpy.types.Scene.sdf_raymarch = bpy.props.PointerProperty(type=_settings_class)
        for cls in panels.CLASSES + operators.CLASSES:
            _register_class(cls)
        operators.register_menus_and_keys()
        for module in _MODULES:
            module.register()
            _registered_modules.append(module)
        handlers.register()
        events.enabled = True
        # Bring trees already in the file up to date. While Blender starts, add-ons register
        # before any file is loaded and bpy.data is restricted; load_post runs for it later.
        if hasattr(bpy.data, "node_groups"):
            handlers.on_load_post()
    except Exception:
        unregister()
        raise


def unregister():
    global _settings_class
    events.enabled = False
    trees = compat.release_evaluated_trees()  # Blender 4.2 (see compat.py)
    handlers.unregister()
    while _registered_modules:
        try:
            _registered_modules.pop().unregister()
        except (RuntimeError, ValueError) as e:  # half-registered after a failed register()
            print(f"SDF Raymarch: unregister: {e}")
    operators.unregister_menus_and_keys()
    if hasattr(bpy.types.Scene, "sdf_raymarch"):
        del bpy.types.Scene.sdf_raymarch
    try:
        menus.unregister_menu()
    except ValueError:
        pass  # never appended (register failed before)
    for cls in reversed(_classes):
        try:
            bpy.utils.unregister_class(cls)
        except RuntimeError:
            pass
    _classes.clear()
    _settings_class = None
    diagnostics.unregister()
    events.clear()
    reset_console()
    compat.restore_scene_trees(trees)
