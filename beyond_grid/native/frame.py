"""The engine side of a frame (`beyond_grid.engine.Sim.step`) as numba
kernels over the native state's arrays, bit for bit the reference.

The arrays are the State's own layout (see beyond_grid.state): F float64
(9, CAP) = State._f (x, y, z, hx, hy, vx, vy, vz, hp), I int64 (4, CAP) =
State._i (tpl, stun, holder, equipped), alive bool (CAP,), contact bool
(CAP, CAP), n (the slot bound, passed in and returned where it changes),
the generator as `beyond_grid.native.rng`'s uint64 pair, and object-valued
storage as the VM's encoding (sto float64 (CAP, S, 2), an object's id in
[..., 0], -1 none; a slot without storage all zeros). The static side is
`FrameStatics` (`statics(game, native_world)`): the per-template numbers a
frame needs (`frame_table`, columns T*) and the level's tables
(`geometry.NativeWorld.grid`, its solid grid made read-only: one array type,
one compiled version of each kernel).

The kernels, each the reference's Python written again operation for
operation and in the same order (no fastmath):

* `stun_tick`: a stunned object's countdown (it then skips its turn);
* `act`: one object's action applied (bnf, vx, vy; `use` is the caller's:
  onUse is DSL): the turn toward the vector (`movement.turn_toward`,
  VH.Clamped) and the step along or against the new heading (`Sim._move`:
  the same reach prefilter of blockers, the same fast path, then
  `geometry.move` against bounds, tiles, objects);
* `physics`: the flight pass (`Sim._physics`);
* `contacts`: the contact flags' update (`Sim._contacts`) and the pairs that
  just started touching, in the reference's order;
* `follow`: held items follow their holders (`Sim._follow`);
* `destroys`: the queued destroys (`Sim._destroys`: slots freed, their
  storage rows zeroed, holder and equipped references cleared, object-valued
  storage slots set to none, n shrunk);
* `create`: a create's engine part (`Sim.create`: the lowest free slot, the
  random tile and point (`level.random_tile`, `level.point_in_tile`), the
  random heading, the slot's fields and contacts reset), drawing from the
  native generator;
* `player_count`: the episode ends when it is 0.

The boundary with DSL code (the VM's, another module's): every program runs
outside these kernels, between them, and hands them what it decided. A frame
is, in order: frame += 1 and the game's onFrame (DSL); per live object in
index order (one created during the frame at a higher index included): its
template's onFrame (DSL), `stun_tick` (a stunned object's turn ends here),
its sensors and its program (DSL) -> the action, `act`, then its onUse if
`use` (DSL); then `physics` (games with `uses_physics`), `contacts` (where a
live object's template has onCollision), whose pairs' handlers run in order
(DSL: for each pair (a, b), a's handler with #0 = b, then b's with #0 = a,
each where it has one), `follow`, `destroys` (when the effects queued any),
and, after a destroy, `player_count`. A DSL `create` calls `create`, then
writes the template's storage defaults and runs its lets (DSL); the other
effects (putOn, throw, drop, damage, reward, tile changes) are a few field
writes each, the VM's.

Not ported here (the VM's side of the boundary, or Python bookkeeping): the
frame loop itself (the order above is the caller's to keep); running any DSL
program (onFrame, sensors, policies, scripts, lets, onCollision, onUse) and
the effects they call (putOn, throw, drop, damage, destroy's queueing,
reward, changeTile, rewriteTiles); storage defaults of a created object;
tracing and events; `Sim.settled` (the jump to the last frame once nothing
changes); the frame counter and score (two scalars).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from beyond_grid import movement as mv
from beyond_grid.native import cache_depends_on, free_kernel
from beyond_grid.native import geometry as G
from beyond_grid.native import rng as R

NONE = -1
# the kernels the frame loop calls allocate nothing and run without numba's
# reference counting (free_kernel: its atomic increments cost more than most of them)
_free = free_kernel()
FX, FY, FZ, FHX, FHY, FVX, FVY, FVZ, FHP = range(9)      # rows of F (State._f's order)
ITPL, ISTUN, IHOLD, IEQ = range(4)                        # rows of I (State._i's order)
# frame_table's columns
(TR, TBOX, THX, THY, TSX, TSY, TSZ, TZC, TSTEP, TCOS, TSIN, TPASS, TBOUND, TLIM2, TOA, TOB,
 TCOLL, TTILE, THP) = range(19)
NCOL = 19

GRAVITY = 0.005          # engine.GRAVITY
HOLD_DROP = 0.1          # engine.HOLD_DROP
NEAR = mv.NEAR_DISTANCE  # 0.01: contact
REACH_PAD = 0.0101       # Sim._contacts: a collider's bound plus this
TURN_DET = mv.TURN_DET


class FrameStatics(NamedTuple):
    """What a frame's kernels read and never write, for one game and level."""
    ft: np.ndarray           # frame_table(game)
    grid: tuple              # geometry.NativeWorld.grid: (solid, ring, ox, oy), solid read-only
    solid: np.ndarray        # grid[0]: bool (H, W), read-only (create's tiles)
    any_solid: bool
    half_w: float
    half_h: float


