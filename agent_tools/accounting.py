"""The paper's tool-call table (its "Agentic sketching tool calls": search
attempts, valid searches, direct policy evals, distinct sketches, bound
increases), computed from a session's call log.

    python -m agent_tools.accounting SESSION_DIR [SESSION_DIR ...] [--json]

A SESSION_DIR is a tool session (agent_tools.session: log.jsonl,
session.json, discoveries.jsonl; `beyond-grid agent --agent codex|claude`
writes one in OUT/session/), or the output folder of `beyond-grid agent
--agent openai` (its log.jsonl, whose call records have the same fields), or
a folder holding either in `session/`.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agent_tools.session import DISCOVERIES_FILE, LOG_FILE, SESSION_FILE, read_jsonl

DEFAULT_MAX_SIZE = 10          # the sketch search's default bound (synth.sketch.DEFAULT_MAX_SIZE)
ROWS = (("search_attempts", "Search attempts"), ("valid_searches", "Valid searches"),
        ("direct_evals", "Direct policy evals"), ("distinct_sketches", "Distinct sketches"),
        ("bound_increases", "Bound increases (imm.)"), ("tests", "Policy tests"),
        ("best_score", "Best min score"))


class AccountingError(ValueError):
    """A folder with no call log (one line)."""


def _folder(path: str | Path) -> Path:
    p = Path(path)
    if (p / LOG_FILE).is_file():
        return p
    if (p / "session" / LOG_FILE).is_file():
        return p / "session"
    raise AccountingError(f"{p}: no {LOG_FILE} here or in {p / 'session'} (not a tool session or agent run)")


def _calls(folder: Path) -> list[dict]:
    out = []
    for rec in read_jsonl(folder / LOG_FILE):
        if "method" not in rec or rec.get("kind", "call") != "call":
            continue
        params = rec.get("params", rec.get("args"))
        out.append({**rec, "params": params if isinstance(params, dict) else {}})
    return out


def tool_call_table(session_dir: str | Path) -> dict:
    """The tool-call counts of one session (or agent run) folder, from its log:

    * `search_attempts`: sketch calls made (refused and failed ones too);
    * `valid_searches`: sketch calls that ran (the sketch parsed and typed);
    * `direct_evals`: evaluate calls that scored a policy;
    * `distinct_sketches`: distinct sketches (canonical text) among the valid searches;
    * `bound_increases`: valid searches of a sketch searched before with a
      smaller bound (`max_size`, default 10), and `bound_increases_immediate`,
      those whose previous valid search was the same sketch;
    * `calls`, `checks`, `describes`, `refused` (after the budget), `errors`
      (other refused calls), `tests` (policy tests: evaluates + candidates
      scored by searches), `elapsed` (seconds from the start to the last
      call), `best` (the best policy recorded: policy, score, size, tests,
      via) and `best_score`, `game`, `mode`.
    """
    folder = _folder(session_dir)
    calls = _calls(folder)
    info: dict = {}
    try:
        info = json.loads((folder / SESSION_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        info = {}
    summary: dict = {}
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        summary = {}
    sketches = [c for c in calls if c["method"] == "sketch"]
    valid = [c for c in sketches if c.get("ok")]
    seen_bound: dict[str, int] = {}
    increases = immediate = 0
    prev = None
    for c in valid:
        text = (c.get("result") or {}).get("sketch") or c["params"].get("sketch")
        bound = c["params"].get("max_size") or DEFAULT_MAX_SIZE
        if text in seen_bound and bound > seen_bound[text]:
            increases += 1
            if prev == text:
                immediate += 1
        seen_bound[text] = max(bound, seen_bound.get(text, bound))
        prev = text
    refused = [c for c in calls if not c.get("ok") and "is up" in str(c.get("error") or "")]
    tests = max([int(c.get("tests") or 0) for c in calls] + [int(info.get("tests") or 0)])
    best = info.get("best")
    if best is None:
        disc = read_jsonl(folder / DISCOVERIES_FILE)
        best = disc[-1] if disc else None
    if best is None and summary.get("best") is not None and "score" in summary:
        best = {"policy": summary["best"], "score": summary["score"], "size": summary.get("size"),
                "tests": summary.get("tests_at_best"), "via": summary.get("found_via")}
    return {
        "game": info.get("game") or summary.get("game"), "mode": info.get("mode") or summary.get("mode"),
        "calls": len(calls), "search_attempts": len(sketches), "valid_searches": len(valid),
        "direct_evals": sum(1 for c in calls if c["method"] == "evaluate" and c.get("ok")),
        "eval_attempts": sum(1 for c in calls if c["method"] == "evaluate"),
        "distinct_sketches": len(seen_bound), "bound_increases": increases,
        "bound_increases_immediate": immediate,
        "checks": sum(1 for c in calls if c["method"] == "check"),
        "describes": sum(1 for c in calls if c["method"] == "describe"),
        "refused": len(refused), "errors": sum(1 for c in calls if not c.get("ok")) - len(refused),
        "tests": tests, "elapsed": max([float(c.get("t") or 0) for c in calls], default=0.0),
        "best": best, "best_score": None if best is None else best.get("score"),
    }


def format_table(tables: list[dict]) -> str:
    """The table as text: a row per count, a column per session, and a Total."""
    names = [str(t.get("game") or f"#{k + 1}") for k, t in enumerate(tables)]

    def cell(t: dict, key: str) -> str:
        if key == "bound_increases":
            return f"{t['bound_increases']} ({t['bound_increases_immediate']})"
        v = t.get(key)
        return "-" if v is None else format(v, "g") if isinstance(v, float) else str(v)
    total = {k: sum(t[k] for t in tables) for k, _ in ROWS if k != "best_score"}
    total["bound_increases_immediate"] = sum(t["bound_increases_immediate"] for t in tables)
    cols = names + (["Total"] if len(tables) > 1 else [])
    rows = [[""] + cols]
    for key, label in ROWS:
        vals = [cell(t, key) for t in tables]
        if len(tables) > 1:
            vals.append("" if key == "best_score" else cell(total, key))
        rows.append([label] + vals)
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(v.ljust(w) if i == 0 else v.rjust(w) for i, (v, w) in enumerate(zip(r, widths)))
                     for r in rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m agent_tools.accounting", description=__doc__.split("\n\n")[0])
    ap.add_argument("sessions", nargs="+", metavar="SESSION_DIR", help="session or agent-run folders")
    ap.add_argument("--json", action="store_true", help="one JSON object per folder, one a line")
    args = ap.parse_args(argv)
    try:
        tables = [tool_call_table(s) for s in args.sessions]
    except AccountingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        for t in tables:
            print(json.dumps(t))
    else:
        print(format_table(tables))
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["AccountingError", "ROWS", "format_table", "main", "tool_call_table"]
