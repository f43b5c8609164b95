"""The scene graph: nodes by id, their types, params and links, and one output.

A Graph is plain data. `validate()` returns every problem it finds, each with the id of the node
that causes it and a readable message; nothing here raises a bare traceback at a user.
Scene files are JSON (docs/scene-format.md); loading keeps what was written, so load then save
gives the same file, and defaults are filled in only when the graph is used.
"""
import json
import math
import os
from dataclasses import dataclass, field
from typing import Optional

from . import fields, settings
from .catalog import CATALOG
from .errors import Problem, SceneError, node_name
from .height_grid import file_message
from .values import value_message

FORMAT = "sdf-scene"
# Version 2 adds `links` (parameters linked to value nodes). A file without links is written as
# version 1, which every add-on since 0.1.0 reads; version 1 files load unchanged.
VERSION = 2
SUPPORTED_VERSIONS = (1, 2)
Link = fields.Link
SECTIONS = ("camera", "render")  # optional top-level sections, validated by their owners
MAX_NODES = 100000


@dataclass
class Node:
    type: str
    params: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)
    label: Optional[str] = None
    # parameter name -> Link: the value node output that drives it (its params entry is then
    # the value it has unlinked)
    links: dict = field(default_factory=dict)

    def to_dict(self):
        d = {"type": self.type}
        if self.label is not None:
            d["label"] = self.label
        if self.params:
            d["params"] = dict(self.params)
        if self.inputs:
            d["inputs"] = dict(self.inputs)
        if self.links:
            d["links"] = {k: v.to_json() if isinstance(v, Link) else v for k, v in self.links.items()}
        return d

    def copy(self):
        return Node(self.type, dict(self.params), dict(self.inputs), self.label, dict(self.links))


