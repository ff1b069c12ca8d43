"""A numba interpreter for `dsl.bytecode` programs over a native state.

`run(code, consts, w, pc, me, st, bd, lf, lk, fe, cs)` executes a program
from `pc` for object `me` to its HALT, leaving its value in st[:width]
(the arrays are a `Scratch`'s; `evaluate(prog, w, me)` wraps it for one
`Program` and decodes the value; `Scratch.run` for a linked set's entry).
Every construct runs here: policies, sensors, scripts, handlers, lets, with
their effects written into the native state (storage, fields, the score,
the queue of destroys, the surface, creates through `native.frame.create`
and the template's lets block as a call) and their draws from its
generator. Its results are the Python engine's (`dsl.compiler`'s function
run by `beyond_grid.engine.Sim`) bit for bit: the same formulas in the
same order, IEEE float64, no fastmath (tests/test_native_vm.py compares
values on recorded states of every game, tests/test_native_effects.py the
whole state after every program of every game).

The native state is `beyond_grid.native.state.NativeState` (its layout is
documented there, built from a `State` by `native_state`).

Ray kernels. `body_hit` is `Sim._body_hit_cast` (the arena's bounds, solid
tiles, vision blockers, a target): its parts are `beyond_grid.native.geometry`'s
kernels (bound_hit, sweep: World.sweep with the exact ray rule, ray_box,
ray_circle), the same code the native World runs, on the state's geometry
tables (`state.grid(w)`, `state.rays(w, t)`).
"""
from __future__ import annotations

import math

import numpy as np

from beyond_grid.native import cache_depends_on, free_kernel
from beyond_grid.native import frame as NF
from beyond_grid.native import geometry as G
from beyond_grid.native import rng as R
from beyond_grid.native import state as _nstate
from beyond_grid.native.frame import FHP, FVX, FVY, FVZ, FZ, ISTUN
from beyond_grid.native.state import (
    C_PEND,
    FHX,
    FHY,
    FX,
    FY,
    IEQ,
    IHOLD,
    ITPL,
    LETS_UNKNOWN,
    M_BLOCKER,
    M_GOX,
    M_GOY,
    M_H,
    M_HALF_H,
    M_HALF_W,
    M_N,
    M_SOLID,
    M_W,
    SC_SCORE,
    TBLOCK,
    TBOX,
    THX,
    THY,
    TR,
    TSPEED,
    NativeState,
    grid,
    rays,
)
from dsl import bytecode as _bytecode
from dsl import compiler as _compiler
from dsl import grammar as _grammar
from dsl.bytecode import OPCODES, OPERANDS
from dsl.compiler import ROT_C, ROT_S
from dsl.grammar import (
    ALIGNMENT_POWER,
    CLOSEST_START,
    COINCIDENT,
    GAP_ANGLE,
    MAX_DIRECTION_START,
    NEAR_DISTANCE,
    NUM_RAYS,
    TURN_RADIUS,
    ZERO_SQ,
)

assert ALIGNMENT_POWER == 0.25   # sqrt(sqrt(x)), as dsl.compiler

HEARING = 0.75           # engine.HEARING
VISION_COS = -1.0        # engine.VISION_COS
GC = math.cos(GAP_ANGLE)
GS = math.sin(GAP_ANGLE)
NAN = math.nan

# Every function runs without numba's reference counting (free_kernel): so
# nothing here allocates (the caller's Scratch holds the working arrays). The
# ray path is inlined (a NativeState argument is copied at a call).
kernel = free_kernel()
inline_kernel = free_kernel(inline="always")

_ROT_C = np.ascontiguousarray(ROT_C, dtype=np.float64)
_ROT_S = np.ascontiguousarray(ROT_S, dtype=np.float64)

# opcodes as module constants (numba freezes globals at compile time)
HALT = OPCODES["HALT"]
PUSH = OPCODES["PUSH"]
SELF = OPCODES["SELF"]
LOAD = OPCODES["LOAD"]
BIND = OPCODES["BIND"]
POP = OPCODES["POP"]
JMP = OPCODES["JMP"]
JMPF = OPCODES["JMPF"]
PASS = OPCODES["PASS"]
MUL = OPCODES["MUL"]
ADD = OPCODES["ADD"]
SUB = OPCODES["SUB"]
NEG = OPCODES["NEG"]
SQUARE = OPCODES["SQUARE"]
X2 = OPCODES["X2"]
LESS = OPCODES["LESS"]
EQ = OPCODES["EQ"]
NOT = OPCODES["NOT"]
AND = OPCODES["AND"]
OR = OPCODES["OR"]
DOT = OPCODES["DOT"]
ALIGNMENT = OPCODES["ALIGNMENT"]
ALIGNED = OPCODES["ALIGNED"]
VADD = OPCODES["VADD"]
VSUB = OPCODES["VSUB"]
MULFV = OPCODES["MULFV"]
X2V = OPCODES["X2V"]
LEFT = OPCODES["LEFT"]
RIGHT = OPCODES["RIGHT"]
DIR = OPCODES["DIR"]
TO = OPCODES["TO"]
FROM = OPCODES["FROM"]
GO = OPCODES["GO"]
TURN = OPCODES["TURN"]
GOTO = OPCODES["GOTO"]
USE = OPCODES["USE"]
DISTANCE = OPCODES["DISTANCE"]
NEAR = OPCODES["NEAR"]
SEES = OPCODES["SEES"]
EQUIPPED = OPCODES["EQUIPPED"]
HOLDER = OPCODES["HOLDER"]
GETTPL = OPCODES["GETTPL"]
AMOUNT = OPCODES["AMOUNT"]
CLOSEST_T = OPCODES["CLOSEST_T"]
BEAMCAST = OPCODES["BEAMCAST"]
RAYDIST = OPCODES["RAYDIST"]
GAP = OPCODES["GAP"]
RUNDIST = OPCODES["RUNDIST"]
TILE = OPCODES["TILE"]
MD_INIT = OPCODES["MD_INIT"]
MD_NEXT = OPCODES["MD_NEXT"]
CP_INIT = OPCODES["CP_INIT"]
CP_NEXT = OPCODES["CP_NEXT"]
FOR_INIT = OPCODES["FOR_INIT"]
FOR_NEXT = OPCODES["FOR_NEXT"]
FE_INIT = OPCODES["FE_INIT"]
FE_NEXT = OPCODES["FE_NEXT"]
STORE = OPCODES["STORE"]
REWARD = OPCODES["REWARD"]
DESTROY = OPCODES["DESTROY"]
DAMAGE = OPCODES["DAMAGE"]
THROW = OPCODES["THROW"]
POSITION = OPCODES["POSITION"]
PUTON = OPCODES["PUTON"]
DROP = OPCODES["DROP"]
CHANGE_TILE = OPCODES["CHANGE_TILE"]
PAR = OPCODES["PAR"]
COIN = OPCODES["COIN"]
UNIFORM = OPCODES["UNIFORM"]
RANDDIR = OPCODES["RANDDIR"]
CREATE = OPCODES["CREATE"]
RET = OPCODES["RET"]
_NOPS = np.array(OPERANDS, dtype=np.int64)
TILE_E = float(ord("E"))
MAX_LOOPS = _bytecode.MAX_LOOPS
MAX_BINDERS = _bytecode.MAX_BINDERS
LF = 4 + 2 * NUM_RAYS     # a loop frame: best, argmax x, y, candidate gap, 32 dx, 32 dy
LK = 7                    # index/candidate, has/origin, visible, pure, best object; closest with an
                          # impure predicate: its place in the snapshot (fe), the snapshot's length
