"""A change of the tree's shape draws at once (glsl/service/server.py: RestInterpreter, Upgrade):
after a view whose program had to be compiled, a helper compiles the interpreter with that
program's opcodes and the common vocabulary's; a view of a tree with another shape then draws
its first picture with the interpreter, with no compile, and switches to its own program once
the helper has compiled that. Orderings and counts are asserted, never durations."""
import pytest

from glsl.service import warm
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


@pytest.mark.parametrize("failure", ["starved", "no cache"])
def test_a_shape_change_whose_helper_cannot_hand_its_program_over_compiles_it_here(
        proc, tmp_path, monkeypatch, failure):  # noqa: F811
    """Left to the interpreter the frame would draw 13-27 times slower: where the helper
    cannot deliver (held past the patience, as one starved by other work; or Mesa's cache
    off) the render process compiles the edit's program itself and switches to it."""
    graph = demos.load("seed_subtraction")
    first = view(proc, graph, samples=1, fold=False, interpreter=True, after=0)
    proc.wait_for(of(first, "interpreter", "ready"), "the interpreter ready")
    if failure == "starved":
        monkeypatch.setenv(warm.HOLD, str(tmp_path / "never"))  # helpers started from now on wait
    else:
        monkeypatch.setenv("MESA_SHADER_CACHE_DISABLE", "true")
    before = proc.stats()["compiles"]
    edit = view(proc, with_a_new_sphere(graph), samples=4, fold=False, interpreter=True, after=0)
    pic = proc.wait_for(frame_of(edit), "the edit's first picture")
    assert pic["program"] == "interpreted" and pic["compiled"] is False
    if failure == "starved":
        proc.wait_for(lambda m: of(edit, "upgrade", "compiling")(m) and m["where"] == "helper", "the helper's compile")
        proc.stats()  # answered once the step that said so has begun its wait
        proc.now += proc.srv.patience() + 1.0
    here = proc.wait_for(lambda m: of(edit, "upgrade", "compiling")(m) and m["where"] == "here", "the compile here")
    assert ("longer than" if failure == "starved" else "cache") in here["reason"]
    switched = proc.wait_for(of(edit, "upgrade", "switched"), "the switch to its own program")
    assert switched["where"] == "here" and proc.index(pic) < proc.index(switched)
    last = proc.wait_for(frame_of(edit, final=True), "the edit's last picture")
    assert last["program"] == "block"
    assert proc.stats()["compiles"] == before + 1 and not proc.srv.warmer.busy
