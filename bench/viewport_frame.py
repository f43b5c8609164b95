"""6. The viewport frame at 1280x720: render and readback of the offscreen path, and the same
frame as the viewport now draws it, progressively in the render process
(bench/viewport_progressive.py): first picture, the time of each pass, converged against one
bare render in the same process, and the hand-over of a picture (the process's copy into
shared memory, the message's transport, the copy out that Blender's upload starts with). The
upload itself happens inside Blender; tests/test_viewport.py logs it for the real window
("SDF viewport picture ... upload N ms")."""
from . import viewport_progressive as vp
from .timing import side_by_side

SIZE = (1280, 720)


def run(renderer, demos, progress=print):
    rows = []
    w, h = SIZE
    svc, startup = vp.start(progress)
    try:
        for name in ("seed/02-subtraction.json", "city.json"):
            graph = next(g for n, g in demos if n == name)
            progress(f"viewport frame {w}x{h}: {name}")
            renderer.render(graph, 64, 36, interactive=True)  # compile once
            timings = {}

            def frame():
                img = renderer.render(graph, w, h, interactive=True, samples=1)
                timings.setdefault("render", []).append(img.timings["render"])
                timings.setdefault("readback", []).append(img.timings["readback"])
            total = side_by_side({"frame": frame}, repeats=2, warmup=0)["frame"]
            best = {k: min(v) for k, v in timings.items()}
            rows.append({"scene": name, "path": "offscreen EGL + readback", "frame_ms": 1000 * total,
                         "render_ms": 1000 * best["render"], "readback_ms": 1000 * best["readback"]})
            progress(f"viewport frame {w}x{h}: {name}, progressive in the render process")
            vp.view(svc, graph, 16, 9)  # compile there and learn the cost
            bare = vp.bare(svc, graph, w, h)
            v = vp.view(svc, graph, w, h)
            rows.append({"scene": name, "path": "render process, progressive", "frame_ms": 1000 * v["converged_s"],
                         "first_ms": v["first_ms"], "bare_ms": 1000 * bare,
                         "converged_over_bare": v["converged_s"] / bare, "passes": v["passes"],
                         "pass_s": v["pass_s"], "draws": v["draws"], "copy_ms": v["copy_ms"],
                         "transport_ms": v["transport_ms"], "take_ms": v["take_ms"]})
    finally:
        svc.close()
    return {"name": "viewport_frame", "size": f"{w}x{h}",
            "process_startup_ms": None if startup is None else 1000 * startup, "rows": rows}