def frame_table(game) -> np.ndarray:
    """Per template (engine.TemplateInfo), the numbers a frame uses, as the
    reference computes them in Python (the sums and squares here are its)."""
    ft = np.zeros((len(game.T), NCOL))
    pad = game.reach_pad
    for k, t in enumerate(game.T):
        lim = t.bound + pad                          # Sim._changed's blocker reach
        ft[k, TR] = t.r
        ft[k, TBOX] = float(t.box)
        ft[k, THX] = t.hx
        ft[k, THY] = t.hy
        ft[k, TSX] = t.size_x
        ft[k, TSY] = t.size_y
        ft[k, TSZ] = t.size_z
        ft[k, TZC] = t.zc
        ft[k, TSTEP] = t.step
        ft[k, TCOS] = t.cos_t
        ft[k, TSIN] = t.sin_t
        ft[k, TPASS] = float(t.passable)
        ft[k, TBOUND] = t.bound
        ft[k, TLIM2] = lim * lim
        ft[k, TOA] = t.hx if t.box else t.r          # the obstacle's (a, b) for movement.move
        ft[k, TOB] = t.hy if t.box else 0.0
        ft[k, TCOLL] = float(t.on_collision is not None)
        ft[k, TTILE] = t.step + 0.02                 # Sim._move: tiles are met within this
        ft[k, THP] = t.hp
    return ft


def frozen_grid(grid: tuple) -> tuple:
    """A NativeWorld.grid with its solid grid as a read-only bool array: one
    array type for every caller (a level's solid grid is often a read-only
    view, and numba compiles a kernel again for each type it is handed)."""
    solid, ring, ox, oy = grid
    solid = np.ascontiguousarray(solid, dtype=np.bool_).view()
    solid.setflags(write=False)
    return (solid, ring, ox, oy)


def statics(game, world: G.NativeWorld) -> FrameStatics:
    grid = frozen_grid(world.grid)
    return FrameStatics(frame_table(game), grid, grid[0], world.any_solid, 0.5 * game.width, 0.5 * game.height)


# --- turning (movement.turn_toward) --------------------------------------------------------------

@_free
def unit(tx, ty):
    """movement.unit: IEEE division's infinities / NaN where the length is 0."""
    n = math.sqrt(tx * tx + ty * ty)
    if n != 0.0:
        return tx / n, ty / n
    ux = math.copysign(math.inf, tx) if tx != 0.0 else math.nan
    uy = math.copysign(math.inf, ty) if ty != 0.0 else math.nan
    return ux, uy


@_free
def turn_toward(hx, hy, tx, ty, cos_a, sin_a):
    """movement.turn_toward (VH.Clamped)."""
    ux, uy = unit(tx, ty)
    det = hx * uy - hy * ux
    if det < TURN_DET:
        rx = hx * cos_a + hy * sin_a
        ry = hy * cos_a - hx * sin_a
        if rx * uy - ry * ux > 0.0:
            return ux, uy
        return rx, ry
    if det > TURN_DET:
        rx = hx * cos_a - hy * sin_a
        ry = hx * sin_a + hy * cos_a
        if rx * uy - ry * ux < 0.0:
            return ux, uy
        return rx, ry
    return hx, hy


# --- the object's turn ----------------------------------------------------------------------------

@_free
def stun_tick(I, o):
    """Sim.step's stun rule: True when o acts this frame; a stunned o counts down instead."""
    k = I[ISTUN, o]
    if k > 0:
        I[ISTUN, o] = k - 1
        return False
    return True


