"""`python -m dsl`: check, format and measure policy programs from a shell.

    python -m dsl check PROGRAM --sensor goal:object [--template cat] [--feature tiles]
    python -m dsl format PROGRAM [--width 72]

PROGRAM is the program text, `@file` for a file's contents, or `-` for stdin.
Errors print one line on stderr and exit with status 2.
"""
from __future__ import annotations

import argparse
import sys

from dsl.errors import DslError
from dsl.signature import Signature
from dsl.syntax import parse, pretty
from dsl.typecheck import typecheck


def read_program(arg: str) -> tuple[str, str]:
    """The text of PROGRAM and where it came from (for error messages)."""
    if arg == "-":
        return sys.stdin.read(), "<stdin>"
    if arg.startswith("@"):
        path = arg[1:]
        try:
            with open(path, encoding="utf-8") as fh:
                return fh.read(), path
        except OSError as exc:
            raise DslError(f"cannot read program file: {exc.strerror}", origin=path) from None
    return arg, "program"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dsl", description="Check and format policy programs.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    check = sub.add_parser("check", help="parse and type-check; print the canonical text and size")
    check.add_argument("program", help="program text, @file, or - for stdin")
    check.add_argument("--sensor", action="append", default=[], metavar="NAME:TYPE",
                       help="a sensor of the game (repeatable), e.g. goal:object")
    check.add_argument("--template", action="append", default=[], metavar="NAME",
                       help="a template name for rundist (repeatable)")
    check.add_argument("--feature", action="append", default=[], choices=["tiles", "equipment"],
                       help="an optional construct family the game has (repeatable)")
    check.add_argument("--sketch", action="store_true", help="allow HOLE:type nodes")
    fmt = sub.add_parser("format", help="print the program pretty-printed")
    fmt.add_argument("program", help="program text, @file, or - for stdin")
    fmt.add_argument("--width", type=int, default=72, help="line width (default 72)")
    args = ap.parse_args(argv)
    try:
        text, origin = read_program(args.program)
        node = parse(text, origin=origin)
        if args.cmd == "format":
            print(pretty(node, width=args.width))
            return 0
        sig = Signature.from_strings(args.sensor, args.template, args.feature)
        typecheck(node, sig, allow_holes=args.sketch, source=text, origin=origin)
        print(node)
        print(f"size {node.size}", file=sys.stderr)
        return 0
    except DslError as err:
        print(f"error: {err.one_line()}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
