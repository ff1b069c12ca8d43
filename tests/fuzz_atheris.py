"""A coverage-guided fuzz target (atheris, libFuzzer) for the DSL's parser,
type checker and compiler and for the spec loader: any exception but
dsl.DslError and beyond_grid.specio.SpecError is a finding.

    .venv/bin/python tests/fuzz_atheris.py -atheris_runs=20000      # bounded
    .venv/bin/python tests/fuzz_atheris.py -max_total_time=600 corpus/   # longer, keeping a corpus

tests/test_fuzz_atheris.py runs it for 2000 inputs when atheris is installed.
"""
from __future__ import annotations

import sys
from pathlib import Path

import atheris

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

with atheris.instrument_imports():
    from beyond_grid.spec import parse_spec
    from beyond_grid.specio import SpecError
    from dsl import DslError, check, compile_expr, parse
    from dsl.env import Env
    from dsl.types import Type

ROOT = Path(__file__).resolve().parents[1]
SPEC = (ROOT / "game_specs" / "mousecats.yaml").read_text()
ENV = Env(names={"cat": (0, Type.OBJECT), "n": (1, Type.BOOL), "d": (2, Type.FLOAT)},
          templates=("Mouse", "Cat"), binders=(), effects=False, tiles=False)


def one_input(data: bytes):
    fdp = atheris.FuzzedDataProvider(data)
    mode = fdp.ConsumeIntInRange(0, 2)
    if mode == 0:                       # a program: parse, check, compile
        text = fdp.ConsumeUnicodeNoSurrogates(fdp.remaining_bytes())
        try:
            node = parse(text, origin="fuzz")
            check(node, ENV, expected=Type.ACTION)
            compile_expr(node, ENV)
        except DslError as err:
            assert "\n" not in err.one_line()
    elif mode == 1:                     # a whole spec text
        text = fdp.ConsumeUnicodeNoSurrogates(fdp.remaining_bytes())
        try:
            parse_spec(text, "fuzz.yaml")
        except SpecError as err:
            assert "\n" not in str(err)
    else:                               # MouseCats with a slice replaced
        i = fdp.ConsumeIntInRange(0, len(SPEC))
        j = fdp.ConsumeIntInRange(i, min(len(SPEC), i + 64))
        text = SPEC[:i] + fdp.ConsumeUnicodeNoSurrogates(fdp.remaining_bytes()) + SPEC[j:]
        try:
            parse_spec(text, "fuzz.yaml")
        except SpecError as err:
            assert "\n" not in str(err)


def main():
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
