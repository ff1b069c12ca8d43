"""A slow, direct reading of docs/dsl.md, to check the compiler against.

Each construct is evaluated one value at a time (no vectorisation, no common
sub-expressions, one ray per cast call), so a disagreement with the compiled
policy points at the compiler.
"""
from __future__ import annotations

import math

from dsl.grammar import ALIGNED_COS, DIRECTIONS, FAR
from dsl.perception import GAP, RAY


def _unit(v, facing):
    n = math.hypot(*v)
    return facing if n < 1e-9 else (v[0] / n, v[1] / n)


def _cos(u, v, facing):
    u, v = _unit(u, facing), _unit(v, facing)
    return u[0] * v[0] + u[1] * v[1]


def directions(facing):
    steps = [0]
    for s in range(1, DIRECTIONS // 2 + 1):
        steps.append(s)
        if len(steps) < DIRECTIONS and s != DIRECTIONS - s:
            steps.append(-s)
    out = []
    for s in steps[:DIRECTIONS]:
        a = s * 2 * math.pi / DIRECTIONS
        c, si = math.cos(a), math.sin(a)
        out.append((c * facing[0] - si * facing[1], si * facing[0] + c * facing[1]))
    return out


def evaluate(node, P, sig, lam=None):
    op, a = node.op, node.args
    ev = lambda n, l=lam: evaluate(n, P, sig, l)  # noqa: E731
    f = P.facing
    if op in sig.sensors:
        t = str(sig.sensors[op])
        return {"object": P.obj, "vector": P.vec}.get(t, P.val)(op)
    if op == "go":
        return (*_unit(ev(a[0]), f), True, False)
    if op == "goto":
        o = ev(a[0])
        if o is None:
            return (f[0], f[1], False, False)
        to = (P.where(o)[0] - P.pos[0], P.where(o)[1] - P.pos[1])
        if math.hypot(*to) < 1e-9:
            return (f[0], f[1], True, False)
        u = _unit(to, f)
        return (u[0], u[1], u[0] * f[0] + u[1] * f[1] >= ALIGNED_COS, False)
    if op == "use":
        return (f[0], f[1], True, True)
    if op == "if":
        return ev(a[1]) if ev(a[0]) else ev(a[2])
    if op == "not":
        return not ev(a[0])
    if op == "<":
        return ev(a[0]) < ev(a[1])
    if op == "==":
        return ev(a[0]) == ev(a[1])
    if op == "aligned":
        return _cos(ev(a[0]), ev(a[1]), f) >= ALIGNED_COS
    if op == "tile":
        v = ev(a[0])
        return P.tile(P.pos[0] + v[0], P.pos[1] + v[1])
    if op == "2.5":
        return 2.5
    if op == "x2":
        return 2.0 * ev(a[0])
    if op == "*":
        return ev(a[0]) * ev(a[1])
    if op == "distance":
        o1, o2 = ev(a[0]), ev(a[1])
        if o1 is None or o2 is None:
            return FAR
        p1, p2 = P.where(o1), P.where(o2)
        return math.hypot(p2[0] - p1[0], p2[1] - p1[1])
    if op == "alignment":
        return _cos(ev(a[0]), ev(a[1]), f)
    if op in ("raydist", "rundist", "gap"):
        u = _unit(ev(a[0]), f)
        d, t = P.cast([(0, GAP if op == "gap" else RAY, u[0], u[1])])[0]
        if op == "rundist":
            return d if t == sig.templates.index(a[1].op) else P.ray_range
        return d
    if op == "self":
        return P.me
    if op == "none":
        return None
    if op == "equipped":
        o = ev(a[0])
        return None if o is None else P.equipped(o)
    if op == "#0":
        return lam
    if op == "dir":
        o = ev(a[0])
        return (0.0, 0.0) if o is None else P.heading(o)
    if op in ("to", "from"):
        o = ev(a[0])
        if o is None:
            return (0.0, 0.0)
        w = P.where(o)
        v = (w[0] - P.pos[0], w[1] - P.pos[1])
        return v if op == "to" else (-v[0], -v[1])
    if op == "left":
        v = ev(a[0])
        return (-v[1], v[0])
    if op == "right":
        v = ev(a[0])
        return (v[1], -v[0])
    if op == "-":
        u, v = ev(a[0]), ev(a[1])
        return (u[0] - v[0], u[1] - v[1])
    if op == "maxDirection":
        dirs = directions(f)
        vals = [evaluate(a[0], P, sig, d) for d in dirs]
        best = max(vals)
        return next(d for d, v in zip(dirs, vals) if v >= best - 1e-9 * (1 + abs(best)))
    raise AssertionError(f"oracle has no rule for {op}")
