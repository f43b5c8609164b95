"""The folded variant of a resting view, compiled in a process of its own.

Once a viewport's view and tree rest, the render process (server.py) draws the rest of the
frame with the scene's parameters folded into the shader as constants: on llvmpipe the city
refines 3.4 times faster so (bench/README.md, `rest_fold`). That program must be compiled, and
compiling it in the render process would hold it for seconds (the city: about 1 s to link and
1 s more for llvmpipe's compile at the first draw), during which moderngl holds the
interpreter lock and the one GL thread, so an edit arriving then would wait for its first
picture. So a helper process started for it (this module's main()) compiles it and draws one
pixel with it, which leaves the compiled shader in Mesa's on-disk cache, keyed by its text;
the render process then finds it there in a few tens of milliseconds (the city: 30-75 ms to
link, 10-35 ms for the first draw, measured on llvmpipe), in two pieces between draws, and
switches. The helper stands at the lowest priority, is stopped while the render process draws
(a moved view: Warmer.pause) and killed as soon as an edit makes its program useless; it exits
when done, so its memory (about 200 MB for the city) is given back.

The helper checks that the cache works before saying so: it compiles and draws once more
after dropping its program, and reports the second time. Where the cache is off or missing
the render process stops folding at rest (server.py): it never compiles a program cold.

Not a thread with a context of its own: moderngl holds the interpreter lock through a compile
(the calls would have to go through ctypes), and Mesa keeps a program's compiled fragment
variants per context, so the render process's first draw would likely compile it again (not
tried). Not a second render process drawing the refinement itself: it would need the frame's
canvas and running mean both ways, region by region, and hold a second city program for as
long as it draws.
"""
import ast
import os
import signal
import subprocess
import sys
import threading
import time

from . import protocol
from .messages import read_camera, read_graph

# A compile is a hit when its second time (from the cache) takes less than this fraction of the
# first, or less than HIT_SECONDS (a scene so small that it compiles in no time either way).
HIT_FRACTION = 0.25
HIT_SECONDS = 0.15
CACHE_WRITE_WAIT = 1.0   # seconds before a check that missed is made again
HOLD = "SDF_RAYMARCH_WARM_HOLD"  # tests: a file the helper waits for before it compiles


def cache_disabled():
    """Whether Mesa's shader cache was switched off in this process's environment."""
    return any(os.environ.get(name, "").lower() in ("1", "true", "yes")
               for name in ("MESA_SHADER_CACHE_DISABLE", "MESA_GLSL_CACHE_DISABLE"))


def keys_text(keys):
    """Opcode keys (glsl/scene/interpreter.py) as a message field."""
    return repr(sorted(keys))


def read_keys(text):
    return frozenset(ast.literal_eval(text)) if text else frozenset()


def _time_warm(renderer, m, graph, camera):
    from ..render import progressive
    t0 = time.perf_counter()
    frame = progressive.prepare_frame(renderer, graph, int(m["width"]), int(m["height"]),
                                      camera=camera, settings=m.get("settings"),
                                      params=m.get("params") or "constants")
    progressive.warm(frame)
    return frame, time.perf_counter() - t0


def warm(m):
    """Compile and draw the folded program of a view message (server.py's, with the key of
    the program the render process wants), twice. Returns the answer for the render process."""
    from ..render import renderer as renderer_mod
    graph = read_graph(m)
    camera = read_camera(m.get("camera"))
    with renderer_mod.Renderer() as r:
        r.interpreter_keys = read_keys(m.get("interpreter_keys"))
        frame, cold = _time_warm(r, m, graph, camera)
        if frame.program_key != m["key"]:
            return {"error": "the helper generated another program than the render process"}
        r.clear_programs()
        _, check = _time_warm(r, m, graph, camera)
        if not _hit(cold, check):
            # Mesa writes its cache from a thread of its own, so a check at once after the
            # compile can come before the write (a miss on a loaded machine); once more later.
            time.sleep(CACHE_WRITE_WAIT)
            r.clear_programs()
            _, check = _time_warm(r, m, graph, camera)
    return {"cold": cold, "check": check, "cached": _hit(cold, check)}


def _hit(cold, check):
    return check < max(HIT_FRACTION * cold, HIT_SECONDS)


