"""The GLSL exports: every format compiles for its stage and version, the Shadertoy and WebGL
shaders draw the renderer's picture, the HTML page does so in a real browser, user text stays
in comments, and the CLI fails in one line.

Tolerances. The exports trace the renderer's own shading code (raymarch.glsl); what differs is
the camera ray: the renderer unprojects pixels through float32 inverse view-projection
matrices, the exports evaluate Blender's camera model from its parameters (so they fit any
canvas). Both give the same rays to about 1e-7 relative, which moves no shaded pixel by a
visible amount but can flip a pixel whose ray grazes a silhouette or a shadow edge from hit to
miss: a whole-pixel jump of up to ~170 levels, on a handful of pixels (measured: 2 of 19200
channel values at 160x120, mean |diff| 0.013/255). So the pictures must agree to a mean
absolute difference under 1/255, with 99.5% of channel values within 8/255 (leaving room for
~0.5% of pixels to flip). Software WebGL in Chromium (SwiftShader, its own shader compiler and
transcendental functions) is held to the issue's mean < 2/255 and 99% within 8/255 (measured:
mean 0.003/255 at 640x480).
"""
import base64
import json
import os
import re
import shutil
import subprocess
import tempfile
from array import array

import pytest

from conftest import validate_glsl
from glsl.export import exporters as export_mod
from glsl.scene import codegen, library
from glsl.export.exporters import ExportError, comment_text, export, webgl_program
from scenes import graph_for, random_graph
from sdf_nodes import CATALOG, Graph, SceneError

# Shadertoy's WebGL 2 prelude as shadertoy.com puts it around the Image tab (the inputs it
# declares, the prototype of mainImage, its output and main), so the export is checked
# against what it will really be pasted into.
SHADERTOY_PRELUDE = """#version 300 es
#ifdef GL_ES
precision highp float;
precision highp int;
precision mediump sampler3D;
#endif
uniform vec3 iResolution;
uniform float iTime;
uniform float iChannelTime[4];
uniform vec4 iMouse;
uniform vec4 iDate;
uniform float iSampleRate;
uniform vec3 iChannelResolution[4];
uniform int iFrame;
uniform float iTimeDelta;
uniform float iFrameRate;
uniform sampler2D iChannel0;
uniform sampler2D iChannel1;
uniform sampler2D iChannel2;
uniform sampler2D iChannel3;
void mainImage(out vec4 c, in vec2 f);
"""
SHADERTOY_POSTLUDE = """
out vec4 fragColor_out;
void main() {
    vec4 color = vec4(1e20);
    mainImage(color, gl_FragCoord.xy);
    fragColor_out = vec4(color.xyz, 1.0);
}
"""
SNIPPET_MAIN = """
out vec4 outColor;
void main() {
    vec3 p = vec3(gl_FragCoord.xy * 0.01, 0.5);
    outColor = vec4(map(p), mapMaterial(p).yzw);
}
"""
SNIPPET_MAIN_NO_MATERIAL = """
out vec4 outColor;
void main() { outColor = vec4(map(vec3(gl_FragCoord.xy * 0.01, 0.5))); }
"""


def shadertoy_wrapped(source):
    return SHADERTOY_PRELUDE + source + SHADERTOY_POSTLUDE


def check(source, stage="frag"):
    ok, log = validate_glsl(source, stage)
    assert ok, log + "\n" + "\n".join(f"{i + 1:4} {l}" for i, l in enumerate(source.split("\n")))


def check_all_formats(g):
    for params in ("uniforms", "constants"):
        check("#version 330 core\n" + export(g, "snippet", params=params) + SNIPPET_MAIN)
        check(export(g, "webgl", params=params))
    check("#version 330 core\n" + export(g, "snippet", material=False) + SNIPPET_MAIN_NO_MATERIAL)
    check(shadertoy_wrapped(export(g, "shadertoy")))


# --- every format compiles ----------------------------------------------------------------------


# The mesh grid needs its file, and the exports refuse it in one line (tests/test_mesh_grid.py).
@pytest.mark.parametrize("type_name", sorted(n for n in CATALOG if n != "mesh_grid"))
def test_every_node_type_exports_valid_glsl(type_name):
    check_all_formats(graph_for(type_name))


def test_random_scenes_export_valid_glsl():
    import random
    rng = random.Random(77)
    for _ in range(8):
        check_all_formats(random_graph(rng, 10))


def test_shadertoy_export_keeps_shadertoy_rules():
    g = sphere_on_plane()
    text = re.sub(r"//[^\n]*", "", export(g, "shadertoy"))  # the code, without its comments
    assert "#version" not in text and "precision" not in text  # Shadertoy writes its own
    assert not re.search(r"^\s*uniform\b", text, re.M)            # no custom uniforms
    assert "layout" not in text and not re.search(r"^\s*out\s", text, re.M)
    assert "void mainImage(out vec4 fragColor, in vec2 fragCoord)" in text
    assert "iMouse" in text and "iResolution" in text
    assert "void main(" not in text
    # loop counts are guarded against unrolling, the other settings are plain constants
    assert "#define uMaxSteps (256 + min(iFrame, 0))" in text
    assert "const float uEpsilon = 0.0005;" in text


def test_webgl_export_is_es300_with_precision():
    text = export(sphere_on_plane(), "webgl")
    assert text.startswith("#version 300 es\n")
    assert "precision highp float;" in text
    # its header says which uniforms to set, with the scene's values
    assert "//   int uMaxSteps = 256;" in text and "uniform vec2 uDrag;" in text


