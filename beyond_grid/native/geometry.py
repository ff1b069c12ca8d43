"""A level's static geometry as numba kernels, bit for bit the reference's
`beyond_grid.world.World` (and `movement.move`).

The tables come from the same level data as the reference's meshes: the
solid grid, the caster radii, the arena's size. Rays follow the exact rule
(`world.exact_fractions`, see `beyond_grid.world`'s notes): the least
fraction over the union's edges the segment crosses within their extent
(+-1e-9), each edge's fraction by Bullet's plane formula. Here the edges are
found by walking the tiles the segment crosses (a DDA over the grid padded by
ceil(r) + 1 tiles), each tile listing every edge within 1e-6 of it: an edge
the rule accepts at fraction f lies within ~1e-13 of the ray's point at f,
so it is listed in the tile the walk holds at f, and the walk stops once the
tile it leaves is past the best fraction found. The value is a minimum, so
the order edges are met in does not matter.

Everything else (the 0.1 rule, `inside`, `clearance`, the per-cell move
rule, `movement.move`) is the reference's Python written again operation for
operation, in the same order, with the same comparisons (Python's min/max
and numpy's minimum/maximum differ on NaN and signed zeros; each is copied
where the reference uses it).

No fastmath (so no reassociation and no contraction of a * b + c into a
fused multiply-add: numba emits plain fmul/fadd without the `contract` flag,
and LLVM fuses only flagged operations; `tests/test_native_geometry.py`
checks the compiled code has no FMA instruction, and bit identity on this
CPU).
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np
from numba import njit

from beyond_grid import world as _world
from beyond_grid.native import cache_depends_on, free_kernel
from beyond_grid.world import EDGE_EPS, edge_table

MAXT = 1e6
NEAR_EXIT = 0.1
AXIS_EPS = 1e-4
EPS = 1e-5
CORNER_EPS = 1e-5
FEATURE_EPS = 1e-4
SEP = 1e-3
MERGE_EPS = 1e-4
MAX_STEPS = 8
CELL_PAD = 1e-6          # an edge is listed in every tile within this of it (>> rounding, >> EDGE_EPS)
# Every kernel: cache=True, nogil=True; fastmath off (numba's default), no parallel.
# Those the frame loop calls allocate nothing and run without numba's reference
# counting (free_kernel: its atomic increments cost more than most of these kernels).
_free = free_kernel()



# --- numpy's and Python's min / max, as the reference uses them --------------------------------

@_free
def _np_min(a, b):
    """np.minimum: NaN if either is; b on a tie (so the sign of a zero is b's)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@_free
def _np_max(a, b):
    if a != a:
        return a
    if b != b:
        return b
    return a if a > b else b


@_free
def _py_min(a, b):
    """Python's min(a, b): a unless b < a."""
    return b if b < a else a


@_free
def _py_max(a, b):
    return b if b > a else a


# --- rays: the exact rule ------------------------------------------------------------------

@_free
def edge_fraction(edges, e, fx, fy, tx, ty):
    """The exact rule for edge e: its fraction along (fx, fy) -> (tx, ty), 1.0
    when the segment does not cross it within its extent. Bullet's
    btTriangleRaycastCallback for the edge's wall, in double: n = 2 d (+-1, 0, 0)
    (or (0, -+1, 0)), dist_a = n.from - n.v0, dist_b = n.to - n.v0, crossed
    when dist_a * dist_b < 0, fraction dist_a / (dist_a - dist_b): the factors
    2 and the signs cancel exactly, leaving A / (A - B) below."""
    c = edges[e, 1]
    d = edges[e, 4]
    if edges[e, 0] == 0.0:
        pf = fx
        pt = tx
        af = fy
        at = ty
    else:
        pf = fy
        pt = ty
        af = fx
        at = tx
    dc = d * c
    A = d * pf - dc
    B = d * pt - dc
    if not ((A + A) * (B + B) < 0.0):
        return 1.0
    f = A / (A - B)
    if not (f < 1.0):
        return 1.0
    p = (1.0 - f) * af + f * at
    if p >= edges[e, 5] and p <= edges[e, 6]:
        return f
    return 1.0


@_free
def ray_fraction(rad, ox, oy, fx, fy, tx, ty):
    """`world.exact_fractions` for one ray, by a walk over the padded grid's
    tiles (see the module notes); 1.0 when nothing is hit."""
    edges, cstart, clist, P, NX, NY = rad
    if edges.shape[0] == 0:
        return 1.0
    U0 = fx + ox + P
    V0 = fy + oy + P
    du = tx - fx
    dv = ty - fy
    if not (math.isfinite(U0) and math.isfinite(V0) and math.isfinite(du) and math.isfinite(dv)):
        return 1.0
    s0 = 0.0
    s1 = 1.0
    if du == 0.0:
        if U0 < 0.0 or U0 > NX:
            return 1.0
    else:
        a = (0.0 - U0) / du
        b = (NX - U0) / du
        if a > b:
            a, b = b, a
        s0 = max(s0, a)
        s1 = min(s1, b)
    if dv == 0.0:
        if V0 < 0.0 or V0 > NY:
            return 1.0
    else:
        a = (0.0 - V0) / dv
        b = (NY - V0) / dv
        if a > b:
            a, b = b, a
        s0 = max(s0, a)
        s1 = min(s1, b)
    if s0 > s1:
        return 1.0
    j = int(math.floor(U0 + s0 * du))
    i = int(math.floor(V0 + s0 * dv))
    j = min(max(j, 0), NX - 1)
    i = min(max(i, 0), NY - 1)
    sj = 1 if du > 0.0 else -1
    si = 1 if dv > 0.0 else -1
    best = 1.0
    while True:
        cell = i * NX + j
        for q in range(cstart[cell], cstart[cell + 1]):
            f = edge_fraction(edges, clist[q], fx, fy, tx, ty)
            if f < best:
                best = f
        if du > 0.0:
            tj = ((j + 1) - U0) / du
        elif du < 0.0:
            tj = (j - U0) / du
        else:
            tj = math.inf
        if dv > 0.0:
            ti = ((i + 1) - V0) / dv
        elif dv < 0.0:
            ti = (i - V0) / dv
        else:
            ti = math.inf
        texit = min(tj, ti)
        if best <= texit or texit >= s1:
            break
        if tj <= ti:
            j += sj
            if j < 0 or j >= NX:
                break
        else:
            i += si
            if i < 0 or i >= NY:
                break
    return best


# --- World's analytic tests ------------------------------------------------------------------

@_free
def clearance(grid, x, y):
    """World.clearance (0 for a non-finite point, where the reference raises)."""
    solid, ring, ox, oy = grid
    H, W = solid.shape
    u = x + ox
    v = y + oy
    if not (math.isfinite(u) and math.isfinite(v)):
        return 0.0
    j = int(math.floor(u))
    i = int(math.floor(v))
    if i < 0 or j < 0 or i >= H or j >= W:
        return 0.0
    k = ring[i, j]
    if k < 0:
        return 0.0
    fu = u - j
    fv = v - i
    m = _py_min(_py_min(_py_min(fu, 1.0 - fu), fv), 1.0 - fv)
    return k + m


@_free
def _near_range(grid, x, y, reach):
    """World._cells_near's window: the cells (i0..i1, j0..j1) within Chebyshev
    reach of (x, y); its solid ones, rows then columns, are the cells near."""
    solid, ring, ox, oy = grid
    H, W = solid.shape
    u = x + ox
    v = y + oy
    j0 = max(int(math.floor(u - reach)), 0)
    j1 = min(int(math.ceil(u + reach)) - 1, W - 1)
    i0 = max(int(math.floor(v - reach)), 0)
    i1 = min(int(math.ceil(v + reach)) - 1, H - 1)
    return i0, i1, j0, j1


@_free
def inside(grid, x, y, r, tol):
    """World.inside."""
    solid = grid[0]
    r = r + tol
    if clearance(grid, x, y) > r + 1e-6:
        return False
    i0, i1, j0, j1 = _near_range(grid, x, y, r)
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            if solid[i, j]:
                return True
    return False


@_free
def bound_hit(px, py, ux, uy, r, half_w, half_h):
    """movement.bound_hit."""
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


@_free
def ray_circle(px, py, ux, uy, r, qx, qy, rq):
    """movement.ray_circle."""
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


@_free
def ray_box(px, py, ux, uy, r, cx, cy, hx, hy):
    """movement.ray_box."""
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


@_free
def _near_pass(grid, px, py, ux, uy, r):
    """World._near_pass over World._cells_near(px, py, r + 0.1 + 1e-9):
    (found, best), cells in order, strict <. Walks the grid in place (no
    list of cells: this runs inside the VM, which allocates nothing)."""
    solid, ring, ox, oy = grid
    i0, i1, j0, j1 = _near_range(grid, px, py, r + NEAR_EXIT + 1e-9)
    found = False
    best = 0.0
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            if solid[i, j]:
                t = ray_box(px, py, ux, uy, r, (j + 0.5) - ox, (i + 0.5) - oy, 0.5, 0.5)
                if t >= 0.0 and (not found or t < best):
                    best = t
                    found = True
    return found, best


@_free
def _near_pass_many1(grid, px, py, U, V, r):
    """One ray of World._near_pass_many (numpy's semantics) over the same
    cells as `_near_pass`: inf when no cell counts."""
    solid, ring, ox, oy = grid
    i0, i1, j0, j1 = _near_range(grid, px, py, r + NEAR_EXIT + 1e-9)
    h = 0.5 + r
    zx = abs(U) < AXIS_EPS
    zy = abs(V) < AXIS_EPS
    safe_u = 1.0 if zx else U
    safe_v = 1.0 if zy else V
    best = math.inf
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            if not solid[i, j]:
                continue
            cx = (j + 0.5) - ox
            cy = (i + 0.5) - oy
            a1 = (cx - h - px) / safe_u
            a2 = (cx + h - px) / safe_u
            b1 = (cy - h - py) / safe_v
            b2 = (cy + h - py) / safe_v
            tx1 = -math.inf if zx else _np_min(a1, a2)
            tx2 = math.inf if zx else _np_max(a1, a2)
            ty1 = -math.inf if zy else _np_min(b1, b2)
            ty2 = math.inf if zy else _np_max(b1, b2)
            out_x = zx and (px < cx - h or px > cx + h)
            out_y = zy and (py < cy - h or py > cy + h)
            enter = _np_max(tx1, ty1)
            leave = _np_min(tx2, ty2)
            if (not out_x) and (not out_y) and enter <= leave and leave > NEAR_EXIT:
                t = _np_max(enter, 0.0)
                if t < best:                 # no NaN here (excluded above): numpy's min
                    best = t
    return best


@_free
def sweep(grid, rad, x, y, ux, uy, r, limit):
    """World.sweep."""
    solid, ring, ox, oy = grid
    if rad[0].shape[0] == 0 or not (limit > 0.0):
        return MAXT
    if not inside(grid, x, y, r, 1e-9):
        f = ray_fraction(rad, ox, oy, x, y, x + ux * limit, y + uy * limit)
        if f >= 1.0:
            return MAXT
        d = f * limit
        if d > NEAR_EXIT:
            return d
    found, best = _near_pass(grid, x, y, ux, uy, r)
    if found and best <= NEAR_EXIT:
        return best
    if limit <= NEAR_EXIT:
        return best if found else MAXT
    sx = x + ux * NEAR_EXIT
    sy = y + uy * NEAR_EXIT
    rest = limit - NEAR_EXIT
    f = ray_fraction(rad, ox, oy, sx, sy, x + ux * limit, y + uy * limit)
    if f >= 1.0:
        return best if found else MAXT
    d = NEAR_EXIT + f * rest
    return d if (not found or d < best) else best


@njit(cache=True, nogil=True)
def sweep_many(grid, rad, x, y, ux, uy, r, limit):
    """World.sweep_many (limit: one per ray)."""
    solid, ring, ox, oy = grid
    n = ux.shape[0]
    out = np.full(n, MAXT)
    if rad[0].shape[0] == 0 or n == 0:
        return out
    todo = np.empty(n, np.int64)
    nt = 0
    if inside(grid, x, y, r, 1e-9):
        for k in range(n):
            if limit[k] > 0.0:
                todo[nt] = k
                nt += 1
    else:
        allfar = True
        d = np.empty(n)
        hit = np.empty(n, np.bool_)
        for k in range(n):
            f = ray_fraction(rad, ox, oy, x, y, ux[k] * limit[k] + x, uy[k] * limit[k] + y)
            d[k] = f * limit[k]
            hit[k] = f < 1.0
            if not (d[k] > NEAR_EXIT):
                allfar = False
            if hit[k]:
                out[k] = d[k]
        if allfar:
            return out
        for k in range(n):
            if hit[k] and d[k] <= NEAR_EXIT and limit[k] > 0.0:
                todo[nt] = k
                nt += 1
    if nt == 0:
        return out
    best = np.full(nt, math.inf)
    for m in range(nt):
        k = todo[m]
        if nt <= 4:                      # the reference's scalar rule for a few rays
            found, b = _near_pass(grid, x, y, ux[k], uy[k], r)
            best[m] = b if found else math.inf
        else:
            best[m] = _near_pass_many1(grid, x, y, ux[k], uy[k], r)
    for m in range(nt):
        k = todo[m]
        b = best[m]
        out[k] = MAXT if math.isinf(b) else b
        if not (b <= NEAR_EXIT) and limit[k] > NEAR_EXIT:
            lim = limit[k]
            fu = ux[k]
            fv = uy[k]
            f = ray_fraction(rad, ox, oy, x + fu * NEAR_EXIT, y + fv * NEAR_EXIT, x + fu * lim, y + fv * lim)
            dd = NEAR_EXIT + f * (lim - NEAR_EXIT) if f < 1.0 else MAXT
            out[k] = _np_min(out[k], dd)
    return out


# --- moves ---------------------------------------------------------------------------------

@_free
def _normalize(x, y):
    n = math.sqrt(x * x + y * y)
    if n == 0.0:
        return math.nan, math.nan
    return x / n, y / n


@_free
def sweep_circle_aabb(px, py, dx, dy, r, cx, cy, hx, hy):
    """movement.sweep_circle_aabb: (hit, t, nx, ny)."""
    minx = cx - hx - r
    maxx = cx + hx + r
    miny = cy - hy - r
    maxy = cy + hy + r
    if abs(dx) < EPS:
        if px < minx or px > maxx:
            return False, 0.0, 0.0, 0.0
        tx1 = -math.inf
        tx2 = math.inf
    else:
        inv = 1.0 / dx
        tx1 = (minx - px) * inv
        tx2 = (maxx - px) * inv
        if tx1 > tx2:
            tx1, tx2 = tx2, tx1
    if abs(dy) < EPS:
        if py < miny or py > maxy:
            return False, 0.0, 0.0, 0.0
        ty1 = -math.inf
        ty2 = math.inf
    else:
        inv = 1.0 / dy
        ty1 = (miny - py) * inv
        ty2 = (maxy - py) * inv
        if ty1 > ty2:
            ty1, ty2 = ty2, ty1
    t_enter = tx1 if tx1 > ty1 else ty1
    t_exit = tx2 if tx2 < ty2 else ty2
    if t_enter > t_exit or t_exit < 0.0 or t_enter > 1.0:
        return False, 0.0, 0.0, 0.0
    t = t_enter if t_enter > 0.0 else 0.0
    if abs(tx1 - ty1) < CORNER_EPS:
        qx = px + dx * t
        qy = py + dy * t
        kx = _py_min(_py_max(qx, cx - hx), cx + hx)
        ky = _py_min(_py_max(qy, cy - hy), cy + hy)
        nx, ny = _normalize(qx - kx, qy - ky)
        if nx != nx:
            nx, ny = _normalize(-dx, -dy)
    elif tx1 > ty1:
        nx = -1.0 if dx > 0.0 else 1.0
        ny = 0.0
    else:
        nx = 0.0
        ny = -1.0 if dy > 0.0 else 1.0
    return True, t, nx, ny


@_free
def move_hits_into(grid, x, y, dx, dy, r, out, start):
    """World.move_hits into out[start:] (rows (t, nx, ny), up then right);
    how many. `out` has room for a row per tile of the grid past `start`
    (move_rows), so no move can overflow it."""
    solid, ring, ox, oy = grid
    H, W = solid.shape
    L = math.sqrt(dx * dx + dy * dy)
    if clearance(grid, x, y) - r > L + 1e-9:
        return 0
    e = r + 0.5
    x1 = x + dx
    y1 = y + dy
    j0 = max(int(math.floor((x if x < x1 else x1) - e + ox)), 0)
    j1 = min(int(math.floor((x if x > x1 else x1) + e + ox)), W - 1)
    i0 = max(int(math.floor((y if y < y1 else y1) - e + oy)), 0)
    i1 = min(int(math.floor((y if y > y1 else y1) + e + oy)), H - 1)
    n = start
    for i in range(i0, i1 + 1):
        cy = (i + 0.5) - oy
        for j in range(j0, j1 + 1):
            if solid[i, j]:
                ok, t, nx, ny = sweep_circle_aabb(x, y, dx, dy, r, (j + 0.5) - ox, cy, 0.5, 0.5)
                if ok:
                    out[n, 0] = t
                    out[n, 1] = nx
                    out[n, 2] = ny
                    n += 1
    return n - start


@njit(cache=True, nogil=True)
def move_hits(grid, x, y, dx, dy, r):
    """World.move_hits: an (k, 3) array of (t, nx, ny), rows up then columns right."""
    out = np.empty((grid[0].size, 3))
    return out[:move_hits_into(grid, x, y, dx, dy, r, out, 0)].copy()


@_free
def sweep_circle_circle(px, py, dx, dy, r0, qx, qy, r1):
    """movement.sweep_circle_circle: (hit, t, nx, ny)."""
    mx = px - qx
    my = py - qy
    r = r0 + r1
    a = dx * dx + dy * dy
    if a < EPS:
        return False, 0.0, 0.0, 0.0
    b = 2.0 * (dx * mx + dy * my)
    c = mx * mx + my * my - r * r
    if c < 0.0:
        if mx == 0.0 and my == 0.0:
            nx, ny = _normalize(dx, dy)
        else:
            nx, ny = _normalize(mx, my)
        return True, 0.0, nx, ny
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return False, 0.0, 0.0, 0.0
    t0 = (-b - math.sqrt(disc)) / (2.0 * a)
    if t0 < 0.0 or t0 > 1.0:
        return False, 0.0, 0.0, 0.0
    nx, ny = _normalize(px + dx * t0 - qx, py + dy * t0 - qy)
    return True, t0, nx, ny


@_free
def sweep_circle_rounded_rect(px, py, dx, dy, r, cx, cy, hx, hy):
    """movement.sweep_circle_rounded_rect: (hit, t, nx, ny)."""
    cr = 0.2 * _py_min(hx, hy)
    ok, t0, nx, ny = sweep_circle_aabb(px, py, dx, dy, r, cx, cy, hx, hy)
    if not ok:
        return False, 0.0, 0.0, 0.0
    ix = px + dx * t0
    iy = py + dy * t0
    ihx = hx - cr
    ihy = hy - cr
    fx = _py_min(_py_max(ix, cx - ihx), cx + ihx)
    fy = _py_min(_py_max(iy, cy - ihy), cy + ihy)
    ex = ix - fx
    ey = iy - fy
    if ex * ex + ey * ey < FEATURE_EPS * FEATURE_EPS:
        return True, t0, nx, ny
    return sweep_circle_circle(px, py, dx, dy, r, fx, fy, cr)


def move_rows(solid: np.ndarray, capacity: int) -> int:
    """The rows `move_into`'s hits need: the arena's 4 walls, an obstacle
    per object, a tile hit per tile of the grid."""
    return 4 + capacity + solid.size


@njit(cache=True, nogil=True)
def move(grid, tiles, px, py, dx, dy, r, half_w, half_h, obox, oxs, oys, oas, obs):
    """movement.move: the new centre. tiles: whether to meet the solid tiles
    (World.move_hits, as the reference's tile_hits); obstacles as arrays
    (box, x, y, a, b), in the reference's order."""
    nob = obox.shape[0]
    ob = np.empty((5, nob))
    for q in range(nob):
        ob[0, q] = 1.0 if obox[q] else 0.0
        ob[1, q] = oxs[q]
        ob[2, q] = oys[q]
        ob[3, q] = oas[q]
        ob[4, q] = obs[q]
    return move_into(grid, tiles, px, py, dx, dy, r, half_w, half_h, ob, nob, np.empty((4 + nob + grid[0].size, 3)))


@_free
def move_into(grid, tiles, px, py, dx, dy, r, half_w, half_h, ob, nob, hits):
    """`move` on the caller's arrays (it allocates nothing): obstacles
    ob[:, :nob] (rows: box (0/1), x, y, a, b), hits with move_rows rows."""
    tx = dx
    ty = dy
    lo_x = -half_w + r
    hi_x = half_w - r
    lo_y = -half_h + r
    hi_y = half_h - r
    eps2 = EPS * EPS
    for _ in range(MAX_STEPS):
        if tx * tx + ty * ty <= eps2:
            break
        n = 0
        if tx > EPS:
            t = (hi_x - px) / tx
            if 0.0 <= t <= 1.0:
                hits[n, 0] = t
                hits[n, 1] = -1.0
                hits[n, 2] = 0.0
                n += 1
        elif tx < -EPS:
            t = (lo_x - px) / tx
            if 0.0 <= t <= 1.0:
                hits[n, 0] = t
                hits[n, 1] = 1.0
                hits[n, 2] = 0.0
                n += 1
        if ty > EPS:
            t = (hi_y - py) / ty
            if 0.0 <= t <= 1.0:
                hits[n, 0] = t
                hits[n, 1] = 0.0
                hits[n, 2] = -1.0
                n += 1
        elif ty < -EPS:
            t = (lo_y - py) / ty
            if 0.0 <= t <= 1.0:
                hits[n, 0] = t
                hits[n, 1] = 0.0
                hits[n, 2] = 1.0
                n += 1
        if tiles:
            n += move_hits_into(grid, px, py, tx, ty, r, hits, n)
        for q in range(nob):
            if ob[0, q] != 0.0:
                ok, t, hx, hy = sweep_circle_rounded_rect(px, py, tx, ty, r, ob[1, q], ob[2, q], ob[3, q], ob[4, q])
            else:
                ok, t, hx, hy = sweep_circle_circle(px, py, tx, ty, r, ob[1, q], ob[2, q], ob[3, q])
            if ok:
                hits[n, 0] = t
                hits[n, 1] = hx
                hits[n, 2] = hy
                n += 1
        if n == 0:
            px += tx
            py += ty
            break
        if n == 1:
            best = hits[0, 0]
            nx = hits[0, 1]
            ny = hits[0, 2]
            if best > 1.0 - EPS:
                px += tx
                py += ty
                break
            if nx * nx + ny * ny < eps2:
                nx, ny = _normalize(-tx, -ty)
            elif nx * nx + ny * ny != 1.0:
                nx, ny = _normalize(nx, ny)
        else:
            best = 1.0
            for k in range(n):
                if hits[k, 0] < best:
                    best = hits[k, 0]
            if best > 1.0 - EPS:
                px += tx
                py += ty
                break
            sx = 0.0
            sy = 0.0
            for k in range(n):
                if abs(hits[k, 0] - best) <= MERGE_EPS:
                    sx += hits[k, 1]
                    sy += hits[k, 2]
            if sx * sx + sy * sy < eps2:
                nx, ny = _normalize(-tx, -ty)
            else:
                nx, ny = _normalize(sx, sy)
        if best > EPS:
            px += tx * best
            py += ty * best
            tx *= 1.0 - best
            ty *= 1.0 - best
        px += nx * SEP
        py += ny * SEP
        vn = tx * nx + ty * ny
        if vn < 0.0:
            tx -= nx * vn
            ty -= ny * vn
        if tx * tx + ty * ty > eps2:
            gx = px + tx
            if gx < lo_x:
                tx = lo_x - px
            elif gx > hi_x:
                tx = hi_x - px
            gy = py + ty
            if gy < lo_y:
                ty = lo_y - py
            elif gy > hi_y:
                ty = hi_y - py
    px = lo_x if px < lo_x else (hi_x if px > hi_x else px)
    py = lo_y if py < lo_y else (hi_y if py > hi_y else py)
    return px, py


# --- tables ----------------------------------------------------------------------------------

def radius_tables(solid: np.ndarray, r: float):
    """(edges, cell_start, cell_list, P, NX, NY) for radius r: the exact rule's
    edge table (`world.edge_table`) and, per tile of the grid padded by
    P = ceil(r) + 1 tiles, the edges within CELL_PAD of it (CSR)."""
    solid = np.asarray(solid, dtype=bool)
    H, W = solid.shape
    edges = edge_table(solid, r)
    P = int(math.ceil(r)) + 1
    NX, NY = W + 2 * P, H + 2 * P
    ox, oy = W / 2.0, H / 2.0
    per: list[list[int]] = [[] for _ in range(NX * NY)]
    for e, (kind, c, lo, hi, _d, _le, _he) in enumerate(edges.tolist()):
        if kind == 0.0:
            ua, ub, va, vb = c + ox + P, c + ox + P, lo + oy + P, hi + oy + P
        else:
            ua, ub, va, vb = lo + ox + P, hi + ox + P, c + oy + P, c + oy + P
        pad = CELL_PAD + EDGE_EPS
        for i in range(max(math.floor(va - pad), 0), min(math.floor(vb + pad), NY - 1) + 1):
            for j in range(max(math.floor(ua - pad), 0), min(math.floor(ub + pad), NX - 1) + 1):
                per[i * NX + j].append(e)
    start = np.zeros(NX * NY + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(p) for p in per])
    flat = np.array([e for p in per for e in p], dtype=np.int64)
    return (np.ascontiguousarray(edges), start, flat, float(P), NX, NY)


