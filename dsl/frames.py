"""A policy evaluated over many recorded frames at once (numpy over frames).

The behavioural memo (beyond_grid.memo) checks a candidate against a
recorded trajectory: what would the candidate have done at each of the
recorded policy calls? `frame_plan(node, env)` splits a policy into

* its *composition*: the rules that only combine values (`if`, `<`, `and`,
  `+`, `left`, `alignment`, `go`, ...), evaluated here over arrays with one
  numpy operation per node, and
* its *leaves*: every other sub-expression outside a binder (a sensor, `to`,
  `distance`, `raydist`, `goto`, a whole `maxDirection`, ...), each compiled
  by `dsl.compiler` and evaluated by the caller once per recorded call on
  the recorded world, then kept as an array by its tree (leaves are shared
  by many candidates: bottom-up enumeration builds candidates from the same
  sub-expressions).

Exactness: every composition rule below performs the same IEEE operations,
in the same order, as the scalar code `dsl.compiler` generates (no
transcendental function: only +, -, *, /, sqrt and comparisons, which numpy
and Python round identically), so the action arrays are bit for bit the
actions the compiled program returns at each call. tests/test_memo.py
compares the two on random programs.

A plan raises `NotPlannable` for a program it does not cover (one that
draws random numbers or has effects): the caller then simulates it plainly.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from dsl.compiler import compile_expr
from dsl.env import Env
from dsl.forms import FORMS, impure
from dsl.grammar import CONSTANT
from dsl.syntax import Node
from dsl.typecheck import analyse
from dsl.types import Type

NAN = float("nan")


class NotPlannable(Exception):
    """The program cannot be checked over frames (randomness, effects)."""


class Frames:
    """What a plan reads: `n` recorded calls; `me` (int64 array: the acting
    object of each call); `hx`, `hy` (float arrays: its heading at the call);
    `leaf(node, fn, type)` -> the leaf's values over the n calls (bool, float
    or int64 arrays; a pair of float arrays for a vector; (bnf, use, x, y)
    arrays for an action)."""

    n: int
    me: np.ndarray
    hx: np.ndarray
    hy: np.ndarray

    def leaf(self, node: Node, fn: Callable, t: Type) -> Any:  # pragma: no cover - protocol
        raise NotImplementedError


# the rules evaluated here (dsl.forms' frames column); every other rule outside a binder is a leaf
COMPOSED = frozenset(op for op, f in FORMS.items() if f.frames)


class Plan:
    """A policy over frames: `plan(frames) -> (bnf, use, x, y)` arrays, and
    the leaves it reads (`leaves`: (node, compiled fn, type), each once)."""

    def __init__(self, root: Callable, leaves: list):
        self.root = root
        self.leaves = leaves

    def __call__(self, frames: Frames):
        with np.errstate(all="ignore"):
            return self.root(frames)


def frame_plan(node: Node, env: Env, expected: Type = Type.ACTION) -> Plan:
    """The plan of a checked policy (raises DslError if it is ill-typed,
    NotPlannable if it draws or has effects)."""
    _, res = analyse(node, env, expected)
    leaves: dict[Node, tuple] = {}

    if impure(node, res, env.binders):
        raise NotPlannable("the program draws random numbers or has effects")

    def leaf(n: Node, t: Type) -> Callable:
        got = leaves.get(n)
        if got is None:
            fn = compile_expr(n, env)
            got = leaves[n] = (n, fn, t)
        _, fn, _ = got
        return lambda fr: fr.leaf(n, fn, t)

    def build(n: Node, bs: tuple) -> Callable:
        kind, data, t = res.get(n, bs)
        if kind == "num":
            v = float(data)
            return lambda fr: np.full(fr.n, v)
        if kind == "template":
            iv = int(data)
            return lambda fr: np.full(fr.n, iv, dtype=np.int64)
        if kind != "rule" or data.op not in COMPOSED:
            if bs:      # a binder's body is a leaf's inside: never reached from here
                raise NotPlannable("a free binder outside its maxDirection")
            return leaf(n, t)
        op = data.op
        a = [build(x, bs) for x in n.args]
        if op == "IF_U":
            c = a[0]
            yes = a[1]
            no = a[2] if len(a) > 2 else None
            # a statement branch cannot occur in a policy (effects are refused)
            return lambda fr: _if(c(fr), yes(fr), no(fr) if no is not None else _pass(fr.n))
        return _COMPOSE[op](a)

    root = build(node, env.binders)
    return Plan(root, list(leaves.values()))


# --- the composition rules, as the scalar code computes them (dsl.compiler) ---------------------

def _pass(n: int):
    z = np.zeros(n)
    return (np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool), z, z)


def _if(c, yes, no):
    return tuple(np.where(c, y, x) for y, x in zip(yes, no))


def _go(v):
    x, y = v
    bnf = np.where((x == 0.0) & (y == 0.0), 0, 1).astype(np.int64)
    return (bnf, np.zeros(len(x), dtype=bool), x, y)


def _alignment(p, q):
    ax, ay = p
    bx, by = q
    la = np.sqrt(ax * ax + ay * ay)
    lb = np.sqrt(bx * bx + by * by)
    d = (ax / la) * (bx / lb) + (ay / la) * (by / lb)
    base = 0.5 * (1.0 + d)
    ok = (la != 0.0) & (lb != 0.0) & (base >= 0.0)
    return np.where(ok, np.sqrt(np.sqrt(np.where(ok, base, 0.0))), NAN)


def _binary(f):
    return lambda a: (lambda fr: f(a[0](fr), a[1](fr)))


def _unary(f):
    return lambda a: (lambda fr: f(a[0](fr)))


def _vv(f):
    def make(a):
        def run(fr):
            p, q = a[0](fr), a[1](fr)
            return f(p, q)
        return run
    return make


_COMPOSE: dict[str, Callable] = {
    "LESS": _binary(lambda x, y: x < y),
    "EEQ_F": _binary(lambda x, y: x == y),
    "EEQ_O": _binary(lambda x, y: x == y),
    "EEQ_T": _binary(lambda x, y: x == y),
    "NOT": _unary(lambda x: ~x),
    "AND": _binary(lambda x, y: x & y),
    "OR": _binary(lambda x, y: x | y),
    "MULT_FF": _binary(lambda x, y: x * y),
    "X2_F": _unary(lambda x: 2.0 * x),
    "SQUARE": _unary(lambda x: x * x),
    "PLUS_FF": _binary(lambda x, y: x + y),
    "MINUS_FF": _binary(lambda x, y: x - y),
    "OPP_F": _unary(lambda x: -x),
    "LEFT": _unary(lambda v: (-v[1], v[0])),
    "RIGHT": _unary(lambda v: (v[1], -v[0])),
    "MINUS_VV": _vv(lambda p, q: (p[0] - q[0], p[1] - q[1])),
    "PLUS_VV": _vv(lambda p, q: (p[0] + q[0], p[1] + q[1])),
    "MULT_FV": _vv(lambda s, v: (s * v[0], s * v[1])),
    "X2_V": _unary(lambda v: (2.0 * v[0], 2.0 * v[1])),
    "DOTPRODUCT": _vv(lambda p, q: p[0] * q[0] + p[1] * q[1]),
    "ALIGNED": _vv(lambda p, q: p[0] * q[0] + p[1] * q[1] > 0.0),
    "ALIGNMENT_VV": _vv(_alignment),
    "CONSTANT": lambda a: (lambda fr: np.full(fr.n, CONSTANT)),
    "TRUE": lambda a: (lambda fr: np.ones(fr.n, dtype=bool)),
    "FALSE": lambda a: (lambda fr: np.zeros(fr.n, dtype=bool)),
    "NONE": lambda a: (lambda fr: np.full(fr.n, -1, dtype=np.int64)),
    "SELF": lambda a: (lambda fr: fr.me),
    "GO": _unary(_go),
    "TURN": _unary(lambda v: (np.zeros(len(v[0]), dtype=np.int64), np.zeros(len(v[0]), dtype=bool),
                              v[0], v[1])),
    "USE": lambda a: (lambda fr: (np.zeros(fr.n, dtype=np.int64), np.ones(fr.n, dtype=bool),
                                  fr.hx, fr.hy)),
}
assert set(_COMPOSE) | {"IF_U"} == COMPOSED


def pack(values: list, t: Type):
    """Per-call scalar values of a leaf (what the compiled code returned) as
    the arrays a plan reads."""
    if t is Type.VECTOR:
        return (np.array([v[0] for v in values], dtype=float),
                np.array([v[1] for v in values], dtype=float))
    if t is Type.ACTION:
        acts = [(0, False, 0.0, 0.0) if v is None else v for v in values]
        return (np.array([v[0] for v in acts], dtype=np.int64), np.array([bool(v[1]) for v in acts]),
                np.array([v[2] for v in acts], dtype=float), np.array([v[3] for v in acts], dtype=float))
    if t is Type.BOOL:
        return np.array([bool(v) for v in values], dtype=bool)
    if t is Type.FLOAT:
        if any(type(v) is not float for v in values) and \
                any(not isinstance(v, (float, int, np.floating)) or isinstance(v, bool) for v in values):
            raise NotPlannable("a float leaf gave something else")    # the scalar code would raise
        return np.array(values, dtype=float)
    if t in (Type.OBJECT, Type.TEMPLATE):
        return np.array(values, dtype=np.int64)
    raise NotPlannable(f"a {t} leaf")


def nbytes(value) -> int:
    if isinstance(value, tuple):
        return sum(v.nbytes for v in value)
    return int(value.nbytes)


__all__ = ["COMPOSED", "Frames", "NotPlannable", "Plan", "frame_plan", "nbytes", "pack"]
