"""The render process: jobs in, pictures, images, meshes and exports out (protocol.py).

Started by client.py with the interpreter Blender runs and Blender's sys.path; it imports only
the glsl stages and the standard library (and moderngl through them). One main thread owns the
EGL context and runs the jobs; a reader thread takes the messages off stdin as they come, so
a job is replaced or cancelled between two draws of the one before it.

Jobs run on channels (one per viewport, one per F12 render, one per bake or export): a new
job on a channel replaces the one running there (the newest view wins); the channels' jobs
take turns draw by draw. Each job is a generator that yields after every bounded piece of GPU
work, so the scheduler can look at new messages in between:

- "view": a progressive viewport frame (glsl/render/progressive.py): "frame" messages with
  pictures in shared memory, coarse first, until the converged one ("final": true);
- "render": a final image (F12, `blender -b`) in tiles with "progress", then "image";
- "bake": glsl.mesh.bake with "progress", then "mesh";
- "export": glsl.export.exporters.export_files, then "export";
- "mesh_grid": a Mesh Object's distance grid (glsl/meshfield) with "progress", then "mesh_grid".
Errors go back as "error" messages with one readable line; the process never stops for them.
"""
import base64
import collections
import os
import sys
import threading
import time
import traceback

from .._siblings import sdf_nodes
from ..render import progressive
from ..render import renderer as renderer_mod
from ..scene import interpreter
from . import protocol, warm
from .messages import read_camera, read_graph

MAX_SEGMENTS = 8
# A viewport rests once its view and tree have not changed for this long; it then draws the
# rest of its frame with the parameters folded (RestFold).
REST_AFTER = 0.5
# The first compile estimate (seconds) before a helper has measured one: a resting frame is
# folded only when more drawing than that is left (the city on llvmpipe: 2-3 s).
COMPILE_ESTIMATE = 2.0
# A folded program found in Mesa's cache loads in tens of ms (the city: 50-110 ms); a load
# slower than this was a compile, which must not happen twice: folding at rest stops.
SLOW_LOAD = 0.5
LOG = bool(os.environ.get("SDF_RAYMARCH_LOG_TIMINGS"))
# Whether a view whose program had to be compiled has the interpreter made ready for the next
# change of its tree's shape (RestInterpreter); a view message's rest options say otherwise
# ({"interpreter": false}). "0" turns it off for the process (the test suite, whose hundreds
# of scenes would each start a helper).
INTERPRETER = os.environ.get("SDF_RAYMARCH_INTERPRETER", "1") != "0"
SHOW_EVERY = 1.0   # seconds between pictures handed over while one pass is under way
# How long a view waits, drawing nothing, for the helper's compile (RestFold, Upgrade): a few
# times the last cold compile measured, never less than PATIENCE_MIN seconds. The helper runs
# at the lowest priority, so other work on the machine can starve it (a nice-19 process beside
# a busy nice-0 one gets about 1.5 % of a core); past this the view stops waiting rather than
# stand still: an Upgrade compiles its program here, a RestFold draws on unfolded.
PATIENCE_MIN = 20.0
PATIENCE_FACTOR = 5.0
# After a helper came too late, views do not wait for one for this long (seconds): on a machine
# that busy each rest would otherwise stand still for the whole patience again.
LATE_BACKOFF = 120.0


WAIT = "wait"      # what a job yields while it cannot go on (no free segment)


class Stop(Exception):
    pass


