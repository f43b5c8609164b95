"""The heightfield node: a grid of heights (an image, or a function sampled to a grid) as a solid.

The surface is s(x, y) = center.z + offset + height * value(x, y), bilinear between grid points,
over a rectangle of `size` (X and Y) around `center`. The solid is what lies below it: down to
`base` under the zero level inside the rectangle (`outside` open), or without floor and
continued past the edges with the edge heights (`outside` clamp, an unbounded terrain).

The distance is a bound, so the node combines with every other node, and 1-Lipschitz, so the
shading reads it as a distance (AO, soft shadows): the vertical gap g to the surface times
1/sqrt(1 + L^2), L the steepest slope of the grid, raised where the ground within reach is
gentler (HeightGrid.bound; docs/heightfield.md), and for an open extent the larger of that and
the distance to the heightfield's box. `method` picks how camera rays find
the surface first (docs/heightfield.md); map() is the same bound for every method.
The GLSL twin is glsl/scene/heightfield.glsl.
"""
from ..catalog import COLOR, Param, UNBOUNDED, declare
from ..height_grid import CHANNELS, SOURCES
from ..vec import sub
from .primitives import CENTER, box_distance

METHODS = ("sphere", "bisection", "cone", "relaxed_cone")


def _distance(p, P):
    grid = getattr(P, "grid", None)
    if grid is None:
        raise RuntimeError("a heightfield needs its grid: sdf_nodes.height_grid.attach(P, graph, node_id)")
    q = sub(p, P.center)
    u, v = grid.texel_coords(q[0], q[1], P.size)
    gap = q[2] - (P.offset + P.height * grid.sample(u, v))
    bound = grid.bound(u, v, gap, P.size, P.height)
    vmax = P.hf_info[2]
    if P.outside == "clamp":
        return bound
    top = P.offset + P.height * vmax
    bottom = min(P.offset - P.base, top)
    box = box_distance((q[0], q[1], q[2] - 0.5 * (top + bottom)),
                       (0.5 * P.size[0], 0.5 * P.size[1], 0.5 * (top - bottom)))
    return max(box, bound)


def _bounds(P, _):
    """Without reading the image the largest value is taken as 1.0, as every 8 and 16 bit
    image's is; a float image with higher values pokes out of these bounds (they frame the
    camera; they are not used for the distance)."""
    c = P.center
    top = c[2] + P.offset + P.height * (getattr(P, "hf_info", None) or (0, 0, 1.0))[2]
    if P.outside == "clamp":
        return ((-UNBOUNDED, -UNBOUNDED, -UNBOUNDED), (UNBOUNDED, UNBOUNDED, top))
    hx, hy = 0.5 * P.size[0], 0.5 * P.size[1]
    return ((c[0] - hx, c[1] - hy, c[2] + P.offset - P.base), (c[0] + hx, c[1] + hy, top))


def _check(P):
    if P.source == "image" and not P.image:
        return ["source is image but no image file is set"]
    return []


declare(
    name="heightfield", label="Heightfield", category="Heightfield", role="primitive",
    doc="Terrain from a grid of heights: an image (8/16 bit PNG, TIFF, float EXR; its top row "
        "toward +Y) or a function (waves, noise, ridges). Surface z = center.z + offset + "
        "height·value, bilinear; solid below. The distance is a 1-Lipschitz bound (the vertical "
        "gap scaled by 1/√(1+L²), L the steepest slope nearby), so it combines with every node; "
        "`method` picks how camera rays find the surface (docs/heightfield.md).",
    exactness="bound",
    params=(
        Param("source", "enum", "noise", choices=SOURCES,
              doc="where the heights come from: `image`, or a function sampled on a grid"),
        Param("image", "path", "", doc="height image, relative to the scene file's folder"),
        Param("channel", "enum", "luminance", choices=CHANNELS,
              doc="which channel holds the heights (luminance: Rec. 709 weights of R, G, B)"),
        CENTER,
        Param("size", "vec3", (4.0, 4.0, 1.0), 1e-6, None,
              doc="full extent along X and Y (Z is not used: `height` scales the relief)",
              subtype="XYZ_LENGTH"),
        Param("height", "float", 1.0, 0.0, None, doc="world height of a value of 1.0",
              subtype="DISTANCE"),
        Param("offset", "float", 0.0, doc="height of a value of 0.0 above center.z", subtype="DISTANCE"),
        Param("base", "float", 0.1, 0.0, None,
              doc="open extent: the solid's floor lies this far below the zero level", subtype="DISTANCE"),
        Param("outside", "enum", "open", choices=("open", "clamp"),
              doc="past the extent: `open` nothing (a block with walls and a floor), `clamp` the "
                  "edge heights continue (an unbounded terrain)"),
        Param("method", "enum", "cone", choices=METHODS,
              doc="how camera rays find the surface: `sphere` plain sphere tracing on the bound; "
                  "`bisection` small steps then interval bisection; `cone` cone step mapping; "
                  "`relaxed_cone` relaxed cone stepping with a final bisection"),
        Param("frequency", "float", 3.0, 1e-3, 1024.0, doc="function sources: features across the extent"),
        Param("octaves", "int", 5, 1, 12, doc="function sources: layers, each twice the frequency"),
        Param("gain", "float", 0.5, 0.0, 1.0, doc="function sources: each octave's amplitude relative to the last"),
        Param("seed", "int", 0, 0, 1000000, doc="function sources: which random pattern (noise, ridges, wave phases)"),
        Param("resolution", "int", 128, 2, 4096, doc="function sources: grid points per side"),
        Param("step_texels", "float", 1.0, 0.01, 64.0,
              doc="bisection: length of the small steps, in grid spacings of horizontal travel"),
        Param("refine_steps", "int", 8, 0, 32, doc="bisection and cone methods: interval halvings at the hit"),
        Param("max_steps", "int", 512, 1, 100000,
              doc="most steps a method's search takes per ray (then sphere tracing goes on from there)"),
        Param("min_step", "float", 0.25, 1e-3, 64.0,
              doc="cone methods: the shortest step, in grid spacings along the ray (lets grazing "
                  "rays pass crests; a step into the solid is bisected)"),
        COLOR,
    ),
    distance=_distance, bounds=_bounds, check=_check,
    glsl="fHeightfield{Outside}({p} - {center}, {heights}, {reach}, {hf}, vec4({size}.xy, {height}, {offset}), {base})",
    glsl_trace="hfTrace{Method}({ro} - {center}, {rd}, "
               "hfSegment{Outside}({ro} - {center}, {rd}, {tmax}, {hf}, vec4({size}.xy, {height}, {offset}), {base}), "
               "{heights}, {cones}, {reach}, {hf}, vec4({size}.xy, {height}, {offset}), "
               "vec4({step_texels}, {refine_steps}, {max_steps}, {min_step}))",
    texture_param="image",
    samplers=("heights", "cones", "reach"),
    texture_uniforms=("hf",),
)