def test_snippet_header_lists_uniforms_and_constants_mode_has_none():
    g = sphere_on_plane()
    text = export(g, "snippet")
    assert "float map(vec3 p0)" in text and "vec4 mapMaterial(vec3 p0)" in text
    compiled = codegen.generate(g, params="uniforms")
    for u in compiled.uniforms:
        assert f"uniform {u.glsl_type} {u.name};" in text
        assert f"//   {u.glsl_type} {u.name} = " in text
    assert "float u1_radius = 1.0;  node ball, radius" in text
    assert "raymarch" not in text and "march(" not in text  # the scene only, not the renderer
    const = export(g, "snippet", params="constants")
    assert "uniform" not in const.replace("Uniforms", "")
    assert "fSphere(p0 - vec3(0.0, 0.0, 1.0), 1.0)" in const
    assert "mapMaterial" not in export(g, "snippet", material=False)


def test_user_text_reaches_only_sanitised_comments():
    evil = 'x*/ #error injected\n#define map nope \\\x07</script><!--'
    g = Graph()
    g.add(evil, "sphere", label=evil, center=[0, 0, 1])
    g.add("ground", "plane", label="*/\n}")
    g.output = g.add("u\nu", "union", a=evil, b="ground")
    for fmt in export_mod.FORMATS:
        text = export(g, fmt, title=evil) if fmt == "html" else export(g, fmt)
        if fmt == "html":
            head, script = text.split("<script>", 1)
            assert script.count("</script>") == 1 and "<!--" not in script
            assert "<title>x*/ #error injected#define map nope \\&lt;/script&gt;&lt;!--</title>" in head
            text = _scene_of(text)["fragment"]
        assert "\x07" not in text and "\\" not in text
        for line in text.split("\n"):
            if "injected" in line or "nope" in line or "script" in line:
                assert line.lstrip().startswith("//"), (fmt, line)
    check_all_formats(g)
    assert comment_text("a*/b\nc\\d\x00e") == "a*?b?c?d?e"


def test_export_api_errors():
    g = sphere_on_plane()
    with pytest.raises(ExportError, match="unknown export format 'png'"):
        export(g, "png")
    with pytest.raises(ExportError, match="option 'title' does not apply to the snippet export"):
        export(g, "snippet", title="x")
    with pytest.raises(ExportError, match="Shadertoy has no custom uniforms"):
        export(g, "shadertoy", params="uniforms")
    with pytest.raises(ExportError, match="params must be uniforms or constants"):
        export(g, "webgl", params="block")
    g.sections["render"] = {"max_distance": -1}  # an invalid scene is the graph's own error
    with pytest.raises(SceneError, match="max_distance must be at least"):
        export(g, "shadertoy")


# --- heightfields: what each format does with their textures ------------------------------------

DEMOS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "demos")


def terrain():
    return Graph.load(os.path.join(DEMOS, "terrain.json"))


def slots(g):
    """{role: TextureSlot} of the (one) heightfield of a scene."""
    return {s.role: s for s in codegen.generate(g).textures}


def grid_of(g, node="terrain"):
    from sdf_nodes import height_grid
    P = CATALOG["heightfield"].resolve(g.nodes[node].params)
    return P, height_grid.grid_for(P, g.base_dir, node)


def function_terrain(seed=3, n=48, method="cone", **params):
    g = Graph()
    g.add("hills", "heightfield", source="ridges", resolution=n, seed=seed, method=method,
          size=[4.0, 3.0, 1.0], height=0.8, color=[0.4, 0.5, 0.3], **params)
    g.add("ball", "sphere", center=[0.6, 0.2, 1.0], radius=0.35, color=[0.8, 0.3, 0.2])
    g.output = g.add("u", "union", a="hills", b="ball")
    g.sections["camera"] = {"location": [3.0, -6.0, 3.5], "look_at": [0.0, 0.0, 0.3], "lens": 35}
    g.sections["render"] = {"shadows": "soft", "ao": True}
    return g


def test_heightfield_snippet_and_webgl_say_what_each_texture_holds():
    g = terrain()
    s = slots(g)
    P, grid = grid_of(g)
    info = grid.info(P.size, P.height)
    for fmt in ("snippet", "webgl"):
        text = export(g, fmt, params="uniforms")
        for role in ("heights", "cones", "reach"):
            assert f"uniform sampler2D {s[role].name};" in text
        assert f"uniform vec4 {s['hf'].name};" in text
        assert f"sampler2D {s['heights'].name}: R32F 384x384: the grid's values" in text
        assert f"sampler2D {s['cones'].name}: RG32F 384x384: the relaxed cone map" in text
        assert f"sampler2D {s['reach'].name}: RGBA32F 384x384: per grid point the distances" in text
        assert f"vec4 {s['hf'].name}: (1/sqrt(1+L^2), lowest value, highest value, cone scale)" in text
        assert f"set it to {export_mod.glsl_literal('vec4', info)}" in text
        assert "the image terrain_height.png, luminance" in text
        # the snippet's own marcher may call the ray hooks; the WebGL shader's march() does
        assert ("// Ray hooks: sdfRayBegin(ro, rd, tMax)" in text) == (fmt == "snippet")
        const = export(g, fmt, params="constants")
        assert f"const vec4 {s['hf'].name} = {export_mod.glsl_literal('vec4', info)};" in const
        assert f"uniform vec4 {s['hf'].name};" not in const and "folded in below as a constant" in const
        assert f"uniform sampler2D {s['heights'].name};" in const  # textures stay uniforms
    # the page's table sets the vec4 in uniforms mode
    _, table, _ = webgl_program(g, params="uniforms")
    assert (s["hf"].name, "vec4", list(info)) in table
    # a method without cone map says what to bind in its cones slot
    g.nodes["terrain"].params["method"] = "bisection"
    assert f"sampler2D {s['cones'].name}: not read by method bisection: bind the heights texture" in export(g, "snippet")