class Server:
    def __init__(self, inp, out):
        self._in, self._out = inp, out
        self._cond = threading.Condition()
        self._inbox = collections.deque()
        self._eof = False
        self.tasks = collections.OrderedDict()   # channel -> (job id, generator)
        self.segments = {}
        self._next_segment = 1
        self._renderer = None
        self.costs = {}                          # program key -> progressive.CostModel
        self.clock = time.monotonic              # what "resting" is measured by (tests replace it)
        # the helper that compiles folded programs; its run time on this server's clock
        self.warmer = warm.Warmer(self._post, clock=lambda: self.clock())
        self.rest_off = None                     # why folding at rest stopped, once it did
        self.compile_estimate = COMPILE_ESTIMATE
        self.helper_late_at = None               # when a view last gave up waiting for the helper
        # (graph text, its time key) whose folded program the renderer's "rest" slot holds: a
        # view of it moved since it rested draws folded from its first picture (view_job).
        self.folded_for = None
        self._reader = threading.Thread(target=self._read, name="sdf-service-reader", daemon=True)

    # --- messages -------------------------------------------------------------------------------

    def _read(self):
        try:
            for line in self._in:
                if not line.strip():
                    continue
                try:
                    message = protocol.decode(line)
                except ValueError:
                    continue
                with self._cond:
                    self._inbox.append(message)
                    self._cond.notify()
        finally:
            with self._cond:
                self._eof = True
                self._cond.notify()

    def _post(self, message):
        """A message from inside the process (the helper's answer), handled as if read."""
        with self._cond:
            self._inbox.append(message)
            self._cond.notify()

    def send(self, message):
        self._out.write(protocol.encode(message))
        self._out.flush()

    def _take(self, block, timeout=None):
        with self._cond:
            if block:
                deadline = None if timeout is None else time.monotonic() + timeout
                while not self._inbox and not self._eof:
                    left = 1.0 if deadline is None else deadline - time.monotonic()
                    if left <= 0:
                        break
                    self._cond.wait(min(left, 1.0))
            if not self._inbox and self._eof:
                raise Stop()
            out = list(self._inbox)
            self._inbox.clear()
            return out

    def pending_for(self, channel):
        """Whether a message waiting in the inbox replaces or cancels channel's job (the bake
        and export look, since they run to the end without yielding)."""
        with self._cond:
            return any(m.get("channel") == channel and m.get("op") in ("view", "render", "bake", "export", "cancel")
                       for m in self._inbox) or self._eof

    # --- resources ------------------------------------------------------------------------------

    def renderer(self):
        if self._renderer is None or self._renderer.ctx is None:
            self._renderer = renderer_mod.Renderer()
        return self._renderer

    def rest_fold_reason(self):
        """Why a resting viewport keeps the uniform block, or None when it folds: only where
        final renders fold (software rasterisers: Renderer.fold), and only with Mesa's shader
        cache, through which the helper's compile reaches this process (warm.py)."""
        r = self.renderer()
        if self.rest_off:
            return self.rest_off
        if not r.fold:
            return "parameters are folded only where final renders fold them (Renderer.fold)"
        if "mesa" not in str(r.ctx.info.get("GL_VERSION", "")).lower():
            return "not a Mesa driver: no shader cache to hand a compiled program over"
        if warm.cache_disabled():
            return "Mesa's shader cache is off (MESA_SHADER_CACHE_DISABLE)"
        return None

    def patience(self):
        """Seconds a view waits for the helper's compile (PATIENCE_MIN)."""
        return max(PATIENCE_MIN, PATIENCE_FACTOR * self.compile_estimate)

    def gave_up_on_helper(self):
        """A view waited past the patience: the helper is stopped, and for LATE_BACKOFF
        seconds no view waits for one (late_reason)."""
        self.warmer.cancel()
        self.helper_late_at = self.clock()
        return f"the compiling helper took longer than {self.patience():.0f} s"

    def late_reason(self):
        """Why a view does not wait for the helper now (it came too late lately), or None."""
        if self.helper_late_at is not None and self.clock() - self.helper_late_at < LATE_BACKOFF:
            return f"the compiling helper came too late {self.clock() - self.helper_late_at:.0f} s ago"
        return None

    def stop_folding(self, reason):
        """Folding at rest cannot keep its promise here (no cache hit): never again in this
        process, rather than one cold compile where an edit could wait for it."""
        self.rest_off = reason
        print(f"SDF render process: no folding at rest from now on: {reason}", file=sys.stderr, flush=True)

    def segment(self, nbytes):
        """A free segment of at least nbytes, or None while every one is held by Blender."""
        free = [s for s in self.segments.values() if not s.busy and s.size >= nbytes]
        if free:
            seg = min(free, key=lambda s: s.size)
        else:
            if len(self.segments) >= MAX_SEGMENTS:
                idle = [s for s in self.segments.values() if not s.busy]
                if not idle:
                    return None
                drop = max(idle, key=lambda s: s.size)
                del self.segments[drop.id]
                drop.close()
                self.send({"type": "drop", "seg": drop.id})
            seg = protocol.Segment.create(self._next_segment, nbytes)
            self._next_segment += 1
            self.segments[seg.id] = seg
            self.send({"type": "segment", "seg": seg.id, "path": seg.path, "size": seg.size})
        seg.busy = True
        return seg

    def wait_segment(self, nbytes):
        """A generator step: yields until a segment is free (Blender releases them after
        uploading), then returns it."""
        while True:
            seg = self.segment(nbytes)
            if seg is not None:
                return seg
            yield WAIT

    # --- the loop -------------------------------------------------------------------------------

    def run(self):
        self._reader.start()
        self.send({"type": "hello", "pid": os.getpid(), "python": list(sys.version_info[:3])})
        if LOG:
            print(f"SDF render process {os.getpid()}: ready", file=sys.stderr, flush=True)
        waiting = set()   # channels whose job waits for Blender to give memory back
        try:
            while True:
                stalled = bool(self.tasks) and waiting >= set(self.tasks)
                # The helper compiling a folded program runs only while nothing here draws.
                if self.tasks and not stalled:
                    self.warmer.pause()
                else:
                    self.warmer.resume()
                messages = self._take(block=not self.tasks or stalled, timeout=0.05 if stalled else None)
                if messages:
                    waiting.clear()
                for m in messages:
                    self.handle(m)
                if self.tasks:
                    channel, (job, gen) = next(iter(self.tasks.items()))
                    self.tasks.move_to_end(channel)  # round robin between channels
                    try:
                        if next(gen) == WAIT:
                            waiting.add(channel)
                        else:
                            waiting.discard(channel)
                    except StopIteration:
                        if self.tasks.get(channel, (None,))[0] == job:
                            del self.tasks[channel]
                    except Exception as e:  # a job's failure is its own, never the process's
                        if self.tasks.get(channel, (None,))[0] == job:
                            del self.tasks[channel]
                        self.send(error_message(channel, job, e))
        except Stop:
            pass
        finally:
            self.shutdown()

    def shutdown(self):
        for _, gen in self.tasks.values():
            gen.close()
        self.tasks.clear()
        self.warmer.cancel()
        for seg in self.segments.values():
            seg.close()
        self.segments.clear()
        if self._renderer is not None:
            try:
                self._renderer.release()
            except Exception:
                pass
            self._renderer = None

    def handle(self, m):
        op, channel, job = m.get("op"), m.get("channel"), m.get("job")
        if op in TASKS:
            old = self.tasks.pop(channel, None)
            if old is not None:
                old[1].close()
            if op == "view":
                self.warmer.stale(m.get("graph"))
            m["accepted"] = time.time()  # between two draws of whatever ran: the interruption
            m["accepted_at"] = self.clock()
            self.tasks[channel] = (job, TASKS[op](self, m))
        elif op == "cancel":
            old = self.tasks.pop(channel, None)
            if old is not None:
                old[1].close()
                self.send({"type": "cancelled", "channel": channel, "job": old[0]})
        elif op == "release":
            seg = self.segments.get(m.get("seg"))
            if seg is not None:
                seg.busy = False
        elif op == "warmed":
            self.warmer.answer(m)
            if m.get("cached") and m["cold"] > 2 * m["check"]:  # a compile, not a cache hit
                self.compile_estimate = m["cold"]
        elif op == "ping":
            self.send({"type": "pong", "channel": channel, "t": m.get("t")})
        elif op == "stats":
            r = self._renderer
            self.send({"type": "stats", "channel": channel,
                       "gl_objects": r.live_objects() if r is not None and r.ctx is not None else 0,
                       "segments": len(self.segments), "rss_kib": rss_kib(),
                       "segment_kib": sum(s.size for s in self.segments.values()) // 1024,
                       "tasks": len(self.tasks), "compiles": r.compiles if r is not None else 0,
                       "programs": len(r._programs) if r is not None and r.ctx is not None else 0,
                       "warm_helpers": self.warmer.started, "warm_cancelled": self.warmer.cancelled,
                       "rest_off": self.rest_off})
        elif op == "quit":
            raise Stop()


