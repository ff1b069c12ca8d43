"""Random well-typed programs over a signature (hypothesis strategies)."""
from __future__ import annotations

from hypothesis import strategies as st

from dsl.grammar import LAMBDA_VAR
from dsl.signature import Signature
from dsl.syntax import Node
from dsl.types import Type


def _leaves(sig: Signature, t: Type, in_lambda: bool) -> list[Node]:
    out = [Node(r.name) for r in sig.rules() if r.ret is t and r.is_terminal
           and (r.name != LAMBDA_VAR or in_lambda)]
    out += [Node(n) for n, st_ in sig.sensors.items() if st_ is t]
    return out


def expressions(sig: Signature, t: Type, depth: int = 4, in_lambda: bool = False):
    """Expressions of type `t` at most `depth` constructs deep."""
    leaves = _leaves(sig, t, in_lambda)
    compound = [r for r in sig.rules() if r.ret is t and r.args]

    def build(rule):
        parts = []
        for arg in rule.args:
            if arg is Type.TEMPLATE:
                parts.append(st.sampled_from([Node(n) for n in sig.templates]))
            else:
                parts.append(expressions(sig, arg, depth - 1, in_lambda or rule.binds))
        return st.tuples(*parts).map(lambda args, r=rule: Node(r.name, tuple(args)))

    options = []
    if leaves:
        options.append(st.sampled_from(leaves))
    if depth > 0 or not leaves:
        options.extend(build(r) for r in compound
                       if depth > 0 or all(a in (Type.OBJECT, Type.FLOAT, Type.TEMPLATE) for a in r.args))
    return st.one_of(*options)


def programs(sig: Signature, depth: int = 4):
    return expressions(sig, Type.ACTION, depth)
