"""make bench: performance figures as ratios and counts measured side by side in one run.

Prints a table and writes out/bench.json. The machine is named in both: llvmpipe on these
CPUs, a GPU's name when one is lent. Never used as a pass/fail test: machines are shared and
noisy, so only ratios within one run mean anything. bench/README.md says what each figure
means and lists the last measured numbers."""
import argparse
import json
import os
import platform
import sys
import time

from . import (bounds, cell_city, city_speed, compile_bench, editing, handwritten, heightfield_methods, interpreter,
               mesh_bake, mesh_sampling, relax, repetition, rest_fold, scale, seed_city, viewport_frame,
               viewport_progressive)
from .scenes import demo_graphs


class Env:
    """What a benchmark gets: the renderer, the demo scenes, and a progress printer."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.start = time.perf_counter()
        self._demos = None

    @property
    def demos(self):
        if self._demos is None:
            self._demos = demo_graphs()
        return self._demos

    def demo(self, name):
        return next(g for n, g in self.demos if n == name)

    def progress(self, message):
        print(f"  [{time.perf_counter() - self.start:6.1f} s] {message}", flush=True)


# The benchmarks in the order they run: name -> run(env) returning a result dict (name,
# scalar figures and/or rows, aim, met). A new one is a module with its run() and a line here.
# The item number is in each module's docstring.
BENCHES = {
    "compilation": lambda env: compile_bench.run(env.renderer),
    "editing": lambda env: editing.run(env.renderer, env.demo("city.json").copy(), "c", "storeys",
                                       [10, 8, 12], label="city.json"),
    "over_relaxation": lambda env: relax.run(env.renderer, env.demos, progress=env.progress),
    "generated_vs_handwritten": lambda env: handwritten.run(env.renderer, progress=env.progress),
    "repetition": lambda env: repetition.run(env.renderer, progress=env.progress),
    "bounds": lambda env: bounds.run(env.renderer, progress=env.progress),
    "seed_city": lambda env: seed_city.run(env.renderer, progress=env.progress),
    "city_speed": lambda env: city_speed.run(env.renderer, progress=env.progress),
    "scale": lambda env: scale.run(env.renderer, progress=env.progress),
    "viewport_frame": lambda env: viewport_frame.run(env.renderer, env.demos, progress=env.progress),
    "viewport_progressive": lambda env: viewport_progressive.run(env.demos, progress=env.progress),
    "rest_fold": lambda env: rest_fold.run(env.renderer, env.demo("city.json").copy(), progress=env.progress),
    "heightfield": lambda env: heightfield_methods.run(env.renderer, progress=env.progress),
    "mesh_bake": lambda env: mesh_bake.run(env.renderer, progress=env.progress),
    "mesh_sampling": lambda env: mesh_sampling.run(env.renderer, progress=env.progress),
    "cell_city": lambda env: cell_city.run(env.renderer, progress=env.progress),
    "interpreter": lambda env: interpreter.run(env.renderer, env.demo("city.json").copy(), progress=env.progress),
}


def fmt(v):
    if isinstance(v, float):
        return f"{v:.3g}"
    return "-" if v is None else str(v)


def print_result(res):
    print(f"\n== {res['name']}  (aim: {res.get('aim', '-')}; met: {res.get('met', '-')})")
    scalars = {k: v for k, v in res.items() if k not in ("name", "aim", "met", "rows")}
    if scalars:
        print("  " + ", ".join(f"{k}={fmt(v)}" for k, v in scalars.items()))
    rows = res.get("rows")
    if rows:
        keys = list(dict.fromkeys(k for r in rows for k in r))
        print("  " + " | ".join(keys))
        for r in rows:
            print("  " + " | ".join(fmt(r.get(k)) for k in keys))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m bench")
    ap.add_argument("-o", "--output", default="out/bench.json")
    ap.add_argument("--only", help=f"comma-separated benchmark names: {', '.join(BENCHES)}")
    ap.add_argument("--shader-cache", action="store_true",
                    help="keep Mesa's on-disk shader cache (compile figures then measure cache hits)")
    args = ap.parse_args(argv)
    only = [n for n in args.only.split(",") if n] if args.only else list(BENCHES)
    unknown = [n for n in only if n not in BENCHES]
    if unknown:
        print(f"error: unknown benchmark {unknown[0]!r}; choose from {', '.join(BENCHES)}", file=sys.stderr)
        return 2
    if not args.shader_cache:
        # Mesa keeps compiled shaders on disk by the hash of their text: with the cache on, every
        # compile after the first run of a scene is a cache hit (the city: 30 ms instead of 1.8 s),
        # and the compile and editing figures would measure the cache. Read when the context is
        # created, so it is set before.
        os.environ["MESA_SHADER_CACHE_DISABLE"] = "true"
    from glsl.render.renderer import GLUnavailable, Renderer
    try:
        renderer = Renderer()
    except GLUnavailable as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    machine = {"gl_renderer": renderer.device, "cpu": platform.processor() or platform.machine(),
               "cores": os.cpu_count(), "python": platform.python_version(),
               "shader_cache": "on" if args.shader_cache else "off",
               "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    print(f"machine: {machine['gl_renderer']} on {machine['cores']} cores, Mesa shader cache {machine['shader_cache']}",
          flush=True)
    env = Env(renderer)
    results = []
    try:
        for name in only:
            env.progress(f"{name} ...")
            t0 = time.perf_counter()
            res = BENCHES[name](env)
            res["seconds"] = time.perf_counter() - t0
            print_result(res)
            results.append(res)
    finally:
        renderer.release()
    machine["seconds"] = time.perf_counter() - env.start
    os.makedirs(os.path.dirname(args.output) or ".", exist_ok=True)
    with open(args.output, "w") as f:
        json.dump({"machine": machine, "results": results}, f, indent=2)
    print(f"\nwrote {args.output} ({machine['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
