"""Small vector helpers on tuples, mirroring the GLSL built-ins the library uses.

The reference evaluator is written against these so that each Python distance reads like the
GLSL it checks. Matrices are 9-tuples in column-major order, as GLSL's mat3 constructor takes them.
"""
import math

Vec3 = tuple


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def mul(a, b):
    """Component-wise product; b may be a scalar."""
    if isinstance(b, (int, float)):
        return (a[0] * b, a[1] * b, a[2] * b)
    return (a[0] * b[0], a[1] * b[1], a[2] * b[2])


def div(a, b):
    if isinstance(b, (int, float)):
        return (a[0] / b, a[1] / b, a[2] / b)
    return (a[0] / b[0], a[1] / b[1], a[2] / b[2])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def length(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def length2(x, y):
    return math.sqrt(x * x + y * y)


def vabs(a):
    return (abs(a[0]), abs(a[1]), abs(a[2]))


def vmax(a, s):
    if isinstance(s, (int, float)):
        return (max(a[0], s), max(a[1], s), max(a[2], s))
    return (max(a[0], s[0]), max(a[1], s[1]), max(a[2], s[2]))


def vmin(a, s):
    if isinstance(s, (int, float)):
        return (min(a[0], s), min(a[1], s), min(a[2], s))
    return (min(a[0], s[0]), min(a[1], s[1]), min(a[2], s[2]))


def maxcomp(a):
    return max(a[0], a[1], a[2])


def mincomp(a):
    return min(a[0], a[1], a[2])


def clamp(x, lo, hi):
    return min(max(x, lo), hi)


def vclamp(a, lo, hi):
    return tuple(clamp(a[i], lo[i], hi[i]) for i in range(3))


def glsl_round(x):
    """GLSL's round() may pick either way at .5; the library uses floor(x + 0.5) to pin it."""
    return math.floor(x + 0.5)


def sign(x):
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def normalize(a):
    n = length(a)
    return (a[0] / n, a[1] / n, a[2] / n)


def mix(a, b, t):
    return a + (b - a) * t


def vmix(a, b, t):
    return (mix(a[0], b[0], t), mix(a[1], b[1], t), mix(a[2], b[2], t))


def mat3_mul(m, v):
    """m (column-major 9-tuple) times v."""
    return (
        m[0] * v[0] + m[3] * v[1] + m[6] * v[2],
        m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
        m[2] * v[0] + m[5] * v[1] + m[8] * v[2],
    )


def mat3_transpose(m):
    return (m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8])


def euler_xyz_matrix(rx, ry, rz):
    """Blender's XYZ Euler rotation R = Rz·Ry·Rx, column-major."""
    cx, sx = math.cos(rx), math.sin(rx)
    cy, sy = math.cos(ry), math.sin(ry)
    cz, sz = math.cos(rz), math.sin(rz)
    # Rows of Rz·Ry·Rx.
    r00, r01, r02 = cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx
    r10, r11, r12 = sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx
    r20, r21, r22 = -sy, cy * sx, cy * cx
    return (r00, r10, r20, r01, r11, r21, r02, r12, r22)
