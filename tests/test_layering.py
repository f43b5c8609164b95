"""The layering of docs/architecture.md, read from the source: every import statement of the
product code (module level or inside a function), resolved to the project module it names.

- sdf_nodes/ imports only the standard library and itself;
- glsl/ never imports addon/ or anything of Blender's; its stages import one way:
  scene <- heightfield <- render <- {export, mesh} <- service;
- nothing in the product imports numpy;
- no two project modules import each other, directly or around a longer loop.
"""
import ast
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("sdf_nodes", "glsl", "addon")
BLENDER = {"bpy", "bpy_extras", "gpu", "gpu_extras", "mathutils", "bmesh", "bl_math", "blf", "idprop"}
GLSL_THIRD_PARTY = {"moderngl", "glcontext", "OpenImageIO"}
# Each glsl stage may import the stages listed after it (and itself), nothing else of glsl/.
GLSL_STAGES = {
    "scene": set(),
    "heightfield": {"scene"},
    "render": {"scene", "heightfield"},
    "export": {"scene", "heightfield", "render"},
    "mesh": {"scene", "heightfield", "render"},
    "service": {"scene", "heightfield", "render", "export", "mesh"},
}


def modules():
    """{dotted module name: path} of every .py file of the product packages."""
    out = {}
    for pkg in PACKAGES:
        for d, _, files in os.walk(os.path.join(ROOT, pkg)):
            for f in files:
                if f.endswith(".py"):
                    rel = os.path.relpath(os.path.join(d, f), ROOT)[:-3].split(os.sep)
                    if rel[-1] == "__init__":
                        rel = rel[:-1]
                    out[".".join(rel)] = os.path.join(d, f)
    return out


def imports(name, path, known):
    """[(imported module, line)] for every import in the file: project modules by their dotted
    name (a `from X import y` naming a submodule y counts as importing X.y), others by their
    top-level name. glsl/_siblings.py imports sdf_nodes through importlib."""
    is_pkg = path.endswith("__init__.py")
    here = name.split(".") if is_pkg else name.split(".")[:-1]
    out = []
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((a.name, node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - (node.level - 1)] if node.level > 1 else here
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for a in node.names:
                sub = f"{target}.{a.name}"
                out.append((sub if sub in known else target, node.lineno))
    if name == "glsl._siblings":
        out.append(("sdf_nodes", 0))
    return out


def project_edges():
    known = modules()
    return known, {m: imports(m, p, known) for m, p in known.items()}


def top(module):
    return module.split(".")[0]


def test_sdf_nodes_imports_only_the_standard_library_and_itself():
    _, edges = project_edges()
    bad = [(m, t, line) for m, ts in edges.items() if top(m) == "sdf_nodes" for t, line in ts
           if top(t) != "sdf_nodes" and top(t) not in sys.stdlib_module_names]
    assert bad == []


def test_glsl_never_imports_the_addon_or_blender():
    _, edges = project_edges()
    bad = [(m, t, line) for m, ts in edges.items() if top(m) == "glsl" for t, line in ts
           if top(t) in BLENDER | {"addon", "numpy"}
           or top(t) not in sys.stdlib_module_names | GLSL_THIRD_PARTY | {"glsl", "sdf_nodes"}]
    assert bad == []


def test_glsl_stages_import_one_way():
    _, edges = project_edges()
    bad = []
    for m, ts in edges.items():
        parts = m.split(".")
        if parts[0] != "glsl" or len(parts) < 2 or parts[1] not in GLSL_STAGES:
            continue
        allowed = GLSL_STAGES[parts[1]] | {parts[1]}
        for t, line in ts:
            tp = t.split(".")
            if tp[0] == "glsl" and len(tp) > 1 and tp[1] in GLSL_STAGES and tp[1] not in allowed:
                bad.append((m, t, line))
    assert bad == []


def test_no_numpy_in_the_product():
    _, edges = project_edges()
    assert [(m, line) for m, ts in edges.items() for t, line in ts if top(t) == "numpy"] == []


def cycles(graph):
    """Every import loop among the graph's nodes ({node: [node]}), each as the list of modules
    around it (Tarjan's strongly connected components of more than one module, or one that
    imports itself)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_cycles():
    assert cycles({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == [["a", "b", "c"]]
    assert cycles({"a": ["b"], "b": [], "c": ["c"]}) == [["c"]]
    assert cycles({"a": ["b"], "b": []}) == []


def test_no_import_cycles():
    known, edges = project_edges()
    graph = {m: sorted({t for t, _ in ts if t in known and t != m}) for m, ts in edges.items()}
    # A package's __init__ that imports its own submodules is how packages gather their names;
    # the loop that matters is between modules, so edges into a package from its own
    # submodules are followed, but a package's edges to its submodules are not loops by
    # themselves.
    for m in graph:
        graph[m] = [t for t in graph[m] if not (t.startswith(m + ".") and m in known
                                                 and known[m].endswith("__init__.py"))]
    assert cycles(graph) == []


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_package_is_walked(pkg):
    known = modules()
    assert pkg in known and sum(m.startswith(pkg + ".") for m in known) >= 5
