"""A game's description in words: what `beyond-grid describe` prints and what
a coding agent is given. Everything but the rules paragraph is derived from
the spec itself, so it cannot drift from what the engine does."""
from __future__ import annotations

from beyond_grid.spec import Clause, Event, GameSpec
from beyond_grid.world import HZ


def _clause(c: Clause) -> str:
    a = c.args
    k = c.kind
    if k == "reward":
        amount = f"the value of {a['var']}" if a["var"] else f"{a['amount']:g}"
        whom = ""
        if a["of"]:
            whom = f" to the {'other' if a['team'] == 'other' else 'own'} team of {a['of']}"
        return f"reward {amount}{whom}"
    if k == "spawn":
        near = f" within {a['near'][1]:g} m of {a['near'][0]}" if a["near"] else ""
        return f"spawn {a['count']} {a['object']}{near} (where its spawn rule allows)"
    if k in ("despawn", "respawn", "drop"):
        return f"{k} {a['of']}"
    if k == "consume":
        return f"what {a['of']} holds is used up"
    if k == "pickup":
        return f"{a['who']} picks up {a['item']}"
    if k == "throw":
        return f"{a['who']} throws what it holds at {a['speed']:g} m/s along its facing"
    if k == "kick":
        return f"kick {a['object']} at {a['speed']:g} m/s along the actor's facing"
    if k == "end":
        return "the episode ends"
    if k == "add":
        return f"add {a['amount']:g} to {a['var']}"
    if k in ("set_flag", "clear_flag"):
        return f"{k.replace('_', ' ')} {a['name']} on {a['of']}"
    if k == "kickoff":
        return "everything returns to its starting place"
    if k == "holding":
        return f"{a['who']} holds {a['what']}"
    if k == "speed_above":
        return f"{a['of']} moves faster than {a['value']:g} m/s"
    if k == "flag":
        return f"{a['of']} has flag {a['name']}"
    if k in ("var_above", "var_below"):
        return f"{a['var']} {'>' if k == 'var_above' else '<'} {a['value']:g}"
    if k in ("visible", "hidden"):
        return f"{a['target']} is {'in' if k == 'visible' else 'out of'} {a['viewer']}'s line of sight"
    if k == "same_team":
        return f"{a['a']} and {a['b']} are on the same team"
    if k == "chance":
        return f"with probability {a['p']:g}"
    return k


def _event(ev: Event) -> str:
    if ev.trigger == "use":
        who = " or ".join(ev.by) if ev.by else "a character"
        s = f"When {who} presses use"
        if ev.near:
            s += f" within {ev.near[1]:g} m of a {ev.near[0]} (the target)"
    elif ev.trigger == "contact":
        s = f"When a {ev.between[0]} (a) starts touching a {ev.between[1]} (b)"
    elif ev.trigger == "frame":
        s = "Every frame" if ev.every == 1 else f"Every {ev.every} frames"
    else:
        s = "At the start"
    if ev.cooldown:
        s += f" (at most once every {ev.cooldown} frames)"
    if ev.conditions:
        s += ", if " + " and ".join(_clause(c) for c in ev.conditions)
    return s + ": " + "; ".join(_clause(e) for e in ev.effects) + "."


