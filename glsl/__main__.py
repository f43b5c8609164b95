"""python -m glsl {compile,...}: scene files to GLSL, images and exports.

Every failure is one readable line on stderr and a non-zero exit, never a traceback."""
import argparse
import sys

from ._siblings import sdf_nodes
from . import codegen
from .cli_common import CliError, fail, load_scene


def cmd_compile(args):
    graph = load_scene(args.scene)
    compiled = codegen.generate(graph, params=args.params)
    write_text(args.output, compiled.source)


def write_text(path, text):
    if not path or path == "-":
        sys.stdout.write(text)
        return
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as e:
        raise CliError(f"{path}: cannot write ({e.strerror})") from None


COMMANDS = {}


def build_parser():
    ap = argparse.ArgumentParser(prog="python -m glsl", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("compile", help="print the generated GLSL of a scene")
    c.add_argument("scene")
    c.add_argument("-o", "--output", help="write to FILE instead of standard output")
    c.add_argument("--params", choices=("block", "uniforms", "constants"), default="uniforms",
                   help="parameters as a uniform block, named uniforms (default) or folded constants")
    COMMANDS["compile"] = cmd_compile
    return ap, sub


def main(argv=None):
    ap, _ = build_parser()
    args = ap.parse_args(argv)
    try:
        COMMANDS[args.cmd](args)
        return 0
    except (sdf_nodes.SceneError, CliError) as err:
        return fail(err)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
