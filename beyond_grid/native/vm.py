"""A numba interpreter for `dsl.bytecode` programs over a native state.

`run(code, consts, world, me, st, bd, lf, lk)` executes one program (a
policy, a sensor, a pure script) for object `me`, leaving its value in
st[:Program.width] (the arrays are a `Scratch`'s; `evaluate(prog, world,
me)` wraps it and decodes the value). Its results are the Python
engine's (`dsl.compiler`'s function run by `beyond_grid.engine.Sim`) bit
for bit: the same formulas in the same order, IEEE float64, no fastmath
(tests/test_native_vm.py compares them on recorded states of every game).

The native state (`NativeWorld`, built from a `State` by `native_world`):

    F      float64 (9, CAP)  State._f: x, y, z, hx, hy, vx, vy, vz, hp
    I      int64   (4, CAP)  State._i: tpl, stun, holder, equipped
    alive  bool    (CAP,)
    sto    float64 (CAP, S, 2)  storage: every sensor and let, by slot, as
                             bytecode values (bools 0/1, objects ints, vectors 2)
    tt     float64 (T, 7)    per template: r, box, hx, hy, speed, passable, blocks
    meta   float64 (12,)     width, height, grid ox, oy, any blocker, any solid, n, ...
    surf   uint32  (H, W)    surface tile code points (State.surface's own buffer)
    solid  uint8   (H, W)    solid tiles
    walls  float64 (E, 5)    per template radius: the union of grown solid tiles'
                             edges (x0, y0, x1, y1, z), rows woff[t]:woff[t+1]
    woff   int64   (T + 1,)

Ray kernels. `body_hit` is `Sim._body_hit_cast` (the arena's bounds, solid
tiles, vision blockers, a target): its tile part, `tile_sweep`, is
`World.sweep`'s rule (the inside test, the first entry into the union, the
0.1 near pass cell by cell, the second entry), with the union's first entry
computed as pybullet's `rayTestBatch` computes it on the wall mesh:
`bullet_fraction` repeats Bullet's btTriangleRaycastCallback over each
wall's two triangles in double precision. That one function is the seam
for `beyond_grid.native.geometry` (the native geometry work): swap it and
nothing else changes.
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from dsl.bytecode import OPCODES, OPERANDS
from dsl.compiler import ROT_C, ROT_S
from dsl.grammar import (ALIGNMENT_POWER, CLOSEST_START, COINCIDENT, GAP_ANGLE,
                         MAX_DIRECTION_START, NEAR_DISTANCE, NUM_RAYS, TURN_RADIUS, ZERO_SQ)

assert ALIGNMENT_POWER == 0.25   # sqrt(sqrt(x)), as dsl.compiler

# --- layout -----------------------------------------------------------------------------------
FX, FY, FZ, FHX, FHY = 0, 1, 2, 3, 4          # rows of F (State._f's order)
ITPL, ISTUN, IHOLD, IEQ = 0, 1, 2, 3          # rows of I (State._i's order)
TR, TBOX, THX, THY, TSPEED, TPASS, TBLOCK = range(7)
M_W, M_H, M_GOX, M_GOY, M_BLOCKER, M_SOLID, M_N, M_HALF_W, M_HALF_H, M_WOX, M_WOY = range(11)
META = 12

MAXT = 1e6
NEAR_EXIT = 0.1          # World / Graphics.SweepCircle: a cell exited within 0.1 is ignored
AXIS_EPS = 1e-4          # movement.RAY_AXIS_EPS
HEARING = 0.75           # engine.HEARING
VISION_COS = -1.0        # engine.VISION_COS
GC = math.cos(GAP_ANGLE)
GS = math.sin(GAP_ANGLE)
NAN = math.nan

# Every function runs without numba's reference counting (_nrt=False): an
# array argument costs two atomic operations a call otherwise, more than a
# ray; so nothing here allocates (the caller's Scratch holds the working
# arrays). The ray path is inlined (a NativeWorld argument is copied at a call).
_KW: dict[str, Any] = {"cache": True, "_nrt": False}
kernel = njit(**_KW)
inline_kernel = njit(inline="always", **_KW)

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
_NOPS = np.array(OPERANDS, dtype=np.int64)
TILE_E = float(ord("E"))
MAX_LOOPS = 16
MAX_BINDERS = 32
LF = 4 + 2 * NUM_RAYS     # a loop frame: best, argmax x, y, candidate gap, 32 dx, 32 dy
LK = 5                    # index/candidate, has/origin, visible, pure, best object


class NativeWorld(NamedTuple):
    F: np.ndarray
    I: np.ndarray
    alive: np.ndarray
    sto: np.ndarray
    tt: np.ndarray
    meta: np.ndarray
    surf: np.ndarray
    solid: np.ndarray
    walls: np.ndarray
    woff: np.ndarray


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
def bound_hit(px, py, ux, uy, r, half_w, half_h):
    lo_x = -half_w + r
    hi_x = half_w - r
    lo_y = -half_h + r
    hi_y = half_h - r
    if px < lo_x or px > hi_x or py < lo_y or py > hi_y:
        return 0.0
    t = MAXT
    if ux > 0.0:
        t = (hi_x - px) / ux
    elif ux < 0.0:
        t = (lo_x - px) / ux
    if uy > 0.0:
        s = (hi_y - py) / uy
        if s < t:
            t = s
    elif uy < 0.0:
        s = (lo_y - py) / uy
        if s < t:
            t = s
    return t


@inline_kernel
def ray_circle(px, py, ux, uy, r, qx, qy, rq):
    mx = px - qx
    my = py - qy
    R = r + rq
    b = 2.0 * (ux * mx + uy * my)
    c = mx * mx + my * my - R * R
    if c <= 0.0:
        return -1.0 if b > 0.0 else 0.0
    disc = b * b - 4.0 * c
    if disc < 0.0:
        return -1.0
    t = (-b - math.sqrt(disc)) / 2.0
    return -1.0 if t < 0.0 else t


@inline_kernel
def ray_box(px, py, ux, uy, r, cx, cy, hx, hy):
    ax = hx + r
    ay = hy + r
    if abs(ux) < AXIS_EPS:
        if px < cx - ax or px > cx + ax:
            return -1.0
        tx1 = -math.inf
        tx2 = math.inf
    else:
        tx1 = (cx - ax - px) / ux
        tx2 = (cx + ax - px) / ux
        if tx1 > tx2:
            tx1, tx2 = tx2, tx1
    if abs(uy) < AXIS_EPS:
        if py < cy - ay or py > cy + ay:
            return -1.0
        ty1 = -math.inf
        ty2 = math.inf
    else:
        ty1 = (cy - ay - py) / uy
        ty2 = (cy + ay - py) / uy
        if ty1 > ty2:
            ty1, ty2 = ty2, ty1
    t_enter = tx1 if tx1 > ty1 else ty1
    t_exit = tx2 if tx2 < ty2 else ty2
    if t_enter > t_exit or t_exit <= NEAR_EXIT:
        return -1.0
    return t_enter if t_enter > 0.0 else 0.0


@inline_kernel
def tile_index(u):
    """engine.tile_index: Helper.Round(u - 0.5), halves away from zero."""
    w = u - 0.5
    f = math.floor(w)
    frac = w - f
    if frac > 0.5 or (frac == 0.5 and w > 0.0):
        return int(f) + 1
    return int(f)


# --- solid tiles (World.sweep's rule) ---------------------------------------------------------------

@inline_kernel
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@kernel
def _triangle(fx, fy, fz, tx, ty, tz, ax, ay, az, bx, by, bz, cx, cy, cz, best):
    """Bullet's btTriangleRaycastCallback::processTriangle (double precision):
    the ray's fraction at the triangle (a, b, c) if it crosses it before
    `best`, else `best`."""
    n = _cross(bx - ax, by - ay, bz - az, cx - ax, cy - ay, cz - az)
    nx, ny, nz = n[0], n[1], n[2]
    dist = ax * nx + ay * ny + az * nz
    da = nx * fx + ny * fy + nz * fz
    da -= dist
    db = nx * tx + ny * ty + nz * tz
    db -= dist
    if da * db >= 0.0:
        return best
    f = da / (da - db)
    if not f < best:
        return best
    tol = (nx * nx + ny * ny + nz * nz) * -0.0001
    s = 1.0 - f
    px = s * fx + f * tx
    py = s * fy + f * ty
    pz = s * fz + f * tz
    apx, apy, apz = ax - px, ay - py, az - pz
    bpx, bpy, bpz = bx - px, by - py, bz - pz
    c0 = _cross(apx, apy, apz, bpx, bpy, bpz)
    if c0[0] * nx + c0[1] * ny + c0[2] * nz >= tol:
        cpx, cpy, cpz = cx - px, cy - py, cz - pz
        c1 = _cross(bpx, bpy, bpz, cpx, cpy, cpz)
        if c1[0] * nx + c1[1] * ny + c1[2] * nz >= tol:
            c2 = _cross(cpx, cpy, cpz, apx, apy, apz)
            if c2[0] * nx + c2[1] * ny + c2[2] * nz >= tol:
                return f
    return best


@kernel
def bullet_fraction(walls, w0, w1, fx, fy, tx, ty):
    """The fraction of the ray (fx, fy) -> (tx, ty) at its first crossing of
    walls[w0:w1] (each a vertical quad (x0, y0) - (x1, y1) of height 2 around
    its z, as two triangles, as World builds them), 1.0 if none: pybullet's
    rayTestBatch on that mesh. THE SEAM for beyond_grid.native.geometry."""
    best = 1.0
    for k in range(w0, w1):
        x0 = walls[k, 0]
        y0 = walls[k, 1]
        x1 = walls[k, 2]
        y1 = walls[k, 3]
        z = walls[k, 4]
        # cheap rejection: both ends strictly on one side of the wall's line
        # (Bullet then skips it too: da * db >= 0)
        if x0 == x1:
            if (fx - x0) * (tx - x0) > 0.0:
                continue
        elif (fy - y0) * (ty - y0) > 0.0:
            continue
        lo = z - 1.0
        hi = z + 1.0
        best = _triangle(fx, fy, z, tx, ty, z, x0, y0, lo, x1, y1, lo, x1, y1, hi, best)
        best = _triangle(fx, fy, z, tx, ty, z, x0, y0, lo, x1, y1, hi, x0, y0, hi, best)
    return best


@kernel
def _inside(solid, ox, oy, x, y, r):
    r = r + 1e-9
    H, W = solid.shape
    u = x + ox
    v = y + oy
    j0 = max(math.floor(u - r), 0)
    j1 = min(math.ceil(u + r) - 1, W - 1)
    i0 = max(math.floor(v - r), 0)
    i1 = min(math.ceil(v + r) - 1, H - 1)
    for i in range(int(i0), int(i1) + 1):
        for j in range(int(j0), int(j1) + 1):
            if solid[i, j]:
                return True
    return False


@kernel
def _near_pass(solid, ox, oy, x, y, ux, uy, r):
    """World._near_pass over World._cells_near(x, y, r + 0.1 + 1e-9): the
    least per-cell entry, inf if none counts."""
    reach = r + NEAR_EXIT + 1e-9
    H, W = solid.shape
    u = x + ox
    v = y + oy
    j0 = max(math.floor(u - reach), 0)
    j1 = min(math.ceil(u + reach) - 1, W - 1)
    i0 = max(math.floor(v - reach), 0)
    i1 = min(math.ceil(v + reach) - 1, H - 1)
    best = math.inf
    for i in range(int(i0), int(i1) + 1):
        for j in range(int(j0), int(j1) + 1):
            if solid[i, j]:
                t = ray_box(x, y, ux, uy, r, j + 0.5 - ox, i + 0.5 - oy, 0.5, 0.5)
                if t >= 0.0 and t < best:
                    best = t
    return best


@kernel
def tile_sweep(solid, walls, w0, w1, ox, oy, x, y, ux, uy, r, limit):
    """World.sweep: how far a disc of radius r sweeps along the unit (ux, uy)
    before a solid tile stops it (walls[w0:w1]: the union for r); MAXT if
    none within limit. (Arrays passed one by one, not the NativeWorld: numba
    copies and reference-counts every array of an argument at each call.)"""
    if not (limit > 0.0):
        return MAXT
    if not _inside(solid, ox, oy, x, y, r):
        f = bullet_fraction(walls, w0, w1, x, y, x + ux * limit, y + uy * limit)
        if not f < 1.0:
            return MAXT
        d = f * limit
        if d > NEAR_EXIT:
            return d
    best = _near_pass(solid, ox, oy, x, y, ux, uy, r)
    if best <= NEAR_EXIT:
        return best
    if limit <= NEAR_EXIT:
        return MAXT if best == math.inf else best
    sx = x + ux * NEAR_EXIT
    sy = y + uy * NEAR_EXIT
    rest = limit - NEAR_EXIT
    f = bullet_fraction(walls, w0, w1, sx, sy, x + ux * limit, y + uy * limit)
    if not f < 1.0:
        return MAXT if best == math.inf else best
    d = NEAR_EXIT + f * rest
    return d if best == math.inf or d < best else best


@inline_kernel
def body_hit(w, o, ux, uy, target, target_template):
    """Sim._body_hit_cast: (the object hit or -1, the distance)."""
    F, I, tt, meta = w.F, w.I, w.tt, w.meta
    t0 = I[ITPL, o]
    r = tt[t0, TR]
    px = F[FX, o]
    py = F[FY, o]
    tmin = bound_hit(px, py, ux, uy, r, meta[M_HALF_W], meta[M_HALF_H])
    if tmin > 0.0 and meta[M_SOLID] != 0.0:
        tv = tile_sweep(w.solid, w.walls, w.woff[t0], w.woff[t0 + 1], meta[M_WOX], meta[M_WOY],
                        px, py, ux, uy, r, tmin)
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
                t = ray_box(px, py, ux, uy, r, F[FX, j], F[FY, j], tt[tj, THX], tt[tj, THY])
            else:
                t = ray_circle(px, py, ux, uy, r, F[FX, j], F[FY, j], tt[tj, TR])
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
    tmin = bound_hit(px, py, ux, uy, r, meta[M_HALF_W], meta[M_HALF_H])
    eq = I[IEQ, o]
    best = -1
    n = int(meta[M_N])
    for j in range(n):
        if not w.alive[j] or j == o or j == eq:
            continue
        tj = I[ITPL, j]
        if tt[tj, TBOX] != 0.0:
            t = ray_box(px, py, ux, uy, r, F[FX, j], F[FY, j], tt[tj, THX], tt[tj, THY])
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


# --- the interpreter ---------------------------------------------------------------------------

@kernel
def run(code, consts, w, me, st, bd, lf, lk):
    """Execute `code` for object `me`: the value is left in st[:Program.width].
    Scratch, the caller's (the interpreter allocates nothing, so it runs
    without numba's reference counting, which costs more than a ray):
    st the stack (>= Program.stack + 4), bd the binders (2 slots a level,
    the root binders filled in), lf float64 (MAX_LOOPS, LF) and lk int64
    (MAX_LOOPS, LK) the loop frames."""
    F, I, tt, meta = w.F, w.I, w.tt, w.meta
    ld = -1
    sp = 0
    pc = 0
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
                st[sp] = bd[2 * lvl + k]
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
            x = F[FX, me] + st[sp - 1]
            y = F[FY, me] + st[sp]
            v = 0.0
            if abs(x) < math.inf and abs(y) < math.inf:
                j = tile_index(x + meta[M_GOX])
                i = tile_index(y + meta[M_GOY])
                if 0 <= i < w.surf.shape[0] and 0 <= j < w.surf.shape[1]:
                    if w.surf[i, j] == TILE_E:
                        v = 1.0
            st[sp - 1] = v
        # ---- loops
        elif op == MD_INIT:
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
            bd[2 * lvl] = lf[ld, 4]
            bd[2 * lvl + 1] = lf[ld, 4 + NUM_RAYS]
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
                bd[2 * lvl] = lf[ld, 4 + i]
                bd[2 * lvl + 1] = lf[ld, 4 + NUM_RAYS + i]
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
            o, dd = _next_candidate(w, origin, 0, CLOSEST_START, visible, pure)
            if o < 0:
                st[sp] = -1.0
                sp += 1
                pc = code[pc + 3]
                continue
            ld += 1
            lk[ld, 1] = origin
            lk[ld, 2] = 1 if visible else 0
            lk[ld, 3] = 1 if pure else 0
            lk[ld, 4] = -1
            lf[ld, 0] = CLOSEST_START
            lk[ld, 0] = o
            lf[ld, 3] = dd
            bd[2 * code[pc + 1]] = o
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
            o, dd = _next_candidate(w, origin, o + 1, lf[ld, 0], lk[ld, 2] != 0, lk[ld, 3] != 0)
            if o >= 0:
                lk[ld, 0] = o
                lf[ld, 3] = dd
                bd[2 * code[pc + 1]] = o
                pc = code[pc + 2]
                continue
            st[sp] = float(lk[ld, 4])
            sp += 1
            ld -= 1
        else:
            raise ValueError("bad opcode")
        pc += 1 + _NOPS[op]


@kernel
def run_repeat(code, consts, w, me, st, bd, lf, lk, reps):
    """`run` reps times (benchmarks: the interpreter without Python's call)."""
    acc = 0.0
    for _ in range(reps):
        run(code, consts, w, me, st, bd, lf, lk)
        acc += st[0]
    return acc


# --- building the native state from the Python engine's ------------------------------------------

_WALLS: dict = {}        # (id(world), radii) -> (walls, woff): static per level


def _encode(value, t) -> tuple[float, float]:
    """A storage value as bytecode slots (dsl.bytecode's layout)."""
    if value is None:
        return 0.0, 0.0
    name = getattr(t, "value", str(t))
    if name == "vector":
        return float(value[0]), float(value[1])
    if name == "tile":
        return (float(ord(value)) if value else 0.0), 0.0
    return float(value), 0.0


def template_table(game) -> np.ndarray:
    tt = np.zeros((len(game.T), 7))
    for k, t in enumerate(game.T):
        tt[k] = (t.r, float(t.box), t.hx, t.hy, t.speed, float(t.passable), float(t.blocks))
    return tt


def _walls(game, world) -> tuple[np.ndarray, np.ndarray]:
    radii = tuple(t.r for t in game.T)
    key = (id(world), radii)
    got = _WALLS.get(key)
    if got is not None and got[0] is world:
        return got[1], got[2]
    from beyond_grid.world import union_edges
    rows: list = []
    woff = np.zeros(len(radii) + 1, dtype=np.int64)
    if world is not None and world.any_solid:
        H, W = world.solid.shape
        ox, oy = W / 2.0, H / 2.0
        for k, r in enumerate(radii):
            z = world._ensure_body(r)        # the height pybullet's rays for radius r run at
            for (u0, v0, u1, v1) in union_edges(world.solid, r):
                rows.append((u0 - ox, v0 - oy, u1 - ox, v1 - oy, z))
            woff[k + 1] = len(rows)
    else:
        woff[:] = 0
    walls = np.array(rows, dtype=np.float64).reshape(-1, 5)
    if len(_WALLS) > 64:
        _WALLS.clear()
    _WALLS[key] = (world, walls, woff)
    return walls, woff


def native_world(game, state, tt: np.ndarray | None = None) -> NativeWorld:
    """The native view of `state` (between frames: its arrays complete) of
    the Python engine's `game` (beyond_grid.engine.Game). The arrays of F, I,
    alive and surf are the state's own (no copy); storage is encoded."""
    spec = game.spec
    cap = state.capacity
    types = []
    nslots = 1
    for t in spec.templates:
        ty: dict[int, object] = {s.slot: s.type for s in t.sensors}
        ty.update({v.slot: v.type for v in t.lets})
        types.append(ty)
        nslots = max(nslots, max(ty, default=-1) + 1)
    sto = np.zeros((cap, nslots, 2))
    for o in range(state.n):
        vals = state.storage[o]
        if not state.alive[o] or vals is None:
            continue
        ty = types[int(state.tpl[o])]
        for slot, v in enumerate(vals):
            sto[o, slot] = _encode(v, ty.get(slot))
    world = state.world
    solid = (np.ascontiguousarray(world.solid, dtype=np.uint8) if world is not None
             else np.zeros((1, 1), dtype=np.uint8))
    walls, woff = _walls(game, world)
    meta = np.zeros(META)
    meta[M_W] = game.width
    meta[M_H] = game.height
    meta[M_GOX] = game.grid_ox
    meta[M_GOY] = game.grid_oy
    meta[M_BLOCKER] = float(game.any_blocker)
    meta[M_SOLID] = float(world is not None and world.any_solid)
    meta[M_N] = state.n
    meta[M_HALF_W] = 0.5 * game.width
    meta[M_HALF_H] = 0.5 * game.height
    meta[M_WOX] = solid.shape[1] / 2.0
    meta[M_WOY] = solid.shape[0] / 2.0
    surf = np.ascontiguousarray(state.surface).view(np.uint32)
    return NativeWorld(state._f, state._i, state.alive, sto,
                       template_table(game) if tt is None else tt, meta, surf, solid, walls, woff)


class Scratch:
    """The interpreter's working arrays, reused from call to call."""

    def __init__(self, stack: int = 256):
        self.st = np.zeros(stack + 4)
        self.bd = np.zeros(2 * MAX_BINDERS)
        self.lf = np.zeros((MAX_LOOPS, LF))
        self.lk = np.zeros((MAX_LOOPS, LK), dtype=np.int64)

    def binders(self, binders=()) -> np.ndarray:
        bd = self.bd
        for k, b in enumerate(binders):
            if isinstance(b, tuple):
                bd[2 * k], bd[2 * k + 1] = b
            else:
                bd[2 * k] = float(b)
        return bd


_SCRATCH = [Scratch()]


def evaluate(prog, w: NativeWorld, me: int, binders=(), scratch: Scratch | None = None) -> tuple:
    """The program's value for `me`, as dsl.compiler's function gives it
    (bools, floats, vectors, objects, actions (bnf, use, vx, vy))."""
    sc = scratch or _SCRATCH[0]
    if len(sc.st) < prog.stack + 4:
        sc = _SCRATCH[0] = Scratch(prog.stack)
    run(prog.code, prog.consts, w, me, sc.st, sc.binders(binders), sc.lf, sc.lk)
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
