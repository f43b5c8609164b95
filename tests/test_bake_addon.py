"""The "Bake SDF to Mesh" operator in bpy 5.0.1 (background mode).

Each test runs a script in its own Python process: the add-on imports its siblings relatively
(`from ..glsl import ...`), so the checkout is imported as a package (`sdf_raymarch`, through a
symlink), as Blender imports the extension, and registering classes there leaves this process
alone.
"""
import json
import os
import subprocess
import sys
import textwrap

import pytest

from conftest import PYTHON, ROOT

pytestmark = [pytest.mark.blender, pytest.mark.gpu]

PRELUDE = textwrap.dedent("""
    import json, os, sys, tempfile
    tmp = tempfile.mkdtemp()
    os.symlink(sys.argv[1], os.path.join(tmp, "sdf_raymarch"))
    sys.path.insert(0, tmp)
    import bpy
    from sdf_raymarch.addon.operators import bake
    from sdf_raymarch.glsl.mesh import bake as mesh
    from sdf_raymarch.sdf_nodes import Graph

    def box_minus_sphere():
        g = Graph()
        g.add("box", "box", half_size=[1, 1, 1])
        g.add("ball", "sphere", center=[0, 0, 1], radius=0.6)
        g.output = g.add("cut", "subtraction", a="box", b="ball")
        return g

    def run(**props):
        try:
            return sorted(bpy.ops.sdf.bake_mesh(**props)), None
        except RuntimeError as e:  # an operator's ERROR report, in background mode
            return None, str(e).strip()

    bake.register()
    out = {}
""")


def run_script(body, tmp_path):
    pytest.importorskip("bpy")  # the script needs it, not this process; skip where it is absent
    script = tmp_path / "script.py"
    script.write_text(PRELUDE + textwrap.dedent(body) + "\nprint('RESULT ' + json.dumps(out))\n")
    python = PYTHON if os.path.exists(PYTHON) else sys.executable
    r = subprocess.run([python, str(script), ROOT], capture_output=True, text=True, timeout=300)
    lines = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")]
    assert r.returncode == 0 and lines, r.stdout[-2000:] + r.stderr[-2000:]
    return json.loads(lines[-1][len("RESULT "):])


def test_operator_builds_the_baked_mesh(tmp_path):
    out = run_script("""
        g = box_minus_sphere()
        bake.graph_source = lambda context: g
        for shading in ("SMOOTH", "FLAT"):
            result, error = run(resolution=24, shading=shading, name="Cut " + shading)
            ob = bpy.context.view_layer.objects.active
            me = ob.data
            ref = mesh.bake(g, 24, normals=shading.lower())
            co = [0.0] * (3 * len(me.vertices))
            me.vertices.foreach_get("co", co)
            idx = [0] * len(me.loops)
            me.loops.foreach_get("vertex_index", idx)
            out[shading] = {
                "result": result, "error": error, "name": ob.name, "selected": ob.select_get(),
                "vertices": len(me.vertices), "faces": len(me.polygons), "edges": len(me.edges),
                "ref_vertices": ref.vertex_count, "ref_faces": ref.triangle_count,
                "same_co": co == list(ref.vertices), "same_loops": idx == list(ref.triangles),
                "triangles": all(p.loop_total == 3 for p in me.polygons),
                "smooth": all(p.use_smooth for p in me.polygons),
                "valid": not me.validate(),
                "normal_error": max(
                    max(abs(a - b) for a, b in zip(me.loops[i].normal, ref.normals[3 * idx[i]:3 * idx[i] + 3]))
                    for i in range(0, len(idx), 97)) if shading == "SMOOTH" else None,
            }
    """, tmp_path)
    for shading in ("SMOOTH", "FLAT"):
        o = out[shading]
        assert o["result"] == ["FINISHED"], o["error"]
        assert o["name"] == f"Cut {shading}" and o["selected"]
        assert (o["vertices"], o["faces"]) == (o["ref_vertices"], o["ref_faces"]) and o["faces"] > 1000
        assert o["same_co"] and o["same_loops"] and o["triangles"] and o["valid"]
        # Closed: Euler's formula V - E + F = 2 for this genus-0 shape.
        assert o["vertices"] - o["edges"] + o["faces"] == 2
        assert o["smooth"] == (shading == "SMOOTH")
    assert out["SMOOTH"]["normal_error"] < 1e-3  # Blender's corner normals are the baked ones


