"""Lowering: a validated Graph becomes a flat program of steps over point and distance variables.

Both the CPU reference evaluator and the GLSL generator run this one program, so they cannot
disagree about structure, only about the maths of each node. Walking the graph uses an explicit
stack (generators driven by a loop), so a 10,000-node chain needs no deep recursion.

A subtree reached twice at the same point variable is lowered once (its distance variable is
reused); reached under different domains it is lowered for each, since its input differs.
"""
from dataclasses import dataclass, field

from .catalog import CATALOG


@dataclass
class PointStep:
    out: int      # point variable defined here
    node: str
    src: int      # point variable it is computed from


@dataclass
class DistStep:
    out: int      # distance variable defined here
    node: str
    point: int
    args: tuple   # distance variables of the inputs (combine) or () (primitive)


@dataclass
class PostStep:
    out: int
    node: str
    point: int    # the point the domain node itself was evaluated at
    arg: int      # the child's distance


@dataclass
class CellLoop:
    """out = min over cells i of body(point `cell` = cell_i(src)), then `post` if the node has one."""
    out: int
    node: str
    src: int
    cell: int
    body: list = field(default_factory=list)
    result: int = -1


@dataclass
class Program:
    steps: list
    result: int
    nodes: list            # node ids in the order first reached: their index names their uniforms
    point_count: int
    dist_count: int

    def index(self, node_id):
        return self._index[node_id]

    def __post_init__(self):
        self._index = {n: i for i, n in enumerate(self.nodes)}


def lower(graph, root=None):
    root = graph.output if root is None else root
    nodes = graph.nodes
    order, seen = [], set()
    cache = {}
    counts = {"p": 1, "d": 0}  # point 0 is the query point
    blocks = [[]]

    def new(kind):
        counts[kind] += 1
        return counts[kind] - 1

    def visit(node_id, pvar):
        key = (node_id, pvar)
        if key in cache:
            return cache[key]
        if node_id not in seen:
            seen.add(node_id)
            order.append(node_id)
        node = nodes[node_id]
        t = CATALOG[node.type]
        if t.role == "primitive":
            d = new("d")
            blocks[-1].append(DistStep(d, node_id, pvar, ()))
        elif t.role == "combine":
            args = []
            for name in t.inputs:
                args.append((yield (node.inputs[name], pvar)))
            d = new("d")
            blocks[-1].append(DistStep(d, node_id, pvar, tuple(args)))
        else:
            child = node.inputs["shape"]
            if t.cells > 1:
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
                    q = new("p")
                    blocks[-1].append(PointStep(q, node_id, pvar))
                d = yield (child, q)
            if t.post is not None:
                arg, d = d, new("d")
                blocks[-1].append(PostStep(d, node_id, pvar, arg))
        cache[key] = d
        return d

    stack, value = [visit(root, 0)], None
    while stack:
        try:
            request = stack[-1].send(value)
        except StopIteration as done:
            stack.pop()
            value = done.value
            continue
        value = None
        stack.append(visit(*request))
    return Program(blocks[0], value, order, counts["p"], counts["d"])
