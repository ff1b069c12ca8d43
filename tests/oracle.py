"""A slow, direct reading of docs/dsl.md (the original's Script.Execute),
to check the compiler against: a tree-walking interpreter over `Node`s
that works out overloads from the values it meets, loops maxDirection's 32
directions one by one and casts every ray on its own. It shares no code
with `dsl.compiler` (only the Runtime protocol and the trigonometric
tables' formulas, so ties break the same way in both)."""
from __future__ import annotations

import math
import re

NAN = float("nan")
INF = float("inf")
PASS = (0, False, 0.0, 0.0)
_VAR = re.compile(r"#(\d+)$")
DELTA = math.pi / 32
GAP_DA = 2 * math.pi / 128


def _order():
    """maxDirection's offsets in evaluation order: 0, +1, -1, ..., +15, -15, +16."""
    out = [0]
    for k in range(1, 16):
        out += [k, -k]
    return out + [16]


def _mentions_var(node) -> bool:
    if _VAR.match(node.op) and not node.args:
        return True
    return any(_mentions_var(a) for a in node.args)


def _norm(v):
    x, y = v
    n = math.sqrt(x * x + y * y)
    if n == 0.0:
        return (NAN, NAN)
    return (x / n, y / n)


def _ray_unit(v):
    """A ray's direction as a unit vector, or the answer for a degenerate one:
    -1 for a (near) zero vector, NaN for a non-finite one."""
    x, y = v
    sq = x * x + y * y
    if sq < 1e-6:
        return -1.0
    if math.isnan(sq) or math.isinf(sq):
        return NAN
    n = math.sqrt(sq)
    return x / n, y / n


def _min_nan(a, b):
    return NAN if (math.isnan(a) or math.isnan(b)) else min(a, b)


