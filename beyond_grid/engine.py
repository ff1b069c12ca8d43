"""The engine: a GameSpec's compiled programs run over a copyable State.

`Game(spec)` compiles every program of the spec once (sensors, lets, scripts,
handlers, the global onFrame, the setup lines) and builds, per seed, the level
(`beyond_grid.level.build_level`), its static pybullet `World` and the
initial `State` (the level plus the setup lines), cached and copied for every
rollout. `Game.episode(seed, policy)` gives an `Episode`; its `Sim` is the
`dsl.runtime.Runtime` the compiled programs call.

A frame is the original's `State.Step`:

1. frame += 1; the game's onFrame;
2. every object in index order (objects created during the frame at a higher
   index than the one running take their turn in the same frame, as the
   original's loop): its template's onFrame; if stunned, count down and skip
   the rest; its sensors into its storage; its program (the player template's
   objects run the episode's policy, the others their template's script) ->
   an action (bnf, use, vx, vy); a nonzero vector turns the heading toward it
   by at most 0.05*speed rad (`movement.turn_toward`); bnf 1 / -1 moves
   0.04*speed along / against the new heading (`movement.move`: arena walls,
   solid tiles, every non-passable object but itself and what it holds, in
   their current places); `use` runs the template's onUse;
3. the flight pass, only in games that throw or drop (`spec.uses_physics`):
   gravity 0.005 per frame^2; landing halves the horizontal speed and bounces
   at half the vertical speed until that is below 0.001, then stops dead;
   the arena's edges reflect at half speed; objects and tiles are ignored;
4. contacts: every pair in which a side's template has onCollision, neither is
   held: when the body gap first becomes <= 0.01 both handlers run (lower
   index first, #0 = the other); the pair re-arms when it separates; a held
   object's pairs keep their flags until it is let go;
5. held items follow their holders (0.1 below the top of the holder);
6. queued destroys: the slot is freed, and every reference to it (holder,
   equipped, object-valued sensors and lets) becomes none.

The episode ends at the frame limit or when no object of the player's
template is left. The score is the sum of every reward.
"""
from __future__ import annotations

import math
import pickle
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

import dsl
from beyond_grid import level as lvl
from beyond_grid import movement as mv
from beyond_grid.rng import PCG32
from beyond_grid.state import State
from beyond_grid.world import MAXT, World
from dsl import Env
from dsl.branches import probe_for
from dsl.errors import DslError
from dsl.grammar import CLOSEST_START, MOVE_PER_FRAME, TURN_PER_FRAME
from dsl.runtime import NONE, PASS
from dsl.types import Type

THROW_SPEED = 0.2           # State.Throw's STRENGTH, units per frame
THROW_STUN = 15             # frames a thrower is stunned
GRAVITY = 0.005
HEARING = 0.75              # Template.hearingRad
VISION_COS = -1.0           # Template.visionCos: everything in view
HOLD_DROP = 0.1             # a held item sits 0.1 below the top of its holder
_BLOCK = 32                  # rays per cached block of a batched sweep (maxDirection's 32)


# --- static per-template data ------------------------------------------------------------------

@dataclass
class TemplateInfo:
    """A template's numbers and compiled programs (shared by every state)."""
    index: int
    name: str
    r: float                 # the 2-D radius (sx + sy) / 4
    box: bool                # collides as a rounded rectangle
    hx: float                # half sizes of the footprint
    hy: float
    size_x: float
    size_y: float
    size_z: float
    speed: float
    passable: bool
    blocks: bool             # blocks vision (rays)
    hp: float
    sensors: tuple = ()      # (slot, fn)
    lets: tuple = ()         # (slot, fn)
    script: Callable | None = None
    on_collision: Callable | None = None
    on_use: Callable | None = None
    on_frame: Callable | None = None
    object_slots: tuple = () # storage slots holding objects (cleared when those die)
    defaults: tuple = ()     # storage before the first evaluation
    step: float = 0.04
    turn: float = 0.05
    cos_t: float = 1.0
    sin_t: float = 0.0

    @property
    def bound(self) -> float:
        """A radius enclosing the footprint."""
        return math.hypot(self.hx, self.hy) if self.box else self.r

    @property
    def zc(self) -> float:
        """The centre's height at rest on the ground."""
        return 0.5 * self.size_z


_DEFAULTS: dict[Type, Any] = {Type.BOOL: False, Type.FLOAT: 0.0, Type.VECTOR: (0.0, 0.0), Type.OBJECT: NONE,
                              Type.TEMPLATE: -1, Type.TILE: "", Type.ACTION: PASS}


def _default(t) -> Any:
    """A sensor's or let's value before its first write (by its declared type)."""
    return _DEFAULTS.get(Type(t))


@dataclass
class Policy:
    """A compiled program for the player's template: fn(rt, me, binders=()) -> action."""
    fn: Callable
    text: str = ""
    node: Any = None
    origin: str = "policy"

    def __call__(self, rt, me, binders=()):
        return self.fn(rt, me, binders)


# --- compiling -----------------------------------------------------------------------------------

def _compile(node, env, expected=None, origin="program") -> Callable | None:
    """A compiled function for the spec's node (a callable is taken as already
    compiled: the hook the engine's tests use before any DSL is involved)."""
    if node is None:
        return None
    if callable(node) and not hasattr(node, "op"):
        return node
    if isinstance(node, str):
        node = dsl.parse(node, origin=origin)
    return dsl.compile_expr(node, env, expected=expected, origin=origin)


def _global_env(spec):
    return Env(names={}, templates=spec.template_names, binders=(), effects=True,
               tiles=spec.tiles)


def _type(name):
    return Type(name)


# --- the runtime ------------------------------------------------------------------------------------


def tile_index(u: float) -> int:
    """Game.TileFromPoint's index of grid coordinate u (x + W/2): Helper.Round,
    round(u - 0.5) with halves away from zero. That is floor(u), but for u at
    the grid's low edge (u == 0, or below about 2^-55, where u - 0.5 rounds to
    -0.5), which gives -1: outside the grid."""
    w = u - 0.5
    f = math.floor(w)
    frac = w - f
    if frac > 0.5 or (frac == 0.5 and w > 0.0):
        return f + 1
    return f

class Sim:
    """One state being simulated: the `dsl.runtime.Runtime` every compiled
    program calls, and the frame loop.

    Per-object numbers are read and written through Python lists mirroring
    the state's arrays (a list item costs a quarter of a numpy item, and
    plain floats compute faster than numpy scalars). Positions and headings
    are written back into the arrays at the end of every frame (`flush`);
    every other field is written to both at once. Between frames the state's
    arrays are therefore complete; a program that changes a live state's
    arrays directly must call `reload()` before the next step."""

    def __init__(self, game: Game, state: State, policy: Callable | None = None, trace=None,
                 scripts: Mapping[int, Callable] | None = None):
        self.game = game
        self.overrides = dict(scripts) if scripts else {}
        # per template: the program its objects run (the player's: `policy` when given)
        self.scripts = [self.overrides.get(t.index, t.script) for t in game.T]
        self.width = game.width
        self.height = game.height
        self.half_w = 0.5 * game.width
        self.half_h = 0.5 * game.height
        self.T = game.T
        self.policy = policy
        self.trace = trace
        self._events: list | None = None
        self._actions: dict | None = None
        self.died = False
        self._still: list | None = None     # settled(): positions (...) after the frame
        self._still_frame = -1              # ... it saw last, this frame number
        self._still_key: tuple | None = None
        self._blind: bool | None = None     # settled(): no program here reads the frame count
        self.drew = False                   # the last frame drew a random number
        self.bind(state)

    # ------------------------------------------------------------------ mirrors
    def bind(self, state: State) -> None:
        self.state = state
        self.world: World | None = state.world
        self.storage = state.storage
        self.contact = state.contact
        self.reload()

    def reload(self) -> None:
        """Read the state's arrays into the lists."""
        s = self.state
        n = s.n
        self.X = s.x[:n].tolist()
        self.Y = s.y[:n].tolist()
        self.HX = s.hx[:n].tolist()
        self.HY = s.hy[:n].tolist()
        self.Z = s.z[:n].tolist()
        self.VX = s.vx[:n].tolist()
        self.VY = s.vy[:n].tolist()
        self.VZ = s.vz[:n].tolist()
        self.HP = s.hp[:n].tolist()
        self.STUN = s.stun[:n].tolist()
        self.HOLD = s.holder[:n].tolist()
        self.EQ = s.equipped[:n].tolist()
        self.TPL = s.tpl[:n].tolist()
        self.ALIVE = s.alive[:n].tolist()
        self._cache: dict[tuple, Any] = {}
        self._changed()

    def flush(self) -> None:
        """Write positions and headings back into the state's arrays."""
        s = self.state
        n = s.n
        if n:
            s.x[:n] = self.X
            s.y[:n] = self.Y
            s.hx[:n] = self.HX
            s.hy[:n] = self.HY

    def _changed(self) -> None:
        """Objects were created or destroyed: rebuild the derived lists."""
        T = self.T
        objs = []
        blockers = []
        colliders = []
        by_tpl: list[list[int]] = [[] for _ in T]
        pad = self.game.reach_pad
        for i, a in enumerate(self.ALIVE):
            if a:
                objs.append(i)
                t = T[self.TPL[i]]
                by_tpl[t.index].append(i)
                if not t.passable:
                    lim = t.bound + pad
                    if t.box:
                        blockers.append((i, lim * lim, True, t.hx, t.hy))
                    else:
                        blockers.append((i, lim * lim, False, t.r, 0.0))
                if t.on_collision is not None:
                    colliders.append(i)
        self._objs = tuple(objs)
        self._of = [tuple(x) for x in by_tpl]
        self._blockers = tuple(blockers)
        self._colliders = tuple(colliders)

    def _set(self, field: str, lst: list, o: int, v) -> None:
        lst[o] = v
        getattr(self.state, field)[o] = v

    # ------------------------------------------------------------------ Runtime: objects
    def objects(self):
        return self._objs

    def objects_of(self, template: int):
        if 0 <= template < len(self._of):
            return self._of[template]
        return ()

    def template_of(self, o: int) -> int:
        if o < 0:
            return -1
        return self.TPL[o]

    def pos(self, o: int):
        return (self.X[o], self.Y[o])

    def heading(self, o: int):
        return (self.HX[o], self.HY[o])

    def radius(self, o: int) -> float:
        return self.T[self.TPL[o]].r

    def speed(self, o: int) -> float:
        return self.T[self.TPL[o]].speed

    def equipped(self, o: int) -> int:
        return self.EQ[o]

    def holder(self, o: int) -> int:
        return self.HOLD[o]

    def body_gap(self, a: int, b: int) -> float:
        T = self.T
        A = T[self.TPL[a]]
        B = T[self.TPL[b]]
        X, Y = self.X, self.Y
        if not A.box:
            if not B.box:
                dx = X[a] - X[b]
                dy = Y[a] - Y[b]
                return math.sqrt(dx * dx + dy * dy) - A.r - B.r
            cx, cy, r, rx, ry, hx, hy = X[a], Y[a], A.r, X[b], Y[b], B.hx, B.hy
        elif B.box:
            ax, ay, bx, by = X[a], Y[a], X[b], Y[b]
            g1 = bx - B.hx - ax - A.hx
            g2 = ax - A.hx - bx - B.hx
            g3 = by - B.hy - ay - A.hy
            g4 = ay - A.hy - by - B.hy
            g = g1 if g1 > g2 else g2
            if g3 > g:
                g = g3
            return g4 if g4 > g else g
        else:
            cx, cy, r, rx, ry, hx, hy = X[b], Y[b], B.r, X[a], Y[a], A.hx, A.hy
        kx = rx - hx if cx < rx - hx else (rx + hx if cx > rx + hx else cx)
        ky = ry - hy if cy < ry - hy else (ry + hy if cy > ry + hy else cy)
        dx = cx - kx
        dy = cy - ky
        return math.sqrt(dx * dx + dy * dy) - r

    def closest_of(self, origin: int, t: int, visible) -> int:
        """`(closest origin T all|allVisible)` (dsl.compiler._closest_t's loop,
        with body_gap inlined for two discs): the object of template t, not
        origin and not held, with the smallest gap below 1000 (the first on
        ties), seen by origin if `visible`."""
        if not 0 <= t < len(self._of):
            return NONE
        best = NONE
        bd = CLOSEST_START
        HOLD = self.HOLD
        A = self.T[self.TPL[origin]]
        B = self.T[t]
        if A.box or B.box:
            for o in self._of[t]:
                if o == origin or HOLD[o] >= 0:
                    continue
                d = self.body_gap(origin, o)
                if d < bd and (not visible or self.sees(origin, o)):
                    best, bd = o, d
            return best
        X, Y = self.X, self.Y
        ax = X[origin]
        ay = Y[origin]
        ar = A.r
        br = B.r
        sqrt = math.sqrt
        for o in self._of[t]:
            if o == origin or HOLD[o] >= 0:
                continue
            dx = ax - X[o]
            dy = ay - Y[o]
            d = sqrt(dx * dx + dy * dy) - ar - br
            if d < bd and (not visible or self.sees(origin, o)):
                best, bd = o, d
        return best

    # ------------------------------------------------------------------ Runtime: storage
    def load(self, o: int, slot: int):
        return self.storage[o][slot]

    def store(self, o: int, slot: int, value) -> None:
        self.storage[o][slot] = value

    # ------------------------------------------------------------------ Runtime: rays
    def _ray_objects(self, target: int, target_template: int):
        """The objects a body ray may hit: vision blockers, `target`, objects of
        `target_template` (the caster itself included when it qualifies, as
        the original's BodyHit2D)."""
        if not self.game.any_blocker and target < 0 and target_template < 0:
            return ()
        T = self.T
        TPL = self.TPL
        return [j for j in self._objs
                if T[TPL[j]].blocks or TPL[j] == target_template or j == target]

    def _body_hit(self, o: int, ux: float, uy: float, target: int = NONE, target_template: int = -1):
        """Graphics.BodyHit2D: (the object hit or NONE, the distance). Results
        are kept until something moves (a repeated ray costs nothing; the
        original casts it again, with the same result)."""
        key = (o, ux, uy, target, target_template)
        got = self._cache.get(key)
        if got is not None:
            return got
        got = self._body_hit_cast(o, ux, uy, target, target_template)
        self._cache[key] = got
        return got

    def _body_hit_cast(self, o, ux, uy, target, target_template):
        T = self.T
        r = T[self.TPL[o]].r
        px = self.X[o]
        py = self.Y[o]
        tmin = mv.bound_hit(px, py, ux, uy, r, self.half_w, self.half_h)
        w = self.world
        if tmin > 0.0 and w is not None and w.any_solid:
            tv = w.sweep(px, py, ux, uy, r, tmin)
            if tv < tmin:
                tmin = tv
        hit = NONE
        if target >= 0 or target_template >= 0 or self.game.any_blocker:
            X, Y, TPL = self.X, self.Y, self.TPL
            for j in self._ray_objects(target, target_template):
                B = T[TPL[j]]
                if B.box:
                    t = mv.ray_box(px, py, ux, uy, r, X[j], Y[j], B.hx, B.hy)
                else:
                    t = mv.ray_circle(px, py, ux, uy, r, X[j], Y[j], B.r)
                if t >= 0.0 and t < tmin:
                    tmin = t
                    hit = j
        return hit, tmin

    def sweep(self, o: int, ux, uy, target: int = NONE, target_template: int = -1):
        if not isinstance(ux, np.ndarray):
            return self._body_hit(o, ux, uy, target, target_template)[1]
        ux = np.asarray(ux, dtype=float)
        uy = np.asarray(uy, dtype=float)
        # Results are kept, read-only, until something moves (as _body_hit's),
        # per block of 32 rays (a maxDirection's directions): the same rays
        # cast twice in one program cost one call. A ray's result does not
        # depend on the others of its batch, so only the blocks not yet
        # known are cast, in one call.
        cache = self._cache
        n = len(ux)
        bx = ux.tobytes()
        by = uy.tobytes()
        if n % _BLOCK or n == 0 or n > 16 * _BLOCK:
            key = ("many", o, bx, by, target, target_template)
            got = cache.get(key)
            if got is None:
                got = self._sweep_many(o, ux, uy, target, target_template)
                got.setflags(write=False)
                cache[key] = got
            return got
        if n == _BLOCK:
            key = ("many", o, bx, by, target, target_template)
            got = cache.get(key)
            if got is None:
                got = self._sweep_many(o, ux, uy, target, target_template)
                got.setflags(write=False)
                cache[key] = got
            return got
        nb = _BLOCK * 8
        keys = [("many", o, bx[a:a + nb], by[a:a + nb], target, target_template)
                for a in range(0, n * 8, nb)]
        gots = [cache.get(k) for k in keys]
        miss = [c for c, g in enumerate(gots) if g is None]
        if not miss:
            got = np.concatenate(cast("list[np.ndarray]", gots))      # no miss: every block cached
            got.setflags(write=False)
            return got
        if len(miss) == len(keys):
            res = self._sweep_many(o, ux, uy, target, target_template)
        else:
            res = self._sweep_many(o, np.concatenate([ux[c * _BLOCK:(c + 1) * _BLOCK] for c in miss]),
                                   np.concatenate([uy[c * _BLOCK:(c + 1) * _BLOCK] for c in miss]),
                                   target, target_template)
        res.setflags(write=False)
        for m, c in enumerate(miss):
            piece = res[m * _BLOCK:(m + 1) * _BLOCK]
            cache[keys[c]] = piece
            gots[c] = piece
        if len(miss) == len(keys):
            return res
        got = np.concatenate(cast("list[np.ndarray]", gots))          # the misses are filled in now
        got.setflags(write=False)
        return got

    def _sweep_many(self, o, ux, uy, target, target_template):
        T = self.T
        r = T[self.TPL[o]].r
        px = self.X[o]
        py = self.Y[o]
        lo_x, hi_x = -self.half_w + r, self.half_w - r
        lo_y, hi_y = -self.half_h + r, self.half_h - r
        n = len(ux)
        if px < lo_x or px > hi_x or py < lo_y or py > hi_y:
            return np.zeros(n)
        if ux.all() and uy.all():           # no axis-parallel direction (the usual case)
            tmin = np.minimum(np.where(ux > 0.0, hi_x - px, lo_x - px) / ux,
                              np.where(uy > 0.0, hi_y - py, lo_y - py) / uy)
        else:
            tx = np.full(n, MAXT)
            np.divide(np.where(ux > 0.0, hi_x - px, lo_x - px), ux, out=tx, where=ux != 0.0)
            ty = np.full(n, MAXT)
            np.divide(np.where(uy > 0.0, hi_y - py, lo_y - py), uy, out=ty, where=uy != 0.0)
            tmin = np.minimum(tx, ty)
        w = self.world
        if w is not None and w.any_solid:
            tmin = np.minimum(tmin, w.sweep_many(px, py, ux, uy, r, tmin))
        for j in self._ray_objects(target, target_template):
            B = T[self.TPL[j]]
            qx = self.X[j]
            qy = self.Y[j]
            if B.box:
                t = np.array([mv.ray_box(px, py, a, b, r, qx, qy, B.hx, B.hy)
                              for a, b in zip(ux.tolist(), uy.tolist())])
            else:
                t = _ray_circle_many(px, py, ux, uy, r, qx, qy, B.r)
            tmin = np.where((t >= 0.0) & (t < tmin), t, tmin)
        return tmin

    def beamcast(self, o: int, ux: float, uy: float) -> int:
        """Graphics.BeamObjectHit: the first object (any, passable and held ones
        included, but not o or what o holds) o's disc sweeping along (ux, uy)
        touches before the arena's edge; walls and tiles are ignored."""
        key = ("beam", o, ux, uy)
        got = self._cache.get(key)
        if got is not None:
            return got
        T = self.T
        r = T[self.TPL[o]].r
        X, Y, TPL = self.X, self.Y, self.TPL
        px = X[o]
        py = Y[o]
        tmin = mv.bound_hit(px, py, ux, uy, r, self.half_w, self.half_h)
        eq = self.EQ[o]
        best = NONE
        for j in self._objs:
            if j == o or j == eq:
                continue
            B = T[TPL[j]]
            if B.box:
                t = mv.ray_box(px, py, ux, uy, r, X[j], Y[j], B.hx, B.hy)
            else:                                   # ray_circle, inline
                mx = px - X[j]
                my = py - Y[j]
                R = r + B.r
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
        self._cache[key] = best
        return best

    def sees(self, a: int, b: int) -> bool:
        """Graphics.Sees (closest's allVisible): itself; in contact; within the
        hearing radius (0.75, centre to centre); else inside the vision cone
        (all round by default) with a's disc sweeping toward b meeting b
        before any wall, solid tile or vision blocker."""
        if a < 0 or b < 0:
            return False
        if a == b:
            return True
        if self.body_gap(a, b) <= mv.NEAR_DISTANCE:
            return True
        return self.line_of_sight(a, b, hearing=True)

    def line_of_sight(self, a: int, b: int, hearing: bool = False) -> bool:
        """The DSL's `(sees a b)` (the original's OP.SEES): b inside a's vision
        cone and a's disc sweeping toward b meeting b first, with no contact or
        hearing rule (hearing=True adds the hearing radius, as Graphics.Sees)."""
        if a < 0 or b < 0:
            return False
        dx = self.X[b] - self.X[a]
        dy = self.Y[b] - self.Y[a]
        d2 = dx * dx + dy * dy
        if hearing and d2 <= HEARING * HEARING:
            return True
        if d2 == 0.0:
            return False
        d = math.sqrt(d2)
        ux, uy = dx / d, dy / d
        if self.HX[a] * ux + self.HY[a] * uy < VISION_COS:
            return False
        return self._body_hit(a, ux, uy, b, -1)[0] == b

    # ------------------------------------------------------------------ Runtime: tiles
    def _tile(self, x: float, y: float):
        surf = self.state.surface
        j = tile_index(x + self.game.grid_ox)
        i = tile_index(y + self.game.grid_oy)
        if i < 0 or j < 0 or i >= surf.shape[0] or j >= surf.shape[1]:
            return None
        return i, j

    def surface(self, x: float, y: float) -> str:
        ij = self._tile(x, y)
        if ij is None:
            return ""
        return self.state.surface.item(ij)

    def change_tile(self, o: int, code: str) -> bool:
        ij = self._tile(self.X[o], self.Y[o])
        if ij is None:
            return False
        surf = self.state.surface
        if surf.item(ij) == code:
            return False
        surf[ij] = code
        if self._events is not None:
            self._events.append({"type": "tile", "id": o, "i": ij[0], "j": ij[1], "code": code})
        return True

    def rewrite_tiles(self, old: str, new: str) -> None:
        surf = self.state.surface
        surf[surf == old] = new

    # ------------------------------------------------------------------ Runtime: effects
    def reward(self, amount: float) -> None:
        self.state.score += amount
        if self._events is not None:
            self._events.append({"type": "reward", "amount": amount})

    def create(self, template: int) -> int:
        """Script's CREATE: the lowest free slot; a random position
        (State.RandomPosition, drawn even when no slot is free); a random
        heading; then the template's lets, in order. NONE if the slot or the
        position is missing (and then no heading is drawn)."""
        s = self.state
        ALIVE = self.ALIVE
        slot = NONE
        for k, a in enumerate(ALIVE):
            if not a:
                slot = k
                break
        if slot < 0 and len(ALIVE) < s.capacity:
            slot = len(ALIVE)
        T = self.T[template]
        p = self._random_position(T)
        if slot < 0 or p is None:
            return NONE
        hx, hy = s.rng.direction()
        self._init_object(slot, template, p[0], p[1], hx, hy)
        return slot

    def _random_position(self, T: TemplateInfo):
        """State.RandomPosition (beyond_grid.level.random_tile and
        point_in_tile): a tile holding no solid and no object centre, then a
        point inside it; None when there is none."""
        w = cast(World, self.world)          # random positions need the level's tiles
        W, H = w.W, w.H
        X, Y = self.X, self.Y
        occupied = [lvl.tile_index(X[o], Y[o], W, H) for o in self._objs]
        gen = self.state.rng
        f = lvl.random_tile(w.solid, occupied, gen)
        if f is None:
            return None
        return lvl.point_in_tile(f, W, H, (T.size_x, T.size_y), gen)

    def _init_object(self, o, template, x, y, hx, hy) -> None:
        self._cache.clear()
        s = self.state
        T = self.T[template]
        n = s.n
        if o >= n:                      # grow the lists (and n) to cover the slot
            grow = o + 1 - n
            for lst, v in ((self.X, 0.0), (self.Y, 0.0), (self.HX, 1.0), (self.HY, 0.0),
                           (self.Z, 0.0), (self.VX, 0.0), (self.VY, 0.0), (self.VZ, 0.0),
                           (self.HP, 0.0), (self.STUN, 0), (self.HOLD, NONE), (self.EQ, NONE),
                           (self.TPL, -1), (self.ALIVE, False)):
                lst.extend([v] * grow)
            s.n = o + 1
        self.X[o] = x
        self.Y[o] = y
        self.HX[o] = hx
        self.HY[o] = hy
        s.x[o] = x
        s.y[o] = y
        s.hx[o] = hx
        s.hy[o] = hy
        self._set("alive", self.ALIVE, o, True)
        self._set("tpl", self.TPL, o, template)
        self._set("z", self.Z, o, T.zc)
        self._set("vx", self.VX, o, 0.0)
        self._set("vy", self.VY, o, 0.0)
        self._set("vz", self.VZ, o, 0.0)
        self._set("hp", self.HP, o, T.hp)
        self._set("stun", self.STUN, o, 0)
        self._set("holder", self.HOLD, o, NONE)
        self._set("equipped", self.EQ, o, NONE)
        self.contact[o, :] = False
        self.contact[:, o] = False
        self.storage[o] = list(T.defaults)
        self._changed()
        if self._events is not None:
            self._events.append({"type": "create", "id": o, "template": T.name, "x": x, "y": y})
        store = self.storage[o]
        for slot, fn in T.lets:
            store[slot] = fn(self, o, ())

    def destroy(self, o: int) -> None:
        if o >= 0:
            self.state.pending.append(o)

    def set_position(self, o: int, x: float, y: float) -> None:
        self._cache.clear()
        self._set("x", self.X, o, x)
        self._set("y", self.Y, o, y)
        self._set("z", self.Z, o, self.T[self.TPL[o]].zc)
        self._set("vx", self.VX, o, 0.0)
        self._set("vy", self.VY, o, 0.0)
        self._set("vz", self.VZ, o, 0.0)

    def set_heading(self, o: int, hx: float, hy: float) -> None:
        """Face o along (hx, hy) (normalised; not a DSL construct: for tools and tests)."""
        self._cache.clear()
        d = math.sqrt(hx * hx + hy * hy)
        self._set("hx", self.HX, o, hx / d)
        self._set("hy", self.HY, o, hy / d)

    def put_on(self, item: int, holder: int) -> None:
        """State.PutOn: holder picks item up if its hands are empty (whoever
        held the item before lets go of it)."""
        if item < 0 or holder < 0 or item == holder:
            return
        EQ = self.EQ
        if EQ[holder] >= 0:
            return
        self._cache.clear()
        for k in self._objs:
            if EQ[k] == item:
                self._set("equipped", EQ, k, NONE)
        self._set("equipped", EQ, holder, item)
        self._set("holder", self.HOLD, item, holder)
        if self._events is not None:
            self._events.append({"type": "pickup", "id": holder, "item": item})

    def throw(self, o: int, ux: float, uy: float) -> None:
        """State.Throw: what o holds flies off at 0.2 a frame along (ux, uy)
        and o is stunned for 15 frames; nothing if o holds nothing (or, where
        the original throws an exception, for a zero vector)."""
        if o < 0:
            return
        item = self.EQ[o]
        if item < 0:
            return
        d = math.sqrt(ux * ux + uy * uy)
        if d == 0.0:
            return
        self._cache.clear()
        self._set("vx", self.VX, item, THROW_SPEED * ux / d)
        self._set("vy", self.VY, item, THROW_SPEED * uy / d)
        self._set("vz", self.VZ, item, 0.0)
        self._set("equipped", self.EQ, o, NONE)
        self._set("holder", self.HOLD, item, NONE)
        self._set("stun", self.STUN, o, THROW_STUN)
        if self._events is not None:
            self._events.append({"type": "throw", "id": o, "item": item})

    def drop(self, o: int) -> None:
        if o < 0:
            return
        item = self.EQ[o]
        if item >= 0:
            self._cache.clear()
            self._set("equipped", self.EQ, o, NONE)
            self._set("holder", self.HOLD, item, NONE)
            if self._events is not None:
                self._events.append({"type": "drop", "id": o, "item": item})

    def damage(self, o: int, amount: float, source: int) -> None:
        if o < 0:
            return
        h = self.HP[o] - amount
        self._set("hp", self.HP, o, h)
        if self._events is not None:
            self._events.append({"type": "damage", "id": o, "amount": amount, "source": source})
        if h <= 0.0:
            self.state.pending.append(o)

    # ------------------------------------------------------------------ Runtime: randomness
    def uniform(self, me: int, lo: float, hi: float) -> float:
        return self.state.rng.uniform(lo, hi)

    def coin(self, me: int) -> bool:
        return self.state.rng.next_bool()

    def random_direction(self, me: int):
        return self.state.rng.direction()

    # ------------------------------------------------------------------ the frame
    def _move(self, o: int, T: TemplateInfo, dx: float, dy: float) -> None:
        """ExecuteGo: Collision.Move against the arena, the solid tiles and every
        non-passable object but o and what o holds."""
        X, Y = self.X, self.Y
        px = X[o]
        py = Y[o]
        r = T.r
        obstacles = None
        eq = self.EQ[o]
        for j, lim, box, a, b in self._blockers:
            ex = X[j] - px
            ey = Y[j] - py
            if ex * ex + ey * ey < lim and j != o and j != eq:
                if obstacles is None:
                    obstacles = []
                obstacles.append((box, X[j], Y[j], a, b))
        w = self.world
        tiles = None
        if w is not None and w.any_solid and w.clearance(px, py) - r <= T.step + 0.02:
            tiles = w.move_hits
        if obstacles is None:
            if tiles is None:
                nx_ = px + dx
                ny_ = py + dy
                lo = -self.half_w + r
                lo2 = -self.half_h + r
                if lo < nx_ < -lo and lo2 < ny_ < -lo2 and lo <= px <= -lo and lo2 <= py <= -lo2:
                    X[o] = nx_
                    Y[o] = ny_
                    return
            obstacles = ()
        X[o], Y[o] = mv.move(px, py, dx, dy, r, self.half_w, self.half_h, obstacles, tiles)

    def _act(self, o: int, T: TemplateInfo, fn) -> None:
        act = fn(self, o, ())
        if act is None:
            return
        bnf, use, ax, ay = act
        if self._cache:
            self._cache.clear()
        if self._actions is not None:
            self._actions[o] = {"vector": [float(ax), float(ay)],
                                "move": {1: "forward", 0: "turn", -1: "back"}[bnf]
                                if (bnf or ax or ay) else "none",
                                "use": bool(use)}
            probed = getattr(fn, "record", None)    # a dsl.branches.Probe: its ifs and reads
            if probed is not None:
                self._actions[o].update(probed())
        if ax != 0.0 or ay != 0.0:
            hx, hy = mv.turn_toward(self.HX[o], self.HY[o], ax, ay, T.cos_t, T.sin_t)
            self.HX[o] = hx
            self.HY[o] = hy
        else:
            hx = self.HX[o]
            hy = self.HY[o]
        if bnf == 1:
            self._move(o, T, T.step * hx, T.step * hy)
        elif bnf == -1:
            self._move(o, T, -T.step * hx, -T.step * hy)
        if use and T.on_use is not None:
            T.on_use(self, o, ())

    def step(self) -> float:
        """Advance one frame; the frame's reward."""
        s = self.state
        g = self.game
        self._cache.clear()
        s.frame += 1
        rng0 = s.rng.state
        s.pending.clear()
        score0 = s.score
        tracing = self.trace is not None
        if tracing:
            self._events = []
            self._actions = {}
            snapshot = self._snapshot()
        if g.on_frame is not None:
            g.on_frame(self, NONE, ())
        T = self.T
        ALIVE = self.ALIVE
        TPL = self.TPL
        STUN = self.STUN
        storage = self.storage
        player = g.player_index
        policy = self.policy
        scripts = self.scripts
        if tracing and policy is not None:
            policy = self._probe(policy)
        i = 0
        while i < s.n:
            if ALIVE[i]:
                t = T[TPL[i]]
                if t.on_frame is not None:
                    t.on_frame(self, i, ())
                k = STUN[i]
                if k > 0:
                    self._set("stun", STUN, i, k - 1)
                else:
                    if t.sensors:
                        store = storage[i]
                        for slot, fn in t.sensors:
                            store[slot] = fn(self, i, ())
                    fn = policy if (t.index == player and policy is not None) else scripts[t.index]
                    if fn is not None:
                        self._act(i, t, fn)
            i += 1
        if g.uses_physics:
            self._physics()
        if self._colliders:
            self._contacts()
        self._follow()
        if s.pending:
            self._destroys()
        self.flush()
        self.drew = s.rng.state != rng0
        reward = s.score - score0
        if tracing:
            for ob in snapshot:
                o = ob["id"]
                ob["alive"] = o < len(ALIVE) and ALIVE[o]
                a = cast(dict, self._actions).get(o)      # set while tracing
                if a is not None:
                    ob["action"] = a
            self.trace({"frame": s.frame, "objects": snapshot, "reward": reward,
                        "events": self._events})
            self._events = None
            self._actions = None
        return reward

    def play(self, limit: int, jump: bool = True) -> tuple[bool, int]:
        """Step until frame `limit` or no player is left, jumping to `limit`
        once the world has settled (`settled`) if `jump`; (no player left,
        frames jumped). The caller knows a player is left to begin with."""
        s = self.state
        done = False
        while s.frame < limit:
            self.step()
            if self.died:
                self.died = False
                if self.player_count() == 0:
                    done = True
                    break
            if jump and self.settled():
                skipped = limit - s.frame
                s.frame = limit
                return done, skipped
        return done, 0

    def settled(self) -> bool:
        """Whether the world has stopped: the frame just played left the state
        exactly as it found it (every array bit for bit, storage, score; the
        frame count aside) and drew no random number (the generator did not
        move: a frame that draws changes the state it hands on). Nothing
        reads the frame count, so every later frame is that frame again: a
        rollout may jump to its last frame, with the same score and state as
        if it had played them. Call it after each step: it compares with what
        it saw after the frame before (a call that did not see that frame
        starts afresh); cheap while anything moves. Always False where a
        program is Python rather than DSL (it might read the frame count)."""
        s = self.state
        blind = self._blind
        if blind is None:
            blind = self._blind = self.game.frame_blind and all(
                _dsl_program(fn) for fn in (self.policy, *self.overrides.values()))
        if not blind:
            return False
        seen = self._still_frame == s.frame - 1
        self._still_frame = s.frame
        if self.drew:
            self._still = self._still_key = None
            return False
        # the cheap part first: whatever commonly changes while things stand still
        pos = self.X + self.Y + self.HX + self.HY + self.STUN + self.HP
        pos.append(s.score)
        if not seen or pos != self._still:
            self._still = pos
            self._still_key = None
            return False
        key = _state_key(s)
        if key == self._still_key:
            return True
        self._still_key = key
        return False

    def _probe(self, fn):
        """While tracing: the policy compiled with its `if`s and reads recorded
        (dsl.branches; the same actions), when it is a DSL program."""
        got = self.__dict__.get("_probed")
        if got is None or got[0] is not fn:
            probe = fn
            node = getattr(fn, "node", None)
            if node is not None and getattr(self.game.spec, "player", None):
                try:
                    probe = probe_for(node, self.game.spec.player_template.env(effects=False))
                except DslError:
                    probe = fn
            got = self._probed = (fn, probe)
        return got[1]

    def _snapshot(self) -> list:
        T = self.T
        return [{"id": o, "template": T[self.TPL[o]].name, "x": self.X[o], "y": self.Y[o],
                 "z": self.Z[o], "dir": [self.HX[o], self.HY[o]], "alive": True,
                 "holder": self.HOLD[o], "equipped": self.EQ[o]} for o in self._objs]

    def _physics(self) -> None:
        """The flight pass (State.Step with PHYSICS) over every object that moves
        or is off the ground: gravity, landing bounces, edge reflections."""
        T = self.T
        X, Y, Z, VX, VY, VZ, TPL = self.X, self.Y, self.Z, self.VX, self.VY, self.VZ, self.TPL
        hw, hh = self.half_w, self.half_h
        s = self.state
        for o in self._objs:
            ax = VX[o]
            ay = VY[o]
            az = VZ[o]
            pz = Z[o]
            t = T[TPL[o]]
            c = t.zc
            if ax == 0.0 and ay == 0.0 and az == 0.0 and abs(pz - c) <= 0.01:
                continue
            self._cache.clear()
            px = X[o]
            py = Y[o]
            if abs(pz - c) <= 0.01:
                if az < 0.0:
                    ax *= 0.5
                    ay *= 0.5
                    az = -0.5 * az
                    if az < 0.001:
                        ax = ay = az = 0.0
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
                sx = 0.5 * t.size_x
                sy = 0.5 * t.size_y
                if px - sx < -hw:
                    px = -hw + sx
                    ax = -0.5 * ax
                elif px + sx > hw:
                    px = hw - sx
                    ax = -0.5 * ax
                if py - sy < -hh:
                    py = -hh + sy
                    ay = -0.5 * ay
                elif py + sy > hh:
                    py = hh - sy
                    ay = -0.5 * ay
            X[o] = px
            Y[o] = py
            Z[o] = pz
            VX[o] = ax
            VY[o] = ay
            VZ[o] = az
            s.z[o] = pz
            s.vx[o] = ax
            s.vy[o] = ay
            s.vz[o] = az

    def _contacts(self) -> None:
        """CollisionState.UpdateData then ExecuteCollisions."""
        T = self.T
        X, Y, TPL, HOLD = self.X, self.Y, self.TPL, self.HOLD
        contact = self.contact
        flag = contact.item
        near_d = mv.NEAR_DISTANCE
        bounds = self.game.bounds
        info = [(j, X[j], Y[j], T[TPL[j]], bounds[TPL[j]]) for j in self._objs if HOLD[j] < 0]
        pairs = []
        for i in self._colliders:
            if HOLD[i] >= 0:
                continue
            A = T[TPL[i]]
            xi = X[i]
            yi = Y[i]
            bi = bounds[TPL[i]] + 0.0101
            a_box = A.box
            ra = A.r
            for j, xj, yj, B, bj in info:
                if j <= i and (j == i or B.on_collision is not None):
                    continue
                dx = xj - xi
                dy = yj - yi
                reach = bi + bj
                d2 = dx * dx + dy * dy
                if d2 > reach * reach:
                    if flag(i, j):
                        contact[i, j] = False
                        contact[j, i] = False
                    continue
                if not a_box and not B.box:
                    near = math.sqrt(d2) - ra - B.r <= near_d
                else:
                    near = self.body_gap(i, j) <= near_d
                if near:
                    if not flag(i, j):
                        contact[i, j] = True
                        contact[j, i] = True
                        pairs.append((i, j) if i < j else (j, i))
                elif flag(i, j):
                    contact[i, j] = False
                    contact[j, i] = False
        for a, b in pairs:
            if self._events is not None:
                self._events.append({"type": "contact", "a": a, "b": b})
            h = T[TPL[a]].on_collision
            if h is not None:
                h(self, a, (b,))
            h = T[TPL[b]].on_collision
            if h is not None:
                h(self, b, (a,))

    def _follow(self) -> None:
        """Object.UpdateEquippedItemPosition for every holder."""
        EQ = self.EQ
        T = self.T
        TPL = self.TPL
        for h in self._objs:
            it = EQ[h]
            if it >= 0:
                self._cache.clear()
                self.X[it] = self.X[h]
                self.Y[it] = self.Y[h]
                z = self.Z[h] + 0.5 * (T[TPL[h]].size_z + T[TPL[it]].size_z) - HOLD_DROP
                self._set("z", self.Z, it, z)
                if self.VX[it] != 0.0 or self.VY[it] != 0.0 or self.VZ[it] != 0.0:
                    self._set("vx", self.VX, it, 0.0)
                    self._set("vy", self.VY, it, 0.0)
                    self._set("vz", self.VZ, it, 0.0)

    def _destroys(self) -> None:
        """State.Destroy for every queued object, in order (twice: once)."""
        s = self.state
        T = self.T
        EQ, HOLD, TPL, ALIVE = self.EQ, self.HOLD, self.TPL, self.ALIVE
        self._cache.clear()
        for o in s.pending:
            if o >= len(ALIVE) or not ALIVE[o]:
                continue
            if self._events is not None:
                self._events.append({"type": "destroy", "id": o, "template": T[TPL[o]].name})
            self._set("alive", ALIVE, o, False)
            self._set("tpl", TPL, o, -1)
            self.storage[o] = None
            self.contact[o, :] = False
            self.contact[:, o] = False
            for k in range(len(ALIVE)):
                if EQ[k] == o:
                    self._set("equipped", EQ, k, NONE)
                if HOLD[k] == o:
                    self._set("holder", HOLD, k, NONE)
                if ALIVE[k]:
                    slots = T[TPL[k]].object_slots
                    if slots:
                        st = self.storage[k]
                        for sl in slots:
                            if st[sl] == o:
                                st[sl] = NONE
            self._set("equipped", EQ, o, NONE)
            self._set("holder", HOLD, o, NONE)
        s.pending.clear()
        self.flush()
        n = len(ALIVE)
        while n and not ALIVE[n - 1]:
            n -= 1
        if n < s.n:
            s.n = n
            for lst in (self.X, self.Y, self.HX, self.HY, self.Z, self.VX, self.VY, self.VZ,
                        self.HP, self.STUN, self.HOLD, self.EQ, self.TPL, self.ALIVE):
                del lst[n:]
        self._changed()
        self.died = True

    def player_count(self) -> int:
        p = self.game.player_index
        return sum(1 for o in self._objs if self.TPL[o] == p)


