"""Kinematic movement and the analytic sweeps (the original's Collision.cs,
Graphics.cs and Body.cs, in plain Python floats: per-object work on a few
numbers is faster without numpy).

Two families of swept-disc tests, as in the original:

* movement (`Collision.Move`): the mover, a disc of radius (sx + sy)/4,
  against the arena walls (slabs), the solid tiles (their boxes grown by the
  radius, square corners: `sweep_circle_aabb`), circles (`sweep_circle_circle`)
  and cuboids (rounded rectangles, corner radius 0.2 * the smaller half size:
  `sweep_circle_rounded_rect`); conservative advancement, at most 8 steps,
  hits within 1e-4 of the earliest merged (normals summed), a push-off of
  1e-3 along the normal after each hit, sliding (the remaining motion loses
  its component into the surface), and a final clamp inside the arena;
* rays (`Graphics.BodyHit2D`, `BeamObjectHit`): a unit direction, distances
  in units; a cuboid counts as its box grown by the radius, and is ignored
  when the ray leaves it within 0.1; a circle counts from the start (0) when
  the ray starts inside it and heads inward, and is ignored when it heads out.
"""
from __future__ import annotations

import math

EPS = 1e-5            # Collision.EPS
SEP = 1e-3            # push-off after each time of impact
MERGE_EPS = 1e-4      # hits this close to the earliest are merged
MAX_STEPS = 8         # conservative-advancement iterations
CORNER_EPS = 1e-5     # SweepCircleAABB: entering both slabs at once is a corner
FEATURE_EPS = 1e-4    # SweepCircleRoundedRectangle: on a flat edge
RAY_AXIS_EPS = 1e-4   # Graphics.SweepCircle: a direction component below this is 0
NEAR_EXIT = 0.1       # Graphics.SweepCircle: a cuboid left within 0.1 is ignored
MAXT = 1e6            # Graphics.MAXT
NEAR_DISTANCE = 0.01  # Body.Near: contact
TURN_DET = 0.0005     # VH.Clamped: clockwise below this det(dir, unit target), counter-clockwise above


# --- turning -------------------------------------------------------------------------

def unit(tx: float, ty: float):
    """Vector2.Normalize as the original computes it, v / sqrt(x*x + y*y), with
    IEEE division where the length is 0 (an underflowing vector: +-inf or NaN;
    Python would raise)."""
    n = math.sqrt(tx * tx + ty * ty)
    if n != 0.0:
        return tx / n, ty / n
    return (math.copysign(math.inf, tx) if tx != 0.0 else math.nan,
            math.copysign(math.inf, ty) if ty != 0.0 else math.nan)


def turn_toward(hx: float, hy: float, tx: float, ty: float, cos_a: float, sin_a: float):
    """The original's VH.Clamped: the heading (hx, hy) turned toward the
    nonzero vector (tx, ty) by one rotation step (cos_a, sin_a: the step's
    cosine and sine). The target is normalised first (u); with
    d = det(heading, u): d < 0.0005 rotates clockwise (a target exactly
    behind, or a hair to its left, turns clockwise), d > 0.0005
    counter-clockwise, and the rotated heading snaps to u when it has passed
    it (det(rotated, u) changed sign: > 0 clockwise, < 0 counter-clockwise);
    d == 0.0005 or NaN (a non-finite u) leaves the heading as it is. The
    rotated heading is not renormalised (nor is it in the original)."""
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


# --- movement sweeps (t in [0, 1] along the step d) ---------------------------------------

def sweep_walls(px, py, dx, dy, r, half_w, half_h, hits: list) -> None:
    """Collision.TryWalls: the arena's slabs (the bounds shrunk by r)."""
    if abs(dx) > EPS:
        if dx < 0.0:
            t = (-half_w + r - px) / dx
            n = (1.0, 0.0)
        else:
            t = (half_w - r - px) / dx
            n = (-1.0, 0.0)
        if 0.0 <= t <= 1.0:
            hits.append((t, n[0], n[1]))
    if abs(dy) > EPS:
        if dy < 0.0:
            t = (-half_h + r - py) / dy
            n = (0.0, 1.0)
        else:
            t = (half_h - r - py) / dy
            n = (0.0, -1.0)
        if 0.0 <= t <= 1.0:
            hits.append((t, n[0], n[1]))


def _normalize(x, y):
    n = math.sqrt(x * x + y * y)
    if n == 0.0:
        return math.nan, math.nan
    return x / n, y / n