def error_message(channel, job, e):
    readable = (renderer_mod.RenderError, sdf_nodes.SceneError)
    text = str(e) if isinstance(e, readable) else f"{type(e).__name__}: {e}"
    if not isinstance(e, readable):
        traceback.print_exc()
    return {"type": "error", "channel": channel, "job": job, "message": text,
            "node": getattr(e, "node", None)}


def rss_kib():
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


# --- jobs ---------------------------------------------------------------------------------------

def _compiling(server, channel, job):
    def on_compile():
        server.send({"type": "status", "channel": channel, "job": job, "text": "Compiling shader…"})
    return on_compile


def _interpreted(r, graph):
    """Whether a view draws with the interpreter: its own program is not compiled, and the
    interpreter variant the renderer holds (its interpreter_keys, set by RestInterpreter)
    runs its program (the shape of the tree changed, into one whose opcodes it has)."""
    if not r.interpreter_keys:
        return False
    try:
        if r.has_program(graph, interactive=True):
            return False
        return r.slot_holds("interpreter", r.generate(graph, None, "interpreted")[2])
    except interpreter.Unsupported:
        return False


def _folded_held(server, r, graph, m):
    """Whether the program with this graph's numbers folded is held compiled (its view rested
    before, and only the view moved since): the frame draws with it from the start."""
    if not (m.get("rest") or {}).get("fold", True) or server.rest_fold_reason() is not None:
        return False
    if server.folded_for != (m.get("graph"), sdf_nodes.fields.time_key(graph)):
        return False
    return r.slot_holds("rest", r.generate(graph, None, "constants")[2])


