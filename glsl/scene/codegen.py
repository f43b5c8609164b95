"""The GLSL generator: a Graph becomes `float map(vec3 p)` and `vec4 mapMaterial(vec3 p)`
(distance, rgb colour), plus the library functions they use.

Topology decides the text; numbers become uniforms, so moving a slider never recompiles:
  params="block"      one std140 uniform block `SdfParams { vec4 sdf_params[N]; }` (the renderer:
                      an edit is one buffer write; scales past the per-uniform limits)
  params="uniforms"   one named uniform per parameter (snippets for other engines)
  params="constants"  values folded into the text (Shadertoy, which has no custom uniforms)
Identifiers come from the order nodes are reached, never from node ids or labels, so the same
topology always gives the same text and user text cannot reach the code.

Nodes that sample textures (heightfields) get `uniform sampler2D u<i>_<name>` and `uniform vec4`
declarations in every mode; Compiled.textures lists them for the renderer to fill. Primitives
that can search a ray themselves (a `glsl_trace` template) get ray hooks: see _ray_hooks.
"""
import hashlib
import re
from array import array
from dataclasses import dataclass, field

from .._siblings import sdf_nodes
from . import library

CATALOG = sdf_nodes.catalog.CATALOG
program_mod = sdf_nodes.program

BLOCK_NAME = "SdfParams"
BLOCK_ARRAY = "sdf_params"
SLOTS = {"float": 1, "vec3": 1, "mat3": 3}
_TEMPLATE_FIELD = re.compile(r"\{(\w+)\}")
# Combiners through which a distance along the current ray stays valid: the ray reaches
# neither of two shapes sooner than min of the two free lengths, nor both sooner than their max.
# (A negation, a smooth blend or a domain change would not keep it: those get the plain bound.)
RAY_SAFE_COMBINERS = ("union", "intersection")


@dataclass
class Uniform:
    name: str          # GLSL name in "uniforms" mode
    glsl_type: str
    value: tuple       # floats; mat3 column-major
    node: str
    param: str
    slot: int          # first vec4 of the uniform block it occupies
    length: int = 0    # an array of this many (a Curve's vec4 segments); 0: one value


@dataclass
class TextureSlot:
    """A texture-derived uniform of one node: a sampler2D to bind, or a vec4 of numbers taken
    from the texture's content. `role` is the name in the node type's templates."""
    name: str          # GLSL uniform name
    node: str
    role: str          # e.g. "heights", "cones", "hf"
    glsl_type: str     # "sampler2D", "sampler3D" (a mesh grid) or "vec4"


@dataclass
class Compiled:
    source: str                      # declarations, library functions, map() and mapMaterial()
    uniforms: list
    params: str
    block_size: int                  # vec4 slots in the uniform block
    line_nodes: dict = field(default_factory=dict)  # source line (1-based) -> node id
    nodes: list = field(default_factory=list)       # node ids in index order
    textures: list = field(default_factory=list)    # TextureSlot per texture-derived uniform
    ray_nodes: list = field(default_factory=list)   # node id per ray hook (sdfRayHit<k>), in order
    functions: str = ""              # functions generated for nodes (a Curve's segment loop)

    @property
    def key(self):
        return hashlib.sha1(self.source.encode()).hexdigest()

    def pack(self):
        """The uniform block's contents as float32s (std140: every entry a vec4)."""
        data = array("f", bytes(16 * max(self.block_size, 1)))
        for u in self.uniforms:
            vals = u.value
            if u.glsl_type == "mat3":
                for col in range(3):
                    base = 4 * (u.slot + col)
                    data[base:base + 3] = array("f", vals[3 * col:3 * col + 3])
            else:
                base = 4 * u.slot
                data[base:base + len(vals)] = array("f", vals)
        return data

    def node_at_line(self, line):
        """The node whose code is on (or nearest above) a source line, for compiler errors."""
        best = None
        for ln in sorted(self.line_nodes):
            if ln <= line:
                best = self.line_nodes[ln]
        return best


def literal(glsl_type, value):
    def f(x):
        x = float(x)
        s = repr(x)
        if "e" not in s and "." not in s:
            s += ".0"
        return f"({s})" if x < 0 else s
    if glsl_type == "float":
        return f(value[0])
    if glsl_type in ("vec3", "vec4"):
        return f"{glsl_type}({', '.join(f(x) for x in value)})"
    if glsl_type == "mat3":
        return f"mat3({', '.join(f(x) for x in value)})"
    raise ValueError(glsl_type)


