"""An independent check that a level is winnable: its own rasterisation of
the walls (at another resolution than the engine's grid) and its own search."""
from __future__ import annotations

import math
from collections import deque

import numpy as np

STEP = 0.2


def occupancy(level, inflate: float):
    hw, hh = level.half
    xs = np.arange(-hw + STEP / 2, hw, STEP)
    ys = np.arange(-hh + STEP / 2, hh, STEP)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    free = (np.abs(X) <= hw - inflate) & (np.abs(Y) <= hh - inflate)
    for cx, cy, hx, hy, _h in level.boxes:
        free &= np.hypot(np.maximum(np.abs(X - cx) - hx, 0), np.maximum(np.abs(Y - cy) - hy, 0)) >= inflate
    for cx, cy, r, _h in level.cylinders:
        free &= np.hypot(X - cx, Y - cy) >= r + inflate
    return xs, ys, free


def reachable_from(level, x: float, y: float, inflate: float):
    xs, ys, free = occupancy(level, inflate)
    i0, j0 = int((x - xs[0]) / STEP + 0.5), int((y - ys[0]) / STEP + 0.5)
    seen = np.zeros_like(free)
    if not free[i0, j0]:
        return xs, ys, seen
    q = deque([(i0, j0)])
    seen[i0, j0] = True
    while q:
        i, j = q.popleft()
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < len(xs) and 0 <= b < len(ys) and free[a, b] and not seen[a, b]:
                seen[a, b] = True
                q.append((a, b))
    return xs, ys, seen


def can_reach(xs, ys, seen, x: float, y: float, within: float) -> bool:
    """Some reachable cell centre lies within `within` of (x, y)."""
    ii = np.flatnonzero((xs > x - within - STEP) & (xs < x + within + STEP))
    jj = np.flatnonzero((ys > y - within - STEP) & (ys < y + within + STEP))
    for i in ii:
        for j in jj:
            if seen[i, j] and math.hypot(xs[i] - x, ys[j] - y) <= within:
                return True
    return False


def can_reach_box(xs, ys, seen, x0: float, y0: float, x1: float, y1: float) -> bool:
    """Some reachable cell centre lies inside the box."""
    ii = np.flatnonzero((xs >= x0) & (xs <= x1))
    jj = np.flatnonzero((ys >= y0) & (ys <= y1))
    return bool(len(ii) and len(jj) and seen[np.ix_(ii, jj)].any())