MAX_CALLS = 8             # creates within lets within creates
CS = 4                    # a call frame: return pc, me, binder base, the created object
BINDER_BLOCK = 2 * MAX_BINDERS   # binder slots a call's programs get to themselves
THROW_SPEED = 0.2         # engine.THROW_SPEED
THROW_STUN = 15           # engine.THROW_STUN


# --- small geometry (engine.Sim / beyond_grid.movement, the same operations) ---------------------

@inline_kernel
def body_gap(w, a, b):
    F, I, tt = w.F, w.I, w.tt
    ta = I[ITPL, a]
    tb = I[ITPL, b]
    abox = tt[ta, TBOX] != 0.0
    bbox = tt[tb, TBOX] != 0.0
    if not abox:
        if not bbox:
            dx = F[FX, a] - F[FX, b]
            dy = F[FY, a] - F[FY, b]
            return math.sqrt(dx * dx + dy * dy) - tt[ta, TR] - tt[tb, TR]
        cx, cy, r = F[FX, a], F[FY, a], tt[ta, TR]
        rx, ry, hx, hy = F[FX, b], F[FY, b], tt[tb, THX], tt[tb, THY]
    elif bbox:
        ax, ay, bx, by = F[FX, a], F[FY, a], F[FX, b], F[FY, b]
        g1 = bx - tt[tb, THX] - ax - tt[ta, THX]
        g2 = ax - tt[ta, THX] - bx - tt[tb, THX]
        g3 = by - tt[tb, THY] - ay - tt[ta, THY]
        g4 = ay - tt[ta, THY] - by - tt[tb, THY]
        g = g1 if g1 > g2 else g2
        if g3 > g:
            g = g3
        return g4 if g4 > g else g
    else:
        cx, cy, r = F[FX, b], F[FY, b], tt[tb, TR]
        rx, ry, hx, hy = F[FX, a], F[FY, a], tt[ta, THX], tt[ta, THY]
    kx = rx - hx if cx < rx - hx else (rx + hx if cx > rx + hx else cx)
    ky = ry - hy if cy < ry - hy else (ry + hy if cy > ry + hy else cy)
    dx = cx - kx
    dy = cy - ky
    return math.sqrt(dx * dx + dy * dy) - r


@inline_kernel
def tile_index(u):
    """engine.tile_index: Helper.Round(u - 0.5), halves away from zero."""
    w = u - 0.5
    f = math.floor(w)
    frac = w - f
    if frac > 0.5 or (frac == 0.5 and w > 0.0):
        return int(f) + 1
    return int(f)


@inline_kernel
def tile_is_e(w, x, y):
    """1.0 where the surface tile at (x, y) is E (Sim.surface), else 0.0."""
    if abs(x) < math.inf and abs(y) < math.inf:
        j = tile_index(x + w.meta[M_GOX])
        i = tile_index(y + w.meta[M_GOY])
        if 0 <= i < w.surf.shape[0] and 0 <= j < w.surf.shape[1] and w.surf[i, j] == TILE_E:
            return 1.0
    return 0.0


@inline_kernel
def body_hit(w, o, ux, uy, target, target_template):
    """Sim._body_hit_cast: (the object hit or -1, the distance)."""
    F, I, tt, meta = w.F, w.I, w.tt, w.meta
    t0 = I[ITPL, o]
    r = tt[t0, TR]
    px = F[FX, o]
    py = F[FY, o]
    tmin = G.bound_hit(px, py, ux, uy, r, meta[M_HALF_W], meta[M_HALF_H])
    if tmin > 0.0 and meta[M_SOLID] != 0.0:
        tv = G.sweep(grid(w), rays(w, t0), px, py, ux, uy, r, tmin)
        if tv < tmin:
            tmin = tv
    hit = -1
    if target >= 0 or target_template >= 0 or meta[M_BLOCKER] != 0.0:
        n = int(meta[M_N])
        for j in range(n):
            if not w.alive[j]:
                continue
            tj = I[ITPL, j]
            if not (tt[tj, TBLOCK] != 0.0 or tj == target_template or j == target):
                continue
            if tt[tj, TBOX] != 0.0:
                t = G.ray_box(px, py, ux, uy, r, F[FX, j], F[FY, j], tt[tj, THX], tt[tj, THY])
            else:
                t = G.ray_circle(px, py, ux, uy, r, F[FX, j], F[FY, j], tt[tj, TR])
            if t >= 0.0 and t < tmin:
                tmin = t
                hit = j
    return hit, tmin


