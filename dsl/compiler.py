"""Compiling checked expressions to fast Python functions.

`compile_expr(node, env)` type-checks `node` and returns
`fn(rt, me, binders=()) -> value`: one generated Python function per
program (no per-node call overhead; helpers only for the constructs that
need a few lines), talking to the world only through `dsl.runtime.Runtime`.

The meanings are the original's (mxgmn/BeyondTheGrid `Script.Execute`),
in float64; docs/dsl.md states each. `maxDirection` evaluates its body once
over the 32 directions as numpy arrays (so a `(maxDirection (raydist #0))`
is one `rt.sweep` call of 32 rays, and every independent ray inside one
body shares that call); a body that draws random numbers, has effects or
uses its direction where arrays cannot go falls back to a loop of 32
scalar evaluations with the same result.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from dsl.env import Env
from dsl.errors import DslError
from dsl.forms import FORMS, HAND, impure
from dsl.grammar import (
    ALIGNMENT_POWER,
    CLOSEST_START,
    COINCIDENT,
    CONSTANT,
    DIRECTION_ORDER,
    DIRECTION_STEP,
    GAP_ANGLE,
    MAX_DIRECTION_START,
    NEAR_DISTANCE,
    NUM_RAYS,
    TURN_RADIUS,
    ZERO_SQ,
)
from dsl.runtime import NONE, PASS
from dsl.syntax import Node, to_text
from dsl.typecheck import analyse
from dsl.types import Type

assert ALIGNMENT_POWER == 0.25   # computed as sqrt(sqrt(x)) below
NAN = float("nan")
INF = float("inf")
ZERO = (0.0, 0.0)

OFFSETS = list(DIRECTION_ORDER)
assert len(OFFSETS) == NUM_RAYS
ROT_C = np.array([math.cos(k * DIRECTION_STEP) for k in OFFSETS])
ROT_S = np.array([math.sin(k * DIRECTION_STEP) for k in OFFSETS])
_GC, _GS = math.cos(GAP_ANGLE), math.sin(GAP_ANGLE)

# What generated code may call: the functions marked @_helper below and
# these constants (no scan of the module's names).
HELPERS: dict[str, Any] = {"PASS": PASS, "ZERO": ZERO, "NAN": NAN, "INF": INF, "NONE": NONE}


def _helper(fn):
    HELPERS[fn.__name__] = fn
    return fn

# ops whose array form the vectorised maxDirection body knows (dsl.forms' vector column)
_VEC_OPS = frozenset(op for op, f in FORMS.items() if f.vector)
_RAY_KIND = {"RAYDIST": 0, "GAP": 1, "RUNDIST": 2}
_RAY_NAMES = frozenset({"raydist", "gap", "rundist"})


# ---------------------------------------------------------------------------
# scalar helpers (the constructs that need more than an expression)
# ---------------------------------------------------------------------------

@_helper
def _fmin(a, b):
    """.NET MathF.Min: NaN if either is NaN."""
    if a != a or b != b:
        return NAN
    return a if a < b else b


@_helper
def _fmax(a, b):
    if a != a or b != b:
        return NAN
    return a if a > b else b


@_helper
def _fdiv(a, b):
    """IEEE division (Python raises on /0)."""
    if b != 0.0:
        return a / b
    if a != a or a == 0.0:
        return NAN
    return math.copysign(INF, a) * math.copysign(1.0, b)


@_helper
def _and(a, b):          # both sides evaluated (the original's AND)
    return bool(a) and bool(b)


@_helper
def _or(a, b):
    return bool(a) or bool(b)


@_helper
def _go(v):
    x, y = v
    if x == 0.0 and y == 0.0:
        return (0, False, x, y)
    return (1, False, x, y)


@_helper
def _turn(v):
    return (0, False, v[0], v[1])


@_helper
def _use(rt, me):
    h = rt.heading(me)
    return (0, True, h[0], h[1])


@_helper
def _goto(rt, me, o):
    if o < 0:
        return PASS
    gx, gy = rt.pos(o)
    sx, sy = rt.pos(me)
    vx = gx - sx
    vy = gy - sy
    if vx == 0.0 and vy == 0.0:
        return (0, False, vx, vy)
    # CanReach: the goal is outside both turning circles (centres TURN_RADIUS
    # to the left and right of self), shrunk by both radii.
    small = TURN_RADIUS - (rt.radius(me) + rt.radius(o))
    if small > 0.0:
        hx, hy = rt.heading(me)
        ox = -hy * TURN_RADIUS
        oy = hx * TURN_RADIUS
        s2 = small * small
        ax, ay = vx + ox, vy + oy
        bx, by = vx - ox, vy - oy
        if not (ax * ax + ay * ay >= s2 and bx * bx + by * by >= s2):
            return (0, False, vx, vy)
    return (1, False, vx, vy)


@_helper
def _dir(rt, o):
    return ZERO if o < 0 else rt.heading(o)


@_helper
def _to(rt, me, o):
    if o < 0 or o == rt.equipped(me):
        return ZERO
    gx, gy = rt.pos(o)
    sx, sy = rt.pos(me)
    vx, vy = gx - sx, gy - sy
    n = math.sqrt(vx * vx + vy * vy)
    if n < COINCIDENT:
        return ZERO
    return (vx / n, vy / n)


@_helper
def _from(rt, me, o):
    if o < 0 or o == rt.equipped(me):
        return ZERO
    gx, gy = rt.pos(o)
    sx, sy = rt.pos(me)
    vx, vy = gx - sx, gy - sy
    n = math.sqrt(vx * vx + vy * vy)
    if n < COINCIDENT:
        return tuple(rt.heading(me))
    return (-vx / n, -vy / n)


@_helper
def _distance(rt, a, b):
    if a < 0 or b < 0:
        return rt.width + rt.height
    return rt.body_gap(a, b) - NEAR_DISTANCE


@_helper
def _alignment(a, b):
    ax, ay = a
    bx, by = b
    la = math.sqrt(ax * ax + ay * ay)
    lb = math.sqrt(bx * bx + by * by)
    if la == 0.0 or lb == 0.0:          # Normalize(0) is NaN
        return NAN
    d = (ax / la) * (bx / lb) + (ay / la) * (by / lb)
    base = 0.5 * (1.0 + d)
    if not base >= 0.0:                 # NaN, or a rounding below -1
        return NAN
    return math.sqrt(math.sqrt(base))


@_helper
def _unit(v):
    """(ux, uy, status): status 0 ok, -1 near-zero (|v|^2 < 1e-6), 1 NaN or
    infinite."""
    x, y = v
    sq = x * x + y * y
    if sq < ZERO_SQ:
        return 0.0, 0.0, -1
    if not sq < INF:
        return 0.0, 0.0, 1
    n = math.sqrt(sq)
    return x / n, y / n, 0


@_helper
def _raydist(rt, me, v):
    ux, uy, bad = _unit(v)
    if bad:
        return -1.0 if bad < 0 else NAN
    return float(rt.sweep(me, ux, uy))


@_helper
def _gap(rt, me, v):
    ux, uy, bad = _unit(v)
    if bad:
        return -1.0 if bad < 0 else NAN
    lx, ly = ux * _GC + uy * _GS, -ux * _GS + uy * _GC      # rotated -2pi/128
    rx, ry = ux * _GC - uy * _GS, ux * _GS + uy * _GC       # rotated +2pi/128
    t = rt.sweep(me, np.array((ux, lx, rx)), np.array((uy, ly, ry)))
    dv, dl, dr = float(t[0]), float(t[1]), float(t[2])
    return _fmax(abs(dv - dl), abs(dv - dr))


@_helper
def _targets(rt, t):
    """(positions, radius, speed) of the objects of template t (radius and
    speed are the template's, as the original's t.size and t.speed)."""
    objs = rt.objects_of(t)
    if not objs:
        return (), 0.0, 1.0
    o = objs[0]
    return [rt.pos(o) for o in objs], rt.radius(o), rt.speed(o)


@_helper
def _circle_dist(rt, me, ux, uy, px, py):
    R = 0.25 * (rt.width + rt.height)
    rr = R - rt.radius(me)
    dot = ux * px + uy * py
    disc = dot * dot + rr * rr - (px * px + py * py)
    return -dot + math.sqrt(disc) if disc >= 0.0 else NAN


@_helper
def _rundist(rt, me, v, t):
    ux, uy, bad = _unit(v)
    if bad:
        return -1.0 if bad < 0 else NAN
    px, py = rt.pos(me)
    rs = rt.radius(me)
    best = 1e6
    objs = rt.objects_of(t)
    if objs:
        D = rs + rt.radius(objs[0])
        k = _fdiv(rt.speed(objs[0]), rt.speed(me))
        omk2 = 1.0 - k * k
    pos = rt.pos
    for o in objs:
        qx, qy = pos(o)
        dx, dy = px - qx, py - qy
        dsq = dx * dx + dy * dy
        if dsq <= D * D:
            return 0.0
        dot = dx * ux + dy * uy
        kd = k * D
        kdm = kd - dot
        disc = kdm * kdm - omk2 * (dsq - D * D)
        if dot < kd and disc >= 0.0:
            f = _fdiv(kdm - math.sqrt(disc), omk2)
            if f < best:
                best = f
    ray = float(rt.sweep(me, ux, uy))
    return _fmin(_circle_dist(rt, me, ux, uy, px, py), _fmin(best, ray))


@_helper
def _tile(rt, me, v):
    px, py = rt.pos(me)
    x = px + v[0]
    y = py + v[1]
    if not (abs(x) < INF and abs(y) < INF):
        return False
    return rt.surface(x, y) == "E"


@_helper
def _near(rt, a, b):
    if a < 0 or b < 0:
        return False
    return rt.body_gap(a, b) <= NEAR_DISTANCE


@_helper
def _sees(rt, a, b):
    if a < 0 or b < 0:
        return False
    return bool(rt.line_of_sight(a, b))


@_helper
def _beamcast(rt, me, v):
    x, y = v
    n = math.sqrt(x * x + y * y)
    if not 0.0 < n < INF:
        return NONE
    return rt.beamcast(me, x / n, y / n)


@_helper
def _equipped(rt, o):
    return NONE if o < 0 else rt.equipped(o)


@_helper
def _holder(rt, o):
    return NONE if o < 0 else rt.holder(o)


_CLOSEST_OF: dict = {}       # runtime type -> its closest_of method (the engine's), or None


@_helper
def _closest_t(rt, origin, t, visible):
    if origin < 0:
        return NONE
    cls = type(rt)
    fast = _CLOSEST_OF.get(cls, False)
    if fast is False:
        fast = _CLOSEST_OF[cls] = getattr(cls, "closest_of", None)
    if fast is not None:        # the same loop, inside the runtime
        return fast(rt, origin, t, visible)
    best, bd = NONE, CLOSEST_START
    for o in rt.objects_of(t):
        if o == origin or rt.holder(o) >= 0:
            continue
        d = rt.body_gap(origin, o)
        if d < bd and (not visible or rt.sees(origin, o)):
            best, bd = o, d
    return best


@_helper
def _closest_pt(rt, origin, t, pred, visible):
    """_closest_p for a pure predicate that only objects of template t can
    pass (its first conjunct tests for t): the same answer over rt.objects_of(t),
    a subsequence of rt.objects() in the same order."""
    if origin < 0:
        return NONE
    best, bd = NONE, CLOSEST_START
    for o in rt.objects_of(t):
        if o == origin or rt.holder(o) >= 0:
            continue
        d = rt.body_gap(origin, o)
        if d < bd and pred(o) and (not visible or rt.sees(origin, o)):
            best, bd = o, d
    return best


@_helper
def _closest_p(rt, origin, pred, visible, pure):
    if origin < 0:
        return NONE
    best, bd = NONE, CLOSEST_START
    for o in list(rt.objects()):
        if o == origin or rt.holder(o) >= 0:
            continue
        if pure:        # order-free: test the cheap distance first
            d = rt.body_gap(origin, o)
            if d < bd and pred(o) and (not visible or rt.sees(origin, o)):
                best, bd = o, d
        else:           # the original's order (the predicate draws or acts)
            if visible and not rt.sees(origin, o):
                continue
            if not pred(o):
                continue
            d = rt.body_gap(origin, o)
            if d < bd:
                best, bd = o, d
    return best


@_helper
def _amount(rt, t):
    return float(len(rt.objects_of(t))) if t >= 0 else 0.0


@_helper
def _foreach(rt, t, body):
    if t >= 0:
        for o in list(rt.objects_of(t)):
            body(o)


@_helper
def _for(n, body):
    c = n
    while c > 0.0:
        body()
        c -= 1.0


@_helper
def _damage(rt, target, amount, source):
    if target >= 0:
        rt.damage(target, amount, source)


@_helper
def _destroy(rt, o):
    if o >= 0:
        rt.destroy(o)


@_helper
def _throw(rt, o, v):
    if o >= 0:
        rt.throw(o, v[0], v[1])


@_helper
def _position(rt, o, x, y):
    if o >= 0:
        rt.set_position(o, x, y)


@_helper
def _position_v(rt, o, v):
    if o >= 0:
        rt.set_position(o, v[0], v[1])


@_helper
def _put_on(rt, item, holder):
    if item >= 0 and holder >= 0:
        rt.put_on(item, holder)


@_helper
def _directions(rt, me):
    hx, hy = rt.heading(me)
    return hx * ROT_C - hy * ROT_S, hx * ROT_S + hy * ROT_C


@_helper
def _best(f, ux, uy):
    """max * argmax over the 32 values in order: strict > from -1e6 (ties to
    the first), NaN never wins."""
    if type(f) is not np.ndarray or f.shape != (NUM_RAYS,):
        f = np.broadcast_to(np.asarray(f, dtype=float), (NUM_RAYS,))
    i = int(f.argmax())
    m = float(f[i])
    if m != m:                          # argmax stops at the first NaN
        f = np.where(f != f, -INF, f)
        i = int(f.argmax())
        m = float(f[i])
    if not m > MAX_DIRECTION_START:
        return ZERO
    return (m * float(ux[i]), m * float(uy[i]))


_DIRS: dict = {}
# the directions entry _maxdir_vec handed out last: [ux, uy, their _unit_v,
# their gap directions] (the last two computed on first use): a body's bare
# (raydist #0) or (gap #0) normalises and rotates them once per heading
_CUR = [None]


@_helper
def _dirs_of(hx, hy):
    """maxDirection's 32 directions around the heading (hx, hy), as read-only
    arrays kept per heading with their derived arrays (a zero component is
    never cached: -0.0 and 0.0 are one key but give different signs)."""
    key = (hx, hy)
    got = _DIRS.get(key)
    if got is None:
        ux = hx * ROT_C - hy * ROT_S
        uy = hx * ROT_S + hy * ROT_C
        ux.setflags(write=False)
        uy.setflags(write=False)
        got = [ux, uy, None, None, None]
        if hx != 0.0 and hy != 0.0:
            if len(_DIRS) >= 256:
                _DIRS.clear()
            _DIRS[key] = got
    return got


@_helper
def _maxdir_vec(rt, me, body):
    hx, hy = rt.heading(me)
    entry = _dirs_of(hx, hy)
    ux = entry[0]
    uy = entry[1]
    _CUR[0] = entry
    with np.errstate(all="ignore"):
        f = body((ux, uy))
    return _best(f, ux, uy)


@_helper
def _maxdir_loop(rt, me, body):
    ux, uy = _directions(rt, me)
    best, arg = MAX_DIRECTION_START, None
    for n in range(NUM_RAYS):
        x, y = float(ux[n]), float(uy[n])
        f = body((x, y))
        if f > best:
            best, arg = f, (x, y)
    if arg is None:
        return ZERO
    return (best * arg[0], best * arg[1])


# ---------------------------------------------------------------------------
# array helpers (inside a vectorised maxDirection body)
# ---------------------------------------------------------------------------

@_helper
def _normed(x, y):
    n = np.sqrt(x * x + y * y)
    return x / n, y / n


@_helper
def _normed_v(v):
    """(x / |v|, y / |v|), kept for maxDirection's own directions."""
    x, y = v
    e = _CUR[0]
    if e is not None and x is e[0] and y is e[1]:
        got = e[4]
        if got is None:
            got = e[4] = _normed(x, y)
        return got
    return _normed(x, y)