@_free
def move_object(F, I, alive, n, ft, grid, any_solid, half_w, half_h, o, dx, dy, ob, hits):
    """Sim._move: o's step (dx, dy) against the arena, the solid tiles (when
    within the step of them) and every non-passable object but o and what o
    holds, whose centres are within the reach prefilter, in index order.
    ob (5, capacity) and hits (geometry.move_rows rows): the caller's scratch
    (move_scratch)."""
    px = F[FX, o]
    py = F[FY, o]
    t = I[ITPL, o]
    r = ft[t, TR]
    eq = I[IEQ, o]
    m = 0
    for j in range(n):
        if alive[j] and ft[I[ITPL, j], TPASS] == 0.0:
            tj = I[ITPL, j]
            ex = F[FX, j] - px
            ey = F[FY, j] - py
            if ex * ex + ey * ey < ft[tj, TLIM2] and j != o and j != eq:
                ob[0, m] = ft[tj, TBOX]
                ob[1, m] = F[FX, j]
                ob[2, m] = F[FY, j]
                ob[3, m] = ft[tj, TOA]
                ob[4, m] = ft[tj, TOB]
                m += 1
    tiles = any_solid and G.clearance(grid, px, py) - r <= ft[t, TTILE]
    if m == 0 and not tiles:
        nx_ = px + dx
        ny_ = py + dy
        lo = -half_w + r
        lo2 = -half_h + r
        if lo < nx_ < -lo and lo2 < ny_ < -lo2 and lo <= px <= -lo and lo2 <= py <= -lo2:
            F[FX, o] = nx_
            F[FY, o] = ny_
            return
    x, y = G.move_into(grid, tiles, px, py, dx, dy, r, half_w, half_h, ob, m, hits)
    F[FX, o] = x
    F[FY, o] = y


def move_scratch(capacity: int, solid: np.ndarray) -> tuple:
    """(ob, hits): the arrays `act` moves with, for states of `capacity`
    objects on a level whose solid grid is `solid`."""
    return np.zeros((5, max(1, capacity))), np.zeros((G.move_rows(solid, capacity), 3))


@_free
def act(F, I, alive, n, ft, grid, any_solid, half_w, half_h, o, bnf, ax, ay, ob, hits):
    """Sim._act after the program: turn toward (ax, ay) when it is nonzero,
    then bnf 1 / -1 steps along / against the new heading. (`use` is the
    caller's: onUse is DSL.)"""
    t = I[ITPL, o]
    if ax != 0.0 or ay != 0.0:
        hx, hy = turn_toward(F[FHX, o], F[FHY, o], ax, ay, ft[t, TCOS], ft[t, TSIN])
        F[FHX, o] = hx
        F[FHY, o] = hy
    else:
        hx = F[FHX, o]
        hy = F[FHY, o]
    step = ft[t, TSTEP]
    if bnf == 1:
        move_object(F, I, alive, n, ft, grid, any_solid, half_w, half_h, o, step * hx, step * hy, ob, hits)
    elif bnf == -1:
        move_object(F, I, alive, n, ft, grid, any_solid, half_w, half_h, o, -step * hx, -step * hy, ob, hits)


# --- the passes after the objects' turns ------------------------------------------------------------

@_free
def physics(F, I, alive, n, ft, half_w, half_h):
    """Sim._physics: every object that moves or is off the ground."""
    for o in range(n):
        if not alive[o]:
            continue
        ax = F[FVX, o]
        ay = F[FVY, o]
        az = F[FVZ, o]
        pz = F[FZ, o]
        t = I[ITPL, o]
        c = ft[t, TZC]
        if ax == 0.0 and ay == 0.0 and az == 0.0 and abs(pz - c) <= 0.01:
            continue
        px = F[FX, o]
        py = F[FY, o]
        if abs(pz - c) <= 0.01:
            if az < 0.0:
                ax *= 0.5
                ay *= 0.5
                az = -0.5 * az
                if az < 0.001:
                    ax = 0.0
                    ay = 0.0
                    az = 0.0
                    pz = c
            px += ax
            py += ay
            pz += az
        else:
            az -= GRAVITY
            px += ax
            py += ay
            pz += az
            if pz < c:
                pz = c
            sx = 0.5 * ft[t, TSX]
            sy = 0.5 * ft[t, TSY]
            if px - sx < -half_w:
                px = -half_w + sx
                ax = -0.5 * ax
            elif px + sx > half_w:
                px = half_w - sx
                ax = -0.5 * ax
            if py - sy < -half_h:
                py = -half_h + sy
                ay = -0.5 * ay
            elif py + sy > half_h:
                py = half_h - sy
                ay = -0.5 * ay
        F[FX, o] = px
        F[FY, o] = py
        F[FZ, o] = pz
        F[FVX, o] = ax
        F[FVY, o] = ay
        F[FVZ, o] = az


