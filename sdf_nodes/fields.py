"""Fields: parameters driven by value nodes (sdf_nodes/nodes/fields.py).

Every float, int, vector and colour parameter of every node is an input socket: its value in
`params` is what it has unlinked, and `Node.links` can link it to an output of a value node
(graph.Link). Blender's implicit conversions apply on a link: a float fills a vector, a vector
gives its average, a colour its luminance (Rec. 709), a float gives an int by truncation.

analyse(graph) sorts the links out:
  - a value node whose inputs do not depend on the point (no Position below it) is evaluated
    here, on the CPU, and its value is folded into the parameter it feeds, as if typed in: the
    shader keeps that parameter's uniform, so moving a slider (or the frame, for Scene Time)
    never recompiles; its folded value is clamped to the parameter's range;
  - a link whose value does depend on the point is a field: lowering (sdf_nodes/program.py)
    evaluates it per point, in the CPU evaluator and as GLSL expressions.
A field may drive a value node's input, a colour, or a parameter whose node declares how much
its distance moves with it (Param.sensitivity). There the distance is divided by
1 + sum(sensitivity x the field's Lipschitz bound), the bound composed through the value nodes'
interval() declarations, so the result stays a lower bound of the distance and sphere tracing
stays safe: such a node's exactness is "bound", with that step factor (step_factor()).
"""
import math
from dataclasses import dataclass
from types import SimpleNamespace

from .catalog import CATALOG, LINKABLE, UNBOUNDED
from .errors import Problem, node_name

LUMINANCE = (0.2126, 0.7152, 0.0722)  # Blender's default (Rec. 709) colour to float
INF = math.inf


@dataclass(frozen=True)
class Link:
    """The output of a value node that a parameter is linked to."""
    node: str
    output: str = ""  # "" names the node's first output

    def to_json(self):
        return [self.node, self.output] if self.output else self.node


def link_from_json(v):
    """A Link from its JSON form ("node" or ["node", "output"]), or None when malformed."""
    if isinstance(v, str):
        return Link(v)
    if isinstance(v, list) and len(v) == 2 and all(isinstance(x, str) for x in v):
        return Link(v[0], v[1])
    return None


def convert(v, src, dst):
    """Blender's implicit conversion of a value of kind src to kind dst (float, vec3, color)."""
    if src == dst or (src != "float" and dst != "float"):
        return v
    if dst == "float":
        if src == "color":
            return sum(w * x for w, x in zip(LUMINANCE, v))
        return (v[0] + v[1] + v[2]) / 3.0
    return (v, v, v)


def glsl_convert(expr, src, dst):
    if src == dst or (src != "float" and dst != "float"):
        return expr
    if dst == "float":
        if src == "color":
            return f"dot({expr}, vec3({', '.join(repr(w) for w in LUMINANCE)}))"
        return f"dot({expr}, vec3(1.0 / 3.0))"
    return f"vec3({expr})"


def convert_interval(I, src, dst):
    lo, hi, L = I
    if src == dst or (src != "float" and dst != "float"):
        return I
    if dst == "float":
        w = LUMINANCE if src == "color" else (1.0 / 3.0,) * 3
        return (sum(x * (a if x >= 0 else b) for x, a, b in zip(w, lo, hi)),
                sum(x * (b if x >= 0 else a) for x, a, b in zip(w, lo, hi)),
                0.0 if L == 0.0 else L * math.sqrt(sum(x * x for x in w)))
    return ((lo,) * 3, (hi,) * 3, 0.0 if L == 0.0 else L * math.sqrt(3.0))


def param_value_kind(p):
    return LINKABLE.get(p.kind)


def _fit(p, v):
    """A folded value made a valid value of parameter p: int kinds truncate, the range clamps."""
    def one(x):
        if not math.isfinite(x):
            x = 0.0 if math.isnan(x) else math.copysign(1e15, x)
        if p.kind in ("int", "int3"):
            x = float(int(x))
        if p.min is not None:
            x = max(x, p.min)
        if p.max is not None:
            x = min(x, p.max)
        x = max(min(x, 1e15), -1e15)
        return int(x) if p.kind in ("int", "int3") else x
    if isinstance(v, tuple):
        return [one(float(x)) for x in v]
    return one(float(v))