@_helper
def _alignment_v(a, b):
    nax, nay = _normed_v(a)
    nbx, nby = _normed_v(b)
    d = nax * nbx + nay * nby
    base = 0.5 * (1.0 + d)
    ok = base >= 0.0
    return np.where(ok, np.sqrt(np.sqrt(np.where(ok, base, 0.0))), NAN)


_SHAPE = (NUM_RAYS,)


@_helper
def _unit_v(v):
    """(ux, uy, small, nan) for an array vector: small/nan are None when no
    direction is near-zero/non-finite, else bool masks (those directions get
    a placeholder (1, 0) to sweep)."""
    x, y = v
    e = _CUR[0]
    if e is not None and x is e[0] and y is e[1]:       # maxDirection's own directions
        got = e[2]
        if got is None:
            got = e[2] = _unit_v_arrays(x, y)
        return got
    return _unit_v_arrays(x, y)


@_helper
def _unit_v_arrays(x, y):
    if type(x) is not np.ndarray or x.shape != _SHAPE:
        x = np.broadcast_to(np.asarray(x, dtype=float), _SHAPE)
    if type(y) is not np.ndarray or y.shape != _SHAPE:
        y = np.broadcast_to(np.asarray(y, dtype=float), _SHAPE)
    sq = x * x + y * y
    if sq.min() >= ZERO_SQ and sq.max() < INF:
        n = np.sqrt(sq)
        ux = x / n
        uy = y / n
        ux.setflags(write=False)
        uy.setflags(write=False)
        return ux, uy, None, None
    small = sq < ZERO_SQ
    nan = ~(sq < INF) & ~small
    bad = small | nan
    n = np.sqrt(np.where(bad, 1.0, sq))
    return np.where(bad, 1.0, x / n), np.where(bad, 0.0, y / n), small, nan


