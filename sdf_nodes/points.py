"""Point files for `eval` and `probe`: a JSON list of [x, y, z]."""
import json
import math

from .errors import SceneError


def read_points(path):
    try:
        with open(path, encoding="utf-8") as f:
            pts = json.load(f)
    except OSError as e:
        raise SceneError(f"{path}: cannot read ({e.strerror})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise SceneError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(pts, list) or not all(
            isinstance(p, list) and len(p) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                        and math.isfinite(x) for x in p) for p in pts):
        raise SceneError(f"{path}: expected a JSON list of [x, y, z] points with finite numbers")
    return pts