def test_operator_bounds_and_errors(tmp_path):
    out = run_script("""
        g = Graph()
        g.output = g.add("ground", "plane")
        bake.graph_source = lambda context: g
        out["unbounded"] = run(resolution=16)
        out["clipped"] = run(resolution=16, use_bounds=True, bounds_min=(-1, -1, -1), bounds_max=(1, 1, 0.5))
        out["clipped_faces"] = len(bpy.context.view_layer.objects.active.data.polygons)
        out["flat_box"] = run(resolution=16, use_bounds=True, bounds_min=(-1, -1, -1), bounds_max=(1, -1, 1))

        def broken(context):
            raise ValueError("not this")
        bake.graph_source = broken
        out["other"] = run(resolution=16)

        # The default source: the scene's chosen tree through addon.convert.
        bake.graph_source = bake.scene_graph
        out["no_tree"] = run(resolution=16)
        class Props(bpy.types.PropertyGroup):
            tree: bpy.props.PointerProperty(type=bpy.types.NodeTree)
        bpy.utils.register_class(Props)
        bpy.types.Scene.sdf_raymarch = bpy.props.PointerProperty(type=Props)
        bpy.context.scene.sdf_raymarch.tree = bpy.data.node_groups.new("T", "GeometryNodeTree")
        try:
            from sdf_raymarch.addon.node_tree import convert
            out["converter"] = "present"
        except ImportError:
            out["converter"] = run(resolution=16)
        bake.unregister()
        out["unregistered"] = not hasattr(bpy.types, "SDF_OT_bake_mesh") and "bake_mesh" not in dir(bpy.ops.sdf)
    """, tmp_path)
    assert out["unbounded"][0] is None and "unbounded" in out["unbounded"][1]
    assert out["clipped"][0] == ["FINISHED"] and out["clipped_faces"] > 0
    assert out["flat_box"][0] is None and "y1 > y0" in out["flat_box"][1]
    assert out["other"][0] is None and "could not read the SDF tree: ValueError: not this" in out["other"][1]
    assert out["no_tree"][0] is None and "no SDF tree chosen" in out["no_tree"][1]
    if out["converter"] != "present":
        assert out["converter"][0] is None and "no node-tree converter" in out["converter"][1]
    assert out["unregistered"]


def test_operator_bakes_colours_and_sharp_edges(tmp_path):
    out = run_script("""
        g = Graph()
        g.add("block", "box", center=[-0.3, 0, 0], half_size=[0.6, 0.5, 0.4], color=[0.8, 0.1, 0.05])
        g.add("ball", "sphere", center=[0.4, 0.1, 0.1], radius=0.5, color=[0.1, 0.3, 0.9])
        g.output = g.add("u", "union", a="block", b="ball")
        bake.graph_source = lambda context: g
        result, error = run(resolution=24, method="DUAL_CONTOURING", shading="FLAT", colors=True)
        me = bpy.context.view_layer.objects.active.data
        ref = mesh.bake(g, 24, normals="flat", method="dual_contouring", colors=True)
        attr = me.color_attributes.get("Color")
        cols = [0.0] * (4 * len(me.loops))
        attr.data.foreach_get("color", cols)
        mat = me.materials[0]
        links = [(l.from_node.bl_idname, l.to_socket.name) for l in mat.node_tree.links]
        out["dc"] = {
            "result": result, "error": error, "faces": len(me.polygons), "ref_faces": ref.triangle_count,
            "domain": attr.domain, "type": attr.data_type,
            "match": all(abs(cols[4 * (3 * f + q) + a] - ref.face_colors[3 * f + a]) < 1e-6
                         for f in range(ref.triangle_count) for q in range(3) for a in range(3)),
            "materials": len(me.materials), "reads": ("ShaderNodeVertexColor", "Base Color") in links,
            "layer": mat.node_tree.nodes["SDF Colour"].layer_name,
            "valid": not me.validate(),
        }
        run(resolution=16, colors=True)
        out["reused"] = bpy.context.view_layer.objects.active.data.materials[0] == mat
        run(resolution=16, colors=False)
        me2 = bpy.context.view_layer.objects.active.data
        out["plain"] = (len(me2.color_attributes), len(me2.materials))
    """, tmp_path)
    o = out["dc"]
    assert o["result"] == ["FINISHED"], o["error"]
    assert o["faces"] == o["ref_faces"] and o["valid"]
    assert (o["domain"], o["type"]) == ("CORNER", "FLOAT_COLOR") and o["match"]
    assert o["materials"] == 1 and o["reads"] and o["layer"] == "Color"
    assert out["reused"] and out["plain"] == [0, 0]


