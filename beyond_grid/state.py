"""The dynamic state of one episode: numpy arrays over 128 object slots.

Everything that changes during an episode lives here, so `copy()` gives a
state that goes on exactly as the original would: that includes the
episode's random number generator (`rng`, the original's PCG32 `State.lcg`;
see beyond_grid.rng), which a copy copies.
The static parts (the game's templates and compiled programs, the level's
pybullet world) are shared, not copied.

Slots: an object is an index into the arrays; `alive[i]` says whether slot i
holds one. A destroyed object's slot is free again (the original's null slot)
and `create` takes the lowest free slot. `n` bounds every scan: no object
lives at an index >= n.

Fields (arrays of 128): alive, tpl (template index, -1 free), x, y (centre),
z (height of the centre), hx, hy (unit heading), vx, vy, vz (velocity of a
flying item, units per frame), hp, stun (frames left), holder, equipped
(object ids, -1 none); contact (128 x 128, symmetric: the pair was in contact
at the last check); storage (per object, a list of its sensor and let values,
Python values); surface ((H, W) tile codes); frame, score, n; pending (the
frame's queued destroys); rng (the generator, after the level rules and the
setup lines for an initial state). A running episode
writes positions and headings back at the end of every frame, so between
frames the arrays are complete.
"""
from __future__ import annotations

import numpy as np

from beyond_grid.rng import PCG32

CAPACITY = 128           # the original's object array
_FLOATS = ("x", "y", "z", "hx", "hy", "vx", "vy", "vz", "hp")
_INTS = ("tpl", "stun", "holder", "equipped")


class State:
    __slots__ = ("seed", "frame", "score", "n", "alive", "tpl", "x", "y", "z", "hx", "hy",
                 "vx", "vy", "vz", "hp", "stun", "holder", "equipped", "contact", "storage",
                 "surface", "pending", "rng", "world", "level", "_f", "_i")
    # the per-field views into `_f` / `_i`, set by `_views()` (declared for the type checker)
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    hx: np.ndarray
    hy: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    vz: np.ndarray
    hp: np.ndarray
    tpl: np.ndarray
    stun: np.ndarray
    holder: np.ndarray
    equipped: np.ndarray

    def __init__(self, seed: int, surface: np.ndarray, world=None, level=None, capacity: int = CAPACITY,
                 rng: PCG32 | None = None):
        c = capacity
        self.seed = int(seed)
        self.frame = 0
        self.score = 0.0
        self.n = 0
        self.alive = np.zeros(c, dtype=bool)
        self._f = np.zeros((len(_FLOATS), c))             # the float fields, one block (one copy)
        self._i = np.zeros((len(_INTS), c), dtype=np.int64)
        self._views()
        self.hx[:] = 1.0                                  # heading (unit)
        self.tpl[:] = -1                                  # template index, -1 for a free slot
        self.holder[:] = -1                               # who holds the object
        self.equipped[:] = -1                             # what the object holds
        # x, y: centre; z: height of the centre; vx, vy, vz: velocity (units per
        # frame) of flying items; hp; stun: frames left stunned
        self.contact = np.zeros((c, c), dtype=bool)       # symmetric: in contact at the last check
        self.storage: list = [None] * c                   # per object: its sensor and let slots
        self.surface = np.array(surface, dtype="<U1")     # (H, W) surface tile codes
        self.pending: list[int] = []                      # destroys queued this frame
        self.rng = PCG32(self.seed) if rng is None else rng   # the episode's generator
        self.world = world                                # static: shared by copies
        self.level = level

    def _views(self) -> None:
        for k, name in enumerate(_FLOATS):
            setattr(self, name, self._f[k])
        for k, name in enumerate(_INTS):
            setattr(self, name, self._i[k])

    @property
    def count(self) -> int:
        """How many objects exist."""
        return int(np.count_nonzero(self.alive))

    @property
    def capacity(self) -> int:
        return len(self.alive)

    def objects(self) -> list[int]:
        """The existing objects, in index order."""
        return [int(i) for i in np.flatnonzero(self.alive[:self.n])]

    def copy(self) -> State:
        s = State.__new__(State)
        s.seed = self.seed
        s.frame = self.frame
        s.score = self.score
        s.n = n = self.n
        s.alive = self.alive.copy()
        s._f = self._f.copy()
        s._i = self._i.copy()
        s._views()
        s.contact = self.contact.copy()
        s.surface = self.surface.copy()
        st = self.storage
        s.storage = [None if v is None else list(v) for v in st[:n]] + [None] * (len(st) - n)
        s.pending = list(self.pending)
        s.rng = self.rng.copy()
        s.world = self.world
        s.level = self.level
        return s

    def arrays(self) -> dict:
        """The per-object arrays up to n (for comparisons and records)."""
        n = self.n
        return {name: getattr(self, name)[:n].copy() for name in
                ("alive", "tpl", "x", "y", "z", "hx", "hy", "vx", "vy", "vz", "hp", "stun",
                 "holder", "equipped")}

    def same_as(self, other: State) -> bool:
        """Whether two states are identical (arrays, storage, counters)."""
        if (self.frame, self.score, self.n, self.pending, self.rng) != \
                (other.frame, other.score, other.n, other.pending, other.rng):
            return False
        for name in ("alive", "tpl", "x", "y", "z", "hx", "hy", "vx", "vy", "vz", "hp", "stun",
                     "holder", "equipped", "contact", "surface"):
            if not np.array_equal(getattr(self, name), getattr(other, name)):
                return False
        return self.storage == other.storage
