"""make demo's job, small: the city through Blender's render engine, a Blender file and the
exports, each where the script says."""
import os
import subprocess

import pytest

from conftest import PYTHON, ROOT

pytestmark = [pytest.mark.blender, pytest.mark.gpu]


def test_demo_job_renders_saves_and_exports(tmp_path):
    r = subprocess.run([PYTHON, os.path.join(ROOT, "tools", "demo.py"), "--out", str(tmp_path),
                        "--size", "160x90", "--samples", "1"], capture_output=True, text=True, cwd=ROOT,
                       timeout=300)  # bpy 4.5 used to hang at exit, after its last line
    assert r.returncode == 0, r.stdout + r.stderr
    for name in ("city.png", "city.blend", "city.shadertoy.glsl", "city.html", "city.snippet.glsl"):
        assert (tmp_path / name).stat().st_size > 1000, name
        assert name in r.stdout
    from glsl.render import image_io
    w, h, n, px = image_io.read_pixels(tmp_path / "city.png")
    assert (w, h) == (160, 90)
    levels = {round(v, 2) for v in px[0::4]}
    assert len(levels) > 40  # a picture, not a flat colour
    assert "void mainImage" in (tmp_path / "city.shadertoy.glsl").read_text()
