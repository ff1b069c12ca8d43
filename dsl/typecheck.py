"""Type checking against the grammar table and a game's signature."""
from __future__ import annotations

import difflib

from dsl.errors import DslError
from dsl.grammar import BY_NAME, HOLE, LAMBDA_VAR
from dsl.signature import Signature
from dsl.syntax import Node, to_text
from dsl.types import Type


def _err(msg: str, node: Node, source: str | None, origin: str) -> DslError:
    line, col = node.pos if node.pos else (None, None)
    return DslError(msg, source=source, line=line, col=col, origin=origin)


def _article(t: Type) -> str:
    return f"{'an' if str(t)[0] in 'aeiou' else 'a'} {t}"


def _show(node: Node, limit: int = 60) -> str:
    text = to_text(node)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _Checker:
    def __init__(self, sig: Signature, allow_holes: bool, source: str | None, origin: str):
        self.sig = sig
        self.allow_holes = allow_holes
        self.source = source
        self.origin = origin

    def fail(self, msg: str, node: Node):
        raise _err(msg, node, self.source, self.origin)

    def unknown(self, node: Node):
        name = node.op
        known = [r.name for r in self.sig.rules()] + list(self.sig.sensors) + list(self.sig.templates)
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        rule = BY_NAME.get(name)
        if rule is not None:  # a construct this game lacks
            self.fail(f"'{name}' needs a game with {rule.requires}; this game has none", node)
        sensors = ", ".join(f"{n}: {t}" for n, t in self.sig.sensors.items()) or "none"
        self.fail(f"unknown name '{name}'{hint}; this game's sensors: {sensors}", node)

    def check(self, node: Node, in_lambda: bool) -> Type:
        op = node.op
        if op == HOLE:
            if not self.allow_holes:
                self.fail(f"a hole ({HOLE}:{node.hole}) is only allowed in a sketch", node)
            return node.hole
        rule = BY_NAME.get(op)
        if rule is not None and self.sig.has(rule):
            if len(node.args) != rule.arity:
                if rule.arity == 0:
                    self.fail(f"'{op}' is a terminal and takes no arguments; write '{op}' alone", node)
                self.fail(rule.arity_error(len(node.args)), node)
            if op == LAMBDA_VAR and not in_lambda:
                self.fail(f"'{LAMBDA_VAR}' is only defined inside maxDirection", node)
            for k, (arg, want) in enumerate(zip(node.args, rule.args), 1):
                if want is Type.TEMPLATE:
                    if arg.args or arg.op not in self.sig.templates:
                        names = ", ".join(self.sig.templates) or "none"
                        self.fail(f"argument {k} of '{op}' must be a template name "
                                  f"(this game's templates: {names}), got {_show(arg)}", arg)
                    continue
                got = self.check(arg, in_lambda or rule.binds)
                if got is not want:
                    self.fail(f"argument {k} of '{op}' must be {want}, got {got}: {_show(arg)}", arg)
            return rule.ret
        if op in self.sig.sensors:
            if node.args:
                self.fail(f"sensor '{op}' is a name, not a function; write '{op}' alone", node)
            return self.sig.sensors[op]
        if op in self.sig.templates:
            self.fail(f"'{op}' is a template; it can only be the second argument of rundist", node)
        self.unknown(node)


def typecheck(node: Node, sig: Signature, expected: Type | None = Type.ACTION, *,
              allow_holes: bool = False, source: str | None = None,
              origin: str = "program") -> Type:
    """The type of `node`; raises DslError if it is ill-typed or, when
    `expected` is given, of another type."""
    checker = _Checker(sig, allow_holes, source, origin)
    got = checker.check(node, in_lambda=False)
    if expected is not None and got is not expected:
        what = "a program" if expected is Type.ACTION else "this expression"
        raise _err(f"{what} must be {_article(expected)}; this is {_article(got)}: {_show(node)}",
                   node, source, origin)
    return got


def holes(node: Node) -> list[Node]:
    """The HOLE nodes of `node`, in reading order."""
    return [n for n in node.walk() if n.op == HOLE]
