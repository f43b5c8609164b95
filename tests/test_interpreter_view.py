"""A change of the tree's shape draws at once (glsl/service/server.py: RestInterpreter, Upgrade):
after a view whose program had to be compiled, a helper compiles the interpreter with that
program's opcodes and the common vocabulary's; a view of a tree with another shape then draws
its first picture with the interpreter, with no compile, and switches to its own program once
the helper has compiled that. Orderings and counts are asserted, never durations."""
import pytest

from sdf_nodes import demos
from test_rest_fold import frame_of, proc, view  # noqa: F401 (proc: the fixture)

pytestmark = pytest.mark.gpu


def of(job, kind, state):
    return lambda m: m.get("type") == kind and m["job"] == job and m["state"] == state


def with_a_new_sphere(graph):
    """The tree with one more node: a sphere unioned to its output (a shape change)."""
    g = graph.copy()
    g.add("added", "sphere", center=[0.0, 0.0, 1.5], radius=0.4)
    g.output = g.add("added_union", "union", a=graph.output, b="added")
    return g


def test_a_shape_change_draws_with_the_interpreter_then_with_its_own_program(proc):  # noqa: F811
    graph = demos.load("seed_subtraction")
    first = view(proc, graph, samples=1, fold=False, interpreter=True, after=0)
    assert proc.wait_for(frame_of(first), "first picture")["program"] == "block"
    ready = proc.wait_for(of(first, "interpreter", "ready"), "the interpreter ready")
    before = proc.stats()["compiles"]
    edit = view(proc, with_a_new_sphere(graph), samples=4, fold=False, interpreter=True, after=0)
    pic = proc.wait_for(frame_of(edit), "the edit's first picture")
    assert pic["program"] == "interpreted" and pic["compiled"] is False
    switched = proc.wait_for(of(edit, "upgrade", "switched"), "the switch to its own program")
    assert proc.index(pic) < proc.index(switched)
    last = proc.wait_for(frame_of(edit, final=True), "the edit's last picture")
    assert last["program"] == "block"
    # the render process linked the edit's program once, from the helper's cache, after the
    # first picture; the interpreter's link came before the edit
    assert proc.stats()["compiles"] == before + 1
    assert ready["key"] != switched["key"]


def test_a_shape_change_the_interpreter_cannot_run_compiles_as_before(proc):  # noqa: F811
    graph = demos.load("seed_subtraction")
    first = view(proc, graph, samples=1, fold=False, interpreter=True, after=0)
    proc.wait_for(of(first, "interpreter", "ready"), "the interpreter ready")
    g = with_a_new_sphere(graph)
    g.nodes["added"].type = "octahedron"  # not in the vocabulary nor in the first tree
    g.nodes["added"].params = {"size": 0.4}
    edit = view(proc, g, samples=1, fold=False, interpreter=True, after=0)
    pic = proc.wait_for(frame_of(edit), "the edit's first picture")
    assert pic["program"] == "block" and pic["compiled"] is True
