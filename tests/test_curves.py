"""The Curve Object profile: the polylines parameter kind (sdf_nodes/polylines.py), its exact
distance (holes by the even-odd rule, open strokes), validation, scene files and GLSL (CPU
against GPU); Blender curves and text through the add-on's node (a Bézier curve
against dense samples of the true curve, the problems on the node, "SDF" extruded, rendered
and baked with the counter of its D open)."""
import math
import random

import pytest

from sdf_nodes import Graph, polylines
from sdf_nodes.evaluate import Evaluator
from sdf_nodes.nodes.profiles import box2

RNG = random.Random(2323)


def square(h, reverse=False):
    pts = [[-h, -h], [h, -h], [h, h], [-h, h]]
    return {"closed": True, "points": pts[::-1] if reverse else pts}


def curve_graph(lines, half_height=1e6, **params):
    g = Graph()
    g.add("c", "curve", polylines=lines, **params)
    g.output = g.add("x", "extrude", shape="c", half_height=half_height)
    return g


def plane_points(n, half):
    return [(RNG.uniform(-half, half), RNG.uniform(-half, half), 0.0) for _ in range(n)]


@pytest.mark.parametrize("reverse", [False, True])
def test_a_square_with_a_square_hole_is_its_closed_form(reverse):
    """Even-odd: the inner square is a hole whichever way it runs; the distance is exact,
    max(outer box, -inner box) (the ring's boundary is the two squares)."""
    ev = Evaluator(curve_graph([square(0.5), square(0.2, reverse)]))
    for x, y, z in plane_points(400, 0.8) + [(0.0, 0.0, 0.0), (0.35, 0.0, 0.0)]:
        want = max(box2(x, y, 0.5, 0.5), -box2(x, y, 0.2, 0.2))
        assert ev.distance((x, y, z)) == pytest.approx(want, abs=1e-12)
    assert ev.distance((0.0, 0.0, 0.0)) == pytest.approx(0.2)   # in the hole: outside
    assert ev.distance((0.35, 0.0, 0.0)) == pytest.approx(-0.15)


def test_open_polylines_are_strokes_and_fill_off_outlines_everything():
    stroke = {"closed": False, "points": [[-0.5, 0.0], [0.5, 0.0]]}
    ev = Evaluator(curve_graph([stroke], thickness=0.1))
    for x, y, z in plane_points(200, 1.0):
        seg = math.hypot(max(abs(x) - 0.5, 0.0), y)
        assert ev.distance((x, y, z)) == pytest.approx(seg - 0.1, abs=1e-12)
    ring = Evaluator(curve_graph([square(0.5)], thickness=0.05, fill=False))
    for x, y, z in plane_points(200, 1.0):
        assert ring.distance((x, y, z)) == pytest.approx(abs(box2(x, y, 0.5, 0.5)) - 0.05, abs=1e-12)


def test_values_are_validated_on_their_node():
    def problems(value):
        g = curve_graph(value)
        return [(p.node, p.message) for p in g.validate()]
    assert problems([square(0.5)]) == []
    for value, words in [
        ("square", "must be a list of polylines"),
        ([{"closed": True, "points": [[0, 0], [1, 0]]}], "needs at least 3"),
        ([{"closed": False, "points": [[0, 0]]}], "needs at least 2"),
        ([{"closed": "yes", "points": [[0, 0], [1, 0]]}], "true or false"),
        ([{"points": [[0, 0], [1, "a"]]}], "two numbers"),
        ([{"points": [[0, 0], [1, float("nan")]]}], "finite"),
        ([{"points": [[0, 0], [1, 1]], "radius": 2}], "unknown key"),
        ([], "the curve is empty"),
        ([{"closed": True, "points": [[math.cos(k), math.sin(k)] for k in range(polylines.MAX_ENTRIES)]}],
         f"more than the {polylines.MAX_ENTRIES} entries"),
    ]:
        found = problems(value)
        assert found and found[0][0] == "c" and words in found[0][1], (value if len(str(value)) < 80 else words, found)