def main():
    """The helper's entry point: one message in (a line on stdin), one answer out, exit."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)   # stray prints (Mesa's) go to stderr, never into the answer
    sys.stdout = sys.stderr
    if hasattr(os, "nice"):
        try:
            os.nice(max(0, 19 - os.nice(0)))  # below the render process, which draws edits
        except OSError:
            pass
    m = {}
    try:
        m = protocol.decode(sys.stdin.buffer.readline())
        _die_with(m.get("parent"))
        hold = os.environ.get(HOLD)
        while hold and not os.path.exists(hold):
            time.sleep(0.02)
        answer = warm(m)
    except Exception as e:  # one readable line for the render process, whatever failed
        answer = {"error": f"{type(e).__name__}: {e}"}
    out.write(protocol.encode(dict(answer, type="warmed", key=m.get("key"))))
    out.flush()
    os._exit(0)


def _die_with(parent):
    """Linux: this process is killed when the render process dies, even while stopped
    (Warmer.pause): a helper left stopped by a render process that was killed would hold its
    memory for ever."""
    if not sys.platform.startswith("linux") or parent is None:
        return
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # it died before the line above
        os._exit(0)


class Warmer:
    """The render process's side: at most one helper at a time. post(message) puts the
    helper's answer ({"op": "warmed", "key", "cached", "cold", "check"} or with "error") into
    the render process's inbox, from a thread that waits in a read."""

    KEEP = 8   # answers kept, by key

    def __init__(self, post, clock=time.monotonic):
        self._post = post
        self._clock = clock
        self._ran = 0.0          # seconds the helper ran (not stopped) before _running_since
        self._running_since = None
        self._proc = None
        self.key = None          # the program the helper compiles (or did; None once killed)
        self.graph = None        # the graph text it compiles it for
        self.results = {}
        self.started = 0         # helpers started (stats)
        self.paused = False      # stopped (SIGSTOP) while a job draws
        self.cancelled = 0       # helpers killed because an edit made their program useless
        self.stable = False      # the helper's program is the same for any graph's numbers

    @property
    def busy(self):
        return self._proc is not None and self._proc.poll() is None

    def request(self, key, message, stable=False):
        """Have the helper compile program `key` for a view message (unless it does already
        or did). The message's "params" say which variant ("constants" unless given; with
        "interpreted", its "interpreter_keys"). stable: the program does not depend on the
        graph's numbers (the interpreter's), so a new view does not make it stale."""
        if key in self.results or (self.busy and self.key == key):
            return
        self.cancel()
        self.stable = stable
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        argv = protocol.boot_argv(list(sys.path), root, protocol.PACKAGE, "glsl.service.warm")
        proc = subprocess.Popen([sys.executable, *argv],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self._proc, self.key, self.graph = proc, key, message.get("graph")
        self.paused = False
        self._ran, self._running_since = 0.0, self._clock()
        self.started += 1
        job = {k: message.get(k) for k in ("graph", "base_dir", "settings", "camera", "width", "height",
                                           "params", "interpreter_keys")}
        job.update({k: message[k] for k in ("frame", "fps") if k in message})  # Scene Time's
        try:
            proc.stdin.write(protocol.encode(dict(job, key=key, parent=os.getpid())))
            proc.stdin.close()
        except OSError:
            pass  # it died at once: the reader says so
        threading.Thread(target=self._read, args=(proc, key), name="sdf-service-warm", daemon=True).start()

    def _read(self, proc, key):
        line = b""
        try:
            line = proc.stdout.readline()
        except (OSError, ValueError):
            pass
        status = proc.wait()
        try:
            answer = protocol.decode(line) if line.strip() else None
        except ValueError:
            answer = None
        if getattr(proc, "cancelled", False):
            return  # cancel() killed it: nobody waits for this answer
        if answer is None:
            answer = {"error": f"the compiling helper stopped (exit status {status})"}
        self._post(dict(answer, op="warmed", key=key, pid=proc.pid))

    def answer(self, m):
        """The helper's answer arrived (in the render process's main thread)."""
        if self._proc is not None and m.get("pid") == self._proc.pid:
            self._proc = None
        self.results[m["key"]] = m
        while len(self.results) > self.KEEP:
            self.results.pop(next(iter(self.results)))

    def stale(self, graph_text):
        """A new view arrived: a helper compiling for another graph (another parameter, another
        node) compiles a program nobody will draw; it is stopped now, so the edit has the
        cores. A move of the view changes no program: that compile goes on."""
        if self.busy and graph_text != self.graph and not self.stable:
            self.cancel()
            self.cancelled += 1

    def ran(self):
        """Seconds the current helper has run, its stops left out: what a view's patience
        with it is measured by (a helper stopped because another job draws is not late)."""
        if self._running_since is None:
            return self._ran
        return self._ran + self._clock() - self._running_since

    def pause(self):
        """Stop the helper while the render process draws (a moved view's frame, another
        channel's job): its compile, even at the lowest priority, can take the cores from the
        draws of an edit's first picture (bench rest_fold, a moved city view's first picture at
        640x360 on a loaded llvmpipe, beside a running helper: 1.54 and 0.99 times as long as
        alone in two runs; stopped: 0.96). It goes on when the render process waits for it
        (resume()). Only where SIGSTOP exists."""
        if not self.paused and self.busy and hasattr(signal, "SIGSTOP"):
            self._proc.send_signal(signal.SIGSTOP)
            self.paused = True
            self._ran, self._running_since = self.ran(), None

    def resume(self):
        if self.paused:
            self.paused = False
            if self.busy:
                self._proc.send_signal(signal.SIGCONT)
                self._running_since = self._clock()

    def cancel(self):
        proc, self._proc = self._proc, None
        self.paused = False
        if proc is not None and proc.poll() is None:
            self.key = None
            proc.cancelled = True
            proc.kill()   # a compile cannot be interrupted otherwise (stopped or not)
            try:
                proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                pass
        if proc is not None:
            try:
                proc.stdout.close()
            except (OSError, ValueError):
                pass
