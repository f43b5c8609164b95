"""Write demos/terrain_height.png, the terrain demo's height image (16-bit grey).

    .venv/bin/python tools/make_terrain.py [OUT.png] [--size N]

Gradient noise with each octave's lattice turned by a different angle (axis-aligned lattices
show as streaks along X and Y), ridged for the mountains, plain for the foothills; a winding
valley with a flat river bed carved through them; the range rises toward the back (+Y, the
image's top), so it stands behind the valley seen from the demo camera. Deterministic: the same
file every run. Slow (pure Python, a minute for 512 x 512); it runs once, its output is
committed.
"""
import math
import os
import random
import sys
from array import array

HERE = os.path.dirname(os.path.abspath(__file__))


class GradientNoise:
    """Perlin's gradient noise on a lattice of random unit gradients, quintic fade."""

    def __init__(self, seed, cells=64):
        rng = random.Random(seed)
        self.cells = cells
        self.grad = []
        for _ in range(cells * cells):
            a = rng.uniform(0, 2 * math.pi)
            self.grad.append((math.cos(a), math.sin(a)))

    def __call__(self, x, y):
        c = self.cells
        xi, yi = math.floor(x), math.floor(y)
        fx, fy = x - xi, y - yi
        total = 0.0
        ux = fx * fx * fx * (fx * (fx * 6 - 15) + 10)
        uy = fy * fy * fy * (fy * (fy * 6 - 15) + 10)
        for dy in (0, 1):
            for dx in (0, 1):
                gx, gy = self.grad[((yi + dy) % c) * c + (xi + dx) % c]
                w = (ux if dx else 1 - ux) * (uy if dy else 1 - uy)
                total += w * (gx * (fx - dx) + gy * (fy - dy))
        return total  # about -0.7 .. 0.7


def fbm(noises, x, y, frequency, gain, ridged=False):
    total, amp, norm = 0.0, 1.0, 0.0
    for k, n in enumerate(noises):
        a = 0.9 + 1.3 * k  # each octave's lattice turned differently
        ca, sa = math.cos(a), math.sin(a)
        f = frequency * 2 ** k
        u, v = f * (ca * x - sa * y) + 17.3 * k, f * (sa * x + ca * y) + 5.1 * k
        val = n(u, v)
        if ridged:
            val = 1.0 - abs(val) / 0.7
            val *= val
        else:
            val = 0.5 + val / 1.4
        total += amp * val
        norm += amp
        amp *= gain
    return total / norm


def terrain(n):
    ridge = [GradientNoise(100 + k) for k in range(5)]
    hill = [GradientNoise(200 + k) for k in range(4)]
    out = array("f", bytes(4 * n * n))
    for j in range(n):          # grid row j: y from -1 (front) to +1 (back)
        y = 2.0 * j / (n - 1) - 1.0
        for i in range(n):
            x = 2.0 * i / (n - 1) - 1.0
            hills = fbm(hill, x, y, 2.0, 0.5)
            mountains = fbm(ridge, x, y, 1.3, 0.48, ridged=True) ** 2.2
            back = 0.45 + 0.55 * (y + 1.0) / 2.0
            # The valley winds along Y; its floor is flat where the river runs.
            centre = 0.25 * math.sin(2.2 * y + 0.6) - 0.1
            valley = min(abs(x - centre) / 0.35, 1.0)
            valley = valley * valley * (3.0 - 2.0 * valley)
            v = 0.06 + 0.1 * hills + valley * (0.25 * hills + 0.75 * back * mountains)
            out[j * n + i] = min(max(v, 0.0), 1.0)
    lo, hi = min(out), max(out)
    for k, v in enumerate(out):
        out[k] = (v - lo) / (hi - lo)
    return out


def main(argv):
    import OpenImageIO as oiio
    args = [a for a in argv[1:] if not a.startswith("--")]
    n = int(argv[argv.index("--size") + 1]) if "--size" in argv else 512
    args = [a for a in args if a != str(n)]
    path = args[0] if args else os.path.join(os.path.dirname(HERE), "demos", "terrain_height.png")
    values = terrain(n)
    # Files store the top row first; grid row n-1 is the top (+Y).
    rows = array("f")
    for j in reversed(range(n)):
        rows.extend(values[j * n:(j + 1) * n])
    buf = oiio.ImageBuf(oiio.ImageSpec(n, n, 1, "uint16"))
    buf.set_pixels(oiio.ROI(0, n, 0, n, 0, 1, 0, 1), rows)
    buf.specmod().attribute("png:compressionLevel", 9)
    if not buf.write(path, "uint16"):
        raise SystemExit(f"{path}: {buf.geterror()}")
    print(f"wrote {path} ({n}x{n}, {os.path.getsize(path)} bytes)")


if __name__ == "__main__":
    main(sys.argv)
