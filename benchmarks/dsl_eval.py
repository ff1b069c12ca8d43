"""Compiled DSL programs against hand-written Python functions that compute
the same actions over the same Runtime, measured in the same run.

    python benchmarks/dsl_eval.py [--states 300] [--repeats 5] [--target 1.5]

Six programs from the games' own policies and scripts run on real game
states: each game's reference policy plays its first evaluation seeds and
every few frames the state is copied; each copy gets its own engine `Sim`
(the `dsl.runtime.Runtime` over the numpy state and the pybullet world).
On every state the compiled program (`Game.compile`, or the engine's own
compiled script for a non-player template) and its hand-written twin must
return the identical action (exact float equality); then both are timed
over all the states, alternately, the fastest of `--repeats` counting.

The hand-written twins use only the Runtime protocol (`rt.pos`, `rt.sweep`,
...), batch a maxDirection's rays into one `rt.sweep` call as the compiler
does, and keep the language's exact arithmetic (so the actions agree bit
for bit), but are free to do what a programmer would: compute
maxDirection's 32 directions once per call, reuse a ray array that two
maxDirections share (Lawnmower: the sweep columns show it), hoist common
subexpressions, and enter `np.errstate` once per call.

Printed per program: us per call of the hand-written and the compiled
function, their ratio, rt.sweep calls and directions per call on each side
(a counting pass), and the us per call spent inside pybullet's
`rayTestBatch` on each side (a pass with a stopwatch on it, as
benchmarks/rollout.py). The sensors a policy reads are the engine's own,
stored during the frame the state was copied after. Before each call the
Sim's per-frame ray cache is cleared (it would otherwise answer repeated
timings for free); both sides pay that equally.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.rollout import close_quietly, ray_clock  # noqa: E402
from beyond_grid.engine import Game, Sim  # noqa: E402
from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.registry import load_game_spec  # noqa: E402
from dsl.grammar import (  # noqa: E402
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

NAN = float("nan")
INF = float("inf")
ZERO = (0.0, 0.0)

# maxDirection's 32 directions: offsets 0, +1, -1, ..., +15, -15, +16 steps from the heading
_OFFSETS = list(DIRECTION_ORDER)
COS = np.array([math.cos(k * DIRECTION_STEP) for k in _OFFSETS])
SIN = np.array([math.sin(k * DIRECTION_STEP) for k in _OFFSETS])
GC, GS = math.cos(GAP_ANGLE), math.sin(GAP_ANGLE)


# --- the hand-written building blocks ---------------------------------------------------------

def go(x, y):
    return (0, False, x, y) if x == 0.0 and y == 0.0 else (1, False, x, y)


def goto(rt, me, o):
    if o < 0:
        return (0, False, 0.0, 0.0)
    gx, gy = rt.pos(o)
    sx, sy = rt.pos(me)
    vx = gx - sx
    vy = gy - sy
    if vx == 0.0 and vy == 0.0:
        return (0, False, vx, vy)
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


def to(rt, me, o):
    if o < 0 or o == rt.equipped(me):
        return ZERO
    gx, gy = rt.pos(o)
    sx, sy = rt.pos(me)
    vx, vy = gx - sx, gy - sy
    n = math.sqrt(vx * vx + vy * vy)
    if n < COINCIDENT:
        return ZERO
    return (vx / n, vy / n)


def from_(rt, me, o):
    if o < 0 or o == rt.equipped(me):
        return ZERO
    gx, gy = rt.pos(o)
    sx, sy = rt.pos(me)
    vx, vy = gx - sx, gy - sy
    n = math.sqrt(vx * vx + vy * vy)
    if n < COINCIDENT:
        return rt.heading(me)
    return (-vx / n, -vy / n)


def distance(rt, a, b):
    if a < 0 or b < 0:
        return rt.width + rt.height
    return rt.body_gap(a, b) - NEAR_DISTANCE


def raydist(rt, me, x, y):
    sq = x * x + y * y
    if sq < ZERO_SQ:
        return -1.0
    if not sq < INF:
        return NAN
    n = math.sqrt(sq)
    return float(rt.sweep(me, x / n, y / n))


def rundist(rt, me, x, y, t):
    """(rundist (x, y) T), scalar."""
    sq = x * x + y * y
    if sq < ZERO_SQ:
        return -1.0
    if not sq < INF:
        return NAN
    n = math.sqrt(sq)
    ux, uy = x / n, y / n
    px, py = rt.pos(me)
    rs = rt.radius(me)
    best = 1e6
    objs = rt.objects_of(t)
    if objs:
        D = rs + rt.radius(objs[0])
        D2 = D * D
        k = rt.speed(objs[0]) / rt.speed(me)
        omk2 = 1.0 - k * k
        kd = k * D
        for q in objs:
            qx, qy = rt.pos(q)
            dx, dy = px - qx, py - qy
            dsq = dx * dx + dy * dy
            if dsq <= D2:
                return 0.0
            if omk2 == 0.0:        # k = 1: every interception is 0/0, never lower
                continue
            dot = dx * ux + dy * uy
            kdm = kd - dot
            disc = kdm * kdm - omk2 * (dsq - D2)
            if dot < kd and disc >= 0.0:
                f = (kdm - math.sqrt(disc)) / omk2
                if f < best:
                    best = f
    ray = float(rt.sweep(me, ux, uy))
    rr = 0.25 * (rt.width + rt.height) - rs
    dot = ux * px + uy * py
    disc = dot * dot + rr * rr - (px * px + py * py)
    circ = -dot + math.sqrt(disc) if disc >= 0.0 else NAN
    if best != best or ray != ray:
        m = NAN
    else:
        m = best if best < ray else ray
    if circ != circ or m != m:
        return NAN
    return circ if circ < m else m


def directions(rt, me):
    """maxDirection's directions (raw, as the binder sees them) and their
    normalised copies (what the rays sweep along)."""
    hx, hy = rt.heading(me)
    ux = hx * COS - hy * SIN
    uy = hx * SIN + hy * COS
    n = np.sqrt(ux * ux + uy * uy)
    return ux, uy, ux / n, uy / n


def unit_v(x, y):
    """An array vector normalised; (nx, ny, small, nan) with masks None when clean."""
    sq = x * x + y * y
    if sq.min() >= ZERO_SQ and sq.max() < INF:
        n = np.sqrt(sq)
        return x / n, y / n, None, None
    small = sq < ZERO_SQ
    nan = ~(sq < INF) & ~small
    bad = small | nan
    n = np.sqrt(np.where(bad, 1.0, sq))
    return np.where(bad, 1.0, x / n), np.where(bad, 0.0, y / n), small, nan


def raydist_v(rt, me, x, y):
    nx, ny, small, nan = unit_v(x, y)
    d = rt.sweep(me, nx, ny)
    if small is not None:
        d = np.where(small, -1.0, np.where(nan, NAN, d))
    return d


def rundist_v(rt, me, nx, ny, ray, t):
    """rundist over the 32 normalised directions, given their raydist."""
    px, py = rt.pos(me)
    rs = rt.radius(me)
    best = 1e6
    objs = rt.objects_of(t)
    if objs:
        q = np.array([rt.pos(o) for o in objs])
        D = rs + rt.radius(objs[0])
        D2 = D * D
        dx = px - q[:, 0]
        dy = py - q[:, 1]
        dsq = dx * dx + dy * dy
        if (dsq <= D2).any():
            return np.zeros(NUM_RAYS)
        k = rt.speed(objs[0]) / rt.speed(me)
        omk2 = 1.0 - k * k
        if omk2 != 0.0:
            dot = dx[:, None] * nx + dy[:, None] * ny
            kd = k * D
            kdm = kd - dot
            disc = kdm * kdm - (omk2 * (dsq - D2))[:, None]
            f = (kdm - np.sqrt(disc)) / omk2
            best = np.where((dot < kd) & (disc >= 0.0), f, 1e6).min(axis=0)
    rr = 0.25 * (rt.width + rt.height) - rs
    dot = nx * px + ny * py
    disc = dot * dot + rr * rr - (px * px + py * py)
    return np.minimum(np.sqrt(disc) - dot, np.minimum(best, ray))


def gap_v(rt, me, nx, ny):
    """gap over normalised directions: one sweep of 3 x 32 rays."""
    t = rt.sweep(me, np.concatenate((nx, nx * GC + ny * GS, nx * GC - ny * GS)),
                 np.concatenate((ny, ny * GC - nx * GS, nx * GS + ny * GC)))
    d = t[:NUM_RAYS]
    return np.maximum(np.abs(d - t[NUM_RAYS:2 * NUM_RAYS]), np.abs(d - t[2 * NUM_RAYS:]))


def alignment_v(ax, ay, la, bx, by):
    """alignment of the raw directions (ax, ay), |a| = la, with a scalar vector."""
    lb = math.sqrt(bx * bx + by * by)
    if lb == 0.0:
        return np.full(NUM_RAYS, NAN)
    d = (ax / la) * (bx / lb) + (ay / la) * (by / lb)
    base = 0.5 * (1.0 + d)
    return np.where(base >= 0.0, np.sqrt(np.sqrt(np.where(base >= 0.0, base, 0.0))), NAN)


def best(f, ux, uy):
    """maxDirection's result: max x argmax, first of ties, NaN never wins."""
    i = int(f.argmax())
    m = float(f[i])
    if m != m:
        f = np.where(f != f, -INF, f)
        i = int(f.argmax())
        m = float(f[i])
    if not m > MAX_DIRECTION_START:
        return ZERO
    return (m * float(ux[i]), m * float(uy[i]))


