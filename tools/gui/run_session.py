"""One real Blender 4.3.2 window session under Xvfb, in the trixie chroot (tools/gui/chroot.sh).

    python tools/gui/run_session.py SCRIPT.py [--blend FILE] [--zip EXT.zip] [--name NAME]

Copies the extension zip and the script into the chroot, starts Xvfb, installs the zip as a user
would (`blender --command extension install-file -r user_default -e`), runs
`blender [FILE] --python SCRIPT` (the script drives the UI through tools/gui/gui_session.py),
then collects screenshots, Blender's log and the script's status.json into out/gui/NAME/ and
reports every Python traceback in the logs. Exit 0 only if the script finished without error
and the logs hold no traceback; 77 if this machine cannot run GUI sessions.

tests/gui_harness.py is the pytest-facing wrapper around run_session().
"""
import argparse
import dataclasses
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import uuid

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CHROOT_SH = os.path.join(HERE, "chroot.sh")
OUT_DIR = os.path.join(ROOT, "out", "gui")
CANNOT_RUN = 77
SUITE_BROKEN = 78  # chroot.sh: sid's Blender cannot be installed at present
SCREEN = "1280x800x24"


class GuiUnavailable(Exception):
    """This machine cannot run GUI sessions (not root, no debootstrap): a reason, not a bug."""


class SuiteUnavailable(Exception):
    """Debian unstable's Blender cannot be installed at present (the suite is mid-transition)."""


