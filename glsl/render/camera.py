"""Cameras as Blender computes them: view and projection matrices from a scene file's `camera`
section (location with look_at or Euler rotation, lens, sensor and fit, shift, clipping,
orthographic scale), or a camera that frames the scene's bounds when there is none; and what
a matrix cannot hold, as Cycles takes it: panoramic projections (equirectangular, fisheye
equidistant and equisolid) and depth of field (a thin lens with aperture blades).

Matrices are row-major 4x4 tuples of tuples here; `flat_column_major` gives what GLSL takes.
"""
import math
import dataclasses
from dataclasses import dataclass

from .._siblings import sdf_nodes

vec = sdf_nodes.vec
settings = sdf_nodes.settings


# Panoramic projections the renderer draws, by Blender's names: the camera section's
# panorama_type choices (the shader's uPanoType is the position in them).
PANORAMAS = next(p for p in settings.CAMERA_PARAMS if p.name == "panorama_type").choices


@dataclass
class Panorama:
    """A panoramic projection with Cycles' parameters (kernel/camera/projection.h):
    EQUIRECTANGULAR  params = (lon_min - lon_max, -lon_min, lat_min - lat_max, pi/2 - lat_min)
    FISHEYE_EQUIDISTANT  params = (fov, 0, 0, 0)
    FISHEYE_EQUISOLID    params = (lens mm, fov, sensor width mm, sensor height mm), the sensor
                         fitted to the image as Cycles fits it
    shift moves the image over the projection, in units of the image's width and height.
    frame: where the camera's image lies in the drawn one, (x, y, width, height) in pixels from
    the lower left, for a viewport in camera view whose camera frame is a rectangle inside the
    view (outside it the projection carries on, as Cycles' viewport draws it); None: the whole
    image is the camera's."""
    kind: str
    params: tuple
    shift: tuple = (0.0, 0.0)
    clip: tuple = (0.01, 1000.0)  # spherical: distances from the camera along each ray
    frame: tuple = None


@dataclass
class Aperture:
    """A thin lens as Cycles' (camera_sample_aperture): rays leave a disk (blades < 3) or a
    regular polygon of `blades` corners turned by `rotation`, `radius` metres across (squeezed
    to radius / ratio horizontally), and meet on the plane of focus `focus` metres away."""
    radius: float
    focus: float
    blades: int = 0
    rotation: float = 0.0
    ratio: float = 1.0


@dataclass
class Camera:
    view: tuple          # world -> camera, row-major 4x4 (orthonormal)
    projection: tuple    # camera -> clip, row-major 4x4 (the identity for a panorama)
    location: tuple
    ortho: bool = False
    panorama: Panorama = None
    aperture: Aperture = None   # depth of field; None: a pinhole

    @property
    def view_projection(self):
        return matmul(self.projection, self.view)

    def clip(self):
        """(clip start, clip end): the distances of the near and far planes along the view
        axis, read back from the projection (double precision, as the matrix was made); a
        panorama's are distances along its rays."""
        if self.panorama is not None:
            return tuple(float(x) for x in self.panorama.clip)
        inv = invert(self.projection)
        return tuple(-transform_point(inv, (0.0, 0.0, z))[2] for z in (-1.0, 1.0))


IDENTITY = tuple(tuple(1.0 if i == j else 0.0 for j in range(4)) for i in range(4))


def panorama(kind, width, height, clip, fisheye_fov=math.pi, fisheye_lens=10.5, latitude=(-math.pi / 2, math.pi / 2),
             longitude=(-math.pi, math.pi), sensor=(36.0, 24.0), sensor_fit="AUTO", shift=(0.0, 0.0),
             pixel_aspect=(1.0, 1.0)):
    """The Panorama of a Blender panoramic camera for a width x height image, as Cycles'
    blender_camera_sync sets it up. Raises ValueError for a kind the renderer does not draw."""
    if kind not in PANORAMAS:
        raise ValueError(f"panoramic camera type {kind} is not supported "
                         f"(supported: {', '.join(sorted(PANORAMAS))})")
    if kind == "EQUIRECTANGULAR":
        params = (longitude[0] - longitude[1], -longitude[0], latitude[0] - latitude[1], math.pi / 2 - latitude[0])
    elif kind == "FISHEYE_EQUIDISTANT":
        params = (fisheye_fov, 0.0, 0.0, 0.0)
    else:
        xr, yr = width * pixel_aspect[0], height * pixel_aspect[1]
        horizontal = xr > yr if sensor_fit == "AUTO" else sensor_fit == "HORIZONTAL"
        size = sensor[1] if sensor_fit == "VERTICAL" else sensor[0]
        sw, sh = (size, size * yr / xr) if horizontal else (size * xr / yr, size)
        params = (fisheye_lens, fisheye_fov, sw, sh)
    return Panorama(kind, tuple(float(x) for x in params), tuple(float(x) for x in shift),
                    tuple(float(x) for x in clip))


