"""Which branch acted: an instrumented compile of a program, for traces and
replays (never on the search's path: `dsl.compiler.compile_expr` is
untouched, and this variant is built only when someone traces).

    probe = Probe(node, env)            # or probe_for(node, env): cached
    action = probe(rt, me)              # the program's value, exactly
    probe.record()                      # {"branches": [[offset, taken], ...],
                                        #  "sensors": {name: value, ...},
                                        #  "compared": [[offset, a, b], ...]}

Every `if` is named by where its `(` stands in the canonical one-line text
(`to_text`), so a record means the same thing to anyone holding the
program's text; `taken` is true when the condition held (the first branch
ran), false when the else branch ran (or nothing: no else is PASS).
`sensors` holds each sensor and `let` the call read, with its value
(objects as ids, vectors as [x, y], non-finite floats as "nan", "inf",
"-inf"). `compared` holds, for each evaluated `if` whose condition is
`(< a b)`, the two sides' values: why the branch went the way it did.
The generated code is the compiler's own with pass-through wrappers (a
condition's truth, the sides of a `<` and a storage read are computed in
the same order and returned unchanged), so a probed program computes what
the plain one does.

`layout(node, width)` is `pretty` with the place of every node in the text.
"""
from __future__ import annotations

import math

from dsl.compiler import HELPERS, ScalarGen
from dsl.env import Env
from dsl.errors import DslError
from dsl.syntax import Node, parse, to_text
from dsl.typecheck import analyse
from dsl.types import Type

Path = tuple[int, ...]


def layout(node: Node, width: int = 72) -> tuple[str, dict[Path, tuple[int, int]]]:
    """`(pretty(node, width), spans)`: spans maps each node's path (child
    indices from the root) to its [start, end) in the text. With a width no
    program reaches, the text is `to_text(node)`: canonical offsets."""
    parts: list[str] = []
    spans: dict[Path, tuple[int, int]] = {}
    at = 0

    def emit(s: str) -> None:
        nonlocal at
        parts.append(s)
        at += len(s)

    def flat(n: Node, path: Path, start: int) -> int:
        """Spans of n laid out on one line from start; returns its end."""
        if not n.args:
            end = start + len(to_text(n))
        else:
            p = start + 1 + len(n.op)
            for k, a in enumerate(n.args):
                p = flat(a, path + (k,), p + 1)
            end = p + 1
        spans[path] = (start, end)
        return end

    def block(n: Node, path: Path, indent: int) -> None:
        text = to_text(n)
        if not n.args or indent + len(text) <= width:
            flat(n, path, at)
            emit(text)
            return
        start = at
        col = indent + len(n.op) + 2
        emit("(" + n.op + " ")
        for k, a in enumerate(n.args):
            if k:
                emit("\n" + " " * col)
            block(a, path + (k,), col)
        emit(")")
        spans[path] = (start, at)

    block(node, (), 0)
    return "".join(parts), spans


def paths(node: Node) -> dict[int, Path]:
    """id(n) -> n's path, for every node object of the tree (a tree that
    shares one node object between two places needs `fresh` first)."""
    out: dict[int, Path] = {}
    stack: list[tuple[Node, Path]] = [(node, ())]
    while stack:
        n, p = stack.pop()
        out[id(n)] = p
        stack.extend((a, p + (k,)) for k, a in enumerate(n.args))
    return out


def fresh(node: Node) -> Node:
    """The same tree with one node object per place (parsed from its
    canonical text)."""
    return parse(to_text(node))


def if_paths(node: Node) -> list[Path]:
    """The paths of the tree's `if` forms, in reading order."""
    found = []
    stack: list[tuple[Node, Path]] = [(node, ())]
    while stack:
        n, p = stack.pop()
        if n.op == "if" and n.args:
            found.append(p)
        stack.extend(reversed([(a, p + (k,)) for k, a in enumerate(n.args)]))
    return found


class _ProbeGen(ScalarGen):
    """The compiler's code generator, with each `if`'s condition and each
    storage read passed through a recorder."""

    def __init__(self, res, sites: dict[int, int]):
        super().__init__(res)
        self.sites = sites          # id(if node) -> its canonical offset

    def expr(self, node: Node, bs: tuple, vec: int | None = None) -> str:
        if vec is None or not self.depends(node, vec):
            kind, data, _t = self.kind(node, bs)
            if kind == "load":
                return f"_read({self.const(node.op)}, rt.load(me, {data}))"
        return super().expr(node, bs, vec)

    def if_(self, node: Node, r, bs: tuple) -> str:
        args = node.args
        site = self.sites.get(id(node))
        c = args[0]
        kind, data, _t = self.kind(c, bs)
        if site is not None and kind == "rule" and data.op == "LESS":
            # (< a b): a, b evaluated in order, then compared, as the compiler's ({a} < {b})
            cond = f"_less({site}, {self.expr(c.args[0], bs)}, {self.expr(c.args[1], bs)})"
        else:
            cond = self.expr(c, bs)
            if site is not None:
                cond = f"_if({site}, {cond})"
        action = r.op == "IF_U"

        def branch(k):
            if k >= len(args):
                return "PASS" if action else "None"
            src = self.expr(args[k], bs)
            if action and self.kind(args[k], bs)[2] is not Type.ACTION:
                return f"({src}, PASS)[1]"
            return src

        return f"({branch(1)} if {cond} else {branch(2)})"


