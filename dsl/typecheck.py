"""Type checking: every node against the grammar table and an `Env`.

`check(node, env, expected)` returns the node's type or raises a one-line
DslError (`origin:line:col: message`). It resolves overloads (`==` on
objects/templates/floats, `-` on vectors/floats, the two `closest`s, action
vs statement `if`) and binder levels; the compiler reads that resolution
(`analyse`).
"""
from __future__ import annotations

import difflib
import re
from typing import NoReturn

from dsl.env import Env
from dsl.errors import DslError
from dsl.grammar import BY_OP, HOLE, KEYWORDS, NUMBER, OVERLOADS, STORAGE_NAME, TEMPLATE_NAME, TILE_CODE, Rule
from dsl.syntax import Node, to_text
from dsl.types import Type

_PSEUDO = frozenset({NUMBER, TILE_CODE, TEMPLATE_NAME, STORAGE_NAME})

_VAR = re.compile(r"#(\d+)$")
A, B, F, V, O, T, VOID, ANY = (Type.ACTION, Type.BOOL, Type.FLOAT, Type.VECTOR,
                               Type.OBJECT, Type.TEMPLATE, Type.VOID, Type.ANY)


def _article(t: Type) -> str:
    return f"{'an' if str(t)[0] in 'aeiou' else 'a'} {t}"


def _show(node: Node, limit: int = 60) -> str:
    text = to_text(node)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def has_var(node: Node) -> bool:
    """Whether the expression mentions any `#k` (the original's test for
    closest's predicate form and maxDirection's body)."""
    return any(_VAR.match(n.op) and not n.args for n in node.walk())


class Resolution:
    """How each node was read: `kinds[(id(node), binders)] = (kind, data, type)`.

    kind: "var" (data = level), "num" (float), "tile" (code), "load" (slot),
    "template" (index), "hole" (None), "rule" (the Rule row)."""

    __slots__ = ("kinds",)

    def __init__(self):
        self.kinds: dict = {}

    def get(self, node: Node, binders: tuple):
        return self.kinds[(id(node), binders)]


