"""Reading YAML with errors that name the file and the path inside it.

`Field` wraps one YAML value and where it sits (`objects[2].shape`); every
accessor checks the value's shape and raises SpecError with a one-line
message such as ``chase.yaml: objects[2].shape: unknown shape 'cone'
(sphere, cylinder, capsule, cuboid)``.
"""
from __future__ import annotations

import builtins
import re
from collections.abc import Iterable
from typing import Any

import yaml

_MISSING = object()


class _Loader(yaml.SafeLoader):
    """YAML 1.2 booleans: only true/false (so `on: contact` keeps its key 'on',
    and `yes`, `no`, `off` stay strings)."""


_Loader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in rs if tag != "tag:yaml.org,2002:bool"]
    for ch, rs in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))


class SpecError(Exception):
    """A game spec that does not load: one line naming file, path and problem."""


MAX_SPEC_BYTES = 256 * 1024   # characters; the largest game is 6 kB
MAX_YAML_DEPTH = 40          # nested lists and mappings (the games use 6)


class _TooDeep(Exception):
    def __init__(self, mark):
        self.mark = mark


def _compose_node(self, parent, index):
    """PyYAML's composer recurses once per level: cap the depth before Python's stack."""
    depth = getattr(self, "_bg_depth", 0)
    if depth >= MAX_YAML_DEPTH:
        raise _TooDeep(self.peek_event().start_mark)
    self._bg_depth = depth + 1
    try:
        if self.check_event(yaml.AliasEvent):
            raise yaml.composer.ComposerError(
                None, None, "anchors and aliases (*name) are not supported in a game spec",
                self.peek_event().start_mark)
        return yaml.SafeLoader.compose_node(self, parent, index)
    finally:
        self._bg_depth = depth


_Loader.compose_node = _compose_node     # type: ignore[method-assign]


def _construct_mapping(self, node, deep=False):
    """A key given twice is an error (PyYAML keeps the last silently: a
    second `frames:` would quietly win)."""
    seen = set()
    for key_node, _value in node.value:
        # (a merge key `<<` is PyYAML's to flatten: an explicit key may override a merged one)
        if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"the key '{key}' is given twice",
                                                        key_node.start_mark)
            seen.add(key)
    return yaml.SafeLoader.construct_mapping(self, node, deep)


_Loader.construct_mapping = _construct_mapping     # type: ignore[method-assign]


def load_yaml(text: str, file: str) -> Any:
    if len(text) > MAX_SPEC_BYTES:
        raise SpecError(f"{file}: the spec is {len(text)} characters long; at most {MAX_SPEC_BYTES}")
    try:
        return yaml.load(text, Loader=_Loader)
    except _TooDeep as exc:
        m = exc.mark
        raise SpecError(f"{file}: line {m.line + 1}, column {m.column + 1}: "
                        f"nested more than {MAX_YAML_DEPTH} levels deep") from None
    except RecursionError:      # (a parser stage that still recurses)
        raise SpecError(f"{file}: nested too deep to read") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError(f"{file}: {where}not valid YAML: {problem}") from None


def _kind(v: Any) -> str:
    if v is None:
        return "nothing"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return f"the number {v}"
    if isinstance(v, str):
        return f"'{v}'" if len(v) < 40 else "a string"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "a mapping"
    return type(v).__name__