@inline_kernel
def sweep(w, o, ux, uy):
    """Runtime.sweep for one direction (no target)."""
    return body_hit(w, o, ux, uy, -1, -1)[1]


@kernel
def beamcast(w, o, ux, uy):
    """Sim.beamcast."""
    F, I, tt, meta = w.F, w.I, w.tt, w.meta
    r = tt[I[ITPL, o], TR]
    px = F[FX, o]
    py = F[FY, o]
    tmin = G.bound_hit(px, py, ux, uy, r, meta[M_HALF_W], meta[M_HALF_H])
    eq = I[IEQ, o]
    best = -1
    n = int(meta[M_N])
    for j in range(n):
        if not w.alive[j] or j == o or j == eq:
            continue
        tj = I[ITPL, j]
        if tt[tj, TBOX] != 0.0:
            t = G.ray_box(px, py, ux, uy, r, F[FX, j], F[FY, j], tt[tj, THX], tt[tj, THY])
        else:
            mx = px - F[FX, j]
            my = py - F[FY, j]
            R = r + tt[tj, TR]
            bb = 2.0 * (ux * mx + uy * my)
            c = mx * mx + my * my - R * R
            if c <= 0.0:
                t = -1.0 if bb > 0.0 else 0.0
            else:
                disc = bb * bb - 4.0 * c
                if disc < 0.0:
                    continue
                t = (-bb - math.sqrt(disc)) * 0.5
        if 0.0 <= t < tmin:
            tmin = t
            best = j
    return best


@kernel
def line_of_sight(w, a, b, hearing):
    """Sim.line_of_sight (hearing: Graphics.Sees' hearing radius)."""
    if a < 0 or b < 0:
        return False
    F = w.F
    dx = F[FX, b] - F[FX, a]
    dy = F[FY, b] - F[FY, a]
    d2 = dx * dx + dy * dy
    if hearing and d2 <= HEARING * HEARING:
        return True
    if d2 == 0.0:
        return False
    d = math.sqrt(d2)
    ux = dx / d
    uy = dy / d
    if F[FHX, a] * ux + F[FHY, a] * uy < VISION_COS:
        return False
    return body_hit(w, a, ux, uy, b, -1)[0] == b


@kernel
def sees(w, a, b):
    """Sim.sees (closest's allVisible)."""
    if a < 0 or b < 0:
        return False
    if a == b:
        return True
    if body_gap(w, a, b) <= NEAR_DISTANCE:
        return True
    return line_of_sight(w, a, b, True)


# --- the DSL's helpers (dsl.compiler's scalar forms) ---------------------------------------------

@inline_kernel
def _unit(x, y):
    """(ux, uy, status): 0 ok, -1 |v|^2 < 1e-6, 1 NaN or infinite."""
    sq = x * x + y * y
    if sq < ZERO_SQ:
        return 0.0, 0.0, -1
    if not sq < math.inf:
        return 0.0, 0.0, 1
    n = math.sqrt(sq)
    return x / n, y / n, 0


@inline_kernel
def _fmin(a, b):
    if a != a or b != b:
        return NAN
    return a if a < b else b


@inline_kernel
def raydist(w, me, x, y):
    ux, uy, bad = _unit(x, y)
    if bad != 0:
        return -1.0 if bad < 0 else NAN
    return sweep(w, me, ux, uy)


@kernel
def gap(w, me, x, y):
    ux, uy, bad = _unit(x, y)
    if bad != 0:
        return -1.0 if bad < 0 else NAN
    lx = ux * GC + uy * GS
    ly = -ux * GS + uy * GC
    rx = ux * GC - uy * GS
    ry = ux * GS + uy * GC
    dv = sweep(w, me, ux, uy)
    dl = sweep(w, me, lx, ly)
    dr = sweep(w, me, rx, ry)
    a = abs(dv - dl)
    b = abs(dv - dr)
    if a != a or b != b:
        return NAN
    return a if a > b else b


@kernel
def rundist(w, me, x, y, t):
    ux, uy, bad = _unit(x, y)
    if bad != 0:
        return -1.0 if bad < 0 else NAN
    F, I, tt, meta = w.F, w.I, w.tt, w.meta
    px = F[FX, me]
    py = F[FY, me]
    rs = tt[I[ITPL, me], TR]
    best = 1e6
    nt = tt.shape[0]
    if 0 <= t < nt:
        D = rs + tt[t, TR]
        sp = tt[I[ITPL, me], TSPEED]
        k = tt[t, TSPEED] / sp if sp != 0.0 else (NAN if tt[t, TSPEED] == 0.0 else
                                                   math.copysign(math.inf, tt[t, TSPEED]))
        omk2 = 1.0 - k * k
        n = int(meta[M_N])
        for o in range(n):
            if not w.alive[o] or I[ITPL, o] != t:
                continue
            dx = px - F[FX, o]
            dy = py - F[FY, o]
            dsq = dx * dx + dy * dy
            if dsq <= D * D:
                return 0.0
            dot = dx * ux + dy * uy
            kd = k * D
            kdm = kd - dot
            disc = kdm * kdm - omk2 * (dsq - D * D)
            if dot < kd and disc >= 0.0:
                num = kdm - math.sqrt(disc)
                if omk2 != 0.0:
                    f = num / omk2
                elif num != num or num == 0.0:
                    f = NAN
                else:
                    f = math.copysign(math.inf, num) * math.copysign(1.0, omk2)
                if f < best:
                    best = f
    ray = sweep(w, me, ux, uy)
    R = 0.25 * (meta[M_W] + meta[M_H])
    rr = R - rs
    dot = ux * px + uy * py
    disc = dot * dot + rr * rr - (px * px + py * py)
    circ = -dot + math.sqrt(disc) if disc >= 0.0 else NAN
    return _fmin(circ, _fmin(best, ray))