def aperture(ortho, lens, fstop, focus, blades=0, rotation=0.0, ratio=1.0):
    """The Aperture of Blender's Depth of Field panel as Cycles computes it: radius
    lens / (2 f-stop) (lens in mm, radius in m), or 1 / (2 f-stop) m for orthographic cameras;
    fewer than 3 blades is a round aperture."""
    fstop = max(float(fstop), 1e-5)
    radius = 1.0 / (2.0 * fstop) if ortho else float(lens) * 1e-3 / (2.0 * fstop)
    return Aperture(radius, float(focus), int(blades) if blades >= 3 else 0, float(rotation), float(ratio))


def matmul(a, b):
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)) for i in range(4))


def transform_point(m, p):
    v = [sum(m[i][k] * (p[k] if k < 3 else 1.0) for k in range(4)) for i in range(4)]
    return (v[0] / v[3], v[1] / v[3], v[2] / v[3])


def invert(m):
    """4x4 inverse by Gauss-Jordan elimination with partial pivoting (double precision)."""
    a = [list(row) + [1.0 if i == j else 0.0 for j in range(4)] for i, row in enumerate(m)]
    for c in range(4):
        p = max(range(c, 4), key=lambda r: abs(a[r][c]))
        if abs(a[p][c]) < 1e-300:
            raise ValueError("matrix is singular")
        a[c], a[p] = a[p], a[c]
        piv = a[c][c]
        a[c] = [x / piv for x in a[c]]
        for r in range(4):
            if r != c and a[r][c] != 0.0:
                f = a[r][c]
                a[r] = [x - f * y for x, y in zip(a[r], a[c])]
    return tuple(tuple(row[4:]) for row in a)


def flat_column_major(m):
    return tuple(m[r][c] for c in range(4) for r in range(4))


def world_matrix(location, rotation3):
    """Camera-to-world from a location and a column-major 3x3 rotation."""
    r = rotation3
    return ((r[0], r[3], r[6], location[0]),
            (r[1], r[4], r[7], location[1]),
            (r[2], r[5], r[8], location[2]),
            (0.0, 0.0, 0.0, 1.0))


def look_at_rotation(location, target):
    """Rotation whose -Z looks from location at target with +Y as close to world +Z as it
    can be, as Blender's Track To constraint aims a camera."""
    f = vec.sub(target, location)
    if vec.length(f) < 1e-12:
        f = (0.0, 0.0, -1.0)
    f = vec.normalize(f)
    up = (0.0, 0.0, 1.0) if abs(f[2]) < 0.999999 else (0.0, 1.0, 0.0)
    right = vec.normalize(_cross(f, up))
    true_up = _cross(right, f)
    back = (-f[0], -f[1], -f[2])
    return right + true_up + back  # columns: x, y, z


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def viewplane(cam, width, height):
    """Blender's BKE_camera_params_compute_viewplane: the image rectangle at clip_start."""
    fit = cam["sensor_fit"]
    if fit == "AUTO":
        fit = "HORIZONTAL" if width >= height else "VERTICAL"
        sensor = cam["sensor_width"]
    else:
        sensor = cam["sensor_height"] if fit == "VERTICAL" else cam["sensor_width"]
    if cam["type"] == "orthographic":
        pixsize = cam["ortho_scale"]
    else:
        pixsize = sensor * cam["clip_start"] / cam["lens"]
    viewfac = width if fit == "HORIZONTAL" else height
    pixsize /= viewfac
    dx, dy = cam["shift_x"] * viewfac, cam["shift_y"] * viewfac
    return ((-0.5 * width + dx) * pixsize, (0.5 * width + dx) * pixsize,
            (-0.5 * height + dy) * pixsize, (0.5 * height + dy) * pixsize)