def test_scene_files_keep_the_points():
    g = curve_graph([square(0.5), {"closed": False, "points": [[0.1, 0.2], [0.3, 0.4]]}], thickness=0.03)
    again = Graph.loads(g.dumps())
    assert again.nodes["c"].params == g.nodes["c"].params
    assert again.dumps() == g.dumps()


def test_bounds_frame_the_points_and_the_strokes():
    g = curve_graph([square(0.5), {"closed": False, "points": [[0.0, 0.0], [1.0, 0.7]]}], half_height=0.2,
                    thickness=0.1)
    lo, hi = g.bounds()
    assert lo == pytest.approx((-0.6, -0.6, -0.2)) and hi == pytest.approx((1.1, 0.8, 0.2))


def test_glsl_text_depends_on_the_capacity_not_the_points():
    from glsl.scene import codegen
    a = codegen.generate(curve_graph([square(0.5)]))
    b = codegen.generate(curve_graph([square(0.7), square(0.1)]))
    assert a.source == b.source and a.pack() != b.pack()  # 4 and 8 segments: one capacity of 16
    big = codegen.generate(curve_graph([{"closed": True, "points": [[math.cos(k), math.sin(k)] for k in range(40)]}]))
    assert big.source != a.source and "sdf_params[" in big.source
    assert big.block_size >= 64
    uni = codegen.generate(curve_graph([square(0.5)]), params="uniforms").source
    assert "uniform vec4 u1_polylines[16];" in uni
    const = codegen.generate(curve_graph([square(0.5)]), params="constants").source
    assert "const vec4 u1_polylines[16] = vec4[16](" in const


@pytest.mark.gpu
def test_cpu_and_gpu_agree_where_pieces_are_skipped(renderer):
    """Long polylines come to the GPU in pieces that it skips when their boxes are no nearer:
    the distance is the same as the CPU's, which visits every segment, near and far."""
    def blob(n, r0, wobble, phase, reverse=False):
        pts = [[(r0 + wobble * math.sin(7 * t + phase)) * math.cos(t), (r0 + wobble * math.sin(7 * t + phase)) * math.sin(t)]
               for t in (2 * math.pi * k / n for k in range(n))]
        return {"closed": True, "points": pts[::-1] if reverse else pts}
    lines = [blob(300, 0.6, 0.08, 0.0), blob(170, 0.25, 0.05, 1.0, reverse=True),
             {"closed": False, "points": [[0.9 + 0.01 * k, 0.3 * math.sin(k / 9)] for k in range(90)]}]
    from sdf_nodes.catalog import CATALOG
    P = CATALOG["curve"].resolve({"polylines": lines})
    assert len(P.polylines.pieces) > 20
    g = curve_graph(lines, half_height=0.3, thickness=0.03)
    pts = [(RNG.uniform(-3.0, 3.0), RNG.uniform(-3.0, 3.0), RNG.uniform(-0.5, 0.5)) for _ in range(1000)]
    pts += [(RNG.uniform(-1.0, 1.9), RNG.uniform(-0.9, 0.9), RNG.uniform(-0.4, 0.4)) for _ in range(3000)]
    cpu = Evaluator(g).distances(pts)
    gpu = renderer.probe(g, pts)
    assert max(abs(a - b) for a, b in zip(cpu, gpu)) < 2e-5


@pytest.mark.gpu
def test_cpu_and_gpu_agree(renderer):
    from oracles import PROFILE_SHAPES
    lines = PROFILE_SHAPES["curve"][0]["polylines"]
    for fill in (True, False):
        g = curve_graph(lines, half_height=0.3, thickness=0.04, fill=fill)
        pts = [(RNG.uniform(-0.8, 0.8), RNG.uniform(-0.8, 0.8), RNG.uniform(-0.5, 0.5)) for _ in range(3000)]
        cpu = Evaluator(g).distances(pts)
        gpu = renderer.probe(g, pts)
        assert max(abs(a - b) for a, b in zip(cpu, gpu)) < 2e-5