class Graph:
    def __init__(self, nodes=None, output=None, sections=None, base_dir=None):
        self.nodes = dict(nodes or {})
        self.output = output
        self.sections = dict(sections or {})
        # The folder that relative file paths in params (a heightfield's image) are relative
        # to: the scene file's, set by load(); None means the working directory. It is where
        # the file is, not something written in it.
        self.base_dir = base_dir
        # The frame being rendered and the scene's frame rate (Scene Time): set by whoever
        # renders (the add-on from the scene), not written in the file.
        self.frame = 1.0
        self.fps = 24.0
        self._load_problems = []  # found while reading it (a file, a Blender tree): add_problem()

    # --- building -------------------------------------------------------------------------------

    def add_problem(self, problem):
        """Keep a Problem found while reading the graph from somewhere (a file, a Blender tree)
        that the graph itself cannot show; validate() reports it with the rest."""
        self._load_problems.append(problem)

    def add(self, node_id, type_name, label=None, **values):
        """Add a node; keyword arguments that name one of the type's inputs are links, those
        whose value is a Link link a parameter to a value node, the rest are params. Returns
        node_id so calls can nest."""
        t = CATALOG.get(type_name)
        inputs = {k: v for k, v in values.items() if t and k in t.inputs}
        links = {k: v for k, v in values.items() if isinstance(v, Link)}
        params = {k: _plain(v) for k, v in values.items() if k not in inputs and k not in links}
        self.nodes[node_id] = Node(type_name, params, inputs, label, links)
        return node_id

    def link(self, node_id, param, source, output=""):
        """Link parameter `param` of node_id to `output` of value node `source`."""
        self.nodes[node_id].links[param] = Link(source, output)

    def copy(self):
        g = Graph({k: n.copy() for k, n in self.nodes.items()},
                  self.output, json.loads(json.dumps(self.sections)), self.base_dir)
        g.frame, g.fps = self.frame, self.fps
        g._load_problems = list(self._load_problems)
        return g

    def fields(self):
        """The graph's fields worked out (sdf_nodes/fields.py): folded values, links that vary."""
        return fields.analyse(self)

    def with_absolute_paths(self):
        """A copy whose file parameters (images) are absolute, resolved against base_dir, so the
        graph can move away from its scene file (into a Blender tree, say)."""
        import os
        g = self.copy()
        base = getattr(self, "base_dir", None)
        for node in g.nodes.values():
            t = CATALOG.get(node.type)
            for p in (t.params if t else ()):
                v = node.params.get(p.name)
                if p.kind == "path" and isinstance(v, str) and v and base and not os.path.isabs(v):
                    node.params[p.name] = os.path.normpath(os.path.join(base, v))
        return g

    def subgraph(self, output):
        """The same nodes with another output: what "preview this node" renders."""
        g = self.copy()
        g.output = output
        return g

    # --- files ----------------------------------------------------------------------------------

    def to_dict(self):
        version = VERSION if any(n.links for n in self.nodes.values()) else 1
        d = {"format": FORMAT, "version": version,
             "nodes": {k: n.to_dict() for k, n in self.nodes.items()},
             "output": self.output}
        for name in SECTIONS:
            if name in self.sections:
                d[name] = self.sections[name]
        return d

    def dumps(self):
        return dumps_json(self.to_dict()) + "\n"

    def save(self, path):
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.dumps())

    @classmethod
    def loads(cls, text, source="scene"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise SceneError(f"{source}: not valid JSON ({e.msg} at line {e.lineno} column {e.colno})") from None
        except RecursionError:
            raise SceneError(f"{source}: JSON nested too deeply") from None
        return cls.from_dict(data, source)

    @classmethod
    def load(cls, path):
        try:
            with open(path, "rb") as f:
                raw = f.read()
        except OSError as e:
            raise SceneError(f"{path}: cannot read ({e.strerror})") from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise SceneError(f"{path}: not a text file (invalid UTF-8)") from None
        g = cls.loads(text, str(path))
        g.base_dir = os.path.dirname(os.path.abspath(path))
        return g

    @classmethod
    def from_dict(cls, data, source="scene"):
        if not isinstance(data, dict):
            raise SceneError(f"{source}: a scene file holds a JSON object, found {type(data).__name__}")
        fmt = data.get("format")
        if fmt != FORMAT:
            raise SceneError(f"{source}: not an SDF scene (format is {fmt!r}, expected {FORMAT!r})")
        version = data.get("version")
        if isinstance(version, bool) or not isinstance(version, int):
            raise SceneError(f"{source}: 'version' must be an integer, found {version!r}")
        if version not in SUPPORTED_VERSIONS:
            raise SceneError(f"{source}: scene format version {version} is not supported by this add-on "
                             f"(it reads versions {', '.join(map(str, SUPPORTED_VERSIONS))}); "
                             "a newer add-on may have written it")
        g = cls()
        problems = g._load_problems
        for key in data:
            if key not in ("format", "version", "nodes", "output") + SECTIONS:
                problems.append(Problem(None, f"unknown top-level key {key!r}"))
        nodes = data.get("nodes", {})
        if not isinstance(nodes, dict):
            problems.append(Problem(None, "'nodes' must be an object of node id to node"))
            nodes = {}
        if len(nodes) > MAX_NODES:
            raise SceneError(f"{source}: {len(nodes)} nodes is more than the {MAX_NODES} this add-on handles")
        for node_id, nd in nodes.items():
            if not isinstance(nd, dict):
                problems.append(Problem(node_id, "a node must be an object with a 'type'"))
                continue
            for key in nd:
                if key not in ("type", "params", "inputs", "label") + (("links",) if version >= 2 else ()):
                    problems.append(Problem(node_id, f"unknown key {key!r}"))
            type_name = nd.get("type")
            if not isinstance(type_name, str):
                problems.append(Problem(node_id, "missing or non-text 'type'"))
                type_name = ""
            params, inputs = nd.get("params", {}), nd.get("inputs", {})
            if not isinstance(params, dict):
                problems.append(Problem(node_id, "'params' must be an object"))
                params = {}
            if not isinstance(inputs, dict):
                problems.append(Problem(node_id, "'inputs' must be an object of input name to node id"))
                inputs = {}
            label = nd.get("label")
            if label is not None and not isinstance(label, str):
                problems.append(Problem(node_id, "'label' must be text"))
                label = None
            links = {}
            raw = nd.get("links", {}) if version >= 2 else {}
            if not isinstance(raw, dict):
                problems.append(Problem(node_id, "'links' must be an object of parameter name to node id, "
                                                 "or to [node id, output]"))
                raw = {}
            for name, v in raw.items():
                link = fields.link_from_json(v)
                if link is None:
                    problems.append(Problem(node_id, f"link {name} must be a node id or [node id, output], "
                                                     f"found {json.dumps(v)}"))
                else:
                    links[name] = link
            g.nodes[node_id] = Node(type_name, dict(params), dict(inputs), label, links)
        output = data.get("output")
        if output is not None and not isinstance(output, str):
            problems.append(Problem(None, "'output' must be a node id"))
            output = None
        g.output = output
        for name in SECTIONS:
            if name in data:
                g.sections[name] = data[name]
        return g

    # --- checks ---------------------------------------------------------------------------------

    def validate(self):
        problems = list(self._load_problems)
        for name, values in self.sections.items():
            problems.extend(Problem(None, m) for m in settings.messages(name, values))
        for node_id, node in self.nodes.items():
            problems.extend(Problem(node_id, m) for m in _node_messages(node, self.nodes, self.base_dir))
        analysis = self.fields()
        problems.extend(analysis.problems)
        cycle = self.find_cycle()
        if not problems and not cycle:  # the bounds need every value valid and no loop
            problems.extend(analysis.unbounded_problems())
            problems.extend(analysis.cell_problems())
        dims, mixed = self.dims()
        problems.extend(Problem(node_id, m) for node_id, m in mixed)
        if dims.get(self.output) == 2:
            problems.append(Problem(self.output, "the output is a 2D profile: Extrude or Revolve it into a shape"))
        if self.output is None:
            problems.append(Problem(None, "the scene has no output node"))
        elif self.output not in self.nodes:
            problems.append(Problem(None, f"the output names node {node_name(self.output)}, which does not exist"))
        if cycle:
            problems.append(Problem(cycle[0], "cycle: " + " -> ".join(cycle + [cycle[0]])))
        return problems

    def check(self):
        """Raise SceneError listing every problem, or return self when the graph is valid."""
        problems = self.validate()
        if problems:
            head = str(problems[0])
            more = f" (and {len(problems) - 1} more problem{'s' if len(problems) > 2 else ''})" if len(problems) > 1 else ""
            err = SceneError(head + more)
            err.problems = problems
            raise err
        return self

    def dims(self):
        """({node id: 2 (a profile) or 3 (a shape)}, [(node id, message)] for every link that
        joins a profile to an input needing a shape or the other way round). Nodes of unknown
        type, on a cycle, or below a mismatch have no entry, so one mistake is named once."""
        dims, mixed = {}, []
        for node_id in self._post_order():
            node = self.nodes[node_id]
            t = CATALOG.get(node.type) if isinstance(node.type, str) else None
            if t is None or t.role == "value":
                continue
            # a link that is not a node id (a mistake named elsewhere) has no kind
            kids = {name: dims.get(node.inputs[name]) if isinstance(node.inputs.get(name), str) else None
                    for name in t.inputs}
            if t.role == "primitive":
                dims[node_id] = t.dims
            elif t.role == "domain":
                got = kids["shape"]
                if got is not None and got != t.input_dims:
                    mixed.append((node_id, f"input shape is {_DIMS_NAME[got]}: {t.label} needs {_DIMS_NAME[t.input_dims]}"
                                           f" ({_DIMS_HINT[t.input_dims]})"))
                dims[node_id] = t.dims
            else:
                a, b = kids["a"], kids["b"]
                if a is not None and b is not None:
                    if a == b:
                        dims[node_id] = a
                    else:
                        mixed.append((node_id, f"input a is {_DIMS_NAME[a]} and input b {_DIMS_NAME[b]}: join two "
                                               "shapes or two profiles (Extrude or Revolve the profile)"))
        return dims, mixed

    def _post_order(self):
        """Every node, children before parents, links that close a cycle left out."""
        order, state = [], {}
        for root in self.nodes:
            if root in state:
                continue
            state[root] = 1
            stack = [(root, iter(self.dependencies(root)))]
            while stack:
                node_id, it = stack[-1]
                nxt = next(it, None)
                if nxt is None:
                    state[node_id] = 2
                    order.append(node_id)
                    stack.pop()
                elif nxt not in state:
                    state[nxt] = 1
                    stack.append((nxt, iter(self.dependencies(nxt))))
        return order

    def children(self, node_id):
        node = self.nodes[node_id]
        t = CATALOG.get(node.type)
        names = t.inputs if t else tuple(node.inputs)
        return [node.inputs[n] for n in names if isinstance(node.inputs.get(n), str) and node.inputs[n] in self.nodes]

    def dependencies(self, node_id):
        """The nodes node_id reads: its shape inputs and the value nodes its parameters link to."""
        node = self.nodes[node_id]
        return self.children(node_id) + [l.node for l in node.links.values()
                                         if isinstance(l, Link) and l.node in self.nodes]

    def find_cycle(self):
        """The node ids of one cycle in link order, or [] when there is none (iterative DFS)."""
        state = {}
        for root in self.nodes:
            if root in state:
                continue
            stack = [(root, iter(self.dependencies(root)))]
            path = [root]
            state[root] = 1
            while stack:
                node_id, it = stack[-1]
                nxt = next(it, None)
                if nxt is None:
                    state[node_id] = 2
                    stack.pop()
                    path.pop()
                    continue
                if state.get(nxt) == 1:
                    return path[path.index(nxt):]
                if nxt not in state:
                    state[nxt] = 1
                    stack.append((nxt, iter(self.dependencies(nxt))))
                    path.append(nxt)
        return []

    def reachable(self, root=None):
        """Node ids reachable from root (default: the output), in post-order (children first)."""
        root = self.output if root is None else root
        if root not in self.nodes:
            return []
        order, seen = [], {root}
        stack = [(root, iter(self.children(root)))]
        while stack:
            node_id, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                order.append(node_id)
                stack.pop()
            elif nxt not in seen:
                seen.add(nxt)
                stack.append((nxt, iter(self.children(nxt))))
        return order

    def resolved(self, node_id, analysis=None):
        """A node's parameters resolved, with the values of constant links folded in."""
        node = self.nodes[node_id]
        if analysis is None and not node.links:
            return CATALOG[node.type].resolve(node.params)  # nothing to fold: no analysis needed
        analysis = analysis or self.fields()
        return CATALOG[node.type].resolve(analysis.params.get(node_id, node.params))

    def node_bounds(self, root=None, analysis=None):
        """Axis-aligned bounds (lo, hi) of every node reachable from root, infinite where a
        shape is unbounded (or sized by a field whose node cannot bound it)."""
        boxes = {}
        analysis = analysis or self.fields()
        for node_id in self.reachable(root):
            node = self.nodes[node_id]
            t = CATALOG[node.type]
            P = t.resolve(analysis.params.get(node_id, node.params))
            if t.texture_param:
                P.base_dir = self.base_dir  # a mesh grid's box is in its file's header
            boxes[node_id] = analysis.bounds_of(node_id, P, {k: boxes[v] for k, v in node.inputs.items()})
        return boxes

    def bounds(self, root=None):
        """Axis-aligned bounds (lo, hi) of the output; infinite where the shape is unbounded."""
        root = self.output if root is None else root
        return self.node_bounds(root)[root]

    def focus_bounds(self, root=None, boxes=None):
        """What a camera should frame: the bounds of the output where they are finite, else
        the hull of the finite parts below it (a shape on an infinite ground plane frames the
        shape). None when nothing is finite. boxes: node_bounds(root), where already made."""
        root = self.output if root is None else root
        boxes = boxes or self.node_bounds(root)
        found, stack, seen = [], [root], set()
        while stack:
            n = stack.pop()
            if n in seen:
                continue
            seen.add(n)
            lo, hi = boxes[n]
            if all(math.isfinite(v) for v in lo + hi):
                found.append(boxes[n])
            else:
                stack.extend(self.children(n))
        if not found:
            return None
        return (tuple(min(b[0][i] for b in found) for i in range(3)),
                tuple(max(b[1][i] for b in found) for i in range(3)))


    # Nodes through which a distance that is 1-Lipschitz below some value stays so below the
    # same value (booleans of min and max, moves and turns) or below it times the factor the
    # node multiplies distances by (NodeType.post: Scale's factor, Transform's smallest one).
    _KEEP_BELOW = {"union": None, "subtraction": None, "intersection": None, "translate": None,
                   "rotate": None, "mirror": None, "scale": lambda P: P.factor,
                   "transform": lambda P: min(P.scale)}
    # The repetitions whose bound of their far copies is known (sdf_nodes/repetition.py)
    _LATTICES = ("repeat", "repeat_neighbors", "repeat_limited")

    def _kept_inputs(self, node_id):
        """The inputs whose distance a node's keeps: all but those it negates (max(a, -b) is
        at least a, so what a cutter's distance does outside does not matter)."""
        node = self.nodes[node_id]
        t = CATALOG[node.type]
        return [node.inputs[k] for k in t.inputs if k not in t.negated_inputs
                and isinstance(node.inputs.get(k), str) and node.inputs[k] in self.nodes]

    def lipschitz_below(self, root=None, boxes=None, analysis=None):
        """A distance below which the output's distance is 1-Lipschitz: a sample h there bounds
        the distance at every point within h of it (raymarch.glsl's shadow feeler passes over
        samples so). The repetitions are what jump (_jump_floors), cutters among them; 0 where
        no such distance can be said: an "approx" node, a field's step factor. boxes and
        analysis: node_bounds(root) and fields(), where already made."""
        root = self.output if root is None else root
        if root not in self.nodes:
            return 0.0
        analysis = analysis or self.fields()
        order = self.reachable(root)
        for n in order:
            if CATALOG[self.nodes[n].type].exactness == "approx" or analysis.step_factor(n) is not None:
                return 0.0
        boxes = boxes or self.node_bounds(root, analysis)
        return self._jump_floors(order, boxes, analysis, cutters=True)[root]

    def _jump_floors(self, order, boxes, analysis, cutters=False):
        """{node: a distance below which nothing beneath it jumps}: a repetition's distance is
        min(beyond, the copies searched), and beyond, the bound of the copies past its search
        window, changes from cell to cell; it is at least half the shortest period, but may be
        less than the distance to the repetition's box (it measures along the rows only). So a
        part's distance outside its box is at least min(scale times the box's distance, this
        floor). inf with no repetition beneath; through the nodes of _KEEP_BELOW it is carried
        (times what they multiply distances by), through any other, or a repetition that cannot
        say (a polar one, copies of a shape unbounded along the rows), 0. cutters: whether the
        jumps of what a node negates count (the distance's own smoothness), or only of what its
        distance keeps (its least value outside the box)."""
        floors = {}
        for n in order:
            node = self.nodes[n]
            t = CATALOG[node.type]
            inputs = self.children(n) if cutters else self._kept_inputs(n)
            below = min((floors[c] for c in inputs), default=math.inf)
            if t.copies is not None:
                P = self.resolved(n, analysis)
                lo, hi = boxes[inputs[0]] if inputs else ((0.0,) * 3, (0.0,) * 3)
                if node.type not in self._LATTICES or any(
                        x != 0.0 and not (math.isfinite(lo[i]) and math.isfinite(hi[i])) for i, x in enumerate(P.period)):
                    own = 0.0
                else:
                    own = 0.5 * min((abs(x) for x in P.period if x != 0.0), default=math.inf)
                floors[n] = min(own, below)
            elif not math.isfinite(below):
                floors[n] = below
            elif node.type in self._KEEP_BELOW:
                f = self._KEEP_BELOW[node.type]
                floors[n] = below * (f(self.resolved(n, analysis)) if f else 1.0)
            else:
                floors[n] = 0.0
            step = analysis.step_factor(n)
            if step is not None and floors[n] != math.inf:
                floors[n] *= step
        return floors

    def _overlaps(self, node_id, boxes):
        """Whether a boolean's box is less than the hull of its inputs' (those it does not
        negate): an intersection's is their overlap, but its distance, max(a, b), is small
        wherever both inputs are near, however far from where they meet. Outside such a box
        the distance is bounded by nothing the box says."""
        if CATALOG[self.nodes[node_id].type].role != "combine":
            return False
        kids = [boxes[c] for c in self._kept_inputs(node_id)]
        lo, hi = boxes[node_id]
        return any(lo[i] > min(b[0][i] for b in kids) or hi[i] < max(b[1][i] for b in kids)
                   for i in range(3)) if kids else False

    def occluders(self, root=None, most=4, boxes=None, analysis=None):
        """At most `most` axis-aligned boxes (lo, hi, scale, floor) that hold every surface of the
        output between them, infinite where a part is unbounded: the output's own box, with the
        Unions at the top of the tree split into their inputs' boxes while the count allows (the
        city: its repeated blocks, a slab up to the tallest roof, and the ground, a half-space).
        The boxes of a Union's inputs are inside its own, so each split can only tighten what a
        ray learns from them: the sphere tracer stops a ray that moves away from every box
        (glsl/render/raymarch.glsl, clearance). scale: what the distance of the box's part
        may be multiplied by beneath it, the least product along a path below of step factors
        (a field's 1 / L, fields.step_factor) and of what nodes shorten (NodeType.shortening;
        0 under an "approx" node, which may say anything): outside its box the part's distance
        is at least scale times the box's, or floor where a repetition's bound jumps
        (_jump_floors), which is what a shadow feeler's penumbra reads there. boxes and
        analysis: node_bounds(root) and fields(), where already made."""
        root = self.output if root is None else root
        analysis = analysis or self.fields()
        boxes = boxes or self.node_bounds(root, analysis)
        order = self.reachable(root)  # children before parents
        floors = self._jump_floors(order, boxes, analysis)
        scales = {}
        for n in order:
            t = CATALOG[self.nodes[n].type]
            f = analysis.step_factor(n)
            own = 1.0 if f is None else f
            if t.exactness == "approx" or self._overlaps(n, boxes):
                own = 0.0
            elif t.shortening is not None:
                own *= max(0.0, min(1.0, t.shortening(self.resolved(n, analysis))))
            scales[n] = own * min((scales[c] for c in self._kept_inputs(n)), default=1.0)

        def size(n):  # the widest box first: unbounded axes, then volume
            lo, hi = boxes[n]
            spans = [b - a for a, b in zip(lo, hi)]
            finite = [x for x in spans if math.isfinite(x)]
            return (3 - len(finite), math.prod(finite))

        items = [root]
        while True:
            split = [n for n in items if self.nodes[n].type == "union"
                     and len(items) - 1 + len(set(self.children(n)) - set(items)) <= most]
            if not split:
                break
            n = max(split, key=size)
            items.remove(n)
            items.extend(c for c in dict.fromkeys(self.children(n)) if c not in items)
        found = [(*boxes[n], scales[n], floors[n]) for n in items]

        def within(a, b):
            return (all(b[0][i] <= a[0][i] and a[1][i] <= b[1][i] for i in range(3))
                    and b[2] <= a[2] and b[3] <= a[3])
        # A box inside another, scaled and floored no less, adds nothing: it is never the nearer.
        return [a for k, a in enumerate(found)
                if not any(within(a, b) and (a != b or j < k) for j, b in enumerate(found) if j != k)]


def dumps_json(value, indent=0):
    """JSON with two-space indentation that keeps short lists of numbers on one line, so a
    scene file reads (and diffs) one parameter per line."""
    pad, inner = "  " * indent, "  " * (indent + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {dumps_json(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, (list, tuple)):
        if all(not isinstance(v, (dict, list, tuple)) for v in value):
            return "[" + ", ".join(json.dumps(v) for v in value) + "]"
        return "[\n" + ",\n".join(inner + dumps_json(v, indent + 1) for v in value) + "\n" + pad + "]"
    return json.dumps(value)


def _plain(v):
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


_DIMS_NAME = {2: "a 2D profile", 3: "a 3D shape"}
_DIMS_HINT = {3: "Extrude or Revolve the profile first", 2: "one from the Profiles menu, or booleans of them"}


def _node_messages(node, nodes, base_dir=None):
    t = CATALOG.get(node.type)
    if t is None:
        yield (f"unknown node type {node.type!r} (written by a newer version of the add-on?)"
               if node.type else "the node has no type")
        return
    bad = False
    for name, v in node.params.items():
        if name not in t.param_names:
            yield f"{t.name} has no parameter {name!r}"
            bad = True
            continue
        m = value_message(t.param(name), v)
        if m:
            yield f"{name} {m}"
            bad = True
    for name, target in node.inputs.items():
        if name not in t.inputs:
            yield f"{t.name} has no input {name!r}"
        elif not isinstance(target, str):
            yield f"input {name} must name a node id, found {json.dumps(target)}"
        elif target not in nodes:
            yield f"input {name} links to node {node_name(target)}, which does not exist"
        elif getattr(CATALOG.get(nodes[target].type) if isinstance(nodes[target].type, str) else None,
                     "role", None) == "value":
            yield (f"input {name} links to {CATALOG[nodes[target].type].label} {node_name(target)}, which gives "
                   "a value: link a shape")
    for name in t.inputs:
        if name not in node.inputs:
            yield f"input {name} is not connected"
    if not bad and t.check:
        yield from t.check(t.resolve(node.params))
    if not bad and t.texture_param and node.params.get(t.texture_param):
        # Missing and empty files are found here, before anything is rendered; a file that
        # cannot be decoded (truncated, not an image) is reported when it is loaded.
        m = (t.file_message or file_message)(node.params[t.texture_param], base_dir)
        if m:
            yield m
