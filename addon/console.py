"""Failures the user cannot act on (bugs in the add-on) go to the console, once each."""
import sys
import traceback

_logged = set()


def log_once(what):
    """Print the exception being handled, the first time this failure is seen."""
    etype, value, _ = sys.exc_info()
    key = (what, etype, str(value))
    if key in _logged:
        return
    _logged.add(key)
    print(f"SDF Raymarch: error in {what} (shown once):", file=sys.stderr)
    traceback.print_exc()


def reset():
    _logged.clear()