# --- the programs and their hand-written twins ---------------------------------------------------
# Each hand function is made for one game (slot and template numbers bound when the case is built).

MOUSECATS = ("(if (< constant (rundist (dir self) Cat)) (go (- (left (maxDirection (rundist #0 Cat))) "
             "(maxDirection (raydist (left (- (dir cat) #0)))))) (if (< (raydist (dir self)) "
             "(x2 (raydist (to cat)))) (if (< constant (rundist (to cat) Cat)) (goto cat) "
             "(go (maxDirection (rundist #0 Cat)))) (go (dir self))))")


def mousecats_hand(CAT, CAT_T):
    def policy(rt, me, binders=()):
        cat = rt.load(me, CAT)
        hx, hy = rt.heading(me)
        if CONSTANT < rundist(rt, me, hx, hy, CAT_T):
            ux, uy, nx, ny = directions(rt, me)
            with np.errstate(all="ignore"):
                ax, ay = best(rundist_v(rt, me, nx, ny, rt.sweep(me, nx, ny), CAT_T), ux, uy)
                cx, cy = ZERO if cat < 0 else rt.heading(cat)
                bx, by = best(raydist_v(rt, me, -(cy - uy), cx - ux), ux, uy)
            return go(-ay - bx, ax - by)
        tx, ty = to(rt, me, cat)
        if raydist(rt, me, hx, hy) < 2.0 * raydist(rt, me, tx, ty):
            if CONSTANT < rundist(rt, me, tx, ty, CAT_T):
                return goto(rt, me, cat)
            ux, uy, nx, ny = directions(rt, me)
            with np.errstate(all="ignore"):
                return go(*best(rundist_v(rt, me, nx, ny, rt.sweep(me, nx, ny), CAT_T), ux, uy))
        return go(hx, hy)
    return policy


