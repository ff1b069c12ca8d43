"""A game's description: what `beyond-grid describe` prints (text or JSON)
and what a coding agent is given. Everything but the rules paragraph is
derived from the spec itself (and the start state the engine builds from
it), so it cannot drift from what the engine does."""
from __future__ import annotations

from beyond_grid.spec import GameSpec, TemplateSpec
from dsl import pretty
from dsl.grammar import MOVE_PER_FRAME as UNITS_PER_FRAME
from dsl.grammar import TURN_PER_FRAME

FPS = 60                 # the original's display rate; one tick per frame


def _text(node) -> str:
    return pretty(node, width=76)


def start_counts(spec: GameSpec, seed: int | None = None) -> dict[str, int]:
    """How many objects of each template exist at the start of `seed` (the
    first evaluation seed by default)."""
    from beyond_grid.engines import load_game
    game = load_game(spec)
    try:
        st = game.initial_state(spec.seeds[0] if seed is None else seed)
        out = {t.name: 0 for t in spec.templates}
        for o in st.objects():
            out[spec.templates[int(st.tpl[o])].name] += 1
        return out
    finally:
        game.close()


def _template_json(t: TemplateSpec, count: int) -> dict:
    return {"name": t.name, "count": count, "shape": t.shape.kind,
            "size": list(t.shape.size), "radius": t.radius,
            "speed": round(t.speed * UNITS_PER_FRAME * FPS, 6),
            "speed_multiplier": t.speed, "passable": t.passable,
            "blocks_vision": t.blocks_vision,
            "on_collision": t.on_collision is not None, "on_use": t.on_use is not None,
            "sensors": {s.name: str(s.type) for s in t.sensors}}


def describe_json(spec: GameSpec, counts: dict[str, int] | None = None) -> dict:
    """The machine-readable description (`beyond-grid describe GAME --json`)."""
    counts = start_counts(spec) if counts is None else counts
    me = spec.player_template
    return {"name": spec.name, "arena": [spec.width, spec.height], "frames": spec.frames,
            "seeds": list(spec.seeds), "player": spec.player,
            "templates": [_template_json(t, counts.get(t.name, 0)) for t in spec.templates],
            "sensors": {s.name: str(s.type) for s in me.sensors},
            "required": list(me.required),
            "functions": list(me.functions), "use": spec.has_use,
            "patterns": [str(p) for p in me.patterns],
            "search": dict(spec.search)}


def describe(spec: GameSpec, counts: dict[str, int] | None = None) -> str:
    """The description in words (markdown)."""
    counts = start_counts(spec) if counts is None else counts
    me = spec.player_template
    lines = [f"# {spec.name}", "", spec.summary.strip(), ""]
    if spec.rules:
        lines += [spec.rules.strip(), ""]
    secs = spec.frames / FPS
    lines += ["## Episode",
              f"{spec.frames} frames ({secs:g} s at {FPS} frames a second); arena "
              f"{spec.width:g} x {spec.height:g} tiles, centred on the origin.",
              f"Score: the sum of every reward in the episode. A policy's benchmark score is the "
              f"minimum over the {len(spec.seeds)} evaluation seeds "
              f"({spec.seeds[0]}..{spec.seeds[-1]}).", ""]
    n_me = counts.get(me.name, 1)
    who = f"'{me.name}'" if n_me == 1 else f"each of the {n_me} '{me.name}'s"
    lines += ["## Your character",
              f"Your program runs for {who}: a {me.shape.kind} of radius {me.radius:g}, moving "
              f"{me.speed * UNITS_PER_FRAME:g} tiles a frame and turning at most "
              f"{me.speed * TURN_PER_FRAME:g} rad a frame. The program (docs/dsl.md) runs once a "
              "frame and its value is the frame's action.", ""]
    lines += ["## Sensors (DSL names and types)"]
    lines += [f"- {s.name}: {s.type} = `{s.expr}`" + (" (required)" if s.required else "")
              for s in me.sensors] or ["- none"]
    lines += ["", "## Search language",
              "The core grammar plus: " + (", ".join(me.functions) or "no extra functions")
              + ("; `use`" if spec.has_use else "; no `use` (nothing happens on use here)") + ".",
              "Templates: " + (", ".join(t.name for t in spec.templates if t.name != me.name) or "none") + ".",
              "Antipatterns of this game: " + (", ".join(f"`{p}`" for p in me.patterns) or "none") + ".", ""]
    lines += ["## Templates", "", "| template | at start | shape | radius | speed (tiles/s) | passable |",
              "|---|---|---|---|---|---|"]
    for t in spec.templates:
        lines.append(f"| {t.name} | {counts.get(t.name, 0)} | {t.shape.kind} | {t.radius:g} | "
                     f"{t.speed * UNITS_PER_FRAME * FPS:g} | {'yes' if t.passable else 'no'} |")
    lines.append("")
    scripts = []
    if spec.on_frame is not None:
        scripts += ["Every frame:", "", "```", _text(spec.on_frame), "```", ""]
    for t in spec.templates:
        parts = []
        for label, node in (("on collision (#0 = the other object)", t.on_collision),
                            ("on use", t.on_use), ("every frame, first", t.on_frame)):
            if node is not None:
                parts += [f"{t.name} {label}:", "", "```", _text(node), "```", ""]
        if t.name != me.name and t.script is not None:
            if t.sensors:
                parts += [f"{t.name}'s sensors: " + "; ".join(f"`{s.name}` = `{s.expr}`" for s in t.sensors), ""]
            if t.lets:
                parts += [f"{t.name}'s variables: " + "; ".join(f"`{v.name}` starts as `{v.init}`"
                                                               for v in t.lets), ""]
            parts += [f"{t.name}'s program:", "", "```", _text(t.script), "```", ""]
        scripts += parts
    if scripts:
        lines += ["## Rules as the engine runs them", ""] + scripts
    if spec.level:
        lines += ["## Level", "", "Rewrite rules, in order (docs/games.md):", ""]
        lines += [f"- {_rule_text(r)}" for r in spec.level] + [""]
    if spec.setup:
        lines += ["## Setup", "", "```"] + [str(n) for n in spec.setup] + ["```", ""]
    return "\n".join(lines).rstrip() + "\n"


def _rule_text(r) -> str:
    pairs = ", ".join(f"{a} -> {b}" for a, b in r.rules)
    if r.op == "for":
        inner = "; ".join(_rule_text(b) for b in r.body) if r.body else pairs
        return f"{r.count} times: {inner}"
    return f"{r.op} {pairs}"
