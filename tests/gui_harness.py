"""Real-window Blender tests: the pytest side of tools/gui/run_session.py.

    from gui_harness import run_blender_session, read_png

    @pytest.mark.gui
    def test_something():
        r = run_blender_session('''
    import gui_session as g
    def steps():
        import bpy
        ...                       # drive the UI
        yield 1.0                 # give Blender time to draw
        g.screenshot("view")
        g.record("answer", 42)
    g.run(steps)
    ''')
        assert r.ok, r.summary()
        img = read_png(r.screenshots["view"])
        assert r.data["answer"] == 42

The script runs in Debian trixie's Blender 4.3.2 (Python 3.13) with the freshly built extension
installed as `bl_ext.user_default.sdf_raymarch`; see tools/gui/gui_session.py for what `g`
offers. Artefacts (screenshots, logs) stay in out/gui/<test name>/.

When the machine cannot run GUI sessions (not root, no debootstrap) the test is skipped, or
fails when the CI environment variable is set, since CI must not go green without them.
"""
import os
import re
import struct
import sys
import zlib

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools", "gui"))
import run_session as _rs  # noqa: E402

SessionResult = _rs.SessionResult
GuiUnavailable = _rs.GuiUnavailable
python_errors = _rs.python_errors


def _in_ci():
    return os.environ.get("CI", "").lower() not in ("", "0", "false", "no")


def require_gui(suite=None):
    """Skip (or, under CI, fail) unless GUI sessions can run; return the chroot's path."""
    try:
        return _rs.ensure_chroot(suite)
    except _rs.SuiteUnavailable as e:  # Debian unstable between versions: not ours to fix, said
        pytest.skip(str(e))
    except GuiUnavailable as e:
        if _in_ci():
            pytest.fail(f"{e} (CI is set, so this is a failure)", pytrace=False)
        pytest.skip(str(e))


def _test_name():
    current = os.environ.get("PYTEST_CURRENT_TEST", "session").split(" ")[0]
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", current.split("::", 1)[-1])[:80] or "session"


def run_blender_session(script_text, blend=None, timeout=90, name=None, files=None, suite=None):
    """Run script_text in a real Blender window; return a SessionResult.

    result.ok, .screenshots {name: png path}, .log (Blender's output), .python_errors,
    .data (gui_session.record values), .error, .timings, .artefacts, .summary().
    suite: None for trixie's Blender 4.3.2, "sid" for unstable's 5.x (tools/gui/chroot.sh).
    """
    require_gui(suite)
    return _rs.run_session(script_text, blend=blend, timeout=timeout,
                           name=name or _test_name(), files=files, suite=suite)


class Image:
    """An 8-bit PNG decoded with the standard library; rows top to bottom."""

    def __init__(self, width, height, channels, data):
        self.width, self.height, self.channels, self.data = width, height, channels, data

    @property
    def size(self):
        return self.width, self.height

    def pixel(self, x, y):
        i = (y * self.width + x) * self.channels
        return tuple(self.data[i:i + self.channels])

    def distinct_colours(self, step=1):
        """How many different pixel values (every `step`-th pixel in each direction)."""
        c, w = self.channels, self.width
        seen = set()
        for y in range(0, self.height, step):
            row = self.data[y * w * c:(y + 1) * w * c]
            if step == 1:
                seen.update(row[i:i + c] for i in range(0, len(row), c))
            else:
                seen.update(row[i:i + c] for i in range(0, len(row), c * step))
        return len(seen)


def read_png(path):
    """Decode the non-interlaced 8-bit grey/RGB/RGBA PNGs ImageMagick's `import` writes."""
    with open(path, "rb") as f:
        raw = f.read()
    if raw[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    pos, idat, ihdr, palette = 8, [], None, None
    while pos < len(raw):
        length, kind = struct.unpack(">I4s", raw[pos:pos + 8])
        body = raw[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"PLTE":
            palette = body
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    width, height, depth, ctype, _, _, interlace = ihdr
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[ctype]
    if depth != 8 or interlace:
        raise ValueError(f"{path}: only 8-bit non-interlaced PNGs are supported")
    data = zlib.decompress(b"".join(idat))
    stride = width * channels
    out = bytearray(height * stride)
    prev = bytearray(stride)
    bpp = channels
    p = 0
    for y in range(height):
        ftype = data[p]
        line = bytearray(data[p + 1:p + 1 + stride])
        p += 1 + stride
        if ftype == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif ftype == 2:
            line = bytearray((a + b) & 255 for a, b in zip(line, prev))
        elif ftype == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif ftype == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        out[y * stride:(y + 1) * stride] = line
        prev = line
    if ctype == 3:  # palette: expand to RGB so pixel() means the same for every file
        out = bytearray(b"".join(palette[i * 3:i * 3 + 3] for i in out))
        channels = 3
    return Image(width, height, channels, bytes(out))