def test_the_glsl_of_every_mode_compiles(tmp_path):
    from conftest import validate_glsl
    from glsl.export import exporters
    from glsl.scene import codegen
    g = curve_graph([square(0.5), square(0.2), {"closed": False, "points": [[0.0, 0.6], [0.4, 0.7]]}], half_height=0.2)
    main = "\nout vec4 o;\nvoid main() { o = mapMaterial(vec3(0.0)) + vec4(map(vec3(1.0))); }\n"
    sources = [exporters.snippet(g, params=params) for params in ("uniforms", "constants")]
    sources.append(codegen.generate(g, params="block").source)
    for source in sources:
        ok, out = validate_glsl("#version 330 core\n" + source + main, tmp_path=tmp_path)
        assert ok, out


# --- Blender curves and text through the add-on ---------------------------------------------------

def _bpy():
    return pytest.importorskip("bpy")


@pytest.fixture
def bscene():
    _bpy()
    import blender_env
    blender_env.registered()
    return blender_env.fresh_file()


def _curve_node(obj, half_height=0.1):
    import blender_env
    tree = blender_env.new_tree()
    c = blender_env.add(tree, "curve", name="Outline")
    c.sdf_polylines_object = obj
    x = blender_env.add(tree, "extrude", name="Extrude", half_height=half_height)
    blender_env.link(tree, c, x)
    blender_env.output(tree, x)
    return tree, c


def _graph(tree):
    from sdf_raymarch.addon.node_tree import convert
    return convert.tree_to_graph(tree)[0]


def _link(obj):
    import bpy
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _bezier(p0, p1, p2, p3, t):
    s = 1.0 - t
    return tuple(s * s * s * a + 3 * s * s * t * b + 3 * s * t * t * c + t * t * t * d
                 for a, b, c, d in zip(p0, p1, p2, p3))


@pytest.mark.blender
def test_a_bezier_curve_against_dense_samples_of_the_curve(bscene):
    """The node's polylines are Blender's points at the spline's resolution; the distance is
    within the stated flattening bound of the distance to the true Bézier curve (dense samples,
    4000 per span, their own error below 1e-6 here), inside and out."""
    import bpy
    from sdf_raymarch.addon.node_tree import curves
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator as BEvaluator
    cu = bpy.data.curves.new("Blob", "CURVE")
    cu.dimensions = "2D"
    cu.resolution_u = 8
    sp = cu.splines.new("BEZIER")
    sp.bezier_points.add(3)
    sp.use_cyclic_u = True
    ctrl = [((0.0, -0.6), (-0.5, -0.6), (0.5, -0.6)), ((0.7, 0.0), (0.7, -0.4), (0.7, 0.3)),
            ((0.0, 0.5), (0.6, 0.9), (-0.4, 0.2)), ((-0.6, 0.0), (-0.8, 0.4), (-0.6, -0.4))]
    for bp, (co, left, right) in zip(sp.bezier_points, ctrl):
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.co, bp.handle_left, bp.handle_right = (*co, 0.0), (*left, 0.0), (*right, 0.0)
    obj = _link(bpy.data.objects.new("Blob", cu))
    tree, node = _curve_node(obj, half_height=1e6)  # tall: the profile itself at z = 0
    g = _graph(tree)
    assert g.validate() == []
    lines = g.nodes["Outline"].params["polylines"]
    assert len(lines) == 1 and lines[0]["closed"] and len(lines[0]["points"]) == 4 * 8
    bound, res = curves.flattening_bound(obj)
    assert res == 8 and 0.0 < bound < 0.05
    dense = []
    for k in range(4):
        a, b = sp.bezier_points[k], sp.bezier_points[(k + 1) % 4]
        dense += [_bezier(a.co.xy, a.handle_right.xy, b.handle_left.xy, b.co.xy, i / 4000) for i in range(4000)]
    ev = BEvaluator(g)
    worst = 0.0
    for _ in range(300):
        x, y = RNG.uniform(-1.0, 1.0), RNG.uniform(-1.0, 1.0)
        true = min(math.hypot(x - px, y - py) for px, py in dense)
        inside = False
        for (x0, y0), (x1, y1) in zip(dense, dense[1:] + dense[:1]):
            if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
                inside = not inside
        true = -true if inside else true
        err = abs(ev.distance((x, y, 0.0)) - true)
        worst = max(worst, err)
        assert err <= bound + 1e-5, (x, y, err, bound)
    print(f"Bezier at resolution 8: largest error {worst:.2e}, stated bound {bound:.2e}")
    assert worst > 0.05 * bound  # the bound is not vacuous