def _as_floats(glsl_type, v):
    if glsl_type == "float":
        return (float(v),)
    return tuple(float(x) for x in v)


class _Generator:
    def __init__(self, graph, root, params, bounds, copies="lazy"):
        self.graph, self.params_mode = graph, params
        self.analysis = graph.fields()
        self.program = program_mod.lower(graph, root, bounds, self.analysis)
        self.copies = copies
        self.uniforms = []
        self.textures = []
        self.functions = []   # GLSL generated per node (array params), before map()
        self.arrays = []      # the Uniforms that are arrays, declared by generate()
        self.slot = 0
        self.refs = {}  # node id -> {field: expression}
        self.following = {}  # node id -> its derived values that follow its fields (sdf_nodes/fields.py)
        bounded = _bounded_nodes(self.program.steps)
        repeats = [n for n in self.program.nodes if CATALOG[graph.nodes[n].type].copies is not None
                   and copies != "previous"]
        node_bounds = graph.node_bounds(root, self.analysis) if bounded or repeats else {}
        self.node_bounds = node_bounds
        slacks = program_mod.bound_slacks(graph, root, self.analysis) if bounded else {}
        for idx, node_id in enumerate(self.program.nodes):
            self.refs[node_id] = self._node_refs(idx, node_id)
            if node_id in bounded:
                self.refs[node_id].update(self._bound_refs(idx, node_id, node_bounds[node_id], slacks[node_id]))
            if node_id in repeats:
                self.refs[node_id].update(self._copies_refs(idx, node_id, node_bounds))

    def _copies_refs(self, idx, node_id, node_bounds):
        """Uniforms of a repetition's layout (sdf_nodes/repetition.py), computed from its
        parameters and its shape's bounds: an edit that resizes the shape changes numbers only."""
        node = self.graph.nodes[node_id]
        t = CATALOG[node.type]
        layout = t.copies.layout(t.resolve(self.analysis.params[node_id]), node_bounds[node.inputs["shape"]])
        refs = {}
        for name, gtype in t.copies.uniforms:
            u = Uniform(f"u{idx}_{name}", gtype, _as_floats(gtype, layout[name]), node_id, name, self.slot)
            self.slot += SLOTS[gtype]
            self.uniforms.append(u)
            refs[name] = self._ref(u)
        return refs

    def _bound_refs(self, idx, node_id, box, slack):
        """Uniforms of a node's bounding box and margin (the box's own and the slack of the
        operations above it, sdf_nodes.program.bound_slacks): computed from the parameters, so
        an edit that resizes the shape or a blend moves them without touching the shader."""
        lo, hi = box
        values = {"bound_center": ("vec3", tuple((a + b) / 2 for a, b in zip(lo, hi))),
                  "bound_half": ("vec3", tuple((b - a) / 2 for a, b in zip(lo, hi))),
                  "bound_margin": ("float", (program_mod.bound_margin(lo, hi) + slack,))}
        refs = {}
        for name, (gtype, value) in values.items():
            u = Uniform(f"u{idx}_{name}", gtype, value, node_id, name, self.slot)
            self.slot += SLOTS[gtype]
            self.uniforms.append(u)
            refs[name] = self._ref(u)
        return refs

    def _node_refs(self, idx, node_id):
        node = self.graph.nodes[node_id]
        t = CATALOG[node.type]
        # Values of constant links are folded in: they fill the parameter's uniform as if typed in.
        P = t.resolve(self.analysis.params[node_id])
        refs = {}
        varying = self.analysis.varying.get(node_id, {})
        entries = [(p.name, p.glsl_type) for p in t.params
                   if not p.structural and not p.array and p.name not in varying
                   and p.name not in sdf_nodes.fields.implicit_positions(t, node)]
        # derived values that read a field are computed in the shader (field_extra), not uniforms
        self.following[node_id] = sdf_nodes.fields.following(t, varying)
        entries += [(d.name, d.glsl_type) for d in t.derived if d not in self.following[node_id]]
        scale = self.analysis.step_factor(node_id)
        if scale is not None:
            # what the distance is multiplied by to stay a bound (sdf_nodes/fields.py): a uniform,
            # since the bound moves with the numbers of the value nodes
            P.field_scale = scale
            entries.append(("field_scale", "float"))
            if t.field_region is not None:
                # beyond reach of the origin, the distance to the ball of radius that holds the
                # shape stands in (catalog.NodeType.field_region): uniforms, from the child's box
                region = self.analysis.region(node_id) or {"reach": 1e30, "radius": 0.0}
                P.field_reach, P.field_radius = region["reach"], region["radius"]
                entries += [("field_reach", "float"), ("field_radius", "float")]
        if t.role == "value":
            refs.update(self._value_templates(t, P))
        refs.update(structural_refs(P, [p.name for p in t.params if p.structural]))
        for name, gtype in entries:
            value = _as_floats(gtype, getattr(P, name))
            u = Uniform(f"u{idx}_{name}", gtype, value, node_id, name, self.slot)
            self.slot += SLOTS[gtype]
            self.uniforms.append(u)
            refs[name] = self._ref(u)
        for p in t.params:
            if p.array:
                refs[p.name] = self._polylines(idx, node_id, p.name, getattr(P, p.name))
        for role, gtype in [(r, t.sampler_type) for r in t.samplers] + [(r, "vec4") for r in t.texture_uniforms]:
            slot = TextureSlot(f"u{idx}_{role}", node_id, role, gtype)
            self.textures.append(slot)
            refs[role] = slot.name
        return refs

    def _polylines(self, idx, node_id, name, lines):
        """A polylines param (sdf_nodes/polylines.py): its pieces as an array of vec4, with a
        vec3 (entries, any closed, any open), and a function of this node that loops over
        them, returning (signed distance to the closed ones' region, distance to the open
        ones). A piece whose box is no nearer than the best so far is skipped, and where the
        ray towards +X cannot cross it, its crossings too: the distance stays exact. In the
        uniform block the array takes `capacity` slots; elsewhere it is a uniform or const
        array. Returns the function's name, the template's {name}."""
        flat, cap = lines.packed()
        has_open = len(lines.segments) > lines.closed_count
        counts = Uniform(f"u{idx}_{name}_counts", "vec3",
                         (float(lines.entries), float(lines.closed_count > 0), float(has_open)),
                         node_id, name + "_counts", self.slot)
        self.slot += 1
        arr = Uniform(f"u{idx}_{name}", "vec4", flat, node_id, name, self.slot, cap)
        self.slot += cap
        self.uniforms += [counts, arr]
        self.arrays.append(arr)

        def elem(i):
            return f"{BLOCK_ARRAY}[{arr.slot} + {i}]" if self.params_mode == "block" else f"{arr.name}[{i}]"
        fname = f"sdfPolylines{idx}"
        self.functions.append(f"// node {idx}: up to {cap} entries, pieces of polylines (sdf_nodes/polylines.py)\n"
                              + polylines_function(fname, self._ref(counts), elem))
        return fname

    def _value_templates(self, t, P):
        """A value node's GLSL per output, its enum-chosen text resolved (as {output} refs)."""
        out = {}
        for name, tpl in t.glsl_value.items():
            out["__value_" + name] = tpl(P) if callable(tpl) else tpl
        return out

    def field_extra(self, s):
        """{param: expression} of the fields a step reads, converted to the param's kind."""
        fx = getattr(s, "fields", None)
        if not fx:
            return {}
        out = {name: sdf_nodes.fields.glsl_convert(f"v{var}", src, dst) for name, (var, src, dst) in fx.items()}
        for d in self.following.get(s.node, ()):
            # its GLSL expression, of the fields' values and the other params' uniforms
            out[d.name] = self.fill(d.glsl, s.node, out)
        return out

    def _ref(self, u):
        if self.params_mode == "constants":
            return literal(u.glsl_type, u.value)
        if self.params_mode == "uniforms":
            return u.name
        a, s = BLOCK_ARRAY, u.slot
        if u.glsl_type == "float":
            return f"{a}[{s}].x"
        if u.glsl_type == "vec3":
            return f"{a}[{s}].xyz"
        return f"mat3({a}[{s}].xyz, {a}[{s + 1}].xyz, {a}[{s + 2}].xyz)"

    def fill(self, template, node_id, extra):
        refs = self.refs[node_id]

        def sub(m):
            k = m.group(1)
            return extra[k] if k in extra else refs[k]
        return _TEMPLATE_FIELD.sub(sub, template)

    def _emit_index(self, lines, s, pad):
        """The index of the copy a repetition's body is evaluated for, where a Cell reads it."""
        if self._reads_cell(s):
            t = CATALOG[self.graph.nodes[s.node].type]
            expr = self.fill(t.copies.glsl_index, s.node, {"p": f"p{s.src}", "q": f"p{s.cell}"})
            lines.append(f"{pad}    vec3 p{s.index} = {expr};")

    def _reads_cell(self, loop):
        stack = [loop.body]
        while stack:
            for s in stack.pop():
                if isinstance(s, program_mod.ValueStep) and s.cell == loop.index:
                    return True
                stack.extend(b for b in (getattr(s, "body", None),) if b)
        return False

    def _own_copy_nearest(self, loop):
        """Whether a repetition's own copy is the nearest of all wherever the point is, so that
        the folded shader may evaluate it alone (Copies.glsl_own_only): the repeated shape is one
        primitive with constant parameters, mirror-symmetric (NodeType.mirror) about the centre
        of its bounds on every repeated axis, that centre on the cell's centre and the bounds
        inside the cell. Then the copy across any cell border is the own copy's mirror image in
        that border, which the point is on the own side of, and so never nearer; the copies
        beyond are farther still. Only where the numbers are in the text: with the uniform block
        an edit that moves the shape off-centre must not change the shader's text."""
        if self.params_mode != "constants" or self.copies != "lazy" or len(loop.body) != 1:
            return False
        t = CATALOG[self.graph.nodes[loop.node].type]
        step = loop.body[0]
        if not t.copies.glsl_own_only or not isinstance(step, program_mod.DistStep) or step.fields \
                or step.point != loop.cell or step.node != self.graph.nodes[loop.node].inputs.get("shape"):
            return False
        mirror = CATALOG[self.graph.nodes[step.node].type].mirror
        period = t.resolve(self.analysis.params[loop.node]).period
        lo, hi = self.node_bounds[step.node]
        for axis, name in enumerate("xyz"):
            if period[axis] == 0.0:
                continue
            half = 0.5 * abs(period[axis])
            if name not in mirror or lo[axis] != -hi[axis] or hi[axis] > half:
                return False
        return True

    def ray_steps(self):
        """DistSteps whose node has a trace and whose distance reaches the result through
        ray-safe combiners only, at the query point itself (no domain operation between)."""
        steps = self.program.steps
        safe = {self.program.result: True}
        consumers = {}
        for s in steps:
            if isinstance(s, program_mod.DistStep) and s.args:
                name = self.graph.nodes[s.node].type
                for a in s.args:
                    consumers.setdefault(a, []).append((name, s.out))
            elif isinstance(s, program_mod.PostStep):
                consumers.setdefault(s.arg, []).append((None, s.out))
            elif isinstance(s, program_mod.Fold):  # a union into the tree's result
                consumers.setdefault(s.arg, []).append(("union", s.best))
        for s in reversed(steps):  # every consumer of a variable comes after its definition
            if isinstance(s, program_mod.Fold) and s.best not in safe:
                # the tree's result, whose consumers all come after the tree
                uses = consumers.get(s.best, [])
                safe[s.best] = bool(uses) and all(n in RAY_SAFE_COMBINERS and safe.get(o, False) for n, o in uses)
            out = None if isinstance(s, program_mod.ValueStep) else getattr(s, "out", None)
            if out is None or out in safe:
                continue
            uses = consumers.get(out, [])
            safe[out] = bool(uses) and all(n in RAY_SAFE_COMBINERS and safe.get(o, False) for n, o in uses)
        return [s for s in steps if isinstance(s, program_mod.DistStep) and not s.args and s.point == 0
                and CATALOG[self.graph.nodes[s.node].type].glsl_trace and safe.get(s.out, False)]

    def body(self, material, ray=()):
        lines, line_nodes = [], []
        ray = {id(s): k for k, s in enumerate(ray)}
        dv = "m" if material else "d"
        dtype = "vec4" if material else "float"

        def emit(steps, indent):
            pad = "    " * indent
            for s in steps:
                t = CATALOG[self.graph.nodes[s.node].type]
                fx = self.field_extra(s)
                scale = self.refs[s.node].get("field_scale") if fx else None
                if isinstance(s, program_mod.ValueStep):
                    kind = dict(t.outputs)[s.output]
                    extra = dict(fx, p=f"p{s.point}", world="p0", cell=f"p{s.cell}" if s.cell >= 0 else "vec3(0.0)")
                    for name in sdf_nodes.fields.implicit_positions(t, self.graph.nodes[s.node]):
                        extra[name] = f"p{s.point}"  # an unlinked Vector of a texture: the point
                    expr = self.fill(self.refs[s.node]["__value_" + s.output], s.node, extra)
                    lines.append(f"{pad}{sdf_nodes.catalog.VALUE_GLSL[kind]} v{s.out} = {expr};")
                elif isinstance(s, program_mod.PointStep):
                    expr = self.fill(t.glsl_point, s.node, dict(fx, p=f"p{s.src}"))
                    lines.append(f"{pad}vec3 p{s.out} = {expr};")
                elif isinstance(s, program_mod.DistStep):
                    if t.role == "primitive" and material and t.glsl_material:
                        expr = self.fill(t.glsl_material, s.node, dict(fx, p=f"p{s.point}"))
                        if scale:
                            expr = f"sdfScaleDistance({expr}, {scale})"
                    elif t.role == "primitive":
                        expr = self.fill(t.glsl, s.node, dict(fx, p=f"p{s.point}"))
                        if scale:
                            expr = f"({expr}) * {scale}"
                        if material:
                            expr = f"vec4({expr}, {fx.get('color') or self.refs[s.node]['color']})"
                        elif id(s) in ray:
                            # Inside march(), until the ray reaches the hit its trace found, the
                            # rest of that hit's distance along the ray is a safe step.
                            k = ray[id(s)]
                            lines.append(f"{pad}float a{s.out} = sdfRayAhead(sdfRayHit{k}, p{s.point});")
                            expr = f"a{s.out} > 0.0 ? a{s.out} : {expr}"
                    else:
                        args = {name: f"{dv}{a}" for name, a in zip(t.inputs, s.args)}
                        args.update(fx)
                        expr = self.fill(t.glsl_material if material else t.glsl, s.node, args)
                        if scale:  # a boolean's size a field drives: its own distance, as a primitive's
                            expr = f"sdfScaleDistance({expr}, {scale})" if material else f"({expr}) * {scale}"
                    lines.append(f"{pad}{dtype} {dv}{s.out} = {expr};")
                elif isinstance(s, program_mod.PostStep):
                    src = f"{dv}{s.arg}.x" if material else f"{dv}{s.arg}"
                    # no post of its own: only the step factor's (a point moved by a field)
                    expr = self.fill(t.glsl_post, s.node, dict(fx, d=src, p=f"p{s.point}")) if t.glsl_post else src
                    if scale:
                        expr = f"({expr}) * {scale}"
                    if scale and "field_reach" in self.refs[s.node]:
                        r = self.refs[s.node]
                        expr = beyond_field_region(f"p{s.point}", r["field_reach"], r["field_radius"], expr)
                    if material:
                        expr = f"vec4({expr}, {dv}{s.arg}.yzw)"
                    lines.append(f"{pad}{dtype} {dv}{s.out} = {expr};")
                elif isinstance(s, program_mod.BoundBlock):
                    r = self.refs[s.node]
                    far = f"vec4(b{s.out}, 0.0, 0.0, 0.0)" if material else f"b{s.out}"
                    lines.append(f"{pad}{dtype} {dv}{s.out};")
                    line_nodes.append((len(lines), s.node))
                    lines.append(f"{pad}float b{s.out} = fBox(p{s.point} - {r['bound_center']}, {r['bound_half']});")
                    lines.append(f"{pad}if (b{s.out} > {r['bound_margin']}) {{")
                    lines.append(f"{pad}    {dv}{s.out} = {far};")
                    lines.append(f"{pad}}} else {{")
                    emit(s.body, indent + 1)
                    lines.append(f"{pad}    {dv}{s.out} = {dv}{s.result};")
                    lines.append(f"{pad}}}")
                    continue
                elif isinstance(s, program_mod.UnionBegin):
                    init = "vec4(1e20, 0.0, 0.0, 0.0)" if material else "1e20"
                    lines.append(f"{pad}{dtype} {dv}{s.out} = {init};")
                elif isinstance(s, program_mod.Fold):
                    a, b = (f"{dv}{s.arg}", f"{dv}{s.best}") if s.first else (f"{dv}{s.best}", f"{dv}{s.arg}")
                    comb = f"mOpUnion({a}, {b})" if material else f"min({a}, {b})"
                    lines.append(f"{pad}{dv}{s.best} = {comb};")
                    continue
                elif isinstance(s, program_mod.Gate):
                    r = self.refs[s.node]
                    best = f"{dv}{s.best}.x" if material else f"{dv}{s.best}"
                    line_nodes.append((len(lines), s.node))
                    lines.append(f"{pad}if (fBox(p{s.point} - {r['bound_center']}, {r['bound_half']}) < {best}) {{")
                    emit(s.body, indent + 1)
                    lines.append(f"{pad}}}")
                    continue
                elif isinstance(s, program_mod.CellLoop) and self.copies == "previous":
                    init = "vec4(1e20, 0.0, 0.0, 0.0)" if material else "1e20"
                    lines.append(f"{pad}{dtype} {dv}{s.out} = {init};")
                    line_nodes.append((len(lines), s.node))
                    prev, i = t.copies.previous, f"i{s.cell}"
                    lines.append(f"{pad}for (int {i} = 0; {i} < {self.fill(prev.glsl_count, s.node, {})}; {i}++) {{")
                    lines.append(f"{pad}    vec3 p{s.cell} = {self.fill(prev.glsl_cell, s.node, {'p': f'p{s.src}', 'i': i})};")
                    self._emit_index(lines, s, pad)
                    emit(s.body, indent + 1)
                    res = f"{dv}{s.result}"
                    comb = f"mOpUnion({dv}{s.out}, {res})" if material else f"min({dv}{s.out}, {res})"
                    lines.append(f"{pad}    {dv}{s.out} = {comb};")
                    lines.append(f"{pad}}}")
                    continue
                elif isinstance(s, program_mod.CellLoop) and self._own_copy_nearest(s):
                    # The own copy is the nearest: it alone, no search. The distance is the one the
                    # search finds, or above it where the search stops at the bound of the copies
                    # past its window (both bounds; the same surfaces).
                    line_nodes.append((len(lines), s.node))
                    own = self.fill(t.copies.glsl_own_only, s.node, {"p": f"p{s.src}"})
                    lines.append(f"{pad}vec3 p{s.cell} = {own};")
                    emit(s.body, indent)
                    lines.append(f"{pad}{dtype} {dv}{s.out} = {dv}{s.result};")
                    continue
                elif isinstance(s, program_mod.CellLoop):
                    # The copies past the candidates bound the result from the start; the own
                    # cell's copy is evaluated first; at the end of each pass the next copy is
                    # picked (nearest box first, while one may be nearer than the best so far;
                    # every candidate in index order with copies="all").
                    beyond = self.fill(t.copies.glsl_beyond, s.node, {"p": f"p{s.src}"})
                    init = f"vec4({beyond}, 0.0, 0.0, 0.0)" if material else beyond
                    lines.append(f"{pad}{dtype} {dv}{s.out} = {init};")
                    line_nodes.append((len(lines), s.node))
                    i, last, q = f"i{s.cell}", f"c{s.cell}", f"p{s.cell}"
                    if self.copies == "lazy":
                        lines.append(f"{pad}vec2 {last} = vec2(-1.0);")
                        lines.append(f"{pad}vec3 {q} = {self.fill(t.copies.glsl_own, s.node, {'p': f'p{s.src}'})};")
                        best = f"{dv}{s.out}.x" if material else f"{dv}{s.out}"
                        nxt = self.fill(t.copies.glsl_next, s.node,
                                        {"p": f"p{s.src}", "best": best, "last": last, "q": q})
                    else:
                        lines.append(f"{pad}vec3 {q};")
                        lines.append(f"{pad}{self.fill(t.copies.glsl_copy, s.node, {'p': f'p{s.src}', 'i': '0', 'q': q})};")
                        nxt = self.fill(t.copies.glsl_copy, s.node, {"p": f"p{s.src}", "i": f"{i} + 1", "q": q})
                    count = self.refs[s.node]["rep_cells"]
                    lines.append(f"{pad}for (int {i} = 0; {i} < int({count}); {i}++) {{")
                    self._emit_index(lines, s, pad)
                    emit(s.body, indent + 1)
                    res = f"{dv}{s.result}"
                    comb = f"mOpUnion({dv}{s.out}, {res})" if material else f"min({dv}{s.out}, {res})"
                    lines.append(f"{pad}    {dv}{s.out} = {comb};")
                    lines.append(f"{pad}    if (!{nxt}) break;")
                    lines.append(f"{pad}}}")
                    continue
                line_nodes.append((len(lines), s.node))

        emit(self.program.steps, 1)
        return lines, line_nodes, f"{dv}{self.program.result}"


