"""Small hand-built games for the engine's tests (no YAML, no level rules).

Programs are plain Python callables `fn(rt, me, binders=())` (the engine
takes a callable in a spec's program field as already compiled), so these
tests exercise the engine alone; test_engine_dsl.py runs DSL text.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from beyond_grid.spec import GameSpec, SensorSpec, Shape, TemplateSpec, VarSpec
from dsl.types import Type


class Lv:
    """A level: .solid (H, W) bool, .surface (H, W) codes."""

    def __init__(self, solid, surface=None):
        self.solid = np.asarray(solid, dtype=bool)
        self.surface = np.full(self.solid.shape, "G") if surface is None else np.asarray(surface)


def empty(w, h):
    return Lv(np.zeros((h, w), dtype=bool))


def tpl(name, shape=("sphere", 0.3), speed=1.0, **kw) -> TemplateSpec:
    kind, *size = shape
    return TemplateSpec(name=name, index=-1, shape=Shape(kind, tuple(float(s) for s in size)),
                        speed=speed, **kw)


def sensor(name, fn, type_=Type.OBJECT, slot=0):
    return SensorSpec(name=name, expr=fn, type=type_, slot=slot)


def let(name, fn, type_=Type.FLOAT, slot=0):
    return VarSpec(name=name, init=fn, type=type_, slot=slot)


def game_spec(templates, player, width=8, height=8, setup=(), on_frame=None, frames=200,
              seeds=(3, 4, 5), physics=False) -> GameSpec:
    names = tuple(t.name for t in templates)
    ts = tuple(dataclasses.replace(t, index=k, template_names=names) for k, t in enumerate(templates))
    return GameSpec(name="Test", file="test.yaml", source="", width=width, height=height,
                    frames=frames, seeds=tuple(seeds), templates=ts, player=player,
                    setup=tuple(setup), on_frame=on_frame, uses_physics=physics)


def place(template, x, y, hx=1.0, hy=0.0):
    """A setup line: create an object of `template` (index) at (x, y) facing (hx, hy)."""
    def fn(rt, me, b=()):
        o = rt.create(template)
        rt.set_position(o, x, y)
        rt.set_heading(o, hx, hy)
        return None
    return fn


def action(bnf, vx, vy, use=False):
    """A script that always returns the same action."""
    def fn(rt, me, b=()):
        return (bnf, use, vx, vy)
    return fn


def forward(rt, me, b=()):
    h = rt.heading(me)
    return (1, False, h[0], h[1])


def wander(rt, me, b=()):
    """Forward, turning toward a random direction (draws from the engine's RNG)."""
    if rt.coin(me):
        d = rt.random_direction(me)
        return (1, False, d[0], d[1])
    h = rt.heading(me)
    return (1, False, h[0], h[1])
