"""Image files through OpenImageIO: PNG as sRGB (8 or 16 bit), EXR as linear float with
depth and normal channels, and reading images back (for tests and heightfields).

Pixels arrive bottom row first (OpenGL's and Blender's order) and files are written top row
first, so writers flip.
"""
from array import array

try:
    import OpenImageIO as oiio
except ImportError:  # reported when a file is actually written or read
    oiio = None


class ImageError(Exception):
    """One readable line about an image file."""


def _need_oiio():
    if oiio is None:
        raise ImageError("OpenImageIO is not installed (make setup installs it)")


def _buffer(width, height, channels, pixels):
    spec = oiio.ImageSpec(width, height, channels, "float")
    buf = oiio.ImageBuf(spec)
    if not buf.set_pixels(oiio.ROI(0, width, 0, height, 0, 1, 0, channels), pixels):
        raise ImageError(f"cannot fill a {width}x{height} image: {buf.geterror()}")
    return oiio.ImageBufAlgo.flip(buf)


def write_image(path, image, bits=8):
    """Write a renderer Image: .png as sRGB (or display values for debug views), .exr linear
    with Z and N channels. Returns the path."""
    _need_oiio()
    w, h = image.width, image.height
    lower = str(path).lower()
    color = _buffer(w, h, 4, image.color)
    if lower.endswith(".exr"):
        nd = _buffer(w, h, 4, image.normal_depth)
        depth = oiio.ImageBufAlgo.channels(nd, (3,), newchannelnames=("Z",))
        normal = oiio.ImageBufAlgo.channels(nd, (0, 1, 2), newchannelnames=("N.X", "N.Y", "N.Z"))
        out = oiio.ImageBufAlgo.channel_append(oiio.ImageBufAlgo.channel_append(color, depth), normal)
        out.specmod().attribute("oiio:ColorSpace", "Linear")
        fmt = "half" if bits == 16 else "float"
        ok = out.write(str(path), fmt)
    else:
        if image.colorspace == "linear":
            color = oiio.ImageBufAlgo.colorconvert(color, "linear", "sRGB")
        if bits not in (8, 16):
            raise ImageError(f"PNG bit depth must be 8 or 16, not {bits}")
        ok = color.write(str(path), "uint8" if bits == 8 else "uint16")
        out = color
    if not ok:
        raise ImageError(f"{path}: cannot write image ({out.geterror() or oiio.geterror()})")
    return path


def read_pixels(path, channels=None):
    """(width, height, nchannels, array('f')) of an image file, bottom row first, values as
    stored (no colour conversion)."""
    _need_oiio()
    buf = oiio.ImageBuf(str(path))
    if buf.has_error:
        raise ImageError(f"{path}: cannot read image ({buf.geterror().strip()})")
    spec = buf.spec()
    if spec.width <= 0 or spec.height <= 0:
        raise ImageError(f"{path}: the image is empty ({spec.width}x{spec.height})")
    buf = oiio.ImageBufAlgo.flip(buf)
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or buf.has_error:
        raise ImageError(f"{path}: cannot read pixels ({buf.geterror().strip()})")
    data = array("f")
    data.frombytes(memoryview(px).cast("B"))
    return spec.width, spec.height, spec.nchannels, data
