"""One scene from several placed trees: the SDF objects of a Blender scene (addon/sdf_objects.py).

    graph = compose([Part("Ball", ball_graph, placement, "SMOOTH_UNION", 0.3), Part("Box", ...)])

Each part is a tree's graph in its object's space, placed in the world by a `transform` node
(location, Euler XYZ rotation, per-axis scale: non-uniform scale makes the distance a bound,
scaled by the smallest factor). The scene is the union of the parts that add, in the order
given, each joined to those before it sharply or smoothly over its own radius; then every
subtracting part is cut from that union (sharply, or smoothly over its radius).

Node ids: a part's nodes keep their ids when the scene has one part (so a scene of one object at
the origin is exactly its tree, as a 0.1.0 scene-level tree was), and get the part's name and
"/" in front of them when there are several ("Ball/Sphere"), like the nodes a Group inlines. The
transform node of a part is called by the part's name; the combining nodes "SDF Objects/…".
Problems a part's graph found while being read keep naming its nodes, prefixed the same way.
"""
from dataclasses import dataclass
from typing import Optional

from .errors import Problem  # noqa: F401  (compose.Problem for callers)
from .graph import Graph, Link, Node

UNION, SMOOTH_UNION, SUBTRACT, SMOOTH_SUBTRACT = "UNION", "SMOOTH_UNION", "SUBTRACT", "SMOOTH_SUBTRACT"
BLENDS = (UNION, SMOOTH_UNION, SUBTRACT, SMOOTH_SUBTRACT)
SEPARATOR = "/"
COMBINE_PREFIX = "SDF Objects" + SEPARATOR
NOTHING = ("no SDF tree chosen: the scene shows no SDF object (add one with Add > SDF Object, or pick a tree "
           "in Object Properties > SDF Object)")
ONLY_CUTS = "every visible SDF object subtracts, so there is nothing to cut them from"
IDENTITY = {"location": [0.0, 0.0, 0.0], "rotation": [0.0, 0.0, 0.0], "scale": [1.0, 1.0, 1.0]}


@dataclass
class Part:
    name: str                          # the object's name (unique among the parts)
    graph: Graph                       # its tree, in object space
    placement: Optional[dict] = None   # `transform` params (and "pre_rotation", an Euler XYZ
    #                                    rotation applied first, for a sheared matrix); None or the identity: as it is
    blend: str = UNION
    radius: float = 0.0                # blend radius of SMOOTH_UNION / SMOOTH_SUBTRACT


def is_identity(placement):
    return placement is None or (placement.get("pre_rotation") is None and
                                 all(list(placement.get(k, v)) == v for k, v in IDENTITY.items()))


def compose(parts, sections=None):
    """The Graph of `parts` (see the module doc); sections go onto it. An empty list gives a
    graph whose validate() says there is nothing to show."""
    out = Graph(sections=sections)
    if not parts:
        out.add_problem(Problem(None, NOTHING))
        return out
    out.base_dir = next((p.graph.base_dir for p in parts if p.graph.base_dir is not None), None)
    out.frame, out.fps = parts[0].graph.frame, parts[0].graph.fps  # Scene Time: one scene, one frame
    several = len(parts) > 1
    placed = []  # (part, id of its placed output or None)
    for part in parts:
        prefix = part.name + SEPARATOR if several else ""
        for nid, node in part.graph.nodes.items():
            out.nodes[prefix + nid] = Node(node.type, dict(node.params),
                                           {k: (prefix + v if isinstance(v, str) else v) for k, v in node.inputs.items()},
                                           node.label,
                                           {k: Link(prefix + v.node, v.output) for k, v in node.links.items()})
        for p in part.graph._load_problems:
            node = prefix + p.node if p.node is not None else None
            named = node is not None or (not several and part.placement is None)
            message = p.message if named else f"SDF object '{part.name}': {p.message}"
            out.add_problem(Problem(node, message))
        root = prefix + part.graph.output if isinstance(part.graph.output, str) else None
        if root is not None and root not in out.nodes:
            root = None
        if root is None and several and not part.graph._load_problems:
            out.add_problem(Problem(None, f"SDF object '{part.name}': its tree shows nothing"))
        if root is not None and not is_identity(part.placement):
            params = {k: list(v) for k, v in part.placement.items() if k != "pre_rotation"}
            if part.placement.get("pre_rotation") is not None:  # a sheared matrix: U·Σ·Vᵀ, Vᵀ first
                rid = _unique(out, part.name + SEPARATOR + "shear")
                out.nodes[rid] = Node("rotate", {"rotation": list(part.placement["pre_rotation"])}, {"shape": root},
                                      None)
                root = rid
            tid = _unique(out, part.name)
            out.nodes[tid] = Node("transform", params, {"shape": root}, f"SDF object {part.name}")
            root = tid
        placed.append((part, root))
    adds = [(p, r) for p, r in placed if p.blend not in (SUBTRACT, SMOOTH_SUBTRACT)]
    cuts = [(p, r) for p, r in placed if p.blend in (SUBTRACT, SMOOTH_SUBTRACT)]
    if not adds:
        out.add_problem(Problem(None, ONLY_CUTS))
        return out
    if not several:  # one part: its output as it is (validate() says what the part's would)
        out.output = placed[0][1] if placed[0][1] is not None else parts[0].graph.output
        return out
    if any(r is None for _, r in placed):
        return out  # a part without output: its problem is said; nothing to join
    acc = adds[0][1]
    for part, root in adds[1:]:
        smooth = part.blend == SMOOTH_UNION and part.radius > 0.0
        acc = _join(out, "smooth_union" if smooth else "union", acc, root, part, smooth)
    for part, root in cuts:
        smooth = part.blend == SMOOTH_SUBTRACT and part.radius > 0.0
        acc = _join(out, "smooth_subtraction" if smooth else "subtraction", acc, root, part, smooth)
    out.output = acc
    return out


def _unique(graph, base):
    nid, n = base, 2
    while nid in graph.nodes:
        nid, n = f"{base}~{n}", n + 1
    return nid


def _join(graph, type_name, a, b, part, smooth):
    nid = _unique(graph, COMBINE_PREFIX + part.name)
    params = {"k": float(part.radius)} if smooth else {}
    graph.nodes[nid] = Node(type_name, params, {"a": a, "b": b}, None)
    return nid