@_helper
def _rundist_v(rt, me, ux, uy, ray, t):
    """rundist over the 32 directions (runs inside np.errstate(all="ignore"))."""
    px, py = rt.pos(me)
    rs = rt.radius(me)
    points, rq, sq_ = _targets(rt, t)
    best = 1e6
    if points:
        q = np.array(points, dtype=float)
        D = rs + rq
        D2 = D * D
        dx = px - q[:, 0]
        dy = py - q[:, 1]
        dsq = dx * dx + dy * dy
        if (dsq <= D2).any():
            return np.zeros(NUM_RAYS)
        k = sq_ / rt.speed(me)
        omk2 = 1.0 - k * k
        if omk2 != 0.0:         # k = 1: every f is 0/0 = NaN, which never lowers the min
            dot = dx[:, None] * ux + dy[:, None] * uy
            kd = k * D
            kdm = kd - dot
            disc = kdm * kdm - (omk2 * (dsq - D2))[:, None]
            f = (kdm - np.sqrt(disc)) / omk2
            best = np.where((dot < kd) & (disc >= 0.0), f, 1e6).min(axis=0)
    R = 0.25 * (rt.width + rt.height)
    rr = R - rs
    dot = ux * px + uy * py
    disc = dot * dot + rr * rr - (px * px + py * py)
    circ = np.sqrt(disc) - dot                      # NaN where the line misses the circle
    return np.minimum(circ, np.minimum(best, ray))  # NaN propagates (MathF.Min)


