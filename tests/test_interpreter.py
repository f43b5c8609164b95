"""The interpreter (glsl/scene/interpreter.py): one shader that runs any lowered program from
the uniform block. It must give what the compiled shader gives: the same distances and colours
for every node type and every choice of their enums, on the demos, on generated graphs (and so
the CPU evaluator's), and the same picture."""
import random

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import interpreter_scenes
from glsl.scene import interpreter
from sdf_nodes import Graph, demos
from sdf_nodes.evaluate import Evaluator
from test_fields import field_graph
from test_fuzz import graphs

pytestmark = pytest.mark.gpu


def around(centres, n, seed, reach=2.0):
    rnd = random.Random(seed)
    return [tuple(c + rnd.uniform(-reach, reach) for c in rnd.choice(centres)) for _ in range(n)]


def assert_same(renderer, g, pts):
    d0, m0 = renderer.probe(g, pts, with_material=True)
    d1, m1 = renderer.probe(g, pts, with_material=True, params="interpreted")
    for p, a, b, ma, mb in zip(pts, d0, d1, m0, m1):
        # the same expressions of the same float32 numbers: equal but for the last bits where
        # the compiler orders or fuses the arithmetic otherwise (NaN where the compiled is)
        assert same(a, b), (p, a, b)
        assert all(same(x, y) for x, y in zip(ma, mb)), (p, ma, mb)


def same(a, b):
    return a == b or (a != a and b != b) or abs(a - b) <= 1e-5 * (1.0 + abs(b))


@pytest.mark.parametrize("role", ["primitive", "combine", "domain", "value"])
def test_every_node_type_and_enum_choice_runs_as_compiled(renderer, role):
    scenes = interpreter_scenes.scenes(role)
    assert scenes
    for k, (g, centres) in enumerate(scenes):
        assert not g.validate(), g.validate()
        assert_same(renderer, g, around(centres, 600, k))


@pytest.mark.parametrize("name", ["seed_repeated_booleans", "building", "city", "blob", "pulse",
                                  "varied_city", "rock", "cell_city", "terrain", "facade", "bust"])
def test_the_demos_run_as_compiled(renderer, name):
    g = demos.load(name)
    rnd = random.Random(3)
    lo, hi = g.focus_bounds()
    pts = [tuple(rnd.uniform(a - 1, b + 1) for a, b in zip(lo, hi)) for _ in range(1500)]
    assert_same(renderer, g, pts)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs(max_nodes=8), st.integers(0, 2**32 - 1))
def test_generated_graphs_run_as_compiled_and_as_the_cpu_evaluates(renderer, g, seed):
    if g.validate():
        return
    rnd = random.Random(seed)
    pts = [tuple(rnd.uniform(-2.5, 2.5) for _ in range(3)) for _ in range(64)]
    try:
        got = renderer.probe(g, pts, params="interpreted")
    except interpreter.Unsupported:
        return  # a texture or polylines: compiled instead (tested below)
    assert all(same(a, b) for a, b in zip(got, renderer.probe(g, pts))), g.to_dict()
    cpu = Evaluator(g).distances(pts)
    bad = [(p, a, b) for p, a, b in zip(pts, got, cpu) if abs(a - b) > 2e-4 + 1e-4 * abs(b)]
    assert len(bad) <= 1, (g.to_dict(), bad)  # as the compiled one: a point on a cell boundary


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field_graph(), st.integers(0, 2**32 - 1))
def test_field_graphs_run_as_compiled(renderer, g, seed):
    if g.validate():
        return
    rnd = random.Random(seed)
    assert_same(renderer, g, [tuple(rnd.uniform(-2.0, 2.0) for _ in range(3)) for _ in range(64)])


@pytest.fixture
def renderer_image(renderer):
    return lambda g, params: renderer.render(g, 96, 54, interactive=True, params=params)


def test_the_picture_is_the_compiled_shaders(renderer):
    g = demos.load("city")
    a = renderer.render(g, 96, 54, interactive=True)
    b = renderer.render(g, 96, 54, interactive=True, params="interpreted")
    diff = [abs(x - y) for x, y in zip(a.color, b.color)]
    assert sum(diff) / len(diff) < 1e-4 and max(diff) < 0.02, (sum(diff) / len(diff), max(diff))


def test_a_heightfield_draws_as_compiled_without_its_ray_search(renderer_image):
    """The interpreter has no ray hooks (a heightfield's own search along the camera ray): it
    sphere-traces the heightfield's bound, to the same surface but for rays that graze it,
    which run out of steps sooner (measured: 0.81/255 on average). The issue's "same picture"
    is a mean difference under 1/255."""
    g = demos.load("terrain")
    a = renderer_image(g, "block")
    b = renderer_image(g, "interpreted")
    diff = [abs(x - y) for x, y in zip(a.color, b.color)]
    assert sum(diff) / len(diff) < 1.0 / 255, sum(diff) / len(diff)


def test_a_repetition_searching_too_many_copies_is_refused():
    g = Graph()
    w = g.add("w", "window_grid")
    g.output = g.add("r", "repeat", shape=w, period=[1.0, 1.0, 1.0])
    with pytest.raises(interpreter.Unsupported, match="copies"):
        interpreter.encode(g.check())


def test_a_program_that_outgrows_the_block_is_refused():
    g = Graph()
    prev = g.add("s0", "sphere", radius=0.5)
    for i in range(1, 400):
        s = g.add(f"s{i}", "sphere", radius=0.5, center=[i * 1.0, 0, 0])
        prev = g.add(f"u{i}", "smooth_union", a=prev, b=s, k=0.1)
    g.output = prev
    with pytest.raises(interpreter.Unsupported, match="slots"):
        interpreter.encode(g.check())


def test_registers_are_shared_only_between_values_never_live_at_once():
    """Two variables in one register never live at the same instruction, a value made before a
    repetition's body and read in it living through the body's last pass."""
    for name in ("city", "cell_city", "varied_city", "rock", "seed_repeated_booleans"):
        g = demos.load(name).check()
        gen = interpreter.codegen._Generator(g, None, "block", False, "lazy")
        em = interpreter._Emitter(gen)
        em.emit(gen.program.steps)
        regs, used, spans = interpreter._allocate(em.code, em.loops)
        by_reg = {}
        for v, r in regs.items():
            by_reg.setdefault((v[0], r), []).append(spans.get(v, (0, len(em.code))))
        for (kind, r), items in by_reg.items():
            items.sort()
            for (lo1, hi1), (lo2, hi2) in zip(items, items[1:]):
                assert hi1 < lo2, (name, kind, r, items)
        for first, end in em.loops:
            for v, (lo, hi) in spans.items():
                if lo < first <= hi:
                    assert hi >= end, (name, v)
        assert all(used[k] <= interpreter.REGISTERS[k] for k in used)
