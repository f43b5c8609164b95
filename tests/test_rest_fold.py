"""The viewport's folded shader at rest (glsl/service/server.py RestFold, glsl/service/warm.py):
once a view has rested, its frame goes on with the parameters folded into the shader, compiled
by a helper process; edits never compile and never wait for that compile.

The render process runs here in this process (its Server on a thread) so its clock can be a
fake one: "rested" is what the test says, not what the machine's load makes it. Orderings are
asserted, never durations."""
import collections
import os
import threading
import time

import pytest

from glsl.render import camera as camera_mod
from glsl.render import progressive as pg
from glsl.service import protocol, server as server_mod, warm
from sdf_nodes import demos

pytestmark = pytest.mark.gpu
WAIT = 240.0   # seconds before a test gives up waiting for a message (a loaded machine)


class InProcess:
    """A Server on a thread, fed through a pipe, its messages collected; pictures are given
    back as they come (a viewport that has shown them)."""

    def __init__(self):
        r, self._w = os.pipe()
        self.now = 0.0
        self.messages = []
        self._cond = threading.Condition()
        self.srv = server_mod.Server(os.fdopen(r, "rb"), self)
        self.srv.clock = lambda: self.now
        self.thread = threading.Thread(target=self.srv.run, name="test-server", daemon=True)
        self.thread.start()

    # the server's output stream
    def write(self, data):
        for line in data.splitlines():
            m = protocol.decode(line)
            if m.get("type") == "frame":
                self.srv._post({"op": "release", "seg": m["seg"]})
            with self._cond:
                self.messages.append(m)
                self._cond.notify_all()

    def flush(self):
        pass

    def send(self, m):
        os.write(self._w, protocol.encode(m))

    def wait_for(self, pred, what):
        deadline = time.monotonic() + WAIT
        with self._cond:
            while True:
                for m in self.messages:
                    if m.get("type") == "error":
                        raise AssertionError(m)
                    if pred(m):
                        return m
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"no {what}; last messages {self.messages[-4:]}")
                self._cond.wait(min(left, 0.5))

    def index(self, m):
        with self._cond:
            return next(i for i, x in enumerate(self.messages) if x is m)

    def stats(self):
        token = time.monotonic()
        self.send({"op": "ping", "t": token})  # answered after everything sent before it
        self.wait_for(lambda m: m.get("type") == "pong" and m.get("t") == token, "pong")
        self.send({"op": "stats", "channel": f"stats-{token}"})
        return self.wait_for(lambda m: m.get("type") == "stats" and m.get("channel") == f"stats-{token}", "stats")

    def close(self):
        self.send({"op": "quit"})
        self.thread.join(timeout=30)
        os.close(self._w)


@pytest.fixture
def proc(monkeypatch):
    monkeypatch.delenv("MESA_SHADER_CACHE_DISABLE", raising=False)
    monkeypatch.delenv("MESA_GLSL_CACHE_DISABLE", raising=False)
    p = InProcess()
    yield p
    p.close()


JOBS = iter(range(1, 10 ** 6))


def view(p, graph, width=160, height=90, samples=200, camera_shift=0.0, **rest):
    """A view job long enough to outlast the test's steps (many samples), folding at rest
    whatever is left to draw (min_work 0). The camera travels beside the graph, as the
    viewport's does (a move of the view leaves the graph's text as it was)."""
    section = dict(graph.sections.get("camera") or {})
    section["location"] = [section["location"][0] + camera_shift, *section["location"][1:]]
    cam = camera_mod.from_section(section, width, height, graph.focus_bounds())
    job = next(JOBS)
    p.send({"op": "view", "channel": "v", "job": job, "graph": graph.dumps(), "width": width,
            "height": height, "samples": samples, "budget": 0.05, "lowest": 8,
            "camera": camera_mod.to_dict(cam), "rest": {"min_work": 0, **rest}})
    return job


def frame_of(job, **match):
    return lambda m: m.get("type") == "frame" and m["job"] == job and all(m.get(k) == v for k, v in match.items())


def rest_of(job, state):
    return lambda m: m.get("type") == "rest" and m["job"] == job and m["state"] == state


def edited(graph, radius):
    g = graph.copy()
    g.nodes["sphere"].params["radius"] = radius
    return g