def _ray_circle_many(px, py, ux, uy, r, qx, qy, rq):
    mx = px - qx
    my = py - qy
    R = r + rq
    b = 2.0 * (ux * mx + uy * my)
    c = mx * mx + my * my - R * R
    if c <= 0.0:
        return np.where(b > 0.0, -1.0, 0.0)
    disc = b * b - 4.0 * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(np.maximum(disc, 0.0))) / 2.0
    return np.where((disc < 0.0) | (t < 0.0), -1.0, t)


def _dsl_program(fn) -> bool:
    """None, a compiled DSL program, or a wrapper vouching for one (the memo's
    recorder: `frame_blind`): nothing that reads the frame count."""
    return fn is None or hasattr(fn, "source") or bool(getattr(fn, "frame_blind", False))


def _state_key(s: State) -> tuple:
    """Everything an episode's future depends on but the frame count, exactly
    (floats by their bits: pickle writes a float's 8 bytes)."""
    return (s._f.view(np.int64).tobytes(), s._i.tobytes(), s.alive.tobytes(), s.contact.tobytes(),
            s.surface.tobytes(), pickle.dumps((s.storage, s.score, s.n, s.pending, s.rng.state, s.rng.inc), 5))


# --- episodes -----------------------------------------------------------------------------------------

class Episode:
    """One rollout: `.step()`, `.run(stop=None) -> score`, `.score`, `.frame`,
    `.frames_limit`, `.done`, `.state` (the live state: copy it to branch)."""

    def __init__(self, game: Game, state: State, policy=None, trace=None, frames: int | None = None,
                 scripts: Mapping[int, Callable] | None = None):
        self.game = game
        self.frames_limit = int(game.spec.frames if frames is None else frames)
        self.sim = Sim(game, state, policy, trace, scripts)
        self._done = self.sim.player_count() == 0
        self.jumped = 0         # frames run() skipped once the world had settled

    @property
    def state(self) -> State:
        return self.sim.state

    @property
    def score(self) -> float:
        return self.sim.state.score

    @property
    def frame(self) -> int:
        return self.sim.state.frame

    @property
    def done(self) -> bool:
        return self._done or self.sim.state.frame >= self.frames_limit

    def step(self) -> float:
        """One frame (nothing once done); the frame's reward."""
        if self.done:
            return 0.0
        sim = self.sim
        r = sim.step()
        if sim.died:
            sim.died = False
            self._done = sim.player_count() == 0
        return r

    def run(self, stop=None, jump: bool = True) -> float:
        """Step to the end (or until `stop(episode)` is true, or up to frame
        `stop` if it is an int); the score. Once the world has settled
        (`Sim.settled`) it jumps to the last frame: the same state and score
        as playing them (not while tracing or with a `stop` function, which
        see every frame; `jump=False`: play every frame)."""
        sim = self.sim
        s = sim.state
        limit = self.frames_limit
        if isinstance(stop, int) and not isinstance(stop, bool):
            limit = min(limit, stop)
            stop = None
        if stop is None:
            if not self._done:
                self._done, skipped = sim.play(limit, jump and sim.trace is None)
                self.jumped += skipped
            return s.score
        while not self._done and s.frame < limit:
            sim.step()
            if sim.died:
                sim.died = False
                self._done = sim.player_count() == 0
            if stop(self):
                break
        return s.score

    def copy(self) -> Episode:
        """An independent episode from the same point."""
        e = Episode.__new__(Episode)
        e.game = self.game
        e.frames_limit = self.frames_limit
        e.sim = Sim(self.game, self.sim.state.copy(), self.sim.policy, None, self.sim.overrides)
        e._done = self._done
        e.jumped = 0
        return e