def view_job(server, m):
    """A progressive viewport frame."""
    channel, job = m["channel"], m["job"]
    t0 = time.perf_counter()
    graph = read_graph(m)
    r = server.renderer()
    r.on_compile = _compiling(server, channel, job)
    interpreted = _interpreted(r, graph)
    folded = not interpreted and _folded_held(server, r, graph, m)
    params = "interpreted" if interpreted else "constants" if folded else "block"
    try:
        pf = progressive.ProgressiveFrame(
            r, graph, int(m["width"]), int(m["height"]), camera=read_camera(m.get("camera")),
            settings=m.get("settings"), samples=int(m.get("samples", 1)),
            budget=float(m.get("budget", 0.1)), lowest=int(m.get("lowest", progressive.LOWEST)), cost=server.costs,
            show_every=float(m.get("show_every", SHOW_EVERY)), params=params)
    finally:
        r.on_compile = None
    prepare = time.perf_counter() - t0
    if LOG:
        print(f"SDF render process: view job {job} {pf.width}x{pf.height}: prepared in {prepare:.3f} s"
              f"{' (compiled)' if pf.warmed else ''}, first stride {pf.first_stride}, "
              f"{len(pf.passes)} passes", file=sys.stderr, flush=True)
    yield None
    rest = RestFold(server, m, pf)
    upgrade = Upgrade(server, m, pf, rest) if interpreted else None
    seq = 0
    for pic in pf.steps():
        if pic is None:
            yield None
            if upgrade is not None and not upgrade.done:
                yield from upgrade.between_draws()
            else:
                yield from rest.between_draws()
            continue
        t1 = time.perf_counter()
        # Coarse pictures go over enlarged to about half the view's resolution, so Blender's
        # linear filter blurs only the edges of their blocks (progressive.upscale).
        factor = pic.stride // 2 if pic.stride >= 4 else 1
        w, h, color, depth = progressive.upscale(pic.width, pic.height, pic.color, pic.depth, factor)
        color_bytes = 4 * len(color)
        depth_bytes = 4 * len(depth) if (pic.depth_changed or seq == 0) else 0
        seg = yield from server.wait_segment(color_bytes + depth_bytes)
        seg.write(0, color)
        if depth_bytes:
            seg.write(color_bytes, depth)
        copy = time.perf_counter() - t1
        seq += 1
        server.send({"type": "frame", "channel": channel, "job": job, "seq": seq, "seg": seg.id,
                     "color": [0, color_bytes], "depth": [color_bytes, depth_bytes] if depth_bytes else None,
                     "width": w, "height": h, "stride": pic.stride, "texel": pic.stride // factor,
                     "full": [pf.width, pf.height], "pass": pic.pass_index, "passes": pic.passes,
                     "sample": pic.sample, "samples": pf.samples, "final": pic.final,
                     "elapsed": pic.elapsed, "prepare": prepare, "compiled": pf.warmed, "copy": copy,
                     "queued": m.get("queued"), "accepted": m.get("accepted"),
                     "sent": time.time(), "stats": pic.stats,
                     "folded": pf.frame.compiled is not None and pf.frame.compiled.params == "constants",
                     "program": pf.frame.compiled.params if pf.frame.compiled is not None else "source",
                     "pass_stats": pf.pass_stats if pic.final else None})
        rest.shown = True
        yield None
        if upgrade is not None and not upgrade.done:
            yield from upgrade.between_draws()
        else:
            yield from rest.between_draws()
    if pf.warmed or interpreted:
        yield from RestInterpreter(server, m, graph).run()


