"""Bottom-up enumeration of well-typed expressions by size (paper section 5.1).

The grammar is read from the DSL's table (`Signature.rules()`), plus the
game's sensors and templates; nothing of it is copied here. The bank holds,
for each (type, open) and each size, the expressions kept so far; `open`
marks expressions that mention the lambda variable `#0` and so may only stand
inside a binder's (maxDirection's) argument. Size n is built from the banks of
sizes below n only: each size's new expressions are combined with what came
before, and nothing is ever rebuilt.

Order (deterministic in every process, so that any worker count tests the
same candidates in the same order): sizes ascending; within a size the goal
type (actions) first, so candidates flow before the rest of the size's bank
is built; then the grammar's rule order, sensors in their declared order; for
a rule, its argument sizes in lexicographic order, then closed before open
arguments, then the children in bank order.

With a size bound, an expression is only built if a goal expression within
the bound could contain it (for each type the least extra size needed to
reach the goal type is computed from the grammar); at the bound itself that
leaves the goal type alone.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from itertools import product
from typing import Iterator

from dsl.grammar import LAMBDA_VAR, Rule
from dsl.signature import Signature
from dsl.syntax import Node
from dsl.types import Type

INF = float("inf")


@dataclass(frozen=True)
class Grammar:
    """What the enumerator enumerates: constructs (terminals among them),
    named leaves (sensors, templates) and the goal type."""
    rules: tuple[Rule, ...]
    leaves: tuple[tuple[str, Type], ...] = ()
    goal: Type = Type.ACTION

    @classmethod
    def of(cls, sig: Signature, goal: Type = Type.ACTION) -> "Grammar":
        leaves = tuple(sig.sensors.items()) + tuple((t, Type.TEMPLATE) for t in sig.templates)
        return cls(tuple(sig.rules()), leaves, goal)

    @cached_property
    def compound(self) -> tuple[Rule, ...]:
        return tuple(r for r in self.rules if r.args)

    @cached_property
    def types(self) -> frozenset:
        """Every type a construct or leaf takes or gives."""
        types = {r.ret for r in self.rules} | {t for _, t in self.leaves}
        return frozenset(types | {t for r in self.rules for t in r.args})

    def lambda_types(self) -> frozenset:
        """Types an expression inside a binder's argument can have: the binders'
        argument types, and the argument types of anything that builds them."""
        out = {t for r in self.rules if r.binds for t in r.args}
        changed = True
        while changed:
            changed = False
            for r in self.rules:
                if not r.binds and r.ret in out:
                    for t in r.args:
                        if t not in out:
                            out.add(t)
                            changed = True
        return frozenset(out)

    def min_sizes(self) -> dict:
        """The smallest size of an expression of each type."""
        best: dict = {}
        for name, t in self.leaves:
            best[t] = 1
        for r in self.rules:
            if not r.args:
                best[r.ret] = 1
        changed = True
        while changed:
            changed = False
            for r in self.compound:
                if all(t in best for t in r.args):
                    s = 1 + sum(best[t] for t in r.args)
                    if s < best.get(r.ret, INF):
                        best[r.ret] = s
                        changed = True
        return best

    def overheads(self) -> dict:
        """For each type, the least size a goal expression must add around an
        expression of that type to contain it (INF if none can)."""
        mins = self.min_sizes()
        over = {self.goal: 0}
        changed = True
        while changed:
            changed = False
            for r in self.compound:
                if r.ret not in over:
                    continue
                for i, t in enumerate(r.args):
                    rest = sum(mins.get(u, INF) for j, u in enumerate(r.args) if j != i)
                    o = over[r.ret] + 1 + rest
                    if o < over.get(t, INF):
                        over[t] = o
                        changed = True
        return over


def compositions(total: int, k: int) -> Iterator[tuple[int, ...]]:
    """Ordered splits of `total` into k positive parts, lexicographic."""
    if k == 1:
        if total >= 1:
            yield (total,)
        return
    for first in range(1, total - k + 2):
        for rest in compositions(total - first, k - 1):
            yield (first,) + rest


class Enumerator:
    """Builds the bank size by size and yields the goal-type candidates.

    `antipatterns` (an `AntipatternSet` or None) is consulted for every new
    expression; matches are never added to the bank. Counts: `built[size]`
    (kept, all types), `goal_built[size]`, and the set's own prune counts.
    """

    def __init__(self, grammar: Grammar, antipatterns=None):
        self.g = grammar
        self.ap = antipatterns
        self.lam = grammar.lambda_types()
        self.over = grammar.overheads()
        self.types = sorted(grammar.types, key=lambda t: (t is not grammar.goal, t.value))
        self.bank: dict[tuple[Type, bool], list[list[Node]]] = {
            (t, o): [[]] for t in self.types for o in (False, True)}
        self.size = 0              # sizes complete in the bank
        self.current = 0           # the size being built (== size between levels)
        self.bound: int | None = None
        self.built: list[int] = [0]
        self.goal_built: list[int] = [0]
        self.considered = 0        # expressions formed (kept or pruned)

    # --- the bank ------------------------------------------------------------
    def _level(self, n: int, max_size: int | None) -> Iterator[Node]:
        """Build size n into the bank; yield its closed goal-type expressions."""
        g, bank, ap, lam = self.g, self.bank, self.ap, self.lam
        goal = g.goal
        for key in bank:
            bank[key].append([])
        self.current = n
        kept = goal_kept = 0
        check = ap.check if ap is not None else None
        for t in self.types:
            if max_size is not None and n + self.over.get(t, INF) > max_size:
                continue
            if n == 1:
                leaves = [(r.name, r.name == LAMBDA_VAR) for r in g.rules if not r.args and r.ret is t]
                leaves += [(name, False) for name, lt in g.leaves if lt is t]
                for name, is_open in leaves:
                    if is_open and t not in lam:
                        continue
                    node = Node(name)
                    self.considered += 1
                    if check is not None and check(node) is not None:
                        continue
                    bank[(t, is_open)][1].append(node)
                    kept += 1
                    if t is goal and not is_open:
                        goal_kept += 1
                        yield node
                continue
            for r in g.compound:
                if r.ret is not t:
                    continue
                k = r.arity
                for parts in compositions(n - 1, k):
                    slots = []
                    for at, s in zip(r.args, parts):
                        slots.append((bank[(at, False)][s], bank[(at, True)][s] if at in lam else ()))
                    for variant in product((False, True), repeat=k):
                        lists = [sl[v] for sl, v in zip(slots, variant)]
                        if not all(lists):
                            continue
                        is_open = (not r.binds) and any(variant)
                        if is_open and t not in lam:
                            continue
                        out = bank[(t, is_open)][n]
                        yields = t is goal and not is_open
                        name = r.name
                        for args in product(*lists):
                            node = Node(name, args)
                            self.considered += 1
                            if check is not None and check(node) is not None:
                                continue
                            out.append(node)
                            kept += 1
                            if yields:
                                goal_kept += 1
                                yield node
        self.built.append(kept)
        self.goal_built.append(goal_kept)
        self.size = n

    def candidates(self, max_size: int | None = None) -> Iterator[Node]:
        """Closed goal-type expressions, by size, up to `max_size` (None: no end)."""
        if self.size and self.bound != max_size:
            # a bounded level leaves out what the bound makes useless
            raise ValueError("an enumerator resumes only with the size bound it started with")
        self.bound = max_size
        n = self.size + 1
        while max_size is None or n <= max_size:
            yield from self._level(n, max_size)
            n += 1

    def build(self, max_size: int) -> "Enumerator":
        """Fill the bank completely up to `max_size` (every type at every size)."""
        if self.size and self.bound is not None:
            raise ValueError("an enumerator resumes only with the size bound it started with")
        for n in range(self.size + 1, max_size + 1):
            for _ in self._level(n, None):
                pass
        return self

    def count(self, t: Type, size: int, open_: bool = False) -> int:
        lst = self.bank[(t, open_)]
        return len(lst[size]) if size < len(lst) else 0


def count_expressions(grammar: Grammar, max_size: int) -> dict:
    """How many well-typed expressions of each (type, open) and size exist
    with no antipatterns, by the same construction counted instead of built
    (the "without antipatterns" column; feasible far beyond what can be
    enumerated). Returns {(type, open): [count at size 0, 1, ...]}."""
    lam = grammar.lambda_types()
    counts = {(t, o): [0] * (max_size + 1) for t in grammar.types for o in (False, True)}
    for r in grammar.rules:
        if not r.args:
            is_open = r.name == LAMBDA_VAR
            if not is_open or r.ret in lam:
                counts[(r.ret, is_open)][1] += 1
    for _name, t in grammar.leaves:
        counts[(t, False)][1] += 1
    for n in range(2, max_size + 1):
        for r in grammar.compound:
            k = r.arity
            for parts in compositions(n - 1, k):
                for variant in product((False, True), repeat=k):
                    if any(v and at not in lam for at, v in zip(r.args, variant)):
                        continue
                    is_open = (not r.binds) and any(variant)
                    if is_open and r.ret not in lam:
                        continue
                    c = 1
                    for at, s, v in zip(r.args, parts, variant):
                        c *= counts[(at, v)][s]
                        if not c:
                            break
                    counts[(r.ret, is_open)][n] += c
    return counts


__all__ = ["Enumerator", "Grammar", "compositions", "count_expressions"]
