"""`make build`: build/sdf_raymarch-<version>.zip with Blender's own extension tool, then validate it.

Blender's `blender_ext.py` (the code behind `blender --command extension build`) is plain Python
shipped inside the bpy wheel, so the zip is built exactly as Blender would build it, without
starting Blender. Prints the zip's path as its last line.
"""
import importlib.util
import os
import subprocess
import sys
import tomllib
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import fetch_wheels  # noqa: E402  (a sibling script, not a package)


def blender_ext():
    """Path of blender_ext.py in the installed bpy wheel, found without importing bpy."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        sys.exit("build_extension: bpy is not installed in this Python (run `make setup`)")
    bpy_dir = list(spec.submodule_search_locations)[0]
    found = []
    for version_dir in sorted(os.listdir(bpy_dir)):
        p = os.path.join(bpy_dir, version_dir, "scripts", "addons_core", "bl_pkg", "cli",
                         "blender_ext.py")
        if os.path.exists(p):
            found.append(p)
    if len(found) != 1:
        sys.exit(f"build_extension: expected one blender_ext.py under {bpy_dir}, found {found}")
    return found[0]


def zip_path(root=ROOT):
    with open(os.path.join(root, "blender_manifest.toml"), "rb") as f:
        m = tomllib.load(f)
    return os.path.join(root, "build", f"{m['id']}-{m['version']}.zip")


def run(cmd):
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    out = r.stdout + r.stderr
    # Belt and braces: a FATAL_ERROR line counts as failure even if a future blender_ext exits 0.
    if r.returncode != 0 or "FATAL_ERROR" in out:
        sys.exit(f"build_extension: {' '.join(os.path.basename(c) for c in cmd[1:3])} failed:\n{out}")
    return out


def main():
    if fetch_wheels.main([]) != 0:
        return 1
    tool = blender_ext()
    out_zip = zip_path()
    os.makedirs(os.path.dirname(out_zip), exist_ok=True)
    if os.path.exists(out_zip):
        os.remove(out_zip)
    run([sys.executable, tool, "build", "--source-dir", ROOT, "--output-dir",
         os.path.dirname(out_zip)])
    run([sys.executable, tool, "validate", out_zip])
    # A wheel missing from the zip would only show up as an ImportError inside a user's Blender,
    # so the zip itself is checked against the manifest's list.
    with zipfile.ZipFile(out_zip) as z:
        names = set(z.namelist())
    missing = [w for w in fetch_wheels.manifest_wheels() if w not in names]
    if missing:
        sys.exit(f"build_extension: {out_zip} lacks wheels the manifest lists: {missing}")
    print(f"build_extension: built and validated {os.path.relpath(out_zip, ROOT)} "
          f"({os.path.getsize(out_zip) // 1024} KiB, {len(names)} files)")
    print(out_zip)
    return 0


if __name__ == "__main__":
    sys.exit(main())
