"""Bake SDF to Mesh: the operator that turns the scene's SDF tree into a mesh object.

The bake itself is glsl.mesh.bake.bake(); this module only finds the Graph, has the add-on's
render process run the bake (addon/render/service.py: its GPU passes and marching cubes then
never hold Blender's interpreter) and builds the object. In the UI the operator is modal: it
shows progress, keeps the interface alive and stops between slabs on Esc. In background mode
(`blender -b`, tests) it waits. Where no render process can start, the bake runs on a worker
thread with its own EGL context, as before (docs/architecture.md).
"""
import threading
import time
from array import array

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatVectorProperty, IntProperty, StringProperty

from ...glsl.mesh import bake as mesh_mod
from ...glsl.render.renderer import Renderer, RenderError
from ...glsl.service import client as client_mod
from ...sdf_nodes import SceneError
from .. import api
from ..render import service

READABLE = (SceneError, mesh_mod.MeshError, RenderError)  # errors whose str() is one line for the user


def scene_graph(context):
    """The checked Graph of the scene's chosen SDF tree. Raises SceneError with a readable line
    (also when the scene has no tree)."""
    graph, _ = api.scene_graph(context.scene)
    return graph.check()


# What the operator bakes: a function of the context that returns a Graph. Swapped by tests (and
# by anything that wants to bake a Graph it already has).
graph_source = scene_graph


class ServiceBakeJob:
    """One bake in the render process. progress is 0..1; once done, mesh or error is set.
    cancel() stops it between slabs. poll() reads what arrived (never blocks); wait(t)
    waits up to t seconds for it, releasing the interpreter lock."""

    def __init__(self, graph, resolution, bounds, normals):
        self.progress = 0.0
        self.mesh = None
        self.error = None
        self.done = False
        self._svc = service.get()
        self._job = client_mod.Job(self._svc, "bake", graph=graph.dumps(), base_dir=graph.base_dir,
                                   resolution=resolution, bounds=[list(b) for b in bounds] if bounds else None,
                                   normals=normals)

    def _take(self, events):
        for e in events:
            kind = e.get("type")
            if kind == "progress":
                self.progress = e["done"] / e["total"]
            elif kind == "mesh":
                self.mesh = client_mod.mesh_from(self._svc, e)
                self._finish()
            elif kind in ("error", "exit"):
                self.error = RenderError(e["message"])
                self._finish()
            elif kind == "cancelled":
                self.mesh = mesh_mod.Mesh(array("f"), array("i"), None, None, cancelled=True)
                self._finish()

    def _finish(self):
        self.done = True
        self._job.close()

    def poll(self):
        if not self.done:
            self._take(self._job.events())

    def wait(self, timeout):
        if not self.done:
            self._take(self._job.wait(timeout))

    def cancel(self):
        if not self.done:
            self._job.cancel()


class BakeJob:
    """One bake on its own thread with its own GL context (when no render process can run).
    progress is 0..1; when done, mesh or error is set. cancel() stops it between slabs."""

    def __init__(self, graph, resolution, bounds, normals):
        self.progress = 0.0
        self.mesh = None
        self.error = None
        self._cancel = threading.Event()
        self._args = (graph, resolution, bounds, normals)
        self.thread = threading.Thread(target=self._run, name="sdf-bake", daemon=True)
        self.thread.start()

    def _run(self):
        graph, resolution, bounds, normals = self._args
        try:
            with Renderer() as r:
                self.mesh = mesh_mod.bake(graph, resolution, bounds, normals=normals, renderer=r,
                                          progress=self._on_progress, cancel=self._cancel.is_set)
        except Exception as e:  # reported by the operator, on the main thread
            self.error = e

    def _on_progress(self, done, total):
        self.progress = done / total

    def cancel(self):
        self._cancel.set()

    @property
    def done(self):
        return not self.thread.is_alive()

    def poll(self):
        pass

    def wait(self, timeout):
        self.thread.join(timeout)


def start_bake(graph, resolution, bounds, normals):
    """The bake as a job of the render process, or on a thread when there is none."""
    try:
        return ServiceBakeJob(graph, resolution, bounds, normals)
    except service.ServiceError as e:
        print(f"SDF Raymarch: {e}; baking in Blender's process", flush=True)
        return BakeJob(graph, resolution, bounds, normals)


def mesh_object(context, mesh, name="SDF Bake", smooth=True):
    """A new object holding mesh (a glsl.mesh.bake.Mesh), linked to the active collection, selected
    and active. Arrays go in through foreach_set: no per-vertex Python work except the custom
    normals, which Blender takes as one vector per vertex."""
    me = bpy.data.meshes.new(name)
    nv, nt = mesh.vertex_count, mesh.triangle_count
    me.vertices.add(nv)
    me.vertices.foreach_set("co", mesh.vertices)
    me.loops.add(3 * nt)
    me.loops.foreach_set("vertex_index", mesh.triangles)
    me.polygons.add(nt)
    me.polygons.foreach_set("loop_start", array("i", range(0, 3 * nt, 3)))
    me.polygons.foreach_set("loop_total", array("i", [3]) * nt)
    me.update(calc_edges=True)  # edges from the loops first: validate() counts missing ones as faults
    changed = me.validate(clean_customdata=False)
    if smooth:
        me.shade_smooth()
        if mesh.normals is not None and len(mesh.normals) == 3 * len(me.vertices):
            n = mesh.normals
            me.normals_split_custom_set_from_vertices([n[i:i + 3] for i in range(0, len(n), 3)])
    else:
        me.shade_flat()
    ob = bpy.data.objects.new(name, me)
    context.collection.objects.link(ob)
    for other in context.selected_objects:
        other.select_set(False)
    ob.select_set(True)
    context.view_layer.objects.active = ob
    return ob, changed


