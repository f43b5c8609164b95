"""Side-by-side timing: the variants of one comparison run interleaved in one process
(A B A B …), so the machine's noise falls on all of them alike; medians, then ratios."""
import statistics
import time


def side_by_side(variants, repeats=5, warmup=1):
    """variants: {name: fn()}. Returns {name: median seconds}."""
    for _ in range(warmup):
        for fn in variants.values():
            fn()
    samples = {name: [] for name in variants}
    for _ in range(repeats):
        for name, fn in variants.items():
            t0 = time.perf_counter()
            fn()
            samples[name].append(time.perf_counter() - t0)
    return {name: statistics.median(v) for name, v in samples.items()}


def once(fn):
    t0 = time.perf_counter()
    value = fn()
    return time.perf_counter() - t0, value
