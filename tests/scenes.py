"""Small graphs used across the tests: one per node type, and random ones."""
import functools
import math
import os
import tempfile

from sdf_nodes import CATALOG, Graph
from sdf_nodes.graph import Link
from sdf_nodes.mesh_grid import MeshGrid


@functools.lru_cache(maxsize=None)
def box_grid_file(n=13, voxel=0.15, half=(0.5, 0.35, 0.4)):
    """A mesh grid file of a box's exact distance (sampled in Python, no GPU) in a temporary
    folder: the file a mesh_grid node of the one-node-per-type tests reads."""
    lo = tuple(-0.5 * voxel * (n - 1) for _ in range(3))
    vals = []
    for k in range(n):
        for j in range(n):
            for i in range(n):
                q = [abs(c) - h for c, h in zip((lo[0] + voxel * i, lo[1] + voxel * j, lo[2] + voxel * k), half)]
                vals.append(math.sqrt(sum(max(x, 0.0) ** 2 for x in q)) + min(max(q), 0.0))
    path = os.path.join(tempfile.mkdtemp(prefix="sdf-test-grid-"), "box.sdfgrid")
    MeshGrid((n, n, n), lo, voxel, vals, key=("test-box", n, voxel)).save(path)
    return path


def value_graph(type_name):
    """A value node fed by Position where it has an input (so it varies and compiles to GLSL),
    each of its outputs the colour of a sphere of a union."""
    t = CATALOG[type_name]
    g = Graph()
    g.add("pos", "position")
    g.add("sx", "separate_xyz", vector=Link("pos"))
    first = next((p for p in t.params if p.linkable), None)
    links = {}
    if first is not None:
        links[first.name] = Link("pos") if first.kind in ("vec3", "color") else Link("sx", "x")
    g.add("n", type_name, **links)
    shape = None
    for k, (out, _) in enumerate(t.outputs):
        s = g.add(f"s{k}", "sphere", center=[0.3 * k, 0.0, 0.0], radius=0.4, color=Link("n", out))
        shape = s if shape is None else g.add(f"u{k}", "union", a=shape, b=s)
    g.output = shape
    return g


def graph_for(type_name):
    """A graph whose output is a node of type_name over simple children."""
    t = CATALOG[type_name]
    g = Graph()
    if t.role == "value":
        return value_graph(type_name)
    if t.role == "primitive" and t.dims == 2:  # a profile is seen through an extrusion
        g.add("n", type_name)
        g.output = g.add("x", "extrude", shape="n", half_height=0.4)
    elif type_name == "mesh_grid":  # it reads a file: a box's grid
        g.output = g.add("n", type_name, grid=box_grid_file())
    elif t.role == "primitive":
        g.output = g.add("n", type_name)
    elif t.input_dims == 2:
        g.add("c", "rounded_rectangle", half_x=0.35, half_y=0.25, radius=0.05, color=[0.2, 0.7, 0.3])
        g.output = g.add("n", type_name, shape="c")
        if t.dims == 2:  # a profile of a profile (Profile Transform): seen through an extrusion
            g.output = g.add("x", "extrude", shape="n", half_height=0.4)
    elif t.role == "combine":
        g.add("a", "box", center=[0.2, 0.1, 0.0], half_size=[0.5, 0.4, 0.3], color=[0.9, 0.2, 0.1])
        g.add("b", "sphere", center=[0.4, 0.0, 0.2], radius=0.45, color=[0.1, 0.3, 0.9])
        g.output = g.add("n", type_name, a="a", b="b")
    else:
        g.add("c", "box", center=[0.3, 0.1, 0.05], half_size=[0.35, 0.25, 0.2])
        g.output = g.add("n", type_name, shape="c")
    return g


def random_params(rng, t):
    out = {}
    for p in t.params:
        if p.structural:
            continue
        if p.kind == "float":
            lo = p.min if p.min is not None else -1.0
            hi = p.max if p.max is not None else lo + 1.5
            v = rng.uniform(max(lo, 0.05) if p.min is not None and p.min >= 0 else lo, min(hi, lo + 1.5))
            out[p.name] = round(v, 3)
        elif p.kind == "int":
            out[p.name] = rng.randint(int(p.min or 1), int(min(p.max or 8, 8)))
        elif p.kind in ("vec3", "color"):
            lo = 0.05 if p.min is not None else -0.6
            out[p.name] = [round(rng.uniform(lo, 0.8), 3) for _ in range(3)]
        elif p.kind == "int3":
            out[p.name] = [rng.randint(1, 3) for _ in range(3)]
        elif p.kind == "bool3":
            out[p.name] = [rng.random() < 0.5 for _ in range(3)]
    if t.name in ("repeat", "repeat_neighbors", "repeat_limited"):
        out["period"] = [round(rng.uniform(1.5, 3.0), 3), round(rng.uniform(1.5, 3.0), 3), 0.0]
    if t.name == "plane":
        out["normal"] = [0.1, 0.2, 1.0]
    if t.name in ("twist", "bend"):
        out["rate"] = round(rng.uniform(-0.5, 0.5), 3)
    if t.name == "extrude":
        out["rounding"] = min(out["rounding"], out["half_height"])
        out["taper"] = round(rng.uniform(-0.5, 0.5), 3)
    return out


def random_graph(rng, size=8, types=None):
    """A random valid tree of about `size` nodes using every role."""
    # not the mesh grid: it needs its file (tests/test_mesh_grid.py has its own scenes)
    names = [n for n in (types or list(CATALOG)) if CATALOG[n].role != "value" and n != "mesh_grid"]
    # by what they give: 3 (a shape) or 2 (a profile); combine nodes give what they are given
    prims = {d: [n for n in names if CATALOG[n].role == "primitive" and CATALOG[n].dims == d] for d in (2, 3)}
    ops = {d: [n for n in names if CATALOG[n].role != "primitive" and CATALOG[n].dims in (d, None)] for d in (2, 3)}
    g = Graph()
    counter = [0]

    def new_id():
        counter[0] += 1
        return f"n{counter[0]}"

    def build(budget, dims=3):
        if budget <= 1 or rng.random() < 0.25 or not ops[dims]:
            name = rng.choice(prims[dims])
            return g.add(new_id(), name, **random_params(rng, CATALOG[name]))
        name = rng.choice(ops[dims])
        t = CATALOG[name]
        if t.role == "combine":
            a = build(budget // 2, dims)
            b = build(budget - budget // 2 - 1, dims)
            return g.add(new_id(), name, a=a, b=b, **random_params(rng, t))
        if t.input_dims == 2 and not prims[2]:
            return build(budget, dims)
        child = build(budget - 1, t.input_dims)
        return g.add(new_id(), name, shape=child, **random_params(rng, t))

    g.output = build(size)
    return g
