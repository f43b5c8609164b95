"""Smoke tests of the real-window harness: Debian trixie's Blender 4.3.2 under Xvfb, in a chroot,
and the same window with Debian unstable's Blender 5.2 (the second line, its own chroot).

The `gui` tests need root (see tests/gui_harness.py); `make test-gui` runs them, `make test` runs
them after the rest. The unmarked tests check the harness's own parsing and run everywhere.
"""
import os
import struct
import zlib

import pytest

from gui_harness import python_errors, read_png, run_blender_session

SMOKE = r'''
import sys
import gui_session as g

def steps():
    import bpy
    g.record("blender", bpy.app.version_string)
    g.record("python", list(sys.version_info[:2]))
    import bl_ext.user_default.sdf_raymarch as ext
    g.record("ext_file", ext.__file__)
    g.record("enabled", "bl_ext.user_default.sdf_raymarch" in bpy.context.preferences.addons)
    yield 2.0                       # the window's first draws
    g.screenshot("window")

    import moderngl
    g.record("moderngl_file", moderngl.__file__)
    g.record("moderngl_version", moderngl.__version__)
    ctx = moderngl.create_standalone_context(backend="egl")
    try:
        g.record("renderer", ctx.info["GL_RENDERER"])
        fbo = ctx.simple_framebuffer((4, 4))
        fbo.use()
        fbo.clear(0.25, 0.5, 0.75, 1.0)
        g.record("pixel", list(fbo.read(components=4)[:4]))
    finally:
        ctx.release()

g.run(steps)
'''


@pytest.mark.gui
@pytest.mark.parametrize("suite, blender, python", [(None, "4.3.2", [3, 13]), ("sid", "5.2", [3, 14])],
                         ids=["trixie-4.3", "sid-5.x"])
def test_extension_and_moderngl_in_a_real_window(suite, blender, python):
    r = run_blender_session(SMOKE, timeout=90, suite=suite)
    assert r.ok, r.summary()
    assert r.python_errors == [], r.summary()
    assert "Traceback" not in r.log
    d = r.data
    assert d["blender"].startswith(blender) and d["python"] == python
    assert d["enabled"], "install-file did not enable the extension"
    assert "/extensions/user_default/sdf_raymarch/" in d["ext_file"]
    # From the wheel the zip bundles (Blender unpacks it under extensions/.local), not the system.
    assert f"/extensions/.local/lib/python{python[0]}.{python[1]}/site-packages/moderngl/" in d["moderngl_file"]
    assert d["moderngl_version"] == "5.13.0"
    assert "llvmpipe" in d["renderer"]
    assert d["pixel"] == [64, 128, 191, 255]

    img = read_png(r.screenshots["window"])
    assert img.size == (1280, 800)
    # The Blender UI has thousands of colours (text anti-aliasing, gizmos, the grid); a black or
    # blank X screen has one.
    assert img.distinct_colours() > 500, f"screenshot looks empty: {r.screenshots['window']}"
    print(r.summary())


FAILING = r'''
import gui_session as g

def steps():
    yield 0.5
    raise RuntimeError("deliberate failure")

g.run(steps)
'''


@pytest.mark.gui
def test_a_failing_script_is_reported_not_hung():
    r = run_blender_session(FAILING, timeout=60)
    assert not r.ok
    assert "RuntimeError: deliberate failure" in r.error
    assert any("deliberate failure" in e for e in r.python_errors)
    assert "error" in r.screenshots  # the window as it was when the script failed
    assert r.returncode == 0  # Blender itself quit cleanly, well inside the timeout
    assert r.timings["total"] < 60


def test_python_errors_finds_tracebacks():
    log = ("Read prefs\nTraceback (most recent call last):\n  File \"x.py\", line 1, in <module>\n"
           "    boom()\nNameError: name 'boom' is not defined\nBlender quit\n")
    errors = python_errors(log)
    assert errors == [log.split("Read prefs\n")[1].split("\nBlender quit")[0]]
    assert python_errors("Blender quit\n") == []


def _png(path, width, height, rows, ctype=2):
    raw = b"".join(b"\x00" + row for row in rows)

    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body)))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n"
                + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, ctype, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def test_read_png(tmp_path):
    p = os.path.join(tmp_path, "t.png")
    _png(p, 2, 2, [bytes([255, 0, 0, 0, 255, 0]), bytes([0, 0, 255, 255, 255, 255])])
    img = read_png(p)
    assert img.size == (2, 2) and img.channels == 3
    assert img.pixel(1, 0) == (0, 255, 0) and img.pixel(0, 1) == (0, 0, 255)
    assert img.distinct_colours() == 4


NODE_EDITOR_SHOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "tools", "gui", "node_editor_shot.py")


@pytest.mark.gui
def test_a_demo_opens_framed_in_the_node_editor():
    """Add > SDF Demo Scenes > City from the 3D viewport, with an SDF node editor open beside it:
    the editor shows the new tree, every node inside its region (framed as after Home), the
    building nodes collapsed and nothing selected (README's screenshot is this session's)."""
    with open(NODE_EDITOR_SHOT, encoding="utf-8") as f:
        script = f.read().replace("WAIT_SECONDS = 40", "WAIT_SECONDS = 0")
    r = run_blender_session(script, timeout=120)
    assert r.ok, r.summary()
    d = r.data
    assert d["editor_tree"] == "City"
    w, h = d["editor_region"]
    corners = d["node_corners"]
    assert len(corners) == 13  # 12 nodes of demos/city.json and the SDF Output
    assert all(0 <= x <= w and 0 <= y <= h for x, y in corners), (corners, w, h)
    xs = [x for x, _ in corners]
    assert max(xs) - min(xs) > w / 4  # framed: the tree is not a speck in a corner
    assert d["collapsed"] == ["a", "b", "c", "d"] and d["selected"] == []
