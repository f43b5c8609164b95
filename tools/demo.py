"""make demo: the main job on a fresh machine.

Builds the city demo as a Blender scene through the add-on (Add Demo Scene), renders it with
Blender's batch path (the bpy module, bpy.ops.render.render with the SDF Raymarch engine) to a
PNG, exports its GLSL (Shadertoy shader and HTML viewer, through the add-on's exporter), and
prints where they went.

    .venv/bin/python tools/demo.py [--demo city] [--out out/demo] [--size 960x540] [--samples 2]
"""
import argparse
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))  # blender_env loads the checkout as Blender does


def main(argv=None):
    ap = argparse.ArgumentParser(prog="make demo", description=__doc__.split("\n")[0])
    ap.add_argument("--demo", default="city")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "demo"))
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--samples", type=int, default=2)
    args = ap.parse_args(argv)
    w, h = (int(x) for x in args.size.lower().split("x"))
    os.makedirs(args.out, exist_ok=True)

    t0 = time.perf_counter()
    import bpy
    import blender_env
    blender_env.registered()
    scene = blender_env.fresh_file()
    result = bpy.ops.sdf.add_demo_scene(demo=args.demo)
    if result != {"FINISHED"}:
        print(f"error: could not add the demo scene {args.demo!r}", file=sys.stderr)
        return 1
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.sdf_raymarch.samples = args.samples
    scene.view_settings.view_transform = "Standard"  # the renderer's own sRGB, as the CLI writes
    scene.render.image_settings.file_format = "PNG"
    png = os.path.join(args.out, f"{args.demo}.png")
    scene.render.filepath = png
    print(f"rendering {args.demo} at {w}x{h} through Blender's render engine "
          f"({scene.render.engine}) ...", flush=True)
    try:
        bpy.ops.render.render(write_still=True)
    except RuntimeError as e:
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    blend = os.path.join(args.out, f"{args.demo}.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
    exports = {}
    for fmt, ext in (("shadertoy", ".shadertoy.glsl"), ("html", ".html"), ("snippet", ".snippet.glsl")):
        path = os.path.join(args.out, args.demo + ext)
        if bpy.ops.sdf.export_glsl(filepath=path, format=fmt) != {"FINISHED"}:
            print(f"error: the {fmt} export failed", file=sys.stderr)
            return 1
        exports[fmt] = path
    print(f"\ndone in {time.perf_counter() - t0:.0f} s")
    print(f"  image:          {os.path.relpath(png)}")
    print(f"  Blender file:   {os.path.relpath(blend)}")
    print(f"  Shadertoy GLSL: {os.path.relpath(exports['shadertoy'])}  (paste into an Image tab)")
    print(f"  WebGL viewer:   {os.path.relpath(exports['html'])}  (open in a browser, drag to orbit)")
    print(f"  GLSL snippet:   {os.path.relpath(exports['snippet'])}  (map() and mapMaterial())")
    return 0


if __name__ == "__main__":
    sys.exit(main())