class Oracle:
    def __init__(self, env, rt, me):
        self.env = env
        self.rt = rt
        self.me = me

    # ---- geometry ------------------------------------------------------------------
    def ray(self, v):
        u = _ray_unit(v)
        if isinstance(u, float):
            return u
        return float(self.rt.sweep(self.me, *u))

    def gap(self, v):
        u = _ray_unit(v)
        if isinstance(u, float):
            return u
        ux, uy = u
        c, s = math.cos(GAP_DA), math.sin(GAP_DA)
        d = float(self.rt.sweep(self.me, ux, uy))
        dl = float(self.rt.sweep(self.me, ux * c + uy * s, -ux * s + uy * c))
        dr = float(self.rt.sweep(self.me, ux * c - uy * s, ux * s + uy * c))
        a, b = abs(d - dl), abs(d - dr)
        return NAN if (math.isnan(a) or math.isnan(b)) else max(a, b)

    def rundist(self, v, t):
        rt, me = self.rt, self.me
        u = _ray_unit(v)
        if isinstance(u, float):
            return u
        ux, uy = u
        px, py = rt.pos(me)
        low = 1e6
        for o in rt.objects():
            if rt.template_of(o) != t:
                continue
            qx, qy = rt.pos(o)
            D = rt.radius(me) + rt.radius(o)
            k = rt.speed(o) / rt.speed(me)
            omk2 = 1.0 - k * k
            dx, dy = px - qx, py - qy
            dsq = dx * dx + dy * dy
            if dsq <= D * D:
                return 0.0
            dot = dx * ux + dy * uy
            kdm = k * D - dot
            disc = kdm * kdm - omk2 * (dsq - D * D)
            if dot < k * D and disc >= 0:
                num = kdm - math.sqrt(disc)
                if omk2 != 0:
                    f = num / omk2
                elif num == 0:
                    f = NAN
                else:
                    f = INF if num > 0 else -INF
                if f < low:
                    low = f
        raydist = float(rt.sweep(me, ux, uy))
        R = (rt.width + rt.height) / 4
        r = rt.radius(me)
        dot = ux * px + uy * py
        inside = dot * dot + (R - r) * (R - r) - (px * px + py * py)
        circ = -dot + math.sqrt(inside) if inside >= 0 else NAN
        return _min_nan(circ, _min_nan(low, raydist))

    def can_reach(self, goal):
        rt, me = self.rt, self.me
        small = 0.8 - (rt.radius(me) + rt.radius(goal))
        if small <= 0:
            return True
        gx, gy = rt.pos(goal)
        sx, sy = rt.pos(me)
        vx, vy = gx - sx, gy - sy
        hx, hy = rt.heading(me)
        ox, oy = 0.8 * -hy, 0.8 * hx
        return ((vx + ox) ** 2 + (vy + oy) ** 2 >= small * small
                and (vx - ox) ** 2 + (vy - oy) ** 2 >= small * small)

    # ---- evaluation ---------------------------------------------------------------------
    def ev(self, node, bs):
        rt, me, env = self.rt, self.me, self.env
        op, args = node.op, node.args
        m = _VAR.match(op)
        if m and not args:
            return bs[int(m.group(1))]
        if node.value is not None:
            return node.value
        if not args:
            if op in env.templates:
                return env.templates.index(op)
            if op in env.names:
                return rt.load(me, env.names[op][0])
        E = lambda k: self.ev(args[k], bs)   # noqa: E731
        if op == "self":
            return me
        if op == "none":
            return -1
        if op == "true":
            return True
        if op == "false":
            return False
        if op == "constant":
            return 2.5
        if op == "all":
            return 0
        if op == "allVisible":
            return 1
        if op == "use":
            h = rt.heading(me)
            return (0, True, h[0], h[1])
        if op == "go":
            v = E(0)
            return (0 if v[0] == 0 and v[1] == 0 else 1, False, v[0], v[1])
        if op == "turn":
            v = E(0)
            return (0, False, v[0], v[1])
        if op == "goto":
            o = E(0)
            if o < 0:
                return PASS
            v = (rt.pos(o)[0] - rt.pos(me)[0], rt.pos(o)[1] - rt.pos(me)[1])
            move = not (v[0] == 0 and v[1] == 0) and self.can_reach(o)
            return (1 if move else 0, False, v[0], v[1])
        if op == "if":
            c = E(0)
            if c:
                return E(1)
            if len(args) > 2:
                return E(2)
            return None
        if op == "seq":
            val = None
            for a in args:
                val = self.ev(a, bs)
            return val
        if op == "=":
            rt.store(me, env.names[args[0].op][0], E(1))
            return None
        if op == "for":
            c = E(0)
            while c > 0:
                self.ev(args[1], bs)
                c -= 1
            return None
        if op == "foreach":
            t = E(0)
            for o in list(rt.objects()):
                if rt.template_of(o) == t:
                    self.ev(args[1], bs + [o])
            return None
        if op == "not":
            return not E(0)
        if op == "and":
            a, b = E(0), E(1)
            return bool(a) and bool(b)
        if op == "or":
            a, b = E(0), E(1)
            return bool(a) or bool(b)
        if op == "==":
            return E(0) == E(1)
        if op == "<":
            return E(0) < E(1)
        if op in ("+", "-", "*") or op == "x2":
            vals = [self.ev(a, bs) for a in args]
            if op == "x2":
                v = vals[0]
                return (2 * v[0], 2 * v[1]) if isinstance(v, tuple) else 2 * v
            if op == "-" and len(vals) == 1:
                return -vals[0]
            a, b = vals
            if op == "*":
                return (a * b[0], a * b[1]) if isinstance(b, tuple) else a * b
            if isinstance(a, tuple):
                return (a[0] + b[0], a[1] + b[1]) if op == "+" else (a[0] - b[0], a[1] - b[1])
            return a + b if op == "+" else a - b
        if op == "square":
            x = E(0)
            return x * x
        if op == "distance":
            a, b = E(0), E(1)
            if a < 0 or b < 0:
                return rt.width + rt.height
            return rt.body_gap(a, b) - 0.01
        if op == "alignment":
            a, b = _norm(E(0)), _norm(E(1))
            base = 0.5 * (1 + (a[0] * b[0] + a[1] * b[1]))
            return math.sqrt(math.sqrt(base)) if base >= 0 else NAN
        if op == "dotproduct":
            a, b = E(0), E(1)
            return a[0] * b[0] + a[1] * b[1]
        if op == "aligned":
            a, b = E(0), E(1)
            return a[0] * b[0] + a[1] * b[1] > 0
        if op == "dir":
            o = E(0)
            return (0.0, 0.0) if o < 0 else tuple(rt.heading(o))
        if op == "left":
            v = E(0)
            return (-v[1], v[0])
        if op == "right":
            v = E(0)
            return (v[1], -v[0])
        if op in ("to", "from"):
            o = E(0)
            if o < 0 or o == rt.equipped(me):
                return (0.0, 0.0)
            v = (rt.pos(o)[0] - rt.pos(me)[0], rt.pos(o)[1] - rt.pos(me)[1])
            n = math.sqrt(v[0] ** 2 + v[1] ** 2)
            if n < 0.01:
                return (0.0, 0.0) if op == "to" else tuple(rt.heading(me))
            return (v[0] / n, v[1] / n) if op == "to" else (-v[0] / n, -v[1] / n)
        if op == "maxDirection":
            hx, hy = rt.heading(me)
            best, arg = -1e6, (0.0, 0.0)
            for k in _order():
                c, s = math.cos(k * DELTA), math.sin(k * DELTA)
                u = (hx * c - hy * s, hx * s + hy * c)
                f = self.ev(args[0], bs + [u])
                if f > best:
                    best, arg = f, u
            return (best * arg[0], best * arg[1]) if best > -1e6 else (0.0, 0.0)
        if op == "raydist":
            return self.ray(E(0))
        if op == "gap":
            return self.gap(E(0))
        if op == "rundist":
            v = E(0)
            return self.rundist(v, E(1))
        if op == "tile":
            v = E(0)
            x, y = rt.pos(me)[0] + v[0], rt.pos(me)[1] + v[1]
            if not (math.isfinite(x) and math.isfinite(y)):
                return False
            return rt.surface(x, y) == "E"
        if op == "near":
            a, b = E(0), E(1)
            return a >= 0 and b >= 0 and rt.body_gap(a, b) <= 0.01
        if op == "sees":
            a, b = E(0), E(1)
            return a >= 0 and b >= 0 and bool(rt.line_of_sight(a, b))
        if op == "coin":
            return rt.coin(me)
        if op == "uniform":
            lo = E(0)
            hi = E(1)
            return rt.uniform(me, lo, hi)
        if op == "randomDirection":
            return tuple(rt.random_direction(me))
        if op == "amount":
            t = E(0)
            return float(sum(1 for o in rt.objects() if rt.template_of(o) == t))
        if op in ("equipped", "holder"):
            o = E(0)
            if o < 0:
                return -1
            return rt.equipped(o) if op == "equipped" else rt.holder(o)
        if op == "getTemplate":
            return rt.template_of(E(0))
        if op == "beamcast":
            v = E(0)
            n = math.sqrt(v[0] ** 2 + v[1] ** 2)
            if not (n > 0 and math.isfinite(n)):
                return -1
            return rt.beamcast(me, v[0] / n, v[1] / n)
        if op == "closest":
            origin = E(0)
            predicate = _mentions_var(args[1])
            t = None if predicate else E(1)
            visible = E(2)
            if origin < 0:
                return -1
            best, bd = -1, 1000.0
            for o in list(rt.objects()):
                if o == origin or rt.holder(o) >= 0:
                    continue
                if not predicate and rt.template_of(o) != t:
                    continue
                if visible and not rt.sees(origin, o):
                    continue
                if predicate and not self.ev(args[1], bs + [o]):
                    continue
                d = rt.body_gap(origin, o)
                if d < bd:
                    best, bd = o, d
            return best
        if op == "changeTileTo":
            return rt.change_tile(me, E(0))
        if op == "reward":
            rt.reward(E(0))
            return None
        if op == "create":
            return rt.create(E(0))
        if op == "destroy":
            o = E(0)
            if o >= 0:
                rt.destroy(o)
            return None
        raise NotImplementedError(op)


def run(node, env, rt, me, binders=()):
    """The value of `node` for object `me` (an action's None means PASS)."""
    value = Oracle(env, rt, me).ev(node, list(binders))
    return value
