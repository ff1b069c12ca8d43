"""The compiled code talks to the world only through dsl.runtime.Runtime,
and the toy runtime implements all of it."""
import re
from pathlib import Path

import dsl.compiler as compiler
from dsl.runtime import Runtime
from dsl.toyworld import ToyRuntime


def _protocol():
    return {n for n in vars(Runtime) if not n.startswith("_")} | set(Runtime.__annotations__)


def test_compiler_calls_only_the_protocol():
    src = Path(compiler.__file__).read_text()
    used = set(re.findall(r"\brt\.([a-z_]+)", src))
    assert used <= _protocol(), used - _protocol()
    assert {"sweep", "objects_of", "line_of_sight", "sees", "body_gap"} <= used


def test_toy_implements_the_protocol():
    for name in _protocol():
        assert hasattr(ToyRuntime, name) or name in ("width", "height"), name


def test_added_methods_are_documented():
    for name in ("objects_of", "line_of_sight"):
        doc = getattr(Runtime, name).__doc__
        assert doc and len(doc) > 40