def sweep_circle_circle(px, py, dx, dy, r0, qx, qy, r1):
    """Collision.SweepCircleCircle: (t, nx, ny) or None. Overlapping at the
    start: t = 0 and the normal points away from the other centre."""
    mx = px - qx
    my = py - qy
    r = r0 + r1
    a = dx * dx + dy * dy
    if a < EPS:
        return None
    b = 2.0 * (dx * mx + dy * my)
    c = mx * mx + my * my - r * r
    if c < 0.0:
        if mx == 0.0 and my == 0.0:
            nx, ny = _normalize(dx, dy)
        else:
            nx, ny = _normalize(mx, my)
        return (0.0, nx, ny)
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return None
    t0 = (-b - math.sqrt(disc)) / (2.0 * a)
    if t0 < 0.0 or t0 > 1.0:
        return None
    nx, ny = _normalize(px + dx * t0 - qx, py + dy * t0 - qy)
    return (t0, nx, ny)


def _slabs(px, py, dx, dy, minx, maxx, miny, maxy):
    if abs(dx) < EPS:
        if px < minx or px > maxx:
            return None
        tx1, tx2 = -math.inf, math.inf
    else:
        inv = 1.0 / dx
        tx1 = (minx - px) * inv
        tx2 = (maxx - px) * inv
        if tx1 > tx2:
            tx1, tx2 = tx2, tx1
    if abs(dy) < EPS:
        if py < miny or py > maxy:
            return None
        ty1, ty2 = -math.inf, math.inf
    else:
        inv = 1.0 / dy
        ty1 = (miny - py) * inv
        ty2 = (maxy - py) * inv
        if ty1 > ty2:
            ty1, ty2 = ty2, ty1
    return tx1, tx2, ty1, ty2


def sweep_circle_aabb(px, py, dx, dy, r, cx, cy, hx, hy):
    """Collision.SweepCircleAABB: the box (centre c, half sizes h) grown by r
    (square corners); (t, nx, ny) or None. t = 0 when already inside."""
    s = _slabs(px, py, dx, dy, cx - hx - r, cx + hx + r, cy - hy - r, cy + hy + r)
    if s is None:
        return None
    tx1, tx2, ty1, ty2 = s
    t_enter = tx1 if tx1 > ty1 else ty1
    t_exit = tx2 if tx2 < ty2 else ty2
    if t_enter > t_exit or t_exit < 0.0 or t_enter > 1.0:
        return None
    t = t_enter if t_enter > 0.0 else 0.0
    if abs(tx1 - ty1) < CORNER_EPS:
        qx = px + dx * t
        qy = py + dy * t
        kx = min(max(qx, cx - hx), cx + hx)
        ky = min(max(qy, cy - hy), cy + hy)
        nx, ny = _normalize(qx - kx, qy - ky)
        if nx != nx:                                  # the centre inside the box itself
            nx, ny = _normalize(-dx, -dy)
    elif tx1 > ty1:
        nx, ny = (-1.0, 0.0) if dx > 0.0 else (1.0, 0.0)
    else:
        nx, ny = (0.0, -1.0) if dy > 0.0 else (0.0, 1.0)
    return (t, nx, ny)


def sweep_circle_rounded_rect(px, py, dx, dy, r, cx, cy, hx, hy):
    """Collision.SweepCircleRoundedRectangle: the box with corners rounded by
    0.2 * min(hx, hy), grown by r; (t, nx, ny) or None."""
    cr = 0.2 * min(hx, hy)
    h = sweep_circle_aabb(px, py, dx, dy, r, cx, cy, hx, hy)
    if h is None:
        return None
    t0 = h[0]
    ix = px + dx * t0
    iy = py + dy * t0
    ihx = hx - cr
    ihy = hy - cr
    fx = min(max(ix, cx - ihx), cx + ihx)
    fy = min(max(iy, cy - ihy), cy + ihy)
    ex = ix - fx
    ey = iy - fy
    if ex * ex + ey * ey < FEATURE_EPS * FEATURE_EPS:
        return h
    return sweep_circle_circle(px, py, dx, dy, r, fx, fy, cr)


