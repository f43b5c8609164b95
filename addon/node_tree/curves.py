"""Blender curve and text objects as the Curve Object profile's polylines (sdf_nodes/polylines.py).

The catalogue's `curve` node holds its outlines in a `polylines` parameter; in Blender that
parameter is a hidden JSON text property (what an imported scene file brought, `sdf_polylines`)
beside an Object pointer (`sdf_polylines_object`), which wins when set. What the Graph gets
from an object (param_value):

  - the object as evaluated (its modifiers, its resolution, a text object's glyphs): to_mesh()
    of the evaluated object, in the object's local frame;
  - the boundary edges of its faces (a filled 2D curve, a text object) as closed polylines,
    chained into loops; they fill by the even-odd rule, so the counters of letters are holes;
  - its loose edges (an unfilled curve, an open spline) chained: closed where a chain comes
    back to its start, open (a stroke of the node's thickness) otherwise;
  - the local XY coordinates; a curve whose points leave its XY plane (Extrude, Bevel, a 3D
    curve that is not flat) is refused with a problem on the node, as are no object, an object
    that is neither curve nor text, and a curve with nothing to draw.

A Bézier spline is flattened at its resolution (Blender's own points, t = i / resolution on
each span); flattening_bound() states how far the polylines may be from the true curve.
"""
import json
import math
import threading

import bpy

from ...sdf_nodes import CATALOG
from . import properties

OBJECT_TYPES = ("CURVE", "FONT")
# A curve counts as flat when its points' local z spread is below this fraction of its size.
FLAT_TOLERANCE = 1e-5


def curve_params(node_type):
    """The parameters of `node_type` that hold polylines."""
    return tuple(p for p in node_type.params if p.array)


def object_attr(param):
    return properties.attr_name(param) + "_object"


def _poll(_self, obj):
    return obj.type in OBJECT_TYPES


def node_properties(node_type, update):
    """{attribute: property} for the Object pointer beside each polylines parameter."""
    return {object_attr(p): bpy.props.PointerProperty(
        name="Object", type=bpy.types.Object, poll=_poll, update=update,
        description="The curve or text object whose outlines (in its local XY plane) this profile is")
        for p in curve_params(node_type)}


def followed_objects(tree):
    """Names of the objects the tree's Curve Object nodes read."""
    out = set()
    for n in tree.nodes:
        t = CATALOG.get(getattr(n, "sdf_type", "") or "")
        for p in curve_params(t) if t else ():
            obj = getattr(n, object_attr(p), None)
            if obj is not None:
                out.add(obj.original.name if obj.is_evaluated else obj.name)
    return out


# --- object -> polylines ------------------------------------------------------------------------

def _evaluated(obj):
    """The object as evaluated: itself when it comes from an evaluated tree (a render's
    depsgraph), else through the context's depsgraph, which only Blender's main thread may
    ask for; elsewhere the original (its to_mesh() leaves the modifiers out)."""
    if obj.is_evaluated or threading.current_thread() is not threading.main_thread():
        return obj
    try:
        return obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    except Exception:  # no depsgraph in this context
        return obj


def _chains(edges, closed_only):
    """Edges (pairs of vertex indices) chained into (closed, [vertex, ...]) walks, each edge
    used once. closed_only: every chain closes (face boundaries); otherwise open chains start
    at vertices of odd degree, and what is left is loops."""
    adj = {}
    for k, (a, b) in enumerate(edges):
        adj.setdefault(a, []).append((b, k))
        adj.setdefault(b, []).append((a, k))
    used = [False] * len(edges)
    out = []

    def walk(start):
        path, v = [start], start
        while True:
            nxt = next(((w, k) for w, k in adj[v] if not used[k]), None)
            if nxt is None:
                return path
            used[nxt[1]] = True
            v = nxt[0]
            path.append(v)
            if v == start and closed_only:
                return path

    if not closed_only:
        for v in sorted(adj):
            if len(adj[v]) % 2 == 1 and any(not used[k] for _, k in adj[v]):
                path = walk(v)
                if len(path) >= 2:
                    out.append((False, path))
    for k, (a, _) in enumerate(edges):
        if not used[k]:
            path = walk(a)
            closed = path[-1] == path[0]
            if closed:
                path = path[:-1]
            if len(path) >= (3 if closed else 2):
                out.append((closed, path))
            elif len(path) == 2:
                out.append((False, path))
    return out


def mesh_polylines(verts, edges, face_edge_counts):
    """(value, z range) from a mesh's vertices [(x, y, z)], edges [(a, b)] and how many faces
    use each edge: boundary edges of faces as closed polylines, loose edges chained."""
    boundary = [e for e, c in zip(edges, face_edge_counts) if c == 1]
    loose = [e for e, c in zip(edges, face_edge_counts) if c == 0]
    value, used = [], set()
    for group, closed_only in ((boundary, True), (loose, False)):
        for closed, path in _chains(group, closed_only):
            used.update(path)
            value.append({"closed": closed,
                          "points": [[properties.f32(verts[i][0]), properties.f32(verts[i][1])] for i in path]})
    zs = [verts[i][2] for i in used]
    return value, ((min(zs), max(zs)) if zs else (0.0, 0.0))