def projection_matrix(cam, width, height):
    l, r, b, t = viewplane(cam, width, height)
    n, f = cam["clip_start"], cam["clip_end"]
    if cam["type"] == "orthographic":
        return ((2 / (r - l), 0.0, 0.0, -(r + l) / (r - l)),
                (0.0, 2 / (t - b), 0.0, -(t + b) / (t - b)),
                (0.0, 0.0, -2 / (f - n), -(f + n) / (f - n)),
                (0.0, 0.0, 0.0, 1.0))
    return ((2 * n / (r - l), 0.0, (r + l) / (r - l), 0.0),
            (0.0, 2 * n / (t - b), (t + b) / (t - b), 0.0),
            (0.0, 0.0, -(f + n) / (f - n), -2 * f * n / (f - n)),
            (0.0, 0.0, -1.0, 0.0))


def from_section(section, width, height, bounds=None):
    """The camera of a scene file's `camera` section; None frames `bounds`."""
    if section is None:
        return framing(bounds, width, height)
    cam, location, rot = _section_camera(section, width, height)
    to_world = world_matrix(location, rot)
    ortho = cam["type"] == "orthographic"
    lens = None
    if cam["use_dof"]:
        lens = aperture(ortho, cam["lens"], cam["aperture_fstop"], cam["focus_distance"],
                        cam["aperture_blades"], cam["aperture_rotation"], cam["aperture_ratio"])
    if cam["type"] == "panoramic":
        pano = panorama(cam["panorama_type"], width, height, (cam["clip_start"], cam["clip_end"]),
                        cam["fisheye_fov"], cam["fisheye_lens"], (cam["latitude_min"], cam["latitude_max"]),
                        (cam["longitude_min"], cam["longitude_max"]), (cam["sensor_width"], cam["sensor_height"]),
                        cam["sensor_fit"], (cam["shift_x"], cam["shift_y"]))
        return Camera(invert(to_world), IDENTITY, tuple(location), False, pano, lens)
    return Camera(invert(to_world), projection_matrix(cam, width, height), tuple(location), ortho, None, lens)


def _section_camera(section, width, height):
    cam = settings.resolve("camera", section)
    if "rotation" in section:
        rot = vec.euler_xyz_matrix(*cam["rotation"])
    else:
        rot = look_at_rotation(cam["location"], cam["look_at"])
    return cam, cam["location"], rot


@dataclass
class Lens:
    """A camera as the export shaders take it (glsl/export/camera.glsl): Blender's
    parameters rather than matrices, so the shader fits the view to whatever canvas it is
    given, as Blender fits a camera to any resolution."""
    location: tuple
    rotation: tuple      # camera -> world, column-major 3x3 (columns: right, up, back)
    pivot: tuple         # the point mouse orbits turn around
    ortho: bool
    scale: float         # sensor / lens (perspective) or ortho_scale: the fitted side's extent
    fit: int             # settings.enum_code of sensor_fit: SENSOR_FIT_AUTO (the larger side), ...
    shift: tuple
    clip: tuple          # clip_start, clip_end


