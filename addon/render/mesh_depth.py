"""The depth of the scene's meshes, drawn by the add-on, for the views that give none.

In Solid shading the SDF objects' picture is depth-tested against the depth Blender's meshes
left in the view's depth buffer (scene_draw.py). In Material Preview and in Rendered shading
with EEVEE or Cycles that buffer holds nothing a draw handler can use (measured in Blender 4.3's
window: it reads 0 everywhere in Material Preview, and Cycles draws a picture, not geometry).
So there the meshes' depth is drawn here, into a depth texture of the region's size, with the
view's own matrices: each mesh object's evaluated triangles (modifiers applied), kept as a GPU
batch until its geometry changes. The SDF picture then compares its depth with that texture
(scene_frag.glsl, OWN_DEPTH) and keeps only what is nearer, which hides an SDF behind a mesh and
draws an SDF in front of one over EEVEE's or Cycles' picture of it.

Drawing the batches is a few Python calls per mesh object and redraw; building one reads the
mesh with foreach_get and hands the arrays to the GPU module as buffers (C speed), once per
geometry change.
"""
import bpy
import gpu

from ..node_tree import mesh_object

DRAWN_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}

_batches = {}   # object name -> GPUBatch, or None for an object without triangles
_dirty = set()  # object names whose geometry changed since their batch was built
_targets = {}   # region pointer -> (size, depth texture, framebuffer)
_shader = None


def shader():
    global _shader
    if _shader is None:
        _shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    return _shader


def geometry_changed(depsgraph):
    """depsgraph_update_post: forget the batches of the objects whose geometry changed."""
    for u in depsgraph.updates:
        if isinstance(u.id, bpy.types.Object) and u.is_updated_geometry:
            _dirty.add(u.id.original.name)


def forget():
    _batches.clear()
    _dirty.clear()
    _targets.clear()


def _batch(obj):
    """The GPU batch of an evaluated object's triangles in its local space (None if it has none)."""
    name = obj.original.name
    if name in _batches and name not in _dirty:
        return _batches[name]
    _dirty.discard(name)
    got = mesh_object.evaluated_arrays(obj)
    batch = None
    if got is not None and len(got[1]):
        batch = _triangles_batch(*got)
    _batches[name] = batch
    return batch


def _triangles_batch(co, tris):
    """A batch of triangles from flat vertex and index arrays, handed to the GPU module as
    buffers of (n, 3) items: no Python object per vertex (a list of tuples took 50 to 100 ms
    on the main thread for 100k vertices)."""
    fmt = gpu.types.GPUVertFormat()
    fmt.attr_add(id="pos", comp_type="F32", len=3, fetch_mode="FLOAT")
    vbo = gpu.types.GPUVertBuf(fmt, len(co) // 3)
    vbo.attr_fill("pos", memoryview(co).cast("B").cast("f", [len(co) // 3, 3]))
    ibo = gpu.types.GPUIndexBuf(type="TRIS", seq=memoryview(tris).cast("B").cast("i", [len(tris) // 3, 3]))
    return gpu.types.GPUBatch(type="TRIS", buf=vbo, elem=ibo)


def _target(region):
    size = (region.width, region.height)
    held = _targets.get(region.as_pointer())
    if held is None or held[0] != size:
        depth = gpu.types.GPUTexture(size, format="DEPTH_COMPONENT32F")
        color = gpu.types.GPUTexture(size, format="R8")  # a colour target, as some drivers want one
        fb = gpu.types.GPUFrameBuffer(depth_slot=depth, color_slots=(color,))
        held = _targets[region.as_pointer()] = (size, depth, fb, color)
    return held


def draw(context):
    """The depth texture of the meshes `context`'s view shows, drawn with its own matrices
    (the window's depth convention: 1 where nothing is)."""
    region, rv3d = context.region, context.region_data
    _, depth, fb, _ = _target(region)
    depsgraph = context.evaluated_depsgraph_get()
    view_projection = rv3d.perspective_matrix
    sh = shader()
    with fb.bind():
        fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
        gpu.state.depth_test_set("LESS_EQUAL")
        gpu.state.depth_mask_set(True)
        with gpu.matrix.push_pop(), gpu.matrix.push_pop_projection():
            gpu.matrix.load_projection_matrix(view_projection)
            sh.bind()
            sh.uniform_float("color", (1.0, 1.0, 1.0, 1.0))
            for inst in depsgraph.object_instances:
                obj = inst.object
                if obj.type not in DRAWN_TYPES or not inst.show_self:
                    continue
                batch = _batch(obj)
                if batch is None:
                    continue
                gpu.matrix.load_matrix(inst.matrix_world)
                batch.draw(sh)
        gpu.state.depth_mask_set(False)
        gpu.state.depth_test_set("NONE")
    return depth