def compiled_by_helper(server, key, message, stable=False, patient=False):
    """A generator step: has the helper compile program `key` and waits for Mesa's cache to
    hold it (ask_helper, then helper_answer). Returns None then, else why not."""
    why = ask_helper(server, key, message, stable)
    if why is None:
        why = yield from helper_answer(server, key, patient)
    return why


def ask_helper(server, key, message, stable=False):
    """Has the helper compile program `key` for a view message (warm.Warmer.request). Returns
    None, or why it could not start (folding stops for the process then)."""
    try:
        server.warmer.request(key, message, stable=stable)
    except OSError as e:
        server.stop_folding(f"the compiling helper could not start: {e}")
        return server.rest_off
    return None


TAKEN = "another program took the compiling helper"


def helper_answer(server, key, patient=False):
    """A generator step: waits, drawing nothing, until Mesa's cache holds program `key`, which
    the helper was asked for. Returns None then, else why not: the helper failed, another
    program took it (TAKEN), the cache gave no hit (folding stops for the process), or, unless
    `patient` (nothing on screen waits for it), it ran longer than the server's patience and
    was stopped."""
    while key not in server.warmer.results:
        if server.warmer.key != key:
            return TAKEN
        if not patient and server.warmer.ran() > server.patience():
            return server.gave_up_on_helper()
        yield WAIT
    answer = server.warmer.results[key]
    if answer.get("error"):
        return answer["error"]
    if not answer.get("cached"):
        server.stop_folding(no_hit(answer))
        return server.rest_off
    return None


def no_hit(answer):
    return f"Mesa's shader cache gave no hit (compile {answer['cold']:.2f} s, again {answer['check']:.2f} s)"


class Upgrade:
    """A view drawn with the interpreter (the tree's shape changed) switches to its own
    program: once its first picture went out, a helper compiles that program (warm.py) while
    nothing here draws, as RestFold's compile; the frame then draws on with it, the same samples
    (ProgressiveFrame.switch), and may fold at rest later. Where the helper cannot hand the
    program over (it failed, Mesa's cache missed, it was starved past the server's patience)
    the program is compiled here: the interpreter draws 13-27 times slower than the compiled
    program on llvmpipe (bench interpreter), so a frame left to it would take minutes, and a
    compile here holds only this process (seconds), never Blender. It says where it is in
    "upgrade" messages: "compiling" (where="helper", or "here" with the reason), "switched"
    (with the times and where)."""

    def __init__(self, server, m, pf, rest):
        self.server, self.m, self.pf, self.rest = server, m, pf, rest
        self.done = False

    def _say(self, state, **extra):
        self.server.send({"type": "upgrade", "channel": self.m["channel"], "job": self.m["job"],
                          "state": state, **extra})

    def between_draws(self):
        s, pf = self.server, self.pf
        if not self.rest.shown:
            return
        self.done = True
        key = pf.variant_key("block")
        t0 = s.clock()
        where = "held"
        if not s.renderer().has_program(pf._args[0]):
            where = "helper"
            why = s.rest_fold_reason() or s.late_reason()
            if why is None:
                self._say("compiling", key=key, where=where)
                why = yield from compiled_by_helper(s, key, dict(self.m, params="block"))
            if why:
                where = "here"
                self._say("compiling", key=key, where=where, reason=why)
                yield None  # a job that came meanwhile goes first
        t1 = time.perf_counter()
        frame = pf.variant("block")
        link = time.perf_counter() - t1
        yield None  # a job that came meanwhile goes first
        t2 = time.perf_counter()
        progressive.warm(frame)
        first_draw = time.perf_counter() - t2
        pf.switch(frame)
        self._say("switched", key=key, where=where, link=link, first_draw=first_draw, waited=s.clock() - t0,
                  compile=s.warmer.results.get(key, {}).get("cold"))


