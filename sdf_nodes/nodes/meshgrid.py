"""The mesh grid node: a mesh's signed distance, sampled into a grid (sdf_nodes/mesh_grid.py).

The grid lies in the mesh's local space; the Blender Mesh Object node puts a Transform above
it with the object's world transform, so moving, rotating or scaling the object changes
uniforms only and never resamples. Inside the grid's box the distance is the trilinear value
(exact at grid points up to float32, within a voxel's interpolation error between them);
outside it a bound (the box's distance plus the boundary's smallest value). The GLSL twin is
glsl/scene/meshgrid.glsl; the GPU sampler that makes grids from triangles is glsl/meshfield/.
"""
from .. import mesh_grid
from ..catalog import COLOR, Param, declare


def _distance(p, P):
    grid = getattr(P, "mesh_grid", None)
    if grid is None:
        raise RuntimeError("a mesh grid node needs its grid: sdf_nodes.mesh_grid.attach(P, graph, node_id)")
    return grid.distance(p)


def _bounds(P, _):
    box = mesh_grid.box_for(P, getattr(P, "base_dir", None))
    if box is None:  # no readable file: validation names it; an empty box frames nothing
        return ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    return box


def _check(P):
    return [] if P.grid else ["no mesh grid file is set"]


declare(
    name="mesh_grid", label="Mesh Grid", category="Mesh", role="primitive",
    doc="A mesh's signed distance sampled into a 3D grid (a .sdfgrid file, docs/mesh-object.md), "
        "in the mesh's local space: trilinear inside the grid's box, a bound outside it. The "
        "Blender Mesh Object node makes it from an object and puts it where the object is.",
    exactness="bound",
    params=(
        Param("grid", "path", "", doc="the .sdfgrid file, relative to the scene file's folder"),
        COLOR,
    ),
    distance=_distance, bounds=_bounds, check=_check,
    glsl="fMeshGrid({p}, {grid}, {mg_lo}, {mg_hi})",
    texture_param="grid",
    samplers=("grid",),
    sampler_type="sampler3D",
    texture_uniforms=("mg_lo", "mg_hi"),
    attach=mesh_grid.attach,
    file_message=mesh_grid.file_message,
)