def decode_channel(tmp_path, png):
    """The 16-bit codes of a Shadertoy channel image (R high byte, G low byte), bottom row first."""
    from glsl.render.image_io import read_pixels
    path = tmp_path / "channel.png"
    path.write_bytes(png)
    w, h, c, px = read_pixels(path)
    assert c == 3
    return w, h, [round(px[3 * i] * 255) * 256 + round(px[3 * i + 1] * 255) for i in range(w * h)]


def test_shadertoy_heightfield_becomes_a_channel_image_with_the_plain_bound(tmp_path):
    pytest.importorskip("OpenImageIO")
    g = terrain()
    s = slots(g)
    P, grid = grid_of(g)
    result = export_mod.export_files(g, "shadertoy", name="terrain")
    st = result.text
    assert sorted(result.files) == ["terrain_channel0.png"]
    code = re.sub(r"//[^\n]*", "", st)
    assert not re.search(r"^\s*uniform\b", code, re.M)
    for role in ("heights", "cones", "reach"):
        assert f"#define {s[role].name} iChannel0" in code
    assert "// iChannel0: load terrain_channel0.png, written beside this shader:" in st
    assert "the 384x384 grid of node terrain from the image terrain_height.png, luminance," in st
    assert "filter\n//   nearest, wrap clamp, vflip on" in st
    # no cone map in Shadertoy: the relaxed cones fall back to sphere tracing the plain bound
    assert "hfTraceSphere(" in code and "hfTraceRelaxedCone(" not in code
    assert "#define HF_PLAIN_BOUND 1" in code
    assert "its method relaxed_cone needs a cone map, so it is `sphere` here" in st
    # the image is 16 bit: its codes travel exactly, and so the folded numbers are the grid's
    w, h, codes = decode_channel(tmp_path, result.files["terrain_channel0.png"])
    assert (w, h) == (grid.width, grid.height)
    assert codes == [round(v * 65535) for v in grid.values]
    info = grid.info(P.size, P.height)
    m = re.search(rf"const vec4 {s['hf'].name} = vec4\(([^)]*)\);", code)
    assert [float(x) for x in m.group(1).split(",")] == pytest.approx(info, rel=1e-6)
    L = (1 / info[0] ** 2 - 1) ** 0.5
    assert f"L = {L:.4g}" in st
    check(shadertoy_wrapped(st))
    # export() gives the same text, naming the image after the default stem
    assert export(g, "shadertoy") == export_mod.export_files(g, "shadertoy", name="scene").text


def test_shadertoy_function_and_float_heightfields(tmp_path):
    OpenImageIO = pytest.importorskip("OpenImageIO")
    from sdf_nodes import height_grid
    # a function source is a grid computed in Python: written as a channel image too
    g = function_terrain(method="bisection")
    result = export_mod.export_files(g, "shadertoy", name="hills")
    P, grid = grid_of(g, "hills")
    _, _, codes = decode_channel(tmp_path, result.files["hills_channel0.png"])
    assert codes == [round(v * 65535) for v in grid.values]
    assert "hfTraceBisection(" in result.text  # bisection needs no map: kept
    assert "the 48x48 grid of node hills from ridges (frequency 3, 5 octaves" in result.text
    check(shadertoy_wrapped(result.text))
    # float values outside 0..1: the codes span the grid's range, height and offset follow
    n = 40
    vals = array("f", [-0.5 + 2.5 * ((i * 7 + j * 3) % n) / (n - 1) for j in range(n) for i in range(n)])
    buf = OpenImageIO.ImageBuf(OpenImageIO.ImageSpec(n, n, 1, "float"))
    buf.set_pixels(OpenImageIO.ROI(0, n, 0, n, 0, 1, 0, 1), vals)
    buf.write(str(tmp_path / "float.exr"))
    f = Graph(base_dir=str(tmp_path))
    f.output = f.add("t", "heightfield", source="image", image="float.exr", size=[2.0, 2.0, 1.0],
                     height=0.5, offset=0.1)
    result = export_mod.export_files(f, "shadertoy")
    P, grid = grid_of(f, "t")
    assert (grid.vmin, grid.vmax) == pytest.approx((-0.5, 2.0))
    m = re.search(r"vec4\(vec3\(2\.0, 2\.0, 1\.0\)\.xy, \(?([-\d.e]+)\)?, \(?([-\d.e]+)\)?\)", result.text)
    height, offset = float(m.group(1)), float(m.group(2))
    assert (height, offset) == pytest.approx((0.5 * 2.5, 0.1 - 0.25))
    _, _, codes = decode_channel(tmp_path, result.files["scene_channel0.png"])
    for v, c in zip(grid.values, codes):
        assert abs(offset + height * c / 65535 - (0.1 + 0.5 * v)) <= height / 65535
    check(shadertoy_wrapped(result.text))
    height_grid.clear_cache()


