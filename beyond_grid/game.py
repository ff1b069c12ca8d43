"""The game runtime: a rollout of one game, one seed, one policy.

Each frame (60 Hz):

1. every live character's controller decides (the rays of all of them go to
   pybullet in shared batches, one round at a time);
2. the movement model turns each character toward its target direction at
   its turn rate, along the shorter arc, and, with `forward`, drives it along
   its facing at its fixed speed;
3. `use` presses fire the game's onUse events;
4. physics steps (pybullet resolves collisions);
5. positions are read back; held objects follow their holders;
6. contacts, tiles, per-frame events and termination are checked.

A `Game` keeps one World per seed (a small cache), the compiled programs of
its non-player characters, and hands out Episodes.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from typing import Callable

import numpy as np

from dsl import CompiledPolicy, DslError, compile_program
from dsl.perception import GAP, RAY
from beyond_grid import rules
from beyond_grid.controllers import make_builtin
from beyond_grid.level import Level
from beyond_grid.perception import EnginePerception
from beyond_grid.spec import GameSpec, ObjectSpec
from beyond_grid._pybullet import pb
from beyond_grid.world import DT, World, rest_height

WORLD_CACHE = 8     # at least this many worlds kept per Game (one pybullet client, ~28 MB, each)
PI = math.pi


class Thing:
    """One object instance (a pooled slot): its state this frame."""

    __slots__ = ("idx", "kind", "k", "obj", "body", "alive", "pos", "z", "fx", "fy",
                 "vel", "held_by", "holding", "flags", "char", "rest_z")

    def __init__(self, idx: int, kind: int, k: int, obj: ObjectSpec, body: int):
        self.idx, self.kind, self.k, self.obj, self.body = idx, kind, k, obj, body
        self.alive = False
        self.pos = (0.0, 0.0)
        self.rest_z = rest_height(obj)
        self.z = self.rest_z
        self.fx, self.fy = 1.0, 0.0
        self.vel = (0.0, 0.0, 0.0)
        self.held_by: int | None = None
        self.holding: int | None = None
        self.flags: set = set()
        self.char: CharState | None = None

    def __repr__(self):
        return f"<{self.obj.name}#{self.k} {'live' if self.alive else 'parked'} at {self.pos}>"


class CharState:
    __slots__ = ("speed", "turn", "controller", "perception", "is_policy")

    def __init__(self, speed, turn, controller, perception, is_policy):
        self.speed = speed
        self.turn = turn          # radians per frame
        self.controller = controller
        self.perception = perception
        self.is_policy = is_policy


def turn_toward(fx: float, fy: float, tx: float, ty: float, max_turn: float) -> tuple[float, float]:
    """The facing after one frame's turn toward (tx, ty), along the shorter
    arc (counter-clockwise at exactly 180 degrees), by at most max_turn rad."""
    cross = fx * ty - fy * tx
    dot = fx * tx + fy * ty
    ang = math.atan2(cross, dot)
    if ang == -PI:
        ang = PI
    if -max_turn <= ang <= max_turn:
        n = math.hypot(tx, ty)
        return tx / n, ty / n
    a = max_turn if ang > 0 else -max_turn
    c, s = math.cos(a), math.sin(a)
    return c * fx - s * fy, s * fx + c * fy


class Episode:
    """One rollout in progress. `step()` advances a frame; `run()` to the end."""

    def __init__(self, game: "Game", seed: int, policy: CompiledPolicy | None,
                 world: World, level: Level):
        self.game = game
        self.spec = spec = game.spec
        self.seed = seed
        self.world = world
        self.level = level
        self.policy = policy
        self.rng = np.random.default_rng([seed, 1])
        self.things: list[Thing] = []
        self.by_kind: dict[str, list[Thing]] = {}
        for kind, obj in enumerate(spec.objects):
            lst = self.by_kind[obj.name] = []
            for k, body in enumerate(world.bodies[obj.name]):
                th = Thing(len(self.things), kind, k, obj, body)
                self.things.append(th)
                lst.append(th)
        self.chars = [th for th in self.things if th.obj.character is not None]
        self.movers = [th for th in self.things if th.obj.body == "dynamic" and th.body >= 0]
        # whether anything can hold things (then held positions need updating)
        self.holders = "equipment" in spec.features
        self.plan = game.plan
        self.policy_team = spec.policy_object.team or "player"
        self.teams = sorted({o.team for o in spec.objects if o.team} | {self.policy_team})
        self.frame = 0
        self.done = False
        self.frames_limit = spec.frames
        self.trace: Callable | None = None   # called with (episode, events) after each frame
        # End the rollout early once the world has provably stopped changing
        # (see `_frozen`). Off by default: a recording wants every frame.
        self.stop_frozen = False
        self.frozen = False
        world.owner = self
        self.released = False
        self._reset_state()

    # --- reset ----------------------------------------------------------------
    def _reset_state(self):
        spec, world = self.spec, self.world
        world.restore()
        self.vars = dict(spec.vars)
        self.scores = {t: 0.0 for t in self.teams}
        self.frame_reward = 0.0
        self.contacts = [set() for _ in spec.events]
        self.cooldowns: dict = {}
        self.kicks: dict = {}
        self.events_log: list = []
        self._still = 0
        self._last_state = None
        self.tiles = self.level.tile_set.copy() if self.level.tile_set is not None else None
        for th in self.things:
            th.alive = False
            th.held_by = th.holding = None
            th.flags = set()
            th.vel = (0.0, 0.0, 0.0)
        self.place_initial()
        self._make_controllers()
        rules.fire_start(self)

    def place_initial(self, redraw: bool = False):
        """Objects where the level puts them at the start; the rest of each
        pool parked. With `redraw` (a kick-off), objects with fixed points go
        back to them and the others get new places from the episode's random
        stream, so a restart does not replay the same sequence."""
        for obj in self.spec.objects:
            things = self.by_kind[obj.name]
            places = self.level.placements[obj.name]
            for th in things[len(places):]:
                self.deactivate(th)
            for th, pl in zip(things, places):
                x, y, facing = pl.x, pl.y, (pl.fx, pl.fy)
                if redraw and obj.spawn.mode != "at":
                    xy = rules.spawn_point(self, obj, k=th.k, exclude=th)
                    if xy is not None:
                        x, y = xy
                self.activate(th, x, y, facing)

    def _make_controllers(self):
        for th in self.things:
            ch = th.obj.character
            if ch is None:
                continue
            ctl_spec = ch.controller
            perception = EnginePerception(self, th, ch.sensors, ch.templates)
            is_policy = ctl_spec.kind == "policy"
            if is_policy:
                ctl = self.policy
            elif ctl_spec.kind == "program":
                ctl = self.game.npc_program(th.obj.name)
            else:
                ctl = make_builtin(ctl_spec.builtin, ctl_spec.params,
                                   np.random.default_rng([self.seed, 2, th.idx]))
            th.char = CharState(ch.speed, math.radians(ch.turn_rate) * DT, ctl, perception, is_policy)

    # --- object lifecycle -------------------------------------------------------
    def activate(self, th: Thing, x: float, y: float, facing: tuple, z: float | None = None,
                 vel: tuple = (0.0, 0.0, 0.0)):
        th.alive = True
        th.pos = (x, y)
        th.z = th.rest_z if z is None else z
        th.fx, th.fy = facing
        th.vel = vel
        self.world.place(th.obj.name, th.body, x, y, th.z, vel)

    def deactivate(self, th: Thing):
        if th.holding is not None:
            rules.release(self, th, 0.0, 0.0, force=True)
        self.detach(th)
        th.alive = False
        self.world.park(th.obj.name, th.body, th.k)

    def detach(self, th: Thing):
        """Out of its holder's hands, if it was held."""
        if th.held_by is not None:
            self.things[th.held_by].holding = None
            th.held_by = None

    def hide_body(self, th: Thing):
        """Take a held object's body out of the physics (it rides its holder)."""
        self.world.park(th.obj.name, th.body, th.k)

    # --- per frame ----------------------------------------------------------------
    def decide(self, external: dict | None = None) -> dict:
        """Every live character's action this frame, {thing index: action}.
        `external` overrides the policy's characters (for RL)."""
        acts: dict = {}
        casters = []
        for th in self.chars:
            if not th.alive:
                continue
            ch = th.char
            if external is not None and ch.is_policy:
                acts[th.idx] = external[th.idx]
                continue
            P = ch.perception
            P.begin()
            ctl = ch.controller
            if ctl.rounds is None:
                acts[th.idx] = ctl.fn(P)
            else:
                casters.append((th, P, ctl))
        if len(casters) == 1:   # one caster: its own P.cast calls are the frame's batches
            th, P, ctl = casters[0]
            acts[th.idx] = ctl.fn(P)
            return acts
        pending = []
        for th, P, ctl in casters:
            gen = ctl.rounds(P)
            try:
                pending.append((th, gen, next(gen)))
            except StopIteration as stop:
                acts[th.idx] = stop.value
        while pending:
            answers = self.cast_rounds([(th.char.perception, req) for th, _g, req in pending])
            later = []
            for (th, gen, _req), ans in zip(pending, answers):
                try:
                    later.append((th, gen, gen.send(ans)))
                except StopIteration as stop:
                    acts[th.idx] = stop.value
            pending = later
        return acts

    def cast_rounds(self, asks: list) -> list[dict]:
        """Answer the ray requests of several perceptions with one batched
        cast. Single rays travel as Python tuples (numpy costs more than it
        saves for a handful); sweeps over all directions as numpy blocks."""
        z, reach = self.spec.ray_height, self.spec.ray_range
        if len(asks) == 1 and len(asks[0][1]) == 1:     # the commonest batch: one single ray
            P, ((key, kind, ux, uy),) = asks[0]
            if kind == RAY and not isinstance(ux, np.ndarray):
                px, py = P.pos
                r = pb.rayTestBatch(((px, py, z),), ((px + ux * reach, py + uy * reach, z),),
                                    numThreads=1, physicsClientId=self.world.cid)[0]
                stats = self.game.stats
                stats["ray_calls"] += 1
                stats["rays"] += 1
                return [{key: (r[2] * reach, P.kind_to_tmpl_list[self.world.body_kind_list[r[0] + 1] + 1])}]
        frm: list = []
        to: list = []
        blocks = []          # array requests: (start, P, ux, uy, kind)
        spans = []           # (answer slot, P, key, kind, is_array, start, count)
        n = 0
        for slot, (P, reqs) in enumerate(asks):
            px, py = P.pos
            for key, kind, ux, uy in reqs:
                if isinstance(ux, np.ndarray):
                    m = len(ux)
                    blocks.append((n, P, ux, uy, kind))
                    spans.append((slot, P, key, kind, True, n, m))
                    size = 3 * m if kind == GAP else m
                    frm.append(size)             # a placeholder: how many rows to skip
                    n += size
                    continue
                ex, ey = px + ux * reach, py + uy * reach
                frm.append((px, py, z))
                to.append((ex, ey, z))
                if kind == GAP:
                    off = 0.99 * P.radius
                    sx, sy = -uy * off, ux * off
                    frm.append((px + sx, py + sy, z))
                    to.append((ex + sx, ey + sy, z))
                    frm.append((px - sx, py - sy, z))
                    to.append((ex - sx, ey - sy, z))
                    spans.append((slot, P, key, kind, False, n, 3))
                    n += 3
                else:
                    spans.append((slot, P, key, kind, False, n, 1))
                    n += 1
        out: list[dict] = [{} for _ in asks]
        if n == 0:
            return out
        if blocks:
            frac, ids = self._cast_blocks(frm, to, blocks, n, z, reach)
        else:
            frac, ids = self.world.cast(frm, to)
        stats = self.game.stats
        stats["ray_calls"] += 1
        stats["rays"] += n
        body_kind = self.world.body_kind_list
        for slot, P, key, kind, is_array, s, m in spans:
            if is_array:
                fr = np.asarray(frac[s:s + (3 * m if kind == GAP else m)])
                if kind == GAP:
                    fr = fr.reshape(3, m).min(axis=0)
                hits = np.asarray(ids[s:s + m])
                out[slot][key] = (fr * reach, P.kind_to_tmpl[self.world.body_kind[hits + 1] + 1])
            elif m == 1:
                out[slot][key] = (frac[s] * reach, P.kind_to_tmpl_list[body_kind[ids[s] + 1] + 1])
            else:
                d = min(frac[s], frac[s + 1], frac[s + 2]) * reach
                out[slot][key] = (d, P.kind_to_tmpl_list[body_kind[ids[s] + 1] + 1])
        return out

    def _cast_blocks(self, frm, to, blocks, n, z, reach):
        """The batch as (n, 3) arrays when it holds sweeps: single rays copied
        in, each sweep written as one block."""
        frm_a = np.empty((n, 3))
        to_a = np.empty((n, 3))
        row = k = 0
        for f in frm:
            if isinstance(f, int):     # a sweep's rows: written below
                row += f
                continue
            frm_a[row] = f
            to_a[row] = to[k]
            k += 1
            row += 1
        for start, P, ux, uy, kind in blocks:
            px, py = P.pos
            m = len(ux)
            dx, dy = ux * reach, uy * reach
            # rows: the centre rays, then for GAP the rays along the body's
            # left and right edges (0.99 radius aside), as the single-ray path
            f, t = frm_a[start:start + m], to_a[start:start + m]
            f[:, 0], f[:, 1] = px, py
            t[:, 0], t[:, 1] = px + dx, py + dy
            if kind == GAP:
                off = 0.99 * P.radius
                sx, sy = uy * off, ux * off
                for side, (ox, oy) in enumerate(((px - sx, py + sy), (px + sx, py - sy)), 1):
                    f = frm_a[start + side * m:start + (side + 1) * m]
                    t = to_a[start + side * m:start + (side + 1) * m]
                    f[:, 0], f[:, 1] = ox, oy
                    t[:, 0], t[:, 1] = ox + dx, oy + dy
            e = start + (3 * m if kind == GAP else m)
            frm_a[start:e, 2] = z
            to_a[start:e, 2] = z
        return self.world.cast(frm_a, to_a)

    def line_of_sight(self, viewer: Thing, target: Thing) -> bool:
        """Whether a ray from the viewer's centre reaches the target before
        anything else (at ray height)."""
        vx, vy = viewer.pos
        tx, ty = target.pos
        d = math.hypot(tx - vx, ty - vy)
        if d < 1e-9:
            return True
        reach = d + target.obj.footprint + 0.5
        k = reach / d
        z = self.spec.ray_height
        r = pb.rayTestBatch(((vx, vy, z),), ((vx + (tx - vx) * k, vy + (ty - vy) * k, z),),
                            numThreads=1, physicsClientId=self.world.cid)[0]
        hit, frac = r[0], r[2]
        self.game.stats["ray_calls"] += 1
        self.game.stats["rays"] += 1
        if hit == -1:
            return target.body < 0 or target.held_by is not None
        if hit == target.body:
            return True
        # something solid in between, unless the target has no body and the hit is beyond it
        return target.body < 0 and frac * reach >= d

    def move(self, acts: dict):
        """The movement model: turn toward the target at the turn rate, and
        with `forward` drive along the new facing at the fixed speed."""
        things = self.things
        set_velocity = pb.resetBaseVelocity
        cid = self.world.cid
        zero = (0.0, 0.0, 0.0)
        for idx, act in acts.items():
            th = things[idx]
            ch = th.char
            tx, ty, fwd, _use = act
            fx, fy = turn_toward(th.fx, th.fy, tx, ty, ch.turn)
            th.fx, th.fy = fx, fy
            if fwd:
                vel = (ch.speed * fx, ch.speed * fy, 0.0)
            else:
                vel = zero
            th.vel = vel
            set_velocity(th.body, vel, zero, physicsClientId=cid)

    def sync(self):
        """Read back where the physics put every live body that can move."""
        get_pose = pb.getBasePositionAndOrientation
        get_velocity = pb.getBaseVelocity
        cid = self.world.cid
        for th in self.movers:
            if not th.alive or th.held_by is not None:
                continue
            x, y, z = get_pose(th.body, physicsClientId=cid)[0]
            th.pos = (x, y)
            if abs(z - th.rest_z) > 1e-3:   # the world is planar: undo what contacts lift or sink
                self.world.place(th.obj.name, th.body, x, y, th.rest_z, (th.vel[0], th.vel[1], 0.0))
            if th.char is None:
                vel = th.vel = get_velocity(th.body, physicsClientId=cid)[0]
                sp = math.hypot(vel[0], vel[1])
                if sp > 0.1:
                    th.fx, th.fy = vel[0] / sp, vel[1] / sp
        if self.holders:
            for th in self.things:
                if th.held_by is not None:
                    holder = self.things[th.held_by]
                    th.pos = holder.pos
                    th.fx, th.fy = holder.fx, holder.fy

    def _can_freeze(self) -> bool:
        """Whether a repeated state means a repeated future: no timed events,
        and every live character driven by a stateless program (a built-in
        wanderer has timers and a random stream of its own)."""
        if self.plan.frame:
            return False
        for th in self.chars:
            ctl = th.char.controller
            if th.alive and not (th.char.is_policy or isinstance(ctl, CompiledPolicy) or
                                 getattr(ctl, "stateless", False)):
                return False
        return True

    def _frozen(self, acts: dict) -> bool:
        """True once nothing happened and every moving body's position,
        facing and velocity came out bit for bit the same as in the frame
        before, two frames running. The simulation is deterministic, so the
        state repeats for ever and no reward can come: the score is final.
        Pressing use where use events exist could fire one once a cooldown
        runs out, so it never counts as nothing happening."""
        if self.frame_reward or self.events_log or (self.plan.use and any(a[3] for a in acts.values())):
            self._still = 0
            self._last_state = None
            return False
        state = tuple((th.pos, th.fx, th.fy, th.vel) for th in self.movers if th.alive)
        if state == self._last_state:
            self._still += 1
        else:
            self._still = 0
            self._last_state = state
        return self._still >= 2 and self._can_freeze()

    def step(self, external: dict | None = None) -> float:
        """Advance one frame; return the policy team's reward for it."""
        if self.done:
            raise RuntimeError("the episode is over")
        if self.released or self.world.owner is not self:
            raise RuntimeError("this episode has released its world")
        self.frame_reward = 0.0
        self.events_log = []
        acts = self.decide(external)
        self.move(acts)
        rules.fire_use(self, acts)
        self.world.step()
        self.sync()
        self.frame += 1
        rules.fire_after_step(self)
        if self.frame >= self.frames_limit:
            self.done = True
        elif self.stop_frozen and external is None and self._frozen(acts):
            self.done = self.frozen = True
        if self.trace is not None:
            self.trace(self, self.events_log)
        return self.frame_reward

    def run(self, stop: Callable[["Episode"], bool] | None = None) -> float:
        """Play to the end (or until `stop(episode)` says so); the score."""
        try:
            while not self.done:
                self.step()
                if stop is not None and stop(self):
                    break
        finally:
            self.release()
        return self.score

    def release(self):
        """Give the world back for other episodes (this one cannot step again)."""
        self.released = True

    @property
    def score(self) -> float:
        return self.scores[self.policy_team]

    # --- tiles ----------------------------------------------------------------
    def tile_is_set(self, x: float, y: float) -> bool:
        if self.tiles is None:
            return False
        ij = self.level.tile_index(x, y)
        return ij is not None and bool(self.tiles[ij])