CHASE = ("(if (< (raydist (to goal)) (x2 (raydist (dir self)))) (go (- (dir goal) (to goal))) "
         "(if (< constant (raydist (dir self))) (go (- (dir goal) (dir self))) (goto goal)))")


def chase_hand(GOAL):
    def policy(rt, me, binders=()):
        goal = rt.load(me, GOAL)
        hx, hy = rt.heading(me)
        tx, ty = to(rt, me, goal)
        ahead = raydist(rt, me, hx, hy)
        gx, gy = ZERO if goal < 0 else rt.heading(goal)
        if raydist(rt, me, tx, ty) < 2.0 * ahead:
            return go(gx - tx, gy - ty)
        if CONSTANT < ahead:
            return go(gx - hx, gy - hy)
        return goto(rt, me, goal)
    return policy


HIDE_CITIZEN = ("(if (sees self ghost) (goto ghost) (go (- (maxDirection (* (gap #0) "
                "(* (alignment #0 (dir self)) (alignment #0 (to ghost))))) (dir self))))")


def hide_citizen_hand(GHOST):
    def script(rt, me, binders=()):
        ghost = rt.load(me, GHOST)
        if ghost >= 0 and rt.line_of_sight(me, ghost):
            return goto(rt, me, ghost)
        hx, hy = rt.heading(me)
        ux, uy, nx, ny = directions(rt, me)
        la = np.sqrt(ux * ux + uy * uy)
        tx, ty = to(rt, me, ghost)
        with np.errstate(all="ignore"):
            f = gap_v(rt, me, nx, ny) * (alignment_v(ux, uy, la, hx, hy) *
                                         alignment_v(ux, uy, la, tx, ty))
            mx, my = best(f, ux, uy)
        return go(mx - hx, my - hy)
    return script


