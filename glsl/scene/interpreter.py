"""The interpreter: one shader that runs any lowered program (sdf_nodes/program.py) from the
uniform block, so a change of the tree's shape (a node added, removed or relinked) needs no
compile. The viewport draws with it at once while the scene's own shader compiles in the
background (glsl/service/server.py), then switches.

The shader (interpreter.glsl) is the same text for every graph: a loop over instructions with a
case per opcode. Each node opcode is a node type's own GLSL template from the catalogue
(`glsl`, `glsl_point`, `glsl_post`, a value node's per output, a repetition's search), for one
choice of its enums (structural parameters), filled with registers for the points and
distances and with frame slots for the parameters: the maths is the compiled shader's, only
how values reach it differs. So the image is the compiled shader's up to the float rounding of
the derived values computed in the shader where a field drives them (as the compiled shader
does then too).

encode() turns a graph into the block's contents: the instructions (registers allocated by
linear scan over the flattened program, loops keeping what crosses them live), then the frames
(each node's parameters in its type's frame layout, the values the code generator computes:
its Uniforms, so both agree by construction). A graph the interpreter cannot run (a node type
that samples textures, more registers or slots than the shader has, a run llvmpipe would cut) gets
Unsupported with the reason; the viewport then compiles as before.

Textures (a heightfield's, a mesh grid's) are uniforms of the variant by slot (texture_name:
the j-th node that samples them), bound by the renderer as the compiled shader's; a Curve's
pieces sit at the end of its frame. Not here: the ray hooks (a heightfield's own search,
codegen._ray_hooks: the interpreter sphere-traces its bound); repetitions search lazily
(copies="lazy"), the viewport's mode.
"""
import functools
import zlib
from array import array
from dataclasses import dataclass

from .._siblings import sdf_nodes
from . import codegen, library

CATALOG = sdf_nodes.catalog.CATALOG
program_mod = sdf_nodes.program

SLOTS = 4096          # the block: 64 KiB, what GL guarantees (GL_MAX_UNIFORM_BLOCK_SIZE >= 16 KiB
                      # only in theory; every driver this runs on has 64 KiB)
REGISTERS = {"p": 24, "d": 32, "v": 24}
LOOPS = 6             # repetitions nested in one another
MAX_RUN = 1 << 15     # instructions one map() call may run (encode() refuses programs that could run more)
# llvmpipe stops any loop after 65535 passes, counting the passes of the loops inside it too
# (gallivm's loop limiter): measured, a repetition searching 630 copies of a window grid
# ended the interpreter's loop after its first instruction. So encode() refuses a program that
# could run more than MAX_RUN instructions or a repetition with more than MAX_COPIES candidates,
# and those scenes compile as before.
MAX_COPIES = 256
LEAF = 4              # cases per switch at the dispatch tree's leaves


class Unsupported(Exception):
    """The interpreter cannot run this graph (why in the message): compile it instead."""


# --- frames -------------------------------------------------------------------------------------

OVERRIDES = 16        # parameters of one step that fields replace (named variables sdfIA0..)


@functools.lru_cache(maxsize=None)
def frame_layout(type_name):
    """{name: (slot in the frame, glsl type)} of a node type: the common entries (its distance
    scale, its bounding box and margin), its numeric parameters, derived values and repetition
    layout, each where the templates' {name} find it."""
    t = CATALOG[type_name]
    entries = [("field_scale", "float"), ("bound_center", "vec3"), ("bound_half", "vec3"), ("bound_margin", "float")]
    if t.field_region is not None:
        entries += [("field_reach", "float"), ("field_radius", "float")]
    entries += [(p.name, p.glsl_type) for p in t.params if not p.structural and not p.array]
    # a polylines param: its counts here, its pieces after the frame's fixed part (array_slot)
    entries += [(p.name + "_counts", "vec3") for p in t.params if p.array]
    entries += [(d.name, d.glsl_type) for d in t.derived]
    if t.copies is not None:
        entries += list(t.copies.uniforms)
    out, k = {}, 0
    for name, gtype in entries:
        out[name] = (k, gtype)
        k += codegen.SLOTS[gtype]
    return out


