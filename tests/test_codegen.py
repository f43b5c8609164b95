"""The GLSL generator: every node type compiles, uniforms carry the numbers, text follows topology."""
import random

import pytest

from conftest import validate_glsl
from glsl.scene import codegen, library
from scenes import graph_for, random_graph
from sdf_nodes import CATALOG, Graph

WRAP = """#version 330 core
{source}
out vec4 fragColor;
void main() {{
    vec3 p = vec3(gl_FragCoord.xy / 100.0, 0.5);
    fragColor = vec4(map(p)) + mapMaterial(p);
}}
"""


@pytest.mark.parametrize("type_name", sorted(CATALOG))
@pytest.mark.parametrize("mode", ["block", "uniforms", "constants"])
def test_every_node_type_compiles_with_glslang(type_name, mode, tmp_path):
    c = codegen.generate(graph_for(type_name), params=mode)
    ok, log = validate_glsl(WRAP.format(source=c.source), "frag", tmp_path)
    assert ok, log + c.source


def test_random_graphs_compile(tmp_path):
    rng = random.Random(11)
    srcs = [codegen.generate(random_graph(rng, 12)).source for _ in range(6)]
    for i, s in enumerate(srcs):
        ok, log = validate_glsl(WRAP.format(source=s), "frag", tmp_path)
        assert ok, log


def test_only_used_functions_are_emitted():
    g = Graph()
    g.output = g.add("s", "sphere")
    src = codegen.generate(g).source
    assert "fSphere" in src and "fBox" not in src and "pRepeat" not in src
    g.output = g.add("p", "pyramid")
    src = codegen.generate(g).source
    assert "fPyramidUnit" in src  # what fPyramid calls comes along


def test_parameters_are_uniforms_and_text_follows_topology():
    def scene(radius, ids):
        g = Graph()
        g.add(ids[0], "sphere", radius=radius)
        g.add(ids[1], "box", half_size=[1, 2, 3])
        g.output = g.add(ids[2], "union", a=ids[0], b=ids[1])
        return g
    a = codegen.generate(scene(0.5, ["s", "b", "u"]))
    b = codegen.generate(scene(0.9, ["ball", "crate", "both"]))
    assert a.source == b.source
    ra = {u.param: u.value for u in a.uniforms if u.node == "s"}
    assert ra["radius"] == (0.5,)
    assert a.pack() != b.pack()
    names = {(u.node, u.param): u for u in codegen.generate(scene(0.5, "sbu"), params="uniforms").uniforms}
    assert names[("b", "half_size")].glsl_type == "vec3" and names[("b", "half_size")].value == (1.0, 2.0, 3.0)
    folded = codegen.generate(scene(0.5, "sbu"), params="constants")
    assert "uniform" not in folded.source and "0.5" in folded.source


def test_node_ids_and_labels_never_reach_the_code():
    g = Graph()
    g.add("evil */ void main(){}", "sphere", label="*/ #error")
    g.output = "evil */ void main(){}"
    src = codegen.generate(g, params="uniforms").source
    assert "evil" not in src and "#error" not in src


def test_pack_places_each_uniform_in_its_slot():
    g = Graph()
    g.add("s", "sphere", center=[1, 2, 3], radius=0.25)
    g.output = g.add("r", "rotate", shape="s", rotation=[0, 0, 1.0])
    c = codegen.generate(g)
    data = c.pack()
    for u in c.uniforms:
        if u.glsl_type == "mat3":
            got = tuple(data[4 * (u.slot + col) + row] for col in range(3) for row in range(3))
        else:
            got = tuple(data[4 * u.slot: 4 * u.slot + len(u.value)])
        assert got == pytest.approx(u.value, abs=1e-6)


def test_compile_errors_map_to_lines_of_nodes():
    g = Graph()
    g.add("s", "sphere")
    g.add("b", "box")
    g.output = g.add("u", "union", a="s", b="b")
    c = codegen.generate(g)
    lines = c.source.split("\n")
    for ln, node in c.line_nodes.items():
        assert "fSphere" in lines[ln - 1] if node == "s" else True
    sphere_line = next(i + 1 for i, l in enumerate(lines) if "fSphere(p0" in l)
    assert c.node_at_line(sphere_line) == "s"


def test_library_functions_are_split_whole():
    for name, src in library.functions().items():
        assert src.count("{") == src.count("}"), name