class Field:
    def __init__(self, value: Any, path: str, file: str):
        self.value = value
        self.path = path
        self.file = file

    # --- errors ------------------------------------------------------------
    def fail(self, message: str):
        where = f"{self.path}: " if self.path else ""
        raise SpecError(f"{self.file}: {where}{message}")

    def child(self, key: str | int, value: Any) -> Field:
        if isinstance(key, int):
            path = f"{self.path}[{key}]"
        else:
            path = f"{self.path}.{key}" if self.path else key
        return Field(value, path, self.file)

    # --- shapes ------------------------------------------------------------
    def mapping(self, allowed: Iterable[str] | None = None) -> dict:
        if not isinstance(self.value, dict):
            self.fail(f"expected a mapping, got {_kind(self.value)}")
        if allowed is not None:
            allowed = list(allowed)
            for k in self.value:
                if k not in allowed:
                    import difflib
                    close = difflib.get_close_matches(str(k), allowed, n=1)
                    hint = f" (did you mean '{close[0]}'?)" if close else ""
                    self.child(str(k), None).fail(f"unknown key{hint}; expected one of {', '.join(allowed)}")
        return self.value

    def has(self, key: str) -> bool:
        return isinstance(self.value, dict) and key in self.value

    def get(self, key: str, default: Any = _MISSING) -> Field:
        self.mapping()
        if key not in self.value:
            if default is _MISSING:
                self.fail(f"missing required key '{key}'")
            return self.child(key, default)
        return self.child(key, self.value[key])

    def items(self) -> list[tuple[str, Field]]:
        return [(str(k), self.child(str(k), v)) for k, v in self.mapping().items()]

    def list(self, min_len: int = 0) -> list[Field]:
        if not isinstance(self.value, list):
            self.fail(f"expected a list, got {_kind(self.value)}")
        if len(self.value) < min_len:
            self.fail(f"expected at least {min_len} item(s)")
        return [self.child(i, v) for i, v in enumerate(self.value)]

    def list_or_one(self) -> builtins.list[Field]:
        return self.list() if isinstance(self.value, list) else [self]

    # --- scalars -----------------------------------------------------------
    def str(self) -> str:
        if not isinstance(self.value, str) or not self.value:
            self.fail(f"expected a non-empty string, got {_kind(self.value)}")
        return self.value

    def name(self) -> builtins.str:
        s = self.str()
        if not s.isidentifier():
            self.fail(f"'{s}' is not a valid name (letters, digits and _, not starting with a digit)")
        return s

    def bool(self) -> bool:
        if not isinstance(self.value, bool):
            self.fail(f"expected true or false, got {_kind(self.value)}")
        return self.value

    def number(self, lo: float | None = None, hi: float | None = None, *, integer: builtins.bool = False,
               strict_lo: builtins.bool = False) -> float:
        v = self.value
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
            self.fail(f"expected {'an integer' if integer else 'a number'}, got {_kind(v)}")
        if lo is not None and (v < lo or (strict_lo and v == lo)):
            self.fail(f"must be {'>' if strict_lo else '>='} {lo}, got {v}")
        if hi is not None and v > hi:
            self.fail(f"must be <= {hi}, got {v}")
        return int(v) if integer else float(v)

    def integer(self, lo: int | None = None, hi: int | None = None) -> int:
        return int(self.number(lo, hi, integer=True))

    def choice(self, options: Iterable[builtins.str], what: builtins.str = "value") -> builtins.str:
        options = list(options)
        if not isinstance(self.value, str) or self.value not in options:
            shown = f"'{self.value}'" if isinstance(self.value, str) else _kind(self.value)
            self.fail(f"unknown {what} {shown} ({', '.join(options)})")
        return self.value

    def pair(self, lo: float | None = None) -> tuple[float, float]:
        items = self.list()
        if len(items) != 2:
            self.fail(f"expected a pair [a, b], got {len(items)} item(s)")
        return items[0].number(lo), items[1].number(lo)

    def span(self, lo: float | None = None, *, integer: builtins.bool = False) -> tuple[float, float]:
        """A number, or a range [min, max] (inclusive) to draw from."""
        if isinstance(self.value, list):
            a, b = self.pair(lo)
            if a > b:
                self.fail(f"range [{a}, {b}] has min above max")
            if integer and (a != int(a) or b != int(b)):
                self.fail("expected whole numbers")
            return a, b
        v = self.number(lo, integer=integer)
        return v, v