_LAST_GAP = [None, None]


@_helper
def _gap_dirs(u):
    """gap's 96 directions for the unit directions u (ux, uy, ...): u, u
    rotated by -2pi/128, u rotated by +2pi/128, concatenated (kept for the
    last u seen: maxDirection's own directions once per heading)."""
    e = _CUR[0]
    if e is not None and u is e[2]:     # maxDirection's own (normalised) directions
        got = e[3]
        if got is None:
            got = e[3] = _gap_arrays(u)
        return got
    lg = _LAST_GAP
    if lg[0] is u:
        return lg[1]
    got = _gap_arrays(u)
    lg[0] = u
    lg[1] = got
    return got


@_helper
def _gap_arrays(u):
    ux, uy = u[0], u[1]
    gx = np.concatenate((ux, ux * _GC + uy * _GS, ux * _GC - uy * _GS))
    gy = np.concatenate((uy, uy * _GC - ux * _GS, ux * _GS + uy * _GC))
    gx.setflags(write=False)
    gy.setflags(write=False)
    return gx, gy


@_helper
def _rays_v(rt, me, *requests):
    """Every ray request of one maxDirection body in one rt.sweep call.
    A request is (kind, vector, template): kind 0 raydist, 1 gap, 2 rundist."""
    if len(requests) == 1 and requests[0][0] == 0:      # one raydist
        ux, uy, small, nan = _unit_v(requests[0][1])
        r = rt.sweep(me, ux, uy)
        if small is not None:
            r = np.where(small, -1.0, np.where(nan, NAN, r))
        return [r]
    units = []
    xs, ys = [], []
    for kind, v, _t in requests:
        u = _unit_v(v)
        units.append(u)
        ux, uy = u[0], u[1]
        if kind == 1:
            gx, gy = _gap_dirs(u)
            xs.append(gx)
            ys.append(gy)
        else:
            xs.append(ux)
            ys.append(uy)
    if len(xs) == 1:
        t = rt.sweep(me, xs[0], ys[0])
    else:
        t = rt.sweep(me, np.concatenate(xs), np.concatenate(ys))
    out = []
    at = 0
    for (kind, _v, tmpl), (ux, uy, small, nan) in zip(requests, units):
        d = t[at:at + NUM_RAYS]
        at += NUM_RAYS
        if kind == 1:
            dl = t[at:at + NUM_RAYS]
            dr = t[at + NUM_RAYS:at + 2 * NUM_RAYS]
            at += 2 * NUM_RAYS
            r = np.maximum(np.abs(d - dl), np.abs(d - dr))
        elif kind == 2:
            r = _rundist_v(rt, me, ux, uy, d, tmpl)
        else:
            r = d
        if small is not None:
            r = np.where(small, -1.0, np.where(nan, NAN, r))
        out.append(r)
    return out


