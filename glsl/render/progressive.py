"""Progressive frames: a picture at once, then refinement in bounded pieces to the final image.

A frame of W x H pixels is drawn as a sequence of passes:

- the first pass draws the lattice of every S-th pixel (S = 1, 2, 4, 8, 16 or 32: the largest
  resolution whose cost fits the time budget, CostModel.first_stride);
- then levels of finer lattices, each a quarter of the stride before (32, 8, 2, 1; 16, 4, 1;
  8, 2, 1), down to every pixel. A level one octave below the last (2 to 1) draws only the
  pixels that are new: the rows between the coarse rows, then the columns between the coarse
  columns. A level
  two octaves below draws its whole lattice again, the sixteenth it shares with the level
  before included: rays s pixels apart share little work in a GPU's pixel block, so a coarse
  lattice costs more per pixel than a fine one (the city on llvmpipe: stride 4 about 35 %
  more than whole rows, stride 2 about 5 %), and redrawing a sixteenth costs less than
  cutting the level into many sparse lattices. The last level draws every pixel's
  pixel-centre sample as an F12 render does, so the colours agree exactly;
- then anti-aliasing samples 1 .. N-1, one whole-image pass each, blended into the running
  mean on the GPU (main_renderer.glsl's uAccumWeight), so the converged colour is the mean of
  the same N samples, at the same offsets, as a render with `samples = N`.

A lattice is drawn packed (its pixel (i, j) is the image's (ox + s i, oy + s j)), so every
pass keeps the GPU's pixel blocks full; each pass is cut into regions whose estimated cost is
a fraction of the budget, and each region is one draw finished before the next
(Frame.draw), so a newer job waits at most about one budget. The passes' pixels land in a
Canvas (the full-resolution colour and depth, CPU side); what is shown after level s is the
Canvas's lattice of stride s (a picture W/s x H/s, drawn upscaled in blocks, see upscale()),
and while a level is under way the pixels it has not reached yet show their coarser
neighbour's value, so the picture sharpens strip by strip.

Pure standard library apart from the Renderer it drives; no numpy: the scatter and gather
are strided slice copies of array('f'), one per row and channel.
"""
import time
from array import array
from dataclasses import dataclass, field

STRIDES = (1, 2, 4, 8, 16, 32)
# The coarsest first picture unless the viewport asks otherwise (its Lowest Resolution): a
# scene whose cost is not known yet starts there, and a slow one goes there to keep its first
# picture within the budget. On llvmpipe the city's lattice of every 16th pixel at 1057 x 692
# takes 0.14 s compiled and 0.66 s drawn by the interpreter after a shape edit (a real window);
# a 32nd has a quarter of the pixels.
LOWEST = 32
TILE_FRACTION = 0.7      # one draw is estimated at this fraction of the budget
DRAW_OVERHEAD = 0.002    # seconds a draw costs beyond its pixels (llvmpipe: about 1.8 ms)
MAX_TILE = 1024          # the tallest region
BLOCK = 4                # region heights (and widths of part-strips) are multiples of this
BIN = 64                 # llvmpipe's bin width: parts of a strip are whole bins where possible


def pair(stride):
    return (stride, stride) if isinstance(stride, int) else tuple(stride)


