"""Random toy scenes (dsl.toyworld.ToyRuntime) for the tests that compare
two readings of a program."""
from __future__ import annotations

import math

import numpy as np

from dsl.toyworld import ToyRuntime, ToyTemplate
from tests.programs import NAMES, TEMPLATES

TOY_TEMPLATES = (
    ToyTemplate("Mouse", radius=0.15, speed=1.0),
    ToyTemplate("Cat", radius=0.2, speed=0.8),
    ToyTemplate("Cheese", radius=0.15, speed=1.0),     # same speed as the mouse: k = 1
    ToyTemplate("Rock", radius=0.4, speed=0.5, blocks_vision=True),
)
assert tuple(t.name for t in TOY_TEMPLATES) == TEMPLATES


def random_scene(seed: int, walls: bool = True) -> tuple[ToyRuntime, int]:
    """A scene and the object whose program runs (index 0, a Mouse)."""
    rng = np.random.default_rng(seed)
    W = int(rng.integers(6, 13))
    H = int(rng.integers(6, 13))
    surface = rng.choice(np.array(["E", "G"]), size=(H, W))
    solid = (rng.random((H, W)) < 0.06) if walls else None
    rt = ToyRuntime(W, H, TOY_TEMPLATES, surface=surface, solid=solid, seed=seed)
    n = int(rng.integers(2, 8))

    def spot(r):
        return (float(rng.uniform(-W / 2 + r, W / 2 - r)), float(rng.uniform(-H / 2 + r, H / 2 - r)))

    me = rt.add(0, *spot(0.15), float(rng.uniform(0, 2 * math.pi)))
    for _ in range(n):
        t = int(rng.integers(0, len(TOY_TEMPLATES)))
        x, y = spot(TOY_TEMPLATES[t].radius)
        if rng.random() < 0.15:      # close to me: contact, coincident cases
            x, y = rt.pos(me)[0] + float(rng.uniform(-0.3, 0.3)), rt.pos(me)[1] + float(rng.uniform(-0.3, 0.3))
        rt.add(t, x, y, float(rng.uniform(0, 2 * math.pi)))
    objs = rt.objects()
    if rng.random() < 0.4 and len(objs) > 1:     # me holds something
        item = int(rng.choice(objs[1:]))
        rt.objs[me].equipped = item
        rt.objs[item].holder = me
    cats = [o for o in objs if rt.template_of(o) == 1] or [-1]
    cheese = [o for o in objs if rt.template_of(o) == 2] or [-1]
    st = rt.objs[me].storage
    st[NAMES["cat"][0]] = int(rng.choice(cats)) if rng.random() < 0.8 else -1
    st[NAMES["cheese"][0]] = int(rng.choice(cheese)) if rng.random() < 0.8 else -1
    st[NAMES["n"][0]] = bool(rng.random() < 0.5)
    st[NAMES["d"][0]] = float(rng.uniform(-2, 5))
    a = float(rng.uniform(0, 2 * math.pi))
    st[NAMES["v"][0]] = (0.0, 0.0) if rng.random() < 0.2 else (math.cos(a) * 2, math.sin(a) * 2)
    st[NAMES["a"][0]] = int(rng.integers(0, 2))
    st[NAMES["score"][0]] = 0.0
    return rt, me
