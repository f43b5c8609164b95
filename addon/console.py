"""What the user reads: failures they cannot act on (bugs in the add-on) go to the console, once
each; reports are one line."""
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


def one_line(text):
    """`text` (an exception's message, say) as one line, for an operator's report."""
    return " ".join(str(text).split())


def summary(what, messages):
    """One report line for several messages: the first, and how many more the console has."""
    more = f" (and {len(messages) - 1} more; see the console)" if len(messages) > 1 else ""
    return f"{what}: {one_line(messages[0])}{more}"
