"""make bench: performance figures as ratios and counts measured side by side in one run.

Prints a table and writes out/bench.json. The machine is named in both: llvmpipe on these
CPUs, a GPU's name when one is lent. Never used as a pass/fail test: machines are shared and
noisy, so only ratios within one run mean anything."""
import argparse
import json
import os
import platform
import sys
import time

from glsl.renderer import GLUnavailable, Renderer

from . import compile_bench, editing, relax
from .scenes import demo_graphs


def fmt(v):
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def print_result(res):
    print(f"\n== {res['name']}  (aim: {res.get('aim', '-')}; met: {res.get('met', '-')})")
    rows = res.get("rows")
    if rows:
        keys = list(rows[0])
        print("  " + " | ".join(keys))
        for r in rows:
            print("  " + " | ".join(fmt(r.get(k)) for k in keys))
    else:
        print("  " + ", ".join(f"{k}={fmt(v)}" for k, v in res.items() if k not in ("name", "aim", "met")))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m bench")
    ap.add_argument("-o", "--output", default="out/bench.json")
    ap.add_argument("--only", help="comma-separated benchmark names")
    args = ap.parse_args(argv)
    try:
        renderer = Renderer()
    except GLUnavailable as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    machine = {"gl_renderer": renderer.device, "cpu": platform.processor() or platform.machine(),
               "cores": os.cpu_count(), "python": platform.python_version(),
               "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    print(f"machine: {machine['gl_renderer']} on {machine['cores']} cores")
    demos = demo_graphs()
    edit_scene = demos[0][1]
    edit_node = next(n for n, nd in edit_scene.nodes.items() if "radius" in _params(nd.type))
    benches = {
        "compilation": lambda: compile_bench.run(renderer),
        "editing": lambda: editing.run(renderer, edit_scene, edit_node, "radius", [0.4, 0.5, 0.6]),
        "over_relaxation": lambda: relax.run(renderer, demos),
    }
    only = set(args.only.split(",")) if args.only else None
    results = []
    for name, fn in benches.items():
        if only and name not in only:
            continue
        res = fn()
        print_result(res)
        results.append(res)
    renderer.release()
    os.makedirs(os.path.dirname(args.output) or ".", exist_ok=True)
    with open(args.output, "w") as f:
        json.dump({"machine": machine, "results": results}, f, indent=2)
    print(f"\nwrote {args.output}")
    return 0


def _params(type_name):
    from sdf_nodes import CATALOG
    return CATALOG[type_name].param_names


if __name__ == "__main__":
    sys.exit(main())