PATHFINDING = ("(if (< constant (x2 (raydist (dir self)))) (goto goal) (if (< (distance self goal) "
               "(x2 (raydist (to goal)))) (goto goal) (go (maxDirection (* (raydist #0) "
               "(* (alignment #0 (to goal)) (alignment #0 (- (right (to goal)) (from goal)))))))))")


def pathfinding_hand(GOAL):
    def policy(rt, me, binders=()):
        goal = rt.load(me, GOAL)
        hx, hy = rt.heading(me)
        if CONSTANT < 2.0 * raydist(rt, me, hx, hy):
            return goto(rt, me, goal)
        tx, ty = to(rt, me, goal)
        if distance(rt, me, goal) < 2.0 * raydist(rt, me, tx, ty):
            return goto(rt, me, goal)
        fx, fy = from_(rt, me, goal)
        ux, uy, nx, ny = directions(rt, me)
        la = np.sqrt(ux * ux + uy * uy)
        with np.errstate(all="ignore"):
            f = rt.sweep(me, nx, ny) * (alignment_v(ux, uy, la, tx, ty) *
                                        alignment_v(ux, uy, la, ty - fx, -tx - fy))
            return go(*best(f, ux, uy))
    return policy


LAWNMOWER = ("(if (tile (maxDirection (raydist #0))) (go (left (- (maxDirection (* (raydist #0) "
             "(alignment #0 (left (dir self))))) (dir self)))) (if (tile (dir self)) (go (dir self)) "
             "(go (maxDirection (raydist #0)))))")


def lawnmower_hand():
    def policy(rt, me, binders=()):
        hx, hy = rt.heading(me)
        px, py = rt.pos(me)
        ux, uy, nx, ny = directions(rt, me)
        ray = rt.sweep(me, nx, ny)              # the three maxDirections share these 32 rays
        m1x, m1y = best(ray, ux, uy)
        x, y = px + m1x, py + m1y
        if abs(x) < INF and abs(y) < INF and rt.surface(x, y) == "E":
            la = np.sqrt(ux * ux + uy * uy)
            with np.errstate(all="ignore"):
                mx, my = best(ray * alignment_v(ux, uy, la, -hy, hx), ux, uy)
            return go(-(my - hy), mx - hx)
        if rt.surface(px + hx, py + hy) == "E":
            return go(hx, hy)
        return go(m1x, m1y)
    return policy


