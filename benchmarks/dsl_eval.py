"""Time per frame of compiled DSL policies against hand-written numpy/Python
functions that compute the same actions, measured in the same run.

Rays come from a cheap analytic perception (a circular room: one closed-form
expression per batch), so the figure is the cost of evaluating the policy
itself; `--toy-rays` uses the circles-and-boxes toy world instead, where ray
casting dominates both sides. Target: compiled at most 1.5x hand-written.

    python benchmarks/dsl_eval.py [--frames 3000] [--repeats 7] [--toy-rays]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dsl import Signature, compile_program  # noqa: E402
from dsl.compiler import _C, _S  # noqa: E402  (the same sampled directions)
from dsl.grammar import ALIGNED_COS  # noqa: E402
from dsl.perception import GAP, RAY  # noqa: E402
from dsl.toyworld import Circle, ToyPerception, ToyWorld  # noqa: E402

SIG = Signature.from_strings({"goal": "object", "cat": "object"}, templates=["cat"])
ROOM = 25.0
PILLAR = 4.0


class RoomPerception:
    """A character inside a circular room of radius ROOM around a round pillar
    of radius PILLAR, with two other circles (goal, cat) that rays ignore:
    the distance to the first wall in closed form."""

    def __init__(self, pos, facing, goal, cat):
        self.pos, self.facing, self.me, self.radius, self.ray_range = pos, facing, 0, 0.5, 30.0
        self._where = {0: pos, 1: goal, 2: cat}

    def obj(self, name):
        return 1 if name == "goal" else 2

    def where(self, h):
        return self._where[h]

    def heading(self, h):
        return self.facing

    def cast(self, requests):
        px, py = self.pos
        out = {}
        for key, kind, ux, uy in requests:
            b = px * ux + py * uy
            c = px * px + py * py
            d = -b + np.sqrt(b * b - c + ROOM * ROOM)
            disc = b * b - c + PILLAR * PILLAR
            near = -b - np.sqrt(np.maximum(disc, 0.0))
            d = np.where((disc > 0) & (near > 0), near, d)
            if kind == GAP:
                d = d * 0.97
            out[key] = (d, 0 * d)
        return out


# --- the programs and their hand-written twins ---------------------------------

def _unit(x, y, fx, fy):
    n = math.hypot(x, y)
    return (fx, fy) if n < 1e-9 else (x / n, y / n)


def _argmax(values):
    """First of the maxima, within the DSL's tie tolerance."""
    m = values.max()
    return int((values >= m - 1e-9 * (1.0 + abs(m))).argmax())


PATHFINDING = ("(if (< (distance self goal) (raydist (to goal))) (goto goal) "
               "(go (maxDirection (* (raydist #0) (* (alignment #0 (to goal)) "
               "(alignment #0 (- (right (to goal)) (from goal))))))))")


def pathfinding_hand(P):
    px, py = P.pos
    fx, fy = P.facing
    gx, gy = P.where(P.obj("goal"))
    tx, ty = gx - px, gy - py
    dist = math.hypot(tx, ty)
    ux, uy = _unit(tx, ty, fx, fy)
    if dist < P.cast([(0, RAY, ux, uy)])[0][0]:
        return (ux, uy, ux * fx + uy * fy >= ALIGNED_COS, False)
    DX = _C * fx - _S * fy
    DY = _S * fx + _C * fy
    wx, wy = _unit(ty + tx, -tx + ty, fx, fy)
    score = P.cast([(1, RAY, DX, DY)])[1][0] * ((DX * ux + DY * uy) * (DX * wx + DY * wy))
    i = _argmax(score)
    return (float(DX[i]), float(DY[i]), True, False)


NESTED = ("(go (maxDirection (* (gap #0) (alignment #0 "
          "(maxDirection (* (raydist #0) (alignment #0 (to goal))))))))")


def nested_hand(P):
    px, py = P.pos
    fx, fy = P.facing
    gx, gy = P.where(P.obj("goal"))
    ux, uy = _unit(gx - px, gy - py, fx, fy)
    DX = _C * fx - _S * fy
    DY = _S * fx + _C * fy
    rays = P.cast([(0, RAY, DX, DY), (1, GAP, DX, DY)])
    i = _argmax(rays[0][0] * (DX * ux + DY * uy))
    ix, iy = DX[i], DY[i]
    j = _argmax(rays[1][0] * (DX * ix + DY * iy))
    return (float(DX[j]), float(DY[j]), True, False)