@_free
def body_gap(F, I, ft, a, b):
    """Sim.body_gap: the gap between two bodies (discs and boxes)."""
    A = I[ITPL, a]
    B = I[ITPL, b]
    a_box = ft[A, TBOX] != 0.0
    b_box = ft[B, TBOX] != 0.0
    if not a_box:
        if not b_box:
            dx = F[FX, a] - F[FX, b]
            dy = F[FY, a] - F[FY, b]
            return math.sqrt(dx * dx + dy * dy) - ft[A, TR] - ft[B, TR]
        cx = F[FX, a]
        cy = F[FY, a]
        r = ft[A, TR]
        rx = F[FX, b]
        ry = F[FY, b]
        hx = ft[B, THX]
        hy = ft[B, THY]
    elif b_box:
        ax = F[FX, a]
        ay = F[FY, a]
        bx = F[FX, b]
        by = F[FY, b]
        g1 = bx - ft[B, THX] - ax - ft[A, THX]
        g2 = ax - ft[A, THX] - bx - ft[B, THX]
        g3 = by - ft[B, THY] - ay - ft[A, THY]
        g4 = ay - ft[A, THY] - by - ft[B, THY]
        g = g1 if g1 > g2 else g2
        if g3 > g:
            g = g3
        return g4 if g4 > g else g
    else:
        cx = F[FX, b]
        cy = F[FY, b]
        r = ft[B, TR]
        rx = F[FX, a]
        ry = F[FY, a]
        hx = ft[A, THX]
        hy = ft[A, THY]
    kx = rx - hx if cx < rx - hx else (rx + hx if cx > rx + hx else cx)
    ky = ry - hy if cy < ry - hy else (ry + hy if cy > ry + hy else cy)
    dx = cx - kx
    dy = cy - ky
    return math.sqrt(dx * dx + dy * dy) - r