def test_shadertoy_channels_are_per_grid_and_at_most_four():
    g = Graph()
    ids = []
    for k in range(5):
        ids.append(g.add(f"t{k}", "heightfield", source="noise", resolution=16, seed=k % 4,
                         center=[5.0 * k, 0.0, 0.0]))
    g.output = ids[0]
    for k in range(1, 5):
        g.output = g.add(f"u{k}", "union", a=g.output, b=ids[k])
    # t4 has t0's grid: four channels, t0 and t4 share one
    result = export_mod.export_files(g, "shadertoy")
    assert sorted(result.files) == [f"scene_channel{k}.png" for k in range(4)]
    assert "grid of node t0, t4 from noise" in result.text
    check(shadertoy_wrapped(result.text))
    g.nodes["t4"].params["seed"] = 9
    with pytest.raises(ExportError) as e:
        export(g, "shadertoy")
    assert str(e.value) == ("the scene has 5 heightfield grids and Shadertoy has 4 channels: "
                            "use fewer, or the html export")


def _scene_of(page):
    m = re.search(r"const SCENE = (.*);\n", page)
    return json.loads(m.group(1))


def _floats(entry):
    import zlib
    data = array("f")
    data.frombytes(zlib.decompress(base64.b64decode(entry["data"])))
    return data


@pytest.mark.gpu
def test_html_embeds_the_grid_and_the_renderers_maps(renderer):
    from glsl.heightfield import textures as hfm
    g = terrain()
    s = slots(g)
    P, grid = grid_of(g)
    scene = _scene_of(export(g, "html", renderer=renderer))
    tex = {tuple(t["names"]): t for t in scene["textures"]}
    assert set(tex) == {(s["heights"].name,), (s["cones"].name,), (s["reach"].name,)}
    for names, comps in (((s["heights"].name,), 1), ((s["cones"].name,), 2), ((s["reach"].name,), 4)):
        assert (tex[names]["width"], tex[names]["height"], tex[names]["components"]) == (384, 384, comps)
    maps = hfm.Textures(renderer.current())
    try:
        assert _floats(tex[(s["heights"].name,)]) == grid.values
        assert list(_floats(tex[(s["reach"].name,)])) == list(maps.reach_values(grid, 1.0))
        cones = array("f")
        cones.frombytes(maps.cones(grid, True).read())
        assert _floats(tex[(s["cones"].name,)]) == cones
    finally:
        maps.release()
    assert f"const vec4 {s['hf'].name} = " in scene["fragment"]
    # without cone map the cones slot reads the grid, as the renderer binds it; without a
    # renderer given, the export opens a context of its own
    f = function_terrain(method="sphere")
    s = slots(f)
    scene = _scene_of(export(f, "html", params="uniforms"))
    assert sorted(tuple(t["names"]) for t in scene["textures"]) == [
        (s["heights"].name, s["cones"].name), (s["reach"].name,)]
    assert s["hf"].name in {u[0] for u in scene["uniforms"]}


def test_html_is_self_contained():
    page = export(boolean_scene(), "html")
    assert not re.search(r"<[a-z]+[^>]*\s(src|href)\s*=", page)  # no tag fetches anything
    assert "fetch(" not in page and "XMLHttpRequest" not in page and "import(" not in page
    assert "http://" not in page and "https://" not in page
    scene = _scene_of(page)
    assert scene["vertex"].startswith("#version 300 es") and scene["fragment"].startswith("#version 300 es")
    names = {u[0] for u in scene["uniforms"]}
    assert {"uMaxSteps", "uCamLocation", "uCamRotation"} <= names
    assert not any(re.match(r"u\d+_", n) for n in names)  # scene parameters folded by default
    scene = _scene_of(export(boolean_scene(), "html", params="uniforms"))
    assert {"u1_k", "u3_center"} <= {u[0] for u in scene["uniforms"]}


# --- pictures -----------------------------------------------------------------------------------


def sphere_on_plane():
    g = Graph()
    g.add("ball", "sphere", center=[0, 0, 1], radius=1.0, color=[0.8, 0.3, 0.2])
    g.add("ground", "plane", color=[0.5, 0.5, 0.5])
    g.output = g.add("u", "union", a="ball", b="ground")
    g.sections["camera"] = {"location": [0, -8, 3], "look_at": [0, 0, 0.8], "lens": 50}
    return g


def boolean_scene():
    """Booleans, soft shadows and AO, framed by the default camera (no camera section)."""
    g = Graph()
    g.add("box", "box", center=[0, 0, 0.8], half_size=[0.8, 0.8, 0.8], color=[0.2, 0.5, 0.9])
    g.add("hole", "sphere", center=[0, 0, 0.8], radius=1.0)
    g.add("cut", "subtraction", a="box", b="hole")
    g.add("ring", "torus", center=[1.8, 0.5, 0.3])
    g.add("blend", "smooth_union", a="cut", b="ring", k=0.2)
    g.add("ground", "plane", color=[0.6, 0.6, 0.55])
    g.output = g.add("u", "union", a="blend", b="ground")
    g.sections["render"] = {"shadows": "soft", "ao": True, "ao_strength": 1.5,
                            "sun_direction": [0.6, -0.2, 0.7]}
    return g


def camera_variants_scene():
    """An orthographic camera given by rotation, with shift and a vertical sensor fit."""
    g = boolean_scene()
    g.sections["camera"] = {"type": "orthographic", "ortho_scale": 5.0, "location": [4, -6, 5],
                            "rotation": [0.95, 0.0, 0.6], "shift_x": 0.1, "shift_y": -0.05,
                            "sensor_fit": "VERTICAL"}
    g.sections["render"]["samples"] = 2
    return g


def srgb(c):
    c = max(c, 0.0)
    v = 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055
    return min(max(v, 0.0), 1.0)