def test_the_switch_comes_after_rest_never_during_edits_and_edits_never_compile(proc):
    graph = demos.load("seed_subtraction")
    first = view(proc, graph)
    proc.wait_for(frame_of(first), "first picture")
    before = proc.stats()["compiles"]
    # A burst of edits, each within the rest time of the one before: none rests.
    jobs = []
    for k in range(4):
        proc.now += 0.3
        jobs.append(view(proc, edited(graph, 1.25 + 0.02 * k)))
        proc.wait_for(frame_of(jobs[-1]), "an edit's picture")
    assert proc.stats()["compiles"] == before   # 0 compiles on the edit path
    assert not [m for m in proc.messages if m.get("type") == "rest" and m["state"] != "off"]
    assert all(not m["folded"] and not m["compiled"] for m in proc.messages
               if m.get("type") == "frame" and m["job"] in jobs)
    # The last edit rests: its frame goes on folded, from the helper's compile.
    proc.now += 0.6
    proc.wait_for(rest_of(jobs[-1], "compiling"), "the folded compile")
    switched = proc.wait_for(rest_of(jobs[-1], "switched"), "the switch")
    folded = proc.wait_for(frame_of(jobs[-1], folded=True), "a folded picture")
    assert proc.index(folded) > proc.index(switched)
    st = proc.stats()
    assert st["warm_helpers"] == 1 and st["rest_off"] is None
    assert st["compiles"] == before + 1          # the folded program, found in Mesa's cache
    # The next edit goes back to the block program at once, with no compile.
    proc.now += 0.1
    again = view(proc, edited(graph, 1.2))
    pic = proc.wait_for(frame_of(again), "the next edit's picture")
    assert not pic["folded"] and not pic["compiled"]
    assert proc.stats()["compiles"] == before + 1


def test_an_edit_during_the_folded_compile_is_drawn_at_once(proc, tmp_path, monkeypatch):
    """The helper is held (it waits for a file before compiling): an edit's first picture
    comes while the compile has not even begun, so it cannot have waited for it."""
    hold = tmp_path / "go"
    monkeypatch.setenv(warm.HOLD, str(hold))
    graph = demos.load("seed_subtraction")
    job = view(proc, graph)
    proc.wait_for(frame_of(job), "first picture")
    proc.now += 0.6
    proc.wait_for(rest_of(job, "compiling"), "the folded compile")
    # The view moves (same tree, same folded program): drawn at once, the compile goes on.
    moved = view(proc, graph, camera_shift=0.5)
    proc.wait_for(frame_of(moved), "the moved view's picture")
    assert proc.srv.warmer.busy and not proc.srv.warmer.results
    # An edit of a parameter: drawn at once, and the compile it made useless is stopped.
    edit = view(proc, edited(graph, 1.2), camera_shift=0.5)
    proc.wait_for(frame_of(edit), "the edit's picture")
    st = proc.stats()
    assert st["warm_cancelled"] == 1 and not proc.srv.warmer.results
    assert not [m for m in proc.messages if m.get("type") == "rest" and m["state"] == "switched"]
    # Released, the edit's own rest compiles its program and switches.
    hold.touch()
    proc.now += 0.6
    proc.wait_for(rest_of(edit, "switched"), "the edit's switch")
    assert proc.stats()["warm_helpers"] == 2
    # Moved again after the switch: the folded program is held, so the moved view draws with
    # it from its first picture, with no compile and no rest to wait for.
    before = proc.stats()["compiles"]
    moved_again = view(proc, edited(graph, 1.2), camera_shift=1.0)
    pic = proc.wait_for(frame_of(moved_again), "the moved view's picture")
    assert pic["folded"] and not pic["compiled"] and pic["program"] == "constants"
    assert proc.stats()["compiles"] == before
    assert not [m for m in proc.messages if m.get("type") == "rest" and m["job"] == moved_again
                and m["state"] == "compiling"]
    assert proc.stats()["warm_helpers"] == 2
    # An edit of a parameter then goes back to the block program at once.
    edit_again = view(proc, edited(graph, 1.3), camera_shift=1.0)
    pic = proc.wait_for(frame_of(edit_again), "the edit's picture")
    assert not pic["folded"] and pic["program"] == "block"