def frame_size(type_name):
    """The slots of a node type's frame before its polylines' pieces (array_slot)."""
    return max(k + codegen.SLOTS[g] for k, g in frame_layout(type_name).values())


def array_slot(type_name):
    """Where a node's polylines' pieces begin in its frame: after the fixed part. A type has
    at most one polylines param (supported_type)."""
    return frame_size(type_name)


def _polylines_name(type_name, param):
    return f"sdfIPolylines_{type_name}_{param}"


def _polylines_functions(keys):
    """The loop over each polylines param of the node types in keys (codegen.polylines_function,
    reading the current node's frame)."""
    out = {}
    for key in keys:
        if key[0] == "generic":
            continue
        t = CATALOG[key[1]]
        for p in t.params:
            if p.array:
                k = frame_layout(t.name)[p.name + "_counts"][0]
                base = array_slot(t.name)
                name = _polylines_name(t.name, p.name)
                out[name] = codegen.polylines_function(name, f"sdf_params[sdfIB + {k}].xyz",
                                                      lambda i, base=base: f"sdf_params[sdfIB + {base} + {i}]")
    return [out[n] for n in sorted(out)]


def _frame_ref(k, gtype):
    if gtype == "float":
        return f"sdf_params[sdfIB + {k}].x"
    if gtype == "vec3":
        return f"sdf_params[sdfIB + {k}].xyz"
    return f"mat3(sdf_params[sdfIB + {k}].xyz, sdf_params[sdfIB + {k + 1}].xyz, sdf_params[sdfIB + {k + 2}].xyz)"


def _override_ref(j, gtype):
    return f"sdfIA{j}.x" if gtype == "float" else f"sdfIA{j}"


def _overrides_source():
    """The current step's replaced parameters as named variables, and the switch that sets
    one: an array would be indexed by a computed index."""
    lines = [f"vec3 sdfIA{j};" for j in range(OVERRIDES)]
    lines += ["void sdfISet(int j, vec3 v) {", "    switch (j) {"]
    lines += [f"    case {j}: sdfIA{j} = v; break;" for j in range(OVERRIDES)]
    lines += ["    }", "}"]
    return "\n".join(lines)


# --- opcodes ------------------------------------------------------------------------------------
#
# A node opcode's key: (kind, type name, its structural values as sorted items, the output of a
# value node or None, the parameters fields replace (in override order), the derived values
# computed in the shader from them). Its text is made when a program needs it, so only the
# opcodes of the programs an interpreter serves are compiled; its code (the switch's label) is
# a hash of the key, the same in every variant.

def supported_type(t):
    """Why the interpreter cannot run node type t, or None."""
    if sum(p.array for p in t.params) > 1:
        return "it carries more than one list of polylines"
    return None


def _fill(template, refs):
    return codegen._TEMPLATE_FIELD.sub(lambda m: refs[m.group(1)], template)


@functools.lru_cache(maxsize=None)
def _keyed_structural(type_name):
    """The structural parameters that choose a node type's text: those with a list of choices
    that its templates name ({name} or {Name}); all of them where a template is made by code
    (a value node's). A file's path (an image, a mesh grid) chooses none: it is a texture."""
    t = CATALOG[type_name]
    st = [p for p in t.params if p.structural and p.choices]
    texts = [t.glsl, t.glsl_material, t.glsl_point, t.glsl_post] + [d.glsl for d in t.derived]
    if t.copies is not None:
        c = t.copies
        texts += [c.glsl_own, c.glsl_next, c.glsl_beyond, c.glsl_index]
    values = list((t.glsl_value or {}).values())
    if any(callable(v) for v in values):
        return tuple(p.name for p in st)
    texts += values
    named = set(codegen._TEMPLATE_FIELD.findall("\n".join(texts)))
    return tuple(p.name for p in st if p.name in named or p.name[:1].upper() + p.name[1:] in named)


def choice_of(t, P):
    """A node's structural values that its opcodes are keyed by (_keyed_structural)."""
    return tuple(sorted((name, getattr(P, name)) for name in _keyed_structural(t.name)))