class SDF_OT_bake_mesh(bpy.types.Operator):
    """Bake the scene's SDF tree to a mesh object (marching cubes on a grid sampled on the GPU)"""
    bl_idname = "sdf.bake_mesh"
    bl_label = "Bake SDF to Mesh"
    # UNDO without REGISTER: no redo panel, which would rerun a bake of seconds on every tweak.
    bl_options = {"UNDO"}

    resolution: IntProperty(
        name="Resolution", description="Grid cells along the longest side of the box",
        default=128, min=mesh_mod.MIN_RESOLUTION, max=mesh_mod.MAX_RESOLUTION, soft_max=512)
    use_bounds: BoolProperty(
        name="Custom Bounds",
        description="Bake inside the box below, clipping the shape (needed for unbounded shapes "
                    "such as planes and repetitions); otherwise the shape's own bounds")
    bounds_min: FloatVectorProperty(name="Min", size=3, default=(-1.0, -1.0, -1.0), subtype="XYZ", unit="LENGTH")
    bounds_max: FloatVectorProperty(name="Max", size=3, default=(1.0, 1.0, 1.0), subtype="XYZ", unit="LENGTH")
    shading: EnumProperty(
        name="Shading", default="SMOOTH",
        items=[("SMOOTH", "Smooth", "Smooth shading with normals from the SDF gradient"),
               ("FLAT", "Flat", "Flat shading: crisper for boxes and other hard-surface shapes")])
    name: StringProperty(name="Name", default="SDF Bake")

    _job = None
    _timer = None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "resolution")
        layout.prop(self, "shading")
        layout.prop(self, "name")
        layout.prop(self, "use_bounds")
        col = layout.column()
        col.enabled = self.use_bounds
        col.prop(self, "bounds_min")
        col.prop(self, "bounds_max")

    def _start(self, context):
        try:
            graph = graph_source(context)
            bounds = (tuple(self.bounds_min), tuple(self.bounds_max)) if self.use_bounds else None
            mesh_mod.grid_for(graph, self.resolution, bounds)  # bad requests fail here, at once
        except READABLE as e:
            self.report({"ERROR"}, str(e))
            return False
        except Exception as e:  # a converter bug: say what, without a traceback dialog
            self.report({"ERROR"}, f"could not read the SDF tree: {type(e).__name__}: {e}")
            return False
        self._job = start_bake(graph, self.resolution, bounds, "smooth" if self.shading == "SMOOTH" else "flat")
        context.window_manager.progress_begin(0.0, 1.0)
        return True

    def _finish(self, context):
        context.window_manager.progress_end()
        job, self._job = self._job, None
        if job.error is not None:
            e = job.error
            self.report({"ERROR"}, str(e) if isinstance(e, READABLE) else f"the bake failed: {type(e).__name__}: {e}")
            return {"CANCELLED"}
        m = job.mesh
        if m.cancelled:
            self.report({"WARNING"}, "bake cancelled")
            return {"CANCELLED"}
        for w in m.warnings:
            self.report({"WARNING"}, w)
        t0 = time.perf_counter()
        ob, changed = mesh_object(context, m, self.name, self.shading == "SMOOTH")
        if changed:
            self.report({"WARNING"}, "Blender's mesh validation corrected the baked mesh")
        self.report({"INFO"}, f"baked {ob.name}: {m.vertex_count} vertices, {m.triangle_count} triangles "
                              f"({'x'.join(map(str, m.grid.cells))} grid, {m.timings.get('total', 0.0):.1f} s "
                              f"+ {time.perf_counter() - t0:.1f} s to build)")
        return {"FINISHED"}

    def execute(self, context):
        if not self._start(context):
            return {"CANCELLED"}
        wm = context.window_manager
        if context.window is not None and not bpy.app.background:
            self._timer = wm.event_timer_add(0.1, window=context.window)
            wm.modal_handler_add(self)
            return {"RUNNING_MODAL"}
        while not self._job.done:  # background: nothing to keep alive, wait
            self._job.wait(0.1)
            wm.progress_update(self._job.progress)
        return self._finish(context)

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self, width=360)

    def modal(self, context, event):
        if event.type == "ESC" and self._job is not None:
            self._job.cancel()  # the thread stops after its current slab; finish below
        if event.type == "TIMER" and self._job is not None:
            self._job.poll()
            context.window_manager.progress_update(self._job.progress)
            if self._job.done:
                context.window_manager.event_timer_remove(self._timer)
                self._timer = None
                return self._finish(context)
        return {"PASS_THROUGH"} if event.type != "ESC" else {"RUNNING_MODAL"}


def menu_entry(self, context):
    self.layout.operator(SDF_OT_bake_mesh.bl_idname, icon="MESH_DATA")


CLASSES = (SDF_OT_bake_mesh,)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register_classes()
    bpy.types.VIEW3D_MT_object.append(menu_entry)


def unregister():
    bpy.types.VIEW3D_MT_object.remove(menu_entry)
    _unregister_classes()
