"""`make build`: the extension zip holds what Blender needs and nothing of the development tree."""
import os
import subprocess
import sys
import zipfile

import pytest

from conftest import ROOT

sys.path.insert(0, os.path.join(ROOT, "tools"))
import fetch_wheels  # noqa: E402


@pytest.fixture(scope="module")
def built_zip():
    pytest.importorskip("bpy", reason="the build uses Blender's extension tool from the bpy wheel")
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "build_extension.py")],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    path = r.stdout.strip().splitlines()[-1]
    assert os.path.isfile(path), r.stdout
    return path


@pytest.mark.slow
@pytest.mark.blender
def test_zip_contents(built_zip):
    with zipfile.ZipFile(built_zip) as z:
        names = set(z.namelist())
    from build_extension import zip_path
    assert built_zip == zip_path()
    assert {"blender_manifest.toml", "__init__.py", "addon/__init__.py"} <= names
    assert any(n.startswith("sdf_nodes/") and n.endswith(".py") for n in names)
    shader_files = {n for n in names if n.endswith((".glsl", ".html"))}
    on_disk = {os.path.relpath(os.path.join(d, f), ROOT).replace(os.sep, "/")
               for top in ("glsl", "addon") for d, _, fs in os.walk(os.path.join(ROOT, top))
               for f in fs if f.endswith((".glsl", ".html"))}
    assert shader_files == on_disk
    wheels = {n for n in names if n.startswith("wheels/")}
    assert wheels == set(fetch_wheels.manifest_wheels())
    for bad in ("tests/", "tools/", ".venv/", ".git", "build/", "out/", "Makefile"):
        assert not any(n.startswith(bad) for n in names), f"{bad} leaked into the zip"
    assert not any(n.endswith(".pyc") or "__pycache__" in n for n in names)


@pytest.mark.slow
@pytest.mark.blender
def test_zip_validates(built_zip):
    from build_extension import blender_ext
    r = subprocess.run([sys.executable, blender_ext(), "validate", built_zip],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_manifest_lock_and_wheels_agree():
    """No network: the manifest's list and the lock name the same files (wheels/ may be unfetched)."""
    wanted = fetch_wheels.manifest_wheels()
    assert wanted, "the manifest lists no wheels"
    assert fetch_wheels.lock_vs_manifest(wanted, fetch_wheels.read_lock()) == []
    for w in wanted:
        name, version, py, abi, plats = fetch_wheels.wheel_tags(os.path.basename(w))
        assert (name, version) in {("moderngl", "5.13.0"), ("glcontext", "3.1.0")}
        assert py in {"3.11", "3.13"} or (py == "3.14" and all("linux" in p for p in plats)), w  # Debian sid


def test_check_catches_disagreement(tmp_path):
    """--check fails loudly on a wheel missing from the lock, a bad hash and a stray file."""
    manifest = tmp_path / "blender_manifest.toml"
    manifest.write_text('wheels = ["./wheels/a-1.0-cp311-cp311-win_amd64.whl",'
                        ' "./wheels/b-1.0-cp311-cp311-win_amd64.whl"]\n')
    (tmp_path / "wheels").mkdir()
    (tmp_path / "wheels" / "a-1.0-cp311-cp311-win_amd64.whl").write_bytes(b"a")
    (tmp_path / "wheels" / "stray.whl").write_bytes(b"x")
    lock = tmp_path / "wheels.lock"
    lock.write_text("0" * 64 + "  a-1.0-cp311-cp311-win_amd64.whl\n")
    problems = "\n".join(fetch_wheels.check(str(tmp_path), str(manifest), str(lock)))
    assert "not in tools/wheels.lock: b-1.0" in problems
    assert "sha256 differs" in problems and "a-1.0" in problems
    assert "missing: wheels/b-1.0" in problems
    assert "not listed in the manifest: wheels/stray.whl" in problems
    with pytest.raises(fetch_wheels.Mismatch, match="--relock"):
        fetch_wheels.fetch(str(tmp_path), str(manifest), str(lock), log=lambda *_: None)