def ring_table(solid: np.ndarray) -> np.ndarray:
    """World._ring_distance as geometry.clearance takes it."""
    from beyond_grid.world import _ring_distance
    return np.ascontiguousarray(_ring_distance(solid), dtype=np.int64)


class NativeWorld:
    """The native tables of one level (solid grid, arena size, radii) and the
    reference World's calls on them: sweep, sweep_many, move_hits,
    clearance, inside, and move (movement.move with the tiles)."""

    def __init__(self, solid: np.ndarray, width: float, height: float, radii=()):
        ensure_compiled()
        self.solid = np.ascontiguousarray(np.asarray(solid, dtype=bool))
        self.H, self.W = self.solid.shape
        self.width = float(width)
        self.height = float(height)
        self.ox = self.W / 2.0
        self.oy = self.H / 2.0
        self.any_solid = bool(self.solid.any())
        self.grid = (self.solid, ring_table(self.solid), self.ox, self.oy)
        self._rad: dict[float, tuple] = {}
        for r in radii:
            self.tables(float(r))

    def tables(self, r: float):
        t = self._rad.get(r)
        if t is None:
            t = self._rad[r] = radius_tables(self.solid, r)
        return t

    def clearance(self, x: float, y: float) -> float:
        return clearance(self.grid, float(x), float(y))

    def inside(self, x: float, y: float, r: float, tol: float = 1e-9) -> bool:
        return bool(inside(self.grid, float(x), float(y), float(r), float(tol)))

    def sweep(self, x, y, ux, uy, r, limit) -> float:
        if not self.any_solid:
            return MAXT
        return sweep(self.grid, self.tables(float(r)), float(x), float(y), float(ux), float(uy), float(r),
                     float(limit))

    def sweep_many(self, x, y, ux, uy, r, limit) -> np.ndarray:
        ux = np.ascontiguousarray(ux, dtype=float)
        uy = np.ascontiguousarray(uy, dtype=float)
        n = len(ux)
        if not self.any_solid or n == 0:
            return np.full(n, MAXT)
        limit = np.asarray(limit, dtype=float)
        if limit.shape != (n,):
            limit = np.full(n, float(limit))
        return sweep_many(self.grid, self.tables(float(r)), float(x), float(y), ux, uy, float(r),
                          np.ascontiguousarray(limit))

    def move_hits(self, x, y, dx, dy, r):
        if not self.any_solid:
            return ()
        return [tuple(h) for h in move_hits(self.grid, float(x), float(y), float(dx), float(dy),
                                            float(r)).tolist()]

    def move(self, px, py, dx, dy, r, obstacles=(), tiles=True):
        """movement.move(px, py, dx, dy, r, width/2, height/2, obstacles,
        move_hits if tiles else None)."""
        ob = list(obstacles)
        box = np.array([bool(o[0]) for o in ob], dtype=np.bool_)
        cols = [np.array([float(o[k]) for o in ob], dtype=float) for k in range(1, 5)]
        return move(self.grid, bool(tiles and self.any_solid), float(px), float(py), float(dx), float(dy),
                    float(r), self.width / 2, self.height / 2, box, *cols)