def _state(pid):
    with open(f"/proc/{pid}/stat") as f:
        return f.read().rsplit(")", 1)[1].split()[0]


def _becomes(pid, stopped):
    """Whether the process comes to be stopped (or running), once the signal sent to it has
    arrived (signals are delivered asynchronously)."""
    for _ in range(500):
        if (_state(pid) == "T") == stopped:
            return True
        time.sleep(0.01)
    return False


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="reads process states from /proc")
def test_the_helper_is_stopped_while_the_render_process_draws(tmp_path, monkeypatch):
    """pause() stops the helper (state T), resume() lets it go on, cancel() ends it even
    stopped, and its answer is then dropped."""
    monkeypatch.setenv(warm.HOLD, str(tmp_path / "never"))
    answers = []
    w = warm.Warmer(answers.append)
    graph = demos.load("seed_subtraction")
    w.request("some-key", {"graph": graph.dumps(), "width": 8, "height": 8})
    pid = w._proc.pid
    try:
        w.pause()
        assert w.paused and _becomes(pid, stopped=True)
        w.resume()
        assert not w.paused and _becomes(pid, stopped=False)
        w.pause()
    finally:
        w.cancel()
    assert not w.busy and w.key is None
    with pytest.raises(FileNotFoundError):
        _state(pid)
    assert answers == []


def test_a_starved_helper_leaves_the_resting_view_drawing_on_unfolded(proc, tmp_path, monkeypatch):
    """The helper never gets to its compile (held, as one starved by other work on the
    machine): once it has run longer than the server's patience the view stops waiting, the
    helper is stopped and the frame draws on with the block program. For a while after, a
    resting view does not wait for a helper again; then it tries again."""
    monkeypatch.setenv(warm.HOLD, str(tmp_path / "never"))
    graph = demos.load("seed_subtraction")
    job = view(proc, graph)
    proc.wait_for(frame_of(job), "first picture")
    proc.now += 0.6
    proc.wait_for(rest_of(job, "compiling"), "the folded compile")
    proc.stats()  # answered once the step that said so has begun its wait
    proc.now += proc.srv.patience() - 1.0
    proc.stats()
    assert proc.srv.warmer.busy and not [m for m in proc.messages if m.get("type") == "rest" and m["state"] == "off"]
    proc.now += 2.0
    off = proc.wait_for(rest_of(job, "off"), "the wait given up")
    assert "longer than" in off["reason"] and not proc.srv.warmer.busy
    after = proc.wait_for(lambda m: frame_of(job)(m) and proc.index(m) > proc.index(off), "a picture after")
    assert after["program"] == "block" and not after["folded"]
    assert proc.stats()["rest_off"] is None
    helpers = proc.stats()["warm_helpers"]
    moved = view(proc, graph, camera_shift=0.5)
    proc.wait_for(frame_of(moved), "the moved view's picture")
    proc.now += 0.6
    assert "too late" in proc.wait_for(rest_of(moved, "off"), "no wait")["reason"]
    assert proc.stats()["warm_helpers"] == helpers
    proc.now += server_mod.LATE_BACKOFF
    again = view(proc, graph, camera_shift=1.0)
    proc.wait_for(frame_of(again), "the next view's picture")
    proc.now += 0.6
    proc.wait_for(rest_of(again, "compiling"), "a folded compile again")


def test_a_helper_stopped_while_another_job_draws_is_not_late():
    """Patience counts the time the helper ran: stopped (Warmer.pause, another job draws), it
    is not judged starved."""
    now = [0.0]
    w = warm.Warmer(lambda m: None, clock=lambda: now[0])
    w._proc = type("Running", (), {"poll": lambda self: None, "send_signal": lambda self, sig: None})()
    w._ran, w._running_since = 0.0, 0.0
    now[0] = 5.0
    w.pause()
    now[0] = 500.0
    assert w.ran() == 5.0
    w.resume()
    now[0] = 507.0
    assert w.ran() == 12.0
    w._proc = None