class Game:
    """A game spec ready to play: worlds per seed, NPC programs compiled once."""

    def __init__(self, spec: GameSpec, world_cache: int | None = None):
        self.spec = spec
        # enough worlds for every evaluation seed, so a full evaluation never rebuilds one
        self.world_cache = world_cache if world_cache is not None else max(WORLD_CACHE, spec.seeds + 2)
        self._worlds: OrderedDict[int, World] = OrderedDict()
        self._levels: dict[int, Level] = {}
        self._npc: dict[str, CompiledPolicy] = {}
        self.plan = rules.Plan(spec)
        self.stats = {"ray_calls": 0, "rays": 0}
        self.signature = spec.signature()

    @property
    def eval_seeds(self) -> list[int]:
        return self.spec.eval_seeds

    def heldout_seeds(self, n: int | None = None) -> list[int]:
        return self.spec.heldout_seeds(n)

    def level(self, seed: int) -> Level:
        lv = self._levels.get(seed)
        if lv is None:
            lv = self._levels[seed] = Level(self.spec, seed)
        return lv

    def world(self, seed: int) -> World:
        w = self._worlds.get(seed)
        if w is not None:
            self._worlds.move_to_end(seed)
            return w
        w = World(self.spec, self.level(seed))
        self._worlds[seed] = w
        while len(self._worlds) > self.world_cache:
            _s, old = self._worlds.popitem(last=False)
            old.close()
        return w

    def npc_program(self, role: str) -> CompiledPolicy:
        got = self._npc.get(role)
        if got is None:
            text = self.spec.object(role).character.controller.program
            got = self._npc[role] = compile_program(text, self.spec.signature(role),
                                                    origin=f"{self.spec.file}: {role}")
        return got

    def compile(self, program: str, origin: str = "policy") -> CompiledPolicy:
        """A policy for this game's character under test (raises DslError)."""
        return compile_program(program, self.signature, origin=origin)

    def episode(self, seed: int, policy: CompiledPolicy | str | None) -> Episode:
        """A new rollout. It uses the seed's cached world unless an unfinished
        episode holds that one; then it gets a world of its own."""
        if isinstance(policy, str):
            policy = self.compile(policy)
        world = self.world(seed)
        owner = world.owner
        if owner is not None and not (owner.done or owner.released):
            world = World(self.spec, self.level(seed))
        return Episode(self, seed, policy, world, self.level(seed))

    def play(self, policy: CompiledPolicy | str, seed: int, stop_frozen: bool = True) -> float:
        """The score of one rollout (ended early, with the same score, once
        the world provably stops changing)."""
        ep = self.episode(seed, policy)
        ep.stop_frozen = stop_frozen
        return ep.run()

    def evaluate(self, policy: CompiledPolicy | str, seeds: list[int] | None = None) -> dict:
        """Per-seed scores, their minimum (the benchmark's score) and mean."""
        if isinstance(policy, str):
            policy = self.compile(policy)
        seeds = self.eval_seeds if seeds is None else seeds
        scores = [self.play(policy, s) for s in seeds]
        return {"scores": scores, "min": min(scores), "mean": sum(scores) / len(scores), "seeds": seeds}

    def close(self):
        for w in self._worlds.values():
            w.close()
        self._worlds.clear()


__all__ = ["Game", "Episode", "Thing", "turn_toward", "DslError"]