def compare(values, channels, ref):
    """(mean |diff| in 1/255 levels, fraction of channel values within 8/255) between display
    values (0..1, bottom row first) and the renderer's linear image, sRGB-encoded and quantised
    as an 8-bit display would show it."""
    diffs = []
    for p in range(ref.width * ref.height):
        for c in range(3):
            want = round(srgb(ref.color[4 * p + c]) * 255)
            diffs.append(abs(values[channels * p + c] * 255 - want))
    return sum(diffs) / len(diffs), sum(d <= 8 for d in diffs) / len(diffs)


def draw_es(ctx, fragment, size, uniforms, textures=()):
    """Draw a GLSL ES 3.00 fragment shader over a size[0] x size[1] 8-bit target (llvmpipe
    compiles ES 3.00 through ARB_ES3_compatibility) and read it back as 0..1 floats.
    textures: [(sampler names, moderngl texture)], bound to units 1 and up."""
    import moderngl
    prog = ctx.program(vertex_shader=library.read("export/vertex_webgl.glsl"), fragment_shader=fragment)
    tex = ctx.texture(size, 4, dtype="f1")
    fbo = ctx.framebuffer(color_attachments=[tex])
    vao = ctx.vertex_array(prog, [])
    try:
        for name, value in uniforms.items():
            if name in prog and prog[name].array_length > 1:  # an array (a Curve's segments)
                prog[name].write(array("f", value).tobytes())
            elif name in prog:
                prog[name].value = value
        for unit, (names, texture) in enumerate(textures, 1):
            texture.use(location=unit)
            for name in names:
                if name in prog:
                    prog[name].value = unit
        fbo.use()
        ctx.viewport = (0, 0) + tuple(size)
        vao.render(mode=moderngl.TRIANGLES, vertices=3)
        return array("f", (b / 255.0 for b in fbo.read(components=4, dtype="f1"))), prog
    finally:
        vao.release()
        fbo.release()
        tex.release()
        prog.release()


def shadertoy_image(ctx, g, w, h, mouse=(0.0, 0.0, 0.0, 0.0)):
    source = shadertoy_wrapped(export(g, "shadertoy", width=w, height=h))
    pixels, _ = draw_es(ctx, source, (w, h), {"iResolution": (float(w), float(h), 1.0), "iMouse": mouse,
                                              "iTime": 3.0, "iFrame": 7})
    return pixels


def curve_scene():
    """A Curve Object profile (a D with its counter, an open stroke) extruded, on the ground."""
    from oracles import PROFILE_SHAPES
    g = Graph()
    g.add("letter", "curve", polylines=PROFILE_SHAPES["curve"][0]["polylines"], thickness=0.04,
          color=[0.9, 0.6, 0.2])
    g.add("solid", "extrude", shape="letter", half_height=0.15, rounding=0.02)
    g.add("up", "translate", shape="solid", offset=[0.0, 0.0, 0.15])
    g.add("ground", "plane", color=[0.6, 0.6, 0.55])
    g.output = g.add("u", "union", a="up", b="ground")
    g.sections["camera"] = {"location": [0.6, -1.6, 1.9], "look_at": [0.0, 0.0, 0.1], "lens": 40.0}
    return g


SCENES = {"sphere_on_plane": sphere_on_plane, "boolean_shadows_ao": boolean_scene,
          "ortho_shift_vertical_fit": camera_variants_scene, "curve_letter": curve_scene}


@pytest.mark.gpu
@pytest.mark.parametrize("name", sorted(SCENES))
def test_shadertoy_export_draws_the_renderers_picture(renderer, name, tmp_path):
    g = SCENES[name]()
    w, h = 160, 120
    ref = renderer.render(g, w, h)
    got = shadertoy_image(renderer.ctx, g, w, h)
    save_png(tmp_path / "shadertoy.png", got, w, h)
    mean, within = compare(got, 4, ref)
    assert mean < 1.0 and within >= 0.995, (mean, within, str(tmp_path))


@pytest.mark.gpu
def test_shadertoy_mouse_orbits_and_release_returns_to_the_scene_camera(renderer):
    g = sphere_on_plane()
    w, h = 96, 72
    still = shadertoy_image(renderer.ctx, g, w, h)
    # dragging from (40, 30) to (70, 30) with the button down: the view turns
    dragged = shadertoy_image(renderer.ctx, g, w, h, (70.0, 30.0, 40.0, -30.0))
    # a one-pixel drag turns it a little: no jump when a drag begins
    nudged = shadertoy_image(renderer.ctx, g, w, h, (41.0, 30.0, 40.0, 30.0))
    # released (z < 0): the scene's camera again, whatever the last position was
    released = shadertoy_image(renderer.ctx, g, w, h, (70.0, 30.0, -40.0, -30.0))
    assert released == still

    def mean_diff(a, b):
        return sum(abs(x - y) for x, y in zip(a, b)) / len(a)
    assert mean_diff(dragged, still) > 0.02
    assert 0 < mean_diff(nudged, still) < 0.2 * mean_diff(dragged, still)
    # a vertical drag far past the pole stops there instead of flipping the camera over: two
    # drags beyond it show the same view, and not the scene's
    far = shadertoy_image(renderer.ctx, g, w, h, (40.0, 30.0 + 3 * h, 40.0, 30.0))
    farther = shadertoy_image(renderer.ctx, g, w, h, (40.0, 30.0 + 6 * h, 40.0, 30.0))
    assert far == farther and mean_diff(far, still) > 0.02


