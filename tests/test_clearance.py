"""Rays that leave the scene stop (glsl/render/raymarch.glsl, clearance): the sphere tracer is
told boxes that hold every surface (Graph.occluders, renderer.occluder_uniforms), and a camera
ray or a shadow feeler that moves away from all of them ends there instead of running its
steps to the far limit.

What must hold: the boxes hold the surfaces (each part of the output is in one); clearance()
never claims more than the boxes give (at every later point of the ray the scaled distance to
the nearest box is at least the ratio it returns times t', and above the hit line); and the
pictures are the ones the full rays give (every demo, with and without it)."""
import glob
import math
import os
import random
from array import array

import pytest

from sdf_nodes import Graph
from sdf_nodes.evaluate import Evaluator

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INF = math.inf


def demo(name):
    g = Graph.load(os.path.join(ROOT, "demos", name))
    g.check()
    return g


# --- the boxes ----------------------------------------------------------------------------------

def test_the_plane_bounds_the_axis_its_normal_is_on():
    for normal, offset, lo, hi in [((0, 0, 1), 0.5, (-INF, -INF, -INF), (INF, INF, 0.5)),
                                   ((0, 0, -2), 0.5, (-INF, -INF, -0.5), (INF, INF, INF)),
                                   ((3, 0, 0), -1.0, (-INF, -INF, -INF), (-1.0, INF, INF)),
                                   ((0, 1, 1), 0.0, (-INF,) * 3, (INF,) * 3)]:
        g = Graph()
        g.output = g.add("p", "plane", normal=list(normal), offset=offset)
        assert g.bounds() == (lo, hi), normal
        # the solid (distance <= 0) is inside the box: points outside it are outside the solid
        ev = Evaluator(g)
        rng = random.Random(1)
        for _ in range(200):
            p = tuple(rng.uniform(-3, 3) for _ in range(3))
            inside = all(a <= x <= b for x, a, b in zip(p, lo, hi))
            assert inside or ev.distance(p) > 0.0, (normal, p)


def test_the_city_is_its_blocks_up_to_the_tallest_roof_and_the_ground():
    g = demo("city.json")
    boxes = g.occluders()
    assert len(boxes) == 2
    slab = next(b for b in boxes if b[0][2] == 0.0)
    ground = next(b for b in boxes if b is not slab)
    assert slab[0][:2] == (-INF, -INF) and slab[1][:2] == (INF, INF)
    assert slab[1][2] == pytest.approx(g.node_bounds()["block"][1][2])
    assert ground == ((-INF, -INF, -INF), (INF, INF, 0.0), 1.0, INF)
    # the blocks' repetition: its bound of the far copies is half a period, whatever the height
    assert slab[2] == 1.0 and slab[3] == pytest.approx(0.5 * min(x for x in g.nodes["city"].params["period"] if x))


def spheres(n, smooth=False):
    g = Graph()
    ids = [g.add(f"s{i}", "sphere", center=[3.0 * i, (i % 2) * 2.0, 0.5 * i], radius=0.4 + 0.1 * i) for i in range(n)]
    while len(ids) > 1:
        a, b = ids.pop(0), ids.pop(0)
        ids.append(g.add(f"u{a}{b}", "smooth_union" if smooth else "union", a=a, b=b, **({"k": 0.5} if smooth else {})))
    g.output = ids[0]
    return g


@pytest.mark.parametrize("most", [1, 2, 3, 4, 8])
def test_a_union_splits_into_no_more_boxes_than_asked_and_they_hold_every_part(most):
    g = spheres(7)
    boxes = g.occluders(most=most)
    assert 1 <= len(boxes) <= most
    if most >= 7:
        assert len(boxes) == 7  # every sphere its own box
    ev = Evaluator(g)
    rng = random.Random(most)
    for i in range(7):
        c, r = g.nodes[f"s{i}"].params["center"], g.nodes[f"s{i}"].params["radius"]
        for _ in range(40):  # points on the sphere: in some box
            v = [rng.gauss(0, 1) for _ in range(3)]
            n = math.sqrt(sum(x * x for x in v))
            p = [c[k] + r * v[k] / n for k in range(3)]
            assert abs(ev.distance(p)) < 1e-5 or ev.distance(p) < 0
            assert any(all(lo[k] - 1e-9 <= p[k] <= hi[k] + 1e-9 for k in range(3)) for lo, hi, _, _ in boxes), p


