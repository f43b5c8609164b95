"""Progressive frames (glsl/render/progressive.py): the pass schedule draws every pixel once,
the canvas puts lattice pixels where they belong, the cost model picks the first resolution
and the region sizes from the budget, and on the GPU the converged picture is the renderer's
image with the same samples."""
import random
from array import array

import pytest

from glsl.render import progressive as pg
from sdf_nodes import demos


@pytest.mark.parametrize("size", [(1, 1), (7, 5), (64, 36), (97, 61), (130, 17)])
@pytest.mark.parametrize("first", pg.STRIDES)
def test_the_lattice_passes_draw_every_pixel_and_redraw_little(size, first):
    w, h = size
    seen = {}
    passes = pg.schedule(w, h, first, samples=3)
    for p in passes:
        if p.kind != "lattice":
            continue
        n = 0
        for stride, (ox, oy) in p.lattices:
            sx, sy = pg.pair(stride)
            lw, lh = pg.lattice_size(w, h, stride, (ox, oy))
            for j in range(lh):
                for i in range(lw):
                    xy = (ox + sx * i, oy + sy * j)
                    assert xy[0] < w and xy[1] < h
                    seen[xy] = seen.get(xy, 0) + 1
                    n += 1
        assert n == p.pixels
        # After each level, every pixel of that level's lattice has been drawn.
        s = p.stride
        assert all((x, y) in seen for y in range(0, h, s) for x in range(0, w, s))
    assert len(seen) == w * h
    # Pixels drawn twice: only a sixteenth of a level redrawn whole, the rest exactly once.
    assert sum(seen.values()) - w * h <= sum(pg.lattice_size(w, h, p.stride)[0] * pg.lattice_size(w, h, p.stride)[1]
                                             for p in passes if p.kind == "lattice") / 16 + w + h
    kinds = [p.kind for p in passes]
    assert kinds.count("sample") == 2 and kinds[-1] == "sample"
    assert [p.stride for p in passes if p.kind == "lattice"] == pg.levels(first)
    assert pg.levels(32) == [32, 8, 2, 1] and pg.levels(16) == [16, 4, 1] and pg.levels(8) == [8, 2, 1] and pg.levels(1) == [1]


