"""Lowering: a validated Graph becomes a flat program of steps over point and distance variables.

Both the CPU reference evaluator and the GLSL generator run this one program, so they cannot
disagree about structure, only about the maths of each node. Walking the graph uses an explicit
stack (generators driven by a loop), so a 10,000-node chain needs no deep recursion.

A subtree reached twice at the same point variable is lowered once (its distance variable is
reused); reached under different domains it is lowered for each, since its input differs.

Bounding volumes: an input of a boolean whose subtree costs at least BOUND_MIN_COST is
wrapped in a BoundBlock. Where the query point is farther than a margin from the subtree's
bounding box, the box's distance stands in for it (a lower bound of the true distance, so
sphere tracing stays safe); only nearer is the subtree evaluated. The margin is the box's own
(bound_margin) plus the slack of everything above the subtree (bound_slacks): a smooth union
with radius k changes its result wherever an input is within k of the other, so a stand-in
nearer than k could pull a phantom surface out of the blend; each operation's share is
slack_below. Whether a subtree is wrapped depends on the topology alone (an operation whose
slack is not known is a barrier: nothing below it is wrapped), so parameter edits never change
the shader's text, only the margins in the uniform block.

Unions that skip (bounds="unions"): a tree of unions becomes one running best distance; its
cheap items are folded in first, then each expensive one (a union among them with its own items:
the tree is the hierarchy) only where the distance to its box is less than the best so far. A
skipped shape is no nearer than its box, so the result is the union's own (exact, unlike the
stand-ins, which lower distances more than a margin away: AO and soft shadows read them).
Which the renderer uses is measured per device (glsl/render/renderer.py, bench/bounds.py).
"""
from dataclasses import dataclass, field

from .catalog import CATALOG


@dataclass
class ValueStep:
    """A field: value variable out = output `output` of value node `node`, evaluated at point
    variable `point` (the point of the shape node it feeds), its linked inputs in `fields`;
    `cell`: the point variable holding the index of the copy of the nearest repetition above
    that point (CellLoop.index, what a Cell node reads), -1 outside every repetition."""
    out: int
    node: str
    output: str
    point: int
    fields: dict = field(default_factory=dict)
    cell: int = -1


# Every step of a node whose parameters fields drive carries `fields`: {param: (value
# variable, its kind, the param's kind)}, so both evaluators substitute the per-point value.

@dataclass
class PointStep:
    out: int      # point variable defined here
    node: str
    src: int      # point variable it is computed from
    fields: dict = field(default_factory=dict)


@dataclass
class DistStep:
    out: int      # distance variable defined here
    node: str
    point: int
    args: tuple   # distance variables of the inputs (combine) or () (primitive)
    fields: dict = field(default_factory=dict)


@dataclass
class PostStep:
    """out = the node's post(arg), multiplied by its step factor where fields drive it; a
    domain node with no post whose point a field moves (Translate's offset) has one too, which
    only scales (fields.Analysis.scales_moved_point)."""
    out: int
    node: str
    point: int    # the point the domain node itself was evaluated at
    arg: int      # the child's distance
    fields: dict = field(default_factory=dict)


@dataclass
class CellLoop:
    """A repetition (its node type's `copies`): out = the smallest of the bound of the copies
    past its candidates and body(point `cell` = the candidate copy's point), over the candidates
    taken nearest bounding box first while that box is nearer than the smallest so far (every
    candidate in the evaluators' "all" mode; in their "previous" mode, the smallest of body at
    the copies' catalog.Previous points). Then `post` if the node has one. `index`: the point
    variable that holds, in body, the integer index of the copy being evaluated (Copies.index):
    each copy the search visits sees its own, so a Cell node's value is that copy's."""
    out: int
    node: str
    src: int
    cell: int
    body: list = field(default_factory=list)
    result: int = -1
    index: int = -1


@dataclass
class BoundBlock:
    """out = body's distance, or the distance to the node's box where that is more than the
    node's margin (bound_margin + its slack). The same for an input the boolean negates (a
    cutter): it changes the result only inside, where it is never deeper than the truth (leaving
    the cutter out there would be deeper, and a cutter of a cutter would then overestimate)."""
    out: int
    node: str
    point: int
    body: list = field(default_factory=list)
    result: int = -1


@dataclass
class UnionBegin:
    """out = FAR: the smallest distance so far of a tree of unions (`node` its top), which the
    Folds below lower and whose final value is the tree's distance."""
    out: int
    node: str


@dataclass
class Fold:
    """best = union(best, arg); `first`: arg's shapes come before every shape folded so far in
    the tree's order (it wins a tie, as in the original tree's mOpUnion)."""
    best: int
    node: str
    arg: int
    first: bool