def lattice_size(width, height, stride, offset=(0, 0)):
    """Pixels of the lattice of every stride-th pixel from offset, in x and in y; stride is
    one number or (x, y)."""
    sx, sy = pair(stride)
    ox, oy = offset
    return max(0, -(-(width - ox) // sx)), max(0, -(-(height - oy) // sy))


@dataclass
class Pass:
    """One pass: lattices to draw (stride, offset) and, for sample passes, which sample."""
    kind: str                 # "lattice" (the pixel-centre sample) or "sample"
    stride: int               # the resolution shown once this pass is done
    lattices: list            # [((sx, sy), (ox, oy))]
    sample: int = 0           # the anti-aliasing sample this pass draws
    pixels: int = 0
    fill_from: int = 0        # a level: the stride of the level before, whose values it starts from


def levels(first_stride):
    """The strides of the lattice passes: from the first, a quarter at a time, to 1."""
    out = [first_stride]
    while out[-1] > 1:
        out.append(max(1, out[-1] // 4))
    return out


def schedule(width, height, first_stride, samples):
    """The passes of a frame, in order (see the module docstring)."""
    strides = levels(first_stride)
    passes = [Pass("lattice", first_stride, [((first_stride, first_stride), (0, 0))])]
    for before, s in zip(strides, strides[1:]):
        if before == 2 * s:  # only the new pixels: rows between, then columns between
            lattices = [((s, 2 * s), (0, s)), ((2 * s, 2 * s), (s, 0))]
        else:
            lattices = [((s, s), (0, 0))]
        passes.append(Pass("lattice", s, lattices, fill_from=before))
    for k in range(1, max(1, int(samples))):
        passes.append(Pass("sample", 1, [((1, 1), (0, 0))], sample=k))
    for p in passes:
        p.pixels = sum(a * b for a, b in (lattice_size(width, height, st, off) for st, off in p.lattices))
    return passes


class CostModel:
    """Seconds per pixel of a scene, per lattice stride, from the draws it has seen: rays s
    pixels apart share less of a pixel block's work, so a coarse lattice's pixel costs more
    (the city's stride-16 pixels about twice its stride-1 ones). Each estimate rises quickly
    when a draw was dearer than expected (so the next region is smaller) and falls gradually,
    so a shared machine's noise (a draw twice as long now and then) moves it part of the way.
    A stride not seen yet is given the dearest estimate there is."""

    def __init__(self, per_pixel=None):
        self.costs = {} if per_pixel is None else {1: per_pixel}

    @property
    def per_pixel(self):
        return self.cost(1)

    def cost(self, stride=1):
        key = max(pair(stride))
        if key in self.costs:
            return self.costs[key]
        return max(self.costs.values()) if self.costs else None

    def observe(self, seconds, pixels, stride=1):
        if pixels <= 0:
            return
        # A draw of a few pixels is mostly overhead: never believe a scene is free.
        c = max(seconds - DRAW_OVERHEAD, 0.5 * seconds) / pixels
        key = max(pair(stride))
        old = self.costs.get(key)
        if old is None:
            self.costs[key] = c
        elif c > old:  # up faster than down: a region too dear is fixed soon
            self.costs[key] = 0.5 * old + 0.5 * c
        else:
            self.costs[key] = 0.8 * old + 0.2 * c

    def first_stride(self, width, height, budget, lowest=LOWEST):
        """The smallest stride (highest resolution) whose first pass fits the budget; the
        lowest resolution when the scene's cost is not known yet."""
        lowest = max(s for s in STRIDES if s <= max(1, lowest))
        if not self.costs:
            return lowest
        for s in STRIDES:
            if s > lowest:
                break
            c = self.cost(s)
            w, h = lattice_size(width, height, s)
            draws = 1 + int(w * h * c / max(budget * TILE_FRACTION, 1e-6))
            # Room for the hand-over and Blender's upload: the picture must be on screen
            # within the budget, not just drawn.
            if w * h * c + draws * DRAW_OVERHEAD <= 0.8 * budget:
                return s
        return lowest

    def tile(self, width, height, budget, stride=1):
        """(w, h) of a region of a width x height lattice estimated to take TILE_FRACTION of
        the budget: strips of the whole width drawn bottom to top, as tall as the budget
        allows, or, when one strip is too dear, the strip cut into equal parts.

        Why wide strips: llvmpipe shades a draw in 64 x 64 bins, one thread per bin, and a
        draw ends when its last bin does, so every draw leaves a thread idle for part of a bin;
        a strip of many bins a few rows tall keeps that tail short. Heights are multiples of
        BLOCK: pixels are shaded in 4 x 4 blocks, and a strip one pixel tall leaves three
        quarters of every block idle. (The city at 1057 x 692 on llvmpipe: 600 x 4 regions
        cost 1.7 times a single draw, whole-width ones about 1.1.)"""
        target = max(budget * TILE_FRACTION - DRAW_OVERHEAD, 1e-4)
        c = self.cost(stride)
        if c is None:
            px = 1024  # the first draw of an unknown scene: small, so it teaches the cost
        else:
            px = MAX_TILE * MAX_TILE if c <= 0 else target / c
        px = max(BLOCK * BLOCK, int(px))
        strip = BLOCK * width
        if px < strip:  # one strip is too dear: equal parts of it, whole bins where possible
            parts = -(-strip // px)
            tw = -(-width // parts)
            tw = min(width, -(-tw // BIN) * BIN) if tw > BIN else max(BLOCK, -(-tw // BLOCK) * BLOCK)
            return min(tw, width), min(BLOCK, height)
        th = max(BLOCK, px // width // BLOCK * BLOCK)
        return width, min(th, height, MAX_TILE)


class Canvas:
    """The frame's full-resolution colour (RGBA) and depth, filled lattice by lattice."""

    def __init__(self, width, height):
        self.width, self.height = width, height
        self.color = array("f", bytes(16 * width * height))
        self.depth = array("f", [1e10]) * (width * height)

    def scatter(self, stride, offset, x, y, w, h, color, normal_depth=None):
        """Put a drawn region of a lattice (packed RGBA rows, bottom first) in its pixels."""
        W = self.width
        sx, sy = pair(stride)
        ox, oy = offset
        X0 = ox + sx * x
        n = 4 * w
        for row in range(h):
            Y = oy + sy * (y + row)
            base = Y * W + X0
            src = 4 * row * w
            if sx == 1:
                self.color[4 * base:4 * base + n] = color[src:src + n]
            else:
                stop = 4 * (base + sx * (w - 1)) + 4
                for c in range(4):
                    self.color[4 * base + c:stop:4 * sx] = color[src + c:src + n:4]
            if normal_depth is not None:
                self.depth[base:base + sx * (w - 1) + 1:sx] = normal_depth[src + 3:src + n:4]

    def fill_level(self, stride, before):
        """Before the level of `stride` is drawn, give its pixels the value of the lattice of
        `before` they refine (the nearest one below-left), so a picture taken mid-level shows
        coarse blocks where the level has not been yet."""
        H, s, p = self.height, stride, before
        for Y in range(0, H, s):
            src = Y // p * p
            for k in range(p // s):
                if Y != src or k:
                    self._copy_row(Y, k * s, src, 0, p)

    def _copy_row(self, dst_y, dst_x0, src_y, src_x0, step):
        W = self.width
        count = len(range(dst_x0, W, step))
        if count == 0:
            return
        d = dst_y * W + dst_x0
        s = src_y * W + src_x0
        self.depth[d:d + step * (count - 1) + 1:step] = self.depth[s:s + step * (count - 1) + 1:step]
        for c in range(4):
            self.color[4 * d + c:4 * (d + step * (count - 1)) + c + 1:4 * step] = \
                self.color[4 * s + c:4 * (s + step * (count - 1)) + c + 1:4 * step]

    def gather(self, stride):
        """The lattice of `stride` as a packed picture: (w, h, colour RGBA, depth)."""
        if stride == 1:
            return self.width, self.height, self.color, self.depth
        W = self.width
        w, h = lattice_size(self.width, self.height, stride)
        color = array("f", bytes(16 * w * h))
        depth = array("f", bytes(4 * w * h))
        for j in range(h):
            base = stride * j * W
            stop = base + stride * (w - 1) + 1
            depth[j * w:(j + 1) * w] = self.depth[base:stop:stride]
            for c in range(4):
                color[4 * j * w + c:4 * (j + 1) * w:4] = self.color[4 * base + c:4 * (stop - 1) + c + 1:4 * stride]
        return w, h, color, depth


@dataclass
class Picture:
    """What a progressive frame shows now: the lattice of `stride`, packed (w x h)."""
    stride: int
    width: int
    height: int
    color: array
    depth: array
    depth_changed: bool
    pass_index: int           # the pass under way (or done, when final), from 0
    passes: int
    sample: int               # samples every pixel has (1 during the lattice passes)
    final: bool               # converged: nothing more will be drawn
    elapsed: float            # seconds since the frame started
    stats: dict = field(default_factory=dict)


class ProgressiveFrame:
    """Drives a renderer through a frame's passes. steps() is a generator: it yields after
    every draw (None) or with a Picture when there is something new to show; a caller that
    stops iterating has stopped the frame, at a draw boundary. cost: a CostModel, or a dict
    of them by program (Frame.program_key), so another scene never inherits this one's."""

    def __init__(self, renderer, graph, width, height, camera=None, settings=None, root=None,
                 samples=1, budget=0.1, lowest=LOWEST, cost=None, show_every=1.0, params="block"):
        self.renderer = renderer
        self.width, self.height = width, height
        self.samples = max(1, int(samples))
        self.budget = budget
        self.show_every = show_every
        compiles = renderer.compiles
        self._args = (graph, width, height, camera, settings, root)
        self.frame = prepare_frame(renderer, *self._args, params=params)
        self._costs = cost if isinstance(cost, dict) else None
        if self._costs is not None:  # cost models by program: the scene's, found or begun
            cost = self._costs.setdefault(self.frame.program_key, CostModel())
        self.cost = cost if cost is not None else CostModel()
        self._accum = None
        self.canvas = Canvas(width, height)
        self.warmed = renderer.compiles != compiles
        if self.warmed:
            warm(self.frame)
        self.first_stride = self.cost.first_stride(width, height, budget, lowest)
        self.passes = schedule(width, height, self.first_stride, self.samples)
        self.draws = 0
        self.draw_seconds = 0.0
        self.pass_stats = []      # per pass: pixels, draws, seconds (GPU), readback seconds
        self.pixels_left = sum(p.pixels for p in self.passes)
        self.switched = None      # (pass index, seconds since the frame began) of switch()
        self._t_start = None

    def switch(self, frame):
        """Draw the rest of the frame with another Frame of the same image (the variant with
        the parameters folded, once the view rests: glsl/service/server.py). The pixels drawn
        so far stay: every pass draws the same samples at the same offsets whichever program
        draws them, so the picture goes on refining where it was, with no jump. The frame must
        be warm (warm()): the next draw is counted as the scene's cost."""
        self.frame = frame
        if self._costs is not None:
            self.cost = self._costs.setdefault(frame.program_key, CostModel())
        began = self._t_start if self._t_start is not None else time.perf_counter()
        self.switched = (len(self.pass_stats), time.perf_counter() - began)

    def variant(self, params, slot=None):
        """A Frame of this image with another program: params "constants" (the parameters
        folded) or "block"; slot as Renderer.prepare's. Compiles unless the program is found."""
        return prepare_frame(self.renderer, *self._args, params=params, slot=slot)

    def variant_key(self, params):
        """The key of the program variant() would use (Renderer.generate: code generation
        only, no compile)."""
        graph, _, _, _, _, root = self._args
        return self.renderer.generate(graph, root, params)[2]

    def remaining_seconds(self):
        """The draws still to come at the current program's cost, in seconds (None while the
        cost is not known)."""
        c = self.cost.per_pixel
        return None if c is None else c * self.pixels_left

    def release(self):
        if self._accum is not None:
            self._accum.release()
            self._accum = None

    def steps(self):
        t_start = self._t_start = time.perf_counter()
        canvas = self.canvas
        last_shown = t_start
        try:
            for index, p in enumerate(self.passes):
                t_pass = time.perf_counter()
                stats = {"pass": index, "kind": p.kind, "stride": p.stride, "pixels": p.pixels,
                         "draws": 0, "render": 0.0, "readback": 0.0, "scatter": 0.0}
                if p.kind == "lattice" and index > 0:
                    canvas.fill_level(p.stride, p.fill_from)
                # Every draw binds a texture where the sample passes bind the running mean: the
                # lattice passes a placeholder, with weight 1 (not read). One state, so llvmpipe
                # compiles one fragment variant per program, not two, and a variant compiled
                # in another process is found whole in Mesa's cache; and a frame replaced
                # before its samples (most, while the view moves) allocates no running mean.
                if p.kind == "sample":
                    accumulate = (self._accum_texture(), 1.0 / (p.sample + 1))
                else:
                    accumulate = (self.renderer.placeholder_texture(), 1.0)
                for stride, offset in p.lattices:
                    lw, lh = lattice_size(self.width, self.height, stride, offset)
                    y = 0
                    while y < lh:
                        tw, th = self.cost.tile(lw, lh - y, self.budget, stride)
                        x = 0
                        while x < lw:
                            w = min(tw, lw - x)
                            h = min(th, lh - y)
                            planes = self.frame.draw(x, y, w, h, stride=stride, offset=offset,
                                                     first_sample=p.sample, samples=1,
                                                     accumulate=accumulate,
                                                     planes=2 if p.kind == "lattice" else 1,
                                                     fbo_size=(_round_up(tw, 64), _pow2(th)))
                            t = self.frame.last_timings
                            self.cost.observe(t["render"], w * h, stride)
                            self.pixels_left -= w * h
                            t0 = time.perf_counter()
                            canvas.scatter(stride, offset, x, y, w, h, planes[0],
                                           planes[1] if p.kind == "lattice" else None)
                            stats["scatter"] += time.perf_counter() - t0
                            stats["draws"] += 1
                            stats["render"] += t["render"]
                            stats["readback"] += t["readback"]
                            self.draws += 1
                            self.draw_seconds += t["render"]
                            x += w
                            now = time.perf_counter()
                            if index > 0 and now - last_shown >= self.show_every and \
                                    (x < lw or y + h < lh or (stride, offset) != p.lattices[-1]):
                                last_shown = now
                                yield self._picture(index, p, False, now - t_start, partial=True)
                            else:
                                yield None
                        y += th
                stats["seconds"] = time.perf_counter() - t_pass
                self.pass_stats.append(stats)
                last_shown = time.perf_counter()
                final = index == len(self.passes) - 1
                yield self._picture(index, p, final, last_shown - t_start)
        finally:
            self.release()

    def _picture(self, index, p, final, elapsed, partial=False):
        w, h, color, depth = self.canvas.gather(p.stride)
        # Depth is the pixel centre's: it changes with the lattice passes, never with samples.
        depth_changed = p.kind == "lattice"
        sample = p.sample + (0 if partial else 1) if p.kind == "sample" else 1
        return Picture(p.stride, w, h, color, depth, depth_changed, index, len(self.passes),
                       sample, final, elapsed,
                       {"draws": self.draws, "draw_seconds": self.draw_seconds,
                        "per_pixel": self.cost.per_pixel, "first_stride": self.first_stride})

    def _accum_texture(self):
        """The running mean so far, as the texture a sample pass reads (the whole canvas)."""
        self.renderer.current()
        if self._accum is None:
            self._accum = accumulate_texture(self.renderer, self.width, self.height)
        self._accum.write(self.canvas.color, viewport=(0, 0, self.width, self.height))
        return self._accum


def prepare_frame(renderer, graph, width, height, camera=None, settings=None, root=None,
                  params="block", slot=None):
    """The renderer's Frame a progressive frame draws: one sample per draw (the passes
    choose the sample), the parameters in the uniform block unless params says "constants".
    The process that compiles a folded variant ahead (glsl/service/warm.py) prepares it here
    too, so its program is the same text."""
    return renderer.prepare(graph, width, height, camera=camera,
                            settings=dict(settings or graph.sections.get("render") or {}, samples=1),
                            root=root, interactive=True, params=params, slot=slot)


def accumulate_texture(renderer, width, height):
    """The running-mean texture of a width x height progressive frame. Its format, and
    whether each side is a power of two, are part of the state llvmpipe compiles a fragment
    variant for: a side that is one is made a texel longer (the shader reads texels by their
    position, so a longer texture changes nothing), so every frame's sample passes, whatever
    its size, draw with the variant of the lattice passes' placeholder
    (Renderer.placeholder_texture). Without that, a frame of another size would compile its
    program again at its first sample pass (the city: 1-2 s)."""
    def not_pow2(n):
        n = max(n, 3)
        return n + 1 if n & (n - 1) == 0 else n
    tex = renderer.current().texture((not_pow2(width), not_pow2(height)), 4, dtype="f4")
    tex.filter = (renderer._moderngl.NEAREST, renderer._moderngl.NEAREST)
    return tex


def warm(frame):
    """Pay for llvmpipe's compile of a program's fragment shader, which happens at its first
    draw (seconds for the city): one pixel, with the state every draw of a progressive frame
    has (a texture where the running mean goes, weight 1), so the cost counts neither as the
    scene's nor against the first picture's budget. The helper that compiles a program for the
    render process (glsl/service/warm.py) draws this too."""
    frame.draw(0, 0, 1, 1, samples=1, planes=1, accumulate=(frame.renderer.placeholder_texture(), 1.0))


def upscale(width, height, color, depth, factor):
    """A packed picture with every pixel repeated factor x factor times: (w, h, colour,
    depth). Blender's side draws pictures with a linear filter (the Python API of 4.x cannot
    choose nearest), so a coarse picture goes over enlarged: the blend between two of its
    pixels is then one texel of the enlarged picture wide, a pixel or two on screen, and the
    blocks stay sharp. Strided slice copies, no per-pixel Python."""
    if factor <= 1:
        return width, height, color, depth
    f = factor
    w2, h2 = width * f, height * f
    out_c = array("f", bytes(16 * w2 * h2))
    out_d = array("f", bytes(4 * w2 * h2))
    row_c = array("f", bytes(16 * w2))
    row_d = array("f", bytes(4 * w2))
    for j in range(height):
        src_c = color[4 * j * width:4 * (j + 1) * width]
        src_d = depth[j * width:(j + 1) * width]
        for k in range(f):
            row_d[k::f] = src_d
            for c in range(4):
                row_c[4 * k + c::4 * f] = src_c[c::4]
        for k in range(f):
            y = j * f + k
            out_c[4 * y * w2:4 * (y + 1) * w2] = row_c
            out_d[y * w2:(y + 1) * w2] = row_d
    return w2, h2, out_c, out_d


def _round_up(n, m):
    return -(-n // m) * m


def _pow2(n):
    p = 1
    while p < n:
        p *= 2
    return p
