"""The node catalogue: every node type is declared here once, as data.

A declaration names the type, its inputs and parameters (kind, default, valid range), whether
its distance is exact, a bound or an approximation, a one-line doc, its Python reference
evaluation and its GLSL templates. The validator, the CPU evaluator, the GLSL generator, the
Blender nodes and docs/nodes.md are all derived from these declarations.

Roles:
  primitive  distance(p, P) -> d; GLSL `glsl` template with {p} and {param}s. Its colour is its
             `color` param, unless it declares material(p, P) -> (d, colour) and a
             `glsl_material` template returning vec4(distance, rgb) (a shape of several colours).
  combine    distance(a, b, P) -> d and material((da, ca), (db, cb), P) -> (d, c);
             GLSL `glsl` (floats) and `glsl_material` (vec4: distance, rgb) templates.
  domain     one input `shape`: point(p, P) -> q moves the query point into the child's space,
             post(d, p, P) -> d corrects the child's distance; either may be absent.
             A repetition declares `copies` instead (a Copies): the child stands for the union
             of its copies, evaluated nearest bounding box first (sdf_nodes/repetition.py).

Dimensions: a node's output is a 3D shape (dims 3) or a 2D profile (dims 2): a distance in
the XY plane, which the node reads from p.xy and which only Extrude and Revolve (input_dims 2)
turn into a shape. A combine node has dims None: its output has its inputs' dims, and both
must agree (so booleans and edge profiles work on profiles too). Validation (sdf_nodes.graph)
names the node where a link joins the two kinds.
"""
from dataclasses import dataclass
import math
import re
from types import SimpleNamespace
from typing import Callable, Optional

from .polylines import Polylines

# Parameter kinds, with the GLSL type of the uniform that carries them. Kinds mapped to None
# are structural: their value is part of the shader text (an enum picks a function).
KIND_GLSL = {
    "float": "float",
    "int": "float",
    "bool": "float",
    "vec3": "vec3",
    "color": "vec3",
    "int3": "vec3",
    "bool3": "vec3",
    "enum": None,
    "path": None,
    # Outlines of any number of points (sdf_nodes/polylines.py): an array in GLSL, not a
    # uniform of its own (glsl/scene/codegen.py writes it and the function that reads it).
    "polylines": None,
}
# Kinds whose value is an array of numbers on the GPU rather than a uniform or shader text.
ARRAY_KINDS = ("polylines",)

EXACTNESS = ("exact", "bound", "approx")
CATEGORIES = ("Primitives", "Booleans", "Domain", "Modifiers", "Building", "Heightfield", "Profiles", "Mesh", "Field")
# Parameter kinds that are input sockets: linkable to a value node's output (sdf_nodes/fields.py),
# with the kind of value they take. Enums, paths, booleans stay properties.
LINKABLE = {"float": "float", "int": "float", "vec3": "vec3", "color": "color", "int3": "vec3"}
# The kinds a value node's output can be, with their GLSL type.
VALUE_GLSL = {"float": "float", "vec3": "vec3", "color": "vec3"}
UNBOUNDED = float("inf")


@dataclass(frozen=True)
class Param:
    name: str
    kind: str
    default: object
    min: Optional[float] = None
    max: Optional[float] = None
    choices: tuple = ()
    doc: str = ""
    # Blender property subtype hint: "DISTANCE", "ANGLE", "FACTOR", "COLOR_GAMMA", "XYZ", "NONE".
    subtype: str = "NONE"
    # How much the node's distance can change per unit change of this parameter (its Lipschitz
    # constant in the parameter; for a vec3, in the Euclidean norm): declared where a field that
    # varies over space may drive it. The code generator scales the distance by
    # 1 / (1 + sum of sensitivity x the field's Lipschitz bound), so it stays a bound.
    sensitivity: Optional[float] = None
    # Where none is declared: why (said on the node when a field that varies over space drives it)
    no_field: str = ""
    # False: never an input socket (a value the add-on fills in, as Object Info's from its object)
    link: bool = True
    # "position": unlinked, the value is the point evaluated, in the space of the node the value
    # node feeds (Blender's implicit Position of a texture's Vector socket); the socket shows no
    # value then, and `default` is never used.
    implicit: str = ""

    @property
    def linkable(self):
        return self.link and self.kind in LINKABLE

    @property
    def glsl_type(self):
        return KIND_GLSL[self.kind]

    @property
    def structural(self):
        return KIND_GLSL[self.kind] is None and self.kind not in ARRAY_KINDS

    @property
    def array(self):
        return self.kind in ARRAY_KINDS