class RestInterpreter:
    """Once a view that had to compile its program has drawn its frame, the interpreter
    variant with that program's opcodes (and the common vocabulary's, and those of the
    variant held before: interpreter.vocabulary()) is compiled by the helper at rest and
    loaded here, so the next change of the tree's shape draws at once (view_job). Only where
    the helper's compile reaches this process (Mesa's cache, as RestFold). It says where it is
    in "interpreter" messages: "compiling", "ready" (with the times), "off"."""

    def __init__(self, server, m, graph):
        self.server, self.m, self.graph = server, m, graph

    def _say(self, state, **extra):
        self.server.send({"type": "interpreter", "channel": self.m["channel"], "job": self.m["job"],
                          "state": state, **extra})

    def run(self):
        s = self.server
        opts = self.m.get("rest") or {}
        if not opts.get("interpreter", INTERPRETER) or (s.rest_fold_reason() or s.late_reason()) is not None:
            return
        r = s.renderer()
        try:
            enc = interpreter.encode(self.graph.check(), None, bounds=r.bounds)
        except interpreter.Unsupported as e:
            self._say("off", reason=str(e))
            return
        held = r.interpreter_keys
        if held and enc.keys <= held:
            return
        want = held | enc.keys | interpreter.vocabulary()
        key = r.generate(self.graph, None, "interpreted", interpreter_keys=want)[2]
        after = float(opts.get("after", REST_AFTER))
        while s.clock() - self.m["accepted_at"] < after:
            yield WAIT
        self._say("compiling", key=key, opcodes=len(want))
        why = yield from compiled_by_helper(s, key, dict(self.m, params="interpreted", width=1, height=1,
                                                         interpreter_keys=warm.keys_text(want)),
                                       stable=True, patient=True)
        if why:
            self._say("off", reason=why)
            return
        answer = s.warmer.results[key]
        t0 = time.perf_counter()
        r.interpreter_keys = want   # the variant the "interpreter" slot holds from now on
        frame = progressive.prepare_frame(r, self.graph, 1, 1, params="interpreted", slot="interpreter")
        link = time.perf_counter() - t0
        yield None
        t1 = time.perf_counter()
        progressive.warm(frame)
        self._say("ready", key=key, link=link, first_draw=time.perf_counter() - t1, compile=answer.get("cold"))


class RestFold:
    """A viewport frame's switch to the program with the parameters folded, once its view
    rests (REST_AFTER seconds since its job came: every edit and every move of the view is a
    new job), never before the job's first picture went out. The edit path never compiles: a
    new job draws with the block program, compiled already, and the folded one is compiled by
    a helper process (warm.py), so an edit that comes meanwhile is drawn at once. between_draws() runs between two draws of the frame:

    - resting, with more drawing left than a compile costs (the helper's last cold compile),
      it asks the helper for the folded program and waits, drawing nothing: on a software
      rasteriser the frame's draws would take the cores the compile needs (llvmpipe draws on
      every core), and the folded program then draws the rest 3.4 times faster (the city);
    - the helper's program found in Mesa's cache, it loads it in two pieces (link, then the
      first draw's compile), each a draw's worth, and the frame draws on with it
      (ProgressiveFrame.switch): the same samples, so the picture refines on where it was.

    A view moved after the switch, its tree and numbers unchanged, starts with the folded
    program held in the "rest" slot (view_job, _folded_held): it has nothing to switch.

    It says where it is in "rest" messages: "compiling", "switched" (with the times: the
    link and first draw here, the helper's compile, rest_to_switch from the moment the frame
    was found resting), "off" (with why), "cancelled" (another viewport's program took the
    helper)."""

    def __init__(self, server, m, pf):
        self.server, self.m, self.pf = server, m, pf
        opts = m.get("rest") or {}
        self.after = float(opts.get("after", REST_AFTER))
        self.min_work = opts.get("min_work")  # seconds left that make folding worth it
        self.state = "block" if opts.get("fold", True) else "off"
        if pf.frame.compiled is not None and pf.frame.compiled.params == "constants":
            self.state = "folded"   # drawn folded from the start (view_job: only the view moved)
        self.shown = False  # the job's first picture went out

    def _say(self, state, **extra):
        self.state = state
        self.server.send({"type": "rest", "channel": self.m["channel"], "job": self.m["job"],
                          "state": state, **extra})

    def between_draws(self):
        s, pf = self.server, self.pf
        if self.state != "block" or not self.shown or s.clock() - self.m["accepted_at"] < self.after:
            return
        left = pf.remaining_seconds()
        need = s.compile_estimate if self.min_work is None else float(self.min_work)
        if left is None or left <= need:
            return
        reason = s.rest_fold_reason()
        if reason is not None:
            self._say("off", reason=reason)
            return
        key = pf.variant_key("constants")
        rested = s.clock()
        # Held in the slot: loaded and drawn by an earlier rest of this scene (a move of the
        # view since). Compiled here for something else (an F12 render draws it without the
        # running mean, another variant for llvmpipe): through the helper all the same, so
        # the first draw's variant comes from the cache.
        if not s.renderer().slot_holds("rest", key):
            why = s.late_reason() or ask_helper(s, key, self.m)
            if why is not None:
                self._say("off", reason=why)
                return
            self._say("compiling", key=key, remaining=left)
            why = yield from helper_answer(s, key)
            if why == TAKEN:  # another viewport's program took the helper
                self._say("cancelled", key=key)
                return
            if why is not None:  # failed, no cache hit, or starved: draws on unfolded
                self._say("off", reason=why)
                return
        t0 = time.perf_counter()
        frame = pf.variant("constants", slot="rest")
        link = time.perf_counter() - t0
        yield None  # a job that came meanwhile goes first
        t1 = time.perf_counter()
        progressive.warm(frame)
        first_draw = time.perf_counter() - t1
        if link + first_draw > SLOW_LOAD:
            s.stop_folding(f"the folded program took {link + first_draw:.2f} s to load from Mesa's cache")
        pf.switch(frame)
        s.folded_for = (self.m.get("graph"), sdf_nodes.fields.time_key(pf._args[0]))
        self._say("switched", key=key, link=link, first_draw=first_draw,
                  rest_to_switch=s.clock() - rested,
                  compile=s.warmer.results.get(key, {}).get("cold"), passes_before=pf.switched[0])


