"""Meshes made in code for the mesh grid tests, benchmarks and demo: (vertices, triangles) as numpy
arrays, triangles counter-clockwise seen from outside (outward normals)."""
import math

import numpy as np


def uv_sphere(radius=1.0, segments=64, rings=32):
    v = [(0.0, 0.0, radius)]
    for r in range(1, rings):
        th = math.pi * r / rings
        for s in range(segments):
            ph = 2 * math.pi * s / segments
            v.append((radius * math.sin(th) * math.cos(ph), radius * math.sin(th) * math.sin(ph), radius * math.cos(th)))
    v.append((0.0, 0.0, -radius))
    t = []
    for s in range(segments):
        t.append((0, 1 + s, 1 + (s + 1) % segments))
    for r in range(rings - 2):
        a, b = 1 + r * segments, 1 + (r + 1) * segments
        for s in range(segments):
            s1 = (s + 1) % segments
            t.append((a + s, b + s, b + s1))
            t.append((a + s, b + s1, a + s1))
    last = len(v) - 1
    base = 1 + (rings - 2) * segments
    for s in range(segments):
        t.append((base + s, last, base + (s + 1) % segments))
    return np.array(v), np.array(t)


def box(half=(1.0, 1.0, 1.0)):
    hx, hy, hz = half
    v = np.array([(x * hx, y * hy, z * hz) for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    t = []
    for a, b, c, d in quads:
        t += [(a, b, c), (a, c, d)]
    return v, np.array(t)


def torus(major=1.0, minor=0.35, segments=64, sides=24):
    v, t = [], []
    for i in range(segments):
        u = 2 * math.pi * i / segments
        for j in range(sides):
            w = 2 * math.pi * j / sides
            r = major + minor * math.cos(w)
            v.append((r * math.cos(u), r * math.sin(u), minor * math.sin(w)))
    for i in range(segments):
        for j in range(sides):
            a = i * sides + j
            b = ((i + 1) % segments) * sides + j
            c = ((i + 1) % segments) * sides + (j + 1) % sides
            d = i * sides + (j + 1) % sides
            t += [(a, b, c), (a, c, d)]
    return np.array(v), np.array(t)


def hemisphere(radius=1.0, segments=48, rings=12):
    """The upper half of a UV sphere: open along the equator."""
    v, t = uv_sphere(radius, segments, 2 * rings)
    keep = np.all(v[t][:, :, 2] >= -1e-9, axis=1)
    return v, t[keep]


def plane(half=1.0, n=8):
    xs = np.linspace(-half, half, n + 1)
    v = np.array([(x, y, 0.0) for y in xs for x in xs])
    t = []
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            t += [(a, a + 1, a + n + 2), (a, a + n + 2, a + n + 1)]
    return v, np.array(t)


def torus_distance(p, major=1.0, minor=0.35):
    q = np.stack([np.hypot(p[..., 0], p[..., 1]) - major, p[..., 2]], -1)
    return np.linalg.norm(q, axis=-1) - minor


def sculpt(radius=1.0, segments=128, rings=64, seed=0):
    """A sculpt-like closed mesh: a UV sphere pushed in and out by a few smooth bumps and a
    brow-like ridge, about 2 segments x rings triangles (the benchmark's meshes, the demo's bust)."""
    v, t = uv_sphere(1.0, segments, rings)
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(9, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    amp = rng.uniform(-0.18, 0.25, 9)
    width = rng.uniform(0.25, 0.6, 9)
    n = v / np.linalg.norm(v, axis=1, keepdims=True)
    r = np.ones(len(v))
    for d, a, w in zip(dirs, amp, width):
        r += a * np.exp(-(1.0 - n @ d) / (w * w))
    r += 0.04 * np.sin(7 * n[:, 0]) * np.sin(5 * n[:, 1] + 1.0) * np.cos(6 * n[:, 2])
    return n * (radius * r)[:, None], t


def bust(segments=128, rings=64):
    """A head made in code, facing -Y: an ellipsoid with a nose, brows, eye sockets, cheeks,
    chin and ears as smooth bumps of its radius (the mesh demo's stand-in for Suzanne)."""
    v, t = uv_sphere(1.0, segments, rings)
    n = v / np.linalg.norm(v, axis=1, keepdims=True)
    r = 1.0 / np.sqrt((n[:, 0] / 0.78) ** 2 + (n[:, 1] / 0.9) ** 2 + (n[:, 2] / 1.1) ** 2)
    bumps = [((0, -1, 0.0), 0.30, 0.16), ((0, -1, 0.32), 0.10, 0.30), ((0.38, -0.9, 0.22), -0.13, 0.14),
             ((-0.38, -0.9, 0.22), -0.13, 0.14), ((0.5, -0.8, -0.15), 0.07, 0.3), ((-0.5, -0.8, -0.15), 0.07, 0.3),
             ((0, -0.72, -0.7), 0.12, 0.25), ((1, 0, 0.05), 0.12, 0.16), ((-1, 0, 0.05), 0.12, 0.16),
             ((0, -0.93, -0.38), -0.05, 0.12)]
    for d, a, w in bumps:
        d = np.array(d, float) / np.linalg.norm(d)
        r += a * np.exp(-(1.0 - n @ d) / (w * w))
    return n * r[:, None], t