def test_operator_materials_per_colour_and_quads(tmp_path):
    """Materials "One per Colour": a material per distinct colour, each face the one of its
    colour; Quads: dual contouring's quads come back where they are flat, the mesh stays
    closed and no quad spans the colour border."""
    out = run_script("""
        g = Graph()
        g.add("block", "box", center=[-0.5, 0, 0], half_size=[0.5, 0.5, 0.5], color=[0.8, 0.1, 0.05])
        g.add("other", "box", center=[0.5, 0, 0], half_size=[0.5, 0.5, 0.5], color=[0.1, 0.3, 0.9])
        g.output = g.add("u", "union", a="block", b="other")
        bake.graph_source = lambda context: g
        result, error = run(resolution=16, method="DUAL_CONTOURING", shading="FLAT", colors=True,
                            materials="PER_COLOR", quads=True)
        me = bpy.context.view_layer.objects.active.data
        ref = mesh.bake(g, 16, normals="flat", method="dual_contouring", colors=True)
        import bmesh
        bm = bmesh.new()
        bm.from_mesh(me)
        out["r"] = {
            "result": result, "error": error,
            "materials": sorted(m.name for m in me.materials),
            "colours": sorted(tuple(round(c, 3) for c in m.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value[:3])
                              for m in me.materials),
            # each face's material matches the side of x = 0 it lies on
            "sides": all((p.center.x < 0) == (me.materials[p.material_index].diffuse_color[0] > 0.5)
                         for p in me.polygons if abs(p.center.x) > 1e-3),
            "quads": sum(len(p.vertices) == 4 for p in me.polygons),
            "tris": sum(len(p.vertices) == 3 for p in me.polygons),
            "faces": len(me.polygons), "triangles": ref.triangle_count,
            "closed": all(e.is_manifold for e in bm.edges),
        }
        bm.free()
    """, tmp_path)
    r = out["r"]
    assert r["result"] == ["FINISHED"], r["error"]
    assert len(r["materials"]) == 2 and all(n.startswith("SDF Bake #") for n in r["materials"])
    assert r["colours"] == [[0.1, 0.3, 0.9], [0.8, 0.1, 0.05]] and r["sides"]
    # Quads everywhere but where a pair is bent across an edge of the boxes or split by the
    # colour border (Tris to Quads joins near-planar pairs of one colour only).
    assert r["quads"] + r["tris"] == r["faces"] and 2 * r["quads"] + r["tris"] == r["triangles"]
    assert r["quads"] >= 0.85 * r["faces"] and r["closed"]


def test_operator_options_voxel_size_bounds_object_simplify_auto_smooth(tmp_path):
    out = run_script("""
        g = Graph()
        g.output = g.add("b", "box", half_size=[1.0, 0.5, 0.25])
        bake.graph_source = lambda context: g
        result, error = run(sizing="VOXEL", voxel_size=0.1, method="DUAL_CONTOURING", shading="AUTO",
                            tolerance=0.001, colors=False)
        me = bpy.context.view_layer.objects.active.data
        ref = mesh.bake(g, mesh.resolution_for_voxel(g, 0.1), normals="flat", method="dual_contouring")
        out["voxel"] = {"result": result, "error": error, "faces": len(me.polygons),
                        "unsimplified": ref.triangle_count, "voxel": ref.grid.voxel,
                        "smooth": all(p.use_smooth for p in me.polygons),
                        "sharp": sum(1 for e in me.attributes["sharp_edge"].data if e.value)
                                 if "sharp_edge" in me.attributes else 0,
                        "valid": not me.validate()}
        # A cube of side 2 moved to x = 0.5 and scaled by 0.5 in x: world box x from 0 to 1.
        cm = bpy.data.meshes.new("ClipMesh")
        cm.from_pydata([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], [], [])
        clip = bpy.data.objects.new("ClipBox", cm)
        clip.location = (0.5, 0, 0)
        clip.scale = (0.5, 1, 1)
        bpy.context.collection.objects.link(clip)
        bpy.context.view_layer.update()
        result, error = run(resolution=24, bounds_object="ClipBox", colors=False)
        me = bpy.context.view_layer.objects.active.data
        xs = [v.co.x for v in me.vertices]
        out["clip"] = {"result": result, "error": error, "min_x": min(xs), "max_x": max(xs)}
        out["missing"] = run(resolution=24, bounds_object="Nope")
        out["target"] = run(resolution=32, method="DUAL_CONTOURING", target_triangles=300, colors=False)
        out["target_faces"] = len(bpy.context.view_layer.objects.active.data.polygons)
    """, tmp_path)
    o = out["voxel"]
    assert o["result"] == ["FINISHED"], o["error"]
    assert o["voxel"] == pytest.approx(0.1, rel=0.05)
    assert o["faces"] < o["unsimplified"] / 10 and o["valid"] and o["smooth"]
    assert o["sharp"] >= 12  # the box's 12 edges, at least one mesh edge each, are sharp
    c = out["clip"]
    assert c["result"] == ["FINISHED"], c["error"]
    assert c["min_x"] > -0.01 and c["max_x"] <= 1.0 + 1e-6  # the box from x = 0 to 1 clips the bake
    assert out["missing"][0] is None and "no object 'Nope'" in out["missing"][1]
    assert out["target"][0] == ["FINISHED"] and out["target_faces"] <= 300


