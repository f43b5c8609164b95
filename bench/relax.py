"""2. Over-relaxed sphere tracing against plain: mean steps per pixel and frame time on every
demo at a modest size (160x90: the city alone costs about a second a frame on llvmpipe), at
equal images (mean absolute difference under 1/255). Aim: at most 0.7 of the steps.
Both relaxations run: fixed omega (Keinert et al. 2014) and auto (Balint and Valasek 2018)."""
from .timing import side_by_side

SIZE = (160, 90)
OMEGA = 1.6


def run(renderer, demos, size=SIZE, progress=None):
    rows = []
    w, h = size
    for name, graph in demos:
        if progress:
            progress(f"over_relaxation: {name}")
        imgs = {}

        def go(omega, mode, key):
            imgs[key] = renderer.render(graph, w, h, over_relax=omega, relaxation=mode, samples=1)
        t = side_by_side({"plain": lambda: go(1.0, "auto", "plain"),
                          "fixed": lambda: go(1.2, "fixed", "fixed"),
                          "auto": lambda: go(OMEGA, "auto", "auto")}, repeats=3)
        p = imgs["plain"]
        row = {"demo": name, "steps_plain": p.mean_steps()}
        for key in ("fixed", "auto"):
            r = imgs[key]
            diff = sum(abs(a - b) for a, b in zip(p.color, r.color)) / len(p.color)
            row[f"{key}_steps_ratio"] = r.mean_steps() / p.mean_steps()
            row[f"{key}_time_ratio"] = t[key] / t["plain"]
            row[f"{key}_mean_abs_diff_255"] = 255 * diff
        row["equal_image"] = max(row["fixed_mean_abs_diff_255"], row["auto_mean_abs_diff_255"]) < 1.0
        rows.append(row)
    worst = max(r["auto_steps_ratio"] for r in rows)
    return {"name": "over_relaxation", "omega_fixed": 1.2, "omega_auto_cap": OMEGA, "size": f"{w}x{h}", "rows": rows,
            "aim": "at most 0.7 of the steps at equal images",
            "met": worst <= 0.7 and all(r["equal_image"] for r in rows)}