def test_the_canvas_scatters_and_gathers_lattices():
    rng = random.Random(3)
    w, h = 23, 14
    truth = [[(rng.random(), rng.random(), rng.random(), 1.0, rng.random() * 9) for _ in range(w)] for _ in range(h)]
    canvas = pg.Canvas(w, h)
    for p in pg.schedule(w, h, 8, 1):
        if p.stride < 8:
            canvas.fill_level(p.stride, p.fill_from)
        for stride, off in p.lattices:
            sx, sy = pg.pair(stride)
            lw, lh = pg.lattice_size(w, h, stride, off)
            # Drawn in two regions, as the frame cuts passes into strips.
            for y0, y1 in ((0, lh // 2), (lh // 2, lh)):
                color, nd = array("f"), array("f")
                for j in range(y0, y1):
                    for i in range(lw):
                        px = truth[off[1] + sy * j][off[0] + sx * i]
                        color.extend(px[:4])
                        nd.extend((0.0, 0.0, 1.0, px[4]))
                canvas.scatter(stride, off, 0, y0, lw, y1 - y0, color, nd)
        gw, gh, gc, gd = canvas.gather(p.stride)
        assert (gw, gh) == pg.lattice_size(w, h, p.stride)
        for j in range(gh):
            for i in range(gw):
                want = truth[p.stride * j][p.stride * i]
                got = tuple(gc[4 * (j * gw + i):4 * (j * gw + i) + 4])
                assert got == pytest.approx(want[:4], abs=1e-6)
                assert gd[j * gw + i] == pytest.approx(want[4], abs=1e-5)


def test_a_level_under_way_shows_its_coarser_neighbours():
    w, h = 8, 8
    canvas = pg.Canvas(w, h)
    color = array("f", [float(k) for k in range(4 * 4 * 4)])  # the 4x4 lattice of stride 2
    canvas.scatter(2, (0, 0), 0, 0, 4, 4, color, array("f", [5.0] * 64))
    canvas.fill_level(1, 2)
    _, _, c, d = canvas.gather(1)
    for y in range(h):
        for x in range(w):
            src = 4 * ((y // 2) * 4 + x // 2)
            assert c[4 * (y * w + x)] == color[src]
            assert d[y * w + x] == 5.0
    canvas = pg.Canvas(9, 9)                     # two octaves: blocks of four
    color = array("f", [float(k) for k in range(4 * 9)])  # the 3x3 lattice of stride 4
    canvas.scatter(4, (0, 0), 0, 0, 3, 3, color, array("f", [5.0] * 36))
    canvas.fill_level(1, 4)
    _, _, c, _ = canvas.gather(1)
    assert [c[4 * (y * 9 + x)] for y in range(9) for x in range(9)] == \
        [color[4 * ((y // 4) * 3 + x // 4)] for y in range(9) for x in range(9)]


def test_upscale_repeats_every_pixel_in_a_block():
    w, h = 3, 2
    color = array("f", [float(k) for k in range(4 * w * h)])
    depth = array("f", [10.0 + k for k in range(w * h)])
    w2, h2, c2, d2 = pg.upscale(w, h, color, depth, 4)
    assert (w2, h2) == (12, 8)
    for y in range(h2):
        for x in range(w2):
            src = (y // 4) * w + x // 4
            assert tuple(c2[4 * (y * w2 + x):4 * (y * w2 + x) + 4]) == tuple(color[4 * src:4 * src + 4])
            assert d2[y * w2 + x] == depth[src]
    assert pg.upscale(w, h, color, depth, 1) == (w, h, color, depth)


def test_the_cost_model_fits_the_first_pass_and_the_regions_to_the_budget():
    m = pg.CostModel()
    assert m.first_stride(1000, 700, 0.1) == pg.LOWEST == 32  # nothing measured yet
    assert m.first_stride(1000, 700, 0.1, lowest=16) == 16
    assert m.first_stride(1000, 700, 0.1, lowest=4) == 4
    assert m.tile(1000, 700, 0.1)[0] * m.tile(1000, 700, 0.1)[1] <= 1024  # a small first draw
    m.observe(0.002 + 1e-6 * 10000, 10000)                   # 1 us per pixel
    assert m.per_pixel == pytest.approx(1e-6)
    s = m.first_stride(1000, 700, 0.1)
    lw, lh = pg.lattice_size(1000, 700, s)
    assert lw * lh * 1e-6 <= 0.08
    fw, fh = pg.lattice_size(1000, 700, s // 2)
    assert fw * fh * 1e-6 > 0.08 and s == 4  # and no finer one fits
    tw, th = m.tile(1000, 700, 0.1)
    assert tw * th * 1e-6 <= pg.TILE_FRACTION * 0.1 and th % pg.BLOCK == 0
    assert tw == 1000  # whole-width strips while they fit
    m.observe(0.002 + 1e-4 * 1000, 1000)                     # dearer: half way at once
    assert m.per_pixel == pytest.approx(0.5e-6 + 0.5e-4)
    for _ in range(3):
        m.observe(0.002 + 1e-4 * 1000, 1000)
    assert m.per_pixel > 0.75e-4
    assert m.first_stride(1000, 700, 0.1) == 32               # a 16th too dear: a 32nd
    assert m.first_stride(1000, 700, 0.1, lowest=16) == 16    # the viewport's Lowest Resolution
    tw, th = m.tile(1000, 700, 0.1)
    # Too dear for a strip: equal parts of one, whole llvmpipe bins wide.
    assert th == pg.BLOCK and tw % pg.BIN == 0 and tw * th * m.per_pixel <= pg.TILE_FRACTION * 0.1 + pg.BIN * 4 * m.per_pixel
    for _ in range(30):                                      # cheaper: believed gradually
        m.observe(0.002 + 1e-6 * 10000, 10000)
    assert m.per_pixel < 2e-6
    m.observe(0.0005, 64)                                    # all overhead: still not free
    assert m.per_pixel > 0
    # Coarse lattices keep their own cost; one not seen yet gets the dearest there is.
    m.observe(0.002 + 5e-6 * 1000, 1000, stride=16)
    assert m.cost(16) == pytest.approx(5e-6) and m.cost((4, 4)) == m.cost(16) > m.per_pixel


# --- on the GPU ---------------------------------------------------------------------------------

def run_frame(frame):
    pictures = [p for p in frame.steps() if p is not None]
    return pictures


@pytest.mark.gpu
@pytest.mark.parametrize("samples", [1, 3])
def test_the_converged_frame_is_the_renderers_image(renderer, samples):
    graph = demos.load("seed_subtraction")
    w, h = 96, 54
    frame = pg.ProgressiveFrame(renderer, graph, w, h, samples=samples, budget=0.005, lowest=8)
    pictures = run_frame(frame)
    assert pictures[-1].final and all(not p.final for p in pictures[:-1])
    assert [p.stride for p in pictures][0] == frame.first_stride
    assert pictures[-1].sample == samples and pictures[-1].stride == 1
    ref = renderer.render(graph, w, h, samples=samples, interactive=True)
    last = pictures[-1]
    diff = max(abs(a - b) for a, b in zip(last.color, ref.color))
    assert diff < 1e-5
    depth = ref.normal_depth[3::4]
    assert max(abs(a - b) for a, b in zip(last.depth, depth)) < 1e-3
    assert frame.draws > len(frame.passes)  # the small budget cut the passes into regions


@pytest.mark.gpu
def test_each_draw_is_bounded_by_the_budget(renderer):
    """The frame yields after every draw; a draw's pixels follow the measured cost."""
    graph = demos.load("building")
    cost = pg.CostModel()
    pg.ProgressiveFrame(renderer, graph, 8, 8, cost=cost).steps().__next__()  # learn the cost
    frame = pg.ProgressiveFrame(renderer, graph, 160, 90, budget=0.02, cost=cost)
    draws = 0
    for _ in frame.steps():
        draws += 1
        t = frame.frame.last_timings["render"]
        # Generous: the machine is shared; what matters is that no draw is the whole frame.
        assert t < 0.02 * 10 + 0.25
    assert draws >= frame.draws
    assert frame.draws > 4