def texture_roles(t):
    """(role, GLSL type) of what a node type samples: its samplers, its vec4s of numbers."""
    return [(r, t.sampler_type) for r in t.samplers] + [(r, "vec4") for r in t.texture_uniforms]


def texture_name(j, role):
    """The uniform of texture slot j's role (the j-th node that samples textures)."""
    return f"sdfIT{j}_{role}"


def _refs(t, choice, overrides, following, texture=None):
    """{template name: GLSL} for node type t with `choice` of its structural parameters, the
    `overrides` taken from sdfIA<j> and the `following` derived values computed in place."""
    P = t.resolve(dict(choice))
    refs = {name: _frame_ref(k, g) for name, (k, g) in frame_layout(t.name).items()}
    refs.update(codegen.structural_refs(P, [name for name, _ in choice]))
    for p in t.params:
        if p.array:
            refs[p.name] = _polylines_name(t.name, p.name)
    for role, _ in texture_roles(t):
        refs[role] = texture_name(texture, role)
    layout = frame_layout(t.name)
    for j, name in enumerate(overrides):
        refs[name] = _override_ref(j, layout[name][1])
    for d in t.derived:
        if d.name in following:
            refs[d.name] = _fill(d.glsl, refs)
    return P, refs


VALUE_KINDS = ("float", "vec3", "color")   # sdf_nodes.fields.LINKABLE's kinds
# set_<field's kind>_<parameter's kind>: value register o2 into override o1, converted as
# sdf_nodes.fields.glsl_convert converts a field for the compiled shader; set_point: point
# register o2 (an implicit position).
GENERIC = ("end", *(f"set_{a}_{b}" for a in VALUE_KINDS for b in VALUE_KINDS), "set_point",
           "move", "union_begin", "fold", "fold_first", "gate", "bound")


def _set_text(src, dst):
    value = sdf_nodes.fields.glsl_convert("sdfIV[o2].x" if src == "float" else "sdfIV[o2]", src, dst)
    return f"sdfISet(o1, {f'vec3({value}, 0.0, 0.0)' if dst == 'float' else value});"


def _generic_text(name):
    """(distance case, material case) of a generic opcode."""
    both = {"end": "pc = -1;", "set_point": "sdfISet(o1, sdfIP[o2]);", "move": "sdfID[o1] = sdfID[o2];"}
    if name.startswith("set_") and name != "set_point":
        src, dst = name[4:].split("_")
        both[name] = _set_text(src, dst)
    if name in both:
        return both[name], both[name]
    layout = frame_layout("union")
    bc, bh, bm = (_frame_ref(*layout[n]) for n in ("bound_center", "bound_half", "bound_margin"))
    if name == "union_begin":
        return "sdfID[o1] = 1e20;", "sdfID[o1] = vec4(1e20, 0.0, 0.0, 0.0);"
    if name == "fold":
        return "sdfID[o1] = min(sdfID[o1], sdfID[o2]);", "sdfID[o1] = mOpUnion(sdfID[o1], sdfID[o2]);"
    if name == "fold_first":
        return "sdfID[o1] = min(sdfID[o2], sdfID[o1]);", "sdfID[o1] = mOpUnion(sdfID[o2], sdfID[o1]);"
    if name == "gate":
        gate = f"if (!(fBox(sdfIP[o1] - {bc}, {bh}) < sdfID[o2]{{x}})) pc = o3;"
        return gate.format(x=""), gate.format(x=".x")
    bound = f"float b = fBox(sdfIP[o2] - {bc}, {bh}); if (b > {bm}) {{{{ sdfID[o1] = {{far}}; pc = o3; }}}}"
    return bound.format(far="b"), bound.format(far="vec4(b, 0.0, 0.0, 0.0)")


