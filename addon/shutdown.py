"""Leaving Python cleanly: what the add-on undoes before the interpreter ends.

Blender run as the `bpy` module (a farm script, `make demo`) shuts itself down from Python's
finalization, and before 5.0 only one way: when the `bpy` module object is freed. Anything that
Blender still holds and that leads back to `bpy` keeps it alive, and then Blender never runs its
exit: its C++ static destructors run instead, with Blender's data and threads still there.
Measured with this add-on: bpy 4.5 hangs for ever after the last line of the script (the sound
device thread is still waiting on the condition variable the destructor of its state destroys),
bpy 4.2 crashes with status 139 (freeing a registered Python class needs the interpreter that is
gone). 5.0 added a second trigger and exits either way.

What holds `bpy`: a class still registered, a handler, a timer or a menu entry (unregister()
removes them), and, still after unregister(), the Python instances of our classes that Blender
keeps on its data: calling a method of ours (a tree's update()) stores the instance on the ID.
Instance -> class -> its functions -> their module's globals -> `bpy`. Blender frees them with
its data, in the exit it cannot reach.

So at exit (an atexit hook, which runs before Python tears modules down), the add-on
unregisters if it still is registered (closing the viewport and bake worker threads and
releasing every GL context), and on the affected builds it empties its unregistered classes of
their functions and properties, so the instances Blender keeps lead nowhere. In the Blender
program (`blender -b`, the UI) Blender disables the add-ons and frees its data before Python
ends, and the hook has nothing left to do.
"""
import atexit
import sys
import types

import bpy

ROOT = __package__.rpartition(".")[0]  # the extension's package: bl_ext.<repo>.sdf_raymarch
_registered = False
_installed = False


def as_module():
    """Whether Blender runs as the bpy module (bpy.app.module is new in 4.3; the program has a
    binary path)."""
    module = getattr(bpy.app, "module", None)
    return bool(not bpy.app.binary_path if module is None else module)


def exit_needs_help():
    """Whether Blender's own exit can be kept from running by what Python still holds: the bpy
    module before Blender 5.0."""
    return as_module() and tuple(bpy.app.version) < (5, 0, 0)


def _ours(cls):
    module = getattr(cls, "__module__", "") or ""
    return module == ROOT or module.startswith(ROOT + ".")


def our_classes():
    """Every bpy_struct subclass defined in this add-on that is still alive, registered or not
    (register() makes new node classes each time, the old ones live on in Blender's data), with
    the add-on's plain mixin classes they inherit methods from (base.SdfNode)."""
    found, todo = {}, list(bpy.types.bpy_struct.__subclasses__())
    seen = set()
    while todo:
        cls = todo.pop()
        if id(cls) in seen:
            continue
        seen.add(id(cls))
        todo.extend(cls.__subclasses__())
        if _ours(cls):
            for base in cls.__mro__:
                if _ours(base):
                    found[id(base)] = base
    return list(found.values())


_CODE = (types.FunctionType, classmethod, staticmethod, property)


def scrub(cls):
    """Drop what leads from cls to module globals: methods, properties and annotations
    (property definitions with their update and poll callbacks). Returns the names dropped."""
    dropped = []
    for name, value in list(vars(cls).items()):
        if name == "__annotations__" or isinstance(value, _CODE):
            try:
                delattr(cls, name)
                dropped.append(name)
            except (AttributeError, TypeError):
                pass
    return dropped


def at_exit():
    if not as_module():
        return  # Blender's exit has unregistered the add-on and freed the data already
    if _registered:
        package = sys.modules.get(__package__)
        if package is not None:
            try:
                package.unregister()
            except Exception as e:  # exiting: say so and go on
                print(f"SDF Raymarch: unregister at exit: {type(e).__name__}: {e}", flush=True)
    if exit_needs_help():
        classes = our_classes()
        if not any(getattr(cls, "is_registered", False) for cls in classes if hasattr(cls, "bl_rna")):
            for cls in classes:  # (a class still registered is Blender's to free: leave them all)
                scrub(cls)


def register():
    global _registered, _installed
    _registered = True
    if not _installed:  # once per process: stale instances outlive unregister, so it stays
        atexit.register(at_exit)
        _installed = True


def unregister():
    global _registered
    _registered = False
