"""Lowering: a validated Graph becomes a flat program of steps over point and distance variables.

Both the CPU reference evaluator and the GLSL generator run this one program, so they cannot
disagree about structure, only about the maths of each node. Walking the graph uses an explicit
stack (generators driven by a loop), so a 10,000-node chain needs no deep recursion.

A subtree reached twice at the same point variable is lowered once (its distance variable is
reused); reached under different domains it is lowered for each, since its input differs.

Bounding volumes: an input of a boolean whose subtree costs at least BOUND_MIN_COST is
wrapped in a BoundBlock. Where the query point is farther than a margin from the subtree's
bounding box, the box's distance stands in for it (a lower bound of the true distance, so
sphere tracing stays safe), or, for an input the boolean negates (subtraction's cutter), the
input is left out, which can only lower the result. Only there is the subtree evaluated.
Whether a subtree is wrapped depends on the topology alone, so parameter edits never change
the shader's text. Off by default: it pays only where the GPU skips the branch it does not
take; a software rasteriser such as llvmpipe evaluates both sides of every branch, and there
bounding measured 45 % slower on the city (see glsl/render/renderer.py, which chooses per device).
"""
from dataclasses import dataclass, field

from .catalog import CATALOG


@dataclass
class ValueStep:
    """A field: value variable out = output `output` of value node `node`, evaluated at point
    variable `point` (the point of the shape node it feeds), its linked inputs in `fields`."""
    out: int
    node: str
    output: str
    point: int
    fields: dict = field(default_factory=dict)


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
    the copies' catalog.Previous points). Then `post` if the node has one."""
    out: int
    node: str
    src: int
    cell: int
    body: list = field(default_factory=list)
    result: int = -1


@dataclass
class BoundBlock:
    """out = body's distance, or a stand-in where the point is far from the node's box."""
    out: int
    node: str
    point: int
    ignore: bool           # far away: leave the input out (1e20) rather than use the box distance
    body: list = field(default_factory=list)
    result: int = -1


BOUND_MIN_COST = 6
FAR = 1e20
BOUND = object()  # marks a request to lower a subtree inside a BoundBlock


def bound_margin(lo, hi):
    """How far outside its box a point must be for the box to stand in: a tenth of the box's
    diagonal, so rays that skim a box never stop on it (its distance stays well above any hit
    epsilon there) and reach the shape's own distance before they get close."""
    return 0.1 * sum((b - a) ** 2 for a, b in zip(lo, hi)) ** 0.5 + 1e-3


def subtree_costs(graph, root):
    """{node id: (cost, bounded)} for the nodes below root: cost of evaluating the subtree,
    and whether its bounds are finite for every parameter value (no unbounded type in it)."""
    out = {}
    for node_id in graph.reachable(root):
        t = CATALOG[graph.nodes[node_id].type]
        kids = [out[c] for c in graph.children(node_id)]
        cost = t.cost + sum(k[0] for k in kids)
        out[node_id] = (cost, not t.unbounded and all(k[1] for k in kids))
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
    costs = subtree_costs(graph, root) if bounds else {}
    scopes = [{}]  # the cache, one scope per bound block: their values exist only inside
    counts = {"p": 1, "d": 0, "v": 0}  # point 0 is the query point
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
                                                        for p, (s, so, sk, dk) in links.items()}))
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
        elif t.role == "combine":
            args = []
            for name in t.inputs:
                child = node.inputs[name]
                cost, finite = costs.get(child, (0, False))
                if finite and cost >= BOUND_MIN_COST:
                    args.append((yield (BOUND, child, pvar, name in t.negated_inputs)))
                else:
                    args.append((yield (child, pvar)))
            fx = value_vars(node_id, pvar)
            d = new("d")
            blocks[-1].append(DistStep(d, node_id, pvar, tuple(args), fx))
        else:
            child = node.inputs["shape"]
            if t.copies is not None:
                q = new("p")
                loop = CellLoop(-1, node_id, pvar, q)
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
                    blocks[-1].append(PointStep(q, node_id, pvar, fx))
                d = yield (child, q)
            if t.post is not None:
                fx = value_vars(node_id, pvar)
                arg, d = d, new("d")
                blocks[-1].append(PostStep(d, node_id, pvar, arg, fx))
        scopes[-1][key] = d
        return d

    def bound(node_id, pvar, ignore):
        key = (BOUND, node_id, pvar, ignore)
        hit = cached(key)
        if hit is not None:
            return hit
        block = BoundBlock(-1, node_id, pvar, ignore)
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