@dataclass
class Gate:
    """body runs only where the distance to `node`'s box (at `point`) is less than best: the
    shapes in it are no nearer than their box, so the union's result is the same without them."""
    node: str
    point: int
    best: int
    body: list = field(default_factory=list)


BOUND_MIN_COST = 6
GATE_MAX_DEPTH = 8   # gates nested deeper than this inside one union tree are flattened
# bounds= values: False, "boxes" (stand-ins at every boolean's expensive inputs, the BoundBlocks),
# "unions" (trees of unions skip what their boxes show is farther than the best so far: exact),
# True (both: unions skip, the other booleans' inputs get stand-ins).
BOUNDS = (False, "boxes", "unions", True)


def bound_modes(bounds):
    """(stand-ins, union skipping) for a bounds= value."""
    if bounds not in BOUNDS:
        raise ValueError(f"bounds must be one of {BOUNDS}, not {bounds!r}")
    return bounds in (True, "boxes"), bounds in (True, "unions")
FAR = 1e20
BOUND = object()  # marks a request to lower a subtree inside a BoundBlock


def bound_margin(lo, hi):
    """How far outside its box a point must be for the box to stand in: a tenth of the box's
    diagonal, so rays that skim a box never stop on it (its distance stays well above any hit
    epsilon there) and reach the shape's own distance before they get close."""
    return 0.1 * sum((b - a) ** 2 for a, b in zip(lo, hi)) ** 0.5 + 1e-3


SQRT2 = 2.0 ** 0.5


def _plus(param):
    return lambda P, name, c: c + max(getattr(P, param), 0.0)


def _same(P, name, c):
    return c


# How far below an operation a stand-in must keep (c_in) so that its output keeps c: a stand-in
# w' for a true w with w' = w, or c_in < w' <= w, or w <= w' < -c_in ("Q(c_in)": on the same
# side, never deeper, and not within c_in of the surface) gives outputs with Q(c)
# (tests/test_bounds.py checks every combiner numerically). Smooth booleans change min/max only
# where the two inputs are within their radius, and then by less than it; the edge profiles only
# where both are within their radius; modifiers shift (round, onion) or scale (scale, transform,
# extrude's taper) the distance.
SLACK = {
    "union": _same, "intersection": _same, "subtraction": _same,
    "smooth_union": _plus("k"), "smooth_subtraction": _plus("k"), "smooth_intersection": _plus("k"),
    **{f"{fam}_{op}": _plus("radius") for fam in ("chamfer", "round", "stairs", "columns")
       for op in ("union", "subtraction", "intersection")},
    "pipe": _plus("radius"),
    "groove": lambda P, name, c: c + max(P.depth if name == "a" else P.half_width, 0.0),
    "tongue": lambda P, name, c: c + max(P.height if name == "a" else P.half_width, 0.0),
    "engrave": lambda P, name, c: (SQRT2 * c if name == "a" else c) + max(P.depth, 0.0),
    "scale": lambda P, name, c: c / P.factor,
    "transform": lambda P, name, c: c / P.min_scale,
    "round": _plus("radius"),
    "onion": _plus("thickness"),
    "extrude": lambda P, name, c: (c + max(P.rounding, 0.0)) / min(1.0, 1.0 - P.taper),
    "elongate": _same, "unsigned": _same, "revolve": _same,
}


def slack_known(t):
    """Whether slack_below knows node type t: a primitive has nothing below it; a domain node
    that only moves the point keeps the distance as it is (repetitions take the smallest of
    their copies, which keeps Q too)."""
    return t.role == "primitive" or t.name in SLACK or (t.role == "domain" and t.post is None)


def slack_below(t, P, name, c):
    """The c_in an input `name` of node type t (parameters P) needs for the output to keep c;
    infinity where t is not known (nothing below it is bounded)."""
    if t.name in SLACK:
        return SLACK[t.name](P, name, c)
    return c if slack_known(t) else float("inf")


def bound_slacks(graph, root=None, analysis=None):
    """{node id: slack}: the largest, over every path from root down to the node, of what the
    operations on the path add to a stand-in's margin (bound_margin + slack is the margin in
    the node's own distance units). Infinite below an operation slack_below does not know, or
    one whose parameters a field varies over space. The parameters are those the shader gets:
    constant links folded in (analysis: graph.fields())."""
    analysis = analysis or graph.fields()
    order = graph.reachable(root)  # children first
    out = {n: 0.0 for n in order[-1:]}
    for node_id in reversed(order):  # parents before children
        c = out.get(node_id, 0.0)
        node = graph.nodes[node_id]
        t = CATALOG[node.type]
        varies = bool(analysis.varying.get(node_id))
        P = t.resolve(analysis.params.get(node_id, node.params)) if t.name in SLACK and not varies else None
        for name in t.inputs:
            child = node.inputs.get(name)
            if child in graph.nodes:
                slack = float("inf") if varies else slack_below(t, P, name, c)
                out[child] = max(out.get(child, 0.0), slack)
    return out