DODGEBALL = ("(if (aligned (to target) (to ball)) (if (< (x2 constant) (distance target ball)) "
             "(if targetAhead (go (left (- (to target) (dir self)))) use) (goto ball)) "
             "(if (< constant (distance target ball)) (if targetAhead use (goto target)) "
             "(go (- (left (to ball)) (from ball)))))")


def dodgeball_hand(TARGET, BALL, AHEAD):
    def policy(rt, me, binders=()):
        target = rt.load(me, TARGET)
        ball = rt.load(me, BALL)
        tx, ty = to(rt, me, target)
        bx, by = to(rt, me, ball)
        d = distance(rt, target, ball)
        if tx * bx + ty * by > 0.0:
            if 2.0 * CONSTANT < d:
                if rt.load(me, AHEAD):
                    hx, hy = rt.heading(me)
                    return go(-(ty - hy), tx - hx)
                hx, hy = rt.heading(me)
                return (0, True, hx, hy)
            return goto(rt, me, ball)
        if CONSTANT < d:
            if rt.load(me, AHEAD):
                hx, hy = rt.heading(me)
                return (0, True, hx, hy)
            return goto(rt, me, target)
        fx, fy = from_(rt, me, ball)
        return go(-by - fx, bx - fy)
    return policy


# (label, game, template running it (None: the player), text (None: the template's own
#  script), hand-written factory, the names the factory binds: sensors, or templates)
CASES = [
    ("MouseCats reference", "MouseCats", None, MOUSECATS, mousecats_hand, ("cat", "@Cat")),
    ("Chase reference", "Chase", None, CHASE, chase_hand, ("goal",)),
    ("Hide Citizen script", "Hide", "Citizen", None, hide_citizen_hand, ("ghost",)),
    ("Pathfinding reference", "Pathfinding", None, PATHFINDING, pathfinding_hand, ("goal",)),
    ("Lawnmower reference", "Lawnmower", None, LAWNMOWER, lawnmower_hand, ()),
    ("Dodgeball reference", "Dodgeball", None, DODGEBALL, dodgeball_hand,
     ("target", "ball", "targetAhead")),
]


# --- states ------------------------------------------------------------------------------------

def _no_cache():
    pass


def _no_op(rt, me, binders=()):
    return None


def game_states(game: Game, template: int, n: int, stride: int):
    """(sim, object, clear) triples, clear emptying the Sim's ray cache:
    copies of the states the reference policy passes through, every
    `stride` frames, over the evaluation seeds in turn."""
    spec = game.spec
    policy = game.compile(spec.policies["reference"])
    out = []
    for seed in spec.seeds:
        ep = game.episode(seed, policy)
        while not ep.done and len(out) < n:
            for _ in range(stride):
                ep.step()
            objs = ep.sim.objects_of(template)
            if objs and not ep.done:
                st = ep.state.copy()
                sim = Sim(game, st)
                cache = getattr(sim, "_cache", None)
                out.append((sim, sim.objects_of(template)[0],
                            cache.clear if cache is not None else _no_cache))
        if len(out) >= n:
            break
    return out


