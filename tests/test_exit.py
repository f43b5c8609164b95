"""A bpy process exits by itself, with status 0, after whatever the add-on did: a render, an
animation, a bake, an export, with the add-on unregistered first or registered twice.

Each job runs in a child process of the Python running the suite, so `tools/versions.sh test`
checks every Blender line (bpy 4.2 crashed at exit with status 139, bpy 4.5 hung for ever: see
addon/shutdown.py). "Not freed memory blocks" is Blender's leak report, printed when its own exit
did not run and the data was never freed: a sign of the same fault even where it ends well.
"""
import os
import subprocess
import textwrap

import pytest

from conftest import PYTHON, ROOT

pytestmark = [pytest.mark.blender]
pytest.importorskip("bpy")  # the jobs need it, not this process; skip where it is absent

TIMEOUT = 240  # seconds: a hang, not a slow job (each takes a few seconds)

PRELUDE = textwrap.dedent(f"""
    import os, sys
    sys.path.insert(0, {os.path.join(ROOT, "tests")!r})
    import bpy
    import blender_env
    pkg = blender_env.registered()
    scene = blender_env.fresh_file()
    OUT = sys.argv[1]

    def demo(name="seed_subtraction", size=(48, 27)):
        assert bpy.ops.sdf.add_demo_scene(demo=name) == {{"FINISHED"}}
        scene.render.resolution_x, scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
        scene.render.image_settings.file_format = "PNG"
""")

JOBS = {
    "render": """
        demo()
        scene.render.filepath = os.path.join(OUT, "still.png")
        bpy.ops.render.render(write_still=True)
        assert os.path.getsize(os.path.join(OUT, "still.png")) > 100
    """,
    "animation": """
        demo()
        scene.frame_start, scene.frame_end = 1, 2
        scene.render.filepath = os.path.join(OUT, "frame_")
        bpy.ops.render.render(animation=True)
        assert sorted(os.listdir(OUT)) == ["frame_0001.png", "frame_0002.png"], os.listdir(OUT)
    """,
    "bake": """
        demo()
        assert bpy.ops.sdf.bake_mesh(resolution=16) == {"FINISHED"}
        assert len(bpy.context.view_layer.objects.active.data.vertices) > 0
    """,
    "export": """
        demo()
        for fmt in ("html", "shadertoy"):
            path = os.path.join(OUT, "x." + fmt)
            assert bpy.ops.sdf.export_glsl(filepath=path, format=fmt) == {"FINISHED"}
    """,
    "heightfield export": """
        demo("terrain")
        path = os.path.join(OUT, "t.html")  # the cone and reach maps come from a GL context
        assert bpy.ops.sdf.export_glsl(filepath=path, format="html") == {"FINISHED"}
    """,
    # The trees stay in the file with the instances Blender made of their class: the add-on is
    # gone, what it left in Blender's data must not keep Blender from its exit.
    "unregistered first": """
        demo()
        bpy.ops.render.render()
        pkg.unregister()
    """,
    # Disabling the add-on (Blender does it as it quits) stops the render process and its
    # client's threads, and a bake running on a thread of its own releases its GL context.
    "threads stopped": """
        import os, threading, time
        from sdf_raymarch.addon.operators import bake
        from sdf_raymarch.addon.render import engine, gl_context, service
        from sdf_raymarch.glsl.render import camera
        from sdf_raymarch.sdf_nodes import Graph
        g = Graph()
        g.output = g.add("ball", "sphere")
        image = engine.SdfRenderEngine._render_in_process(
            type("E", (), {"update_progress": lambda s, x: None, "update_stats": lambda s, a, b: None,
                           "test_break": lambda s: False})(),
            Graph(g.nodes, g.output, {"render": {}}).check(), camera.framing(g.focus_bounds(), 32, 18), 32, 18)
        assert image is not None and service.running()
        pid = service.get().pid
        job = bake.BakeJob(g, 400, None, "smooth")  # the threaded fallback: running at unregister
        time.sleep(0.5)
        assert not job.done
        pkg.unregister()
        alive = [t.name for t in threading.enumerate() if t.name.startswith("sdf-")]
        assert alive == [] and gl_context._all == [], (alive, gl_context._all)
        assert job.done and job.mesh.cancelled  # stopped between slabs, not finished
        assert not service.running()
        try:
            os.kill(pid, 0)
            gone = False
        except ProcessLookupError:
            gone = True
        assert gone, "the render process outlived unregister"
    """,
    # Blender 4.2 crashed here every time: its depsgraph kept the evaluated tree with the node
    # types unregistered, and loading a file frees that depsgraph (addon/compat.py).
    "unregistered, then a file loaded": """
        demo()
        bpy.context.view_layer.update()
        pkg.unregister()
        bpy.ops.wm.read_homefile(use_empty=True)
    """,
    "registered twice": """
        demo()
        pkg.unregister()
        pkg.register()
        demo("seed_union")
        bpy.ops.render.render()
    """,
}


def run_job(body, tmp_path, timeout=TIMEOUT):
    script = tmp_path / "job.py"
    script.write_text(PRELUDE + textwrap.dedent(body) + "\nprint('JOB DONE', flush=True)\n")
    out = tmp_path / "out"
    out.mkdir()
    return subprocess.run([PYTHON, str(script), str(out)], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


@pytest.mark.gpu
@pytest.mark.parametrize("job", sorted(JOBS))
def test_bpy_exits_cleanly_after(job, tmp_path):
    try:
        r = run_job(JOBS[job], tmp_path)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"{job}: no exit within {TIMEOUT} s; output: {(e.stdout or b'')[-2000:]!r}")
    log = r.stdout + r.stderr
    assert "JOB DONE" in r.stdout, log[-3000:]
    assert r.returncode == 0, (r.returncode, log[-3000:])
    assert "Not freed memory blocks" not in log, log[-3000:]


def test_without_the_exit_hook_bpy_before_5_does_not_exit(tmp_path):
    """Why addon/shutdown.py exists, as Blender behaves: with the hook taken out, a tree whose
    update() Blender called keeps bpy 4.x from its exit (4.2 crashes, 4.5 hangs); 5.0 and later
    exit anyway. When an old line gets the fix, this says so and the hook may go."""
    import bpy
    body = """
        import atexit
        atexit.unregister(sys.modules["sdf_raymarch.addon.shutdown"].at_exit)
        t = blender_env.new_tree("Kept")
        blender_env.output(t, blender_env.add(t, "sphere"))
        pkg.unregister()
    """
    try:
        r = run_job(body, tmp_path, timeout=45)
        status = r.returncode
        done = "JOB DONE" in r.stdout
    except subprocess.TimeoutExpired as e:
        status, done = "hang", b"JOB DONE" in (e.stdout or b"")
    assert done
    if tuple(bpy.app.version) >= (5, 0, 0):
        assert status == 0
    else:
        assert status != 0, "this Blender now exits by itself: addon/shutdown.py's scrub may go"