@pytest.mark.blender
def test_problems_on_the_node(bscene):
    import bpy
    tree, node = _curve_node(None)

    def messages():
        return [p.message for p in _graph(tree).validate() if p.node == "Outline"]
    assert messages() == ["choose the curve or text object this profile follows"]
    mesh_obj = _link(bpy.data.objects.new("Mesh", bpy.data.meshes.new("Mesh")))
    node.sdf_polylines_object = mesh_obj
    assert ["is a mesh object: choose a curve or text object" in m for m in messages()] == [True]
    empty = _link(bpy.data.objects.new("Empty curve", bpy.data.curves.new("E", "CURVE")))
    node.sdf_polylines_object = empty
    assert ["'Empty curve' is empty" in m for m in messages()] == [True]
    cu = bpy.data.curves.new("Bent", "CURVE")
    cu.dimensions = "3D"
    sp = cu.splines.new("POLY")
    sp.points.add(2)
    for pt, co in zip(sp.points, [(0, 0, 0, 1), (1, 0, 0.5, 1), (1, 1, 0, 1)]):
        pt.co = co
    node.sdf_polylines_object = _link(bpy.data.objects.new("Bent", cu))
    assert ["'Bent' is not flat" in m for m in messages()] == [True]
    sp.points[1].co = (1, 0, 0, 1)
    cu.update_tag()
    assert messages() == []
    g = _graph(tree)
    assert g.nodes["Outline"].params["polylines"] == [{"closed": False, "points": [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]}]
    text = bpy.data.curves.new("Blank", "FONT")
    text.body = "  "
    node.sdf_polylines_object = _link(bpy.data.objects.new("Blank", text))
    assert ["'Blank' is empty: it has no characters" in m for m in messages()] == [True]


def _sdf_text():
    import bpy
    cu = bpy.data.curves.new("Sign", "FONT")
    cu.body = "SDF"
    cu.align_x = "CENTER"
    return _link(bpy.data.objects.new("Sign", cu))


@pytest.mark.blender
@pytest.mark.gpu
def test_text_sdf_extruded_renders_and_bakes_closed_with_the_counter_open(bscene):
    """"SDF" in Blender's own font: three letters, the D's counter a hole. The bake is a closed
    manifold of three pieces of genus 0, 1 and 0 (Euler characteristic 2·3 − 2·1 = 4), and a ray
    along Z through the counter's middle meets nothing; the render shows the letters."""
    from sdf_raymarch.glsl.mesh import bake
    from sdf_raymarch.glsl.render.renderer import Renderer
    from sdf_raymarch.sdf_nodes.evaluate import Evaluator as BEvaluator
    obj = _sdf_text()
    tree, node = _curve_node(obj)
    g = _graph(tree)
    assert g.validate() == []
    lines = g.nodes["Outline"].params["polylines"]
    assert len(lines) == 4 and all(p["closed"] for p in lines)  # S, D, its counter, F
    # the D's counter: the polyline inside another one
    boxes = [(min(q[0] for q in p["points"]), min(q[1] for q in p["points"]),
              max(q[0] for q in p["points"]), max(q[1] for q in p["points"])) for p in lines]
    inner = [b for b in boxes if any(o is not b and o[0] < b[0] and o[1] < b[1] and o[2] > b[2] and o[3] > b[3]
                                     for o in boxes)]
    assert len(inner) == 1
    cx, cy = (inner[0][0] + inner[0][2]) / 2, (inner[0][1] + inner[0][3]) / 2
    ev = BEvaluator(g)
    assert all(ev.distance((cx, cy, z)) > 0.02 for z in (-1.0, -0.1, -0.05, 0.0, 0.05, 0.1, 1.0))
    assert ev.distance(((boxes[1][0] + boxes[1][2]) / 2, inner[0][1] - 0.03, 0.0)) < 0  # the D's bowl
    with Renderer() as r:
        image = r.render(g, 96, 48)
        mesh = bake.bake(g, resolution=160, renderer=r)
    assert mesh.topology_problems() == []
    t = mesh.triangles
    edges = {tuple(sorted((t[n + a], t[n + b]))) for n in range(0, len(t), 3) for a, b in ((0, 1), (1, 2), (2, 0))}
    euler = mesh.vertex_count - len(edges) + mesh.triangle_count
    parent = list(range(mesh.vertex_count))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for a, b in edges:
        parent[find(a)] = find(b)
    pieces = len({find(i) for i in range(mesh.vertex_count)})
    assert pieces == 3 and euler == 4, (pieces, euler)
    v = mesh.vertices
    near = [i for i in range(0, len(v), 3) if math.hypot(v[i] - cx, v[i + 1] - cy) < 0.5 * (inner[0][2] - inner[0][0]) - 0.02]
    assert near == []  # nothing baked in the counter
    covered = sum(1 for i in range(0, len(image.stats), 4) if image.stats[i + 2] > 0.5)
    assert 0.05 < covered / (96 * 48) < 0.9


