"""Which SDF trees use which as groups: plain walks over the trees' Group nodes. The change
events (events.py) and the Group node (groups.py) both need them, so they live below both."""
import bpy

from .. import ids


def group_trees(tree):
    """The SDF trees that `tree`'s Group nodes instance directly, without repeats, in node order."""
    out = []
    for n in tree.nodes:
        if n.bl_idname == ids.GROUP and n.node_tree is not None and n.node_tree not in out:
            out.append(n.node_tree)
    return out


def uses_tree(tree, target):
    """Whether `tree` is `target` or instances it through any depth of groups."""
    stack, seen = [tree], set()
    while stack:
        t = stack.pop()
        if t == target:
            return True
        if t.as_pointer() in seen:
            continue
        seen.add(t.as_pointer())
        stack.extend(group_trees(t))
    return False


def users_of(tree):
    """The other SDF trees that use `tree` as a group at any depth."""
    return [t for t in bpy.data.node_groups
            if t.bl_idname == ids.TREE and t != tree and any(uses_tree(g, tree) for g in group_trees(t))]