def test_a_smooth_union_stays_one_box_its_blend_is_in():
    g = spheres(4, smooth=True)
    assert g.occluders() == [(*g.bounds(), 1.0, INF)]


def test_a_field_that_shortens_the_distance_scales_its_box():
    g = demo("fields/rock.json")
    boxes = g.occluders()
    factor = g.fields().step_factor("rock")
    assert 0.0 < factor < 1.0
    rock = next(b for b in boxes if all(math.isfinite(x) for x in b[0] + b[1]))
    assert rock[2] == pytest.approx(factor)
    # the rock's distance outside its box is at least the scale times the box's
    ev = Evaluator(g, root="rock")
    rng = random.Random(3)
    lo, hi, scale, _ = rock
    for _ in range(300):
        p = [rng.uniform(a - 3.0, b + 3.0) for a, b in zip(lo, hi)]
        box = math.sqrt(sum(max(a - x, 0.0, x - b) ** 2 for x, a, b in zip(p, lo, hi)))
        if box > 0.0:
            assert ev.distance(p) >= scale * box - 1e-6, p


def test_a_non_uniform_scale_shortens_by_its_smallest_over_largest_factor():
    g = Graph()
    g.add("b", "box", half_size=[1.0, 1.0, 1.0])
    g.output = g.add("t", "transform", shape="b", scale=[2.0, 0.5, 1.0], rotation=[0.3, 0.2, 0.1])
    [(lo, hi, scale, _)] = g.occluders()
    assert scale == pytest.approx(0.25)
    ev = Evaluator(g)
    rng = random.Random(5)
    worst = 1.0
    for _ in range(2000):
        p = [rng.uniform(a - 4.0, b + 4.0) for a, b in zip(lo, hi)]
        box = box_distance(p, lo, hi)
        if box > 1e-3:
            worst = min(worst, ev.distance(p) / box)
    assert scale - 1e-9 <= worst < 0.5  # the bound holds, and a scale of 1 would not


def test_under_an_approximate_node_rays_never_stop_by_its_box():
    g = Graph()
    g.add("b", "box", half_size=[1.0, 1.0, 1.0])
    g.output = g.add("t", "twist", shape="b", rate=2.0)
    assert [b[2] for b in g.occluders()] == [0.0]


@pytest.mark.parametrize("radius, half_height", [(0.6, 0.4), (1.0, 0.05), (0.05, 1.0)])
def test_a_triangle_prism_shortens_by_no_more_than_it_says(radius, half_height):
    g = Graph()
    g.output = g.add("t", "tri_prism", radius=radius, half_height=half_height)
    [(lo, hi, scale, _)] = g.occluders()
    assert scale < 1.0
    ev = Evaluator(g)
    rng = random.Random(8)
    reach = 3.0 * max(radius, half_height)
    for _ in range(5000):
        p = [rng.uniform(a - reach, b + reach) for a, b in zip(lo, hi)]
        box = box_distance(p, lo, hi)
        if box > 0.0:
            assert ev.distance(p) >= scale * box - 1e-9, p


def test_a_partial_turn_cannot_say():
    g = Graph()
    g.add("c", "circle", radius=0.2)
    g.output = g.add("r", "revolve", shape="c", angle=2.0)
    assert [b[2] for b in g.occluders()] == [0.0]
    g.nodes["r"].params["angle"] = 2 * math.pi
    assert [b[2] for b in g.occluders()] == [1.0]