@functools.lru_cache(maxsize=4096)
def opcode_text(key):
    """(distance case, material case) of an opcode key."""
    if key[0] == "generic":
        return _generic_text(key[1])
    kind, tname, choice, extra, overrides, following = key
    t = CATALOG[tname]
    # extra: a value node's output; for a node that samples textures, its texture slot
    P, refs = _refs(t, choice, overrides, following, extra if texture_roles(t) else None)
    scale = refs["field_scale"]

    def fill(template, **regs):
        return _fill(template, dict(refs, **regs))
    if kind == "value":
        tpl = t.glsl_value[extra]
        tpl = tpl(P) if callable(tpl) else tpl
        expr = fill(tpl, p="sdfIP[o2]", world="sdfIP[0]", cell="(o3 >= 0 ? sdfIP[max(o3, 0)] : vec3(0.0))")
        text = f"sdfIV[o1] = vec3({expr}, 0.0, 0.0);" if dict(t.outputs)[extra] == "float" else f"sdfIV[o1] = {expr};"
        return text, text
    if kind == "distance" and t.role == "primitive":
        d = f"sdfID[o1] = ({fill(t.glsl, p='sdfIP[o2]')}) * {scale};"
        if t.glsl_material:
            m = f"sdfID[o1] = sdfScaleDistance({fill(t.glsl_material, p='sdfIP[o2]')}, {scale});"
        else:
            m = f"sdfID[o1] = vec4(({fill(t.glsl, p='sdfIP[o2]')}) * {scale}, {refs['color']});"
        return d, m
    if kind == "distance":
        args = {n: f"sdfID[o{3 + i}]" for i, n in enumerate(t.inputs)}
        return (f"sdfID[o1] = ({fill(t.glsl, p='sdfIP[o2]', **args)}) * {scale};",
                f"sdfID[o1] = sdfScaleDistance({fill(t.glsl_material, p='sdfIP[o2]', **args)}, {scale});")
    if kind == "point":
        text = f"sdfIP[o1] = {fill(t.glsl_point, p='sdfIP[o2]')};"
        return text, text
    if kind == "post":
        texts = []
        for d in ("sdfID[o3]", "sdfID[o3].x"):
            # no post of its own: only the step factor's (a point a field moves), and beyond a
            # field's region the distance to the ball that holds the shape (codegen's)
            expr = f"({fill(t.glsl_post, p='sdfIP[o2]', d=d) if t.glsl_post else d}) * {scale}"
            if t.field_region is not None:
                expr = codegen.beyond_field_region("sdfIP[o2]", refs["field_reach"], refs["field_radius"], expr)
            texts.append(expr)
        return f"sdfID[o1] = {texts[0]};", f"sdfID[o1] = vec4({texts[1]}, sdfID[o3].yzw);"
    c = t.copies
    if kind == "loop_begin":
        # o1 the result, o2 the point, o3 the copy's point, o4 the loop's depth
        beyond, own = fill(c.glsl_beyond, p="sdfIP[o2]"), fill(c.glsl_own, p="sdfIP[o2]")
        begin = "sdfIC[o4] = vec2(-1.0); sdfIP[o3] = {own}; sdfIL[o4] = 0; sdfID[o1] = {far};"
        return begin.format(own=own, far=beyond), begin.format(own=own, far=f"vec4({beyond}, 0.0, 0.0, 0.0)")
    if kind == "loop_index":
        # o1 the index variable, o2 the point, o3 the copy's point
        text = f"sdfIP[o1] = {fill(c.glsl_index, p='sdfIP[o2]', q='sdfIP[o3]')};"
        return text, text
    # loop_end: o1 result, o2 point, o3 copy's point, o4 depth, o5 the body's distance, o6 the body
    texts = []
    for mat in (False, True):
        best = "sdfID[o1].x" if mat else "sdfID[o1]"
        nxt = fill(c.glsl_next, p="sdfIP[o2]", best=best, last="sdfIC[o4]", q="sdfIP[o3]")
        comb = "mOpUnion(sdfID[o1], sdfID[o5])" if mat else "min(sdfID[o1], sdfID[o5])"
        texts.append(f"sdfID[o1] = {comb}; bool more = {nxt}; sdfIL[o4]++; "
                     f"if (more && float(sdfIL[o4]) < {refs['rep_cells']}) pc = o6;")
    return tuple(texts)


GENERIC_CODES = {name: i + 1 for i, name in enumerate(GENERIC)}