@kernel
def closest_t(w, origin, t, visible):
    """dsl.compiler._closest_t (Sim.closest_of's loop)."""
    if origin < 0 or not (0 <= t < w.tt.shape[0]):
        return -1
    I = w.I
    best = -1
    bd = CLOSEST_START
    n = int(w.meta[M_N])
    for o in range(n):
        if not w.alive[o] or I[ITPL, o] != t:
            continue
        if o == origin or I[IHOLD, o] >= 0:
            continue
        d = body_gap(w, origin, o)
        if d < bd and (not visible or sees(w, origin, o)):
            best = o
            bd = d
    return best


@kernel
def _next_candidate(w, origin, start, bd, visible, pure):
    """closest with a predicate: the next object from `start` to test (and
    its gap, pure only), in dsl.compiler._closest_p's order; -1 at the end."""
    I = w.I
    n = int(w.meta[M_N])
    for o in range(start, n):
        if not w.alive[o] or o == origin or I[IHOLD, o] >= 0:
            continue
        if pure:
            d = body_gap(w, origin, o)
            if d < bd:
                return o, d
        else:
            if visible and not sees(w, origin, o):
                continue
            return o, 0.0
    return -1, 0.0


@inline_kernel
def _next_listed(w, origin, fe, row, start, count, visible):
    """closest with an impure predicate: the next object of the loop's
    snapshot (fe[row, :count], the live objects when it started, as
    dsl.compiler._closest_p's `list(rt.objects())`) from place `start` to
    test, and its place; (-1, count) at the end."""
    for k in range(start, count):
        o = fe[row, k]
        if o == origin or w.I[IHOLD, o] >= 0:
            continue
        if visible and not sees(w, origin, o):
            continue
        return o, k
    return -1, count


# --- the interpreter ---------------------------------------------------------------------------

@kernel
def run(code, consts, w, pc, me, st, bd, lf, lk, fe, cs):
    """`interpret` as a call of its own (one program at a time: from Python,
    the tests and benchmarks, an env's observation); the frame loop inlines
    `interpret`."""
    return interpret(code, consts, w, pc, me, st, bd, lf, lk, fe, cs)