# ---------------------------------------------------------------------------
# code generation
# ---------------------------------------------------------------------------

# Rules compiled by filling their arguments' source, in order, into a template
# (dsl.forms' scalar column; HAND rows are written by ScalarGen.rule).
_TEMPLATES_N = {op: (f.scalar, f.scalar.count("{}")) for op, f in FORMS.items() if f.scalar != HAND}


class _NotVector(Exception):
    """This maxDirection body needs the scalar loop."""


class ScalarGen:
    """The scalar form's code generator (dsl.branches' probe compiler extends it)."""
    def __init__(self, res):
        self.res = res
        self.n = 0
        self.consts: dict[str, object] = {}
        self.batch: list = []
        self.batch_name = ""

    def tmp(self) -> str:
        self.n += 1
        return f"_t{self.n}"

    def const(self, value) -> str:
        name = f"_c{len(self.consts)}"
        self.consts[name] = value
        return name

    def kind(self, node, bs):
        return self.res.get(node, bs)

    # --- purity / dependence ------------------------------------------------------
    def impure(self, node: Node, bs: tuple) -> bool:
        """Whether evaluating node draws random numbers or has effects."""
        return impure(node, self.res, bs)

    @staticmethod
    def depends(node: Node, level: int) -> bool:
        name = f"#{level}"
        return any(n.op == name and not n.args for n in node.walk())

    # --- scalar expressions ---------------------------------------------------------
    def expr(self, node: Node, bs: tuple, vec: int | None = None) -> str:
        """Python source of node's value. vec: the level of the maxDirection
        binder being vectorised (its value is a pair of arrays), or None."""
        if vec is not None and self.depends(node, vec):
            return self.vexpr(node, bs, vec)
        kind, data, t = self.kind(node, bs)
        if kind == "var":
            return f"b{data}"
        if kind == "num":
            return repr(data) if math.isfinite(data) else self.const(data)
        if kind == "tile":
            return repr(data)
        if kind == "load":
            return f"rt.load(me, {data})"
        if kind == "template":
            return str(data)
        if kind == "hole":
            raise DslError("a hole cannot be compiled; fill it first")
        return self.rule(node, data, bs)

    def rule(self, node: Node, r, bs: tuple, vec: int | None = None) -> str:
        op = r.op
        args = node.args

        def a(k):
            return self.expr(args[k], bs, vec)

        if op == "DBVAR":
            raise AssertionError("unreachable")
        simple = _TEMPLATES_N.get(op)
        if simple is not None:
            text, n = simple
            return text.format(*[a(k) for k in range(n)])
        if op == "SQUARE":
            t = self.tmp()
            return f"(({t} := {a(0)}) * {t})"
        if op == "ALIGNMENT_VV":
            fn = "_alignment_v" if vec is not None else "_alignment"
            return f"{fn}({a(0)}, {a(1)})"
        if op == "CONSTANT":
            return repr(CONSTANT)
        if op == "DIR":
            if args[0].op == "self" and not args[0].args:
                return "rt.heading(me)"
            return f"_dir(rt, {a(0)})"
        if op == "LEFT":
            t = self.tmp()
            return f"(-({t} := {a(0)})[1], {t}[0])"
        if op == "RIGHT":
            t = self.tmp()
            return f"(({t} := {a(0)})[1], -{t}[0])"
        if op in ("MINUS_VV", "PLUS_VV"):
            s = "-" if op == "MINUS_VV" else "+"
            p, q = self.tmp(), self.tmp()
            return f"(({p} := {a(0)})[0] {s} ({q} := {a(1)})[0], {p}[1] {s} {q}[1])"
        if op == "MAX_DIRECTION":
            return self.maxdir(node, bs)
        if op in ("IF_U", "IF"):
            return self.if_(node, r, bs)
        if op == "ALIGNED":
            p, q = self.tmp(), self.tmp()
            return f"(({p} := {a(0)})[0] * ({q} := {a(1)})[0] + {p}[1] * {q}[1] > 0.0)"
        if op == "SEQ":
            return "(" + ", ".join(a(k) for k in range(len(args))) + ")[-1]"
        if op == "STORE":
            slot = self.kind(args[0], bs)[1]
            return f"rt.store(me, {slot}, {a(1)})"
        if op == "FOREACH":
            level = len(bs)
            body = self.expr(args[1], bs + (Type.OBJECT,))
            return f"_foreach(rt, {a(0)}, lambda b{level}: {body})"
        if op == "DOTPRODUCT":
            p, q = self.tmp(), self.tmp()
            return f"(({p} := {a(0)})[0] * ({q} := {a(1)})[0] + {p}[1] * {q}[1])"
        if op == "EQUIPPED":
            if args[0].op == "self" and not args[0].args:
                return "rt.equipped(me)"
            return f"_equipped(rt, {a(0)})"
        if op == "CLOSEST":
            level = len(bs)
            inner = bs + (Type.OBJECT,)
            pred = self.expr(args[1], inner)
            pure = not self.impure(args[1], inner)
            tmpl = self.template_test(args[1], inner, level) if pure else None
            if tmpl is not None:    # only objects of one template can pass
                return f"_closest_pt(rt, {a(0)}, {tmpl}, lambda b{level}: {pred}, {a(2)})"
            return f"_closest_p(rt, {a(0)}, lambda b{level}: {pred}, {a(2)}, {pure})"
        if op == "MULT_FV":
            s, v = self.tmp(), self.tmp()
            return f"(({s} := {a(0)}) * ({v} := {a(1)})[0], {s} * {v}[1])"
        if op == "X2_V":
            v = self.tmp()
            return f"(2.0 * ({v} := {a(0)})[0], 2.0 * {v}[1])"
        raise DslError(f"'{node.op}' ({op}) cannot be compiled")  # pragma: no cover

    def template_test(self, node: Node, bs: tuple, level: int):
        """The template T if node is `(== T (getTemplate #level))` (either
        side) or an `and` whose first conjunct is one, else None."""
        kind, data, _ = self.kind(node, bs)
        if kind != "rule":
            return None
        if data.op == "AND":
            return self.template_test(node.args[0], bs, level)
        if data.op != "EEQ_T":
            return None
        for x, y in (node.args, node.args[::-1]):
            kx, dx, _ = self.kind(x, bs)
            ky, dy, _ = self.kind(y, bs)
            if kx == "template" and ky == "rule" and dy.op == "GET_TEMPLATE":
                kv, dv, _ = self.kind(y.args[0], bs)
                if kv == "var" and dv == level and isinstance(dx, int) and dx >= 0:
                    return dx
        return None

    def if_(self, node: Node, r, bs: tuple) -> str:
        args = node.args
        cond = self.expr(args[0], bs)
        action = r.op == "IF_U"

        def branch(k):
            if k >= len(args):
                return "PASS" if action else "None"
            src = self.expr(args[k], bs)
            if action and self.kind(args[k], bs)[2] is not Type.ACTION:
                return f"({src}, PASS)[1]"          # a statement branch yields PASS
            return src

        return f"({branch(1)} if {cond} else {branch(2)})"

    # --- maxDirection ---------------------------------------------------------------
    def maxdir(self, node: Node, bs: tuple) -> str:
        level = len(bs)
        inner = bs + (Type.VECTOR,)
        body = node.args[0]
        if not self.impure(body, inner):
            outer = (self.batch, self.batch_name)
            try:
                src = self.vbody(body, inner, level)
                return f"_maxdir_vec(rt, me, lambda b{level}: {src})"
            except _NotVector:
                pass
            finally:
                self.batch, self.batch_name = outer
        src = self.expr(body, inner)
        return f"_maxdir_loop(rt, me, lambda b{level}: {src})"

    def vbody(self, body: Node, bs: tuple, level: int) -> str:
        """The array form of a maxDirection body: the arguments of its
        independent rays first, then one rt.sweep for all of them, then the
        expression."""
        self.batch = []
        self.batch_name = self.tmp().replace("_t", "_rr")
        src = self.expr(body, bs, level)
        if not self.batch:
            return src
        parts = [f"({name} := {arg})" for name, arg, _k, _t in self.batch]
        reqs = ", ".join(f"({k}, {name}, {t})" for name, _a, k, t in self.batch)
        return "(" + ", ".join(parts) + f", ({self.batch_name} := _rays_v(rt, me, {reqs})), {src})[-1]"

    def vexpr(self, node: Node, bs: tuple, level: int) -> str:
        """Array form of a node that depends on binder `level`."""
        kind, data, t = self.kind(node, bs)
        if kind == "var":
            return f"b{data}"
        if kind != "rule" or data.op not in _VEC_OPS:
            raise _NotVector
        op = data.op
        if op in _RAY_KIND:
            arg = node.args[0]
            nested = any(n.args and n.op in _RAY_NAMES and self.depends(n, level)
                         for n in arg.walk())
            argsrc = self.expr(arg, bs, level)
            tmpl = self.expr(node.args[1], bs, level) if op == "RUNDIST" else "None"
            if nested:      # a ray of a ray: its own call, after the batch
                return f"_rays_v(rt, me, ({_RAY_KIND[op]}, {argsrc}, {tmpl}))[0]"
            name = self.tmp()
            self.batch.append((name, argsrc, _RAY_KIND[op], tmpl))
            return f"{self.batch_name}[{len(self.batch) - 1}]"
        return self.rule(node, data, bs, level)


