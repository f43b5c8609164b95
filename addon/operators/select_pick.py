"""Clicking an SDF in the 3D view selects its object: the click's ray is sphere-traced through the
scene's SDF (the union of the visible SDF objects) on the CPU evaluator and cast against the
meshes (scene.ray_cast); the nearer hit wins. An SDF hit selects the SDF object whose own field
is nearest the hit point (Shift: toggles it, as Blender's click select does); a mesh hit, or no
hit at all, passes the click on to Blender's own select.

A click is one ray, so the trace is bounded (at most MAX_STEPS evaluations, up to the view's
clip end); the evaluator is the renderer's CPU twin (sdf_nodes/evaluate.py).
"""
import bpy
from mathutils import Vector

from ...sdf_nodes import compose
from ...sdf_nodes.evaluate import Evaluator
from .. import sdf_objects
from ..console import log_once
from ..registration import registration

MAX_STEPS = 256
HIT_EPSILON = 1e-4   # relative to the distance travelled, as the renderer's relative epsilon
MIN_STEP = 1e-6


def trace(evaluator, origin, direction, far):
    """The ray parameter t of the first surface along origin + t·direction (unit), or None."""
    t = 0.0
    for _ in range(MAX_STEPS):
        p = tuple(origin[i] + t * direction[i] for i in range(3))
        d = evaluator.distance(p)
        if d < HIT_EPSILON * max(1.0, t):
            return t
        t += max(d, MIN_STEP)
        if t > far:
            return None
    return None


def pick(scene, depsgraph, origin, direction, far=1000.0):
    """(SDF object or None, t of the SDF hit or None, t of the mesh hit or None) for a ray."""
    origin, direction = Vector(origin), Vector(direction).normalized()
    parts, _ = sdf_objects.scene_parts(scene, depsgraph)
    sdf_t, owner = None, None
    if parts:
        graph = compose.compose(parts)
        if not graph.validate():
            sdf_t = trace(Evaluator(graph), tuple(origin), tuple(direction), far)
    if sdf_t is not None:
        p = tuple(origin + sdf_t * direction)
        best = None
        for part in parts:
            if part.blend in (compose.SUBTRACT, compose.SMOOTH_SUBTRACT):
                continue
            one = compose.compose([compose.Part(part.name, part.graph, part.placement)])
            if one.validate():
                continue
            d = abs(Evaluator(one).distance(p))
            if best is None or d < best[0]:
                best = (d, part.name)
        if best is not None:
            name = best[1].split("~")[0]
            owner = scene.objects.get(name) or bpy.data.objects.get(name)
    hit, location, *_ = scene.ray_cast(depsgraph, origin, direction, distance=far)
    mesh_t = (location - origin).length if hit else None
    return owner, sdf_t, mesh_t


class SDF_OT_select_pick(bpy.types.Operator):
    """Select the SDF object under the mouse (nearer than any mesh there); otherwise Blender's select"""
    bl_idname = "sdf.select_pick"
    bl_label = "Select SDF Object"
    bl_options = {"REGISTER", "UNDO"}

    location: bpy.props.IntVectorProperty(name="Location", size=2, options={"SKIP_SAVE"},
                                          description="Mouse position in the region, in pixels")
    toggle: bpy.props.BoolProperty(name="Toggle", default=False, options={"SKIP_SAVE"})

    @classmethod
    def poll(cls, context):
        return (context.area is not None and context.area.type == "VIEW_3D" and context.region_data is not None
                and context.mode == "OBJECT")

    def invoke(self, context, event):
        self.location = (event.mouse_region_x, event.mouse_region_y)
        self.toggle = event.shift
        return self.execute(context)

    def execute(self, context):
        if not any(sdf_objects.is_sdf_object(o) for o in context.scene.objects):
            return {"PASS_THROUGH"}
        from bpy_extras import view3d_utils
        region, rv3d = context.region, context.region_data
        try:
            xy = Vector(self.location)
            origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, xy)
            direction = view3d_utils.region_2d_to_vector_3d(region, rv3d, xy)
            far = context.space_data.clip_end if context.space_data is not None else 1000.0
            obj, sdf_t, mesh_t = pick(context.scene, context.evaluated_depsgraph_get(), origin, direction, far)
        except Exception:
            log_once("picking an SDF object")
            return {"PASS_THROUGH"}
        if obj is None or (mesh_t is not None and mesh_t < sdf_t):
            return {"PASS_THROUGH"}  # a mesh is nearer, or nothing of ours: Blender's own select
        view_layer = context.view_layer
        if obj.name not in view_layer.objects:
            return {"PASS_THROUGH"}  # an instance's source, not selectable here
        if self.toggle:
            obj.select_set(not obj.select_get())
        else:
            for o in view_layer.objects.selected:
                o.select_set(False)
            obj.select_set(True)
        if obj.select_get():
            view_layer.objects.active = obj
        return {"FINISHED"}


CLASSES = (SDF_OT_select_pick,)
_register, _unregister = registration(CLASSES)
_keymap_items = []


def register():
    _register()
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is None:  # Blender without key configurations (background)
        return
    km = kc.keymaps.new(name="3D View", space_type="VIEW_3D")
    for shift in (False, True):
        kmi = km.keymap_items.new(SDF_OT_select_pick.bl_idname, "LEFTMOUSE", "CLICK", shift=shift)
        _keymap_items.append((km, kmi))


def unregister():
    for km, kmi in _keymap_items:
        try:
            km.keymap_items.remove(kmi)
        except (ReferenceError, RuntimeError):
            pass
    _keymap_items.clear()
    _unregister()