# --- where a sample bounds its neighbours (the shadow feeler passes over samples) --------------

def test_the_city_is_1_lipschitz_below_half_its_period():
    g = demo("city.json")
    period = g.nodes["city"].params["period"]
    assert g.lipschitz_below() == pytest.approx(0.5 * min(x for x in period if x))
    ev = Evaluator(g)
    rng = random.Random(11)
    below = g.lipschitz_below()
    checked = 0
    for _ in range(3000):
        p = [rng.uniform(-60, 60), rng.uniform(-60, 60), rng.uniform(0, 45)]
        h = ev.distance(p)
        if not 0.0 < h < below:
            continue
        # a point within h: its distance is at least h - |p - q|
        v = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(x * x for x in v))
        r = rng.uniform(0, h)
        q = [p[k] + r * v[k] / n for k in range(3)]
        assert ev.distance(q) >= h - r - 1e-6, (p, q)
        checked += 1
    assert checked > 1000


def test_what_can_jump_says_so():
    g = Graph()
    g.add("s", "sphere", radius=0.3)
    g.output = g.add("r", "repeat", shape="s", period=[2.0, 3.0, 0.0])
    assert g.lipschitz_below() == pytest.approx(1.0)
    g.output = g.add("k", "scale", shape="r", factor=2.0)
    assert g.lipschitz_below() == pytest.approx(2.0)  # distances doubled, the floor too
    g.output = g.add("o", "onion", shape="r", thickness=0.05)
    assert g.lipschitz_below() == 0.0  # no rule for what is above the repetition
    g.output = g.add("tw", "twist", shape="s", rate=1.0)
    assert g.lipschitz_below() == 0.0  # approx
    g.output = g.add("plain", "union", a="s", b=g.add("b", "box"))
    assert g.lipschitz_below() == math.inf
    g.add("pl", "plane", normal=[0.1, 0.2, 1.0])
    g.output = g.add("rp", "repeat", shape="pl", period=[2.0, 2.0, 0.0])
    assert g.lipschitz_below() == 0.0  # no window holds copies of an unbounded shape


# --- clearance() on the GPU against what the boxes give --------------------------------------

PROBE_MAIN = """
float map(vec3 p) { return 1.0; }
vec4 mapMaterial(vec3 p) { return vec4(1.0); }
"""

PROBE_AFTER = """
Ray cameraRay(vec2 pixel) { return Ray(vec3(0.0), vec3(0.0, 0.0, 1.0), 1.0); }
float viewDepth(vec3 p) { return 0.0; }
uniform sampler2D uRays;   // per texel pair: origin.xyz, t; dir.xyz, tEnd
out vec4 fragColor;
void main() {
    int i = int(gl_FragCoord.x);
    vec4 a = texelFetch(uRays, ivec2(2 * i, 0), 0);
    vec4 b = texelFetch(uRays, ivec2(2 * i + 1, 0), 0);
    fragColor = vec4(clearance(a.xyz, b.xyz, a.w, b.w, hitEpsilonLine()), 0.0, 0.0, 1.0);
}
"""


def gpu_clearance(renderer, uniforms, rays):
    from glsl.render import renderer as rmod
    ctx = renderer.ctx
    source = "\n".join([rmod.GLSL_VERSION, PROBE_MAIN, rmod.settings_source(),
                        open(os.path.join(ROOT, "glsl", "render", "raymarch.glsl")).read(), PROBE_AFTER])
    prog = ctx.program(vertex_shader=rmod.VERTEX_SHADER, fragment_shader=source)
    n = len(rays)
    data = array("f")
    for o, d, t, t_end in rays:
        data.extend([*o, t, *d, t_end])
    tex = ctx.texture((2 * n, 1), 4, data=data.tobytes(), dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((n, 1), 4, dtype="f4")])
    vao = ctx.vertex_array(prog, [])
    try:
        for name, value in uniforms.items():
            if name in prog:
                prog[name].value = value
        tex.use(location=0)
        prog["uRays"].value = 0
        fbo.use()
        ctx.viewport = (0, 0, n, 1)
        vao.render(vertices=3)
        out = array("f")
        out.frombytes(fbo.read(components=4, dtype="f4"))
        return [out[4 * i] for i in range(n)]
    finally:
        for o in (vao, fbo, tex, prog):
            o.release()