@pytest.mark.gpu
@pytest.mark.parametrize("name", ["boolean_shadows_ao", "curve_letter"])
def test_webgl_export_draws_the_renderers_picture_with_its_uniform_table(renderer, name):
    g = SCENES[name]()
    w, h = 128, 96
    source, table, _ = webgl_program(g, width=w, height=h)
    uniforms = {name: (value[0] if len(value) == 1 else tuple(value)) for name, _, value in table}
    uniforms.update({"uResolution": (float(w), float(h)), "uDrag": (0.0, 0.0)})
    got, prog = draw_es(renderer.ctx, source, (w, h), uniforms)
    mean, within = compare(got, 4, renderer.render(g, w, h))
    assert mean < 1.0 and within >= 0.995, (mean, within)
    # the table the page sets covers every uniform the shader uses, but the page's own two
    active = _active_uniforms(renderer.ctx, source)
    assert active - {name for name, _, _ in table} == {"uResolution", "uDrag"}


def _active_uniforms(ctx, source):
    prog = ctx.program(vertex_shader=library.read("export/vertex_webgl.glsl"), fragment_shader=source)
    try:
        return {name for name in prog if not name.startswith("gl_")}
    finally:
        prog.release()


def save_png(path, values, w, h):
    """Keep what a picture test drew, for a person to look at when it fails."""
    from glsl.render import image_io
    if image_io.oiio is None:
        return
    oiio = image_io.oiio
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 4, "float"))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, 4), values)
    oiio.ImageBufAlgo.flip(buf).write(str(path), "uint8")


# --- the HTML page in a browser ------------------------------------------------------------------

# Headless Chromium with software WebGL 2 (SwiftShader through ANGLE); nothing outside the
# machine is contacted. Its window is at least 500 px wide, so pages are shot at 640x480.
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                  "--force-device-scale-factor=1", "--hide-scrollbars", "--virtual-time-budget=30000")


def chromium():
    exe = os.environ.get("CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (tools/setup.sh installs it); under CI this test must run")
        pytest.skip("chromium is not installed (make setup installs it)")
    return exe


def chromium_run(exe, page, w, h, *args):
    profile = tempfile.mkdtemp(prefix="sdf-chromium-")
    try:
        return subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={w},{h}",
                               *args, page.as_uri()], capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


@pytest.mark.gpu
@pytest.mark.slow
@pytest.mark.parametrize("name", ["sphere_on_plane", "boolean_shadows_ao", "curve_letter"])
def test_html_export_draws_the_scene_in_chromium(renderer, name, tmp_path):
    from glsl.render.image_io import read_pixels
    exe = chromium()
    g = SCENES[name]()
    w, h = 640, 480
    page = tmp_path / "scene.html"
    page.write_text(export(g, "html", width=w, height=h), encoding="utf-8")
    dom = chromium_run(exe, page, w, h, "--dump-dom")
    assert 'data-state="drawn"' in dom.stdout, (dom.stdout[-2000:], dom.stderr[-2000:])
    shot = tmp_path / "shot.png"
    r = chromium_run(exe, page, w, h, f"--screenshot={shot}")
    assert shot.exists(), r.stderr[-2000:]
    sw, sh, channels, pixels = read_pixels(shot)
    assert (sw, sh) == (w, h)
    mean, within = compare(pixels, channels, renderer.render(g, w, h))
    assert mean < 2.0 and within >= 0.99, (mean, within, str(shot))


# Appended to a copy of the page: once it has drawn, drag from the centre a quarter of the
# canvas right and a tenth of it up with synthetic pointer events, as a mouse would. In
# fractions of the canvas, not pixels: headless Chromium lays the page out in a shorter
# viewport first (the window less its would-be toolbars) and in the screenshot's size last.
DRAG_SCRIPT = """<script>
(function waitForDraw() {
  if (document.body.dataset.state !== "drawn") return setTimeout(waitForDraw, 10);
  const c = document.getElementById("view");
  const w = c.clientWidth, h = c.clientHeight;
  const at = (type, fx, fy) => c.dispatchEvent(new PointerEvent(type,
      {pointerId: 1, clientX: w * (0.5 + fx), clientY: h * (0.5 - fy), bubbles: true}));
  at("pointerdown", 0, 0);
  at("pointermove", 0.125, 0.05);
  at("pointermove", 0.25, 0.1);
  at("pointerup", 0.25, 0.1);
})();
</script>
"""


@pytest.mark.gpu
@pytest.mark.slow
def test_html_export_orbits_with_the_mouse_as_shadertoy_does(renderer, tmp_path):
    """The page's drag and Shadertoy's iMouse drive the same orbit: a drag of a quarter of the
    width and a tenth of the height shows in Chromium what the Shadertoy export shows."""
    from glsl.render.image_io import read_pixels
    exe = chromium()
    g = boolean_scene()
    w, h = 640, 480
    page = tmp_path / "dragged.html"
    page.write_text(export(g, "html", width=w, height=h).replace("</body>", DRAG_SCRIPT + "</body>"),
                    encoding="utf-8")
    shot = tmp_path / "shot.png"
    r = chromium_run(exe, page, w, h, f"--screenshot={shot}")
    assert shot.exists(), r.stderr[-2000:]
    sw, sh, channels, pixels = read_pixels(shot)
    # Shadertoy: button down at (320, 240) in GL pixels (y up), now at (480, 288)
    want = shadertoy_image(renderer.ctx, g, w, h, (480.0, 288.0, 320.0, 240.0))
    still = shadertoy_image(renderer.ctx, g, w, h)
    save_png(tmp_path / "shadertoy.png", want, w, h)
    diff = [abs(pixels[channels * p + c] - want[4 * p + c]) for p in range(w * h) for c in range(3)]
    moved = sum(abs(a - b) for a, b in zip(want, still)) / len(want)
    assert moved > 0.02  # the drag turned the view
    assert sum(diff) / len(diff) < 2 / 255 and sum(d <= 8 / 255 for d in diff) / len(diff) >= 0.99, str(tmp_path)


