"""A session script for tools/gui/run_session.py: the city demo as a user opens it, with the node
editor beside the 3D viewport, for the README's screenshot (docs/images/node-editor.png).

    python tools/gui/run_session.py tools/gui/node_editor_shot.py --name node-editor

The 3D viewport is split in two, the top half becomes an SDF node editor, Add > SDF Demo
Scenes > City runs from the viewport's own Add menu (so the editor shows the new tree, framed),
and the viewport looks through the demo's camera in Rendered shading. status.json records the
node editor's view of the tree (which nodes are inside the visible region) so a test can check
the framing.
"""
import gui_session as g

WAIT_SECONDS = 40  # the city's first full frame on llvmpipe takes a while (tests set 0)


def region_of(area):
    return next(r for r in area.regions if r.type == "WINDOW")


def steps():
    import bpy
    window = bpy.context.window_manager.windows[0]
    screen = window.screen
    scene = window.scene
    for obj in list(scene.objects):  # the startup cube, camera and light
        bpy.data.objects.remove(obj)
    view3d = g.area("VIEW_3D")
    with bpy.context.temp_override(window=window, area=view3d, region=region_of(view3d)):
        bpy.ops.screen.area_split(direction="HORIZONTAL", factor=0.45)
    yield 0.5
    left = max((a for a in screen.areas if a.type == "VIEW_3D"), key=lambda a: a.y)  # the top one
    left.type = "NODE_EDITOR"
    left.ui_type = "SdfSceneTree"
    left.spaces.active.show_region_ui = False  # the sidebar would cover half the tree
    view3d = next(a for a in screen.areas if a.type == "VIEW_3D")
    yield 0.5
    with bpy.context.temp_override(window=window, area=view3d, region=region_of(view3d)):
        bpy.ops.sdf.add_demo_scene(demo="city")
    space = view3d.spaces.active
    space.shading.type = "RENDERED"
    space.region_3d.view_perspective = "CAMERA"
    with bpy.context.temp_override(window=window, area=view3d, region=region_of(view3d)):
        bpy.ops.view3d.view_center_camera()
    yield 2.0
    editor = left.spaces.active
    region = region_of(left)
    tree = editor.node_tree
    g.record("editor_tree", tree.name if tree else None)
    # Where each node lands in the editor's region, in pixels: view2d maps the tree's
    # coordinates to the region's.
    # Where each node's top-left corner lands in the editor's region, in pixels (view2d maps
    # the tree's coordinates to the region's).
    corners = [region.view2d.view_to_region(n.location.x, n.location.y, clip=False) for n in tree.nodes]
    g.record("node_corners", [list(c) for c in corners])
    g.record("editor_region", [region.width, region.height])
    g.record("collapsed", sorted(n.name for n in tree.nodes if n.hide))
    g.record("selected", sorted(n.name for n in tree.nodes if n.select))
    for _ in range(WAIT_SECONDS):
        yield 1.0
    g.screenshot("node-editor")


g.run(steps)
