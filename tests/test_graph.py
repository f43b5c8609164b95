"""The scene graph: validation messages, JSON round trips, deep graphs."""
import json
import math

import pytest

from sdf_nodes import Graph, Problem, SceneError
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.program import lower

EXAMPLE = """{
  "format": "sdf-scene",
  "version": 1,
  "nodes": {
    "ball": {
      "type": "sphere",
      "params": {
        "center": [0, 0, 1],
        "radius": 0.5
      }
    },
    "ground": {
      "type": "plane"
    },
    "u": {
      "type": "union",
      "inputs": {
        "a": "ball",
        "b": "ground"
      }
    }
  },
  "output": "u"
}
"""


def messages(graph):
    return [str(p) for p in graph.validate()]


def test_issue_example_loads_validates_and_round_trips():
    g = Graph.loads(EXAMPLE)
    assert g.validate() == []
    assert g.dumps() == EXAMPLE
    assert Graph.loads(g.dumps()).to_dict() == g.to_dict()
    # Parameters left out take their defaults.
    assert g.resolved("ground").normal == (0.0, 0.0, 1.0)
    assert Evaluator(g).distance((0, 0, 3)) == pytest.approx(1.5)


def test_round_trip_keeps_sections_labels_and_omissions():
    data = json.loads(EXAMPLE)
    data["nodes"]["ball"]["label"] = "The Ball"
    data["camera"] = {"location": [5, -5, 3], "look_at": [0, 0, 0]}
    text = json.dumps(data, indent=2) + "\n"
    g = Graph.loads(text)
    again = Graph.loads(g.dumps())
    assert again.to_dict() == data
    assert "radius" not in again.nodes["ground"].params


def test_unknown_version_and_format_are_refused_clearly():
    data = json.loads(EXAMPLE)
    data["version"] = 7
    with pytest.raises(SceneError, match="version 7 is not supported"):
        Graph.loads(json.dumps(data))
    data["version"], data["format"] = 1, "something-else"
    with pytest.raises(SceneError, match="not an SDF scene"):
        Graph.loads(json.dumps(data))
    with pytest.raises(SceneError, match="not valid JSON"):
        Graph.loads(EXAMPLE[:40])
    with pytest.raises(SceneError, match="JSON object"):
        Graph.loads("[1, 2]")


@pytest.mark.parametrize("mutate, expected", [
    (lambda d: d["nodes"]["ball"].update(type="blob"), "node 'ball': unknown node type 'blob'"),
    (lambda d: d["nodes"]["ball"]["params"].update(size=3), "node 'ball': sphere has no parameter 'size'"),
    (lambda d: d["nodes"]["ball"]["params"].update(radius=-1), "node 'ball': radius must be at least 0, found -1"),
    (lambda d: d["nodes"]["ball"]["params"].update(radius="big"), 'node \'ball\': radius must be a number, found "big"'),
    (lambda d: d["nodes"]["ball"]["params"].update(center=[0, 1]), "node 'ball': center must be a list of 3 numbers"),
    (lambda d: d["nodes"]["u"]["inputs"].pop("b"), "node 'u': input b is not connected"),
    (lambda d: d["nodes"]["u"]["inputs"].update(b="nowhere"), "node 'u': input b links to node 'nowhere', which does not exist"),
    (lambda d: d["nodes"]["u"]["inputs"].update(c="ball"), "node 'u': union has no input 'c'"),
    (lambda d: d.pop("output"), "the scene has no output node"),
    (lambda d: d.update(output="zz"), "the output names node 'zz', which does not exist"),
    (lambda d: d["nodes"]["ground"].update(params={"normal": [0, 0, 0]}), "node 'ground': normal must not be the zero vector"),
    (lambda d: d["nodes"]["ball"].update(color=1), "node 'ball': unknown key 'color'"),
])
def test_validation_names_node_and_problem(mutate, expected):
    data = json.loads(EXAMPLE)
    mutate(data)
    msgs = messages(Graph.from_dict(data))
    assert any(m.startswith(expected) for m in msgs), msgs


def test_nan_and_infinity_are_rejected():
    g = Graph()
    g.output = g.add("s", "sphere", radius=float("nan"))
    assert any("must be finite" in m for m in messages(g))
    g.nodes["s"].params["radius"] = float("inf")
    assert any("must be finite" in m for m in messages(g))
    with pytest.raises(SceneError):
        Evaluator(g)