@dataclass(frozen=True)
class Derived:
    """A uniform computed from the parameters (an inverse matrix, a normalised vector), so the
    shader does not redo per-pixel what the CPU can do once per edit."""
    name: str
    glsl_type: str  # "float", "vec3", "mat3"
    compute: Callable
    # The same value as a GLSL expression of the node's parameters ({param} refs), for where a
    # parameter it reads is a field (a Cell's value per copy): there the shader computes it per
    # point from the field's value, and the CPU evaluator recomputes `compute` likewise. Empty:
    # the value stays the uniform computed from the node's own numbers.
    glsl: str = ""

    @property
    def uses(self):
        """The parameters the GLSL expression reads."""
        return tuple(re.findall(r"\{(\w+)\}", self.glsl))


@dataclass(frozen=True)
class Previous:
    """The evaluation a repetition had before Copies (the "previous" mode): the smallest of
    the child's distances at points(p, P), in GLSL a loop of `glsl_count` over `glsl_cell`
    with {i}. Not a bound for every shape: kept as the benchmarks' baseline and the tests' foil."""
    points: Callable
    glsl_cell: str
    glsl_count: str = "1"


@dataclass(frozen=True)
class Copies:
    """A repetition's copies of its shape (sdf_nodes/repetition.py): the result is the smallest
    of `beyond` and the shape's distance at the candidate copies, taken nearest bounding box
    first while that box is nearer than the best so far."""
    # (P, the shape's bounds) -> {name: value}: the numbers both evaluators use. They become
    # uniforms, so an edit that moves the shape or its box never changes the shader's text.
    layout: Callable
    uniforms: tuple          # ((name, glsl_type), ...) of layout entries; "rep_cells" is the loop's length
    # (p, layout) -> (beyond, [(box distance, index, point in the copy's frame), ...])
    candidates: Callable
    glsl_own: str            # vec3: {p} in the frame of its own cell's copy, evaluated first
    glsl_next: str           # bool: the next copy after {last} nearer than {best}, its point in {q}
    glsl_beyond: str         # float: no copy outside the candidates is nearer ({p})
    glsl_copy: str           # bool: candidate {i} in index order exists, its point in {q} ("all" mode)
    previous: Optional[Previous] = None
    # (p, q, layout) -> the integer index (as floats) of the copy whose frame q is p in: what a
    # Cell node inside reads. Worked out from p and q alone, so every mode (lazy, all,
    # previous) gets it the same way; glsl_index is its twin ({p}, {q} and the layout's uniforms).
    index: Optional[Callable] = None
    glsl_index: str = "vec3(0.0)"
    # vec3: {p} in the frame of its own cell's copy, where that copy is provably the nearest (a
    # shape mirror-symmetric about its cell's centre and inside its cell: NodeType.mirror); ""
    # where the node has no such case. The folded shader evaluates that copy alone (codegen).
    glsl_own_only: str = ""


