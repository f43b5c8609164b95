"""The CPU reference evaluator: the oracle every GPU result is tested against.

It runs the lowered program (sdf_nodes.program) with each node type's Python reference
functions from the catalogue. `distance(p)` gives the signed distance; `material(p)` gives
(distance, colour), with colours carried through booleans as the shader carries them.
"""
from . import heightmap
from .catalog import CATALOG
from .program import CellLoop, DistStep, PointStep, PostStep, lower


class Evaluator:
    def __init__(self, graph, root=None):
        graph.check()
        self.program = lower(graph, root)
        self.types = {n: CATALOG[graph.nodes[n].type] for n in self.program.nodes}
        self.params = {n: self.types[n].resolve(graph.nodes[n].params) for n in self.program.nodes}
        for n in self.program.nodes:
            if self.types[n].texture_param:  # a heightfield: its grid, from the file or function
                heightmap.attach(self.params[n], graph, n)

    def distance(self, p):
        return self._run(p, False)

    def material(self, p):
        return self._run(p, True)

    def distances(self, points):
        return [self._run(tuple(float(x) for x in p), False) for p in points]

    def _run(self, p, with_color):
        pts = [None] * self.program.point_count
        ds = [None] * self.program.dist_count
        pts[0] = p
        self._block(self.program.steps, pts, ds, with_color)
        return ds[self.program.result]

    def _block(self, steps, pts, ds, mat):
        types, params = self.types, self.params
        for s in steps:
            t, P = types[s.node], params[s.node]
            if isinstance(s, PointStep):
                pts[s.out] = t.point(pts[s.src], P)
            elif isinstance(s, DistStep):
                if t.role == "primitive":
                    d = t.distance(pts[s.point], P)
                    ds[s.out] = (d, P.color) if mat else d
                elif mat:
                    ds[s.out] = t.material(ds[s.args[0]], ds[s.args[1]], P)
                else:
                    ds[s.out] = t.distance(ds[s.args[0]], ds[s.args[1]], P)
            elif isinstance(s, PostStep):
                v = ds[s.arg]
                ds[s.out] = (t.post(v[0], pts[s.point], P), v[1]) if mat else t.post(v, pts[s.point], P)
            elif isinstance(s, CellLoop):
                best = None
                for q in t.points(pts[s.src], P):
                    pts[s.cell] = q
                    self._block(s.body, pts, ds, mat)
                    v = ds[s.result]
                    if best is None or (v[0] if mat else v) < (best[0] if mat else best):
                        best = v
                ds[s.out] = best


def evaluate(graph, points, root=None):
    """Distances of the graph's output at each point."""
    return Evaluator(graph, root).distances(points)