def test_period_rules():
    g = Graph()
    g.add("s", "sphere")
    g.output = g.add("r", "repeat", shape="s", period=[0, 0, 0])
    assert any("period is zero on every axis" in m for m in messages(g))
    g.nodes["r"].params["period"] = [-1, 2, 0]
    assert any("period must be at least 0" in m for m in messages(g))
    g.nodes["r"].params["period"] = [1e-9, 0, 0]
    assert any("too small to repeat" in m for m in messages(g))
    g.nodes["r"].params["period"] = [1e300, 0, 0]
    assert any("too large" in m for m in messages(g))
    g.nodes["r"].params["period"] = [2, 0, 0]
    assert messages(g) == []


def test_cycle_is_named():
    g = Graph()
    g.add("a", "union", a="b", b="s")
    g.add("b", "translate", shape="c")
    g.add("c", "scale", shape="a")
    g.add("s", "sphere")
    g.output = "a"
    msgs = messages(g)
    cyc = [m for m in msgs if "cycle" in m]
    assert cyc and "a -> b -> c -> a" in cyc[0]
    with pytest.raises(SceneError, match="cycle"):
        g.check()


def test_check_error_is_one_line_and_counts_the_rest():
    g = Graph()
    g.add("s", "sphere", radius=-1, bogus=2)
    g.output = "s"
    with pytest.raises(SceneError) as e:
        g.check()
    assert "\n" not in str(e.value) and "1 more problem" in str(e.value)
    assert len(e.value.problems) == 2


def test_ten_thousand_node_chain_needs_no_recursion():
    g = Graph()
    prev = g.add("s0", "sphere", radius=0.5)
    for i in range(1, 10000):
        prev = g.add(f"t{i}", "translate", shape=prev, offset=[0.0001, 0, 0])
    g.output = prev
    assert g.validate() == []
    prog = lower(g)
    assert len(prog.nodes) == 10000
    assert Evaluator(g).distance((0.9999 + 0.5, 0, 0)) == pytest.approx(0.0, abs=1e-9)
    lo, hi = g.bounds()
    assert lo[0] == pytest.approx(0.9999 - 0.5)


def test_shared_subtree_under_same_domain_is_lowered_once():
    g = Graph()
    g.add("s", "sphere")
    g.add("u", "union", a="s", b="s")
    g.add("t1", "translate", shape="s", offset=[1, 0, 0])
    g.add("t2", "translate", shape="s", offset=[-1, 0, 0])
    g.add("v", "union", a="t1", b="t2")
    g.output = g.add("w", "union", a="u", b="v")
    prog = lower(g)
    sphere_steps = [s for s in prog.steps if getattr(s, "node", None) == "s"]
    # once at the root point (shared by both inputs of u), once under each translate
    assert len(sphere_steps) == 3


def test_bounds():
    g = Graph()
    g.add("s", "sphere", center=[1, 0, 0], radius=0.5)
    g.add("b", "box", half_size=[0.2, 0.2, 2])
    g.output = g.add("u", "union", a="s", b="b")
    lo, hi = g.bounds()
    assert lo == pytest.approx((-0.2, -0.5, -2)) and hi == pytest.approx((1.5, 0.5, 2))
    g.output = g.add("r", "repeat", shape="u", period=[3, 0, 0])
    lo, hi = g.bounds()
    assert math.isinf(lo[0]) and hi[2] == pytest.approx(2)


def test_a_node_id_that_would_break_the_line_is_quoted():
    """Problems are one line each (the CLI prints them so, the node editor shows them so): an id
    holding a newline (hypothesis found one in a mutated file) is quoted as JSON."""
    g = Graph()
    g.add("a\nb", "sphere", radius=-1.0)
    g.output = "gone\tid"
    lines = [str(p) for p in g.validate()]
    assert lines and all("\n" not in line and "\t" not in line for line in lines)
    assert any(line.startswith('node "a\\nb": radius') for line in lines)
    assert any('"gone\\tid"' in line for line in lines)
    assert str(Problem("plain", "x")) == "node 'plain': x"