@pytest.mark.blender
def test_scene_files_with_outlines_come_into_blender_and_back(bscene):
    """An imported Curve node holds its points (no object needed); at its default too."""
    from sdf_raymarch.addon.node_tree import convert
    from sdf_raymarch.sdf_nodes import Graph as BGraph
    for lines in ([square(0.5), {"closed": False, "points": [[0.0, 0.0], [0.5, 0.25]]}], None):
        g = BGraph()
        g.add("c", "curve", **({"polylines": lines} if lines else {}))
        g.output = g.add("x", "extrude", shape="c")
        tree, messages = convert.graph_to_tree(g)
        assert messages == []
        back, _ = convert.tree_to_graph(tree)
        assert back.validate() == []
        assert back.nodes["c"].params == g.nodes["c"].params


@pytest.mark.blender
def test_typing_into_the_text_refreshes_the_tree(bscene):
    import bpy
    from sdf_raymarch.addon.node_tree import events
    obj = _sdf_text()
    tree, node = _curve_node(obj)
    seen = []

    def listener(t):
        seen.append(t.name)
    events.subscribe(listener)
    try:
        bpy.context.view_layer.update()
        seen.clear()
        obj.data.body = "SDFO"
        bpy.context.view_layer.update()
        assert tree.name in seen
    finally:
        events.unsubscribe(listener)
    lines = _graph(tree).nodes["Outline"].params["polylines"]
    assert len(lines) == 6  # S, D and its counter, F, O and its counter


@pytest.mark.blender
def test_the_curve_is_read_as_evaluated_with_its_modifiers(bscene):
    """A closed poly square tapered by a Simple Deform modifier: the profile is the trapezoid."""
    import bpy
    cu = bpy.data.curves.new("Square", "CURVE")
    cu.dimensions = "2D"
    sp = cu.splines.new("POLY")
    sp.points.add(3)
    sp.use_cyclic_u = True
    for pt, co in zip(sp.points, [(-1, -1, 0, 1), (1, -1, 0, 1), (1, 1, 0, 1), (-1, 1, 0, 1)]):
        pt.co = co
    obj = _link(bpy.data.objects.new("Square", cu))
    tree, node = _curve_node(obj)
    assert _graph(tree).nodes["Outline"].params["polylines"] == [square(1.0)]
    m = obj.modifiers.new("Taper", "SIMPLE_DEFORM")
    m.deform_method, m.deform_axis, m.factor = "TAPER", "Y", 0.5
    lines = _graph(tree).nodes["Outline"].params["polylines"]
    assert lines == [{"closed": True, "points": [[-0.75, -1.0], [0.75, -1.0], [1.25, 1.0], [-1.25, 1.0]]}]
