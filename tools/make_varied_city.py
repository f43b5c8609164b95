"""Writes demos/fields/varied_city.json: a building repeated on a grid, its wall colour and rooftop
tower height from the Cell node's random value per copy. Run from the checkout:
    PYTHONPATH=. .venv/bin/python tools/make_varied_city.py
"""
from sdf_nodes import Graph
from sdf_nodes.graph import Link
g = Graph()
g.add("cell", "cell", label="this block's cell", seed=7)
g.add("tower_h", "map_range", label="tower half height 1..8 m", value=Link("cell", "random"), to_min=1.0, to_max=8.0)
g.add("tower_z", "math", label="on the roof (12.3 m)", operation="add", a=Link("tower_h"), b=12.3)
g.add("tower_c", "combine_xyz", x=0.0, y=0.0, z=Link("tower_z"))
g.add("tower_s", "combine_xyz", x=3.0, y=2.5, z=Link("tower_h"))
g.add("wall", "mix", label="brick .. stone by the cell", data_type="color", factor=Link("cell", "random"),
      a_color=[0.62, 0.33, 0.25], b_color=[0.8, 0.75, 0.62])
g.add("house", "building", center=[0.0, 0.0, 0.0], width=10.0, depth=8.0, storeys=4, windows_x=3, windows_y=2,
      color=Link("wall", "result_color"))
g.add("tower", "box", label="a rooftop tower, its height per cell", center=Link("tower_c"),
      half_size=Link("tower_s"), color=Link("wall", "result_color"))
g.add("block", "union", a="house", b="tower")
g.add("city", "repeat", label="16 m grid", shape="block", period=[16.0, 16.0, 0.0])
g.add("ground", "plane", label="streets", color=[0.16, 0.16, 0.17])
g.output = g.add("scene", "union", a="city", b="ground")
g.sections["camera"] = dict(location=[-60.0, -80.0, 55.0], look_at=[10.0, 10.0, 5.0], lens=35.0)
g.sections["render"] = dict(ao=True, shadows="soft", max_distance=300.0, max_steps=384, sun_direction=[0.55, -0.35, 0.62])
assert not g.validate(), g.validate()
with open("demos/fields/varied_city.json", "w", encoding="utf-8") as f:
    f.write(g.dumps())
