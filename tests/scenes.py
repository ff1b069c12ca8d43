"""Random toy-world scenes for the tests that compare two readings of a program."""
from __future__ import annotations

import math

from dsl.toyworld import Circle


def random_bodies(rng, templates: int) -> tuple[dict, list]:
    """Four circles (handles 0-3; template ids -1 .. templates-1, some holding
    another) and up to five boxes, all drawn from `rng`."""
    circles = {}
    for h in range(4):
        a = rng.uniform(0, 2 * math.pi)
        circles[h] = Circle(float(rng.uniform(-8, 8)), float(rng.uniform(-8, 8)), float(rng.uniform(0.3, 0.8)),
                            facing=(math.cos(a), math.sin(a)), template=int(rng.integers(-1, templates)),
                            holds=int(rng.integers(1, 4)) if rng.random() < 0.5 else None)
    boxes = []
    for _ in range(int(rng.integers(0, 6))):
        x, y = rng.uniform(-10, 10, 2)
        boxes.append((float(x), float(y), float(x + rng.uniform(0.5, 3)), float(y + rng.uniform(0.5, 3))))
    return circles, boxes