# Inlined where it is used: entering the interpreter as a call costs about
# 0.25 us (its prologue redoes the dispatch loop's hoisted setup), more than
# many whole programs; inlined into the frame loop (native.loop, one call
# site) that setup is paid once an episode.
@inline_kernel
def interpret(code, consts, w, pc, me, st, bd, lf, lk, fe, cs):
    """Execute `code` from `pc` for object `me` to its HALT: the value is
    left in st[:width]; returns the stack depth. Scratch, the caller's (the
    interpreter allocates nothing, so it runs without numba's reference
    counting, which costs more than a ray): st the stack, bd the binders (2
    slots a level, the root binders filled in; each call of a lets block
    gets the next BINDER_BLOCK), lf float64 (MAX_LOOPS, LF) and lk int64
    (MAX_LOOPS, LK) the loop frames, fe int64 (MAX_LOOPS, capacity) the
    objects a foreach visits, cs int64 (MAX_CALLS, CS) the calls. Effects
    write w (its arrays; the score, the queue of destroys and n in w.sc,
    w.pend, w.meta)."""
    F, I, tt, meta = w.F, w.I, w.tt, w.meta
    ld = -1
    sp = 0
    bb = 0
    ncall = 0
    while True:
        op = code[pc]
        if op == HALT:
            return sp
        elif op == PUSH:
            st[sp] = consts[code[pc + 1]]
            sp += 1
        elif op == SELF:
            st[sp] = me
            sp += 1
        elif op == LOAD:
            slot = code[pc + 1]
            for k in range(code[pc + 2]):
                st[sp] = w.sto[me, slot, k]
                sp += 1
        elif op == BIND:
            lvl = code[pc + 1]
            for k in range(code[pc + 2]):
                st[sp] = bd[bb + 2 * lvl + k]
                sp += 1
        elif op == POP:
            sp -= code[pc + 1]
        elif op == JMP:
            pc = code[pc + 1]
            continue
        elif op == JMPF:
            sp -= 1
            if st[sp] == 0.0:
                pc = code[pc + 1]
                continue
        elif op == PASS:
            st[sp] = 0.0
            st[sp + 1] = 0.0
            st[sp + 2] = 0.0
            st[sp + 3] = 0.0
            sp += 4
        # ---- floats and bools
        elif op == MUL:
            sp -= 1
            st[sp - 1] = st[sp - 1] * st[sp]
        elif op == ADD:
            sp -= 1
            st[sp - 1] = st[sp - 1] + st[sp]
        elif op == SUB:
            sp -= 1
            st[sp - 1] = st[sp - 1] - st[sp]
        elif op == NEG:
            st[sp - 1] = -st[sp - 1]
        elif op == SQUARE:
            st[sp - 1] = st[sp - 1] * st[sp - 1]
        elif op == X2:
            st[sp - 1] = 2.0 * st[sp - 1]
        elif op == LESS:
            sp -= 1
            st[sp - 1] = 1.0 if st[sp - 1] < st[sp] else 0.0
        elif op == EQ:
            sp -= 1
            st[sp - 1] = 1.0 if st[sp - 1] == st[sp] else 0.0
        elif op == NOT:
            st[sp - 1] = 1.0 if st[sp - 1] == 0.0 else 0.0
        elif op == AND:
            sp -= 1
            st[sp - 1] = 1.0 if (st[sp - 1] != 0.0 and st[sp] != 0.0) else 0.0
        elif op == OR:
            sp -= 1
            st[sp - 1] = 1.0 if (st[sp - 1] != 0.0 or st[sp] != 0.0) else 0.0
        elif op == DOT or op == ALIGNED:
            sp -= 2
            d = st[sp - 2] * st[sp] + st[sp - 1] * st[sp + 1]
            sp -= 1
            st[sp - 1] = d if op == DOT else (1.0 if d > 0.0 else 0.0)
        elif op == ALIGNMENT:
            sp -= 4
            ax, ay, bx, by = st[sp], st[sp + 1], st[sp + 2], st[sp + 3]
            la = math.sqrt(ax * ax + ay * ay)
            lb = math.sqrt(bx * bx + by * by)
            if la == 0.0 or lb == 0.0:
                v = NAN
            else:
                d = (ax / la) * (bx / lb) + (ay / la) * (by / lb)
                base = 0.5 * (1.0 + d)
                v = math.sqrt(math.sqrt(base)) if base >= 0.0 else NAN
            st[sp] = v
            sp += 1
        # ---- vectors
        elif op == VADD:
            sp -= 2
            st[sp - 2] = st[sp - 2] + st[sp]
            st[sp - 1] = st[sp - 1] + st[sp + 1]
        elif op == VSUB:
            sp -= 2
            st[sp - 2] = st[sp - 2] - st[sp]
            st[sp - 1] = st[sp - 1] - st[sp + 1]
        elif op == MULFV:
            s = st[sp - 3]
            st[sp - 3] = s * st[sp - 2]
            st[sp - 2] = s * st[sp - 1]
            sp -= 1
        elif op == X2V:
            st[sp - 2] = 2.0 * st[sp - 2]
            st[sp - 1] = 2.0 * st[sp - 1]
        elif op == LEFT:
            x = st[sp - 2]
            st[sp - 2] = -st[sp - 1]
            st[sp - 1] = x
        elif op == RIGHT:
            x = st[sp - 2]
            st[sp - 2] = st[sp - 1]
            st[sp - 1] = -x
        elif op == DIR:
            o = int(st[sp - 1])
            if o < 0:
                st[sp - 1] = 0.0
                st[sp] = 0.0
            else:
                st[sp - 1] = F[FHX, o]
                st[sp] = F[FHY, o]
            sp += 1
        elif op == TO or op == FROM:
            o = int(st[sp - 1])
            if o < 0 or o == I[IEQ, me]:
                rx, ry = 0.0, 0.0
            else:
                vx = F[FX, o] - F[FX, me]
                vy = F[FY, o] - F[FY, me]
                nn = math.sqrt(vx * vx + vy * vy)
                if nn < COINCIDENT:
                    if op == TO:
                        rx, ry = 0.0, 0.0
                    else:
                        rx, ry = F[FHX, me], F[FHY, me]
                elif op == TO:
                    rx, ry = vx / nn, vy / nn
                else:
                    rx, ry = -vx / nn, -vy / nn
            st[sp - 1] = rx
            st[sp] = ry
            sp += 1
        # ---- actions
        elif op == GO or op == TURN:
            x = st[sp - 2]
            y = st[sp - 1]
            st[sp - 2] = 0.0 if (op == TURN or (x == 0.0 and y == 0.0)) else 1.0
            st[sp - 1] = 0.0
            st[sp] = x
            st[sp + 1] = y
            sp += 2
        elif op == USE:
            st[sp] = 0.0
            st[sp + 1] = 1.0
            st[sp + 2] = F[FHX, me]
            st[sp + 3] = F[FHY, me]
            sp += 4
        elif op == GOTO:
            o = int(st[sp - 1])
            sp -= 1
            bnf = 0.0
            vx = 0.0
            vy = 0.0
            if o >= 0:
                vx = F[FX, o] - F[FX, me]
                vy = F[FY, o] - F[FY, me]
                if not (vx == 0.0 and vy == 0.0):
                    bnf = 1.0
                    small = TURN_RADIUS - (tt[I[ITPL, me], TR] + tt[I[ITPL, o], TR])
                    if small > 0.0:
                        hx = F[FHX, me]
                        hy = F[FHY, me]
                        ox = -hy * TURN_RADIUS
                        oy = hx * TURN_RADIUS
                        s2 = small * small
                        ax, ay = vx + ox, vy + oy
                        bx, by = vx - ox, vy - oy
                        if not (ax * ax + ay * ay >= s2 and bx * bx + by * by >= s2):
                            bnf = 0.0
            st[sp] = bnf
            st[sp + 1] = 0.0
            st[sp + 2] = vx
            st[sp + 3] = vy
            sp += 4
        # ---- objects and the world
        elif op == DISTANCE or op == NEAR:
            sp -= 1
            a = int(st[sp - 1])
            b = int(st[sp])
            if op == DISTANCE:
                st[sp - 1] = (meta[M_W] + meta[M_H]) if (a < 0 or b < 0) else \
                    body_gap(w, a, b) - NEAR_DISTANCE
            else:
                st[sp - 1] = 0.0 if (a < 0 or b < 0) else \
                    (1.0 if body_gap(w, a, b) <= NEAR_DISTANCE else 0.0)
        elif op == SEES:
            sp -= 1
            a = int(st[sp - 1])
            b = int(st[sp])
            st[sp - 1] = 1.0 if line_of_sight(w, a, b, False) else 0.0
        elif op == EQUIPPED:
            o = int(st[sp - 1])
            st[sp - 1] = -1.0 if o < 0 else float(I[IEQ, o])
        elif op == HOLDER:
            o = int(st[sp - 1])
            st[sp - 1] = -1.0 if o < 0 else float(I[IHOLD, o])
        elif op == GETTPL:
            o = int(st[sp - 1])
            st[sp - 1] = -1.0 if o < 0 else float(I[ITPL, o])
        elif op == AMOUNT:
            t = int(st[sp - 1])
            c = 0
            if 0 <= t < tt.shape[0]:
                for o in range(int(meta[M_N])):
                    if w.alive[o] and I[ITPL, o] == t:
                        c += 1
            st[sp - 1] = float(c)
        elif op == CLOSEST_T:
            sp -= 2
            st[sp - 1] = float(closest_t(w, int(st[sp - 1]), int(st[sp]), st[sp + 1] != 0.0))
        elif op == BEAMCAST:
            sp -= 1
            x = st[sp - 1]
            y = st[sp]
            nn = math.sqrt(x * x + y * y)
            if not (0.0 < nn < math.inf):
                st[sp - 1] = -1.0
            else:
                st[sp - 1] = float(beamcast(w, me, x / nn, y / nn))
        elif op == RAYDIST or op == GAP:
            sp -= 1
            x = st[sp - 1]
            y = st[sp]
            st[sp - 1] = raydist(w, me, x, y) if op == RAYDIST else gap(w, me, x, y)
        elif op == RUNDIST:
            sp -= 2
            st[sp - 1] = rundist(w, me, st[sp - 1], st[sp], int(st[sp + 1]))
        elif op == TILE:
            sp -= 1
            st[sp - 1] = tile_is_e(w, F[FX, me] + st[sp - 1], F[FY, me] + st[sp])
        # ---- loops
        elif op == MD_INIT:
            _room_for_a_loop(ld)
            ld += 1
            hx = F[FHX, me]
            hy = F[FHY, me]
            for k in range(NUM_RAYS):
                lf[ld, 4 + k] = hx * _ROT_C[k] - hy * _ROT_S[k]
                lf[ld, 4 + NUM_RAYS + k] = hx * _ROT_S[k] + hy * _ROT_C[k]
            lk[ld, 0] = 0
            lf[ld, 0] = MAX_DIRECTION_START
            lk[ld, 1] = 0
            lvl = code[pc + 1]
            bd[bb + 2 * lvl] = lf[ld, 4]
            bd[bb + 2 * lvl + 1] = lf[ld, 4 + NUM_RAYS]
        elif op == MD_NEXT:
            sp -= 1
            f = st[sp]
            i = lk[ld, 0]
            if f > lf[ld, 0]:
                lf[ld, 0] = f
                lf[ld, 1] = lf[ld, 4 + i]
                lf[ld, 2] = lf[ld, 4 + NUM_RAYS + i]
                lk[ld, 1] = 1
            i += 1
            if i < NUM_RAYS:
                lk[ld, 0] = i
                lvl = code[pc + 1]
                bd[bb + 2 * lvl] = lf[ld, 4 + i]
                bd[bb + 2 * lvl + 1] = lf[ld, 4 + NUM_RAYS + i]
                pc = code[pc + 2]
                continue
            if lk[ld, 1] != 0:
                st[sp] = lf[ld, 0] * lf[ld, 1]
                st[sp + 1] = lf[ld, 0] * lf[ld, 2]
            else:
                st[sp] = 0.0
                st[sp + 1] = 0.0
            sp += 2
            ld -= 1
        elif op == CP_INIT:
            sp -= 2
            origin = int(st[sp])
            visible = st[sp + 1] != 0.0
            if origin < 0:
                st[sp] = -1.0
                sp += 1
                pc = code[pc + 3]
                continue
            pure = code[pc + 2] != 0
            _room_for_a_loop(ld)
            at = 0
            count = 0
            if pure:
                o, dd = _next_candidate(w, origin, 0, CLOSEST_START, visible, pure)
            else:               # the objects when the loop starts (its predicate may create more)
                for k in range(int(meta[M_N])):
                    if w.alive[k]:
                        fe[ld + 1, count] = k
                        count += 1
                o, at = _next_listed(w, origin, fe, ld + 1, 0, count, visible)
                dd = 0.0
            if o < 0:
                st[sp] = -1.0
                sp += 1
                pc = code[pc + 3]
                continue
            ld += 1
            lk[ld, 5] = at
            lk[ld, 6] = count
            lk[ld, 1] = origin
            lk[ld, 2] = 1 if visible else 0
            lk[ld, 3] = 1 if pure else 0
            lk[ld, 4] = -1
            lf[ld, 0] = CLOSEST_START
            lk[ld, 0] = o
            lf[ld, 3] = dd
            bd[bb + 2 * code[pc + 1]] = o
        elif op == CP_NEXT:
            sp -= 1
            ok = st[sp] != 0.0
            o = lk[ld, 0]
            origin = lk[ld, 1]
            if lk[ld, 3] != 0:
                if ok and (lk[ld, 2] == 0 or sees(w, origin, o)):
                    lk[ld, 4] = o
                    lf[ld, 0] = lf[ld, 3]
            elif ok:
                dd = body_gap(w, origin, o)
                if dd < lf[ld, 0]:
                    lk[ld, 4] = o
                    lf[ld, 0] = dd
            if lk[ld, 3] != 0:
                o, dd = _next_candidate(w, origin, o + 1, lf[ld, 0], lk[ld, 2] != 0, True)
            else:
                o, at = _next_listed(w, origin, fe, ld, lk[ld, 5] + 1, lk[ld, 6], lk[ld, 2] != 0)
                lk[ld, 5] = at
                dd = 0.0
            if o >= 0:
                lk[ld, 0] = o
                lf[ld, 3] = dd
                bd[bb + 2 * code[pc + 1]] = o
                pc = code[pc + 2]
                continue
            st[sp] = float(lk[ld, 4])
            sp += 1
            ld -= 1
        # ---- statement loops
        elif op == FOR_INIT:
            sp -= 1
            c = st[sp]
            if not c > 0.0:
                pc = code[pc + 1]
                continue
            _room_for_a_loop(ld)
            ld += 1
            lf[ld, 0] = c
        elif op == FOR_NEXT:
            c = lf[ld, 0] - 1.0
            if c > 0.0:
                lf[ld, 0] = c
                pc = code[pc + 1]
                continue
            ld -= 1
        elif op == FE_INIT:
            sp -= 1
            t = int(st[sp])
            c = 0
            _room_for_a_loop(ld)
            if 0 <= t < tt.shape[0]:
                for o in range(int(meta[M_N])):
                    if w.alive[o] and I[ITPL, o] == t:
                        fe[ld + 1, c] = o
                        c += 1
            if c == 0:
                pc = code[pc + 2]
                continue
            ld += 1
            lk[ld, 0] = 0
            lk[ld, 1] = c
            bd[bb + 2 * code[pc + 1]] = fe[ld, 0]
        elif op == FE_NEXT:
            i = lk[ld, 0] + 1
            if i < lk[ld, 1]:
                lk[ld, 0] = i
                bd[bb + 2 * code[pc + 1]] = fe[ld, i]
                pc = code[pc + 2]
                continue
            ld -= 1
        # ---- effects
        elif op == STORE:
            slot = code[pc + 1]
            width = code[pc + 2]
            sp -= width
            for k in range(width):
                w.sto[me, slot, k] = st[sp + k]
        elif op == REWARD:
            sp -= 1
            w.sc[SC_SCORE] += st[sp]
        elif op == DESTROY:
            sp -= 1
            o = int(st[sp])
            if o >= 0:
                _queue(w, o)
        elif op == DAMAGE:
            sp -= 3
            o = int(st[sp])
            if o >= 0:
                h = F[FHP, o] - st[sp + 1]
                F[FHP, o] = h
                if h <= 0.0:
                    _queue(w, o)
        elif op == THROW:
            sp -= 3
            o = int(st[sp])
            if o >= 0:
                item = I[IEQ, o]
                ux = st[sp + 1]
                uy = st[sp + 2]
                if item >= 0:
                    d = math.sqrt(ux * ux + uy * uy)
                    if d != 0.0:
                        F[FVX, item] = THROW_SPEED * ux / d
                        F[FVY, item] = THROW_SPEED * uy / d
                        F[FVZ, item] = 0.0
                        I[IEQ, o] = -1
                        I[IHOLD, item] = -1
                        I[ISTUN, o] = THROW_STUN
        elif op == POSITION:
            sp -= 3
            o = int(st[sp])
            if o >= 0:
                F[FX, o] = st[sp + 1]
                F[FY, o] = st[sp + 2]
                F[FZ, o] = w.ft[I[ITPL, o], NF.TZC]
                F[FVX, o] = 0.0
                F[FVY, o] = 0.0
                F[FVZ, o] = 0.0
        elif op == PUTON:
            sp -= 2
            item = int(st[sp])
            holder = int(st[sp + 1])
            if item >= 0 and holder >= 0 and item != holder and I[IEQ, holder] < 0:
                for k in range(int(meta[M_N])):
                    if w.alive[k] and I[IEQ, k] == item:
                        I[IEQ, k] = -1
                I[IEQ, holder] = item
                I[IHOLD, item] = holder
        elif op == DROP:
            if me >= 0:
                item = I[IEQ, me]
                if item >= 0:
                    I[IEQ, me] = -1
                    I[IHOLD, item] = -1
        elif op == CHANGE_TILE:
            code_point = st[sp - 1]
            st[sp - 1] = 1.0 if _change_tile(w, me, code_point) else 0.0
        elif op == PAR:
            sp -= 2
            old = np.uint32(st[sp])
            new = np.uint32(st[sp + 1])
            surf = w.surf
            for i in range(surf.shape[0]):
                for j in range(surf.shape[1]):
                    if surf[i, j] == old:
                        surf[i, j] = new
        # ---- randomness
        elif op == COIN:
            st[sp] = 1.0 if R.next_bool(w.rng) else 0.0
            sp += 1
        elif op == UNIFORM:
            sp -= 1
            st[sp - 1] = R.uniform(w.rng, st[sp - 1], st[sp])
        elif op == RANDDIR:
            x, y = R.direction(w.rng)
            st[sp] = x
            st[sp + 1] = y
            sp += 2
        # ---- create, and its lets as a call
        elif op == CREATE:
            t = int(st[sp - 1])
            o, n = NF.create_into(F, I, w.alive, w.contact, int(meta[M_N]), w.ft, w.lsolid, w.rng, t,
                                  w.tbuf[0], w.tbuf[1])
            meta[M_N] = n
            st[sp - 1] = float(o)
            if o >= 0:
                for sl in range(w.sto.shape[1]):
                    w.sto[o, sl, 0] = w.dflt[t, sl, 0]
                    w.sto[o, sl, 1] = w.dflt[t, sl, 1]
                entry = w.lets[t]
                if entry >= 0:
                    if ncall == MAX_CALLS:
                        raise ValueError("creates nested too deep in lets")
                    cs[ncall, 0] = pc + 1
                    cs[ncall, 1] = me
                    cs[ncall, 2] = bb
                    cs[ncall, 3] = o
                    ncall += 1
                    sp -= 1
                    me = o
                    bb += BINDER_BLOCK
                    pc = entry
                    continue
                if entry == LETS_UNKNOWN:
                    raise ValueError("create: the native state has no lets blocks (link the game's programs)")
        elif op == RET:
            ncall -= 1
            pc = cs[ncall, 0]
            me = cs[ncall, 1]
            bb = cs[ncall, 2]
            st[sp] = float(cs[ncall, 3])
            sp += 1
            continue
        else:
            raise ValueError("bad opcode")
        pc += 1 + _NOPS[op]


