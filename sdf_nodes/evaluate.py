"""The CPU reference evaluator: the oracle every GPU result is tested against.

It runs the lowered program (sdf_nodes.program) with each node type's Python reference
functions from the catalogue. `distance(p)` gives the signed distance; `material(p)` gives
(distance, colour), with colours carried through booleans as the shader carries them.
"""
from types import SimpleNamespace

from . import height_grid
from .catalog import CATALOG
from .fields import convert, following, implicit_positions
from .nodes.primitives import box_distance
from .program import (FAR, BoundBlock, CellLoop, DistStep, Fold, Gate, PointStep, PostStep, UnionBegin, ValueStep,
                      bound_margin, bound_slacks, lower)
from .vec import length


COPIES = ("lazy", "all", "previous")


class Evaluator:
    def __init__(self, graph, root=None, bounds=False, copies="lazy"):
        """bounds: mirror a shader generated with bounding volumes (sdf_nodes.program).
        copies: how repetitions evaluate their candidate copies (sdf_nodes/repetition.py):
        "lazy", nearest bounding box first while one can be nearer; "all", every candidate
        (the neighbour-checked reference); "previous", as before repetitions were bounds (the
        own cell, or it and the nearest neighbour on each axis: catalog.Previous). Each as the
        shader generated with the same copies."""
        if copies not in COPIES:
            raise ValueError(f"copies must be one of {', '.join(COPIES)}, not {copies!r}")
        graph.check()
        self.lazy, self.previous = copies == "lazy", copies == "previous"
        analysis = graph.fields()
        self.program = lower(graph, root, bounds, analysis)
        self.types = {n: CATALOG[graph.nodes[n].type] for n in self.program.nodes}
        self.params = {n: self.types[n].resolve(analysis.params[n]) for n in self.program.nodes}
        # What the distance of a node whose size a field drives is multiplied by (fields.py)
        self.scale = {n: analysis.step_factor(n) for n in self.program.nodes}
        # (reach, radius) of the nodes whose scaled distance holds only near their shape: beyond
        # reach of the origin, the distance to the ball of radius stands in (catalog.field_region)
        self.region = {n: analysis.region(n) for n in self.program.nodes
                       if self.scale[n] is not None and self.types[n].field_region is not None}
        self.ctx = analysis.ctx
        self.implicit = {n: implicit_positions(self.types[n], graph.nodes[n]) for n in self.program.nodes}
        for n in self.program.nodes:
            if self.types[n].texture_param:  # a heightfield or mesh grid: its data, from the file or function
                (self.types[n].attach or height_grid.attach)(self.params[n], graph, n)
        # (centre, half size, margin) of every node a BoundBlock tests: the margin is the box's
        # own and the slack of the operations above it (sdf_nodes.program.bound_slacks)
        self.boxes = {}
        slacks = bound_slacks(graph, root, analysis) if bounds else {}
        node_bounds = graph.node_bounds(root, analysis)
        # Each repetition's layout of its copies, from its shape's bounds.
        self.layouts = {n: self.types[n].copies.layout(self.params[n], node_bounds[graph.nodes[n].inputs["shape"]])
                        for n in self.program.nodes if self.types[n].copies is not None}
        for n in (self.program.nodes if bounds else ()):
            if n not in node_bounds:  # a value node: no shape, no box
                continue
            lo, hi = node_bounds[n]
            self.boxes[n] = (tuple((a + b) / 2 for a, b in zip(lo, hi)), tuple((b - a) / 2 for a, b in zip(lo, hi)),
                             bound_margin(lo, hi) + slacks.get(n, 0.0))

    def distance(self, p):
        return self._run(p, False)

    def material(self, p):
        return self._run(p, True)

    def distances(self, points):
        return [self._run(tuple(float(x) for x in p), False) for p in points]

    def _run(self, p, with_color):
        pts = [None] * self.program.point_count
        ds = [None] * self.program.dist_count
        self.vs = [None] * self.program.value_count
        pts[0] = p
        self._block(self.program.steps, pts, ds, with_color)
        return ds[self.program.result]

    def _with_fields(self, t, P, fields):
        """P with the per-point values of its fields, and the derived values that follow them
        recomputed from those (fields.following); the others stay, as the shader's uniforms do."""
        P = SimpleNamespace(**vars(P))
        for name, (var, src, dst) in fields.items():
            setattr(P, name, convert(self.vs[var], src, dst))
        for d in following(t, fields):
            setattr(P, d.name, d.compute(P))
        return P

    def _scaled(self, node, d, mat):
        k = self.scale[node]
        if k is None:
            return d
        return (d[0] * k, d[1]) if mat else d * k

    def _block(self, steps, pts, ds, mat):
        types, params = self.types, self.params
        for s in steps:
            t, P = types[s.node], params[s.node]
            if getattr(s, "fields", None):
                P = self._with_fields(t, P, s.fields)
            if isinstance(s, ValueStep):
                ctx = self.ctx
                ctx = SimpleNamespace(p=pts[s.point], world=pts[0], frame=ctx.frame, fps=ctx.fps, seconds=ctx.seconds,
                                      cell=pts[s.cell] if s.cell >= 0 else (0.0, 0.0, 0.0))
                implicit = self.implicit[s.node]
                if implicit:  # an unlinked Vector of a texture: the point (catalog.Param.implicit)
                    P = SimpleNamespace(**vars(P))
                    for name in implicit:
                        setattr(P, name, ctx.p)
                self.vs[s.out] = t.value(P, ctx)[s.output]
            elif isinstance(s, PointStep):
                pts[s.out] = t.point(pts[s.src], P)
            elif isinstance(s, DistStep):
                if t.role == "primitive":
                    if mat and t.material:
                        ds[s.out] = t.material(pts[s.point], P)
                    else:
                        d = t.distance(pts[s.point], P)
                        ds[s.out] = (d, P.color) if mat else d
                    if s.fields:
                        ds[s.out] = self._scaled(s.node, ds[s.out], mat)
                else:
                    a, b = ds[s.args[0]], ds[s.args[1]]
                    ds[s.out] = t.material(a, b, P) if mat else t.distance(a, b, P)
                    if s.fields:  # a boolean's size a field drives: its own distance, as a primitive's
                        ds[s.out] = self._scaled(s.node, ds[s.out], mat)
            elif isinstance(s, PostStep):
                v = ds[s.arg]
                if t.post is not None:  # else only the step factor's (a point moved by a field)
                    v = (t.post(v[0], pts[s.point], P), v[1]) if mat else t.post(v, pts[s.point], P)
                ds[s.out] = v
                if s.fields:
                    ds[s.out] = self._scaled(s.node, ds[s.out], mat)
                    if s.node in self.region:
                        reach, radius = self.region[s.node]["reach"], self.region[s.node]["radius"]
                        r = length(pts[s.point])
                        if r > reach:
                            ds[s.out] = (r - radius, v[1]) if mat else r - radius
            elif isinstance(s, BoundBlock):
                c, h, margin = self.boxes[s.node]
                p = pts[s.point]
                b = box_distance((p[0] - c[0], p[1] - c[1], p[2] - c[2]), h)
                if b > margin:
                    ds[s.out] = (b, (0.0, 0.0, 0.0)) if mat else b
                else:
                    self._block(s.body, pts, ds, mat)
                    ds[s.out] = ds[s.result]
            elif isinstance(s, UnionBegin):
                ds[s.out] = (FAR, (0.0, 0.0, 0.0)) if mat else FAR
            elif isinstance(s, Fold):
                a, b = (ds[s.arg], ds[s.best]) if s.first else (ds[s.best], ds[s.arg])
                if mat:
                    ds[s.best] = a if a[0] <= b[0] else b
                else:
                    ds[s.best] = min(a, b)
            elif isinstance(s, Gate):
                c, h, _ = self.boxes[s.node]
                p = pts[s.point]
                best = ds[s.best][0] if mat else ds[s.best]
                if box_distance((p[0] - c[0], p[1] - c[1], p[2] - c[2]), h) < best:
                    self._block(s.body, pts, ds, mat)
            elif isinstance(s, CellLoop):
                # As the shader: the bound of the copies past the window, then the own cell's
                # copy, then the others nearest box first while a box is nearer than the best
                # (sdf_nodes/repetition.py); with copies="all", every candidate in index order.
                if self.previous:
                    best = None
                    for q in t.copies.previous.points(pts[s.src], P):
                        pts[s.cell] = q
                        pts[s.index] = t.copies.index(pts[s.src], q, P)
                        self._block(s.body, pts, ds, mat)
                        v = ds[s.result]
                        if best is None or (v[0] if mat else v) < (best[0] if mat else best):
                            best = v
                    ds[s.out] = best
                    continue
                beyond, own, others, candidates = t.copies.candidates(pts[s.src], self.layouts[s.node])
                best = (beyond, (0.0, 0.0, 0.0)) if mat else beyond
                if self.lazy:
                    first, rest = [candidates[own]], sorted(c for k, c in enumerate(candidates) if k != own)
                else:
                    first, rest = candidates, []
                for k, (bound, _, q) in enumerate(first + rest):
                    b = best[0] if mat else best
                    if k == len(first) and others >= b:
                        break  # no other candidate's box is nearer than best
                    if k >= len(first) and bound >= b:
                        break  # this copy's box, and every later one's, is no nearer than best
                    pts[s.cell] = q
                    pts[s.index] = t.copies.index(pts[s.src], q, P)
                    self._block(s.body, pts, ds, mat)
                    v = ds[s.result]
                    if (v[0] if mat else v) < b:
                        best = v
                ds[s.out] = best


def evaluate(graph, points, root=None):
    """Distances of the graph's output at each point."""
    return Evaluator(graph, root).distances(points)