# --- the command line ---------------------------------------------------------------------------


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.json"
    sphere_on_plane().save(path)
    return path


@pytest.mark.parametrize("fmt", export_mod.FORMATS)
def test_cli_export_writes_each_format(fmt, scene_file, tmp_path, run_cli):
    out = tmp_path / f"out.{fmt}"
    r = run_cli("glsl", "export", str(scene_file), "--format", fmt, "-o", str(out))
    assert r.returncode == 0, r.stderr
    text = out.read_text(encoding="utf-8")
    assert text == export(sphere_on_plane(), fmt, **({"title": "scene"} if fmt == "html" else {}))
    if fmt == "shadertoy":
        check(shadertoy_wrapped(text))


def test_cli_export_params_and_stdout(scene_file, run_cli):
    r = run_cli("glsl", "export", str(scene_file), "--format", "snippet", "--params", "constants")
    assert r.returncode == 0 and "uniform" not in r.stdout.replace("Uniforms", "")
    r = run_cli("glsl", "export", str(scene_file), "--format", "snippet", "--params", "uniforms")
    assert r.returncode == 0 and "uniform float u1_radius;" in r.stdout


@pytest.mark.parametrize("args, words", [
    (("--format", "png"), "unknown export format 'png'"),
    (("--format", "shadertoy", "--params", "uniforms"), "Shadertoy has no custom uniforms"),
    (("--format", "snippet", "--size", "10x10"), "--size applies to"),
    (("--format", "html", "--size", "big"), "--size must look like"),
    (("--format", "html", "-o", "/nonexistent-dir/x.html"), "cannot write"),
])
def test_cli_export_bad_arguments_one_line(args, words, scene_file, run_cli):
    r = run_cli("glsl", "export", str(scene_file), *args)
    assert r.returncode == 1, r.stderr
    assert words in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().split("\n")) == 1


@pytest.mark.parametrize("content, words", [
    ("{not json", "not valid JSON"),
    ('{"format": "sdf-scene", "version": 1, "nodes": {"a": {"type": "warp"}}, "output": "a"}', "unknown node type"),
    ('{"format": "sdf-scene", "version": 1, "nodes": {"a": {"type": "sphere"}}, "output": "a",'
     ' "render": {"max_steps": "many"}}', "max_steps"),
])
def test_cli_export_bad_scene_one_line(content, words, tmp_path, run_cli):
    p = tmp_path / "bad.json"
    p.write_text(content)
    for fmt in export_mod.FORMATS:
        r = run_cli("glsl", "export", str(p), "--format", fmt)
        assert r.returncode == 1 and words in r.stderr, r.stderr
        assert "Traceback" not in r.stderr and len(r.stderr.strip().split("\n")) == 1


# --- heightfield pictures -------------------------------------------------------------------------