def test_cycles_render_of_the_bake_matches_the_sdf_engine(tmp_path):
    """The flat-lit test scene: two boxes of two colours with coplanar tops, seen straight down
    by an orthographic camera, lit by a uniform white sky and nothing else (SDF engine: sun off,
    no AO, no shadows, sky white of strength 1, so a top face shows its albedo; Cycles: a white
    world, which gives a Lambertian top face its albedo too). The bake's colour attribute and
    material must make the two images agree: mean difference under 4/255 (the issue's bound;
    the silhouettes' anti-aliasing is most of what differs)."""
    out = run_script("""
        import OpenImageIO as oiio
        from sdf_raymarch.glsl.render.renderer import Renderer
        for o in list(bpy.data.objects):  # the startup cube, light and camera
            bpy.data.objects.remove(o)
        W = H = 48
        g = Graph()
        g.add("red", "box", center=[-0.35, 0, 0], half_size=[0.5, 0.6, 0.3], color=[0.8, 0.1, 0.05])
        g.add("blue", "box", center=[0.45, 0.1, 0.0], half_size=[0.4, 0.4, 0.3], color=[0.1, 0.3, 0.9])
        g.output = g.add("u", "union", a="red", b="blue")
        g.sections["camera"] = {"type": "orthographic", "location": [0, 0, 5], "rotation": [0, 0, 0],
                                "ortho_scale": 2.4}
        bake.graph_source = lambda context: g
        out["bake"] = run(resolution=48, method="DUAL_CONTOURING", shading="FLAT", colors=True)
        sc = bpy.context.scene
        cam_data = bpy.data.cameras.new("Cam")
        cam_data.type, cam_data.ortho_scale = "ORTHO", 2.4
        cam = bpy.data.objects.new("Cam", cam_data)
        cam.location, cam.rotation_euler = (0, 0, 5), (0, 0, 0)
        sc.collection.objects.link(cam)
        sc.camera = cam
        sc.render.engine = "CYCLES"
        sc.cycles.samples, sc.cycles.device = 16, "CPU"
        sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = W, H, 100
        sc.render.film_transparent = True  # background 0, as the SDF render's black background
        world = bpy.data.worlds.new("White")
        sc.world = world
        world.use_nodes = True
        world.node_tree.nodes["Background"].inputs["Color"].default_value = (1, 1, 1, 1)
        world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
        if hasattr(sc.render.image_settings, "media_type"):  # Blender 5.0+ asks for it first
            sc.render.image_settings.media_type = "MULTI_LAYER_IMAGE"
        sc.render.image_settings.file_format = "OPEN_EXR_MULTILAYER"  # linear, as the SDF image
        sc.render.filepath = os.path.join(tmp, "cycles.exr")
        bpy.ops.render.render(write_still=True)
        inp = oiio.ImageInput.open(sc.render.filepath)
        names = list(inp.spec().channelnames)
        px = inp.read_image(0, 0, 0, len(names), "float")
        inp.close()
        idx = [names.index(f"ViewLayer.Combined.{c}") for c in "RGB"]
        cycles = [[float(px[y][x][i]) for i in idx] for y in range(H) for x in range(W)]  # top row first
        with Renderer() as r:
            img = r.render(g, W, H, ao=False, shadows="off", sun_strength=0.0, sky_color=(1.0, 1.0, 1.0),
                           sky_strength=1.0, background=(0.0, 0.0, 0.0), samples=16)
        c = img.color  # bottom row first
        sdf = [[c[4 * ((H - 1 - y) * W + x) + i] for i in range(3)] for y in range(H) for x in range(W)]
        diffs = [abs(a - b) for p, q in zip(cycles, sdf) for a, b in zip(p, q)]
        out["mean255"] = 255 * sum(diffs) / len(diffs)
        out["covered"] = sum(1 for p in sdf if max(p) > 0.01) / len(sdf)
        out["red"] = [cycles[(H // 2) * W + W // 4], sdf[(H // 2) * W + W // 4]]
    """, tmp_path)
    assert out["bake"][0] == ["FINISHED"], out["bake"][1]
    assert out["covered"] > 0.2  # the boxes fill a good part of the frame: the mean is about them
    assert out["mean255"] < 4.0
    cycles, sdf = out["red"]
    assert cycles == pytest.approx([0.8, 0.1, 0.05], abs=0.01) and sdf == pytest.approx([0.8, 0.1, 0.05], abs=0.01)