def subtree_costs(graph, root, analysis=None):
    """{node id: (cost, bounded)} for the nodes below root: cost of evaluating the subtree,
    and whether its bounds are finite for every parameter value (no unbounded type in it, and
    no size that a field drives beyond what its node can bound: analysis, graph.fields())."""
    boxes = graph.node_bounds(root, analysis) if analysis is not None else {}
    out = {}
    for node_id in graph.reachable(root):
        t = CATALOG[graph.nodes[node_id].type]
        kids = [out[c] for c in graph.children(node_id) if c in out]
        cost = t.cost + sum(k[0] for k in kids)
        finite = not t.unbounded and all(k[1] for k in kids)
        if node_id in boxes:
            lo, hi = boxes[node_id]
            finite = finite and all(abs(x) < float("inf") for x in (*lo, *hi))
        out[node_id] = (cost, finite)
    return out


@dataclass
class Program:
    steps: list
    result: int
    nodes: list            # node ids in the order first reached: their index names their uniforms
    point_count: int
    dist_count: int
    value_count: int = 0
    analysis: object = None   # sdf_nodes.fields.Analysis: folded params, fields, their bounds

    def index(self, node_id):
        return self._index[node_id]

    def __post_init__(self):
        self._index = {n: i for i, n in enumerate(self.nodes)}


