"""Load the checkout as the package `sdf_raymarch`, as Blender loads the extension.

Inside Blender the checkout is `bl_ext.<repo>.sdf_raymarch` and addon/ imports its siblings
relatively (`from ..sdf_nodes import ...`); loading it here under one package name runs those
imports exactly as Blender does. Tests that use bpy must use `sdf_raymarch.sdf_nodes`, not the
top-level `sdf_nodes` the pure tests import: they are two copies of the same modules, and their
classes are not the same classes.
"""
import importlib.util
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE = "sdf_raymarch"


def load_package():
    """The checkout as package `sdf_raymarch` (imported once per process)."""
    if PACKAGE in sys.modules:
        return sys.modules[PACKAGE]
    spec = importlib.util.spec_from_file_location(
        PACKAGE, os.path.join(ROOT, "__init__.py"), submodule_search_locations=[ROOT])
    module = importlib.util.module_from_spec(spec)
    sys.modules[PACKAGE] = module
    spec.loader.exec_module(module)
    return module


def fresh_file():
    """An empty file: no trees, one scene, no objects (registration stays)."""
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene
