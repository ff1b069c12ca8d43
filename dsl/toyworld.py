"""A toy `Runtime` for tests and examples: discs in a walled arena (optional
solid tiles and a surface tile layer), everything in numpy, no physics.

It implements `dsl.runtime.Runtime` with simple exact geometry (disc sweeps
against the arena bounds shrunk by the radius, against solid cells inflated
by the radius, and against discs), so tests can compute expected values by
hand. It is not the engine: no movement, no frame loop (see
`beyond_grid`). Destroys are queued until `end_frame()`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from dsl.runtime import NONE

MAXT = 1e6
HEARING = 0.75
NEAR = 0.01


@dataclass
class ToyTemplate:
    name: str
    radius: float = 0.25
    speed: float = 1.0
    hp: float = 1.0
    blocks_vision: bool = False
    vision_cos: float = -1.0


@dataclass
class ToyObject:
    template: int
    x: float
    y: float
    hx: float = 1.0
    hy: float = 0.0
    hp: float = 1.0
    holder: int = NONE
    equipped: int = NONE
    storage: dict = field(default_factory=dict)


class ToyRuntime:
    """Discs in a W x H arena centred on the origin.

    `templates`: ToyTemplate rows by index. `surface`: optional (H, W) array
    of one-character tile codes (row i covers y in [i - H/2, i + 1 - H/2]);
    `solid`: optional (H, W) bool array of wall cells."""

    def __init__(self, width: float, height: float, templates, *, surface=None,
                 solid=None, seed: int = 0):
        self.width = float(width)
        self.height = float(height)
        self.templates = list(templates)
        self.surface_grid = None if surface is None else np.array(surface, dtype="<U1")
        self.solid = None if solid is None else np.array(solid, dtype=bool)
        self.objs: list[ToyObject | None] = []
        self.score = 0.0
        self.events: list = []
        self.pending_destroy: list[int] = []
        self.rng = np.random.default_rng(seed)
        self.sweeps = 0          # rt.sweep calls (tests count them)
        self.rays = 0            # directions swept

    # --- building -----------------------------------------------------------------
    def add(self, template: int | str, x: float, y: float, heading: float | tuple = 0.0,
            **fields) -> int:
        """Add an object; heading is an angle (radians) or a unit vector."""
        if isinstance(template, str):
            template = [t.name for t in self.templates].index(template)
        if isinstance(heading, tuple):
            hx, hy = heading
        else:
            hx, hy = math.cos(heading), math.sin(heading)
        o = ToyObject(template, float(x), float(y), hx, hy, hp=self.templates[template].hp, **fields)
        self.objs.append(o)
        return len(self.objs) - 1

    def end_frame(self):
        for o in self.pending_destroy:
            gone = self.objs[o] if 0 <= o < len(self.objs) else None
            if gone is not None:
                held = gone.equipped
                item = self.objs[held] if held >= 0 else None
                if item is not None:
                    item.holder = NONE
                self.objs[o] = None
                for other in self.objs:
                    if other is not None:
                        if other.equipped == o:
                            other.equipped = NONE
                        if other.holder == o:
                            other.holder = NONE
        self.pending_destroy = []

    # --- objects --------------------------------------------------------------------
    def objects(self):
        return [i for i, o in enumerate(self.objs) if o is not None]

    def objects_of(self, template: int) -> list[int]:
        return [i for i, o in enumerate(self.objs) if o is not None and o.template == template]

    def _obj(self, o: int) -> ToyObject:
        """The live object in slot o (a destroyed one's slot holds None)."""
        return cast(ToyObject, self.objs[o])

    def template_of(self, o: int) -> int:
        return -1 if o < 0 else self._obj(o).template

    def pos(self, o: int):
        b = self._obj(o)
        return (b.x, b.y)

    def heading(self, o: int):
        b = self._obj(o)
        return (b.hx, b.hy)

    def radius(self, o: int) -> float:
        return self.templates[self._obj(o).template].radius

    def speed(self, o: int) -> float:
        return self.templates[self._obj(o).template].speed

    def equipped(self, o: int) -> int:
        return self._obj(o).equipped

    def holder(self, o: int) -> int:
        return self._obj(o).holder

    def body_gap(self, a: int, b: int) -> float:
        pa, pb = self._obj(a), self._obj(b)
        return math.sqrt((pa.x - pb.x) ** 2 + (pa.y - pb.y) ** 2) - self.radius(a) - self.radius(b)

    # --- storage ----------------------------------------------------------------------
    def load(self, o: int, slot: int):
        return self._obj(o).storage[slot]

    def store(self, o: int, slot: int, value) -> None:
        self._obj(o).storage[slot] = value

    # --- rays ---------------------------------------------------------------------------
    def _disc_hit(self, px, py, r, ux, uy, q: int):
        """First t >= 0 at which a disc of radius r at p moving along u
        touches object q's disc; inf if never; 0 if already overlapping."""
        b = self._obj(q)
        R = r + self.radius(q)
        dx, dy = px - b.x, py - b.y
        c = dx * dx + dy * dy - R * R
        if c <= 0.0:
            return np.zeros_like(ux)
        bb = dx * ux + dy * uy
        disc = bb * bb - c
        with np.errstate(invalid="ignore"):
            t = -bb - np.sqrt(np.where(disc >= 0, disc, 0.0))
        return np.where((disc >= 0) & (t >= 0), t, np.inf)

    def _walls(self, px, py, r, ux, uy):
        hw, hh = self.width / 2 - r, self.height / 2 - r
        if not (-hw <= px <= hw and -hh <= py <= hh):
            return np.zeros_like(ux)
        with np.errstate(divide="ignore", invalid="ignore"):
            tx = np.where(ux > 0, (hw - px) / ux, np.where(ux < 0, (-hw - px) / ux, np.inf))
            ty = np.where(uy > 0, (hh - py) / uy, np.where(uy < 0, (-hh - py) / uy, np.inf))
        t = np.minimum(tx, ty)
        t = np.where(np.isfinite(t), t, MAXT)
        if self.solid is not None:
            H, W = self.solid.shape
            for i, j in zip(*np.nonzero(self.solid)):
                x0, y0 = j - W / 2 - r, i - H / 2 - r
                x1, y1 = x0 + 1 + 2 * r, y0 + 1 + 2 * r
                with np.errstate(divide="ignore", invalid="ignore"):
                    ax = (x0 - px) / ux
                    bx = (x1 - px) / ux
                    ay = (y0 - py) / uy
                    by = (y1 - py) / uy
                    lox = np.where(ux == 0, np.where((x0 <= px) & (px <= x1), -np.inf, np.inf),
                                   np.minimum(ax, bx))
                    hix = np.where(ux == 0, np.where((x0 <= px) & (px <= x1), np.inf, -np.inf),
                                   np.maximum(ax, bx))
                    loy = np.where(uy == 0, np.where((y0 <= py) & (py <= y1), -np.inf, np.inf),
                                   np.minimum(ay, by))
                    hiy = np.where(uy == 0, np.where((y0 <= py) & (py <= y1), np.inf, -np.inf),
                                   np.maximum(ay, by))
                entry = np.maximum(lox, loy)
                exit_ = np.minimum(hix, hiy)
                hit = (entry <= exit_) & (exit_ > 0.1)
                t = np.where(hit, np.minimum(t, np.maximum(entry, 0.0)), t)
        return t

    def sweep(self, o: int, ux, uy, target: int = NONE, target_template: int = -1):
        scalar = np.ndim(ux) == 0 and np.ndim(uy) == 0
        ux = np.atleast_1d(np.asarray(ux, dtype=float))
        uy = np.atleast_1d(np.asarray(uy, dtype=float))
        ux, uy = np.broadcast_arrays(ux, uy)
        self.sweeps += 1
        self.rays += ux.size
        px, py = self.pos(o)
        r = self.radius(o)
        t = self._walls(px, py, r, ux, uy)
        for q in self.objects():
            if q == o:
                continue
            tq = self.templates[self._obj(q).template]
            if tq.blocks_vision or q == target or self._obj(q).template == target_template:
                t = np.minimum(t, self._disc_hit(px, py, r, ux, uy, q))
        return float(t[0]) if scalar else t

    def beamcast(self, o: int, ux: float, uy: float) -> int:
        px, py = self.pos(o)
        r = self.radius(o)
        best, bt = NONE, np.inf
        u = (np.array([ux], dtype=float), np.array([uy], dtype=float))
        for q in self.objects():
            if q == o or q == self._obj(o).equipped:
                continue
            t = float(self._disc_hit(px, py, r, u[0], u[1], q)[0])
            if t < bt:
                best, bt = q, t
        return best

    def _line(self, a: int, b: int) -> bool:
        pa, pb = self._obj(a), self._obj(b)
        vx, vy = pb.x - pa.x, pb.y - pa.y
        n = math.sqrt(vx * vx + vy * vy)
        if n == 0.0:
            return False
        ux, uy = vx / n, vy / n
        if pa.hx * ux + pa.hy * uy < self.templates[pa.template].vision_cos:
            return False
        u = (np.array([ux]), np.array([uy]))
        tb = float(self._disc_hit(pa.x, pa.y, self.radius(a), u[0], u[1], b)[0])
        other = float(self.sweep(a, ux, uy))
        return math.isfinite(tb) and tb <= other

    def sees(self, a: int, b: int) -> bool:
        if a == b:
            return True
        if self.body_gap(a, b) <= NEAR:
            return True
        pa, pb = self._obj(a), self._obj(b)
        if (pa.x - pb.x) ** 2 + (pa.y - pb.y) ** 2 <= HEARING * HEARING:
            return True
        return self._line(a, b)

    def line_of_sight(self, a: int, b: int) -> bool:
        return self._line(a, b)

    # --- tiles ------------------------------------------------------------------------------
    def _cell(self, x: float, y: float):
        if self.surface_grid is None:
            return None
        H, W = self.surface_grid.shape
        j = math.floor(x + W / 2)
        i = math.floor(y + H / 2)
        if 0 <= i < H and 0 <= j < W:
            return i, j
        return None

    def surface(self, x: float, y: float) -> str:
        c = self._cell(x, y)
        # a cell (c not None) means the grid exists
        return "" if c is None else str(cast(np.ndarray, self.surface_grid)[c])

    def change_tile(self, o: int, code: str) -> bool:
        c = self._cell(*self.pos(o))
        if c is None:
            return False
        grid = cast(np.ndarray, self.surface_grid)    # a cell means the grid exists
        old = grid[c]
        grid[c] = code
        return old != code

    def rewrite_tiles(self, old: str, new: str) -> None:
        if self.surface_grid is not None:
            self.surface_grid[self.surface_grid == old] = new

    # --- effects --------------------------------------------------------------------------------
    def reward(self, amount: float) -> None:
        self.score += amount

    def create(self, template: int) -> int:
        r = self.templates[template].radius
        x = self.rng.uniform(-self.width / 2 + r, self.width / 2 - r)
        y = self.rng.uniform(-self.height / 2 + r, self.height / 2 - r)
        a = self.rng.uniform(0, 2 * math.pi)
        self.events.append(("create", template))
        return self.add(template, x, y, a)

    def destroy(self, o: int) -> None:
        self.events.append(("destroy", o))
        self.pending_destroy.append(o)

    def set_position(self, o: int, x: float, y: float) -> None:
        self._obj(o).x, self._obj(o).y = float(x), float(y)

    def put_on(self, item: int, holder: int) -> None:
        if self._obj(holder).equipped < 0:
            self._obj(holder).equipped = item
            self._obj(item).holder = holder
            self.events.append(("put_on", item, holder))

    def throw(self, o: int, ux: float, uy: float) -> None:
        self.events.append(("throw", o, ux, uy))
        self.drop(o)

    def drop(self, o: int) -> None:
        item = self._obj(o).equipped
        if item >= 0:
            self._obj(item).holder = NONE
            self._obj(o).equipped = NONE
        self.events.append(("drop", o))

    def damage(self, o: int, amount: float, source: int) -> None:
        self._obj(o).hp -= amount
        self.events.append(("damage", o, amount, source))
        if self._obj(o).hp <= 0:
            self.destroy(o)

    # --- randomness ----------------------------------------------------------------------------------
    def uniform(self, me: int, lo: float, hi: float) -> float:
        return lo + (hi - lo) * float(self.rng.random())

    def coin(self, me: int) -> bool:
        return bool(self.rng.random() < 0.5)

    def random_direction(self, me: int):
        a = 2 * math.pi * float(self.rng.random())
        return (math.cos(a), math.sin(a))
