"""5. Heightfields: cone stepping against increments plus bisection, texture lookups per pixel
and frame time at equal maximum error. Aim: a third of the lookups or fewer. The methods and
their measurement are glsl/heightfield_bench.py's; this is their row in `make bench`."""
from glsl import heightfield_bench

SIZE = (160, 90)


def run(renderer, progress=print):
    progress("heightfield methods on the terrain demo")
    res = heightfield_bench.bench(width=SIZE[0], height=SIZE[1], repeats=2, renderer=renderer)
    setup = res.pop("_setup")
    rows = []
    for method, r in res.items():
        rows.append({"method": method, "lookups_per_pixel": r["trace_lookups_per_pixel"],
                     "p99_error_m": r["trace_p99_error"], "wrong_pixels": r["trace_wrong_pixels"],
                     "frame_ms": r["frame_ms"]})
    base = res["bisection"]["trace_lookups_per_pixel"]
    cone = res["cone"]["trace_lookups_per_pixel"]
    return {"name": "heightfield", "size": f"{SIZE[0]}x{SIZE[1]}", "grid_spacing_m": setup["spacing"],
            "hit_pixels": setup["hit_pixels"], "rows": rows,
            "cone_over_bisection_lookups": cone / base,
            "cone_over_bisection_frame_time": res["cone"]["frame_ms"] / res["bisection"]["frame_ms"],
            "aim": "cone stepping at most a third of the lookups of increments plus bisection",
            "met": cone <= base / 3 and res["cone"]["trace_p99_error"] <= res["bisection"]["trace_p99_error"]}