@njit(cache=True, nogil=True)
def contacts(F, I, alive, contact, n, ft):
    """Sim._contacts' flag update: the pairs (lower index first) that started
    touching, in the order their handlers run ((k, 2) int64)."""
    pairs = np.empty((max(1, n * (n - 1) // 2), 2), np.int64)
    m = contacts_into(F, I, alive, contact, n, ft, pairs)
    return pairs[:m].copy()


@_free
def contacts_into(F, I, alive, contact, n, ft, pairs):
    """`contacts` into a caller's buffer (at least n (n - 1) / 2 rows: each
    pair starts once); how many pairs. Allocates nothing (the native frame
    loop runs without numba's reference counting)."""
    m = 0
    for i in range(n):
        if not alive[i] or I[IHOLD, i] >= 0:
            continue
        A = I[ITPL, i]
        if ft[A, TCOLL] == 0.0:
            continue
        xi = F[FX, i]
        yi = F[FY, i]
        bi = ft[A, TBOUND] + REACH_PAD
        a_box = ft[A, TBOX] != 0.0
        ra = ft[A, TR]
        for j in range(n):
            if not alive[j] or I[IHOLD, j] >= 0:
                continue
            B = I[ITPL, j]
            if j <= i and (j == i or ft[B, TCOLL] != 0.0):
                continue
            dx = F[FX, j] - xi
            dy = F[FY, j] - yi
            reach = bi + ft[B, TBOUND]
            d2 = dx * dx + dy * dy
            if d2 > reach * reach:
                if contact[i, j]:
                    contact[i, j] = False
                    contact[j, i] = False
                continue
            if not a_box and ft[B, TBOX] == 0.0:
                near = math.sqrt(d2) - ra - ft[B, TR] <= NEAR
            else:
                near = body_gap(F, I, ft, i, j) <= NEAR
            if near:
                if not contact[i, j]:
                    contact[i, j] = True
                    contact[j, i] = True
                    pairs[m, 0] = i if i < j else j
                    pairs[m, 1] = j if i < j else i
                    m += 1
            elif contact[i, j]:
                contact[i, j] = False
                contact[j, i] = False
    return m


@_free
def follow(F, I, alive, n, ft):
    """Sim._follow: every held item at its holder's place, 0.1 below the top."""
    for h in range(n):
        if not alive[h]:
            continue
        it = I[IEQ, h]
        if it >= 0:
            F[FX, it] = F[FX, h]
            F[FY, it] = F[FY, h]
            F[FZ, it] = F[FZ, h] + 0.5 * (ft[I[ITPL, h], TSZ] + ft[I[ITPL, it], TSZ]) - HOLD_DROP
            if F[FVX, it] != 0.0 or F[FVY, it] != 0.0 or F[FVZ, it] != 0.0:
                F[FVX, it] = 0.0
                F[FVY, it] = 0.0
                F[FVZ, it] = 0.0


@_free
def destroys(I, alive, contact, n, pending, sto, oslots):
    """Sim._destroys: each queued object, in order (a repeat or a free slot
    is skipped): its slot freed, its storage row zeroed (the reference's
    None, as the VM encodes a slot without storage), its contacts cleared,
    every holder / equipped reference to it and every object-valued storage
    slot (oslots: (T, S) bool) of a live object holding it set to none. The
    new n (the free slots at the top dropped)."""
    for q in range(pending.shape[0]):
        o = pending[q]
        if o >= n or not alive[o]:
            continue
        alive[o] = False
        I[ITPL, o] = -1
        sto[o] = 0.0
        contact[o, :] = False
        contact[:, o] = False
        for k in range(n):
            if I[IEQ, k] == o:
                I[IEQ, k] = NONE
            if I[IHOLD, k] == o:
                I[IHOLD, k] = NONE
            if alive[k]:
                t = I[ITPL, k]
                for sl in range(oslots.shape[1]):
                    if oslots[t, sl] and sto[k, sl, 0] == o:
                        sto[k, sl, 0] = NONE
        I[IEQ, o] = NONE
        I[IHOLD, o] = NONE
    while n > 0 and not alive[n - 1]:
        n -= 1
    return n


@_free
def first_of(I, alive, n, t):
    """The first live object of template t (-1: none)."""
    for o in range(n):
        if alive[o] and I[ITPL, o] == t:
            return o
    return -1


@_free
def player_count(I, alive, n, player):
    c = 0
    for o in range(n):
        if alive[o] and I[ITPL, o] == player:
            c += 1
    return c


# --- creating (Sim.create's engine part) -----------------------------------------------------------

@_free
def tile_under(x, y, W, H):
    """level.tile_index: the flat tile under (x, y) in float32, clamped to the grid."""
    j = int(math.floor(R.f32(R.f32(x) + R.f32(0.5 * W))))
    i = int(math.floor(R.f32(R.f32(y) + R.f32(0.5 * H))))
    j = min(max(j, 0), W - 1)
    i = min(max(i, 0), H - 1)
    return j + i * W


@njit(cache=True, nogil=True)
def random_tile(solid, F, alive, n, g):
    """level.random_tile over the objects' centres (-1: none free)."""
    nt = solid.shape[0] * solid.shape[1]
    return random_tile_into(solid, F, alive, n, g, np.empty(nt, np.bool_), np.empty(nt, np.bool_))


@_free
def random_tile_into(solid, F, alive, n, g, taken, seen):
    """`random_tile` with the caller's scratch (two bool arrays of at least
    H x W): it allocates nothing, so the interpreter, which runs without
    numba's reference counting, can create."""
    H, W = solid.shape
    nt = H * W
    n_solid = 0
    for f in range(nt):
        taken[f] = solid[f // W, f % W] != 0
        if taken[f]:
            n_solid += 1
        seen[f] = False
    n_seen = 0
    for o in range(n):
        if alive[o]:
            f = tile_under(F[FX, o], F[FY, o], W, H)
            if not seen[f]:
                seen[f] = True
                n_seen += 1
    n_taken = n_seen + n_solid              # a solid tile under a centre counts twice, as the original
    for f in range(nt):
        if seen[f]:
            taken[f] = True
    if n_taken >= nt:
        return -1
    if n_taken > 0.75 * nt:
        nc = 0
        for f in range(nt):
            if not taken[f]:
                nc += 1
        if nc == 0:
            return -1
        k = R.pick(g, nc)
        for f in range(nt):
            if not taken[f]:
                if k == 0:
                    return f
                k -= 1
        return -1                           # pick < nc: not reached
    for _ in range(20):
        r = R.next_int(g, nt)
        if not taken[r]:
            return r
    result = -1
    count = 0
    for f in range(nt):
        if not taken[f]:
            count += 1
            if R.next_int(g, count) == 0:
                result = f
    return result


@_free
def point_in_tile(f, W, H, sx, sy, g):
    """level.point_in_tile: x drawn before y, float32."""
    i = f // W
    j = f % W
    cx = R.f32(R.f32(j + 0.5) - R.f32(0.5 * W))
    cy = R.f32(R.f32(i + 0.5) - R.f32(0.5 * H))
    sx = R.f32(sx)
    sy = R.f32(sy)
    if sx > 1:
        x = cx
    else:
        x = R.uniform(g, R.f32(R.f32(cx - 0.5) + R.f32(0.5 * sx)), R.f32(R.f32(cx + 0.5) - R.f32(0.5 * sx)))
    if sy > 1:
        y = cy
    else:
        y = R.uniform(g, R.f32(R.f32(cy - 0.5) + R.f32(0.5 * sy)), R.f32(R.f32(cy + 0.5) - R.f32(0.5 * sy)))
    return x, y


@njit(cache=True, nogil=True)
def create(F, I, alive, contact, n, ft, solid, g, t):
    """Sim.create's engine part for template t: (slot, new n); slot -1 when
    no slot or no tile is free (the position is drawn even without a slot,
    the heading only with both). The caller writes the new object's storage
    defaults and runs its lets (DSL)."""
    nt = solid.shape[0] * solid.shape[1]
    return create_into(F, I, alive, contact, n, ft, solid, g, t, np.empty(nt, np.bool_), np.empty(nt, np.bool_))


@_free
def create_into(F, I, alive, contact, n, ft, solid, g, t, taken, seen):
    """`create` with the caller's scratch for its random tile (see
    random_tile_into): allocates nothing."""
    cap = alive.shape[0]
    slot = -1
    for k in range(n):
        if not alive[k]:
            slot = k
            break
    if slot < 0 and n < cap:
        slot = n
    f = random_tile_into(solid, F, alive, n, g, taken, seen)
    if f < 0:
        return -1, n
    H, W = solid.shape
    x, y = point_in_tile(f, W, H, ft[t, TSX], ft[t, TSY], g)
    if slot < 0:
        return -1, n
    hx, hy = R.direction(g)
    if slot >= n:                           # slot == n: every field of it is written below
        n = slot + 1
    F[FX, slot] = x
    F[FY, slot] = y
    F[FHX, slot] = hx
    F[FHY, slot] = hy
    alive[slot] = True
    I[ITPL, slot] = t
    F[FZ, slot] = ft[t, TZC]
    F[FVX, slot] = 0.0
    F[FVY, slot] = 0.0
    F[FVZ, slot] = 0.0
    F[FHP, slot] = ft[t, THP]
    I[ISTUN, slot] = 0
    I[IHOLD, slot] = NONE
    I[IEQ, slot] = NONE
    contact[slot, :] = False
    contact[:, slot] = False
    return slot, n


# --- compiling once ------------------------------------------------------------------------------

# act and create compile in geometry's and rng's kernels, and every kernel movement's constants
cache_depends_on(globals(), G, R, mv)

_READY = [False]


def ensure_compiled() -> None:
    """Compile (or load from numba's cache) the kernels a caller calls, once
    per process, with the argument types `statics` and the State's arrays
    give (the others compile inside them)."""
    if _READY[0]:
        return
    G.ensure_compiled()
    solid = np.zeros((4, 4), dtype=np.bool_)
    solid[1, 1] = True
    grid = frozen_grid(G.NativeWorld(solid, 4.0, 4.0).grid)
    ft = np.zeros((1, NCOL))
    ft[0, TR] = 0.2
    ft[0, TSTEP] = 0.04
    ft[0, TCOS] = 1.0
    F = np.zeros((9, 4))
    I = np.full((4, 4), -1, dtype=np.int64)
    I[ISTUN] = 0
    alive = np.zeros(4, dtype=np.bool_)
    contact = np.zeros((4, 4), dtype=np.bool_)
    g = R.new(1)
    slot, n = create(F, I, alive, contact, 0, ft, grid[0], g, 0)
    stun_tick(I, slot)
    act(F, I, alive, n, ft, grid, True, 2.0, 2.0, slot, 1, 1.0, 0.5, *move_scratch(4, solid))
    physics(F, I, alive, n, ft, 2.0, 2.0)
    contacts(F, I, alive, contact, n, ft)
    follow(F, I, alive, n, ft)
    destroys(I, alive, contact, n, np.zeros(0, dtype=np.int64), np.zeros((4, 1, 2)),
             np.zeros((1, 1), dtype=np.bool_))
    player_count(I, alive, n, 0)
    _READY[0] = True