FLEE = "(if (< (distance self cat) (x2 2.5)) (go (from cat)) (goto goal))"


def flee_hand(P):
    px, py = P.pos
    fx, fy = P.facing
    cx, cy = P.where(P.obj("cat"))
    if math.hypot(cx - px, cy - py) < 5.0:
        ux, uy = _unit(px - cx, py - cy, fx, fy)
        return (ux, uy, True, False)
    gx, gy = P.where(P.obj("goal"))
    dx, dy = gx - px, gy - py
    n = math.hypot(dx, dy)
    ux, uy = dx / n, dy / n
    return (ux, uy, ux * fx + uy * fy >= ALIGNED_COS, False)


OPEN_SPACE = "(if (< (raydist (dir self)) 2.5) (go (maxDirection (raydist #0))) (goto goal))"


def open_space_hand(P):
    px, py = P.pos
    fx, fy = P.facing
    ahead = P.cast([(0, RAY, fx, fy)])[0][0]
    if ahead < 2.5:
        DX = _C * fx - _S * fy
        DY = _S * fx + _C * fy
        i = _argmax(P.cast([(1, RAY, DX, DY)])[1][0])
        return (float(DX[i]), float(DY[i]), True, False)
    gx, gy = P.where(P.obj("goal"))
    dx, dy = gx - px, gy - py
    n = math.hypot(dx, dy)
    ux, uy = dx / n, dy / n
    return (ux, uy, ux * fx + uy * fy >= ALIGNED_COS, False)


CASES = [("pathfinding (paper fig.)", PATHFINDING, pathfinding_hand),
         ("nested maxDirection product", NESTED, nested_hand),
         ("flee-or-goto, no rays", FLEE, flee_hand),
         ("look ahead, then scan", OPEN_SPACE, open_space_hand)]


def frames(n, toy: bool, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        p = tuple(rng.uniform(-15, 15, 2))
        if math.hypot(*p) < PILLAR + 1:
            continue
        a = rng.uniform(0, 2 * math.pi)
        f = (math.cos(a), math.sin(a))
        g = tuple(rng.uniform(-15, 15, 2))
        c = tuple(rng.uniform(-15, 15, 2))
        if toy:
            w = ToyWorld({0: Circle(*p, 0.5, facing=f), 1: Circle(*g, 0.5), 2: Circle(*c, 0.5, template=0)},
                         boxes=[(3.0, -4.0, 4.0, 4.0), (-6.0, 5.0, 2.0, 6.0)])
            out.append(ToyPerception(w, 0, {"goal": 1, "cat": 2}))
        else:
            out.append(RoomPerception(p, f, g, c))
    return out


def time_per_frame(fn, percepts, repeats):
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for P in percepts:
            fn(P)
        best = min(best, time.perf_counter() - t0)
    return best / len(percepts) * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=3000, help="distinct perceptions per timing")
    ap.add_argument("--repeats", type=int, default=7, help="timings per side; the fastest counts")
    ap.add_argument("--toy-rays", action="store_true", help="cast rays in the circles-and-boxes toy world")
    ap.add_argument("--target", type=float, default=1.5, help="ratio to report as met or missed")
    args = ap.parse_args(argv)
    percepts = frames(args.frames, args.toy_rays)
    print(f"{'program':30s} {'hand us':>8s} {'compiled us':>12s} {'ratio':>6s}")
    ratios = []
    for name, text, hand in CASES:
        policy = compile_program(text, SIG)
        for P in percepts[:200]:  # same actions, or the comparison means nothing
            got, want = policy(P), hand(P)
            assert got[2:] == want[2:] and np.allclose(got[:2], want[:2]), (name, got, want)
        h = c = math.inf
        for _ in range(2):  # interleave so drift hits both sides alike
            h = min(h, time_per_frame(hand, percepts, args.repeats))
            c = min(c, time_per_frame(policy, percepts, args.repeats))
        ratios.append(c / h)
        print(f"{name:30s} {h:8.2f} {c:12.2f} {c / h:6.2f}")
    geo = math.exp(sum(map(math.log, ratios)) / len(ratios))
    worst = max(ratios)
    print(f"geometric mean ratio {geo:.2f}, worst {worst:.2f}; target <= {args.target}: "
          f"{'met' if worst <= args.target else 'MISSED'}")


if __name__ == "__main__":
    main()
