"""The paper's own numbers, as data, transcribed from the paper's LaTeX source (``paper.tex``).

Tables: ``tab:aggregate-results`` (AGGREGATE), ``tab:ppo-results``
(SCORES, PPO_MEAN), ``tab:expression-sizes`` (EXPRESSION_SIZES),
``tab:agentic-tool-calls`` (TOOL_CALLS). Method keys are the ones
``experiments.run`` uses; the paper has no LLM-free sketching (``sketch``),
so that method has no paper numbers.

The normalisation (figure ``fig:normalized-results``: "best scores
normalized per game relative to Search; averages are computed after
per-game normalization") is ``normalise`` below: the trivial policy
``(go (dir self))`` is 0 and Search is 1 in every game. The paper does not
print its zero point; taking the trivial policy's score reproduces its
aggregate table from its own per-game table (coding agent 0.7638 -> 0.76,
agentic sketching 1.2248 -> 1.22 against the printed 1.23), where the plain
ratio score/Search gives 0.78 and 1.14 (tests/test_experiments.py checks
both). The trivial scores of the paper's engine are not printed either;
callers pass this engine's (`experiments.report.recorded_trivial`: the
minimum over every evaluation seed, as docs/games/*.md list them).
"""
from __future__ import annotations

import math

GAMES = ("ButtonCats", "ButtonCheese", "ButtonCheeseCats", "Chase", "Dodgeball", "Football", "Hide",
         "Lawnmower", "MouseCats", "MouseCheeseCats", "Pathfinding", "ProtectTheChild", "Seek", "Vacuum")

# the methods experiments.run knows, in the order the tables list them, with the paper's row names
METHODS = ("search", "sketch", "agent-sketch", "agent-coding", "ppo")
LABELS = {
    "search": "Search",
    "sketch": "LLM-free sketching",
    "agent-sketch": "Agentic sketching",
    "agent-coding": "Coding agent",
    "ppo": "PPO",
}

BUDGET_MINUTES = 20          # each program-search method, per game
PPO_FRAMES = 100_000_000     # PPO, per game
ROLLOUTS_PER_TEST = 1.07     # search, on average
SKETCH_TIME_SPLIT = {"llm": 0.91, "testing": 0.082, "enumeration": 0.008}


def _row(*values):
    assert len(values) == len(GAMES)
    return dict(zip(GAMES, values))


# tab:ppo-results: the minimum over the game's seeds of each method's best policy
SCORES: dict[str, dict[str, float]] = {
    "search": _row(21, 12, 7, 6, 12, -1, 1747, 57, 1088, 11, 5, 20810, 4, 39),
    "agent-coding": _row(17, 9, 6, 2, 3, -1, 1675, 52, 758, 6, 6, 16402, 4, 30),
    "agent-sketch": _row(24, 14, 12, 8, 9, 0, 1858, 60, 1572, 15, 8, 22684, 4, 50),
    "agent-sketch-no-antipatterns": _row(22, 14, 9, 8, 9, -2, 1812, 60, 1266, 11, 6, 20810, 4, 50),
    "ppo": _row(157, 9, 6, 35, 0, 0, 581, 66, 595, 14, 2, 11098, 1, 33),
}
# tab:ppo-results, "PPO avg. score": PPO's mean over the seeds
PPO_MEAN = _row(172.0, 13.0, 8.0, 62.0, 1.9, 0.4, 1481.4, 90.6, 3031.4, 16.2, 7.6, 15277.5, 5.4, 61.2)

# tab:aggregate-results: (normalised score, average policy tests per game)
AGGREGATE: dict[str, tuple[float, float]] = {
    "agent-coding": (0.76, 5.39e2),
    "search": (1.00, 1.99e6),
    "agent-sketch": (1.23, 1.71e5),
}

# tab:expression-sizes: the largest expression each method used
EXPRESSION_SIZES: dict[str, dict[str, int]] = {
    "search": _row(20, 20, 18, 21, 22, 10, 19, 25, 23, 20, 20, 23, 19, 30),
    "agent-sketch:subexpr": _row(17, 18, 14, 18, 20, 9, 15, 20, 17, 17, 20, 36, 16, 22),
    "agent-sketch:sketch": _row(35, 29, 69, 49, 58, 48, 47, 46, 45, 38, 33, 27, 111, 68),
    "agent-coding": _row(56, 54, 163, 75, 31, 40, 25, 68, 47, 48, 91, 149, 77, 42),
}

# tab:agentic-tool-calls; "Bound increases" as (all, immediately consecutive)
TOOL_CALLS: dict[str, dict[str, object]] = {
    "Search attempts": _row(16, 13, 13, 21, 20, 5, 11, 32, 12, 17, 20, 5, 11, 17),
    "Valid searches": _row(14, 13, 13, 20, 18, 5, 10, 31, 12, 16, 19, 5, 10, 17),
    "Direct policy evals": _row(7, 3, 5, 5, 7, 7, 1, 1, 1, 1, 7, 0, 5, 2),
    "Distinct sketches": _row(9, 10, 13, 18, 14, 4, 5, 21, 10, 11, 9, 3, 8, 15),
    "Bound increases (imm.)": _row((4, 3), (3, 0), (0, 0), (2, 0), (3, 2), (0, 0), (4, 4), (9, 2), (2, 0),
                                   (4, 2), (10, 6), (1, 1), (2, 1), (2, 0)),
}
TOOL_CALL_TOTALS = {"Search attempts": 213, "Valid searches": 203, "Direct policy evals": 52,
                    "Distinct sketches": 150, "Bound increases (imm.)": (46, 21)}

def normalise(score: float | None, search: float | None, trivial: float | None) -> float | None:
    """A method's score in a game with the trivial policy at 0 and Search at 1;
    None where a number is missing or Search does no better than trivial
    (the game then has no scale and is left out of every average)."""
    if score is None or search is None or trivial is None:
        return None
    if not all(math.isfinite(x) for x in (score, search, trivial)) or search <= trivial:
        return None
    return (score - trivial) / (search - trivial)


def paper_normalised(method: str, trivial: dict[str, float]) -> dict[str, float | None]:
    """The paper's per-game normalised scores of a method, from its own table,
    with `trivial` (per game) as the zero point."""
    row = SCORES[method]
    return {g: normalise(row[g], SCORES["search"][g], trivial.get(g)) for g in GAMES}


def mean(values) -> float | None:
    vals = [v for v in values if v is not None]
    return sum(vals) / len(vals) if vals else None


__all__ = ["GAMES", "METHODS", "LABELS", "SCORES", "PPO_MEAN", "AGGREGATE", "EXPRESSION_SIZES", "TOOL_CALLS",
           "TOOL_CALL_TOTALS", "normalise", "paper_normalised", "mean", "BUDGET_MINUTES", "PPO_FRAMES"]