def prepare_job(server, m):
    """Compile a scene's viewport program ahead of its first view (no picture): the shader
    compile and llvmpipe's compile at the first draw happen now, not after the user switched
    to Rendered."""
    channel, job = m["channel"], m["job"]
    graph = read_graph(m)
    yield None
    r = server.renderer()
    t0 = time.perf_counter()
    pf = progressive.ProgressiveFrame(r, graph, 1, 1, settings=m.get("settings"), samples=2)
    pf.release()
    if LOG:
        print(f"SDF render process: prepared job {job} in {time.perf_counter() - t0:.3f} s"
              f"{' (compiled)' if pf.warmed else ''}", file=sys.stderr, flush=True)
    server.send({"type": "prepared", "channel": channel, "job": job, "compiled": pf.warmed})


def render_job(server, m):
    """A final image in tiles (F12, `blender -b`): progress after each, then the image."""
    channel, job = m["channel"], m["job"]
    graph = read_graph(m)
    r = server.renderer()
    width, height = int(m["width"]), int(m["height"])
    r.on_compile = _compiling(server, channel, job)
    try:
        frame = r.prepare(graph, width, height, camera=read_camera(m.get("camera")),
                          settings=m.get("settings"), interactive=bool(m.get("interactive", False)))
    finally:
        r.on_compile = None
    yield None
    t0 = time.perf_counter()
    for image, done, total in renderer_mod.draw_tiles(frame, int(m.get("tile", renderer_mod.DEFAULT_TILE))):
        if done:
            server.send({"type": "progress", "channel": channel, "job": job, "done": done, "total": total})
            yield None
    n = 4 * width * height
    seg = yield from server.wait_segment(12 * n)
    for k, plane in enumerate((image.color, image.normal_depth, image.stats)):
        seg.write(4 * n * k, plane)
    server.send({"type": "image", "channel": channel, "job": job, "seg": seg.id,
                 "width": width, "height": height, "planes": [[4 * n * k, 4 * n] for k in range(3)],
                 "colorspace": image.colorspace, "warnings": frame.warnings,
                 "timings": dict(image.timings, total=time.perf_counter() - t0)})


def bake_job(server, m):
    """The mesh bake: its own loop runs to the end, asking between slabs whether a newer
    message cancels it."""
    from ..mesh import bake as mesh_mod
    channel, job = m["channel"], m["job"]
    graph = read_graph(m)
    bounds = m.get("bounds")
    yield None

    def progress(done, total):
        server.send({"type": "progress", "channel": channel, "job": job, "done": done, "total": total})

    mesh = mesh_mod.bake(graph, int(m["resolution"]), tuple(map(tuple, bounds)) if bounds else None,
                         normals=m.get("normals", "smooth"), renderer=server.renderer(),
                         progress=progress, cancel=lambda: server.pending_for(channel),
                         method=m.get("method", "marching_cubes"), colors=bool(m.get("colors")),
                         tolerance=m.get("tolerance"), target_triangles=m.get("target_triangles"))
    arrays = {name: a for name, a in (("vertices", mesh.vertices), ("triangles", mesh.triangles),
                                      ("normals", mesh.normals), ("face_colors", mesh.face_colors))
              if a is not None}
    total = sum(4 * len(a) for a in arrays.values())
    seg = yield from server.wait_segment(max(total, 4))
    offsets, off = {}, 0
    for name, a in arrays.items():
        n = seg.write(off, a)
        offsets[name] = [off, n]
        off += n
    g = mesh.grid
    server.send({"type": "mesh", "channel": channel, "job": job, "seg": seg.id, "arrays": offsets,
                 "cancelled": mesh.cancelled, "warnings": mesh.warnings, "timings": mesh.timings,
                 "grid": {"origin": list(g.origin), "step": list(g.step), "cells": list(g.cells)}})