@inline_kernel
def _room_for_a_loop(ld):
    """A loop may start at depth ld + 1 (the compiler bounds one program's
    nesting; lets called by creates add theirs on top)."""
    if ld + 1 == MAX_LOOPS:
        raise ValueError("loops nested too deep (lets within creates)")


@inline_kernel
def _queue(w, o):
    """A destroy queued (Sim.destroy, State.pending), once: the reference
    queues a repeat and then skips it (Sim._destroys), so the frame ends
    the same, and the queue stays within the state's capacity."""
    k = w.cnt[C_PEND]
    for q in range(k):
        if w.pend[q] == o:
            return
    if k == w.pend.shape[0]:
        raise ValueError("a destroy of an object beyond the state's capacity")
    w.pend[k] = o
    w.cnt[C_PEND] = k + 1


@inline_kernel
def _change_tile(w, me, code_point):
    """Sim.change_tile: the surface tile under me becomes code_point; whether it changed."""
    o = me
    if o < 0:                          # the reference indexes its lists with -1: the last slot
        o = int(w.meta[M_N]) - 1
        if o < 0:
            return False
    x = w.F[FX, o] + w.meta[M_GOX]
    y = w.F[FY, o] + w.meta[M_GOY]
    if not (abs(x) < math.inf and abs(y) < math.inf):
        return False
    j = tile_index(x)
    i = tile_index(y)
    surf = w.surf
    if i < 0 or j < 0 or i >= surf.shape[0] or j >= surf.shape[1]:
        return False
    c = np.uint32(code_point)
    if surf[i, j] == c:
        return False
    surf[i, j] = c
    return True