def beyond_field_region(p, reach, radius, expr):
    """A scaled distance expr where a field drives a turn (catalog.NodeType.field_region): past
    `reach` of the origin, the distance to the ball of `radius` that holds the shape instead."""
    return f"(length({p}) > {reach} ? length({p}) - {radius} : {expr})"


def structural_refs(P, names):
    """{template name: text} of structural parameters `names` of resolved parameters P: {name}
    the value itself, {Name} the value as part of a camelCase function name (relaxed_cone ->
    RelaxedCone), so hfTrace{Method} names hfTraceRelaxedCone."""
    refs = {}
    for name in names:
        v = str(getattr(P, name))
        refs[name] = v
        refs[name[:1].upper() + name[1:]] = "".join(w.capitalize() for w in v.split("_"))
    return refs


def polylines_function(fname, counts, elem):
    """The GLSL function `vec2 fname(vec2 p)` over a polylines param's pieces (_Generator._polylines):
    counts, the expression of its vec3 (entries, any closed, any open); elem(i), of its i-th vec4."""
    return "\n".join([
        f"vec2 {fname}(vec2 p) {{",
        f"    vec3 n = {counts};",
        "    vec2 best = vec2(3e38);  // least squared distances: to closed segments, to open ones",
        "    bool inside = false;",
        "    int i = 0;",
        "    while (i < int(n.x)) {",
        f"        vec4 box = {elem('i')};",
        f"        vec4 info = {elem('i + 1')};",
        "        int m = int(info.x);",
        "        bool closed = info.y > 0.5;",
        "        i += 2;",
        "        bool near = curveBoxDistance2(p, box) < (closed ? best.x : best.y);",
        "        bool across = closed && p.y >= box.y && p.y <= box.w && p.x <= box.z;",
        "        if (near || across) {",
        "            for (int k = 0; k < m; k++) {",
        f"                vec4 s = {elem('i + k')};",
        "                if (closed && curveCrosses(p, s)) inside = !inside;",
        "                if (near) {",
        "                    float d2 = curveSegmentDistance2(p, s);",
        "                    if (closed) best.x = min(best.x, d2); else best.y = min(best.y, d2);",
        "                }",
        "            }",
        "        }",
        "        i += m;",
        "    }",
        "    return vec2(n.y > 0.5 ? (inside ? -1.0 : 1.0) * sqrt(best.x) : 1e20, n.z > 0.5 ? sqrt(best.y) : 1e20);",
        "}"])