def reads_time(graph):
    """Whether the graph's picture depends on the frame (a Scene Time node in it)."""
    return any(n.type == "scene_time" for n in graph.nodes.values())


def time_key(graph):
    """What, besides its JSON, decides the graph's picture: (frame, fps) where Scene Time reads
    them (a scene file does not hold them), else None, so a still graph keys the same on every
    frame (the viewport's jobs, render meshes)."""
    return (graph.frame, graph.fps) if reads_time(graph) else None


def context(graph):
    frame = float(getattr(graph, "frame", 1.0))
    fps = float(getattr(graph, "fps", 24.0)) or 24.0
    return SimpleNamespace(frame=frame, fps=fps, seconds=frame / fps, p=None, world=None,
                           cell=(0.0, 0.0, 0.0))


def implicit_positions(t, node):
    """The params of node (of type t) that are the Position because nothing is linked to them
    (catalog.Param.implicit); a param linked to a value that does not vary is that value."""
    links = getattr(node, "links", {})
    return tuple(p.name for p in t.params if p.implicit == "position" and p.name not in links)


def following(t, varying):
    """The derived values of node type t that follow its fields: those with a GLSL expression
    (catalog.Derived.glsl) that read a parameter in `varying`. The shader computes them per
    point from the fields' values and the CPU evaluator recomputes them likewise; the others
    stay the uniforms computed from the node's own numbers."""
    return [d for d in t.derived if d.glsl and any(n in varying for n in d.uses)]


def sensitivity(p, P):
    s = p.sensitivity
    return s(P) if callable(s) else s


