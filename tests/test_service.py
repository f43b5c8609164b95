"""The render process (glsl/service/): jobs from this process, pictures back through shared
memory, and this process's threads free to run while the process renders."""
import glob
import os
import subprocess
import sys
import textwrap
import threading
import time
from array import array

import pytest

from glsl.service import client as client_mod
from glsl.service.client import RenderService
from sdf_nodes import demos

pytestmark = pytest.mark.gpu
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def service():
    s = RenderService()
    yield s
    s.close()


def view_job(service, graph, width, height, channel="v", camera=None, **extra):
    job = service.new_job()
    m = {"op": "view", "channel": channel, "job": job, "graph": graph.dumps(),
         "width": width, "height": height, "samples": 1, "budget": 0.05, **extra}
    if camera is not None:
        m["camera"] = camera_dict(camera)
    service.send(m)
    return job


def camera_dict(cam):
    return {"view": [list(r) for r in cam.view], "projection": [list(r) for r in cam.projection],
            "location": list(cam.location), "ortho": cam.ortho}


def collect(service, channel, until, timeout=120.0, keep_last=True):
    """Events of channel until until(event) is true; frames are released except the last."""
    out = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for e in service.wait(channel, 0.5):
            out.append(e)
            if e["type"] == "error":
                raise AssertionError(e)
            done = until(e)
            if e.get("seg") is not None and not (done and keep_last):
                service.release(e["seg"])
            if done:
                return out
    raise AssertionError(f"timed out; last events {out[-3:]}")


def pixels(service, e, key="color"):
    off, n = e[key]
    view = service.view(e["seg"], off, n, "B")
    try:
        out = array("f")
        out.frombytes(view)
        return out
    finally:
        view.release()


def test_a_view_job_refines_to_the_renderers_image(service, renderer):
    graph = demos.load("seed_subtraction")
    view_job(service, graph, 120, 68, samples=2)
    events = collect(service, "v", lambda e: e["type"] == "frame" and e["final"])
    frames = [e for e in events if e["type"] == "frame"]
    # Pictures in the order drawn; one the client had not taken when a newer one came is given
    # back unseen (only the newest matters), so under load a number may be missing.
    seqs = [f["seq"] for f in frames]
    assert seqs == sorted(set(seqs))
    assert frames[-1]["stride"] == 1 and frames[-1]["sample"] == 2 and frames[-1]["passes"] > 2
    assert frames[0]["stride"] > 1 or frames[0]["seq"] > 1  # coarse first, unless it went unseen
    assert frames[0]["depth"] is not None
    last = frames[-1]
    color = pixels(service, last)
    ref = renderer.render(graph, 120, 68, samples=2, interactive=True)
    assert max(abs(a - b) for a, b in zip(color, ref.color)) < 1e-5
    service.release(last["seg"])
    assert service.hello["python"][:2] == list(sys.version_info[:2])


def test_a_picture_that_brings_no_depth_keeps_the_one_that_has_it(service):
    """Pictures nobody took are given back when a newer one comes, except the last one with a
    depth when the newer one has none (sample passes do not send the depth again): a viewport
    that reads seldom still gets the full-resolution depth for Blender's overlays."""
    graph = demos.load("seed_subtraction")
    job = view_job(service, graph, 64, 36, samples=4)
    full_depth_seen = False
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        time.sleep(1.0)  # a slow reader: several pictures arrive between two reads
        batch = [e for e in service.events("v") if e["type"] == "frame"]
        final = [e for e in batch if e["final"]]
        if final:
            assert batch[-1] is final[0] and final[0]["depth"] is None
            assert len(batch) <= 2
            with_depth = [e for e in batch[:-1] if e["depth"] is not None and e["stride"] == 1 and e["job"] == job]
            assert full_depth_seen or with_depth, [(e["seq"], e["stride"], e["depth"]) for e in batch]
            for e in batch:
                service.release(e["seg"])
            return
        full_depth_seen |= any(e["depth"] is not None and e["stride"] == 1 for e in batch)
        for e in batch:
            service.release(e["seg"])
    raise AssertionError("no final picture")