@dataclass(frozen=True)
class NodeType:
    name: str
    label: str
    category: str
    role: str
    doc: str
    exactness: str
    params: tuple = ()
    inputs: tuple = ()
    derived: tuple = ()
    # Python reference
    distance: Optional[Callable] = None
    material: Optional[Callable] = None
    point: Optional[Callable] = None
    copies: Optional[Copies] = None
    post: Optional[Callable] = None
    bounds: Optional[Callable] = None
    # GLSL templates
    glsl: str = ""
    glsl_material: str = ""
    glsl_point: str = ""
    glsl_post: str = ""
    # A texture the node samples, named by one of its structural params (heightfields).
    texture_param: str = ""
    # Its GLSL side: sampler2D uniforms and vec4 uniforms of numbers taken from the texture's
    # content (not from params), each a {name} in the templates; glsl/heightfield/textures.py fills them.
    samplers: tuple = ()
    texture_uniforms: tuple = ()
    # The GLSL type of the samplers ("sampler3D": a mesh grid), and the hooks that give the
    # CPU evaluator the node's data (attach(P, graph, node_id)) and check its file before
    # anything is read (file_message(value, base_dir) -> message or None); None: a heightfield's.
    sampler_type: str = "sampler2D"
    attach: Optional[Callable] = None
    file_message: Optional[Callable] = None
    # A primitive that can search a ray for its own surface (a heightfield's traversal): a GLSL
    # expression of {ro}, {rd}, {tmax} giving a t before which the ray does not touch it. The
    # marcher calls it once per camera ray (glsl/scene/codegen.py, ray hooks).
    glsl_trace: str = ""
    # Messages about the resolved parameters as a whole (a zero normal, a period of all zeros).
    check: Optional[Callable] = None
    # Rough cost of evaluating the node itself, in box evaluations: the generator wraps
    # expensive subtrees in a bounding-box test (sdf_nodes.program) by the sum of these.
    cost: int = 1
    # True when no parameter values give the shape finite bounds (a plane, infinite repetition).
    unbounded: bool = False
    # The axes ("xy", "xyz") across which the shape is mirror-symmetric about the centre of its
    # bounds, whatever its parameters: a repetition of it, centred in its cells and inside them,
    # needs no neighbour (glsl/scene/codegen.py, folded shaders).
    mirror: str = ""
    # Inputs whose distance the node negates (subtraction's cutter): far from their bounds they
    # may be left out, but not replaced by the smaller distance to the bounds.
    negated_inputs: tuple = ()
    # What the output is (3: a shape, 2: a profile in the XY plane; None: as its inputs, the
    # combine nodes), and what a domain node's `shape` input must be.
    dims: Optional[int] = 3
    input_dims: int = 3
    # Value nodes (role "value", sdf_nodes/nodes/fields.py): their outputs ((name, kind), ...),
    # value(P, ctx) -> {output: value} (ctx: .p the point in the space of the node fed, .world
    # the query point, .frame, .fps, .seconds), GLSL expressions per output (templates of the
    # params, {p} and {world}; a callable of P where an enum picks the text), whether the value
    # depends on the point (else it is folded on the CPU into the uniform of whatever it feeds),
    # and interval(P, I) -> {output: (lo, hi, L)}: the range and Lipschitz bound of each output
    # given those of the params (I[name]; lo and hi tuples for vectors).
    outputs: tuple = ()
    value: Optional[Callable] = None
    glsl_value: Optional[dict] = None
    varying: bool = False
    interval: Optional[Callable] = None
    # (P, I, children) -> bounds, for a node whose parameters a field drives (I as for interval):
    # without it such a node is unbounded.
    field_bounds: Optional[Callable] = None
    # (P, I, children's bounds) -> {"reach": .., "radius": .., other numbers}, or a string saying
    # why there is none (said on the node), for a domain node whose fields' bound holds only near
    # its shape (Rotate: a turn moves a point by its distance from the origin times the angle):
    # within `reach` of the origin the distance is divided by the step factor, whose
    # sensitivities read the dict's numbers as attributes of P; beyond it, the distance to the
    # ball of `radius` about the origin, which holds the shape for every value of the fields.
    field_region: Optional[Callable] = None
    # P -> the least ratio, outside the node's bounds, of its distance to the true distance of
    # its shape, for a node that shortens it by a known factor whatever its input (Transform's
    # non-uniform scale: the smallest factor over the largest). Unset: it never shortens it, or
    # ("approx") cannot say. Rays stop by the bounds only as far as this says (Graph.occluders).
    shortening: Optional[Callable] = None

    def param(self, name):
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def param_names(self):
        return tuple(p.name for p in self.params)

    def resolve(self, given):
        """Parameters with defaults filled in and derived values added, as attributes.
        Magnitudes below FLUSH become 0, as they do in the GPU's float32, so the reference
        evaluator and the shader see the same shape."""
        values = {}
        for p in self.params:
            v = given.get(p.name, p.default)
            if p.kind in ("vec3", "color", "int3"):
                v = tuple(_flush(float(x)) for x in v)
            elif p.kind == "bool3":
                v = tuple(float(x) for x in v)
            elif p.kind == "float":
                v = _flush(float(v))
            elif p.kind == "polylines":
                v = Polylines(v)
            values[p.name] = v
        ns = SimpleNamespace(**values)
        for d in self.derived:
            setattr(ns, d.name, d.compute(ns))
        return ns