class Analysis:
    def __init__(self, graph):
        self.graph = graph
        self.ctx = context(graph)
        self.params = {}      # node id -> params with constant links folded in
        self.varying = {}     # node id -> {param: (source node, output, source kind, param kind)}
        self.varies = {}      # value node id -> its outputs depend on the point
        self.constants = {}   # (value node id, output) -> value, where it does not vary
        self.problems = []
        self._intervals = {}
        self._regions = {}
        self._run()

    # --- the walk -------------------------------------------------------------------------------

    def _run(self):
        nodes = self.graph.nodes
        for node_id in _link_order(self.graph):
            node = nodes[node_id]
            t = CATALOG.get(node.type) if isinstance(node.type, str) else None
            params = dict(node.params)
            varying = {}
            ok = True
            for name, link in getattr(node, "links", {}).items():
                m = None
                p = _param(t, name)
                if t is None:
                    continue
                if p is None:
                    m = f"{t.label} has no parameter {name!r} to link"
                elif not isinstance(link, Link):
                    m = f"parameter {name}: a link names a node, or a node and an output"
                elif not p.linkable:
                    m = f"parameter {name} ({p.kind}) is set on the node, not linked"
                elif link.node not in nodes:
                    m = f"parameter {name} links to node {node_name(link.node)}, which does not exist"
                else:
                    src = CATALOG.get(nodes[link.node].type) if isinstance(nodes[link.node].type, str) else None
                    if src is None:
                        ok = False
                        continue  # its own problem names it
                    if src.role != "value":
                        m = (f"parameter {name} links to {src.label} {node_name(link.node)}, which gives a shape: "
                             "link a value (a Math, Value or Position node)")
                    else:
                        out = link.output or src.outputs[0][0]
                        kinds = dict(src.outputs)
                        if out not in kinds:
                            m = f"parameter {name} links to output {out!r}, which {src.label} does not have"
                        elif link.node not in self.varies:
                            ok = False  # on a cycle: named by the graph's cycle check
                            continue
                        elif self.varies[link.node]:
                            varying[name] = (link.node, out, kinds[out], param_value_kind(p))
                            if t.role != "value" and p.kind != "color" and p.sensitivity is None:
                                why = p.no_field or f"{t.label} cannot keep its distance safe then"
                                m = (f"parameter {name} cannot vary over space ({why}): link a value that does "
                                     "not depend on Position")
                        elif (link.node, out) in self.constants:
                            params[name] = _fit(p, convert(self.constants[(link.node, out)], kinds[out],
                                                           param_value_kind(p)))
                        else:
                            ok = False
                            continue
                if m:
                    ok = False
                    self.problems.append(Problem(node_id, m))
            self.params[node_id] = params
            self.varying[node_id] = varying
            if t is not None and t.role == "value":
                self.varies[node_id] = t.varying or bool(varying)
                if not self.varies[node_id] and ok:
                    try:
                        values = t.value(t.resolve(params), self.ctx)
                    except Exception as e:  # a value node's function is ours: say so, do not crash
                        self.problems.append(Problem(node_id, f"could not evaluate ({type(e).__name__}: {e})"))
                        continue
                    for out, _ in t.outputs:
                        self.constants[(node_id, out)] = values[out]

    # --- bounds ---------------------------------------------------------------------------------

    def interval(self, node_id, output):
        """(lo, hi, L) of a value node's output over all points: its range and Lipschitz bound."""
        key = (node_id, output)
        if key in self._intervals:
            return self._intervals[key]
        # children first, without recursion: a long chain of math nodes is fine
        stack = [node_id]
        while stack:
            n = stack[-1]
            need = [s for s, o, _, _ in self.varying.get(n, {}).values() if (s, o) not in self._intervals
                    and s not in stack]
            if need:
                stack.extend(need)
                continue
            stack.pop()
            self._interval_of(n)
        return self._intervals[key]

    def _interval_of(self, n):
        t = CATALOG[self.graph.nodes[n].type]
        if not self.varies.get(n):
            for out, _ in t.outputs:
                v = self.constants.get((n, out), 0.0)
                self._intervals[(n, out)] = (v, v, 0.0)
            return
        P = t.resolve(self.params[n])
        I = self.param_intervals(n, P)
        got = t.interval(P, I) if t.interval else {}
        # A node that does not read the point itself, of inputs constant where they are
        # evaluated (a Cell's, in each copy), is constant there too, whatever its operation
        # (a fract, a floor, a step): its Lipschitz bound is 0, its range what it declares.
        constant = not t.varying and all(i[2] == 0.0 for i in I.values())
        for out, kind in t.outputs:
            whole = ((-INF,) * 3, (INF,) * 3, INF) if kind != "float" else (-INF, INF, INF)
            lo, hi, L = got.get(out, whole)
            self._intervals[(n, out)] = (lo, hi, 0.0 if constant else L)

    def param_intervals(self, n, P):
        """I[param] = (lo, hi, L) of every linkable param of node n (constants: L = 0)."""
        t = CATALOG[self.graph.nodes[n].type]
        I = {}
        for p in t.params:
            if not p.linkable:
                continue
            if p.name in self.varying.get(n, {}):
                s, o, sk, dk = self.varying[n][p.name]
                I[p.name] = convert_interval(self.interval(s, o), sk, dk)
            elif p.name in implicit_positions(t, self.graph.nodes[n]):
                I[p.name] = ((-INF,) * 3, (INF,) * 3, 1.0)  # as a Position node's
            else:
                v = getattr(P, p.name)
                I[p.name] = (tuple(v), tuple(v), 0.0) if isinstance(v, tuple) else (v, v, 0.0)
        return I

    def region(self, node_id):
        """{"reach", "radius", ...} of a node whose fields' bound holds only near its shape
        (catalog.NodeType.field_region), from its child's bounds and its fields' ranges; None
        where it has none (region_problem says why)."""
        got = self._region(node_id)
        return got if isinstance(got, dict) else None

    def region_problem(self, node_id):
        got = self._region(node_id)
        return got if isinstance(got, str) else None

    def _region(self, node_id):
        if node_id in self._regions:
            return self._regions[node_id]
        node = self.graph.nodes[node_id]
        t = CATALOG[node.type]
        out = None
        if t.field_region is not None and node.inputs.get("shape") in self.graph.nodes:
            child = node.inputs["shape"]
            P = t.resolve(self.params[node_id])
            out = t.field_region(P, self.param_intervals(node_id, P),
                                 {"shape": self.graph.node_bounds(child, self)[child]})
        self._regions[node_id] = out
        return out

    def _with_region(self, node_id, P):
        """P with its region's numbers, which the sensitivities of such a node read (infinite
        where it has none: no bound)."""
        region = self.region(node_id) or {"reach": INF}
        for k, v in region.items():
            setattr(P, k, v)
        return P

    def lipschitz(self, node_id):
        """The Lipschitz bound of a shape node's distance over its own: 1 + sum of sensitivity x L
        (within its region's reach, for a node that has one: its sensitivities read P.reach)."""
        t = CATALOG[self.graph.nodes[node_id].type]
        P = t.resolve(self.params[node_id])
        if t.field_region is not None:
            P = self._with_region(node_id, P)
        total = 1.0
        for name, (s, o, sk, dk) in self.varying.get(node_id, {}).items():
            sens = sensitivity(t.param(name), P)
            if not sens:
                continue
            L = convert_interval(self.interval(s, o), sk, dk)[2]
            if L == 0.0:
                continue  # constant where it is evaluated (a Cell's value, in each copy)
            total += INF if L == INF or sens == INF else sens * L
        return total

    def scales_moved_point(self, node_id):
        """Whether a domain node with no post step of its own needs one: a field that varies
        over space moves its point (Translate's offset, q = p - t(p), (1 + L)-Lipschitz), so the
        child's distance there is divided by the step factor, as a modifier's (lowering adds
        the step, sdf_nodes/program.py). Decided by the links alone, so the shader's text
        does not change with the numbers."""
        t = CATALOG[self.graph.nodes[node_id].type]
        if t.role != "domain" or t.post is not None or t.copies is not None:
            return False
        return any(t.param(n).kind != "color" and t.param(n).sensitivity is not None
                   for n in self.varying.get(node_id, {}))

    def step_factor(self, node_id):
        """What a shape node whose parameters vary over space multiplies its distance by, so
        it stays a bound: 1 / lipschitz(); None for a node with no field, 0 where unbounded."""
        if not self.varying.get(node_id) or CATALOG[self.graph.nodes[node_id].type].role == "value":
            return None
        L = self.lipschitz(node_id)
        if L == 1.0:
            return None  # only colours vary: the distance is untouched
        return 0.0 if not math.isfinite(L) else 1.0 / L

    def step_factors(self):
        """{shape node id: its step factor} for the nodes a field slows down (0 < factor < 1):
        what the node editor and `probe` tell the user, since there the distance is a bound
        that sphere tracing approaches in shorter steps, not the exact distance."""
        out = {}
        for node_id in self.varying:
            f = self.step_factor(node_id)
            if f is not None and 0.0 < f < 1.0:
                out[node_id] = f
        return out

    def unbounded_problems(self):
        """A field whose Lipschitz bound is unbounded cannot be made safe: name the node."""
        out = []
        for node_id, varying in self.varying.items():
            t = CATALOG.get(self.graph.nodes[node_id].type)
            if not varying or t is None or t.role == "value" or any(p.node == node_id for p in self.problems):
                continue
            if t.field_region is not None and any(t.param(n).kind != "color" for n in varying):
                why = self.region_problem(node_id)
                if why:  # its bound holds only near its shape: a field needs that region
                    out.append(Problem(node_id, f"a field on {t.label} needs {why}: drive it by a value that "
                                                "does not depend on Position or a Cell"))
                    continue
            if self.step_factor(node_id) == 0.0:
                P = t.resolve(self.params[node_id])
                if t.field_region is not None:
                    P = self._with_region(node_id, P)
                per_cell = [n for n in varying if sensitivity(t.param(n), P) == INF
                            and convert_interval(self.interval(*varying[n][:2]), *varying[n][2:])[2] > 0.0]
                if per_cell:
                    out.append(Problem(node_id, f"{', '.join(per_cell)} of {t.label} can vary per copy of a "
                                                "repetition (a Cell's value), not over space: drive it by a "
                                                "value that does not depend on Position, Noise or Voronoi"))
                    continue
                names = ", ".join(n for n in varying if sensitivity(t.param(n), P))
                out.append(Problem(node_id, f"the field on {names} has no Lipschitz bound (a step, a floor or "
                                            "a product of two varying values): sphere tracing cannot be made "
                                            "safe; smooth it or drive it by a value that does not vary"))
        return out

    def _reads_cell(self, node_id):
        """Whether a value node's output depends on a Cell (through its links)."""
        seen, stack = set(), [node_id]
        while stack:
            n = stack.pop()
            if n in seen:
                continue
            seen.add(n)
            if self.graph.nodes[n].type == "cell":
                return True
            stack.extend(src for src, _, _, _ in self.varying.get(n, {}).values())
        return False

    def cell_problems(self):
        """A repetition whose shape a Cell sizes but has no finite box: its search then takes
        only the own cell and the neighbour, and a larger copy farther off can be nearer (the
        distance overestimates). Named on the repetition: size a Sphere or Box per cell."""
        g, out = self.graph, []
        boxes = None
        for rep in g.reachable(None):
            t = CATALOG.get(g.nodes[rep].type)
            if t is None or t.copies is None:
                continue
            shape = g.nodes[rep].inputs.get("shape")
            if shape not in g.nodes:
                continue
            sized = [n for n in g.reachable(shape) if CATALOG[g.nodes[n].type].role != "value" and any(
                t2.kind != "color" and self._reads_cell(src)
                for name, (src, _, _, _) in self.varying.get(n, {}).items()
                for t2 in (CATALOG[g.nodes[n].type].param(name),))]
            if not sized:
                continue
            boxes = boxes if boxes is not None else g.node_bounds(None, self)
            lo, hi = boxes.get(shape, ((-INF,) * 3, (INF,) * 3))
            if not all(abs(x) < UNBOUNDED for x in (*lo, *hi)):
                names = ", ".join(node_name(n) for n in sized)
                out.append(Problem(rep, f"a Cell sizes {names} per copy, but the repeated shape has no bounding "
                                        "box: the search of the copies cannot find a larger copy farther off; "
                                        "size a Sphere or Box per cell, or drive only colours"))
        return out

    def bounds_of(self, node_id, P, children):
        """A node's bounds where fields drive it: its type's field_bounds, else unbounded. A
        field that drives only colours leaves the shape, and so its box, as it is (a repetition
        of copies coloured per cell still searches them by their boxes)."""
        t = CATALOG[self.graph.nodes[node_id].type]
        if all(t.param(n).kind == "color" for n in self.varying.get(node_id, {})):
            return t.bounds(P, children)
        fb = getattr(t, "field_bounds", None)
        if fb is None:
            return ((-UNBOUNDED,) * 3, (UNBOUNDED,) * 3)
        return fb(P, self.param_intervals(node_id, P), children)


def _param(t, name):
    if t is None:
        return None
    for p in t.params:
        if p.name == name:
            return p
    return None


def _link_order(graph):
    """Every node, the value nodes it links to first (on a cycle of links, in some order: the
    graph's cycle check names it)."""
    nodes = graph.nodes

    def deps(n):
        return [l.node for l in getattr(nodes[n], "links", {}).values()
                if isinstance(l, Link) and l.node in nodes]

    order, state = [], {}
    for root in nodes:
        if root in state:
            continue
        state[root] = 1
        stack = [(root, iter(deps(root)))]
        while stack:
            n, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                state[n] = 3 if state[n] == 3 else 2
                order.append(n)
            elif nxt not in state:
                state[nxt] = 1
                stack.append((nxt, iter(deps(nxt))))
            elif state[nxt] == 1:  # a cycle: everything on the stack is on or above it
                for m, _ in stack:
                    state[m] = 3
    return order


def step_note(factor):
    """The words for a step factor, on the node and on the command line."""
    return f"distance scaled by {factor:.3g} (its fields' Lipschitz bound): a bound, not exact"


def analyse(graph):
    return Analysis(graph)