@kernel
def run_repeat(code, consts, w, me, st, bd, lf, lk, fe, cs, reps):
    """`run` reps times from pc 0 (benchmarks: the interpreter without Python's call)."""
    acc = 0.0
    for _ in range(reps):
        run(code, consts, w, 0, me, st, bd, lf, lk, fe, cs)
        acc += st[0]
    return acc


# --- calling from Python ----------------------------------------------------------------------------

class Scratch:
    """The interpreter's working arrays, reused from call to call: a stack
    for `stack` slots per program (each nested create's lets get as many),
    binders, loop frames, foreach lists for `capacity` objects, calls."""

    def __init__(self, stack: int = 256, capacity: int = 64):
        self.stack = stack
        self.capacity = capacity
        self.st = np.zeros((stack + 4) * (MAX_CALLS + 1))
        self.bd = np.zeros(BINDER_BLOCK * (MAX_CALLS + 1))
        self.lf = np.zeros((MAX_LOOPS, LF))
        self.lk = np.zeros((MAX_LOOPS, LK), dtype=np.int64)
        self.fe = np.zeros((MAX_LOOPS, capacity), dtype=np.int64)
        self.cs = np.zeros((MAX_CALLS, CS), dtype=np.int64)

    def fits(self, stack: int, capacity: int) -> bool:
        return stack <= self.stack and capacity <= self.capacity

    def binders(self, binders=()) -> np.ndarray:
        bd = self.bd
        for k, b in enumerate(binders):
            if isinstance(b, tuple):
                bd[2 * k], bd[2 * k + 1] = b
            else:
                bd[2 * k] = float(b)
        return bd

    def run(self, code, consts, w: NativeState, pc: int, me: int, binders=()) -> int:
        """`run` on these arrays; the stack depth it leaves (the value in st[:depth])."""
        return run(code, consts, w, pc, me, self.st, self.binders(binders), self.lf, self.lk, self.fe, self.cs)