def lens(section, width, height, bounds=None):
    """The Lens of a scene file's camera section, or of the framing camera (which frames the
    bounds for a width x height image). The pivot is the look_at point, the framed centre, or
    for a camera given by rotation the point on its axis nearest the scene's centre."""
    lo, hi = finite_bounds(bounds)
    center = tuple((a + b) / 2 for a, b in zip(lo, hi))
    if section is None:
        cam, location, rot, pivot = _framing_camera(bounds, width, height)
    else:
        cam, location, rot = _section_camera(section, width, height)
        if "rotation" in section:
            forward = (-rot[6], -rot[7], -rot[8])
            along = max(sum(f * (c - l) for f, c, l in zip(forward, center, location)), 1.0)
            pivot = vec.add(location, vec.mul(forward, along))
        else:
            pivot = tuple(cam["look_at"])
    ortho = cam["type"] == "orthographic"
    if ortho:
        scale = cam["ortho_scale"]
    else:
        sensor = cam["sensor_height"] if cam["sensor_fit"] == "VERTICAL" else cam["sensor_width"]
        scale = sensor / cam["lens"]
    return Lens(tuple(float(x) for x in location), tuple(float(x) for x in rot),
                tuple(float(x) for x in pivot), ortho, float(scale), settings.enum_code("camera", "sensor_fit", cam["sensor_fit"]),
                (float(cam["shift_x"]), float(cam["shift_y"])),
                (float(cam["clip_start"]), float(cam["clip_end"])))


def finite_bounds(bounds, fallback=5.0):
    """Bounds with infinite axes replaced by a box that frames the finite ones."""
    if bounds is None:
        return ((-1.0,) * 3, (1.0,) * 3)
    lo, hi = bounds
    finite = [hi[i] - lo[i] for i in range(3) if math.isfinite(lo[i]) and math.isfinite(hi[i])]
    half = max(finite + [fallback]) if len(finite) < 3 else None
    out_lo, out_hi = [], []
    for i in range(3):
        if math.isfinite(lo[i]) and math.isfinite(hi[i]):
            out_lo.append(lo[i])
            out_hi.append(hi[i])
        else:
            c = 0.0
            out_lo.append(c - half if not math.isfinite(lo[i]) else lo[i])
            out_hi.append(c + half if not math.isfinite(hi[i]) else hi[i])
    if out_lo[2] < 0.0 and not math.isfinite(lo[2]):
        out_lo[2] = min(0.0, out_hi[2] - 1.0)  # an infinite ground: look at its surface
    return tuple(out_lo), tuple(out_hi)


def framing(bounds, width, height, lens=50.0):
    """A perspective camera looking at the bounds from the front right, above, as Blender's
    default camera looks at the default cube, at a distance where the bounding sphere fits."""
    cam, location, rot, _ = _framing_camera(bounds, width, height, lens)
    to_world = world_matrix(location, rot)
    return Camera(invert(to_world), projection_matrix(cam, width, height), location)


def _framing_camera(bounds, width, height, lens=50.0):
    lo, hi = finite_bounds(bounds)
    center = tuple((a + b) / 2 for a, b in zip(lo, hi))
    radius = max(0.5 * vec.length(vec.sub(hi, lo)), 1e-3)
    cam = settings.resolve("camera", {})
    cam["lens"] = lens
    # The sensor width spans the larger image side (sensor fit AUTO); fit the smaller side.
    half_fov = math.atan(0.5 * cam["sensor_width"] / lens * min(width, height) / max(width, height))
    dist = radius / math.sin(half_fov) * 1.05
    direction = vec.normalize((0.62, -0.78, 0.45))
    location = vec.add(center, vec.mul(direction, dist))
    cam["clip_start"] = max(dist - radius * 2.0, dist * 1e-3)
    cam["clip_end"] = dist + radius * 4.0
    return cam, location, look_at_rotation(location, center), center


def to_dict(cam):
    """The Camera as JSON (what the render process receives): its matrices, and the panorama
    and lens that final renders draw."""
    return {"view": [list(r) for r in cam.view], "projection": [list(r) for r in cam.projection],
            "location": list(cam.location), "ortho": bool(cam.ortho),
            "panorama": dataclasses.asdict(cam.panorama) if cam.panorama is not None else None,
            "aperture": dataclasses.asdict(cam.aperture) if cam.aperture is not None else None}


def from_dict(d):
    pano, lens = d.get("panorama"), d.get("aperture")
    return Camera(tuple(map(tuple, d["view"])), tuple(map(tuple, d["projection"])), tuple(d["location"]),
                  bool(d.get("ortho", False)),
                  Panorama(pano["kind"], tuple(pano["params"]), tuple(pano["shift"]), tuple(pano["clip"]),
                           tuple(pano["frame"]) if pano.get("frame") else None)
                  if pano else None,
                  Aperture(**lens) if lens else None)
