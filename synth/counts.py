"""How much the antipatterns prune: expressions per size with and without
them, for one game's language (`beyond-grid search GAME --counts`)."""
from __future__ import annotations

from dsl.types import Type
from synth.antipatterns import ANTIPATTERNS
from synth.enumerate import Enumerator, Grammar, count_expressions
from synth.filter import StaticFilter
from synth.patterns import AntipatternSet


def pruning_table(spec, max_size: int, disabled=()) -> dict:
    """Rows per size: every expression (all types) and the actions, counted
    without antipatterns (by the counting recursion) and kept with them (by
    enumeration), plus the actions that pass the static filter; and the
    prune count of each antipattern."""
    grammar = Grammar.of(spec.signature())
    full = count_expressions(grammar, max_size)
    ap = AntipatternSet(ANTIPATTERNS, disabled=disabled, facts={"has_use": spec.has_use})
    enum = Enumerator(grammar, ap).build(max_size)
    filt = StaticFilter(spec.has_use)
    rows = []
    for n in range(1, max_size + 1):
        actions = enum.bank[(Type.ACTION, False)][n]
        rows.append({
            "size": n,
            "all": sum(v[n] for v in full.values()),
            "all_kept": enum.built[n],
            "actions": full[(Type.ACTION, False)][n],
            "actions_kept": enum.goal_built[n],
            "candidates": sum(1 for a in actions if filt.reject(a) is None),
        })
    return {"game": spec.name, "rows": rows, "pruned_by": dict(ap.counts), "pruned": ap.pruned}


__all__ = ["pruning_table"]