def _bounded_nodes(steps):
    out, stack = set(), [steps]
    while stack:
        for s in stack.pop():
            if isinstance(s, (program_mod.BoundBlock, program_mod.Gate)):
                out.add(s.node)
                stack.append(s.body)
            elif isinstance(s, program_mod.CellLoop):
                stack.append(s.body)
    return out


def generate(graph, root=None, params="block", material=True, bounds=False, copies="lazy"):
    """Compile a valid graph (call graph.check() first for readable errors). bounds: bounding-box
    tests (sdf_nodes.program.BOUNDS): "boxes" wraps expensive inputs of booleans in stand-ins,
    "unions" lets trees of unions skip what is farther than their best so far, True both. copies: how repetitions
    evaluate their copies, "lazy" (nearest box first, while one can be nearer), "all" (every
    candidate: the neighbour-checked reference) or "previous" (as before they were bounds: the
    benchmarks' baseline); see sdf_nodes/repetition.py and sdf_nodes.evaluate.Evaluator."""
    if params not in ("block", "uniforms", "constants"):
        raise ValueError(f"params must be block, uniforms or constants, not {params!r}")
    if copies not in sdf_nodes.evaluate.COPIES:
        raise ValueError(f"copies must be one of {', '.join(sdf_nodes.evaluate.COPIES)}, not {copies!r}")
    gen = _Generator(graph, root, params, bounds, copies)
    parts = []
    if params == "block":
        parts.append(f"layout(std140) uniform {BLOCK_NAME} {{\n    vec4 {BLOCK_ARRAY}[{max(gen.slot, 1)}];\n}};")
    elif params == "uniforms":
        parts.extend(f"uniform {u.glsl_type} {u.name}[{u.length}];" if u.length else f"uniform {u.glsl_type} {u.name};"
                     for u in gen.uniforms)
    elif params == "constants":
        parts.extend(_const_array(u) for u in gen.arrays)
    # Texture data is not a parameter: it is a uniform in every mode, constants included.
    parts.extend(f"uniform {t.glsl_type} {t.name};" for t in gen.textures)
    header = "\n".join(parts)

    ray = gen.ray_steps()
    hooks = _ray_hooks(gen, ray)
    generated = "\n\n".join(gen.functions)
    funcs = [hooks, generated]
    bodies = []
    for mat in ((False, True) if material else (False,)):
        lines, line_nodes, result = gen.body(mat, ray if not mat else ())
        bodies.append((mat, lines, line_nodes, result))
        funcs.append("\n".join(lines))
    used = library.used_in("\n".join(funcs))
    lib = "\n\n".join(library.functions()[n] for n in used)

    out = [header] if header else []
    out.append(_ray_lookups(ray))
    out.append(lib)
    out.append(generated)
    out.append(hooks)
    text = "\n\n".join(x for x in out if x) + "\n\n"
    line_map = {}
    for mat, lines, line_nodes, result in bodies:
        sig = "vec4 mapMaterial(vec3 p0) {" if mat else "float map(vec3 p0) {"
        start = text.count("\n") + 2  # 1-based line of the first body line
        for idx, node_id in line_nodes:
            line_map[start + idx - 1] = node_id
        text += sig + "\n" + "\n".join(lines) + f"\n    return {result};\n}}\n\n"
    return Compiled(text.rstrip() + "\n", gen.uniforms, params, gen.slot, line_map, gen.program.nodes,
                    gen.textures, [s.node for s in ray], generated)