def box_distance(p, lo, hi):
    return math.sqrt(sum(max(a - x, 0.0, x - b) ** 2 for x, a, b in zip(p, lo, hi)))


def random_boxes(rng):
    boxes = []
    for _ in range(rng.randint(1, 4)):
        lo, hi = [], []
        for _ in range(3):
            a = rng.uniform(-2, 2)
            b = a + rng.uniform(0.1, 3)
            r = rng.random()
            lo.append(-INF if r < 0.2 else a)
            hi.append(INF if 0.2 <= r < 0.4 else b)
        boxes.append((tuple(lo), tuple(hi), rng.choice([1.0, 1.0, 0.5, 0.2]), rng.choice([INF, INF, 3.0, 0.5])))
    return boxes


def test_clearance_never_claims_more_than_the_boxes_give(renderer):
    """For random boxes (scaled, some floored) and rays: where clearance() answers c >= 0, at
    every later point of the ray up to its end (sampled densely) the least a part's distance
    can be, min(scale times the box's distance, floor), is at least c t' and above the hit
    line; and it does answer for rays that plainly leave."""
    from glsl.render.renderer import FAR, OCCLUDER_BOXES
    rng = random.Random(17)
    eps = 0.0005
    answered = leaving = 0
    for trial in range(8):
        boxes = random_boxes(rng)
        pad = [((-FAR,) * 3, (FAR,) * 3, 0.0, 0.0)] * (OCCLUDER_BOXES - len(boxes))

        def side(v):
            return tuple(max(-FAR, min(FAR, x)) for x in v)
        uniforms = {"uOccluders": len(boxes), "uEpsilon": eps, "uEpsilonRelative": 1,
                    "uOccluderLo": tuple(side(b[0]) for b in boxes + pad),
                    "uOccluderHi": tuple(side(b[1]) for b in boxes + pad),
                    "uOccluderScale": tuple(b[2] for b in boxes + pad),
                    "uOccluderFloor": tuple(min(b[3], FAR) for b in boxes + pad)}
        rays = []
        for _ in range(400):
            o = [rng.uniform(-6, 6) for _ in range(3)]
            d = [rng.gauss(0, 1) for _ in range(3)]
            n = math.sqrt(sum(x * x for x in d))
            t = rng.uniform(0.01, 5.0)
            rays.append((o, [x / n for x in d], t, t + rng.choice([5.0, 50.0, 200.0])))
        got = gpu_clearance(renderer, uniforms, rays)
        for (o, d, t, t_end), c in zip(rays, got):
            def D(s):
                p = [o[k] + d[k] * s for k in range(3)]
                return min(min(scale * box_distance(p, lo, hi), floor) for lo, hi, scale, floor in boxes)
            if c < 0.0:
                continue
            answered += 1
            for k in range(400):
                s = t + (t_end - t) * (k / 399.0) ** 2
                assert D(s) >= c * s * (1 - 1e-4) - 1e-6, (trial, o, d, t, c, s)
                assert D(s) >= eps * (s + 1e-3) + 1e-6 * s - 1e-6
        # a ray from above every box straight up leaves them all
        top = max(b[1][2] for b in boxes)
        if math.isfinite(top):
            got = gpu_clearance(renderer, uniforms, [([0.0, 0.0, top + 1.0], [0.0, 0.0, 1.0], 1.0, 20.0)])
            leaving += 1
            assert got[0] > 0.0, boxes
    assert answered > 60 and leaving > 2