def opcode(key):
    """The switch label of an opcode key: the generic ones' place in GENERIC, a node opcode's
    a hash of its key below 2^24 (exact in the float the block stores it as)."""
    if key[0] == "generic":
        return GENERIC_CODES[key[1]]
    return 1000 + zlib.crc32(repr(key).encode()) % ((1 << 24) - 1000)


@functools.lru_cache(maxsize=64)
def source(keys):
    """The interpreter's GLSL (without #version) with the generic opcodes and those of `keys`
    (a frozenset of opcode keys). A program runs on any variant that has its opcodes."""
    ops = sorted({opcode(k): k for k in keys if k[0] != "generic"}.items())
    if len(ops) != len({k for k in keys if k[0] != "generic"}):
        raise Unsupported("two opcodes' codes collide")
    ops = [(GENERIC_CODES[n], ("generic", n)) for n in GENERIC] + ops

    def dispatch(items, material, pad="        "):
        if len(items) <= LEAF:
            cases = [f"{pad}case {code}: {{ {opcode_text(key)[1 if material else 0]} }} break;" for code, key in items]
            return "\n".join([f"{pad}switch (op) {{", *cases, f"{pad}}}"])
        mid = len(items) // 2
        return "\n".join([f"{pad}if (op < {items[mid][0]}) {{", dispatch(items[:mid], material, pad + "    "),
                          f"{pad}}} else {{", dispatch(items[mid:], material, pad + "    "), f"{pad}}}"])
    text_d, text_m = dispatch(ops, False), dispatch(ops, True)
    declared = {}
    for key in keys:
        if key[0] != "generic" and texture_roles(CATALOG[key[1]]):
            for role, gtype in texture_roles(CATALOG[key[1]]):
                declared[texture_name(key[3], role)] = f"uniform {gtype} {texture_name(key[3], role)};"
    helpers = "\n\n".join([*(declared[n] for n in sorted(declared)), *_polylines_functions(keys)])
    lib = "\n\n".join(library.functions()[n] for n in library.used_in("\n".join((text_d, text_m, helpers))))
    lib = "\n\n".join(x for x in (lib, helpers) if x)
    defines = [f"#define SDF_I_SLOTS {SLOTS}",
               f"#define SDF_I_POINTS {REGISTERS['p']}", f"#define SDF_I_DISTANCES {REGISTERS['d']}",
               f"#define SDF_I_VALUES {REGISTERS['v']}", f"#define SDF_I_LOOPS {LOOPS}",
               f"#define SDF_I_MAX_RUN {MAX_RUN}"]
    body = library.read("scene/interpreter.glsl")
    a, b = body.index("// @FUNCTION\n"), body.index("// @END\n")
    function = body[a + len("// @FUNCTION\n"):b]
    functions = "\n".join(function.replace("@TYPE@", t).replace("@NAME@", n).replace("@FAR@", far)
                           .replace("@DISPATCH@", d) for t, n, far, d in (
        ("float", "map", "1e20", text_d), ("vec4", "mapMaterial", "vec4(1e20, 0.0, 0.0, 0.0)", text_m)))
    body = (body[:a] + functions + body[b + len("// @END\n"):]).replace("@OVERRIDES@", _overrides_source())
    body = body.replace("@LIBRARY@", lib)
    return "\n".join(defines) + "\n" + body


# --- programs -----------------------------------------------------------------------------------

@dataclass
class Encoded:
    keys: frozenset        # the opcodes the program uses
    data: array            # the uniform block: instructions, then frames (float32, 4 per slot)
    slots: int             # slots used
    nodes: list            # node ids in index order (codegen's)
    registers: dict        # registers used per file
    textures: list         # codegen.TextureSlot per texture the program samples (its texture_name)


