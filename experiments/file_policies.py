"""The original game files' own policies on our seeds, beside the paper's cells.

Scores every policy the original's game files hold (`original`, the active
one, and `original:2`, `original:3`, ..., the commented-out ones; see
GameSpec.named_policy) on every evaluation seed, writes the per-seed scores
to tests/data/file_policies.json and the table between the markers in
docs/fidelity.md ("The original files' policies"). A file policy is not a
search result: the table shows it beside the paper's cells so that a
difference of engine or seeds shows, not as one of the paper's methods.

    python -m experiments.file_policies [GAME ...] [--workers 2]
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from beyond_grid.engines import load_game  # noqa: E402
from beyond_grid.registry import game_names, load_game_spec  # noqa: E402
from beyond_grid.render import format_score  # noqa: E402
from experiments import paper  # noqa: E402

DATA = ROOT / "tests" / "data" / "file_policies.json"
FIDELITY = ROOT / "docs" / "fidelity.md"
START, END = "<!-- file-policies:start -->", "<!-- file-policies:end -->"
COLUMNS = ("search", "agent-sketch", "agent-coding", "ppo")


def _score(job: tuple[str, str]) -> tuple[str, str, list[float] | str]:
    name, which = job
    game = load_game(name)
    try:
        policy = game.compile(game.spec.named_policy(which), origin=f"{game.spec.file}: {which}")
    except Exception as exc:          # an alternative naming what the original itself dropped
        return name, which, f"does not compile here: {' '.join(str(exc).split())}"
    return name, which, game.evaluate(policy)["scores"]


def table(results: dict) -> str:
    head = ["| game | policy | min | mean | paper: " + " / ".join(paper.LABELS[c] for c in COLUMNS) + " |",
            "|---|---|---|---|---|"]
    rows = []
    for name in sorted(results, key=str.lower):
        cells = " / ".join(format_score(paper.SCORES[c][name]) for c in COLUMNS)
        for which, scores in results[name].items():
            if isinstance(scores, str):
                rows.append(f"| {name} | `{which}` | - | - | {cells} |")
                continue
            rows.append(f"| {name} | `{which}` | {format_score(min(scores))} | "
                        f"{sum(scores) / len(scores):.2f} | {cells} |")
    return "\n".join(head + rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("games", nargs="*", help="games to redo (default: all)")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    names = [load_game_spec(g).name for g in args.games] or game_names()
    old = json.loads(DATA.read_text(encoding="utf-8")) if DATA.exists() else {}
    jobs = [(n, w) for n in names for w in load_game_spec(n).policy_names() if w.startswith("original")]
    results: dict = {n: {} for n in names}
    with ProcessPoolExecutor(args.workers) as pool:
        for name, which, scores in pool.map(_score, jobs):
            results[name][which] = scores
            shown = scores if isinstance(scores, str) else f"min {format_score(min(scores))}"
            print(f"{name:18s} {which:12s} {shown}", flush=True)
    old.update(results)
    DATA.parent.mkdir(parents=True, exist_ok=True)
    body = ",\n".join(f" {json.dumps(g)}: {json.dumps(old[g])}" for g in sorted(old, key=str.lower))
    DATA.write_text("{\n" + body + "\n}\n", encoding="utf-8")
    text = FIDELITY.read_text(encoding="utf-8")
    if START in text and END in text:
        a, rest = text.split(START, 1)
        _, b = rest.split(END, 1)
        FIDELITY.write_text(a + START + "\n" + table(old) + "\n" + END + b, encoding="utf-8")
        print(f"wrote {DATA.relative_to(ROOT)} and the table in {FIDELITY.relative_to(ROOT)}")
    else:
        print(table(old))
        print(f"wrote {DATA.relative_to(ROOT)}; {FIDELITY.relative_to(ROOT)} has no {START} marker")
    return 0


if __name__ == "__main__":
    sys.exit(main())
