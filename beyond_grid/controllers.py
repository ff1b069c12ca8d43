"""Named built-in behaviours, for what a DSL program in a spec cannot say.

A controller has the shape of a compiled policy: `fn(P) -> action` and a
generator form `rounds(P)` that yields ray requests, so the engine batches a
built-in's rays with every program's.
"""
from __future__ import annotations

import math

import numpy as np

from dsl.perception import RAY


class Wander:
    """Random wandering: hold a heading for a random number of frames
    (`turn_every`, [min, max]), then draw a new one; draw a new one early
    when a wall or object is closer than `avoid` metres ahead. Its random
    stream is its own (seeded per character and seed), so it is deterministic
    whatever the rest of the game does."""

    def __init__(self, params: dict, rng: np.random.Generator):
        self.lo, self.hi = (int(v) for v in params["turn_every"])
        self.avoid = float(params["avoid"])
        self.rng = rng
        self.angle = float(rng.uniform(0, 2 * math.pi))
        self.timer = int(rng.integers(self.lo, self.hi + 1))

    def _redraw(self):
        self.angle = float(self.rng.uniform(0, 2 * math.pi))
        self.timer = int(self.rng.integers(self.lo, self.hi + 1))

    def _heading(self):
        self.timer -= 1
        if self.timer <= 0:
            self._redraw()
        return math.cos(self.angle), math.sin(self.angle)

    def _after_ray(self, d: float, ux: float, uy: float):
        if d < self.avoid:
            self._redraw()
            ux, uy = math.cos(self.angle), math.sin(self.angle)
        return (ux, uy, True, False)

    def rounds(self, P):
        """The generator form: yields its look-ahead ray for batching."""
        ux, uy = self._heading()
        if self.avoid <= 0:
            return (ux, uy, True, False)
        d, _t = (yield [(0, RAY, ux, uy)])[0]
        return self._after_ray(d, ux, uy)

    def fn(self, P):
        """The same, casting its ray itself."""
        ux, uy = self._heading()
        if self.avoid <= 0:
            return (ux, uy, True, False)
        d, _t = P.cast([(0, RAY, ux, uy)])[0]
        return self._after_ray(d, ux, uy)


class Still:
    """Stands where it is."""

    rounds = None
    stateless = True

    def fn(self, P):
        fx, fy = P.facing
        return (fx, fy, False, False)


def make_builtin(name: str, params: dict, rng: np.random.Generator):
    if name == "wander":
        return Wander(params, rng)
    if name == "still":
        return Still()
    raise ValueError(f"unknown built-in behaviour '{name}'")
