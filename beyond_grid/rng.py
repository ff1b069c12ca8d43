"""Counter-based randomness: every draw is a pure function of its keys.

A draw is keyed by the seed, a stream (what it is for: level, setup, a
frame's object, ...) and counters (object, frame, draw number), hashed with
splitmix64. Nothing depends on the history of earlier draws, so a copied
state goes on exactly as the original would, and the order in which
rollouts run never matters.
"""
from __future__ import annotations

import math

MASK = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
TAU = 2.0 * math.pi

# streams
LEVEL = 1      # level generation
SETUP = 2      # the setup lines and anything created before frame 1
FRAME = 3      # draws during a frame: keyed by (object, frame, draw)
SPAWN = 4      # positions of objects created during a frame


def _mix(z: int) -> int:
    z = (z + GOLDEN) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def hash64(*keys: int) -> int:
    """A 64-bit hash of the integer keys (order matters)."""
    h = 0
    for k in keys:
        h = _mix(h ^ (k & MASK))
    return h


def unit(*keys: int) -> float:
    """A float in [0, 1) from the keys (53 random bits)."""
    return (hash64(*keys) >> 11) * (1.0 / (1 << 53))


def below(n: int, *keys: int) -> int:
    """An int in [0, n) from the keys."""
    return int(unit(*keys) * n)


class Draws:
    """Sequential draws over one keyed stream: the k-th draw is
    `unit(seed, stream, *prefix, k)`, for code that draws a run of numbers
    (level generation, setup)."""

    __slots__ = ("keys", "n")

    def __init__(self, *keys: int):
        self.keys = keys
        self.n = 0

    def unit(self) -> float:
        self.n += 1
        return unit(*self.keys, self.n)

    def below(self, n: int) -> int:
        return int(self.unit() * n)

    def uniform(self, lo: float, hi: float) -> float:
        return lo + (hi - lo) * self.unit()

    def direction(self) -> tuple[float, float]:
        a = TAU * self.unit()
        return math.cos(a), math.sin(a)