_SCRATCH = [Scratch()]


def scratch_for(stack: int, capacity: int) -> Scratch:
    """The shared Scratch, grown when a program or a state needs more."""
    sc = _SCRATCH[0]
    if not sc.fits(stack, capacity):
        sc = _SCRATCH[0] = Scratch(max(stack, sc.stack), max(capacity, sc.capacity))
    return sc


def evaluate(prog, w: NativeState, me: int, binders=(), scratch: Scratch | None = None) -> tuple:
    """The program's value for `me`, as dsl.compiler's function gives it
    (bools, floats, vectors, objects, actions (bnf, use, vx, vy))."""
    sc = scratch or scratch_for(prog.stack, w.alive.shape[0])
    sc.run(prog.code, prog.consts, w, 0, me, binders)
    return decode(prog.type, sc.st)


def decode(t, st):
    name = getattr(t, "value", str(t))
    if name == "bool":
        return bool(st[0] != 0.0)
    if name in ("object", "template", "list"):
        return int(st[0])
    if name == "vector":
        return (float(st[0]), float(st[1]))
    if name == "action":
        return (int(st[0]), bool(st[1] != 0.0), float(st[2]), float(st[3]))
    if name == "tile":
        return chr(int(st[0])) if st[0] else ""
    if name == "void":
        return None
    return float(st[0])


# the kernels inline geometry's and state's, call frame's and rng's, and read dsl's constants: an
# edit to any compiles them again
cache_depends_on(globals(), G, NF, R, _nstate, _bytecode, _compiler, _grammar)
