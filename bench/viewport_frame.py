"""6. The viewport frame at 1280x720: render and readback of the offscreen path (the only
drawing path so far: a worker thread's EGL context, read back and uploaded to a GPUTexture).
The upload happens inside Blender; tests/test_viewport.py logs it for the real window
("SDF viewport frame WxH: render, readback, upload")."""
from .timing import side_by_side

SIZE = (1280, 720)


def run(renderer, demos, progress=print):
    rows = []
    w, h = SIZE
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
    return {"name": "viewport_frame", "size": f"{w}x{h}", "rows": rows}
