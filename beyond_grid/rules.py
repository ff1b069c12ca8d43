"""Events: when they fire, what they check, what they do (docs/games.md).

Triggers: `use` (a character presses use; the first matching event fires),
`contact` (two objects start touching; every matching event fires), `frame`
(every N frames), `start` (once, at the beginning). Conditions and effects
name objects by the trigger's bindings (actor, target; a, b) or by object
kind (its first live instance).
"""
from __future__ import annotations

import math
from dataclasses import replace

from beyond_grid.spec import Clause, Event

CONTACT_TOLERANCE = 0.05   # metres between outlines that still count as touching


# --- geometry -------------------------------------------------------------------

def outline_gap(a, b) -> float:
    """Distance between two objects' outlines in the ground plane (negative
    when they overlap). Cuboids are axis-aligned boxes, the rest discs."""
    ax, ay = a.pos
    bx, by = b.pos
    ca, cb = a.obj.shape == "cuboid", b.obj.shape == "cuboid"
    if not ca and not cb:
        return math.hypot(bx - ax, by - ay) - a.obj.radius - b.obj.radius
    if ca and cb:
        ha, hb = a.obj.half_extents, b.obj.half_extents
        return max(abs(bx - ax) - ha[0] - hb[0], abs(by - ay) - ha[1] - hb[1])
    box, disc = (a, b) if ca else (b, a)
    (cx, cy), (px, py) = box.pos, disc.pos
    hx, hy = box.obj.half_extents[0], box.obj.half_extents[1]
    dx = max(abs(px - cx) - hx, 0.0)
    dy = max(abs(py - cy) - hy, 0.0)
    return math.hypot(dx, dy) - disc.obj.radius


def touching(a, b) -> bool:
    if outline_gap(a, b) > CONTACT_TOLERANCE:
        return False
    return abs(a.z - b.z) <= (a.obj.height + b.obj.height) / 2 + CONTACT_TOLERANCE


# --- references -------------------------------------------------------------------

def resolve(ep, name: str, bound: dict):
    if name in bound:
        return bound[name]
    for th in ep.by_kind.get(name, ()):
        if th.alive:
            return th
    return None


def team_of(th, ep) -> str:
    return th.obj.team or (ep.policy_team if th.char is not None and th.char.is_policy else "world")


# --- conditions -------------------------------------------------------------------

def check(ep, clause: Clause, bound: dict) -> bool:
    k, a = clause.kind, clause.args
    if k == "holding":
        who = resolve(ep, a["who"], bound)
        if who is None:
            return False
        held = who.holding
        if a["what"] == "nothing":
            return held is None
        if a["what"] == "something":
            return held is not None
        return held is not None and ep.things[held].obj.name == a["what"]
    if k == "speed_above":
        th = resolve(ep, a["of"], bound)
        return th is not None and math.sqrt(sum(v * v for v in th.vel)) > a["value"]
    if k == "flag":
        th = resolve(ep, a["of"], bound)
        return th is not None and a["name"] in th.flags
    if k == "var_above":
        return ep.vars[a["var"]] > a["value"]
    if k == "var_below":
        return ep.vars[a["var"]] < a["value"]
    if k in ("visible", "hidden"):
        v, t = resolve(ep, a["viewer"], bound), resolve(ep, a["target"], bound)
        seen = v is not None and t is not None and ep.line_of_sight(v, t)
        return seen if k == "visible" else not seen
    if k == "same_team":
        x, y = resolve(ep, a["a"], bound), resolve(ep, a["b"], bound)
        return x is not None and y is not None and team_of(x, ep) == team_of(y, ep)
    if k == "chance":
        return ep.rng.random() < a["p"]
    raise AssertionError(k)


# --- effects ----------------------------------------------------------------------

def release(ep, holder, vx: float, vy: float, ahead: float = 0.05, force: bool = False):
    """Holder lets go of its item: it reappears just in front, with a
    velocity. Facing a wall too closely to fit it there, the holder keeps it
    (returns None), unless `force` (the holder is leaving play): then the
    item drops where the holder stands."""
    item = ep.things[holder.holding]
    gap = holder.obj.footprint + item.obj.footprint + ahead
    x, y = holder.pos[0] + holder.fx * gap, holder.pos[1] + holder.fy * gap
    if not ep.level.free_at(x, y, item.obj.footprint, 0.02):
        if not force:
            return None
        x, y = holder.pos
    holder.holding = None
    item.held_by = None
    ep.activate(item, x, y, (holder.fx, holder.fy), vel=(vx, vy, 0.0))
    return item