def describe(spec: GameSpec) -> str:
    me = spec.policy_object
    ch = me.character
    sig = spec.signature()
    lines = [f"# {spec.name}", "", spec.summary, ""]
    if spec.rules:
        lines += [spec.rules.strip(), ""]
    lines += ["## Episode",
              f"{spec.frames} frames at {HZ} Hz ({spec.frames / HZ:g} s); "
              f"arena {spec.arena.width:g} x {spec.arena.height:g} m.",
              f"Score: the reward your team collects. A policy's benchmark score is the minimum over "
              f"{spec.seeds} evaluation seeds (1..{spec.seeds}).", ""]
    lines += ["## Your character",
              f"A {me.shape} '{me.name}' of radius {me.radius:g} m: speed {ch.speed:g} m/s, "
              f"turn rate {ch.turn_rate:g} degrees/s. Your program (docs/dsl.md) runs once a frame "
              "and its value is the frame's action.", ""]
    lines += ["## Sensors (DSL names and types)"]
    lines += [f"- {s.name}: {sig.sensors[s.name]}  ({_sensor_text(s)})" for s in ch.sensors] or ["- none"]
    lines += ["", "## Templates (for rundist)",
              ", ".join(ch.templates) if ch.templates else "none", ""]
    feats = sorted(spec.features)
    lines += ["## Optional constructs", ", ".join(feats) if feats else "none (no tile, equipped)", ""]
    lines += ["## Rules as the engine runs them"]
    lines += [f"- {_event(ev)}" for ev in spec.events] or ["- none"]
    if spec.tiles:
        t = spec.tiles
        lines.append(f"- Tiles of {t.cell:g} m: a {', '.join(t.cleared_by)} over a set tile clears it: "
                     f"reward {t.reward:g}; `(tile v)` reads them.")
    lines += ["", "## Use", "`use` does something here." if spec.has_use else
              "`use` does nothing in this game.", ""]
    others = [o for o in spec.objects if o is not me]
    if others:
        lines += ["## Other objects"]
        for o in others:
            what = f"{o.count} at the start" + (f", up to {o.pool}" if o.pool > o.count else "")
            extra = ""
            if o.character:
                c = o.character.controller
                how = "the DSL program below" if c.kind == "program" else f"the built-in {c.builtin}"
                extra = (f"; moves at {o.character.speed:g} m/s, turns at {o.character.turn_rate:g} degrees/s, "
                         f"driven by {how}")
            solid = {"dynamic": "solid, movable", "static": "solid, fixed",
                     "ghost": "not solid" + ("" if o.rays else ", invisible to rays")}[o.body]
            lines.append(f"- {o.name}: {o.shape} r {o.radius:g} m, {solid}; {what}{_spawn_text(o.spawn)}{extra}")
        lines += _npc_programs(spec, others)
    return "\n".join(lines).rstrip() + "\n"


def _npc_programs(spec: GameSpec, others) -> list[str]:
    """The programs of the non-player characters, with their own sensors."""
    from dsl import parse, pretty
    out = []
    for o in others:
        ch = o.character
        if ch is None or ch.controller.kind != "program":
            continue
        sig = spec.signature(o.name)
        out += ["", f"### {o.name}'s program", "", "```",
                pretty(parse(ch.controller.program), width=76), "```", "", "Its sensors:"]
        out += [f"- {s.name}: {sig.sensors[s.name]}  ({_sensor_text(s)})" for s in ch.sensors] or ["- none"]
    return out


def _spawn_text(sp) -> str:
    parts = []
    if sp.mode == "at":
        parts.append("at " + ", ".join(f"({x:g}, {y:g})" for x, y in sp.points))
    elif sp.mode == "region":
        parts.append("in the region [{:g}, {:g}, {:g}, {:g}]".format(*sp.region))
    for kind, d in sp.away_from:
        parts.append(f"at least {d:g} m from any {kind}")
    if sp.near:
        parts.append(f"within {sp.near[1]:g} m of a {sp.near[0]}")
    if sp.clearance:
        parts.append(f"{sp.clearance:g} m clear of walls")
    return ("; appears " + ", ".join(parts)) if parts else ""


def _sensor_text(s) -> str:
    if s.query == "nearest":
        opts = []
        if s.visible:
            opts.append("only when in line of sight")
        if s.team:
            opts.append(f"{s.team} team")
        if s.free:
            opts.append("not held by anyone")
        extra = f", {', '.join(opts)}" if opts else ""
        return f"the nearest {' or '.join(s.templates)}{extra}; none if there is none"
    if s.query == "empty":
        return "true when you hold nothing"
    if s.query == "attacker":
        return f"true when you are the one of your team nearest the {s.templates[0]}"
    return f"the game variable {s.var}"