def test_the_newest_view_wins_and_no_older_picture_follows_a_newer_one(service):
    graph = demos.load("building")
    jobs = []
    for k in range(12):
        g = graph.copy()
        g.sections.setdefault("camera", {})["location"] = [14.0 + k, -20.0, 9.0]
        jobs.append(view_job(service, g, 160, 90))
        time.sleep(0.03)
    events = collect(service, "v", lambda e: e["type"] == "frame" and e["final"] and e["job"] == jobs[-1])
    frames = [(e["job"], e["seq"]) for e in events if e["type"] == "frame"]
    assert frames == sorted(frames)             # never an older job's picture after a newer one
    assert frames[-1][0] == jobs[-1]
    assert len({j for j, _ in frames}) < len(jobs)  # superseded jobs were dropped unfinished


def test_a_new_job_interrupts_a_long_frame_within_about_a_budget(service):
    graph = demos.load("city")
    view_job(service, graph, 24, 16)            # compile and learn the cost first
    collect(service, "v", lambda e: e["type"] == "frame" and e["final"])
    view_job(service, graph, 640, 360)          # many seconds on llvmpipe
    collect(service, "v", lambda e: e["type"] == "frame")
    edited = graph.copy()
    t0 = time.perf_counter()
    job = view_job(service, edited, 640, 360)
    events = collect(service, "v", lambda e: e["type"] == "frame" and e["job"] == job)
    waited = time.perf_counter() - t0
    first = events[-1]
    service.release(first["seg"])
    assert first["pass"] == 0
    # The budget is 50 ms; the bound is generous for a shared machine, and far below the
    # frame it interrupted (tens of seconds of llvmpipe at 640x360).
    assert waited < 1.5, waited


