"""Write demos/facade.json: a building facade with a chamfered plinth, an arched door whose
archivolt is revolved from a profile, and a sign in extruded text.

The sign's letters are Blender's: a text object "SDF" in Blender's own font, read through the
add-on's Curve Object conversion (addon/node_tree/curves.py), so the file holds the outlines a
Curve Object node gives for that text. Run with the pinned bpy: `.venv/bin/python tools/make_facade.py`.
"""
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))

import blender_env  # noqa: E402

TEXT = "SDF"
TEXT_SIZE = 1.1


def text_polylines():
    import bpy
    blender_env.registered()
    blender_env.fresh_file()
    from sdf_raymarch.addon.node_tree import curves
    cu = bpy.data.curves.new("Sign", "FONT")
    cu.body, cu.size, cu.align_x, cu.align_y = TEXT, TEXT_SIZE, "CENTER", "CENTER"
    obj = bpy.data.objects.new("Sign", cu)
    bpy.context.scene.collection.objects.link(obj)
    value, problems = curves.object_polylines(obj)
    assert not problems, problems
    return value


def facade(letters):
    from sdf_nodes import Graph
    g = Graph()
    half_w, wall_h, wall_d = 5.0, 7.0, 0.4
    stone, plinth_c, trim, wood, gold = [0.74, 0.66, 0.56], [0.42, 0.40, 0.38], [0.86, 0.82, 0.74], \
        [0.34, 0.20, 0.11], [0.95, 0.70, 0.25]
    g.add("wall", "box", label="wall", center=[0.0, 0.0, wall_h / 2], half_size=[half_w, wall_d, wall_h / 2], color=stone)
    g.add("plinth", "box", label="plinth", center=[0.0, -0.15, 0.45], half_size=[half_w + 0.2, wall_d + 0.15, 0.45],
          color=plinth_c)
    g.add("base", "chamfer_union", label="chamfered plinth", a="wall", b="plinth", radius=0.18)
    # The doorway: a rectangle and a circle in one profile (a round-arched opening), extruded
    # through the wall (the extrusion's Z turned to the facade's Y).
    door_w, spring = 0.95, 2.4  # half width; height where the arch springs
    g.add("opening_rect", "rectangle", half_x=door_w, half_y=spring / 2)
    g.add("opening_circle", "circle", radius=door_w)
    g.add("opening_top", "profile_transform", shape="opening_circle", y=spring / 2)
    g.add("opening_profile", "union", label="round-arched opening", a="opening_rect", b="opening_top")
    g.add("opening_solid", "extrude", shape="opening_profile", half_height=1.0)
    g.add("opening_turned", "rotate", shape="opening_solid", rotation=[math.pi / 2, 0.0, 0.0])
    g.add("opening", "translate", shape="opening_turned", offset=[0.0, 0.0, spring / 2])
    g.add("walled", "subtraction", label="doorway", a="base", b="opening")
    # The archivolt: a moulding profile turned half a turn about the door's axis.
    g.add("moulding", "rounded_rectangle", label="moulding profile", half_x=0.16, half_y=0.12, radius=0.05, color=trim)
    g.add("arch_ring", "revolve", shape="moulding", offset=door_w + 0.16, angle=math.pi)
    g.add("arch_turned", "rotate", shape="arch_ring", rotation=[math.pi / 2, 0.0, 0.0])
    g.add("archivolt", "translate", label="archivolt", shape="arch_turned", offset=[0.0, -wall_d - 0.02, spring])
    g.add("with_arch", "union", a="walled", b="archivolt")
    # The door itself, set back in the opening.
    g.add("door_rect", "rectangle", half_x=door_w, half_y=spring / 2, color=wood)
    g.add("door_circle", "circle", radius=door_w, color=wood)
    g.add("door_top", "profile_transform", shape="door_circle", y=spring / 2)
    g.add("door_profile", "union", a="door_rect", b="door_top")
    g.add("door_solid", "extrude", shape="door_profile", half_height=0.05, rounding=0.02)
    g.add("door_turned", "rotate", shape="door_solid", rotation=[math.pi / 2, 0.0, 0.0])
    g.add("door", "translate", label="door", shape="door_turned", offset=[0.0, 0.1, spring / 2])
    g.add("with_door", "union", a="with_arch", b="door")
    # Two windows either side of the door: one cutter, mirrored across X.
    g.add("window_box", "box", center=[2.9, -0.5, 3.4], half_size=[0.7, 0.5, 1.0])
    g.add("windows", "mirror", shape="window_box", axes=[True, False, False])
    g.add("with_windows", "subtraction", a="with_door", b="windows")
    g.add("sill", "round_box", center=[2.9, -wall_d - 0.08, 2.32], half_size=[0.85, 0.12, 0.06], radius=0.02, color=trim)
    g.add("sills", "mirror", shape="sill", axes=[True, False, False])
    g.add("with_sills", "union", a="with_windows", b="sills")
    # The sign: Blender text "SDF" as a Curve Object profile, extruded out of the facade.
    g.add("board", "round_box", label="sign board", center=[0.0, -wall_d - 0.03, 4.9],
          half_size=[1.35, 0.05, 0.6], radius=0.03, color=[0.12, 0.16, 0.20])
    g.add("letters", "curve", label=f"text '{TEXT}'", polylines=letters, color=gold)
    g.add("letters_solid", "extrude", shape="letters", half_height=0.05, rounding=0.015)
    g.add("letters_turned", "rotate", shape="letters_solid", rotation=[math.pi / 2, 0.0, 0.0])
    g.add("sign_letters", "translate", label="sign", shape="letters_turned", offset=[0.0, -wall_d - 0.1, 4.9])
    g.add("sign", "union", a="board", b="sign_letters")
    g.add("building", "union", a="with_sills", b="sign")
    g.add("ground", "plane", color=[0.33, 0.34, 0.36])
    g.add("scene", "union", a="building", b="ground")
    g.output = "scene"
    g.sections["camera"] = {"location": [5.5, -15.0, 2.8], "look_at": [0.0, 0.0, 3.0], "lens": 38.0}
    g.sections["render"] = {"ao": True, "shadows": "soft"}
    return g


def main():
    letters = text_polylines()
    sys.path.insert(0, ROOT)
    g = facade(letters)
    g.check()
    g.save(os.path.join(ROOT, "demos", "facade.json"))
    print(f"demos/facade.json: {len(letters)} polylines, {sum(len(p['points']) for p in letters)} points")


if __name__ == "__main__":
    main()