def object_polylines(obj):
    """(polylines value, [problem, ...]) for a curve or text object, as evaluated."""
    if obj is None:
        return [], ["choose the curve or text object this profile follows"]
    if obj.type not in OBJECT_TYPES:
        return [], [f"'{obj.name}' is a {obj.type.lower()} object: choose a curve or text object"]
    ev = _evaluated(obj)
    try:
        mesh = ev.to_mesh()
    except RuntimeError as e:
        return [], [f"'{obj.name}' gives no geometry ({e})"]
    try:
        if mesh is None:
            return [], [f"'{obj.name}' is empty: it has no splines or characters to outline"]
        n = len(mesh.vertices)
        co = [0.0] * (3 * n)
        mesh.vertices.foreach_get("co", co)
        verts = [(co[3 * i], co[3 * i + 1], co[3 * i + 2]) for i in range(n)]
        ev_ = [0] * (2 * len(mesh.edges))
        mesh.edges.foreach_get("vertices", ev_)
        edges = [(ev_[2 * k], ev_[2 * k + 1]) for k in range(len(mesh.edges))]
        loop_edges = [0] * len(mesh.loops)
        mesh.loops.foreach_get("edge_index", loop_edges)
    finally:
        ev.to_mesh_clear()
    counts = [0] * len(edges)
    for k in loop_edges:
        counts[k] += 1
    value, (zlo, zhi) = mesh_polylines(verts, edges, counts)
    if not value:
        what = "characters" if obj.type == "FONT" else "splines"
        return [], [f"'{obj.name}' is empty: it has no {what} to outline"]
    size = max(max(abs(c) for p in value for q in p["points"] for c in q), 1e-6)
    if zhi - zlo > FLAT_TOLERANCE * max(size, 1.0):
        return [], [f"'{obj.name}' is not flat: its points reach from z = {zlo:.3g} to {zhi:.3g} in its local "
                    "frame; a profile lies in the local XY plane (set Extrude, Bevel and Offset to 0 and "
                    "keep the points at one z; Extrude or Revolve gives the depth)"]
    return value, []


def param_value(node, param):
    """(value, problems) for a Curve node's polylines: from its object when one is set, else
    what it holds (an imported scene file's points); neither is a problem."""
    obj = getattr(node, object_attr(param), None)
    if obj is not None:
        return object_polylines(obj)
    stored = getattr(node, properties.attr_name(param), "")
    if not stored:
        return [], ["choose the curve or text object this profile follows"]
    try:
        return json.loads(stored), []
    except ValueError as e:
        return [], [f"the stored outlines are not valid JSON ({e}): choose a curve or text object"]


def flattening_bound(obj):
    """(bound, resolution) for a curve object's Bézier splines as flattened: no point of the
    polylines is farther than `bound` from the true curve, and the other way round (a chord over
    a parameter step h of a cubic is within h² / 8 · max |B''| of it, and |B''| <= 6 · the
    largest second difference of its control points). None for text (its glyphs' control points
    are not exposed) and NURBS; 0 for poly splines."""
    if obj is None or obj.type != "CURVE":
        return None
    worst, res = 0.0, None
    for sp in _evaluated(obj).data.splines:
        if sp.type == "POLY":
            continue
        if sp.type != "BEZIER":
            return None
        res = sp.resolution_u
        pts = list(sp.bezier_points)
        spans = list(zip(pts, pts[1:])) + ([(pts[-1], pts[0])] if sp.use_cyclic_u and len(pts) > 1 else [])
        for a, b in spans:
            p0, p1, p2, p3 = a.co, a.handle_right, b.handle_left, b.co
            dd = max(math.dist(p0 - 2 * p1 + p2, (0, 0, 0)), math.dist(p1 - 2 * p2 + p3, (0, 0, 0)))
            worst = max(worst, 0.75 * dd / (sp.resolution_u ** 2))
    return worst, res


def draw(node, layout, param, full=False):
    """The object selector and what the node holds."""
    layout.prop(node, object_attr(param), text="" if not full else "Object")
    if not full:
        return
    obj = getattr(node, object_attr(param), None)
    if obj is None:
        stored = getattr(node, properties.attr_name(param), "")
        if stored:
            try:
                value = json.loads(stored)
                layout.label(text=f"{len(value)} polylines stored (no object)")
            except ValueError:
                layout.label(text="stored outlines unreadable", icon="ERROR")
        return
    try:
        bound = flattening_bound(obj)
    except Exception:
        bound = None
    if bound is not None and bound[1] is not None:
        layout.label(text=f"Flattened at resolution {bound[1]}: within {bound[0]:.3g} of the Bézier")
    elif obj.type == "FONT":
        layout.label(text=f"Glyphs flattened at resolution {obj.data.resolution_u}")