def test_blender_side_threads_keep_running_while_the_process_renders(service):
    """The stall the issue measured: a thread calling the renderer holds the interpreter for
    whole draws. With the process, this interpreter's main thread keeps its rhythm."""
    graph = demos.load("city")
    view_job(service, graph, 320, 180)
    done = threading.Event()

    def drain():
        collect(service, "v", lambda e: e["type"] == "frame" and e["final"], keep_last=False)
        done.set()
    t = threading.Thread(target=drain, daemon=True)
    t.start()
    gaps, last = [], time.perf_counter()
    t_end = time.perf_counter() + 60
    while not done.is_set() and time.perf_counter() < t_end:
        time.sleep(0.01)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    t.join(5)
    assert done.is_set()
    assert len(gaps) > 20
    # A renderer holding this interpreter would make nearly every 10 ms sleep wait for a
    # draw (a tenth of a second or more each); the machine's own scheduling, on a loaded
    # machine, delays only a few of them. So the typical gap is the check, and the longest
    # only against a whole frame's hold.
    gaps.sort()
    assert gaps[len(gaps) // 2] < 0.05, gaps[len(gaps) // 2]
    assert gaps[int(0.9 * len(gaps))] < 0.15, gaps[int(0.9 * len(gaps))]
    assert gaps[-1] < 1.0, gaps[-1]


def test_a_render_job_returns_the_image_and_cancel_stops_one(service, renderer):
    graph = demos.load("seed_union")
    job = service.new_job()
    service.send({"op": "render", "channel": "r", "job": job, "graph": graph.dumps(),
                  "width": 64, "height": 40, "tile": 32, "settings": graph.sections.get("render", {})})
    events = collect(service, "r", lambda e: e["type"] == "image")
    assert [e["done"] for e in events if e["type"] == "progress"] == [1, 2, 3, 4]
    image = client_mod.image_from(service, events[-1])
    ref = renderer.render(graph, 64, 40)
    assert max(abs(a - b) for a, b in zip(image.color, ref.color)) < 1e-4
    assert max(abs(a - b) for a, b in zip(image.normal_depth, ref.normal_depth)) < 1e-3
    assert (image.width, image.height, image.colorspace) == (64, 40, "linear")

    city = demos.load("city")
    service.send({"op": "render", "channel": "r", "job": service.new_job(), "graph": city.dumps(),
                  "width": 512, "height": 512, "tile": 64, "interactive": True})
    collect(service, "r", lambda e: e["type"] == "progress")
    service.send({"op": "cancel", "channel": "r"})
    events = collect(service, "r", lambda e: e["type"] == "cancelled", timeout=30)
    assert not any(e["type"] == "image" for e in events)


def test_a_bake_job_gives_the_bakes_mesh(service, renderer):
    from glsl.mesh import bake as mesh_mod
    graph = demos.load("seed_subtraction")
    job = client_mod.Job(service, "bake", graph=graph.dumps(), resolution=24, normals="smooth")
    events = collect(service, job.channel, lambda e: e["type"] == "mesh")
    assert [e for e in events if e["type"] == "progress"]
    mesh = client_mod.mesh_from(service, events[-1])
    ref = mesh_mod.bake(graph, 24, renderer=renderer)
    assert (mesh.vertex_count, mesh.triangle_count) == (ref.vertex_count, ref.triangle_count) > (0, 0)
    assert list(mesh.triangles) == list(ref.triangles)
    assert max(abs(a - b) for a, b in zip(mesh.vertices, ref.vertices)) < 1e-6
    assert mesh.normals is not None and mesh.grid == ref.grid and not mesh.cancelled
    job.close()


def test_an_export_job_gives_the_export(service):
    from glsl.export import exporters
    graph = demos.load("terrain")
    job = client_mod.Job(service, "export", graph=graph.dumps(), base_dir=graph.base_dir,
                         format="shadertoy", name="t")
    events = collect(service, job.channel, lambda e: e["type"] == "export")
    ref = exporters.export_files(graph, "shadertoy", name="t")
    assert events[-1]["text"] == ref.text and sorted(events[-1]["files"]) == sorted(ref.files)
    job.close()


def test_gl_objects_and_memory_stay_flat_over_many_changes(service):
    graph = demos.load("seed_subtraction")

    def stats():
        service.send({"op": "stats", "channel": "s"})
        return collect(service, "s", lambda e: e["type"] == "stats")[-1]

    for k in range(20):
        view_job(service, graph, 64 + (k % 3), 40)
    collect(service, "v", lambda e: e["type"] == "frame" and e["final"], keep_last=False)
    before = stats()
    for k in range(200):
        g = graph.copy()
        g.sections.setdefault("camera", {})["location"] = [6.0 + 0.01 * k, -6.0, 4.0]
        view_job(service, g, 64 + (k % 3), 40)
        if k % 20 == 0:
            time.sleep(0.05)
    collect(service, "v", lambda e: e["type"] == "frame" and e["final"], keep_last=False)
    after = stats()
    assert after["gl_objects"] <= before["gl_objects"]
    assert after["segments"] <= 8
    assert after["rss_kib"] - before["rss_kib"] < 20 * 1024, (before, after)
    assert service.segment_count() == after["segments"]


def test_close_leaves_no_process_and_no_shared_memory(renderer):
    s = RenderService()
    view_job(s, demos.load("seed_union"), 32, 20)
    collect(s, "v", lambda e: e["type"] == "frame" and e["final"], keep_last=False)
    pid = s.pid
    assert glob.glob(f"/dev/shm/sdf-raymarch-{pid}-*") == []  # unlinked once both had them
    s.close()
    assert not _alive(pid)
    s.close()  # twice is fine


def test_the_process_ends_when_its_parent_dies():
    code = textwrap.dedent(f"""
        import sys, time, os
        sys.path.insert(0, {ROOT!r})
        from glsl.service.client import RenderService
        from sdf_nodes import demos
        s = RenderService()
        s.send({{"op": "view", "channel": "v", "job": 1, "graph": demos.load("city").dumps(),
                "width": 640, "height": 360}})
        while not s.wait("v", 5.0):
            pass
        print(s.pid, flush=True)
        os._exit(0)  # no close(), no atexit: as if Blender crashed
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    pid = int(r.stdout.split()[0])
    deadline = time.monotonic() + 10
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(pid)


def test_a_missing_interpreter_is_a_readable_error():
    s = RenderService(python="/nonexistent/python3")
    with pytest.raises(client_mod.ServiceError, match="could not start"):
        s.send({"op": "ping"})
    s.close()


def test_python_executable_is_this_interpreter():
    assert client_mod.python_executable() == sys.executable


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False
