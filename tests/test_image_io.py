"""Image output through OpenImageIO: sRGB PNGs (8/16 bit), linear EXRs with Z and N."""
from array import array

import pytest

from glsl.render import image_io
from glsl.render.renderer import Image



def flat_image(w, h, rgb, depth=3.0, normal=(0.0, 0.0, 1.0), colorspace="linear"):
    color = array("f", list(rgb) + [1.0]) * (w * h)
    nd = array("f", list(normal) + [depth]) * (w * h)
    stats = array("f", [1.0, 1.0, 1.0, 1.0]) * (w * h)
    return Image(w, h, color, nd, stats, colorspace)


def test_png_is_srgb_encoded(tmp_path):
    img = flat_image(4, 2, (0.5, 0.0, 1.0))
    image_io.write_image(tmp_path / "a.png", img)
    w, h, n, px = image_io.read_pixels(tmp_path / "a.png")
    assert (w, h, n) == (4, 2, 4)
    # linear 0.5 is sRGB 0.7354 -> 188 of 255
    assert round(px[0] * 255) == 188 and px[1] == 0.0 and px[2] == 1.0


def test_png_16_bit_and_display_views_unencoded(tmp_path):
    img = flat_image(2, 2, (0.5, 0.25, 0.0), colorspace="display")
    image_io.write_image(tmp_path / "d.png", img, bits=16)
    import OpenImageIO as oiio
    spec = oiio.ImageBuf(str(tmp_path / "d.png")).spec()
    assert spec.format == oiio.UINT16
    _, _, _, px = image_io.read_pixels(tmp_path / "d.png")
    assert px[0] == pytest.approx(0.5, abs=1 / 65535) and px[1] == pytest.approx(0.25, abs=1 / 65535)


def test_rows_are_flipped_to_top_first(tmp_path):
    img = flat_image(1, 2, (0.0, 0.0, 0.0))
    img.color[0:4] = array("f", [1.0, 1.0, 1.0, 1.0])  # bottom row white
    image_io.write_image(tmp_path / "f.png", img)
    import OpenImageIO as oiio
    raw = oiio.ImageBuf(str(tmp_path / "f.png")).get_pixels(oiio.FLOAT)
    assert float(raw[0][0][0]) == 0.0 and float(raw[1][0][0]) == 1.0  # file row 0 is the top


def test_exr_is_linear_float_with_depth_and_normal(tmp_path):
    img = flat_image(3, 2, (2.5, 0.5, 0.1), depth=7.25, normal=(0.0, 0.6, 0.8))
    image_io.write_image(tmp_path / "a.exr", img)
    import OpenImageIO as oiio
    spec = oiio.ImageBuf(str(tmp_path / "a.exr")).spec()
    assert list(spec.channelnames) == ["R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"]
    assert spec.format == oiio.FLOAT
    _, _, n, px = image_io.read_pixels(tmp_path / "a.exr")
    assert n == 8
    assert tuple(px[0:8]) == pytest.approx((2.5, 0.5, 0.1, 1.0, 7.25, 0.0, 0.6, 0.8))


def test_unreadable_images_are_one_line_errors(tmp_path):
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 10)
    (tmp_path / "empty.png").write_bytes(b"")
    for name in ("broken.png", "empty.png", "missing.png"):
        with pytest.raises(image_io.ImageError) as e:
            image_io.read_pixels(tmp_path / name)
        assert "\n" not in str(e.value) and name in str(e.value)


@pytest.mark.gpu
def test_cli_render_png_and_exr(tmp_path, run_cli):
    from sdf_nodes import Graph
    g = Graph()
    g.output = g.add("s", "sphere", radius=1.0)
    g.save(tmp_path / "s.json")
    r = run_cli("glsl", "render", str(tmp_path / "s.json"), "-o", str(tmp_path / "s.png"), "--size", "48x32",
                "--samples", "2")
    assert r.returncode == 0, r.stderr
    assert image_io.read_pixels(tmp_path / "s.png")[:2] == (48, 32)
    r = run_cli("glsl", "render", str(tmp_path / "s.json"), "-o", str(tmp_path / "s.exr"), "--size", "16x16",
                "--view", "depth")
    assert r.returncode == 0, r.stderr
    r = run_cli("glsl", "render", str(tmp_path / "s.json"), "-o", str(tmp_path / "s.jpg"))
    assert r.returncode == 1 and ".png or .exr" in r.stderr
    r = run_cli("glsl", "render", str(tmp_path / "s.json"), "-o", str(tmp_path / "s.png"), "--size", "0x3")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    r = run_cli("glsl", "render", str(tmp_path / "s.json"), "-o", str(tmp_path / "nodir" / "s.png"), "--size", "8x8")
    assert r.returncode == 1 and "cannot write" in r.stderr and len(r.stderr.strip().split("\n")) == 1


@pytest.mark.gpu
def test_cli_probe_matches_eval(tmp_path, run_cli):
    import json
    from sdf_nodes import Graph
    g = Graph()
    g.add("b", "box", half_size=[1, 0.5, 0.25])
    g.output = g.add("r", "rotate", shape="b", rotation=[0.3, 0.2, 0.1])
    g.save(tmp_path / "s.json")
    pts = [[0.1 * i, -0.05 * i, 0.2] for i in range(20)]
    (tmp_path / "p.json").write_text(json.dumps(pts))
    a = run_cli("glsl", "probe", str(tmp_path / "s.json"), "--points", str(tmp_path / "p.json"))
    b = run_cli("sdf_nodes", "eval", str(tmp_path / "s.json"), "--points", str(tmp_path / "p.json"))
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert json.loads(a.stdout) == pytest.approx(json.loads(b.stdout), abs=2e-4)
