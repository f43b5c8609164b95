"""Side-by-side timing: the variants of one comparison run interleaved in one process
(A B A B …), so the machine's noise falls on all of them alike; medians, then ratios."""
import statistics
import time


def _interleaved(variants, repeats, warmup):
    """{name: [(seconds, value), ...]}: each variant's calls, run A B A B after `warmup`
    untimed rounds (the first call of a shader also pays for its compile)."""
    for _ in range(warmup):
        for fn in variants.values():
            fn()
    samples = {name: [] for name in variants}
    for _ in range(repeats):
        for name, fn in variants.items():
            t0 = time.perf_counter()
            value = fn()
            samples[name].append((time.perf_counter() - t0, value))
    return samples


def side_by_side(variants, repeats=5, warmup=1):
    """variants: {name: fn()}. Returns {name: median seconds}."""
    samples = _interleaved(variants, repeats, warmup)
    return {name: statistics.median(s for s, _ in v) for name, v in samples.items()}


def side_by_side_frames(variants, repeats=5, warmup=1):
    """variants: {name: fn() -> glsl.renderer.Image}, interleaved as side_by_side does.
    Returns {name: {"frame": median of Image.timings["render"] (the draw calls, to finish:
    the shader's own cost), "call": median seconds of the whole call (code generation,
    parameter upload and readback as well), "image": the last image}}."""
    samples = _interleaved(variants, repeats, warmup)
    return {name: {"frame": statistics.median(img.timings["render"] for _, img in v),
                   "call": statistics.median(s for s, _ in v),
                   "image": v[-1][1]}
            for name, v in samples.items()}


def once(fn):
    t0 = time.perf_counter()
    value = fn()
    return time.perf_counter() - t0, value


def cold_compile(renderer, graph, scene_source=None, size=(8, 8)):
    """Seconds from no program to a drawn frame, less the same draw warm: the driver's
    compile and link and, on llvmpipe, the JIT of the fragment shader, which happens at the
    first draw and not at link time. Run with Mesa's shader cache off (bench/__main__.py), or
    this measures a cache hit."""
    renderer.clear_programs()
    before = renderer.compiles
    cold, _ = once(lambda: renderer.render(graph, *size, scene_source=scene_source))
    warm, _ = once(lambda: renderer.render(graph, *size, scene_source=scene_source))
    assert renderer.compiles == before + 1
    return max(cold - warm, 0.0)


def image_diff(a, b):
    """(mean absolute difference, largest difference, fraction of pixels off by more than
    1/255 in some channel) of two images' colours, all in units of 1/255."""
    ca, cb = a.color, b.color
    total = worst = 0.0
    off = 0
    for i in range(0, len(ca), 4):
        px = max(abs(ca[i + k] - cb[i + k]) for k in range(3))
        total += sum(abs(ca[i + k] - cb[i + k]) for k in range(3))
        worst = max(worst, px)
        off += px > 1.0 / 255.0
    n = len(ca) // 4
    return 255.0 * total / (3 * n), 255.0 * worst, off / n


def counting_compiles(renderer, counts, name, fn):
    """fn, adding the shader programs renderer links during each call to counts[name]."""
    def go():
        before = renderer.compiles
        fn()
        counts[name] += renderer.compiles - before
    return go