class _Emitter:
    """Flattens a lowered program into instructions whose operands are still variables
    (("p", n), ("d", n), ("v", n)), labels, frames or integers; encode() allocates and resolves them."""

    def __init__(self, gen):
        self.gen, self.graph = gen, gen.graph
        self.code = []          # [key, operands]
        self.loops = []         # (first instruction of a repetition's body, its loop_end)
        self.labels = {}
        self.keys = set()
        self.depth = 0
        self.texture_slots = {}   # node id -> its texture slot (texture_name)

    def op(self, key, *operands, frame=None):
        """An instruction: opcode key, operands, and the node whose frame it reads (None: none)."""
        if key[0] != "generic":
            try:
                opcode_text(key)
            except (KeyError, AttributeError, TypeError) as e:
                raise Unsupported(f"no interpreter code for {key[0]} of {key[1]} ({e})") from None
            self.keys.add(key)
        self.code.append([key, list(operands), frame])
        return len(self.code) - 1

    def label(self):
        name = len(self.labels)
        self.labels[name] = None
        return name

    def place(self, name):
        self.labels[name] = len(self.code)

    def node_step(self, s, kind, extra, *operands, scaled=False):
        """A node's step: its frame, the fields that replace its parameters, then its opcode."""
        node = self.graph.nodes[s.node]
        t = CATALOG[node.type]
        P = t.resolve(self.gen.analysis.params[s.node])
        choice = choice_of(t, P)
        overrides = []
        for name, (var, src, dst) in sorted((getattr(s, "fields", None) or {}).items()):
            self.op(("generic", f"set_{src}_{dst}"), len(overrides), ("v", var))
            overrides.append(name)
        if isinstance(s, program_mod.ValueStep):
            for name in sdf_nodes.fields.implicit_positions(t, node):
                self.op(("generic", "set_point"), len(overrides), ("p", s.point))
                overrides.append(name)
        if len(overrides) > OVERRIDES:
            raise Unsupported(f"a step of {t.name} has more than {OVERRIDES} parameters driven by fields")
        following = tuple(d.name for d in self.gen.following.get(s.node, ()))
        return self.op((kind, t.name, choice, extra, tuple(overrides), following), *operands, frame=(s.node, scaled))

    def emit(self, steps):
        for s in steps:
            t = CATALOG[self.graph.nodes[s.node].type]
            scaled = bool(getattr(s, "fields", None)) and self.gen.analysis.step_factor(s.node) is not None
            if isinstance(s, program_mod.ValueStep):
                cell = ("p", s.cell) if s.cell >= 0 else -1
                self.node_step(s, "value", s.output, ("v", s.out), ("p", s.point), cell)
            elif isinstance(s, program_mod.PointStep):
                self.node_step(s, "point", None, ("p", s.out), ("p", s.src))
            elif isinstance(s, program_mod.DistStep):
                if len(s.args) > 4:
                    raise Unsupported(f"{t.name} has more than four inputs")
                texture = None
                if texture_roles(t):
                    texture = self.texture_slots.setdefault(s.node, len(self.texture_slots))
                self.node_step(s, "distance", texture, ("d", s.out), ("p", s.point), *[("d", a) for a in s.args],
                               scaled=scaled)
            elif isinstance(s, program_mod.PostStep):
                self.node_step(s, "post", None, ("d", s.out), ("p", s.point), ("d", s.arg), scaled=scaled)
            elif isinstance(s, program_mod.UnionBegin):
                self.op(("generic", "union_begin"), ("d", s.out))
            elif isinstance(s, program_mod.Fold):
                self.op(("generic", "fold_first" if s.first else "fold"), ("d", s.best), ("d", s.arg))
            elif isinstance(s, program_mod.Gate):
                end = self.label()
                self.op(("generic", "gate"), ("p", s.point), ("d", s.best), ("label", end), frame=(s.node, False))
                self.emit(s.body)
                self.place(end)
            elif isinstance(s, program_mod.BoundBlock):
                end = self.label()
                self.op(("generic", "bound"), ("d", s.out), ("p", s.point), ("label", end), frame=(s.node, False))
                self.emit(s.body)
                self.op(("generic", "move"), ("d", s.out), ("d", s.result))
                self.place(end)
            elif isinstance(s, program_mod.CellLoop):
                if self.depth >= LOOPS:
                    raise Unsupported(f"repetitions nested deeper than {LOOPS}")
                body = self.label()
                self.node_step(s, "loop_begin", None, ("d", s.out), ("p", s.src), ("p", s.cell), self.depth)
                self.place(body)
                first = len(self.code)
                if self.gen._reads_cell(s):
                    self.node_step(s, "loop_index", None, ("p", s.index), ("p", s.src), ("p", s.cell))
                self.depth += 1
                self.emit(s.body)
                self.depth -= 1
                end = self.node_step(s, "loop_end", None, ("d", s.out), ("p", s.src), ("p", s.cell),
                                     self.depth, ("d", s.result), ("label", body))
                self.loops.append((first, end))
            else:
                raise Unsupported(f"the interpreter does not know {type(s).__name__}")