def _plain(value, t: Type | None):
    """A storage value as JSON can hold it."""
    if t is Type.BOOL:
        return bool(value)
    if t in (Type.OBJECT, Type.TEMPLATE, Type.LIST):
        return int(value)
    if t is Type.VECTOR:
        return [_num(value[0]), _num(value[1])]
    if t is Type.TILE:
        return str(value)
    if t is Type.ACTION:
        return [int(value[0]), bool(value[1]), _num(value[2]), _num(value[3])]
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    return _num(value)


def _num(x) -> float | str:
    x = float(x)
    if math.isfinite(x):
        return x
    return "nan" if x != x else ("inf" if x > 0 else "-inf")


class Probe:
    """A program compiled with its `if`s and reads recorded (module doc).
    Call it as the compiled program; `record()` tells what the last call
    did."""

    def __init__(self, node: Node, env: Env, expected: Type | None = Type.ACTION,
                 origin: str = "program"):
        self.node = fresh(node)
        self.text = to_text(self.node)
        self.env = env
        _text, canon = layout(self.node, width=1 << 30)
        where = paths(self.node)
        sites = {id(n): canon[where[id(n)]][0] for n in self.node.walk() if n.op == "if" and n.args}
        self.offsets = sorted(sites.values())      # every if's canonical offset, in reading order
        root_type, res = analyse(self.node, env, expected, origin=origin)
        if any(n.op == "HOLE" for n in self.node.walk()):
            raise DslError("a program with a hole cannot be compiled; fill the hole first", origin=origin)
        gen = _ProbeGen(res, sites)
        body = gen.expr(self.node, env.binders)
        lines = ["def _program(rt, me, binders=()):"]
        if env.binders:
            lines.append("    " + ", ".join(f"b{k}" for k in range(len(env.binders))) + ", = binders")
        lines.append(f"    return {body}")
        namespace = dict(HELPERS)
        namespace.update(gen.consts)
        namespace["_if"] = self._if
        namespace["_less"] = self._less
        namespace["_read"] = self._read
        try:
            code = compile("\n".join(lines) + "\n", f"<dsl probe: {self.text[:60]}>", "exec")
        except (SyntaxError, RecursionError, MemoryError) as exc:
            raise DslError(f"program too deep to compile ({type(exc).__name__})", origin=origin) from None
        exec(code, namespace)
        self.fn = namespace["_program"]
        self.type = root_type
        self._types = {name: t for name, (_slot, t) in env.names.items()}
        self._taken: list[list] = []
        self._reads: dict = {}
        self._compared: list[list] = []

    def _if(self, site: int, cond):
        self._taken.append([site, bool(cond)])
        return cond

    def _less(self, site: int, a, b):
        cond = a < b
        self._taken.append([site, bool(cond)])
        self._compared.append([site, a, b])
        return cond

    def _read(self, name: str, value):
        self._reads[name] = value
        return value

    def __call__(self, rt, me, binders=()):
        self._taken = []
        self._reads = {}
        self._compared = []
        return self.fn(rt, me, binders)

    def record(self) -> dict:
        """What the last call did: the `if`s it evaluated, in order, with the
        branch each took, and the storage it read."""
        return {"branches": [list(b) for b in self._taken],
                "sensors": {k: _plain(v, self._types.get(k)) for k, v in self._reads.items()},
                "compared": [[site, _num(a), _num(b)] for site, a, b in self._compared]}


_CACHE: dict = {}


def probe_for(node: Node, env: Env, expected: Type | None = Type.ACTION) -> Probe:
    """A Probe of the program, kept per (tree, env, expected)."""
    key = (node, env.key, expected)
    got = _CACHE.get(key)
    if got is None:
        if len(_CACHE) >= 64:
            _CACHE.clear()
        got = _CACHE[key] = Probe(node, env, expected)
    return got


__all__ = ["Probe", "fresh", "if_paths", "layout", "paths", "probe_for"]
