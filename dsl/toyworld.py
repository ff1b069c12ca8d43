"""A small pure-numpy world of circles and boxes that implements Perception.

For tests and benchmarks of the language without a physics engine. Circles
are objects (characters, items) with a handle, a facing and a template;
axis-aligned boxes are static walls. Rays follow the engine's rules: a ray
does not hit the body it starts inside, and one that hits nothing reports the
ray range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dsl.perception import GAP, RayRequest


@dataclass
class Circle:
    x: float
    y: float
    r: float
    facing: tuple[float, float] = (1.0, 0.0)
    template: int = -1            # index into the game's template list, -1: none
    holds: int | None = None      # handle of the equipped object
    solid: bool = True            # rays pass through a circle that is not solid


@dataclass
class ToyWorld:
    circles: dict[int, Circle] = field(default_factory=dict)
    boxes: list[tuple[float, float, float, float]] = field(default_factory=list)  # xmin ymin xmax ymax
    tiles: set[tuple[int, int]] = field(default_factory=set)  # set tiles, 1 m cells
    ray_range: float = 30.0

    def _arrays(self):
        handles = list(self.circles)
        cs = np.array([[c.x, c.y, c.r] for c in self.circles.values()]).reshape(-1, 3)
        tm = np.array([c.template for c in self.circles.values()], dtype=int)
        bx = np.array(self.boxes, dtype=float).reshape(-1, 4)
        return handles, cs, tm, bx

    def cast_rays(self, ox, oy, dx, dy, exclude: int | None = None):
        """Distances and template indices of the first hits of rays from
        (ox, oy) along unit (dx, dy) (arrays of equal length)."""
        ox, oy, dx, dy = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (ox, oy, dx, dy))
        n = max(len(ox), len(dx))
        ox, oy, dx, dy = (np.broadcast_to(a, (n,)) for a in (ox, oy, dx, dy))
        handles, cs, tm, bx = self._arrays()
        best = np.full(n, self.ray_range)
        tmpl = np.full(n, -1)
        if len(cs):
            keep = np.array([h != exclude and c.solid for h, c in self.circles.items()])
            cx, cy, r = cs[:, 0][None], cs[:, 1][None], cs[:, 2][None]
            rx, ry = ox[:, None] - cx, oy[:, None] - cy
            b = rx * dx[:, None] + ry * dy[:, None]
            c = rx * rx + ry * ry - r * r
            disc = b * b - c
            t = -b - np.sqrt(np.maximum(disc, 0.0))
            hit = (disc >= 0) & (c > 0) & (t >= 0) & keep[None]
            t = np.where(hit, t, np.inf)
            j = t.argmin(axis=1)
            tj = t[np.arange(n), j]
            closer = tj < best
            best = np.where(closer, tj, best)
            tmpl = np.where(closer, tm[j], tmpl)
        if len(bx):
            with np.errstate(divide="ignore", invalid="ignore"):
                inv_x = 1.0 / dx[:, None]
                inv_y = 1.0 / dy[:, None]
                t1 = (bx[None, :, 0] - ox[:, None]) * inv_x
                t2 = (bx[None, :, 2] - ox[:, None]) * inv_x
                t3 = (bx[None, :, 1] - oy[:, None]) * inv_y
                t4 = (bx[None, :, 3] - oy[:, None]) * inv_y
            tx_lo = np.where(np.isnan(t1), -np.inf, np.minimum(t1, t2))
            tx_hi = np.where(np.isnan(t1), np.inf, np.maximum(t1, t2))
            ty_lo = np.where(np.isnan(t3), -np.inf, np.minimum(t3, t4))
            ty_hi = np.where(np.isnan(t3), np.inf, np.maximum(t3, t4))
            # a ray parallel to a slab and outside it misses
            outside_x = (dx[:, None] == 0) & ((ox[:, None] < bx[None, :, 0]) | (ox[:, None] > bx[None, :, 2]))
            outside_y = (dy[:, None] == 0) & ((oy[:, None] < bx[None, :, 1]) | (oy[:, None] > bx[None, :, 3]))
            t_in = np.maximum(tx_lo, ty_lo)
            t_out = np.minimum(tx_hi, ty_hi)
            hit = (t_in <= t_out) & (t_in > 0) & ~outside_x & ~outside_y
            t = np.where(hit, t_in, np.inf).min(axis=1)
            closer = t < best
            best = np.where(closer, t, best)
            tmpl = np.where(closer, -1, tmpl)
        return best, tmpl


class ToyPerception:
    """What the circle `me` of a ToyWorld perceives; sensors are given as a
    dict of values (object sensors hold handles or None)."""

    def __init__(self, world: ToyWorld, me: int, sensors: dict | None = None):
        self.world = world
        self.me = me
        c = world.circles[me]
        self.pos = (c.x, c.y)
        self.facing = c.facing
        self.radius = c.r
        self.ray_range = world.ray_range
        self.sensors = sensors or {}
        self.rays_cast = 0
        self.cast_calls = 0

    def obj(self, name):
        return self.sensors[name]

    def val(self, name):
        return self.sensors[name]

    def vec(self, name):
        return self.sensors[name]

    def where(self, h):
        c = self.world.circles[h]
        return (c.x, c.y)

    def heading(self, h):
        return self.world.circles[h].facing

    def equipped(self, h):
        return self.world.circles[h].holds

    def tile(self, x, y):
        return (math.floor(x), math.floor(y)) in self.world.tiles

    def cast(self, requests: list[RayRequest]):
        self.cast_calls += 1
        out = {}
        px, py = self.pos
        for key, kind, ux, uy in requests:
            scalar = np.ndim(ux) == 0
            ux, uy = np.atleast_1d(ux), np.atleast_1d(uy)
            if kind == GAP:
                off = 0.99 * self.radius
                ox = np.concatenate([np.full(len(ux), px), px - uy * off, px + uy * off])
                oy = np.concatenate([np.full(len(ux), py), py + ux * off, py - ux * off])
                d, t = self.world.cast_rays(ox, oy, np.tile(ux, 3), np.tile(uy, 3), exclude=self.me)
                d = d.reshape(3, -1).min(axis=0)
                t = t.reshape(3, -1)[0]
            else:
                d, t = self.world.cast_rays(px, py, ux, uy, exclude=self.me)
            self.rays_cast += len(d) * (3 if kind == GAP else 1)
            out[key] = (float(d[0]), int(t[0])) if scalar else (d, t)
        return out
