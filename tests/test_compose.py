"""sdf_nodes/compose.py: the scene of several placed trees (SDF objects), without Blender."""
import math

import pytest

from sdf_nodes import Graph, Problem, compose
from sdf_nodes.evaluate import Evaluator


def ball(radius=1.0):
    g = Graph()
    g.output = g.add("Sphere", "sphere", radius=radius)
    return g


def at(x, y=0.0, z=0.0, scale=(1.0, 1.0, 1.0)):
    return {"location": [x, y, z], "rotation": [0.0, 0.0, 0.0], "scale": list(scale)}


def test_one_part_as_it_is_keeps_the_graph():
    g = ball()
    g.add_problem(Problem("Sphere", "a problem found reading it"))
    out = compose.compose([compose.Part("Ball", g, compose.IDENTITY)])
    assert out.to_dict() == g.to_dict() and [str(p) for p in out.validate()] == [str(p) for p in g.validate()]


def test_parts_are_placed_prefixed_and_joined():
    out = compose.compose([compose.Part("A", ball(), at(-1.0)),
                           compose.Part("B", ball(), at(1.0), compose.SMOOTH_UNION, 0.5),
                           compose.Part("C", ball(0.25), at(1.0), compose.SUBTRACT)])
    assert out.validate() == []
    assert {"A/Sphere", "B/Sphere", "C/Sphere", "A", "B", "C"} <= set(out.nodes)
    ev = Evaluator(out)
    d = ev.distance((0.0, 0.0, 0.0))
    h = 1.0  # both spheres 0 away at the origin
    assert d == pytest.approx(0.0 - h * h * 0.5 * 0.25)
    assert ev.distance((1.0, 0.0, 0.0)) == pytest.approx(0.25)  # the cut


def test_scaled_part_is_a_bound_by_its_smallest_scale():
    out = compose.compose([compose.Part("A", ball(), at(0.0, scale=(2.0, 1.0, 1.0))),
                           compose.Part("B", ball(), at(9.0))])
    ev = Evaluator(out)
    assert ev.distance((2.0, 0.0, 0.0)) == pytest.approx(0.0, abs=1e-9)
    assert ev.distance((0.0, 3.0, 0.0)) == pytest.approx(2.0)
    assert 0.0 < ev.distance((5.0, 0.0, 0.0)) <= 3.0


def test_problems_of_parts_name_their_object():
    broken = Graph()
    broken.add_problem(Problem(None, "no output"))
    out = compose.compose([compose.Part("A", ball(), at(0.0)), compose.Part("Bad", broken, at(2.0))])
    assert "SDF object 'Bad': no output" in [str(p) for p in out.validate()]
    assert compose.compose([]).validate()[0].message == compose.NOTHING
    cuts = compose.compose([compose.Part("A", ball(), None, compose.SUBTRACT)])
    assert cuts.validate()[0].message == compose.ONLY_CUTS
    assert compose.is_identity(None) and compose.is_identity(compose.IDENTITY) and not compose.is_identity(at(1.0))
    assert math.isfinite(compose.compose([compose.Part("A", ball(), at(1.0))]).bounds()[0][0])


def test_parameter_links_and_scene_time_survive_composition():
    """A part whose radius a field drives (Position through Math) and one driven by Scene Time:
    prefixed, their links still lead to their own value nodes, and the scene's frame is the
    parts' frame."""
    from sdf_nodes.graph import Link
    wavy = Graph()
    wavy.add("pos", "position")
    wavy.add("xyz", "separate_xyz", vector=Link("pos"))
    wavy.add("r", "math", operation="multiply_add", a=Link("xyz", "z"), b=0.2, c=0.8)
    wavy.output = wavy.add("Sphere", "sphere", radius=Link("r"))
    timed = Graph()
    timed.add("t", "scene_time")
    timed.add("r", "math", operation="multiply", a=Link("t", "frame"), b=0.1)
    timed.output = timed.add("Sphere", "sphere", radius=Link("r"))
    for g in (wavy, timed):
        g.frame = 5.0
    out = compose.compose([compose.Part("W", wavy, at(-2.0)), compose.Part("T", timed, at(2.0))])
    assert out.nodes["W/Sphere"].links["radius"] == Link("W/r")
    assert out.nodes["T/r"].links["a"] == Link("T/t", "frame")
    assert out.frame == 5.0
    out.check()
    ev = Evaluator(out)
    # T's ball has radius 0.1 * 5 = 0.5 about x = 2
    assert ev.distance((3.0, 0.0, 0.0)) == pytest.approx(0.5, abs=1e-9)
    # W's field is read in the part's own space: as its tree alone, moved by 2
    for p in ((0.0, 0.0, 0.5), (0.7, 0.3, -0.4)):
        assert ev.distance((p[0] - 2.0, p[1], p[2])) == pytest.approx(Evaluator(wavy).distance(p), abs=1e-9)

