"""The machinery of antipatterns: pattern objects and the set that applies them.

An antipattern matches expressions the enumerator must not keep (paper
section 5.1). Because enumeration is bottom-up, every sub-expression of a new
node was itself checked when it was built, so a pattern only ever needs to
match at the root of the node being built: that is what makes checking cheap
(patterns are indexed by the operator at their root).

Three forms:

* `Schema`: an S-expression with metavariables, `(not (not ?A))`. `?X` matches
  any sub-tree and must match equal sub-trees where it repeats; `_` matches
  anything.
* `Predicate`: a function of the node, for what a schema cannot say
  (commutative argument order, "a constant", "does not mention #0").
* `GuardRetest` / `KnownComparison`: context-sensitive ones, decided when an
  `if` is built from what its branches test.

The list of antipatterns itself is data, in `synth.antipatterns`.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Callable

from dsl.grammar import BY_NAME, LAMBDA_VAR, RULES
from dsl.syntax import Node, parse

EXACT = "exact"      # an equivalence: removing it loses no behaviour
DESIGN = "design"    # a trade of a little expressivity for a smaller space
KINDS = (EXACT, DESIGN)

BINDERS = frozenset(r.name for r in RULES if r.binds)


# --- helpers shared by predicates -----------------------------------------------

def node_lt(a: Node, b: Node) -> bool:
    """A deterministic strict total order on trees: by size, then operator
    name, then arguments left to right. (Node hashes depend on Python's string
    hash seed, so they cannot order anything that must be reproducible.)"""
    if a.size != b.size:
        return a.size < b.size
    if a.op != b.op:
        return a.op < b.op
    for x, y in zip(a.args, b.args):
        if x != y:
            return node_lt(x, y)
    return len(a.args) < len(b.args)


def mentions_lambda(node: Node) -> bool:
    """Whether `node` uses the innermost lambda variable of its context (a
    nested binder's `#0` is its own)."""
    if node.op == LAMBDA_VAR:
        return True
    if node.op in BINDERS:
        return False
    return any(mentions_lambda(a) for a in node.args)


def const_value(node: Node) -> float | None:
    """The value of an expression built only from numeric literals, `x2` and
    `*` (it is the same in every frame), else None."""
    op = node.op
    if not node.args:
        rule = BY_NAME.get(op)
        if rule is None or rule.args:
            return None
        try:
            return float(op)
        except ValueError:
            return None
    if op == "x2":
        v = const_value(node.args[0])
        return None if v is None else 2.0 * v
    if op == "*":
        a = const_value(node.args[0])
        b = const_value(node.args[1]) if a is not None else None
        return None if b is None else a * b
    return None


# --- pattern objects ------------------------------------------------------------------

@dataclass(frozen=True)
class Antipattern(abc.ABC):
    name: str
    kind: str
    reason: str
    ops: frozenset = frozenset()       # the root operators it can match
    when: Callable | None = None       # game facts -> whether it applies there
    context: bool = False              # context-sensitive (decided at an `if`)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"antipattern {self.name}: kind must be one of {KINDS}")
        if not self.reason or "\n" in self.reason:
            raise ValueError(f"antipattern {self.name}: needs a one-line reason")

    def applies(self, facts: dict) -> bool:
        return self.when is None or bool(self.when(facts))

    @abc.abstractmethod
    def matches(self, node: Node, cache: dict) -> bool:
        """Whether `node` (its root) is an instance; `cache` is the set's memo."""


def _match(pat: Node, node: Node, env: dict) -> bool:
    op = pat.op
    if op == "_":
        return True
    if op[0] == "?":
        got = env.get(op)
        if got is None:
            env[op] = node
            return True
        return got == node
    if op != node.op or len(pat.args) != len(node.args):
        return False
    for p, n in zip(pat.args, node.args):
        if not _match(p, n, env):
            return False
    return True


@dataclass(frozen=True)
class Schema(Antipattern):
    """Matches any of `texts`."""
    texts: tuple[str, ...] = ()
    trees: tuple = field(default=(), compare=False)

    def __post_init__(self):
        super().__post_init__()
        trees = tuple(parse(t, origin=f"antipattern {self.name}") for t in self.texts)
        if not trees:
            raise ValueError(f"antipattern {self.name}: no schema")
        for t in trees:
            if t.op[0] == "?" or t.op == "_":
                raise ValueError(f"antipattern {self.name}: a schema's root must be an operator")
        object.__setattr__(self, "trees", trees)
        object.__setattr__(self, "ops", frozenset(t.op for t in trees))

    def matches(self, node: Node, cache: dict) -> bool:
        for t in self.trees:
            if t.op != node.op:
                continue
            env: dict = {}
            if _match(t, node, env):
                return True
        return False


@dataclass(frozen=True)
class Predicate(Antipattern):
    test: Callable = None

    def __post_init__(self):
        super().__post_init__()
        if not self.ops or self.test is None:
            raise ValueError(f"antipattern {self.name}: a predicate needs ops and a test")

    def matches(self, node: Node, cache: dict) -> bool:
        return bool(self.test(node))


def branch_guards(node: Node, cache: dict) -> frozenset:
    """The conditions tested by the `if`s inside an action (at any depth), memoised
    per set: every `if` is checked once when it is built, then used many times."""
    if node.op != "if":
        return frozenset()
    memo = cache.setdefault("guards", {})
    got = memo.get(node)
    if got is None:
        got = memo[node] = (frozenset((node.args[0],)) | branch_guards(node.args[1], cache)
                            | branch_guards(node.args[2], cache))
    return got


@dataclass(frozen=True)
class BranchContext(Antipattern):
    """A context-sensitive antipattern, decided at an `if` from what its
    branches test."""
    ops: frozenset = frozenset({"if"})
    context: bool = True


@dataclass(frozen=True)
class GuardRetest(BranchContext):
    """`(if B X Y)` where X or Y tests B again: its value is already known there."""

    def matches(self, node: Node, cache: dict) -> bool:
        guard = node.args[0]
        return (guard in branch_guards(node.args[1], cache)
                or guard in branch_guards(node.args[2], cache))


@dataclass(frozen=True)
class KnownComparison(BranchContext):
    """`(if (< A B) X Y)` where X tests `(< B A)`: false wherever X runs."""

    def matches(self, node: Node, cache: dict) -> bool:
        guard = node.args[0]
        if guard.op != "<":
            return False
        flipped = Node("<", (guard.args[1], guard.args[0]))
        return flipped in branch_guards(node.args[1], cache)


# --- the set the enumerator applies -------------------------------------------------------

class AntipatternSet:
    """The antipatterns in force for one enumeration, with counts of what each
    removed. A node removed by several is credited to the first in list order.

    `disabled` names patterns to switch off (for ablations); `facts` are the
    game's properties some patterns depend on (`has_use`).
    """

    def __init__(self, patterns, disabled=(), facts: dict | None = None):
        patterns = list(patterns)
        names = [p.name for p in patterns]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"duplicate antipattern names: {sorted(dup)}")
        unknown = set(disabled) - set(names)
        if unknown:
            raise KeyError(f"unknown antipattern(s) {sorted(unknown)}; known: {', '.join(names)}")
        facts = facts or {}
        self.active = [p for p in patterns if p.name not in set(disabled) and p.applies(facts)]
        self.counts = {p.name: 0 for p in patterns}
        self.cache: dict = {}
        by_op: dict[str, list] = {}
        for p in self.active:
            for op in p.ops:
                by_op.setdefault(op, []).append(p)
        self._by_op = by_op

    def check(self, node: Node) -> str | None:
        """The name of the first active antipattern `node` matches (counted), or None."""
        pats = self._by_op.get(node.op)
        if pats:
            for p in pats:
                if p.matches(node, self.cache):
                    self.counts[p.name] += 1
                    return p.name
        return None

    def which(self, node: Node) -> list[str]:
        """Every active antipattern `node` matches (for tests and reports; uncounted)."""
        return [p.name for p in self._by_op.get(node.op, ()) if p.matches(node, self.cache)]

    @property
    def pruned(self) -> int:
        return sum(self.counts.values())

    def names(self) -> list[str]:
        return [p.name for p in self.active]


__all__ = ["Antipattern", "AntipatternSet", "DESIGN", "EXACT", "GuardRetest", "KnownComparison",
           "Predicate", "Schema", "branch_guards", "const_value", "mentions_lambda", "node_lt"]
