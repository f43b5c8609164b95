"""The live viewport's render process (glsl/service/) from Blender's side, without Blender:
the same client the add-on uses, the same jobs, pictures through shared memory.

- `viewport_frame` (bench/viewport_frame.py) adds to its rows what the process costs: the
  first picture, the converged picture against one bare render of the same frame in the same
  process (`converged_over_bare`), the time of each pass, and the hand-over (`copy_ms`: the
  process writes a picture into shared memory; `transport_ms`: from its message to this side;
  `take_ms`: the copy out of the segment that Blender's GPUTexture upload starts with).
- `viewport_progressive` runs every demo: first picture, converged, passes, draws, and an edit
  of a parameter while the frame refines: how long until the process took the edited job up,
  between two draws of the frame it interrupts (`interrupt_ms`, against the budget), and until
  the edited view's first picture (`restart_ms`: the interruption plus a first pass).

Blender's GPUTexture upload itself happens only in a real window: tests/test_viewport.py logs
it ("SDF viewport picture ... upload N ms")."""
import time

from glsl.service.client import RenderService

BUDGET = 0.1
SIZE = (480, 270)


def start(progress=print):
    svc = RenderService()
    t0 = time.perf_counter()
    svc.start()
    while svc.hello is None and time.perf_counter() - t0 < 30:
        time.sleep(0.005)
    startup = svc.started[1] - svc.started[0] if svc.started and svc.started[1] else None
    progress(f"render process started in {1000 * (startup or 0):.0f} ms")
    return svc, startup


def _events(svc, channel, until, timeout=600):
    t_end = time.perf_counter() + timeout
    while time.perf_counter() < t_end:
        for e in svc.wait(channel, 0.5):
            if e.get("type") == "error":
                raise RuntimeError(e["message"])
            yield e
            if until(e):
                return
    raise RuntimeError(f"{channel}: no answer in {timeout} s")


def view(svc, graph, width, height, samples=1, budget=BUDGET, channel="bench-view"):
    """One progressive frame to convergence: figures in a dict."""
    job = svc.new_job()
    t0 = time.perf_counter()
    svc.send({"op": "view", "channel": channel, "job": job, "graph": graph.dumps(),
              "base_dir": graph.base_dir, "width": width, "height": height,
              "samples": samples, "budget": budget})
    first = None
    copy = transport = take = 0.0
    pictures = 0
    last = None
    for e in _events(svc, channel, lambda e: e.get("type") == "frame" and e["final"] and e["job"] == job):
        if e.get("type") != "frame":
            continue
        pictures += 1
        if first is None:
            first = time.perf_counter() - t0
        copy = max(copy, e["copy"])
        transport = max(transport, e["received"] - e["sent"])
        t1 = time.perf_counter()
        off, n = e["color"]
        mv = svc.view(e["seg"], off, n, "B")
        bytearray(mv)  # what an upload reads first
        mv.release()
        take = max(take, time.perf_counter() - t1)
        svc.release(e["seg"])
        last = e
    converged = time.perf_counter() - t0
    stats = last["pass_stats"]
    return {"first_ms": 1000 * first, "converged_s": converged, "passes": last["passes"],
            "pictures": pictures, "draws": sum(p["draws"] for p in stats),
            "pass_s": [round(p["seconds"], 3) for p in stats],
            "copy_ms": 1000 * copy, "transport_ms": 1000 * transport, "take_ms": 1000 * take}


def bare(svc, graph, width, height, channel="bench-bare"):
    """One render of the whole frame in the same process, with the viewport's program
    (parameters in the uniform block), in the renderer's own tiles."""
    job = svc.new_job()
    t0 = time.perf_counter()
    svc.send({"op": "render", "channel": channel, "job": job, "graph": graph.dumps(),
              "base_dir": graph.base_dir, "width": width, "height": height, "interactive": True,
              "settings": dict(graph.sections.get("render") or {}, samples=1)})
    for e in _events(svc, channel, lambda e: e.get("type") == "image"):
        if e.get("type") == "image":
            svc.release(e["seg"])
    return time.perf_counter() - t0


def edit_restart(svc, graph, width, height, edit, budget=BUDGET, channel="bench-edit"):
    """(seconds from an edited scene's job to its first picture, seconds until the process
    took it up: the interruption of the frame before), sent while that frame refines (after
    its second picture)."""
    job = svc.new_job()
    svc.send({"op": "view", "channel": channel, "job": job, "graph": graph.dumps(),
              "base_dir": graph.base_dir, "width": width, "height": height, "budget": budget})
    seen = 0
    for e in _events(svc, channel, lambda e: e.get("type") == "frame" and (e["final"] or seen >= 1)):
        if e.get("type") == "frame":
            seen += 1
            svc.release(e["seg"])
    edited = graph.copy()
    edit(edited)
    job2 = svc.new_job()
    t0 = time.perf_counter()
    svc.send({"op": "view", "channel": channel, "job": job2, "graph": edited.dumps(),
              "base_dir": edited.base_dir, "width": width, "height": height, "budget": budget})
    waited = interrupt = None
    for e in _events(svc, channel, lambda e: e.get("type") == "frame" and e["job"] == job2):
        if e.get("type") == "frame":
            if e["job"] == job2:
                waited = time.perf_counter() - t0
                interrupt = e["accepted"] - e["queued"]
            svc.release(e["seg"])
    svc.send({"op": "cancel", "channel": channel})
    return waited, interrupt


def first_float_param(graph):
    """(node id, param) of a number the edit can nudge: the first float parameter."""
    for node_id, node in graph.nodes.items():
        for k, v in node.params.items():
            if isinstance(v, float) and not isinstance(v, bool):
                return node_id, k
    return None


def nudge(graph):
    found = first_float_param(graph)
    if found is None:
        return lambda g: None
    node_id, k = found

    def edit(g):
        g.nodes[node_id].params[k] = g.nodes[node_id].params[k] * 1.05 + 0.01
    return edit


def run(demos, progress=print, size=SIZE):
    svc, startup = start(progress)
    rows = []
    try:
        w, h = size
        for name, graph in demos:
            progress(f"viewport progressive {w}x{h}: {name}")
            view(svc, graph, 16, 9)  # compile and learn the cost once
            b = bare(svc, graph, w, h)
            v = view(svc, graph, w, h)
            restart, interrupt = edit_restart(svc, graph, w, h, nudge(graph))
            rows.append({"scene": name, "first_ms": v["first_ms"], "converged_s": v["converged_s"],
                         "bare_s": b, "converged_over_bare": v["converged_s"] / b, "passes": v["passes"],
                         "draws": v["draws"], "interrupt_ms": 1000 * interrupt,
                         "interrupt_over_budget": interrupt / BUDGET, "restart_ms": 1000 * restart})
    finally:
        svc.close()
    ratios = [r["converged_over_bare"] for r in rows]
    worst = max(ratios) if ratios else None
    worst_interrupt = max(r["interrupt_over_budget"] for r in rows) if rows else None
    return {"name": "viewport_progressive", "size": f"{w}x{h}", "budget_ms": 1000 * BUDGET,
            "process_startup_ms": None if startup is None else 1000 * startup,
            "worst_converged_over_bare": worst, "worst_interrupt_over_budget": worst_interrupt, "rows": rows,
            "aim": "first picture <= 500 ms, converged <= 1.3x bare, an edit interrupts within a budget",
            "met": worst is not None and worst <= 1.3 and worst_interrupt <= 1.0
            and all(r["first_ms"] <= 500 for r in rows)}