def export_job(server, m):
    from ..export import exporters as export_mod
    channel, job = m["channel"], m["job"]
    graph = read_graph(m)
    yield None
    try:
        result = export_mod.export_files(graph, m["format"], name=m.get("name", "scene"), **(m.get("options") or {}))
    except export_mod.ExportError as e:
        server.send({"type": "error", "channel": channel, "job": job, "message": str(e),
                     "kind": "ExportError"})
        return
    server.send({"type": "export", "channel": channel, "job": job, "text": result.text,
                 "files": {k: base64.b64encode(v).decode("ascii") for k, v in result.files.items()}})


def mesh_grid_job(server, m):
    """A mesh sampled into a distance grid (glsl/meshfield/sampler.py) for a Mesh Object node:
    the triangles come in a file Blender's side wrote (m["mesh"], sampler.write_mesh),
    the grid goes to m["out"] (.sdfgrid, written to a temporary name and renamed)."""
    from ..meshfield import sampler as sampler_mod
    channel, job = m["channel"], m["job"]
    yield None
    vertices, triangles = sampler_mod.read_mesh(m["mesh"])
    renderer = server.renderer()
    sampler = getattr(server, "_mesh_sampler", None)
    if sampler is None or sampler.ctx is not renderer.ctx:
        sampler = server._mesh_sampler = sampler_mod.MeshSampler(renderer.current())
    steps = sampler.steps(vertices, triangles, resolution=int(m["resolution"]), padding=int(m["padding"]),
                          interior=m.get("interior", "winding"))
    shown = 0.0
    while True:  # a tile at a time, the other channels' work (the viewport) between
        renderer.current()
        try:
            part = next(steps)
        except StopIteration as done:
            grid = done.value
            break
        now = time.monotonic()
        if part is not None and now - shown >= 0.25:  # what an export waiting for the grid shows
            shown = now
            server.send({"type": "progress", "channel": channel, "job": job, "done": part, "total": 1.0})
        yield None
    grid.save(m["out"])
    server.send({"type": "mesh_grid", "channel": channel, "job": job, "path": m["out"],
                 "size": list(grid.size), "timing": sampler.last_timing})


TASKS = {"view": view_job, "prepare": prepare_job, "render": render_job, "bake": bake_job,
         "export": export_job, "mesh_grid": mesh_grid_job}


def main(inp=None, out=None):
    """The process's entry point. Messages go to the original stdout; fd 1 is pointed at
    stderr first, so a stray print (ours, Mesa's) can never corrupt them."""
    if out is None:
        out = os.fdopen(os.dup(1), "wb")
        os.dup2(2, 1)
        sys.stdout = sys.stderr
    if inp is None:
        inp = sys.stdin.buffer
    if hasattr(os, "nice"):
        try:
            # Below Blender: on a machine whose GPU is the CPU (llvmpipe) the render process
            # and Blender's own drawing share the cores, and the interface must win. Measured
            # in the real window (city, camera view, 2 cores; two runs each): the longest gap
            # of Blender's main thread after the first picture 0.27-0.35 s at nice 0 against
            # 0.16-0.18 s at nice 10 (Blender's own redraw 0.15-0.33 s), converged in 8.6-12.1 s
            # against 6.8-7.0 s. Only contention is affected: alone, the process runs at full
            # speed (SDF_RAYMARCH_SERVICE_NICE overrides it).
            os.nice(int(os.environ.get("SDF_RAYMARCH_SERVICE_NICE", "10")))
        except OSError:
            pass
    Server(inp, out).run()
    # Straight out: the reader thread may sit in a read of stdin, and finalising the
    # interpreter under it aborts ("could not acquire lock for stdin at interpreter
    # shutdown"). Everything that needed closing was closed by Server.shutdown().
    try:
        out.flush()
    except OSError:
        pass
    sys.stderr.flush()
    os._exit(0)
