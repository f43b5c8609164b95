"""Files across Blender lines: a file saved with the add-on in the newest supported Blender,
opened with the add-on in each older line (tools/versions.sh's environments).

What Blender allows: 4.5 LTS and 5.x open files of later 5.x releases; 4.2 LTS cannot open any
5.x file (its own error, "not a blend file"). 4.5 opens them without the node settings that 5.x
saves for add-ons (addon/compat.py), so there the add-on refuses the tree with a message instead
of rendering defaults. The SDF Scene JSON export of the newer line imports in every line.
"""
import glob
import json
import os
import subprocess
import textwrap

import pytest

from blender_env import REFERENCE_GRAPH
from conftest import ROOT

pytestmark = [pytest.mark.versions, pytest.mark.blender]

TIMEOUT = 240


def _line(v):
    return tuple(int(x) for x in v.split("."))


LINES = sorted({os.path.basename(p)[4:-4] for p in glob.glob(os.path.join(ROOT, "tools", "versions", "bpy-*.txt"))}
               | {"5.0"}, key=_line)
NEWEST, OLDER = LINES[-1], LINES[:-1]


def python_of(line):
    if line == "5.0":
        path = os.path.join(ROOT, ".venv", "bin", "python")
    else:
        path = os.path.join(ROOT, ".venv-versions", f"bpy-{line}", "bin", "python")
    if not os.path.exists(path):
        pytest.skip(f"no bpy {line} environment: `tools/versions.sh ensure {line}` (make test-versions) makes it")
    return path


def run(line, body, tmp_path, *args):
    script = tmp_path / f"job-{line}.py"
    script.write_text(textwrap.dedent(f"""
        import json, os, sys
        sys.path.insert(0, {os.path.join(ROOT, "tests")!r})
        import bpy
        import blender_env
        pkg = blender_env.registered()
        out = {{}}
    """) + textwrap.dedent(body) + "\nprint('RESULT ' + json.dumps(out), flush=True)\n")
    r = subprocess.run([python_of(line), str(script), *map(str, args)], capture_output=True, text=True,
                       timeout=TIMEOUT, cwd=ROOT)
    lines = [x for x in r.stdout.splitlines() if x.startswith("RESULT ")]
    assert r.returncode == 0 and lines, (line, r.stdout[-3000:] + r.stderr[-3000:])
    return json.loads(lines[-1][len("RESULT "):]), r.stdout + r.stderr


@pytest.fixture(scope="module")
def newest_files(tmp_path_factory):
    """The reference scene (every kind of node: a group, an object follower, parameters) saved
    by the newest line, as a .blend and as an SDF Scene JSON export."""
    tmp = tmp_path_factory.mktemp("newest")
    blend, scene_json = tmp / "newest.blend", tmp / "newest.json"
    out, _ = run(NEWEST, """
        scene = blender_env.fresh_file()
        blender_env.build_reference_scene(scene)
        scene.sdf_raymarch.max_steps = 77
        bpy.ops.wm.save_as_mainfile(filepath=sys.argv[1])
        assert bpy.ops.sdf.export_scene(filepath=sys.argv[2]) == {"FINISHED"}
        out["version"] = list(bpy.app.version)
    """, tmp, blend, scene_json)
    assert out["version"][:2] == list(_line(NEWEST))
    return blend, scene_json


OPEN_AND_IMPORT = """
    from sdf_raymarch.addon import api
    from sdf_raymarch.addon.render import engine
    from sdf_raymarch.sdf_nodes import SceneError
    try:
        bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
    except RuntimeError as e:
        out["open_error"] = " ".join(str(e).split())
    else:
        scene = bpy.context.scene
        graph, _ = api.scene_graph(scene)
        out["nodes"] = graph.to_dict()["nodes"]
        out["problems"] = [str(p) for p in graph.validate()]
        out["max_steps"] = scene.sdf_raymarch.max_steps
        try:
            engine.frame_graph(scene)  # what a render reads first
            out["render_error"] = None
        except SceneError as e:
            out["render_error"] = str(e)
    scene = blender_env.fresh_file()
    assert bpy.ops.sdf.import_scene(filepath=sys.argv[2]) == {"FINISHED"}
    out["imported"] = api.scene_graph(scene)[0].to_dict()["nodes"]
"""


@pytest.mark.parametrize("line", OLDER)
def test_file_of_the_newest_line_opened_in(line, newest_files, tmp_path):
    blend, scene_json = newest_files
    out, log = run(line, OPEN_AND_IMPORT, tmp_path, blend, scene_json)
    reference = REFERENCE_GRAPH["nodes"]
    assert out["imported"] == reference  # the JSON route works everywhere
    if _line(line) < (4, 5):  # Blender's format: no 5.x file opens here
        assert "open_error" in out, out
        assert str(blend) in out["open_error"] and "not a blend file" in out["open_error"], out["open_error"]
        return
    assert "open_error" not in out, out
    assert out["max_steps"] == 77  # scene settings survive on every line that opens the file
    if _line(line) < (5, 0):  # opens, without the node settings 5.x saves: refused, with why
        assert out["nodes"] != reference
        said = f"this file was saved by Blender {NEWEST}, and Blender {line} cannot read the node settings"
        assert out["render_error"] is not None and said in out["render_error"], out["render_error"]
        assert any(said in p for p in out["problems"]), out["problems"]
        assert "File > Export > SDF Scene (.json)" in out["render_error"]
    else:
        assert out["nodes"] == reference
        assert out["problems"] == [] and out["render_error"] is None

