"""`python -m dsl`: check and format programs from a shell.

    python -m dsl check PROGRAM [--sensor goal:object ...] [--template Cat ...]
                                [--type action] [--binder object] [--effects] [--tiles] [--sketch]
    python -m dsl format PROGRAM [--width 72]

PROGRAM is the program text, `@file` for a file's contents, or `-` for stdin.
`check` prints the canonical (desugared) text on stdout and its size on
stderr. Errors print one line on stderr and exit with status 2.
"""
from __future__ import annotations

import argparse
import sys

from dsl.env import Env
from dsl.errors import DslError, not_utf8
from dsl.syntax import parse, pretty
from dsl.typecheck import check
from dsl.types import SENSOR_TYPES, Type, parse_type


def read_program(arg: str) -> tuple[str, str]:
    """The text of PROGRAM and where it came from (for error messages)."""
    if arg == "-":
        raw = getattr(sys.stdin, "buffer", None)     # bytes, so a stray byte is an error, not a U+DCxx
        if raw is None:                              # a text stream (a test's StringIO): already decoded
            return sys.stdin.read().removeprefix("\ufeff"), "<stdin>"
        return _decoded(raw.read(), "<stdin>"), "<stdin>"
    if arg.startswith("@"):
        path = arg[1:]
        try:
            with open(path, "rb") as fh:
                data = fh.read()
        except OSError as exc:
            raise DslError(f"cannot read program file: {exc.strerror}", origin=path) from None
        return _decoded(data, path), path
    return arg, "program"


BOM = b"\xef\xbb\xbf"


def _decoded(data: bytes, origin: str) -> str:
    """Program text from bytes: UTF-8, an editor's byte-order mark dropped
    (it is no program text); DslError naming the first bad byte otherwise."""
    bom = len(BOM) if data.startswith(BOM) else 0
    try:
        return data[bom:].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DslError(not_utf8(exc, bom), origin=origin) from None


def _type(text: str, what: str) -> Type:
    t = parse_type(text)
    if t is None:
        names = ", ".join(str(t) for t in SENSOR_TYPES + (Type.ACTION, Type.VOID))
        raise DslError(f"unknown type '{text}' in {what} (types: {names})", origin="arguments")
    return t


def env_from_args(sensors, templates, binders=(), effects=False, tiles=False, holes=False) -> Env:
    names = {}
    for k, spec in enumerate(sensors):
        name, sep, tname = spec.partition(":")
        if not sep or not name:
            raise DslError(f"--sensor wants NAME:TYPE, got '{spec}'", origin="arguments")
        if name in names:
            raise DslError(f"--sensor '{name}' given twice", origin="arguments")
        names[name] = (k, _type(tname, f"--sensor {spec}"))
    return Env(names=names, templates=tuple(templates),
               binders=tuple(_type(b, "--binder") for b in binders),
               effects=effects, tiles=tiles, holes=holes)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dsl", description="Check and format programs.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    chk = sub.add_parser("check", help="parse and type-check; print the canonical text and size")
    chk.add_argument("program", help="program text, @file, or - for stdin")
    chk.add_argument("--sensor", action="append", default=[], metavar="NAME:TYPE",
                     help="a sensor or let of the template (repeatable), e.g. goal:object")
    chk.add_argument("--template", action="append", default=[], metavar="NAME",
                     help="a template of the game, in index order (repeatable)")
    chk.add_argument("--type", default="action", metavar="TYPE",
                     help="the type the program must have (default action; 'any' for none)")
    chk.add_argument("--binder", action="append", default=[], metavar="TYPE",
                     help="a root binder #0, #1, ... (an onCollision handler: --binder object)")
    chk.add_argument("--effects", action="store_true", help="allow effects (a script, not a policy)")
    chk.add_argument("--tiles", action="store_true", help="the game has tiles")
    chk.add_argument("--sketch", action="store_true", help="allow HOLE:type nodes")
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
        env = env_from_args(args.sensor, args.template, args.binder, args.effects,
                            args.tiles, args.sketch)
        expected = None if args.type == "any" else _type(args.type, "--type")
        check(node, env, expected, source=text, origin=origin)
        print(node)
        print(f"size {node.size}", file=sys.stderr)
        return 0
    except DslError as err:
        print(f"error: {err.one_line()}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
