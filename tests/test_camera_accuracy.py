"""Where the renderer's camera rays stop: clip start and end cut at the planes Blender's
cameras cut at (planar in perspective and orthographic), and a hit lies on the surface, not an
epsilon short of it, so the Depth pass reads what the geometry says.

The references are analytic: a wall perpendicular to the view axis at a known planar depth,
and a sphere whose ray intersections are solved in closed form (double precision)."""
import math

import pytest

from glsl import camera as camera_mod
from sdf_nodes import Graph

pytestmark = pytest.mark.gpu

W, H = 48, 32
QUIET = dict(ao=False, shadows="off")


def wall_scene(depth, cam_type="perspective", thickness=10.0):
    """A wall whose front face is `depth` metres in front of a camera at the origin looking
    along +Y (planar depth: perpendicular to the view axis)."""
    g = Graph()
    g.output = g.add("wall", "box", center=[0.0, depth + thickness / 2, 0.0],
                     half_size=[50.0 + 5.0 * depth, thickness / 2, 50.0 + 5.0 * depth])
    g.sections["camera"] = {"type": cam_type, "location": [0.0, 0.0, 0.0],
                            "rotation": [math.pi / 2, 0.0, 0.0], "lens": 20.0, "ortho_scale": 6.0,
                            "clip_start": 0.1, "clip_end": 10.0}
    return g


def hits(img):
    return sum(img.stats[2::4]) / (img.width * img.height)


@pytest.mark.parametrize("cam_type", ["perspective", "orthographic"])
def test_surfaces_past_clip_end_are_not_drawn(renderer, cam_type):
    # 0.2 m past clip_end: nothing at all, over the whole frame (the corners' rays are the
    # longest, the centre's the shortest: a spherical clip would show a ring).
    img = renderer.render(wall_scene(10.2, cam_type), W, H, max_distance=1000.0, **QUIET)
    assert hits(img) == 0.0
    # 0.2 m before it: every pixel.
    img = renderer.render(wall_scene(9.8, cam_type), W, H, max_distance=1000.0, **QUIET)
    assert hits(img) == 1.0