def spawn_point(ep, obj, near=None, k: int = 0, exclude=None):
    """Where a new `obj` (pool slot `k`) may appear now: the level's rule for
    it, clear of every live object but `exclude` (the thing being moved:
    no obstacle to its own new place); None if the level has no room. A kind
    with fixed points goes back to its point."""
    if obj.spawn.mode == "at":
        return obj.spawn.points[k % len(obj.spawn.points)]
    placed = []
    others: dict = {}
    for t in ep.things:
        if t.alive and t is not exclude:
            if t.held_by is None:
                placed.append((t.pos[0], t.pos[1], t.obj.footprint))
            others.setdefault(t.obj.name, []).append(t.pos)
    spawn = obj.spawn
    if near is not None:
        spawn = replace(spawn, near=near)
    return ep.level.sample_point(ep.rng, obj.footprint, spawn, placed, others)


def apply(ep, clause: Clause, bound: dict):
    k, a = clause.kind, clause.args
    log = ep.events_log
    if k == "reward":
        amount = a["amount"] if a["var"] is None else ep.vars[a["var"]]
        team = ep.policy_team
        if a["of"] is not None:
            th = resolve(ep, a["of"], bound)
            if th is None:
                return
            team = team_of(th, ep)
            if a["team"] == "other":
                others = [t for t in ep.teams if t != team]
                team = others[0] if others else "opponents"
        ep.scores[team] = ep.scores.get(team, 0.0) + amount
        if team == ep.policy_team:
            ep.frame_reward += amount
        log.append(("reward", team, amount))
    elif k == "spawn":
        obj = ep.spec.object(a["object"])
        near = None
        if a["near"] is not None:
            ref = resolve(ep, a["near"][0], bound)
            if ref is None:
                return
            near = (ref.obj.name, a["near"][1])
        for _ in range(a["count"]):
            free = next((t for t in ep.by_kind[obj.name] if not t.alive), None)
            if free is None:
                return
            xy = spawn_point(ep, obj, near, free.k)
            if xy is None:
                return
            ang = ep.rng.uniform(0, 2 * math.pi)
            ep.activate(free, xy[0], xy[1], (math.cos(ang), math.sin(ang)))
            log.append(("spawn", free.idx))
    elif k == "despawn":
        th = resolve(ep, a["of"], bound)
        if th is not None and th.alive:
            ep.deactivate(th)
            log.append(("despawn", th.idx))
    elif k == "respawn":
        th = resolve(ep, a["of"], bound)
        if th is None:
            return
        ep.detach(th)
        xy = spawn_point(ep, th.obj, k=th.k, exclude=th)
        if xy is not None:
            ang = ep.rng.uniform(0, 2 * math.pi)
            ep.activate(th, xy[0], xy[1], (math.cos(ang), math.sin(ang)))
            log.append(("respawn", th.idx))
    elif k == "pickup":
        who, item = resolve(ep, a["who"], bound), resolve(ep, a["item"], bound)
        if who is None or item is None or who.holding is not None or item.held_by is not None:
            return
        who.holding = item.idx
        item.held_by = who.idx
        item.pos = who.pos
        ep.hide_body(item)
        log.append(("pickup", who.idx, item.idx))
    elif k == "drop":
        who = resolve(ep, a["of"], bound)
        if who is not None and who.holding is not None:
            item = release(ep, who, 0.0, 0.0)
            if item is not None:
                log.append(("drop", who.idx, item.idx))
    elif k == "consume":
        who = resolve(ep, a["of"], bound)
        if who is not None and who.holding is not None:
            item = ep.things[who.holding]
            ep.deactivate(item)
            log.append(("consume", who.idx, item.idx))
    elif k == "throw":
        who = resolve(ep, a["who"], bound)
        if who is not None and who.holding is not None:
            item = release(ep, who, who.fx * a["speed"], who.fy * a["speed"])
            if item is not None:
                log.append(("throw", who.idx, item.idx))
    elif k == "kick":
        th = resolve(ep, a["object"], bound)
        actor = bound.get("actor")
        if th is None or actor is None or th.body < 0 or th.obj.body != "dynamic" or th.held_by is not None:
            return
        # kicks of one ball in one frame add up, so no player wins a tie by
        # coming later in the list
        kx, ky = ep.kicks.get(th.idx, (0.0, 0.0))
        kx, ky = kx + actor.fx * a["speed"], ky + actor.fy * a["speed"]
        ep.kicks[th.idx] = (kx, ky)
        vel = (kx, ky, 0.0)
        ep.world.set_velocity(th.body, *vel)
        th.vel = vel
        log.append(("kick", actor.idx, th.idx))
    elif k == "end":
        ep.done = True
        log.append(("end",))
    elif k == "add":
        ep.vars[a["var"]] = min(max(ep.vars[a["var"]] + a["amount"], a["min"]), a["max"])
    elif k == "set_flag":
        th = resolve(ep, a["of"], bound)
        if th is not None:
            th.flags.add(a["name"])
    elif k == "clear_flag":
        th = resolve(ep, a["of"], bound)
        if th is not None:
            th.flags.discard(a["name"])
    elif k == "kickoff":
        for th in ep.things:
            th.holding = th.held_by = None
        ep.place_initial(redraw=True)
        ep.contacts = [set() for _ in ep.spec.events]
        log.append(("kickoff",))
    else:
        raise AssertionError(k)