def _compile_source(node: Node, res, env: Env) -> tuple[str, dict]:
    gen = ScalarGen(res)
    body = gen.expr(node, env.binders)
    lines = ["def _program(rt, me, binders=()):"]
    if env.binders:
        names = ", ".join(f"b{k}" for k in range(len(env.binders)))
        lines.append(f"    {names}, = binders")
    lines.append(f"    return {body}")
    return "\n".join(lines) + "\n", gen.consts


_CACHE: dict = {}
_CACHE_SIZE = 4096


def compile_expr(node: Node, env: Env, *, expected: Type | None = None,
                 origin: str = "program", source: str | None = None):
    """Type-check `node` in `env` and compile it to
    `fn(rt, me, binders=()) -> value` (`binders` holds the values of the
    root binders `env.binders`, e.g. `(other,)` for an onCollision handler).
    Raises DslError if the program is ill-typed or has a hole.
    `fn.source` is the generated Python text, `fn.type` the program's type.
    Compiled functions are pure code and cached by (tree, env, expected)."""
    key = (node, env.key, expected)
    fn = _CACHE.get(key)
    if fn is not None:
        return fn
    root_type, res = analyse(node, env, expected, source=source, origin=origin)
    if any(n.op == "HOLE" for n in node.walk()):
        line, col = node.pos if node.pos else (None, None)
        raise DslError("a program with a hole cannot be compiled; fill the hole first",
                       source=source, line=line, col=col, origin=origin)
    text, consts = _compile_source(node, res, env)
    namespace = dict(HELPERS)
    namespace.update(consts)
    try:
        code = compile(text, f"<dsl: {to_text(node)[:60]}>", "exec")
    except (SyntaxError, RecursionError, MemoryError) as exc:   # pathological depth
        raise DslError(f"program too deep to compile ({type(exc).__name__})",
                       origin=origin) from None
    exec(code, namespace)
    fn = namespace["_program"]
    fn.source = text
    fn.type = root_type
    fn.node = node
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.clear()
    _CACHE[key] = fn
    return fn