def _allocate(code, loops):
    """Registers for the variables, by linear scan: a variable holds its register from its first
    appearance to its last, and through the end of every loop it is live into (a value made
    before a repetition's body and read in it is read again on the next pass). Variables of
    one file never share a register with one live at the same instruction."""
    span = {}
    for i, (_, operands, _) in enumerate(code):
        for o in operands:
            if isinstance(o, tuple) and o[0] in REGISTERS:
                lo, hi = span.get(o, (i, i))
                span[o] = (min(lo, i), max(hi, i))
    changed = True
    while changed:
        changed = False
        for first, end in loops:
            for v, (lo, hi) in span.items():
                if lo < first <= hi < end:
                    span[v] = (lo, end)
                    changed = True
    regs, used = {("p", 0): 0}, {}
    for kind in REGISTERS:
        free = list(range(1 if kind == "p" else 0, REGISTERS[kind]))
        active = []  # (end, register)
        for v, (lo, hi) in sorted(((v, s) for v, s in span.items() if v[0] == kind and v != ("p", 0)),
                                  key=lambda item: item[1]):
            for e, r in [a for a in active if a[0] < lo]:
                active.remove((e, r))
                free.append(r)
            if not free:
                raise Unsupported(f"the program needs more than {REGISTERS[kind]} {kind} registers at once")
            free.sort()
            r = free.pop(0)
            regs[v] = r
            active.append((hi, r))
        used[kind] = max([r + 1 for v, r in regs.items() if v[0] == kind] or [0])
    return regs, used, span


def _longest_run(steps, rep_cells):
    """An upper bound on the instructions one map() call runs: each step's few, a repetition's
    body once per candidate copy."""
    n = 0
    for s in steps:
        body = getattr(s, "body", None)
        inner = _longest_run(body, rep_cells) if body else 0
        if isinstance(s, program_mod.CellLoop):
            n += 3 + int(rep_cells.get(s.node, 1)) * (inner + 3)
        else:
            n += 3 + len(getattr(s, "fields", None) or ()) + inner   # a step, its fields, its gate or bound
    return n + 1