def _run(ep, ev: Event, bound: dict) -> bool:
    if not all(check(ep, c, bound) for c in ev.conditions):
        return False
    for eff in ev.effects:
        apply(ep, eff, bound)
    return True


# --- triggers -----------------------------------------------------------------------

def fire_start(ep):
    for _i, ev in ep.plan.start:
        _run(ep, ev, {})


class Plan:
    """A spec's events sorted by trigger once, for the per-frame loop."""

    def __init__(self, spec):
        ev = list(enumerate(spec.events))
        self.use = [(i, e) for i, e in ev if e.trigger == "use"]
        self.contact = [(i, e) for i, e in ev if e.trigger == "contact"]
        self.frame = [(i, e) for i, e in ev if e.trigger == "frame"]
        self.start = [(i, e) for i, e in ev if e.trigger == "start"]
        # contact between two disc-shaped kinds: the common case, tested inline
        self.discs = {i: spec.object(e.between[0]).shape != "cuboid" and spec.object(e.between[1]).shape != "cuboid"
                      for i, e in self.contact}


def fire_use(ep, acts: dict):
    events = ep.plan.use
    if not events:
        return
    ep.kicks = {}
    pressed = [idx for idx, act in acts.items() if act[3]]
    if len(pressed) > 1:   # who acts first (wins a pickup, say) is drawn, not fixed by the list
        pressed = [pressed[i] for i in ep.rng.permutation(len(pressed))]
    for idx in pressed:
        actor = ep.things[idx]
        for i, ev in events:
            if ev.by and actor.obj.name not in ev.by:
                continue
            target = None
            if ev.near is not None:
                kind, within = ev.near
                best = math.inf
                for th in ep.by_kind[kind]:
                    if th.alive and th.held_by is None and th is not actor:
                        g = outline_gap(actor, th)
                        if g <= within and g < best:
                            best, target = g, th
                if target is None:
                    continue
            key = (i, idx)
            if ev.cooldown and ep.frame - ep.cooldowns.get(key, -10**9) < ev.cooldown:
                continue
            if _run(ep, ev, {"actor": actor, "target": target}):
                ep.cooldowns[key] = ep.frame
                ep.events_log.append(("use", idx, i))
                break


def fire_after_step(ep):
    plan = ep.plan
    for i, ev in plan.contact:
        _contacts(ep, i, ev, plan.discs[i])
        if ep.done:
            return
    if ep.tiles is not None:
        _tiles(ep)
    for _i, ev in plan.frame:
        if ep.frame % ev.every == 0:
            _run(ep, ev, {})
            if ep.done:
                return


def _contacts(ep, i: int, ev: Event, discs: bool):
    ka, kb = ev.between
    now = set()
    prev = ep.contacts[i]
    fired = []
    tol = CONTACT_TOLERANCE
    for a in ep.by_kind[ka]:
        if not a.alive or a.held_by is not None:
            continue
        ax, ay = a.pos
        ar = a.obj.radius + tol
        for b in ep.by_kind[kb]:
            if b is a or not b.alive or b.held_by is not None:
                continue
            if discs:   # inline the common disc-disc test; z overlap is checked after
                bx, by = b.pos
                reach = ar + b.obj.radius
                dx, dy = bx - ax, by - ay
                if dx * dx + dy * dy > reach * reach:
                    continue
            if touching(a, b):
                pair = (a.idx, b.idx)
                now.add(pair)
                if pair not in prev:
                    fired.append((a, b))
    ep.contacts[i] = now
    for a, b in fired:
        if not (a.alive and b.alive):
            continue          # an earlier contact this frame removed one of them
        key = (i, a.idx)
        if ev.cooldown and ep.frame - ep.cooldowns.get(key, -10**9) < ev.cooldown:
            continue
        if _run(ep, ev, {"a": a, "b": b}):
            ep.cooldowns[key] = ep.frame
        if ep.done:
            return


def _tiles(ep):
    t = ep.spec.tiles
    for kind in t.cleared_by:
        for th in ep.by_kind[kind]:
            if not th.alive:
                continue
            ij = ep.level.tile_index(*th.pos)
            if ij is not None and ep.tiles[ij]:
                ep.tiles[ij] = False
                if team_of(th, ep) == ep.policy_team:
                    ep.scores[ep.policy_team] += t.reward
                    ep.frame_reward += t.reward
                ep.events_log.append(("tile", th.idx, ij))