def test_the_helpers_cache_check_is_made_again_after_a_miss(monkeypatch):
    """Mesa writes its cache from a thread of its own: a check at once after the compile can
    miss on a loaded machine. The helper checks once more before it reports no hit."""
    from glsl.render import renderer as renderer_mod

    class NoGL:
        interpreter_keys = None

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def clear_programs(self):
            pass

    class Frame:
        program_key = "k"

    def scripted(seconds):
        it = iter(seconds)
        monkeypatch.setattr(warm, "_time_warm", lambda r, m, g, c: (Frame(), next(it)))

    monkeypatch.setattr(renderer_mod, "Renderer", NoGL)
    monkeypatch.setattr(warm, "CACHE_WRITE_WAIT", 0.0)
    m = {"graph": demos.load("seed_subtraction").dumps(), "key": "k"}
    scripted([3.0, 2.9, 0.05])   # the first check came before the write
    answer = warm.warm(m)
    assert answer["cached"] and answer["check"] == 0.05
    scripted([3.0, 2.9, 2.8])    # no cache
    assert not warm.warm(m)["cached"]
    scripted([3.0, 0.05])        # a hit at once: no second check
    assert warm.warm(m)["cached"]


def test_without_mesas_shader_cache_a_resting_view_keeps_the_block(proc, monkeypatch):
    monkeypatch.setenv("MESA_SHADER_CACHE_DISABLE", "true")
    job = view(proc, demos.load("seed_subtraction"))
    proc.wait_for(frame_of(job), "first picture")
    proc.now += 0.6
    off = proc.wait_for(rest_of(job, "off"), "no fold")
    assert "cache" in off["reason"]
    assert proc.stats()["warm_helpers"] == 0


def _pictures(renderer, graph, switch_after=None, w=64, h=36, samples=4):
    """Every pass's picture of a progressive frame (show_every large: only whole passes),
    switched to the folded program after pass `switch_after`."""
    frame = pg.ProgressiveFrame(renderer, graph, w, h, samples=samples, budget=0.05, lowest=8,
                                cost=pg.CostModel(), show_every=1e9)
    out = []
    for pic in frame.steps():
        if pic is None:
            continue
        out.append((pic.pass_index, list(pic.color)))
        if switch_after is not None and pic.pass_index == switch_after:
            folded = frame.variant("constants", slot="rest")
            assert folded.program_key != frame.frame.program_key and "SdfParams" not in folded.source
            pg.warm(folded)
            frame.switch(folded)
    assert (frame.switched is not None) == (switch_after is not None)
    assert switch_after is None or frame.frame is folded  # the last passes drew with it
    return out


def _mean_diff_255(a, b):
    rgb = [abs(x - y) for i, (x, y) in enumerate(zip(a, b)) if i % 4 != 3]
    return 255.0 * sum(rgb) / len(rgb), 255.0 * max(rgb)


@pytest.mark.parametrize("demo", ["seed_subtraction", "building"])
def test_a_frame_switched_to_the_folded_program_refines_to_the_block_programs_picture(renderer, demo):
    """Every picture after the switch (mid-levels, samples, the converged one) against the
    same picture drawn by the block program alone: the same samples at the same offsets, so
    nothing jumps when the program changes (mean under 1/255; on llvmpipe the pictures are
    the same to the bit, the city's too)."""
    graph = demos.load(demo)
    block = _pictures(renderer, graph)
    switched = _pictures(renderer, graph, switch_after=1)
    assert [i for i, _ in block] == [i for i, _ in switched]
    for (i, a), (_, b) in zip(block, switched):
        mean, worst = _mean_diff_255(a, b)
        assert mean < 1.0, (i, mean, worst)
        if i <= 1:
            assert a == b  # drawn before the switch: the very same pixels


def test_the_folded_slot_holds_one_program(renderer):
    """A resting viewport after each edit makes a new folded program; the slot keeps the
    newest only (a city program holds 74-165 MB of llvmpipe's memory)."""
    graph = demos.load("seed_subtraction")
    frames = []
    keys = collections.OrderedDict()
    for radius in (1.1, 1.2, 1.3):
        pf = pg.ProgressiveFrame(renderer, edited(graph, radius), 8, 8)
        f = pf.variant("constants", slot="rest")
        frames.append(f)
        keys[f.program_key] = True
        pf.release()
    held = [k for k in keys if renderer._programs.get(k) is not None]
    assert held == [frames[-1].program_key]
    # A frame whose program the slot let go finds it again (a compile, or Mesa's cache).
    frames[0].draw(0, 0, 1, 1, planes=1)
    assert renderer._programs.get(frames[0].program_key) is not None