def lower(graph, root=None, bounds=False, analysis=None):
    root = graph.output if root is None else root
    nodes = graph.nodes
    analysis = analysis or graph.fields()
    order, seen = [], set()
    boxes, unions = bound_modes(bounds)
    costs = subtree_costs(graph, root, analysis) if bounds else {}
    # Barriers are topology: an unknown operation above a subtree keeps it unbounded.
    known = _slack_known_below(graph, root) if bounds else {}
    scopes = [{}]  # the cache, one scope per bound block: their values exist only inside
    counts = {"p": 1, "d": 0, "v": 0}  # point 0 is the query point
    cell_of = {}  # point variable -> the index variable of the nearest repetition above it
    blocks = [[]]

    def new(kind):
        counts[kind] += 1
        return counts[kind] - 1

    def cached(key):
        for scope in reversed(scopes):
            if key in scope:
                return scope[key]
        return None

    def reach(node_id):
        if node_id not in seen:
            seen.add(node_id)
            order.append(node_id)

    def value_vars(node_id, pvar):
        """The fields of node_id's params at point pvar: ValueSteps for what is not yet in
        scope, value nodes before the nodes they feed (an explicit stack, no recursion)."""
        want = analysis.varying.get(node_id, {})
        stack = [(s, o) for s, o, _, _ in want.values()]
        while stack:
            n, o = stack[-1]
            if cached(("v", n, o, pvar)) is not None:
                stack.pop()
                continue
            links = analysis.varying.get(n, {})
            missing = [(s, so) for s, so, _, _ in links.values() if cached(("v", s, so, pvar)) is None]
            if missing:
                stack.extend(missing)
                continue
            stack.pop()
            reach(n)
            v = new("v")
            blocks[-1].append(ValueStep(v, n, o, pvar, {p: (cached(("v", s, so, pvar)), sk, dk)
                                                        for p, (s, so, sk, dk) in links.items()},
                                        cell_of.get(pvar, -1)))
            scopes[-1][("v", n, o, pvar)] = v
        return {p: (cached(("v", s, o, pvar)), sk, dk) for p, (s, o, sk, dk) in want.items()}

    def visit(node_id, pvar):
        key = (node_id, pvar)
        hit = cached(key)
        if hit is not None:
            return hit
        reach(node_id)
        node = nodes[node_id]
        t = CATALOG[node.type]
        if t.role == "primitive":
            fx = value_vars(node_id, pvar)
            d = new("d")
            blocks[-1].append(DistStep(d, node_id, pvar, (), fx))
        elif t.role == "combine" and unions and t.name == "union":
            d = new("d")
            blocks[-1].append(UnionBegin(d, node_id))
            yield from union_tree(node_id, pvar, d)
        elif t.role == "combine":
            args = []
            for name in t.inputs:
                child = node.inputs[name]
                cost, finite = costs.get(child, (0, False))
                if boxes and finite and cost >= BOUND_MIN_COST and known.get(child, False):
                    args.append((yield (BOUND, child, pvar)))
                else:
                    args.append((yield (child, pvar)))
            fx = value_vars(node_id, pvar)
            d = new("d")
            blocks[-1].append(DistStep(d, node_id, pvar, tuple(args), fx))
        else:
            child = node.inputs["shape"]
            if t.copies is not None:
                q = new("p")
                loop = CellLoop(-1, node_id, pvar, q, index=new("p"))
                cell_of[q] = loop.index
                blocks.append(loop.body)
                loop.result = yield (child, q)
                blocks.pop()
                loop.out = d = new("d")
                blocks[-1].append(loop)
            else:
                q = pvar
                if t.point is not None:
                    fx = value_vars(node_id, pvar)
                    q = new("p")
                    cell_of[q] = cell_of.get(pvar, -1)
                    blocks[-1].append(PointStep(q, node_id, pvar, fx))
                d = yield (child, q)
            if t.post is not None or analysis.scales_moved_point(node_id):
                fx = value_vars(node_id, pvar)
                arg, d = d, new("d")
                blocks[-1].append(PostStep(d, node_id, pvar, arg, fx))
        scopes[-1][key] = d
        return d

    def gated(node_id):
        cost, finite = costs.get(node_id, (0, False))
        return finite and cost >= BOUND_MIN_COST and not CATALOG[nodes[node_id].type].glsl_trace

    def union_tree(top, pvar, best):
        """The leaves of the tree of unions under top (a union reached twice, or deeper than
        GATE_MAX_DEPTH gates, is taken whole or flattened), in the tree's order, each folded
        into best: cheap items first, then the expensive ones each behind a Gate of its box,
        a union among them a Gate around its own items (the hierarchy is the tree's)."""
        # items: (node, leaf range, children or None); built without recursion
        def expand(u, depth, first_leaf):
            items, stack, n = [], [nodes[u].inputs[k] for k in reversed(CATALOG["union"].inputs)], first_leaf
            while stack:
                c = stack.pop()
                if nodes[c].type == "union" and cached((c, pvar)) is None and depth < GATE_MAX_DEPTH and gated(c):
                    sub, n2 = expand(c, depth + 1, n)
                    items.append((c, (n, n2 - 1), sub))
                    n = n2
                elif nodes[c].type == "union" and cached((c, pvar)) is None:
                    stack.extend(nodes[c].inputs[k] for k in reversed(CATALOG["union"].inputs))
                else:
                    items.append((c, (n, n), None))
                    n += 1
            return items, n
        tree, _ = expand(top, 0, 0)
        folded = []
        # an explicit stack of [remaining items, the gate opened for them or None]
        frames = [[sorted(tree, key=lambda it: gated(it[0])), None]]
        while frames:
            todo, gate = frames[-1]
            if not todo:
                frames.pop()
                if gate is not None:
                    scopes.pop()
                    blocks.pop()
                continue
            item = todo.pop(0)
            node_c, (lo, hi), sub = item
            if node_c not in seen:
                seen.add(node_c)
                order.append(node_c)
            if sub is not None or gated(node_c):
                g = Gate(node_c, pvar, best)
                blocks[-1].append(g)
                blocks.append(g.body)
                scopes.append({})
                if sub is not None:
                    frames.append([sorted(sub, key=lambda it: gated(it[0])), g])
                    continue
            else:
                g = None
            arg = yield (node_c, pvar)
            blocks[-1].append(Fold(best, node_c, arg, bool(folded) and hi < min(folded)))
            folded.append(lo)
            if g is not None:
                scopes.pop()
                blocks.pop()

    def bound(node_id, pvar):
        key = (BOUND, node_id, pvar)
        hit = cached(key)
        if hit is not None:
            return hit
        block = BoundBlock(-1, node_id, pvar)
        blocks.append(block.body)
        scopes.append({})
        block.result = yield (node_id, pvar)
        scopes.pop()
        blocks.pop()
        block.out = new("d")
        blocks[-1].append(block)
        scopes[-1][key] = block.out
        return block.out

    stack, value = [visit(root, 0)], None
    while stack:
        try:
            request = stack[-1].send(value)
        except StopIteration as done:
            stack.pop()
            value = done.value
            continue
        value = None
        stack.append(bound(*request[1:]) if request[0] is BOUND else visit(*request))
    return Program(blocks[0], value, order, counts["p"], counts["d"], counts["v"], analysis)


def _slack_known_below(graph, root):
    """{node id: whether every operation on every path from root down to it is one
    slack_below knows} (so its slack is finite for any parameters)."""
    order = graph.reachable(root)
    out = {n: True for n in order[-1:]}
    for node_id in reversed(order):
        ok = out.get(node_id, True) and slack_known(CATALOG[graph.nodes[node_id].type])
        for child in graph.children(node_id):
            out[child] = out.get(child, True) and ok
    return out