def float_texture(ctx, m):
    import moderngl
    tex = ctx.texture((m.width, m.height), m.components, data=m.data.tobytes(), dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return tex


def channel_texture(ctx, png, tmp_path):
    """A Shadertoy channel image as a browser hands it to WebGL: 8-bit RGBA, alpha 255."""
    import moderngl
    from glsl.render.image_io import read_pixels
    path = tmp_path / "channel.png"
    path.write_bytes(png)
    w, h, c, px = read_pixels(path)
    data = bytearray(b"\xff" * (4 * w * h))
    for k in range(3):
        data[k::4] = bytes(round(v * 255) for v in px[k::c])
    tex = ctx.texture((w, h), 4, data=bytes(data), dtype="f1")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return tex


@pytest.mark.gpu
def test_webgl_heightfield_export_draws_the_renderers_picture(renderer):
    """The WebGL shader with the maps the HTML page embeds (grid, relaxed cone map, reach map)
    draws the renderer's picture of the terrain demo (measured: mean 0.03/255 at 160x120)."""
    g = terrain()
    w, h = 160, 120
    source, table, (compiled, _) = webgl_program(g, params="uniforms", width=w, height=h)
    maps = export_mod.texture_maps(g, renderer=renderer, compiled=compiled)
    assert sorted(m.components for m in maps) == [1, 2, 4]
    textures = [(m.names, float_texture(renderer.ctx, m)) for m in maps]
    try:
        uniforms = {name: (value[0] if len(value) == 1 else tuple(value)) for name, _, value in table}
        uniforms.update({"uResolution": (float(w), float(h)), "uDrag": (0.0, 0.0)})
        got, _ = draw_es(renderer.ctx, source, (w, h), uniforms, textures)
    finally:
        for _, t in textures:
            t.release()
    mean, within = compare(got, 4, renderer.render(g, w, h))
    assert mean < 1.0 and within >= 0.995, (mean, within)
    # the page sets every uniform the shader uses: the table, its own two and the samplers
    samplers = {n for m in maps for n in m.names}
    assert _active_uniforms(renderer.ctx, source) - {n for n, _, _ in table} == {"uResolution", "uDrag"} | samplers


@pytest.mark.gpu
def test_shadertoy_heightfield_draws_the_renderers_plain_bound_picture(renderer, monkeypatch, tmp_path):
    """The Shadertoy export of the terrain demo, its channel image loaded as Shadertoy loads
    images (8-bit RGBA), draws what the renderer draws with method `sphere` and the plain
    bound: the renderer is handed an empty reach map (all distances 0), which leaves its
    bound |gap|/sqrt(1+L^2) (measured: mean 0.04/255 at 160x120). Against the renderer's own
    picture, reach map and relaxed cones included, the mean is about 16/255: AO and soft
    shadows read the smaller plain bound as nearer surfaces (docs/heightfield.md, Exports)."""
    from array import array as farray
    from glsl.heightfield import textures as hfm
    g = terrain()
    w, h = 160, 120
    result = export_mod.export_files(g, "shadertoy", width=w, height=h)
    channel = channel_texture(renderer.current(), result.files["scene_channel0.png"], tmp_path)

    def empty_reach(self, grid, rho):
        entry = self._entry(grid)
        if "empty reach" not in entry:
            entry["empty reach"] = self._texture(grid.width, grid.height,
                                                 farray("f", bytes(16 * grid.width * grid.height)), 4)
        return entry["empty reach"]
    plain = g.copy()
    plain.nodes["terrain"].params["method"] = "sphere"
    monkeypatch.setattr(hfm.Textures, "reach", empty_reach)
    ref = renderer.render(plain, w, h)
    monkeypatch.undo()
    try:
        got, _ = draw_es(renderer.ctx, shadertoy_wrapped(result.text), (w, h),
                         {"iResolution": (float(w), float(h), 1.0), "iMouse": (0.0, 0.0, 0.0, 0.0),
                          "iFrame": 7}, [(["iChannel0"], channel)])
    finally:
        channel.release()
    save_png(tmp_path / "shadertoy.png", got, w, h)
    mean, within = compare(got, 4, ref)
    assert mean < 1.0 and within >= 0.995, (mean, within, str(tmp_path))


@pytest.mark.gpu
@pytest.mark.slow
def test_html_heightfield_export_draws_the_terrain_in_chromium(renderer, tmp_path):
    """The terrain demo's page, its grid and maps embedded, in headless Chromium (SwiftShader)
    against the renderer (measured: mean 0.05/255, 99.98% within 8/255 at 640x360)."""
    from glsl.render.image_io import read_pixels
    exe = chromium()
    g = terrain()
    w, h = 640, 360
    page = tmp_path / "terrain.html"
    page.write_text(export(g, "html", width=w, height=h, renderer=renderer), encoding="utf-8")
    dom = chromium_run(exe, page, w, h, "--dump-dom")
    assert 'data-state="drawn"' in dom.stdout, (dom.stdout[-2000:], dom.stderr[-2000:])
    shot = tmp_path / "shot.png"
    r = chromium_run(exe, page, w, h, f"--screenshot={shot}")
    assert shot.exists(), r.stderr[-2000:]
    sw, sh, channels, pixels = read_pixels(shot)
    assert (sw, sh) == (w, h)
    mean, within = compare(pixels, channels, renderer.render(g, w, h))
    assert mean < 2.0 and within >= 0.99, (mean, within, str(shot))


@pytest.mark.gpu
def test_cli_exports_a_heightfield_scene_from_any_directory(tmp_path):
    """Image paths are relative to the scene file (graph.base_dir), not to the working
    directory; the Shadertoy channel image goes beside the -o file."""
    from conftest import PYTHON, ROOT
    python = PYTHON if os.path.exists(PYTHON) else "python3"
    scene = os.path.relpath(os.path.join(DEMOS, "terrain.json"), tmp_path)
    env = dict(os.environ, PYTHONPATH=ROOT)

    def run(*args):
        return subprocess.run([python, "-m", "glsl", "export", scene, *args], cwd=tmp_path, env=env,
                              capture_output=True, text=True)
    r = run("--format", "html", "-o", "x.html")
    assert r.returncode == 0, r.stderr
    assert len(_scene_of((tmp_path / "x.html").read_text(encoding="utf-8"))["textures"]) == 3
    (tmp_path / "sub").mkdir()
    r = run("--format", "shadertoy", "-o", os.path.join("sub", "t.glsl"))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "wrote sub/t.glsl (shadertoy) and sub/t_channel0.png"
    assert "// iChannel0: load t_channel0.png" in (tmp_path / "sub" / "t.glsl").read_text(encoding="utf-8")
    assert (tmp_path / "sub" / "t_channel0.png").read_bytes().startswith(b"\x89PNG")
    r = run("--format", "shadertoy")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.strip() == ("error: the shadertoy export of this scene writes scene_channel0.png "
                                "beside the shader: give -o FILE")


@pytest.mark.parametrize("fmt", ["shadertoy", "webgl", "html"])
def test_exports_refuse_panoramas_and_say_depth_of_field_is_not_drawn(fmt):
    """The exports' camera is a pinhole perspective or orthographic one: a panoramic camera is
    an error, not a perspective picture, and depth of field is named as left out."""
    g = sphere_on_plane()
    g.sections["camera"] = {"type": "panoramic", "panorama_type": "EQUIRECTANGULAR", "location": [0, -6, 1]}
    with pytest.raises(ExportError, match="camera is panoramic"):
        export(g, fmt)
    g.sections["camera"] = {"location": [0, -6, 1], "use_dof": True, "focus_distance": 6.0}
    assert "depth of field is not drawn by the exports" in export(g, fmt)