class _Checker:
    def __init__(self, env: Env, source: str | None, origin: str):
        self.env = env
        self.source = source
        self.origin = origin
        self.res = Resolution()
        self._keep: list[Node] = []          # nodes whose id() keys the resolution stay alive

    # --- errors --------------------------------------------------------------
    def fail(self, msg: str, node: Node) -> NoReturn:
        line, col = node.pos if node.pos else (None, None)
        raise DslError(msg, source=self.source, line=line, col=col, origin=self.origin)

    def unknown(self, node: Node) -> NoReturn:
        name = node.op
        env = self.env
        known = sorted(KEYWORDS) + list(env.names) + list(env.templates)
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        names = ", ".join(f"{n}: {t}" for n, (_, t) in env.names.items()) or "none"
        self.fail(f"unknown name '{name}'{hint}; this program's sensors and lets: {names}", node)

    def note(self, node, binders, kind, data, t):
        self.res.kinds[(id(node), binders)] = (kind, data, t)
        self._keep.append(node)
        return t

    # --- the walk --------------------------------------------------------------
    def check(self, node: Node, binders: tuple) -> Type:
        op = node.op
        args = node.args
        env = self.env
        if op == HOLE:
            if not env.holes:
                self.fail(f"a hole ({HOLE}:{node.hole}) is only allowed in a sketch", node)
            return self.note(node, binders, "hole", None, node.hole)
        if node.value is not None:
            if node.is_number:
                return self.note(node, binders, "num", node.value, F)
            return self.note(node, binders, "tile", node.value, Type.TILE)
        m = _VAR.match(op)
        if m:
            if args:
                self.fail(f"'{op}' is a variable and takes no arguments", node)
            k = int(m.group(1))
            if k >= len(binders):
                where = ("no binder is in scope" if not binders else
                         f"only #0..#{len(binders) - 1} are bound here")
                self.fail(f"'{op}' is not bound: {where} (maxDirection binds a vector; "
                          f"foreach and closest's predicate bind an object)", node)
            return self.note(node, binders, "var", k, binders[k])
        if not args:
            ti = env.template_index(op)
            if ti is not None:
                return self.note(node, binders, "template", ti, T)
            if op in env.names:
                slot, t = env.names[op]
                return self.note(node, binders, "load", slot, t)
        rows = OVERLOADS.get(op)
        if rows is None or op in _PSEUDO:
            if args and op in env.names:
                self.fail(f"'{op}' is a sensor/let name, not a function; write '{op}' alone", node)
            self.unknown(node)
        return self.rule(node, rows, binders)

    def rule(self, node: Node, rows: tuple[Rule, ...], binders: tuple) -> Type:
        op, args, n = node.op, node.args, len(node.args)
        fits = [r for r in rows if r.accepts(n)]
        if not fits:
            r = rows[0]
            if r.is_terminal and len(rows) == 1:
                self.fail(f"'{op}' is a terminal and takes no arguments; write '{op}' alone", node)
            if len(rows) == 1:
                self.fail(r.arity_error(n), node)
            forms = " or ".join(r.signature() for r in rows)
            self.fail(f"'{op}' takes {forms}; got {n} argument(s)", node)
        head = fits[0]
        self.permitted(head, node)
        # special forms -----------------------------------------------------------
        if op == "=":
            return self.assign(node, binders)
        if op == "seq":
            t = VOID
            for a in args:
                t = self.check(a, binders)
            return self.note(node, binders, "rule", BY_OP["SEQ"], t)
        if op == "if":
            return self.if_(node, binders)
        if op == "closest":
            pred = has_var(args[1])
            row = BY_OP["CLOSEST"] if pred else BY_OP["CLOSEST_T"]
            self.want(node, 0, self.check(args[0], binders), O)
            if pred:
                self.want(node, 1, self.check(args[1], binders + (O,)), B,
                          f"a predicate (a bool of the new binder #{len(binders)})")
            else:
                self.want(node, 1, self.check(args[1], binders), T,
                          "a template (or a predicate mentioning a #k)")
            self.want(node, 2, self.check(args[2], binders), Type.LIST, "all or allVisible")
            return self.note(node, binders, "rule", row, O)
        if op in ("maxDirection", "foreach", "for"):
            row = head
            arg_types: list[Type] = []
            for k, (a, want) in enumerate(zip(args, row.args)):
                inner = binders + (row.binder_type,) if row.binder_arg == k else binders
                got = self.check(a, inner)
                if want is not ANY:
                    self.want(node, k, got, want)
                arg_types.append(got)
            if op == "maxDirection" and not has_var(args[0]):
                self.fail(f"the argument of maxDirection must depend on its direction "
                          f"#{len(binders)}, got {_show(args[0])}", args[0])
            return self.note(node, binders, "rule", row, row.ret)
        if node.sugar == "template":
            name = args[0]
            if self.env.template_index(name.op) is None:
                close = difflib.get_close_matches(name.op, list(KEYWORDS) + list(self.env.templates), n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                names = ", ".join(self.env.templates) or "none"
                self.fail(f"unknown function or template '{name.op}'{hint}; ({name.op} x) "
                          f"tests a template, and this game's templates are: {names}", node)
        # ordinary rows: resolve the overload by argument types -----------------
        types = tuple(self.check(a, binders) for a in args)
        for r in fits:
            if all(w is ANY or w is g for w, g in zip(r.args, types)):
                self.permitted(r, node)
                return self.note(node, binders, "rule", r, r.ret)
        if len(fits) == 1:
            r = fits[0]
            for k, (w, g) in enumerate(zip(r.args, types)):
                if w is not ANY and w is not g:
                    self.want(node, k, g, w)
        got_text = " ".join(str(t) for t in types)
        forms = " or ".join(r.signature() for r in fits)
        self.fail(f"'{op}' takes {forms}; got ({op} {got_text}): {_show(node)}", node)

    def permitted(self, r: Rule, node: Node):
        if r.effect and not self.env.effects:
            self.fail(f"'{r.name}' has an effect; effects are not allowed here "
                      f"(a policy only chooses an action)", node)
        if r.requires == "tiles" and not self.env.tiles:
            self.fail(f"'{r.name}' needs a game with tiles; this game has none", node)

    def want(self, node: Node, k: int, got: Type, want: Type, what: str | None = None):
        if got is not want:
            arg = node.args[k]
            desc = what or _article(want)
            self.fail(f"argument {k + 1} of '{node.op}' must be {desc}, got {_article(got)}: "
                      f"{_show(arg)}", arg)

    def assign(self, node: Node, binders: tuple) -> Type:
        name, value = node.args
        if name.args or name.value is not None or name.op not in self.env.names:
            names = ", ".join(self.env.names) or "none"
            self.fail(f"the first argument of '=' must be a sensor or let of this template "
                      f"(these: {names}), got {_show(name)}", name)
        slot, t = self.env.names[name.op]
        got = self.check(value, binders)
        if got is not t:
            self.fail(f"'{name.op}' is {_article(t)}; cannot set it to {_article(got)}: "
                      f"{_show(value)}", value)
        self.note(name, binders, "load", slot, t)
        return self.note(node, binders, "rule", BY_OP["STORE"], VOID)

    def if_(self, node: Node, binders: tuple) -> Type:
        args = node.args
        self.want(node, 0, self.check(args[0], binders), B)
        branches = [self.check(a, binders) for a in args[1:]]
        acts = [t is A for t in branches]
        if any(acts) and all(t in (A, VOID) for t in branches):
            return self.note(node, binders, "rule", BY_OP["IF_U"], A)
        return self.note(node, binders, "rule", BY_OP["IF"], VOID)


def analyse(node: Node, env: Env, expected: Type | None = None, *,
            source: str | None = None, origin: str = "program") -> tuple[Type, Resolution]:
    """Check `node` and return its type with the resolution of every node."""
    checker = _Checker(env, source, origin)
    try:
        got = checker.check(node, env.binders)
    except RecursionError:
        raise DslError("the program is too deep to check (it nests hundreds of levels)",
                       origin=origin) from None
    if expected is not None and expected is not VOID and got is not expected:
        what = "a policy" if expected is A else "this expression"
        checker.fail(f"{what} must be {_article(expected)}; this is {_article(got)}: "
                     f"{_show(node)}", node)
    res = checker.res
    res.kinds["_keep"] = checker._keep
    return got, res


def check(node: Node, env: Env, expected: Type | None = None, *,
          source: str | None = None, origin: str = "program") -> Type:
    """The type of `node` in `env`; raises a one-line DslError if it is
    ill-typed, uses what `env` refuses (effects, tiles, holes), or, when
    `expected` is given, has another type (`Type.VOID` accepts anything: a
    statement's value is dropped)."""
    return analyse(node, env, expected, source=source, origin=origin)[0]


def holes(node: Node) -> list[Node]:
    """The HOLE nodes of `node`, in reading order."""
    return [n for n in node.walk() if n.op == HOLE]