@dataclasses.dataclass
class SessionResult:
    ok: bool                 # script finished, Blender exited 0, no traceback in the logs
    returncode: int | None   # Blender's exit status (124: killed by the timeout)
    artefacts: str           # out/gui/NAME/
    screenshots: dict        # name -> host path of the PNG
    log: str                 # Blender's stdout+stderr
    install_log: str
    python_errors: list      # traceback blocks found in the logs
    data: dict               # what the script passed to gui_session.record()
    error: str | None        # the script's exception, or why the session failed
    timings: dict            # seconds: install, blender, total

    def summary(self):
        lines = [f"GUI session {'ok' if self.ok else 'FAILED'}: {self.artefacts}",
                 "timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in self.timings.items())]
        if self.error:
            lines.append(f"error: {self.error.strip()}")
        for e in self.python_errors:
            lines.append("python error in log:\n" + e)
        return "\n".join(lines)


_TRACEBACK = re.compile(r"^Traceback \(most recent call last\):\n(?:[ \t].*\n|\n)*.*$", re.M)


def python_errors(text):
    """Every Python traceback (with its exception line) in a Blender log."""
    return [m.group(0) for m in _TRACEBACK.finditer(text)]


def _chroot_env(suite):
    """The environment for chroot.sh: SDF_GUI_SUITE picks the Debian suite (None: trixie)."""
    return dict(os.environ, SDF_GUI_SUITE=suite) if suite else None


def ensure_chroot(suite=None):
    """The chroot's path on this machine; builds it the first time (about 2 minutes).
    suite: "sid" for the second Blender line (see chroot.sh), None for trixie's 4.3.2."""
    r = subprocess.run(["bash", CHROOT_SH, "ensure"], stdout=subprocess.PIPE, text=True,
                       env=_chroot_env(suite))
    if r.returncode == CANNOT_RUN:
        raise GuiUnavailable(r.stdout.strip())
    if r.returncode == SUITE_BROKEN:
        raise SuiteUnavailable(r.stdout.strip())
    if r.returncode != 0:
        raise RuntimeError(f"tools/gui/chroot.sh ensure failed (rc {r.returncode}): {r.stdout}")
    return r.stdout.strip().splitlines()[-1]


_built_zip = None


def build_zip():
    """`make build`'s zip, built once per process (fast when nothing changed)."""
    global _built_zip
    if _built_zip is None:
        py = os.path.join(ROOT, ".venv", "bin", "python")
        r = subprocess.run([py if os.path.exists(py) else sys.executable,
                            os.path.join(ROOT, "tools", "build_extension.py")],
                           cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"make build failed:\n{r.stdout}{r.stderr}")
        _built_zip = r.stdout.strip().splitlines()[-1]
    return _built_zip


def _read(path):
    try:
        with open(path, errors="replace") as f:
            return f.read()
    except FileNotFoundError:
        return ""


def _timings(path, total):
    marks = {}
    for line in _read(path).splitlines():
        t, _, rest = line.partition(" ")
        marks[rest.split()[0]] = float(t)
    out = {}
    if "start" in marks and "installed" in marks:
        out["install"] = marks["installed"] - marks.get("xvfb", marks["start"])
    if "installed" in marks and "blender" in marks:
        out["blender"] = marks["blender"] - marks["installed"]
    out["total"] = total
    return out


def run_session(script_text, blend=None, timeout=90, name="session", zip_path=None,
                files=None, screen=SCREEN, suite=None):
    """Run `script_text` in a real Blender window; see the module docstring.

    blend: a .blend (host path) to open; files: {name: host path} copied next to the script
    (the script finds them in gui_session.SESSION_DIR); timeout: seconds for Blender itself;
    suite: the chroot's Debian suite (None: trixie's Blender 4.3.2, "sid": unstable's 5.x).
    Raises GuiUnavailable when the machine cannot run it.
    """
    t0 = time.monotonic()
    chroot = ensure_chroot(suite)
    zip_path = zip_path or build_zip()
    inner = f"/tmp/sdf-gui-{name}-{uuid.uuid4().hex[:8]}"
    sess = chroot + inner
    os.makedirs(sess)
    art = os.path.join(OUT_DIR, name)
    try:
        shutil.copy(zip_path, os.path.join(sess, "ext.zip"))
        shutil.copy(os.path.join(HERE, "gui_session.py"), sess)
        shutil.copy(os.path.join(HERE, "session_inner.sh"), sess)
        with open(os.path.join(sess, "script.py"), "w") as f:
            f.write(script_text)
        with open(os.path.join(sess, "wrapper.py"), "w") as f:
            f.write(f"import sys\nsys.path.insert(0, {inner!r})\nimport gui_session\n"
                    f"gui_session._main({inner + '/script.py'!r})\n")
        for dst, src in (files or {}).items():
            shutil.copy(src, os.path.join(sess, dst))
        blend_arg = []
        if blend:
            shutil.copy(blend, os.path.join(sess, os.path.basename(blend)))
            blend_arg = [f"{inner}/{os.path.basename(blend)}"]

        cmd = ["bash", CHROOT_SH, "exec", "/bin/bash", f"{inner}/session_inner.sh", inner,
               str(int(timeout)), screen, *blend_arg]
        # Its own process group, so a timeout takes down chroot.sh, Xvfb and Blender together.
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True, env=_chroot_env(suite))
        try:
            outer_log, _ = proc.communicate(timeout=timeout + 150)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                outer_log, _ = proc.communicate(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                outer_log, _ = proc.communicate()
            outer_log += "\nrun_session: killed after the host-side timeout\n"
        rc_text = _read(os.path.join(sess, "timings.txt"))
        blender_rc = None
        for line in rc_text.splitlines():
            if line.split()[1:2] == ["blender"]:
                blender_rc = int(line.split()[2])

        if os.path.isdir(art):
            shutil.rmtree(art)
        os.makedirs(art)
        # a crash's backtrace, when there was one: Blender names it after the open file
        # (blender.crash.txt, scene.crash.txt for scene.blend)
        crashes = sorted(os.path.join("tmp", n) for n in os.listdir(os.path.join(sess, "tmp"))
                         if n.endswith(".crash.txt")) if os.path.isdir(os.path.join(sess, "tmp")) else []
        for f in ("blender.log", "install.log", "xvfb.log", "status.json", "timings.txt",
                  "script.py", *crashes):
            if os.path.exists(os.path.join(sess, f)):
                shutil.copy(os.path.join(sess, f), art)
        with open(os.path.join(art, "session.log"), "w") as f:
            f.write(outer_log)
        shots = {}
        if os.path.isdir(os.path.join(sess, "shots")):
            shutil.copytree(os.path.join(sess, "shots"), os.path.join(art, "shots"))
            for fn in sorted(os.listdir(os.path.join(art, "shots"))):
                shots[os.path.splitext(fn)[0]] = os.path.join(art, "shots", fn)
    finally:
        shutil.rmtree(sess, ignore_errors=True)

    log = _read(os.path.join(art, "blender.log"))
    install_log = _read(os.path.join(art, "install.log"))
    status = {}
    if os.path.exists(os.path.join(art, "status.json")):
        with open(os.path.join(art, "status.json")) as f:
            status = json.load(f)
    errors = python_errors(install_log) + python_errors(log)
    error = status.get("error")
    if error is None and status.get("ok") is not True:
        if blender_rc == 124:
            why = f"Blender was killed by the {timeout} s timeout"
        else:
            why = f"the session script did not finish (Blender exit status {blender_rc})"
        tail = "\n".join((outer_log + log).strip().splitlines()[-15:])
        error = f"{why}; logs in {art}/. Last lines:\n{tail}"
    ok = status.get("ok") is True and blender_rc == 0 and not errors
    return SessionResult(ok=ok, returncode=blender_rc, artefacts=art, screenshots=shots,
                         log=log, install_log=install_log, python_errors=errors,
                         data=status.get("data", {}), error=error,
                         timings=_timings(os.path.join(art, "timings.txt"),
                                          time.monotonic() - t0))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("script", help="Blender Python script (may use gui_session)")
    ap.add_argument("--blend", help=".blend file to open")
    ap.add_argument("--zip", help="extension zip (default: build it like `make build`)")
    ap.add_argument("--name", default="manual", help="artefacts go to out/gui/NAME/")
    ap.add_argument("--timeout", type=int, default=90, help="seconds for Blender")
    ap.add_argument("--suite", choices=("trixie", "sid"), help="the chroot (default trixie)")
    args = ap.parse_args(argv)
    with open(args.script) as f:
        text = f.read()
    try:
        r = run_session(text, blend=args.blend, timeout=args.timeout, name=args.name,
                        zip_path=args.zip, suite=args.suite)
    except (GuiUnavailable, SuiteUnavailable) as e:
        print(e)
        return CANNOT_RUN
    print(r.summary())
    return 0 if r.ok else 1


if __name__ == "__main__":
    sys.exit(main())
