"""Scenes that hold every node type the interpreter runs (glsl/scene/interpreter.py), each
enum choice of each structural parameter once, for tests that compare it with the compiled
shader: each node in a subtree of its own, translated to a cell of a grid, so that probe points
around each cell meet it."""
import os

from sdf_nodes import Graph
from sdf_nodes.catalog import CATALOG
from sdf_nodes.graph import Link
from glsl.scene import interpreter

SPACING = 4.0
DEMOS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "demos")
# What the nodes that read files are given (every variant of the rest of their parameters).
FILES = {"heightfield": {"image": os.path.join(DEMOS, "terrain_height.png"), "size": [3.0, 3.0, 1.0]},
         "mesh_grid": {"grid": os.path.join(DEMOS, "bust.sdfgrid")}}


def _variants(t):
    """({structural param: value}, ...): the defaults, then each choice of each one alone."""
    out = [{}]
    for p in t.params:
        if p.structural:
            out += [{p.name: c} for c in p.choices if c != p.default]
    return out


def _subtree(g, prefix, t, choice):
    """Add a subtree that uses node type t with `choice`; returns its top node (a 3D shape)."""
    n = f"{prefix}_{t.name}"
    if t.role == "primitive":
        top = g.add(n, t.name, **dict(FILES.get(t.name, {}), **choice))
    elif t.role == "combine":
        a = g.add(f"{n}_a", "sphere", radius=0.8, color=[0.9, 0.2, 0.1])
        b = g.add(f"{n}_b", "box", center=[0.5, 0.2, 0.1], half_size=[0.6, 0.5, 0.7], color=[0.1, 0.3, 0.9])
        top = g.add(n, t.name, a=a, b=b, **choice)
    elif t.role == "domain":
        if t.input_dims == 2:
            child = g.add(f"{n}_c", "rectangle", half_x=0.7, half_y=0.4)
        else:
            child = g.add(f"{n}_c", "box", half_size=[0.6, 0.4, 0.5], color=[0.3, 0.8, 0.2])
        top = g.add(n, t.name, shape=child, **choice)
    else:  # a value node: its first output drives a sphere's colour
        v = g.add(n, t.name, **choice)
        top = g.add(f"{n}_s", "sphere", radius=1.0, color=Link(v, t.outputs[0][0]))
    dims = t.dims if t.role != "combine" else 3
    if t.role == "domain" and t.dims is None:
        dims = t.input_dims
    if dims == 2:
        top = g.add(f"{n}_x", "extrude", shape=top, half_height=0.5)
    return top


def scenes(role):
    """[(Graph, [cell centres])] covering every interpreter-supported type of `role`, in
    graphs small enough for the interpreter's block."""
    graphs, g, tops, centres = [], None, [], []

    def flush():
        if tops:
            u = tops[0]
            for i, t in enumerate(tops[1:]):
                u = g.add(f"u{i}", "union", a=u, b=t)
            g.output = u
            graphs.append((g, list(centres)))

    count = 0
    for name in sorted(CATALOG):
        t = CATALOG[name]
        if t.role != role or interpreter.supported_type(t):
            continue
        for k, choice in enumerate(_variants(t)):
            if g is None or count >= 24:
                flush()
                g, tops, centres, count = Graph(), [], [], 0
            top = _subtree(g, f"n{len(graphs)}_{k}", t, choice)
            c = ((count % 6) * SPACING, (count // 6) * SPACING, 0.0)
            tops.append(g.add(f"{top}_t", "translate", shape=top, offset=list(c)))
            centres.append(c)
            count += 1
    flush()
    return graphs