FLUSH = 1e-30


def _flush(x):
    return 0.0 if abs(x) < FLUSH else x


CATALOG: dict = {}

# A primitive's colour is its material: carried through booleans to the shading.
COLOR = Param("color", "color", (0.6, 0.6, 0.6), 0.0, None, doc="base colour (scene-linear)", subtype="COLOR")


def declare(**kw):
    kw = {k: v for k, v in kw.items() if v is not None}
    t = NodeType(**kw)
    assert t.name not in CATALOG, t.name
    assert t.category in CATEGORIES, t.category
    assert t.exactness in EXACTNESS, t.exactness
    assert t.role in ("primitive", "combine", "domain", "value"), t.role
    CATALOG[t.name] = t
    return t


def primitive(name, label, doc, exactness, params, distance, glsl, bounds, derived=(),
              category="Primitives", check=None, material=None, glsl_material="", cost=None,
              unbounded=None, field_bounds=None, mirror=None, shortening=None):
    assert (material is None) == (not glsl_material), name  # both twins or neither
    return declare(name=name, label=label, category=category, role="primitive", doc=doc,
                   exactness=exactness, params=tuple(params) + (COLOR,), distance=distance,
                   glsl=glsl, bounds=bounds, derived=tuple(derived), check=check,
                   material=material, glsl_material=glsl_material, cost=cost, unbounded=unbounded,
                   field_bounds=field_bounds, mirror=mirror, shortening=shortening)


def profile(name, label, doc, exactness, params, distance, glsl, bounds, check=None, cost=None):
    """A 2D profile: distance(p, P) from p[0], p[1]; bounds in the plane (z from 0 to 0: Extrude
    and Revolve evaluate their profile at z = 0)."""
    return declare(name=name, label=label, category="Profiles", role="primitive", doc=doc,
                   exactness=exactness, params=tuple(params) + (COLOR,), distance=distance,
                   glsl=glsl, bounds=bounds, check=check, dims=2, cost=cost)


def combine(name, label, doc, exactness, params, distance, material, glsl, glsl_material, bounds,
            category="Booleans", negated_inputs=None, field_bounds=None):
    return declare(name=name, label=label, category=category, role="combine", doc=doc,
                   exactness=exactness, params=tuple(params), inputs=("a", "b"),
                   distance=distance, material=material, glsl=glsl, glsl_material=glsl_material,
                   bounds=bounds, negated_inputs=negated_inputs, dims=None, field_bounds=field_bounds)


def domain(name, label, doc, exactness, params, bounds, point=None, post=None, glsl_point="",
           glsl_post="", derived=(), copies=None, category="Domain", check=None, unbounded=None,
           input_dims=None, dims=None, field_bounds=None, field_region=None, shortening=None):
    return declare(name=name, label=label, category=category, role="domain", doc=doc,
                   exactness=exactness, params=tuple(params), inputs=("shape",), point=point,
                   post=post, glsl_point=glsl_point, glsl_post=glsl_post, derived=tuple(derived),
                   copies=copies, bounds=bounds, check=check, unbounded=unbounded,
                   input_dims=input_dims, dims=dims, field_bounds=field_bounds, field_region=field_region,
                   shortening=shortening)


def value_node(name, label, doc, params, outputs, value, glsl_value, interval=None, varying=False):
    """A value node: no shape, outputs of numbers (a field where it depends on the point)."""
    return declare(name=name, label=label, category="Field", role="value", doc=doc, exactness="exact",
                   params=tuple(params), outputs=tuple(outputs), value=value, glsl_value=dict(glsl_value),
                   interval=interval, varying=varying, dims=None,
                   bounds=lambda P, c: ((-UNBOUNDED,) * 3, (UNBOUNDED,) * 3))


def centered_bounds(center, half):
    return (tuple(c - h for c, h in zip(center, half)), tuple(c + h for c, h in zip(center, half)))


def finite(x):
    return not (math.isinf(x) or math.isnan(x))
