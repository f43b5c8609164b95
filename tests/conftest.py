import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Render processes started by the suite (and the Blenders it runs) do not prepare the
# interpreter after each scene's compile: hundreds of scenes would each start a helper that
# compiles at the same time as the tests. The tests of it ask for it in their view messages.
os.environ.setdefault("SDF_RAYMARCH_INTERPRETER", "0")
# The Python that child processes (bpy scripts, the CLI, the demo job) run: the environment
# running the suite, so tools/versions.sh's suites try their own bpy; .venv's from elsewhere.
PYTHON = sys.executable if sys.prefix != sys.base_prefix else os.path.join(ROOT, ".venv", "bin", "python")


def glslang():
    return shutil.which("glslangValidator")


def validate_glsl(source, stage="frag", tmp_path=None, extra_args=()):
    """Run glslangValidator on source; return (ok, output)."""
    exe = glslang()
    if exe is None:
        pytest.skip("glslangValidator not installed (make setup installs glslang-tools)")
    import tempfile
    d = tmp_path or tempfile.mkdtemp()
    path = os.path.join(str(d), f"shader.{stage}")
    with open(path, "w") as f:
        f.write(source)
    r = subprocess.run([exe, *extra_args, path], capture_output=True, text=True)
    return r.returncode == 0, r.stdout + r.stderr


@pytest.fixture
def run_cli():
    def run(*args, stdin=None):
        r = subprocess.run([PYTHON if os.path.exists(PYTHON) else "python3", "-m", *args],
                           cwd=ROOT, capture_output=True, text=True, input=stdin)
        return r
    return run


@pytest.fixture(scope="session")
def renderer():
    """One EGL renderer for the session. Under CI a missing context is a failure, not a skip:
    llvmpipe is part of the machine the tests are promised."""
    from glsl.render.renderer import GLUnavailable, Renderer
    try:
        r = Renderer()
    except GLUnavailable as e:
        if os.environ.get("CI"):
            raise
        pytest.skip(str(e))
    yield r
    r.release()


# bpy before 5.0, run as a module in the test process, may crash when the process ends (status
# 139: Blender's static destructors free Python objects after the interpreter is gone), after
# every test passed and the summary is printed. The add-on's own exit is tested in
# tests/test_exit.py, in processes of their own, as a script runs it; what the test process
# itself keeps alive (fixtures, test modules' bpy data) is not the add-on's exit. So this
# process ends with pytest's status and without Blender's teardown: measured on bpy 4.2 with
# single files of tests/test_addon_*.py (4 of 14 ended with 139; the whole suite with 0).
_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    bpy = sys.modules.get("bpy")
    if bpy is None or "status" not in _EXIT or tuple(bpy.app.version) >= (5, 0, 0):
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT["status"])