def encode(graph, root=None, bounds=False):
    """The block's contents for graph (checked), or Unsupported."""
    gen = codegen._Generator(graph, root, "block", bounds, "lazy")
    for n in gen.program.nodes:
        why = supported_type(CATALOG[graph.nodes[n].type])
        if why:
            raise Unsupported(f"node '{n}' ({graph.nodes[n].type}): {why}")
    values = {}   # node id -> {param: Uniform}: the numbers the code generator computed
    for u in gen.uniforms:
        values.setdefault(u.node, {})[u.param] = u
    rep_cells = {n: v["rep_cells"].value[0] for n, v in values.items() if "rep_cells" in v}
    for n, cells in rep_cells.items():
        if cells > MAX_COPIES:
            raise Unsupported(f"node '{n}' searches {int(cells)} copies, more than the interpreter's {MAX_COPIES}")
    em = _Emitter(gen)
    em.emit(gen.program.steps)
    run = _longest_run(gen.program.steps, rep_cells)
    if run > MAX_RUN:
        raise Unsupported(f"the program could run {run} instructions per point, more than the interpreter's {MAX_RUN}")
    em.op(("generic", "end"), ("d", gen.program.result))
    regs, used, _ = _allocate(em.code, em.loops)
    # frames after the code, each node's values as the code generator computed them
    code_slots = 2 * len(em.code)
    frames, slot = {}, code_slots
    for _, _, frame in em.code:
        if frame is not None and frame not in frames:
            frames[frame] = slot
            slot += frame_size(graph.nodes[frame[0]].type) + sum(
                u.length for u in values.get(frame[0], {}).values() if u.length)
    if slot > SLOTS:
        raise Unsupported(f"the program and its numbers need {slot} of the interpreter's {SLOTS} slots")
    data = array("f", bytes(16 * SLOTS))
    for i, (op_key, operands, frame) in enumerate(em.code):
        words = [float(opcode(op_key))]
        for o in operands:
            if isinstance(o, tuple) and o[0] in REGISTERS:
                words.append(float(regs[o]))
            elif isinstance(o, tuple) and o[0] == "label":
                words.append(float(2 * em.labels[o[1]]))
            else:
                words.append(float(o))
        words += [0.0] * (7 - len(words))
        words.append(float(frames[frame]) if frame is not None else 0.0)
        data[8 * i:8 * i + 8] = array("f", words)
    for (node_id, scaled), base in frames.items():
        layout = frame_layout(graph.nodes[node_id].type)
        mine = values.get(node_id, {})
        for u in mine.values():
            if u.length:  # the polylines' pieces
                at = 4 * (base + array_slot(graph.nodes[node_id].type))
                data[at:at + len(u.value)] = array("f", u.value)
        for name, (k, gtype) in layout.items():
            u = mine.get(name)
            if name in ("field_scale", "field_reach", "field_radius") and not (u is not None and scaled):
                # unscaled steps: what the compiled code is without the factor
                vals = {"field_scale": (1.0,), "field_reach": (1e30,), "field_radius": (0.0,)}[name]
            elif u is None:
                continue
            else:
                vals = u.value
            at = 4 * (base + k)
            if gtype == "mat3":
                for col in range(3):
                    data[at + 4 * col:at + 4 * col + 3] = array("f", vals[3 * col:3 * col + 3])
            else:
                data[at:at + len(vals)] = array("f", vals)
    textures = [codegen.TextureSlot(texture_name(j, role), node_id, role, gtype)
                for node_id, j in em.texture_slots.items()
                for role, gtype in texture_roles(CATALOG[graph.nodes[node_id].type])]
    return Encoded(frozenset(em.keys), data, slot, gen.program.nodes, used, textures)


def generate(graph, root=None, bounds=False, keys=frozenset()):
    """A codegen.Compiled for the renderer: the interpreter's source with the program's
    opcodes and `keys` (what the interpreter compiled already has, so an edit that uses no
    other opcode finds it compiled), its block the encoded program."""
    enc = encode(graph, root, bounds)
    source_keys = frozenset(keys) | enc.keys
    block = codegen.Uniform("program", "vec4", tuple(enc.data), None, "program", 0)
    return codegen.Compiled(source(source_keys), [block], "interpreted", SLOTS, {}, enc.nodes, enc.textures), enc


# Node types whose opcodes every interpreter variant the viewport prepares carries, so adding one
# of them to any tree draws at once: the shapes, sharp and smooth booleans and moves that a
# tree is most often edited with. Each one makes the variant's background compile longer
# (bench/interpreter.py measures it), so the list stays short.
VOCABULARY = ("sphere", "box", "round_box", "cylinder", "capsule", "torus", "plane",
              "union", "subtraction", "intersection", "smooth_union", "smooth_subtraction",
              "smooth_intersection", "translate", "rotate", "scale", "mirror")


@functools.lru_cache(maxsize=1)
def vocabulary():
    """The opcode keys of VOCABULARY's types: every step they can be, with their parameters
    typed in (no field), their enums at their defaults."""
    keys = set()
    for name in VOCABULARY:
        t = CATALOG[name]
        choice = choice_of(t, t.resolve({}))
        kinds = {"primitive": ("distance",), "combine": ("distance",)}.get(t.role, ())
        if t.role == "domain":
            kinds = tuple(k for k, has in (("point", t.glsl_point), ("post", t.glsl_post)) if has)
        for kind in kinds:
            keys.add((kind, name, choice, None, (), ()))
    return frozenset(keys)