# --- compiling once ------------------------------------------------------------------------

KERNELS = (edge_fraction, ray_fraction, clearance, inside, _near_range, bound_hit, ray_circle, ray_box,
           _near_pass, _near_pass_many1,
           sweep, sweep_many, _normalize, sweep_circle_aabb, move_hits, sweep_circle_circle,
           sweep_circle_rounded_rect, move, move_into, move_hits_into, _np_min, _np_max, _py_min, _py_max)
COMPILE_ESTIMATE_S = 10       # measured cold: 6.5 s on a 2-core machine (0.2 s warm, from the cache)
_READY = [False]


def _cached() -> bool:
    """Whether numba's cache holds every kernel's index (a warm start)."""
    try:
        import os
        for k in (ray_fraction, sweep, sweep_many, move_hits, move, clearance, inside):
            if not os.path.exists(k._cache._cache_file._index_path):  # type: ignore[union-attr]
                return False
        return True
    except Exception:                       # numba internals moved: just compile
        return False


def ensure_compiled() -> float:
    """Compile (or load from the cache) every kernel, once per process; the
    seconds it took. Says so on stderr when it has to compile."""
    if _READY[0]:
        return 0.0
    t0 = time.perf_counter()
    if not _cached():
        print(f"compiling the native engine, once: ~{COMPILE_ESTIMATE_S} s", file=sys.stderr, flush=True)
    solid = np.zeros((3, 3), dtype=bool)
    solid[1, 1] = True
    grid = (solid, ring_table(solid), 1.5, 1.5)
    rad = radius_tables(solid, 0.2)
    sweep(grid, rad, -1.0, -1.0, 1.0, 0.0, 0.2, 1.0)
    sweep_many(grid, rad, -1.0, -1.0, np.ones(2), np.zeros(2), 0.2, np.ones(2))
    move_hits(grid, -1.0, -1.0, 0.1, 0.1, 0.2)
    e = np.zeros(0)
    move(grid, True, -1.0, -1.0, 0.1, 0.1, 0.2, 1.5, 1.5, np.zeros(0, dtype=np.bool_), e, e, e, e)
    clearance(grid, 0.0, 0.0)
    inside(grid, 0.0, 0.0, 0.2, 1e-9)
    _READY[0] = True
    return time.perf_counter() - t0


# the kernels read world.py's constants (the exact rule's): an edit there compiles them again
cache_depends_on(globals(), _world)