def move(px, py, dx, dy, r, half_w, half_h, obstacles, tile_hits=None):
    """Collision.Move: the mover's new centre after trying to move by (dx, dy).

    obstacles: (box, ox, oy, a, b) per object it can bump into: box False, a
    circle of radius a (b unused); box True, a cuboid of half sizes (a, b).
    tile_hits(px, py, dx, dy, r) -> iterable of (t, nx, ny): the solid tiles.
    """
    tx, ty = dx, dy
    lo_x, hi_x = -half_w + r, half_w - r
    lo_y, hi_y = -half_h + r, half_h - r
    eps2 = EPS * EPS
    for _ in range(MAX_STEPS):
        if tx * tx + ty * ty <= eps2:
            break
        hits = []
        # Collision.TryWalls: the arena's slabs (the bounds shrunk by r)
        if tx > EPS:
            t = (hi_x - px) / tx
            if 0.0 <= t <= 1.0:
                hits.append((t, -1.0, 0.0))
        elif tx < -EPS:
            t = (lo_x - px) / tx
            if 0.0 <= t <= 1.0:
                hits.append((t, 1.0, 0.0))
        if ty > EPS:
            t = (hi_y - py) / ty
            if 0.0 <= t <= 1.0:
                hits.append((t, 0.0, -1.0))
        elif ty < -EPS:
            t = (lo_y - py) / ty
            if 0.0 <= t <= 1.0:
                hits.append((t, 0.0, 1.0))
        if tile_hits is not None:
            hits.extend(tile_hits(px, py, tx, ty, r))
        for (box, ox, oy, a, b) in obstacles:
            if box:
                h = sweep_circle_rounded_rect(px, py, tx, ty, r, ox, oy, a, b)
            else:
                h = sweep_circle_circle(px, py, tx, ty, r, ox, oy, a)
            if h is not None:
                hits.append(h)
        if not hits:
            px += tx
            py += ty
            break
        if len(hits) == 1:
            best, nx, ny = hits[0]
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
            for h in hits:
                if h[0] < best:
                    best = h[0]
            if best > 1.0 - EPS:
                px += tx
                py += ty
                break
            sx = sy = 0.0
            for h in hits:
                if abs(h[0] - best) <= MERGE_EPS:
                    sx += h[1]
                    sy += h[2]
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


# --- rays (unit direction, distances) --------------------------------------------------------

def bound_hit(px, py, ux, uy, r, half_w, half_h) -> float:
    """Graphics.SceneBoundHit2D: the distance along the unit (ux, uy) to the
    arena's bounds shrunk by r; 0 if (px, py) is outside them."""
    lo_x, hi_x = -half_w + r, half_w - r
    lo_y, hi_y = -half_h + r, half_h - r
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


def ray_circle(px, py, ux, uy, r, qx, qy, rq) -> float:
    """Graphics.SweepCircle for a non-cuboid: entry distance, or -1."""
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


def ray_box(px, py, ux, uy, r, cx, cy, hx, hy) -> float:
    """Graphics.SweepCircle for a cuboid: the box grown by r; entry distance
    (0 from inside), or -1 (missed, or left within 0.1)."""
    ax, ay = hx + r, hy + r
    if abs(ux) < RAY_AXIS_EPS:
        if px < cx - ax or px > cx + ax:
            return -1.0
        tx1, tx2 = -math.inf, math.inf
    else:
        tx1 = (cx - ax - px) / ux
        tx2 = (cx + ax - px) / ux
        if tx1 > tx2:
            tx1, tx2 = tx2, tx1
    if abs(uy) < RAY_AXIS_EPS:
        if py < cy - ay or py > cy + ay:
            return -1.0
        ty1, ty2 = -math.inf, math.inf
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


# --- body distance ---------------------------------------------------------------------------

def body_gap(ax, ay, a_box, a_hx, a_hy, a_r, bx, by, b_box, b_hx, b_hy, b_r) -> float:
    """Body.BodyDistance2D: circle-circle centre distance minus the radii;
    box-box the Chebyshev gap; circle-box the distance from the circle's centre
    to the box (clamped point) minus the radius."""
    if not a_box and not b_box:
        dx = ax - bx
        dy = ay - by
        return math.sqrt(dx * dx + dy * dy) - a_r - b_r
    if a_box and b_box:
        return max(bx - b_hx - (ax + a_hx), ax - a_hx - (bx + b_hx),
                   by - b_hy - (ay + a_hy), ay - a_hy - (by + b_hy))
    if a_box:       # the circle is b
        cx, cy, r, rx, ry, hx, hy = bx, by, b_r, ax, ay, a_hx, a_hy
    else:
        cx, cy, r, rx, ry, hx, hy = ax, ay, a_r, bx, by, b_hx, b_hy
    kx = min(max(cx, rx - hx), rx + hx)
    ky = min(max(cy, ry - hy), ry + hy)
    dx = cx - kx
    dy = cy - ky
    return math.sqrt(dx * dx + dy * dy) - r