# --- the pictures ------------------------------------------------------------------------------

DEMOS = sorted(os.path.relpath(p, os.path.join(ROOT, "demos"))
               for p in glob.glob(os.path.join(ROOT, "demos", "*.json")) + glob.glob(os.path.join(ROOT, "demos", "*", "*.json")))


class FullRays:
    """The session's renderer with every ray run to its end: clearance is uniforms only, so
    the same programs serve (no second compile of every scene)."""

    def __init__(self, renderer):
        self.renderer = renderer

    def render(self, *args, **kw):
        r = self.renderer
        r.clearance = False
        try:
            return r.render(*args, **kw)
        finally:
            r.clearance = True


@pytest.fixture(scope="module")
def full_rays(renderer):
    assert renderer.clearance
    return FullRays(renderer)


@pytest.mark.parametrize("name", DEMOS)
def test_every_demo_looks_as_with_rays_run_to_their_end(renderer, full_rays, name):
    g = demo(name)
    a = full_rays.render(g, 64, 36)
    b = renderer.render(g, 64, 36)
    diff = [abs(x - y) for i, (x, y) in enumerate(zip(a.color, b.color)) if i % 4 != 3]
    assert 255.0 * sum(diff) / len(diff) < 0.02, name
    # a heightfield's own distance is shorter than its box's by its slope factor: a few grey
    # levels on a grazing shadow's edge, no more
    assert 255.0 * max(diff) < 3.0, name
    assert b.mean_steps() <= a.mean_steps() + 1e-9


def test_a_ray_into_the_sky_stops_when_it_has_left_the_scene(renderer, full_rays):
    """01-union: two shapes in front of the background. A miss used to march to the far
    limit; now it ends when it leaves the shapes' boxes."""
    g = demo("seed/01-union.json")
    a = full_rays.render(g, 64, 36, shadows="off", ao=False)
    b = renderer.render(g, 64, 36, shadows="off", ao=False)
    assert list(a.color) == list(b.color)
    misses = [i for i in range(64 * 36) if a.stats[4 * i + 2] < 0.5]
    assert len(misses) > 100
    before = sorted(a.stats[4 * i] for i in misses)
    after = sorted(b.stats[4 * i] for i in misses)
    # a ray that passes near a shape still steps past it; the rest leave at once
    assert after[len(after) // 2] <= 0.5 * before[len(before) // 2]
    assert sum(after) < 0.5 * sum(before)
    assert all(b.stats[4 * i] <= a.stats[4 * i] for i in misses)


def test_random_graphs_of_every_node_type_look_as_with_rays_run_to_their_end(renderer, full_rays):
    """Seeded random trees over a ground plane, soft shadows and AO: the rays that stop and
    the feelers that pass over samples change no picture beyond float noise."""
    from scenes import random_graph
    from glsl.render.renderer import RenderError
    worst = []
    for seed in range(16):
        rng = random.Random(1000 + seed)
        g = random_graph(rng, size=rng.randint(2, 10))
        try:
            g.check()
        except Exception:
            continue
        g.output = g.add("top", "union", a=g.output, b=g.add("ground", "plane", offset=-1.5))
        try:
            a = full_rays.render(g, 40, 24, shadows="soft", ao=True, max_steps=256)
        except RenderError:
            continue
        b = renderer.render(g, 40, 24, shadows="soft", ao=True, max_steps=256)
        diff = [abs(x - y) for i, (x, y) in enumerate(zip(a.color, b.color)) if i % 4 != 3]
        worst.append((255.0 * sum(diff) / len(diff), 255.0 * max(diff), seed))
    assert len(worst) > 8
    assert max(w[0] for w in worst) < 0.05, sorted(worst)[-3:]
    assert max(w[1] for w in worst) < 8.0, sorted(worst, key=lambda w: w[1])[-3:]
