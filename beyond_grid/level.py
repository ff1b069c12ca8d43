"""Procedural levels: static geometry, where things can go, where they start.

A Level is a pure function of (spec, seed). Its static geometry is a list of
boxes and cylinders; an occupancy grid (cells of RES metres) records each
cell's clearance (distance to the nearest static surface). The *playable
area* is the largest 4-connected set of cells where the policy's character
fits; every object starts, and every spawn happens, inside it, so every
object can be reached (the paper's "no unwinnable levels"). A generator whose
playable area is too small a share of the free space is drawn again (with
the same seeded stream, so still deterministic).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from beyond_grid.spec import GameSpec, ObjectSpec, Spawn

RES = 0.25                  # occupancy grid cell, metres
MIN_SHARE = 0.85            # playable area / all cells the character fits in
MAX_TRIES = 60


class LevelError(Exception):
    """The generator cannot produce a playable level for this spec."""


@dataclass(frozen=True)
class Placement:
    x: float
    y: float
    fx: float
    fy: float


class Level:
    def __init__(self, spec: GameSpec, seed: int):
        self.spec = spec
        self.seed = seed
        rng = np.random.default_rng([seed, 0])
        me = spec.policy_object
        self.walker_radius = me.footprint
        for _ in range(MAX_TRIES):
            self.boxes: list[tuple] = []       # (cx, cy, hx, hy, height)
            self.cylinders: list[tuple] = []   # (cx, cy, r, height)
            self._outer_walls()
            for gen in spec.level:
                _GENERATORS[gen.kind](self, rng, gen.params)
            self._grid()
            if self.share < MIN_SHARE:
                continue
            placements = self._place_all(rng)
            if placements is not None:
                self.placements = placements
                break
        else:
            raise LevelError(f"{spec.file}: seed {seed}: no playable level in {MAX_TRIES} tries "
                             "(the level is too crowded for its objects)")
        self._tiles()

    # --- geometry -------------------------------------------------------------
    @property
    def half(self) -> tuple[float, float]:
        return self.spec.arena.width / 2, self.spec.arena.height / 2

    def _outer_walls(self):
        a = self.spec.arena
        hw, hh, t = a.width / 2, a.height / 2, a.wall_thickness / 2
        for cx, cy, hx, hy in [(0, hh + t, hw + 2 * t, t), (0, -hh - t, hw + 2 * t, t),
                               (hw + t, 0, t, hh + 2 * t), (-hw - t, 0, t, hh + 2 * t)]:
            self.boxes.append((cx, cy, hx, hy, a.wall_height))

    def free_at(self, x: float, y: float, r: float, margin: float) -> bool:
        """Whether a disc of radius r + margin at (x, y) clears all static shapes."""
        hw, hh = self.half
        if abs(x) + r + margin > hw or abs(y) + r + margin > hh:
            return False
        for cx, cy, hx, hy, _h in self.boxes[4:]:
            dx = max(abs(x - cx) - hx, 0.0)
            dy = max(abs(y - cy) - hy, 0.0)
            if dx * dx + dy * dy < (r + margin) ** 2:
                return False
        for cx, cy, cr, _h in self.cylinders:
            if math.hypot(x - cx, y - cy) < cr + r + margin:
                return False
        return True

    # --- the occupancy grid -----------------------------------------------------
    def _grid(self):
        hw, hh = self.half
        nx, ny = max(1, int(round(2 * hw / RES))), max(1, int(round(2 * hh / RES)))
        xs = -hw + (np.arange(nx) + 0.5) * (2 * hw / nx)
        ys = -hh + (np.arange(ny) + 0.5) * (2 * hh / ny)
        self.xs, self.ys = xs, ys
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        clear = np.full(X.shape, np.inf)
        for cx, cy, hx, hy, _h in self.boxes:
            dx = np.maximum(np.abs(X - cx) - hx, 0.0)
            dy = np.maximum(np.abs(Y - cy) - hy, 0.0)
            np.minimum(clear, np.hypot(dx, dy), out=clear)
        for cx, cy, r, _h in self.cylinders:
            np.minimum(clear, np.maximum(np.hypot(X - cx, Y - cy) - r, 0.0), out=clear)
        self.clearance = clear
        # half a cell of margin: the clearance changes by at most RES/2 between
        # a cell's centre and the next one's, so a path through cell centres
        # that all clear radius + RES/2 is a path the body really fits along
        walkable = clear >= self.walker_radius + RES / 2
        self.playable = _largest_component(walkable)
        total = int(walkable.sum())
        self.share = (int(self.playable.sum()) / total) if total else 0.0
        self._candidates: dict[float, np.ndarray] = {}

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        hw, hh = self.half
        i = int((x + hw) / (2 * hw) * len(self.xs))
        j = int((y + hh) / (2 * hh) * len(self.ys))
        return min(max(i, 0), len(self.xs) - 1), min(max(j, 0), len(self.ys) - 1)

    def candidates(self, radius: float) -> np.ndarray:
        """Flat indices of playable cells whose centre clears `radius` (plus a
        cell of slack for the jitter)."""
        got = self._candidates.get(radius)
        if got is None:
            ok = self.playable & (self.clearance >= radius + RES)
            got = self._candidates[radius] = np.flatnonzero(ok)
        return got

    def sample_point(self, rng: np.random.Generator, radius: float, spawn: Spawn,
                     placed: list, others: dict, tries: int = 300):
        """A point for an object of footprint `radius` obeying `spawn`, clear
        of the discs in `placed` [(x, y, r)]; `others` maps object kinds to
        their current positions (for away_from / near). None if none found."""
        cand = self.candidates(radius + spawn.clearance)
        if len(cand) == 0:
            return None
        ny = len(self.ys)
        for _ in range(tries):
            if spawn.mode == "region":
                x0, y0, x1, y1 = spawn.region
                x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
                i, j = self.cell_of(x, y)
                if not (self.playable[i, j] and self.clearance[i, j] >= radius + spawn.clearance + 0.05):
                    continue
            else:
                k = cand[int(rng.integers(len(cand)))]
                i, j = divmod(int(k), ny)
                x = self.xs[i] + rng.uniform(-RES / 2, RES / 2)
                y = self.ys[j] + rng.uniform(-RES / 2, RES / 2)
            if not self._constraints_ok(x, y, radius, spawn, placed, others):
                continue
            return float(x), float(y)
        return None

    @staticmethod
    def _constraints_ok(x, y, radius, spawn, placed, others) -> bool:
        for px, py, pr in placed:
            if (x - px) ** 2 + (y - py) ** 2 < (radius + pr + 0.2) ** 2:
                return False
        for kind, dist in spawn.away_from:
            for ox, oy in others.get(kind, ()):
                if (x - ox) ** 2 + (y - oy) ** 2 < dist * dist:
                    return False
        if spawn.near:
            kind, dist = spawn.near
            pts = others.get(kind, ())
            if pts and not any((x - ox) ** 2 + (y - oy) ** 2 <= dist * dist for ox, oy in pts):
                return False
        return True

    def _place_all(self, rng) -> dict[str, list[Placement]] | None:
        out: dict[str, list[Placement]] = {}
        placed: list = []
        others: dict = {}
        for obj in self.spec.objects:
            out[obj.name] = []
            for k in range(obj.count):
                xy = self._initial_point(rng, obj, k, placed, others)
                if xy is None:
                    return None
                x, y = xy
                placed.append((x, y, obj.footprint))
                others.setdefault(obj.name, []).append((x, y))
                out[obj.name].append(Placement(x, y, *self.facing(rng, obj.spawn, x, y, others)))
        return out

    def _initial_point(self, rng, obj: ObjectSpec, k: int, placed, others):
        sp = obj.spawn
        if sp.mode == "at":
            x, y = sp.points[k % len(sp.points)]
            # a ghost may overlap walls (a goal region behind a goal line); a solid may not
            if obj.body != "ghost" and not self.free_at(x, y, obj.footprint, 0.0):
                raise LevelError(f"{self.spec.file}: {obj.name} spawn point ({x}, {y}) is inside a wall")
            i, j = self.cell_of(x, y)
            if obj.character is not None and not self.playable[i, j]:
                return None
            return x, y
        return self.sample_point(rng, obj.footprint, sp, placed, others)

    @staticmethod
    def facing(rng, spawn: Spawn, x: float, y: float, others: dict) -> tuple[float, float]:
        f = spawn.facing
        if f == "random":
            a = rng.uniform(0, 2 * math.pi)
            return math.cos(a), math.sin(a)
        if f[0] == "toward":
            pts = others.get(f[1]) or [(0.0, 0.0)]
            ox, oy = pts[0]
            n = math.hypot(ox - x, oy - y)
            return ((ox - x) / n, (oy - y) / n) if n > 1e-9 else (1.0, 0.0)
        n = math.hypot(*f)
        return f[0] / n, f[1] / n

    # --- tiles ----------------------------------------------------------------
    def _tiles(self):
        t = self.spec.tiles
        self.tile_set = None
        if t is None:
            return
        x0, y0, x1, y1 = t.region
        nx, ny = max(1, int(round((x1 - x0) / t.cell))), max(1, int(round((y1 - y0) / t.cell)))
        self.tile_origin = (x0, y0)
        self.tile_shape = (nx, ny)
        reach = np.zeros((nx, ny), dtype=bool)
        ii, jj = np.nonzero(self.playable)
        ti = np.floor((self.xs[ii] - x0) / t.cell).astype(int)
        tj = np.floor((self.ys[jj] - y0) / t.cell).astype(int)
        ok = (ti >= 0) & (ti < nx) & (tj >= 0) & (tj < ny)
        reach[ti[ok], tj[ok]] = True
        self.tile_set = reach     # tiles that start set: exactly the reachable ones

    def tile_index(self, x: float, y: float) -> tuple[int, int] | None:
        t = self.spec.tiles
        i = math.floor((x - self.tile_origin[0]) / t.cell)
        j = math.floor((y - self.tile_origin[1]) / t.cell)
        if 0 <= i < self.tile_shape[0] and 0 <= j < self.tile_shape[1]:
            return i, j
        return None


def _largest_component(mask: np.ndarray) -> np.ndarray:
    """The largest 4-connected component of `mask`."""
    nx, ny = mask.shape
    label = np.zeros(mask.shape, dtype=np.int32)
    flat = mask.ravel()
    lab = label.ravel()
    best, best_size, current = 0, 0, 0
    for start in np.flatnonzero(flat):
        if lab[start]:
            continue
        current += 1
        lab[start] = current
        q = deque([int(start)])
        size = 0
        while q:
            k = q.popleft()
            size += 1
            i, j = divmod(k, ny)
            for n, ok in ((k - ny, i > 0), (k + ny, i < nx - 1), (k - 1, j > 0), (k + 1, j < ny - 1)):
                if ok and flat[n] and not lab[n]:
                    lab[n] = current
                    q.append(n)
        if size > best_size:
            best, best_size = current, size
    return label == best if best else np.zeros(mask.shape, dtype=bool)


# --- generators ---------------------------------------------------------------

def _count(rng, span) -> int:
    lo, hi = int(span[0]), int(span[1])
    return int(rng.integers(lo, hi + 1))


def _boxes(level: Level, rng, p):
    hw, hh = level.half
    for _ in range(_count(rng, p["count"])):
        for _try in range(50):
            w = rng.uniform(*p["size"][0]) / 2
            h = rng.uniform(*p["size"][1]) / 2
            x = rng.uniform(-hw + w + p["margin"], hw - w - p["margin"]) if hw - w - p["margin"] > -hw + w + p["margin"] else 0.0
            y = rng.uniform(-hh + h + p["margin"], hh - h - p["margin"]) if hh - h - p["margin"] > -hh + h + p["margin"] else 0.0
            if level.free_at(x, y, math.hypot(w, h), p["margin"]):
                level.boxes.append((x, y, w, h, p["height"]))
                break


def _pillars(level: Level, rng, p):
    hw, hh = level.half
    for _ in range(_count(rng, p["count"])):
        for _try in range(50):
            r = rng.uniform(*p["radius"])
            lim_x, lim_y = hw - r - p["margin"], hh - r - p["margin"]
            if lim_x <= 0 or lim_y <= 0:
                break
            x, y = rng.uniform(-lim_x, lim_x), rng.uniform(-lim_y, lim_y)
            if level.free_at(x, y, r, p["margin"]):
                level.cylinders.append((x, y, r, p["height"]))
                break


def _maze(level: Level, rng, p):
    """A perfect maze by randomised depth-first search over cells, with a
    share `loops` of the remaining inner walls knocked out."""
    nx, ny = p["cells"]
    hw, hh = level.half
    cw, ch = 2 * hw / nx, 2 * hh / ny
    t = p["wall"] / 2
    # walls[(i, j, 'e')] between (i, j) and (i+1, j); 'n' between (i, j) and (i, j+1)
    walls = {(i, j, "e") for i in range(nx - 1) for j in range(ny)}
    walls |= {(i, j, "n") for i in range(nx) for j in range(ny - 1)}
    stack = [(int(rng.integers(nx)), int(rng.integers(ny)))]
    seen = {stack[0]}
    while stack:
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= i + di < nx and 0 <= j + dj < ny and (i + di, j + dj) not in seen]
        if not nbrs:
            stack.pop()
            continue
        a, b = nbrs[int(rng.integers(len(nbrs)))]
        if a != i:
            walls.discard((min(a, i), j, "e"))
        else:
            walls.discard((i, min(b, j), "n"))
        seen.add((a, b))
        stack.append((a, b))
    for w in sorted(walls):
        if rng.random() < p["loops"]:
            walls.discard(w)
    for i, j, d in sorted(walls):
        if d == "e":
            x = -hw + (i + 1) * cw
            y = -hh + (j + 0.5) * ch
            level.boxes.append((x, y, t, ch / 2 + t, p["height"]))
        else:
            x = -hw + (i + 0.5) * cw
            y = -hh + (j + 1) * ch
            level.boxes.append((x, y, cw / 2 + t, t, p["height"]))


def _rooms(level: Level, rng, p):
    """A grid of rooms; every room joins its neighbours through a door on a
    random spanning tree (plus some extra doors); furniture inside."""
    rx, ry = p["rooms"]
    hw, hh = level.half
    rw, rh = 2 * hw / rx, 2 * hh / ry
    t = p["wall"] / 2
    door = p["door"]
    edges = [((i, j), (i + 1, j)) for i in range(rx - 1) for j in range(ry)]
    edges += [((i, j), (i, j + 1)) for i in range(rx) for j in range(ry - 1)]
    order = list(rng.permutation(len(edges)))
    parent = {(i, j): (i, j) for i in range(rx) for j in range(ry)}

    def root(c):
        while parent[c] != c:
            c = parent[c]
        return c

    doors = set()
    for k in order:
        a, b = edges[k]
        if root(a) != root(b):
            parent[root(a)] = root(b)
            doors.add(k)
        elif rng.random() < 0.3:
            doors.add(k)
    for k, (a, b) in enumerate(edges):
        vertical = a[0] != b[0]           # wall on x = const between a and b
        length = rh if vertical else rw
        x = -hw + (a[0] + 1) * rw if vertical else -hw + (a[0] + 0.5) * rw
        y = -hh + (a[1] + 0.5) * rh if vertical else -hh + (a[1] + 1) * rh
        if k not in doors:
            segs = [(-length / 2 - t, length / 2 + t)]
        else:
            d0 = rng.uniform(-length / 2 + door / 2 + 2 * t, length / 2 - door / 2 - 2 * t)
            segs = [(-length / 2 - t, d0 - door / 2), (d0 + door / 2, length / 2 + t)]
        for s0, s1 in segs:
            if s1 - s0 <= 0.01:
                continue
            mid, half_len = (s0 + s1) / 2, (s1 - s0) / 2
            if vertical:
                level.boxes.append((x, y + mid, t, half_len, p["height"]))
            else:
                level.boxes.append((x + mid, y, half_len, t, p["height"]))
    for i in range(rx):
        for j in range(ry):
            cx0, cy0 = -hw + i * rw, -hh + j * rh
            for _ in range(_count(rng, p["furniture"])):
                for _try in range(30):
                    w = rng.uniform(*p["furniture_size"][0]) / 2
                    h = rng.uniform(*p["furniture_size"][1]) / 2
                    if 2 * w + 2 * t >= rw or 2 * h + 2 * t >= rh:
                        break
                    x = rng.uniform(cx0 + t + w, cx0 + rw - t - w)
                    y = rng.uniform(cy0 + t + h, cy0 + rh - t - h)
                    if level.free_at(x, y, 0.0, 0.0) and _box_clear(level, x, y, w, h, 0.1):
                        level.boxes.append((x, y, w, h, p["height"] * 0.8))
                        break


def _box_clear(level, x, y, w, h, margin) -> bool:
    for cx, cy, hx, hy, _ in level.boxes[4:]:
        if abs(x - cx) < w + hx + margin and abs(y - cy) < h + hy + margin:
            return False
    return True


def _walls(level: Level, rng, p):
    for seg in p["segments"]:
        x0, y0, x1, y1 = seg[:4]
        t = (seg[4] if len(seg) == 5 else 0.3) / 2
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        if abs(y1 - y0) < 1e-9:
            level.boxes.append((cx, cy, abs(x1 - x0) / 2 + t, t, level.spec.arena.wall_height))
        else:  # vertical (the loader accepts nothing else)
            level.boxes.append((cx, cy, t, abs(y1 - y0) / 2 + t, level.spec.arena.wall_height))


def _posts(level: Level, rng, p):
    for x, y, r, h in p["posts"]:
        level.cylinders.append((x, y, r, h if h is not None else level.spec.arena.wall_height))


_GENERATORS = {"boxes": _boxes, "pillars": _pillars, "maze": _maze, "rooms": _rooms, "walls": _walls,
               "posts": _posts}