def same(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return len(a) == len(b) and all(x == y or (x != x and y != y) for x, y in zip(a, b))


def build(case, n_states, stride):
    label, gname, tname, text, factory, names = case
    spec = load_game_spec(gname)
    game = load_game(spec, engine="pybullet")   # its internals are what this measures
    tspec = spec.player_template if tname is None else spec.template(tname)
    ti = spec.template_names.index(tspec.name)
    if tname is None:
        compiled = game.compile(text, origin=f"benchmark:{label}").fn
    else:
        compiled = game.T[ti].script          # the engine's own compiled script
        if text is not None:
            import dsl
            compiled = dsl.compile_expr(dsl.parse(text), tspec.env())
    env = tspec.env()
    # the factory's arguments: a sensor's storage slot, or "@Name" a template's index
    args = [spec.template_names.index(x[1:]) if x.startswith("@") else env.names[x][0] for x in names]
    hand = factory(*args)
    states = game_states(game, ti, n_states, stride)
    return game, compiled, hand, states


def check(label, compiled, hand, states):
    for k, (sim, me, clear) in enumerate(states):
        clear()
        got = compiled(sim, me)
        clear()
        want = hand(sim, me)
        if not same(got, want):
            raise AssertionError(f"{label}: state {k}: compiled {got} != hand-written {want}")


def count(fn, states):
    """rt.sweep calls and directions per call of fn over the states."""
    calls = rays = 0
    for sim, me, clear in states:
        inner = sim.sweep

        def counting(o, ux, uy, *a, _inner=inner, **kw):
            nonlocal calls, rays
            calls += 1
            rays += len(ux) if isinstance(ux, np.ndarray) else 1
            return _inner(o, ux, uy, *a, **kw)
        sim.sweep = counting
        try:
            clear()
            fn(sim, me)
        finally:
            del sim.sweep
    return calls / len(states), rays / len(states)


def run_once(fn, states) -> float:
    t0 = time.perf_counter()
    for sim, me, clear in states:
        clear()
        fn(sim, me)
    return time.perf_counter() - t0


def pb_time(fn, states) -> float:
    """us per call inside pybullet's rayTestBatch."""
    with ray_clock() as rc:
        run_once(fn, states)
    return 1e6 * rc.seconds / len(states)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=300, help="game states per program (default 300)")
    ap.add_argument("--stride", type=int, default=7, help="frames between copied states (default 7)")
    ap.add_argument("--repeats", type=int, default=5, help="timings per side; the fastest counts")
    ap.add_argument("--target", type=float, default=1.5, help="ratio to report as met or missed")
    args = ap.parse_args(argv)
    print(f"{'program':24s} {'states':>6s} {'hand us':>8s} {'comp us':>8s} {'ratio':>6s} "
          f"{'sweeps h/c':>11s} {'dirs h/c':>11s} {'pb us h/c':>11s}")
    ratios = []
    for case in CASES:
        label = case[0]
        game, compiled, hand, states = build(case, args.states, args.stride)
        check(label, compiled, hand, states)        # identical actions, or no comparison
        ch, rh = count(hand, states)
        cc, rc = count(compiled, states)
        run_once(hand, states)                      # warm both
        run_once(compiled, states)
        h = c = math.inf
        for _ in range(args.repeats):               # alternate, so drift hits both alike
            h = min(h, run_once(hand, states))
            c = min(c, run_once(compiled, states))
        ph, pc = pb_time(hand, states), pb_time(compiled, states)
        n = len(states)
        h, c = 1e6 * h / n, 1e6 * c / n
        ratios.append(c / h)
        print(f"{label:24s} {n:6d} {h:8.2f} {c:8.2f} {c / h:6.2f} {ch:5.2f}/{cc:<5.2f} "
              f"{rh:5.1f}/{rc:<5.1f} {ph:5.1f}/{pc:<5.1f}", flush=True)
        close_quietly(game)
    loop = min(run_once(_no_op, states) for _ in range(args.repeats))
    print(f"(both columns include the loop's own cost, a no-op through it: "
          f"{1e6 * loop / len(states):.2f} us per call)")
    geo = math.exp(sum(map(math.log, ratios)) / len(ratios))
    worst = max(ratios)
    print(f"identical actions on every state; compiled / hand-written: geometric mean {geo:.2f}, "
          f"worst {worst:.2f} (target <= {args.target}: {'met' if worst <= args.target else 'MISSED'})")


if __name__ == "__main__":
    main()