def _const_array(u):
    """A const array of vec4 with u's values, four to a line."""
    rows = [literal("vec4", u.value[4 * k:4 * k + 4]) for k in range(u.length)]
    lines = [", ".join(rows[k:k + 4]) for k in range(0, len(rows), 4)]
    return f"const vec4 {u.name}[{u.length}] = vec4[{u.length}](\n    " + ",\n    ".join(lines) + ");"


def _ray_lookups(ray):
    """Before the library: the counter of the lookups the ray hooks' searches make (heightfield.glsl
    counts them under SDF_RAY_LOOKUPS), which march() adds to its steps so the `steps` view
    and the steps per pixel show what a traversal costs."""
    if not ray:
        return ""
    return "#define SDF_RAY_LOOKUPS 1\nint sdfRayLookups = 0;"


def _ray_hooks(gen, ray):
    """The ray hooks that glsl/render/raymarch.glsl's march() calls when SDF_RAY_HOOKS is defined:
    sdfRayBegin runs each eligible primitive's own search (a heightfield's traversal method)
    along the camera ray once; until sdfRayEnd, map() returns the remaining distance to that
    hit in place of the primitive's bound (a step along this ray that cannot pass it), so a
    heightfield costs the marcher a step or two, while other shapes in front of it still stop
    the ray. Normals, AO and shadows run after sdfRayEnd on the plain bound. Empty when the
    scene has no such primitive, so other scenes' text is unchanged."""
    if not ray:
        return ""
    lines = ["#define SDF_RAY_HOOKS 1", "vec3 sdfRayOrigin;", "vec3 sdfRayDir;", "bool sdfRayOn = false;"]
    lines += [f"float sdfRayHit{k} = 1e20;" for k in range(len(ray))]
    lines.append("void sdfRayBegin(vec3 ro, vec3 rd, float tMax) {")
    lines += ["    sdfRayOrigin = ro;", "    sdfRayDir = rd;", "    sdfRayLookups = 0;"]
    for k, s in enumerate(ray):
        t = CATALOG[gen.graph.nodes[s.node].type]
        expr = gen.fill(t.glsl_trace, s.node, {"ro": "ro", "rd": "rd", "tmax": "tMax"})
        lines.append(f"    sdfRayHit{k} = {expr};")
    lines += ["    sdfRayOn = true;", "}", "void sdfRayEnd() {", "    sdfRayOn = false;", "}",
              "// How far the ray still is from a hit its trace found; <= 0 outside march() and past it.",
              "float sdfRayAhead(float hit, vec3 p) {",
              "    return sdfRayOn ? hit - dot(p - sdfRayOrigin, sdfRayDir) : -1.0;", "}"]
    return "\n".join(lines)
