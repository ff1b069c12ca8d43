"""What one character perceives in one frame: the DSL's Perception over the
engine's state. Sensors are computed when a program first asks for them in a
frame and then remembered until the next frame."""
from __future__ import annotations

import math

import numpy as np

from dsl.perception import GAP


class EnginePerception:
    __slots__ = ("ep", "thing", "pos", "facing", "me", "radius", "ray_range", "cache",
                 "sensors", "kind_to_tmpl", "kind_to_tmpl_list", "team", "pools")

    def __init__(self, ep, thing, sensors, templates):
        self.ep = ep
        self.thing = thing
        self.me = thing.idx
        self.radius = thing.obj.footprint
        self.ray_range = ep.spec.ray_range
        self.sensors = {s.name: s for s in sensors}
        self.team = thing.obj.team
        self.cache: dict = {}
        self.pools: dict = {}
        kinds = [o.name for o in ep.spec.objects]
        # template index, by kind index + 1 (0: static geometry or nothing)
        self.kind_to_tmpl = np.array([-1] + [templates.index(k) if k in templates else -1 for k in kinds],
                                     dtype=np.int64)
        self.kind_to_tmpl_list = self.kind_to_tmpl.tolist()
        self.pos = thing.pos
        self.facing = (thing.fx, thing.fy)

    def begin(self):
        t = self.thing
        self.pos = t.pos
        self.facing = (t.fx, t.fy)
        self.cache.clear()

    # --- sensors --------------------------------------------------------------
    def obj(self, name):
        cache = self.cache
        if name in cache:
            return cache[name]
        s = self.sensors[name]
        got = self._nearest(s)
        cache[name] = got
        return got

    def val(self, name):
        cache = self.cache
        if name in cache:
            return cache[name]
        s = self.sensors[name]
        ep = self.ep
        if s.query == "empty":
            got = self.thing.holding is None
        elif s.query == "var":
            got = float(ep.vars[s.var])
        else:  # attacker: the one of my kind and team nearest to the nearest target
            got = self._attacker(s.templates[0])
        cache[name] = got
        return got

    def vec(self, name):
        raise KeyError(f"no vector sensor '{name}'")

    def _pool(self, s):
        """The things sensor `s` may ever report: of its kinds, on the right
        team (teams belong to kinds, so this is fixed), not this character."""
        got = self.pools.get(s.name)
        if got is None:
            got = []
            for k in s.templates:
                for th in self.ep.by_kind[k]:
                    if th.idx == self.me:
                        continue
                    if s.team == "own" and th.obj.team != self.team:
                        continue
                    if s.team == "other" and (th.obj.team == self.team or th.obj.team is None):
                        continue
                    got.append(th)
            self.pools[s.name] = got
        return got

    def _candidates(self, s):
        free = s.free
        return [th for th in self._pool(s) if th.alive and not (free and th.held_by is not None)]

    def _nearest(self, s):
        px, py = self.pos
        best, best_d = None, math.inf
        if s.visible:   # nearest first, so the rays stop at the first one in sight
            cands = sorted(self._candidates(s),
                           key=lambda th: (th.pos[0] - px) ** 2 + (th.pos[1] - py) ** 2)
            for th in cands:
                if self.ep.line_of_sight(self.thing, th):
                    return th.idx
            return None
        free = s.free
        for th in self._pool(s):
            if not th.alive or (free and th.held_by is not None):
                continue
            x, y = th.pos
            d = (x - px) ** 2 + (y - py) ** 2
            if d < best_d:
                best, best_d = th.idx, d
        return best

    def _attacker(self, kind):
        ep = self.ep
        px, py = self.pos
        target = None
        best = math.inf
        for th in ep.by_kind[kind]:
            if th.alive:
                x, y = th.pos
                d = (x - px) ** 2 + (y - py) ** 2
                if d < best:
                    best, target = d, th
        if target is None:
            return False
        tx, ty = target.pos
        mine = (tx - px) ** 2 + (ty - py) ** 2
        for th in ep.by_kind[self.thing.obj.name]:
            if th.alive and th.idx != self.me and th.obj.team == self.team:
                x, y = th.pos
                d = (tx - x) ** 2 + (ty - y) ** 2
                if d < mine or (d == mine and th.idx < self.me):
                    return False
        return True

    # --- world queries --------------------------------------------------------
    def where(self, h):
        return self.ep.things[h].pos

    def heading(self, h):
        th = self.ep.things[h]
        return th.fx, th.fy

    def equipped(self, h):
        return self.ep.things[h].holding

    def tile(self, x, y):
        return self.ep.tile_is_set(x, y)

    def cast(self, requests):
        return self.ep.cast_rounds([(self, requests)])[0]


__all__ = ["EnginePerception", "GAP"]
