"""The agents' system prompts (after the original's `AgentEvals.Prompt`,
mxgmn/BeyondTheGrid source/AgentEvals.cs): the game's description, the
grammar (core plus the game's functions, sensors and templates), the
objective (the minimum over the seeds), the tools and the budget."""
from __future__ import annotations

from beyond_grid.spec import GameSpec


def grammar_text(spec: GameSpec) -> str:
    """The constructs a policy of this game may use, one a line."""
    from dsl.grammar import CORE, FUNCTIONS, SUGAR
    me = spec.player_template
    rows = [r for r in CORE if r.requires != "use" or spec.has_use]
    rows += [r for r in FUNCTIONS if r.name in me.functions]
    lines = ["Constructs (signature -> type: meaning):"]
    for r in rows:
        lines.append(f"- `{r.signature()}` -> {r.ret}" + (f": {r.doc}" if r.doc else ""))
    lines.append("")
    lines.append("Sensors (names usable anywhere in the policy): "
                 + (", ".join(f"`{s.name}`: {s.type}" for s in me.sensors) or "none") + ".")
    lines.append("Templates (names): " + ", ".join(f"`{t.name}`" for t in spec.templates) + ".")
    lines.append("Sugar: " + "; ".join(SUGAR[k] for k in ("dir", "left", "right", "!=", "if")) + ".")
    lines.append("No numbers: use `constant` (2.5) and `x2`. Use only these constructs, sensors and names; "
                 "no effects (reward, destroy, ...). A policy is one expression of type action, evaluated "
                 "every frame.")
    if me.required:
        lines.append("Every policy must use the sensor(s): " + ", ".join(f"`{s}`" for s in me.required) + ".")
    return "\n".join(lines)


SKETCH_TOOLS = """\
Tools:
- `check(policy)`: type-check a policy; its size and canonical text.
- `evaluate(policy)`: score a complete policy on every seed: the scores, their minimum (the objective) and mean,
  and a trace summary (events by type, the worst seed and how it ended). One policy test.
- `sketch(sketch, max_size?, antipatterns?, minutes?)`: the symbolic search. Write a policy with one hole
  `HOLE` (its type is read from its position; or `HOLE:bool`, `HOLE:vector`, `HOLE:float`, `HOLE:object`,
  `HOLE:action`). The tool enumerates every well-typed fragment of up to `max_size` nodes (default 10; the
  bound is on the fragment only), substitutes it for every occurrence of the hole, scores each completed
  policy, and returns the best completed policy per fragment size. `antipatterns` (DSL expressions, may use
  `#0`) are fragments the search must not contain: conditions already true in the hole's branch are good
  antipatterns. Every candidate it scores counts as a policy test. Larger bounds take much longer.
- `describe()`: the game's description as JSON.
Start with a broad root search: `sketch("HOLE")` (the whole policy is the hole), then refine: keep the best
structure, put a hole where a decision is missing, and search it. Run searches one after another."""

CODING_TOOLS = """\
Tools:
- `check(policy)`: type-check a policy; its size and canonical text.
- `evaluate(policy)`: score a complete policy on every seed: the scores, their minimum (the objective) and mean,
  and a trace summary (events by type, the worst seed and how it ended). One policy test.
Write policies yourself, test them, and improve them from the scores."""


def system_prompt(spec: GameSpec, mode: str, seeds: list[int], minutes: float, max_turns: int) -> str:
    from beyond_grid.describe import describe
    tools = SKETCH_TOOLS if mode in ("sketch", "sketching") else CODING_TOOLS
    examples = []
    for name in ("trivial", "original"):
        text = (spec.policies or {}).get(name)
        if text:
            examples.append(f"- {name}: `{text}`")
    parts = [
        f"You write a character-behaviour policy for the game {spec.name}, as one program in a small "
        "expression language (a DSL). The program runs every frame for your character and its value is "
        "the frame's action.",
        f"Objective: maximise the MINIMUM score over the {len(seeds)} evaluation seeds "
        f"({', '.join(str(s) for s in seeds)}); a policy's score on a seed is the sum of the episode's "
        "rewards. The best policy you evaluate (by minimum score) is kept automatically.",
        f"Budget: {minutes:g} minutes of wall-clock time from now and at most {max_turns} replies; tool calls "
        "after the time is up are refused. When you are done, reply without a tool call, giving your best "
        "policy.",
        tools,
        "# The game\n\n" + describe(spec).strip(),
        "# The language\n\n" + grammar_text(spec),
    ]
    if examples:
        parts.append("Example policies (valid programs, not the best):\n" + "\n".join(examples))
    return "\n\n".join(parts) + "\n"


def workspace_prompt(spec: GameSpec, mode: str, seeds: list[int], minutes: float, server: str) -> str:
    """The prompt of a CLI coding agent (Codex, Claude Code) in its workspace
    folder (agent_tools.cli_agents): the files to read, the objective, the
    MCP tools (named as the agent sees them) and the budget."""
    sketching = mode in ("sketch", "sketching")
    names = ("check", "evaluate", "sketch", "describe") if sketching else ("check", "evaluate")
    tools = SKETCH_TOOLS if sketching else CODING_TOOLS
    parts = [
        f"You are writing a character-behaviour policy for the game {spec.name}: one program in a small "
        "expression language (a DSL), run every frame for your character; its value is the frame's action.",
        "Read these files in this folder first:\n"
        "- RULES.md: the game (arena, characters, rules, reward, your character's sensors and the seeds);\n"
        "- GRAMMAR.md: the constructs, sensors and names a policy of this game may use;\n"
        "- DSL.md: the language, construct by construct.",
        f"Objective: the highest MINIMUM score over the {len(seeds)} evaluation seeds "
        f"({', '.join(str(s) for s in seeds)}); a policy's score on a seed is the sum of its episode's "
        "rewards. Only the tools below score policies, and the best policy they score is kept "
        "automatically: what you write in a reply is not scored.",
        f"The tools are those of the MCP server `{server}` ("
        + ", ".join(f"`{n}`" for n in names) + "); the game and the seeds are fixed, so they take no "
        "`game` or `seeds` argument. Call them one after another, not in parallel.\n" + tools,
        f"Budget: {minutes:g} minutes of wall-clock time, counted from the start of this session; tool "
        "calls after that are refused and the session is stopped. Use only the DSL's constructs, the "
        "sensors and the names in GRAMMAR.md (no numbers but `constant`; no effects). Do not edit any "
        "file but REPORT.md, where you may keep notes and, at the end, your best policy and why it works.",
    ]
    examples = [f"- {n}: `{t}`" for n in ("trivial", "original") if (t := (spec.policies or {}).get(n))]
    if examples:
        parts.append("Example policies (valid programs, not the best):\n" + "\n".join(examples))
    return "\n\n".join(parts) + "\n"


__all__ = ["CODING_TOOLS", "SKETCH_TOOLS", "grammar_text", "system_prompt", "workspace_prompt"]