# --- the game -------------------------------------------------------------------------------------------

class Game:
    """A GameSpec, compiled once; levels, worlds and initial states per seed."""

    def __init__(self, spec, level=None):
        self.spec = spec
        self.width = float(spec.width)
        self.height = float(spec.height)
        self.grid_w = int(round(self.width))
        self.grid_h = int(round(self.height))
        self.grid_ox = self.grid_w / 2.0
        self.grid_oy = self.grid_h / 2.0
        self._level_source = level
        self.uses_physics = bool(spec.uses_physics)
        self.player_index = spec.template_names.index(spec.player) if spec.player else -1
        self.T: list[TemplateInfo] = [self._template(t) for t in spec.templates]
        self.any_blocker = any(t.blocks for t in self.T)
        self.bounds = [t.bound for t in self.T]     # per template (contacts)
        # how near (beyond both bounding radii) an object must be to be tested by a mover:
        # a frame's step plus 8 push-offs, with a margin
        max_r = max((t.r for t in self.T), default=0.0)
        max_step = max((t.step for t in self.T), default=0.0)
        self.reach_pad = max_r + max_step + mv.MAX_STEPS * mv.SEP + 0.01
        genv = None
        if any(x is not None and not callable(x) for x in (spec.on_frame, *spec.setup)):
            genv = _global_env(spec)
        self.on_frame = _compile(spec.on_frame, genv, None, f"{spec.file}:on_frame")
        self.setup = [_compile(node, genv, None, f"{spec.file}:setup[{k}]")
                      for k, node in enumerate(spec.setup)]
        self.radii = sorted({t.r for t in self.T})
        self._levels: dict[int, Any] = {}
        self._worlds: dict[int, World] = {}
        self._initial: dict[int, State] = {}

    @property
    def frame_blind(self) -> bool:
        """Every frame-time program is DSL, which cannot read the frame count
        (a Python callable, such as the engine tests' hooks or a multi-agent
        env's dispatch, might): Sim.settled may jump. Read when a Sim first
        asks, so programs patched in after construction count."""
        return _dsl_program(self.on_frame) and all(
            _dsl_program(fn) for t in self.T
            for fn in (t.script, t.on_collision, t.on_use, t.on_frame, *(f for _, f in t.sensors)))

    # --- compiling ----------------------------------------------------------------------------
    def _template(self, t) -> TemplateInfo:
        sh = t.shape
        sx, sy = sh.extent
        sz = sh.height
        info = TemplateInfo(index=t.index, name=t.name, r=sh.radius, box=sh.box,
                            hx=0.5 * sx, hy=0.5 * sy, size_x=sx, size_y=sy, size_z=sz,
                            speed=float(t.speed), passable=bool(t.passable),
                            blocks=bool(t.blocks_vision), hp=float(t.hp))
        info.step = MOVE_PER_FRAME * info.speed
        info.turn = TURN_PER_FRAME * info.speed
        info.cos_t = math.cos(info.turn)
        info.sin_t = math.sin(info.turn)
        origin = f"{self.spec.file}:templates.{t.name}"
        needs_env = any(not callable(x) for x in
                        [s.expr for s in t.sensors] + [v.init for v in t.lets] +
                        [x for x in (t.script, t.on_collision, t.on_use, t.on_frame) if x is not None])
        env = t.env() if needs_env else None
        nslots = max([s.slot + 1 for s in t.sensors] + [v.slot + 1 for v in t.lets] + [0])
        defaults = [None] * nslots
        obj = []
        for s in t.sensors:
            defaults[s.slot] = _default(s.type)
            if getattr(s.type, "value", None) == "object":
                obj.append(s.slot)
        for v in t.lets:
            defaults[v.slot] = _default(v.type)
            if getattr(v.type, "value", None) == "object":
                obj.append(v.slot)
        info.defaults = tuple(defaults)
        info.object_slots = tuple(sorted(set(obj)))
        info.sensors = tuple((s.slot, _compile(s.expr, env, s.type, f"{origin}.sensors.{s.name}"))
                             for s in t.sensors)
        info.lets = tuple((v.slot, _compile(v.init, env, v.type, f"{origin}.let.{v.name}"))
                          for v in t.lets)
        info.script = _compile(t.script, env, _type("action") if env is not None else None,
                               f"{origin}.policy")
        if t.on_collision is not None:
            cenv = t.env(binders=(_type("object"),)) if not callable(t.on_collision) else None
            info.on_collision = _compile(t.on_collision, cenv, None, f"{origin}.on_collision")
        info.on_use = _compile(t.on_use, env, None, f"{origin}.on_use")
        info.on_frame = _compile(t.on_frame, env, None, f"{origin}.on_frame")
        return info

    def compile(self, program, origin: str = "policy") -> Policy:
        """A policy for the player's template from DSL text or a parsed node
        (type-checked against the player's sensors, effects refused)."""
        if isinstance(program, Policy):
            return program
        if callable(program) and not hasattr(program, "op"):
            return Policy(program, getattr(program, "__name__", "function"), None, origin)
        text = program if isinstance(program, str) else None
        node = dsl.parse(program, origin=origin) if isinstance(program, str) else program
        env = self.spec.player_template.env(effects=False)
        fn = dsl.compile_expr(node, env, expected=_type("action"), origin=origin)
        if text is None:
            text = dsl.to_text(node)
        return Policy(fn, text, node, origin)

    def _policy(self, policy):
        if policy is None:
            return None
        if isinstance(policy, Policy):
            return policy.fn
        return self.compile(policy).fn

    # --- levels and states ----------------------------------------------------------------------
    def level(self, seed: int):
        lv = self._levels.get(seed)
        if lv is None:
            src = self._level_source
            if src is None:
                from beyond_grid.level import build_level
                lv = build_level(self.spec, seed)
            elif callable(src):
                lv = src(self.spec, seed)
            else:
                lv = src
            self._levels[seed] = lv
        return lv

    def world(self, seed: int) -> World:
        w = self._worlds.get(seed)
        if w is None:
            lv = self.level(seed)
            w = World(np.asarray(lv.solid, dtype=bool), self.width, self.height, self.radii)
            self._worlds[seed] = w
        return w

    def initial_state(self, seed: int) -> State:
        """The state before frame 1 (the level plus the setup lines): a fresh
        copy of the one cached for the seed."""
        st = self._initial.get(seed)
        if st is None:
            lv = self.level(seed)
            w = self.world(seed)
            gen = lv.generator() if hasattr(lv, "generator") else PCG32(seed)
            st = State(seed, np.asarray(lv.surface), world=w, level=lv, rng=gen)
            sim = Sim(self, st)
            for fn in self.setup:
                if fn is not None:
                    fn(sim, NONE, ())
            if st.pending:
                sim._destroys()
            sim.flush()
            self._initial[seed] = st
        return st.copy()

    def episode(self, seed: int, policy=None, trace=None, frames: int | None = None,
                state: State | None = None, scripts: Mapping[int, Callable] | None = None) -> Episode:
        """A rollout from the seed's initial state (or from `state`, used as
        is). Every object of the player's template runs `policy` (a Policy, DSL
        text or node; None: the player template's own script); `scripts`
        ({template index: callable(rt, me, binders) -> action}) replaces other
        templates' scripts in this episode (a multi-agent env's controllers)."""
        st = self.initial_state(seed) if state is None else state
        return Episode(self, st, self._policy(policy), trace, frames, scripts)

    def script(self, template: int) -> Callable | None:
        """Template `template`'s own compiled script (its policy), or None."""
        return self.T[template].script

    def trim_caches(self, keep: int) -> None:
        """Keep at most `keep` seeds' levels, worlds and initial states, the
        newest (RL resets visit thousands of seeds)."""
        for cache in (self._initial, self._levels, self._worlds):
            for seed in list(cache)[: max(0, len(cache) - keep)]:
                gone = cache.pop(seed)
                if isinstance(gone, World):
                    gone.close()

    def play(self, policy=None, seed: int | None = None, trace=None) -> float:
        if seed is None:
            seed = self.spec.seeds[0]
        return self.episode(seed, policy, trace).run()

    def evaluate(self, policy=None, seeds: Iterable[int] | None = None) -> dict:
        pol = self.compile(policy) if policy is not None and not isinstance(policy, Policy) else policy
        seeds = list(self.spec.seeds if seeds is None else seeds)
        scores = [self.episode(s, pol).run() for s in seeds]
        return {"scores": scores, "min": min(scores) if scores else 0.0,
                "mean": sum(scores) / len(scores) if scores else 0.0}

    def close(self) -> None:
        for w in self._worlds.values():
            w.close()
        self._worlds.clear()

    def memo(self, max_mb: float = 2048.0, frames: int | None = None):
        """A behavioural memo over this game's rollouts (beyond_grid.memo)."""
        from beyond_grid.memo import TrajectoryMemo
        return TrajectoryMemo(self, max_mb, frames)
